//! `probecut preview` and `probecut render`: pictures of frames and their lights.

use super::args::*;
use probecut::cut::refine::refine_no_worse;
use probecut::io::lights_in::{load_any, AnyLights};
use probecut::io::sequence;
use probecut::pipeline::{self};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub(crate) struct PreviewArgs {
    #[command(flatten)]
    pub(crate) source: PictureInputs,
    /// Lights per frame
    #[arg(short = 'n', long, default_value_t = 64, allow_negative_numbers = true, value_parser = count)]
    pub(crate) lights: usize,
    /// Draw the lights of this lights file (JSON, CSV or USDA, by frame number; a file of
    /// one frame for any frame), coloured by track, instead of cutting
    #[arg(long, value_name = "LIGHTS")]
    pub(crate) tracks: Option<PathBuf>,
    /// Exposure in stops: radiance × 2^EV [default: the frame's log-average at 18% grey]
    #[arg(long, value_name = "EV", allow_negative_numbers = true)]
    pub(crate) exposure: Option<f64>,
    /// Picture width in pixels [default: the frame's, at least 512]
    #[arg(long)]
    pub(crate) width: Option<u32>,
    /// Mark the axes: +Z at the centre, +X a quarter in, +Y at the top
    #[arg(long)]
    pub(crate) axes: bool,
    /// Output PNG for one frame; a directory for several (preview.FRAME.png)
    #[arg(short = 'o', long, default_value = "preview.png")]
    pub(crate) output: PathBuf,
    /// No notes on stderr (errors and warnings still print); taken by every command
    #[arg(short, long)]
    pub(crate) quiet: bool,
}

#[derive(clap::Args)]
pub(crate) struct RenderArgs {
    #[command(flatten)]
    pub(crate) source: PictureInputs,
    /// Light counts, one column each, comma separated
    #[arg(short = 'n', long, value_delimiter = ',', default_values_t = [16usize, 64, 256], allow_negative_numbers = true, value_parser = count)]
    pub(crate) lights: Vec<usize>,
    /// Render the lights of this lights file (JSON, CSV or USDA, by frame number; a file of
    /// one frame for any frame) in one column, exactly as written (a coherent cut's,
    /// smoothed ones), instead of cutting
    #[arg(long, value_name = "LIGHTS", conflicts_with = "lights")]
    pub(crate) tracks: Option<PathBuf>,
    /// Sphere diameter in pixels
    #[arg(long, default_value_t = 128)]
    pub(crate) size: u32,
    /// Output PNG for one frame; a directory for several (render.FRAME.png)
    #[arg(short = 'o', long, default_value = "render.png")]
    pub(crate) output: PathBuf,
    /// No notes on stderr (errors and warnings still print); taken by every command
    #[arg(short, long)]
    pub(crate) quiet: bool,
}

/// Where each frame's picture goes: `output` itself for one frame, `output/NAME.FRAME.png`
/// for several. Err when several frames are asked to go into one .png file.
pub(crate) fn picture_paths(
    output: &std::path::Path,
    name: &str,
    frames: &[sequence::FrameSource],
) -> Result<Vec<PathBuf>, probecut::Error> {
    if frames.len() == 1 {
        probecut::io::check_output(output, [frames[0].path.as_path()])?;
        return Ok(vec![output.to_path_buf()]);
    }
    if output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        return Err(probecut::Error::Settings(format!(
            "{} frames cannot go into one file {}: give a directory with -o",
            frames.len(),
            output.display()
        )));
    }
    std::fs::create_dir_all(output).map_err(|source| probecut::Error::Write {
        path: output.to_path_buf(),
        source,
    })?;
    Ok(frames
        .iter()
        .map(|f| output.join(format!("{name}.{}.png", f.frame)))
        .collect())
}

/// The lights `file` (at `path`) holds for frame `f`, checked against the frame they were
/// cut from, with their track ids when every light has one.
fn file_lights(
    any: &AnyLights,
    path: &std::path::Path,
    f: &sequence::FrameSource,
    loaded: &pipeline::LoadedFrame,
) -> Result<(Vec<probecut::cut::Light>, Option<Vec<u64>>), probecut::Error> {
    let file = &any.file;
    let record = match file.frames.as_slice() {
        [one] => Some(one),
        frames => frames.iter().find(|r| r.frame == f.frame),
    }
    .ok_or_else(|| {
        probecut::Error::Sequence(format!("frame {} is not in {}", f.frame, path.display()))
    })?;
    let (width, height) = if any.sizes_known {
        record.check_source(&f.path, &loaded.probe)?;
        (record.width, record.height)
    } else {
        // The CSV view and the USD layer do not record the size: the frame's is taken.
        (loaded.probe.width(), loaded.probe.height())
    };
    let lights = record
        .lights
        .iter()
        .map(|l| {
            let mut light = l.light(width, height);
            if light.region.x1 <= light.region.x0 {
                // A USD light has no region: the pixel it points at stands for it.
                light.region = probecut::light::Region::pixel_at(l.uv, width, height);
            }
            light
        })
        .collect();
    let ids = record.lights.iter().map(|l| l.track).collect();
    Ok((lights, ids))
}

/// The lights file given with `--tracks`, in any format probecut writes.
fn tracks_file(path: Option<&std::path::Path>) -> Result<Option<AnyLights>, probecut::Error> {
    path.map(load_any).transpose()
}

/// Draws a picture of every frame with `draw`, which writes the frame's PNG to the path
/// given; failures are listed and the other frames still drawn (exit 1), as in extract.
/// Frames of a lights file (`recorded`, with its path) are read as it records.
pub(crate) fn pictures(
    source: &PictureInputs,
    recorded: Option<(&AnyLights, &std::path::Path)>,
    output: &std::path::Path,
    name: &str,
    quiet: bool,
    mut draw: impl FnMut(
        &sequence::FrameSource,
        &pipeline::LoadedFrame,
        &std::path::Path,
    ) -> Result<(), probecut::Error>,
) -> Result<ExitCode, probecut::Error> {
    let (_, resolved) = source.input.resolve()?;
    let frames = resolved.frames;
    let paths = picture_paths(output, name, &frames)?;
    let read = match recorded {
        Some((any, path)) if any.sizes_known => source.read.options_for(&any.file, path)?,
        // Lights alone record no reading settings: the flags say how to read the frames.
        _ => source.read.options()?,
    };
    let mut errors = Vec::new();
    for (f, path) in frames.iter().zip(&paths) {
        let result = pipeline::load_frame(f, &read, source.nonfinite)
            .and_then(|loaded| draw(f, &loaded, path));
        match result {
            Ok(()) if quiet => {}
            Ok(()) => eprintln!("probecut: wrote {}", path.display()),
            Err(e) if frames.len() == 1 && resolved.missing.is_empty() => return Err(e),
            Err(e) => errors.push((f.frame, with_hint(&e.to_string(), e.remedy()))),
        }
    }
    let failed = errors;
    let named = frames.len() as u64 + resolved.missing.count;
    Ok(print_failures(&failed, &resolved.missing, named))
}

pub(crate) fn preview(args: PreviewArgs) -> Result<ExitCode, probecut::Error> {
    use probecut::picture::preview::{preview, PreviewSettings};
    if let Some(ev) = args.exposure {
        if !ev.is_finite() {
            return Err(probecut::Error::Settings(format!(
                "--exposure {ev}: give a finite number of stops"
            )));
        }
    }
    check_count("--lights", args.lights)?;
    if let Some(w) = args.width {
        if !(16..=16384).contains(&w) {
            return Err(probecut::Error::Settings(format!(
                "--width {w}: give 16 to 16384 pixels"
            )));
        }
    }
    let tracks = tracks_file(args.tracks.as_deref())?;
    let settings = cut_settings(args.lights, args.source.place, args.source.split)?;
    // Refined lights have cells, not rectangles.
    let refine_cells = match &tracks {
        Some(any) => any.file.settings.refine.is_some(),
        None => args.source.refine > 0,
    };
    let mut workspace = probecut::cut::Workspace::default();
    let recorded = tracks.as_ref().zip(args.tracks.as_deref());
    pictures(
        &args.source,
        recorded,
        &args.output,
        "preview",
        args.quiet,
        |f, loaded, path| {
            let (lights, ids) = match recorded {
                Some((file, file_path)) => file_lights(file, file_path, f, loaded)?,
                None => {
                    let cut = workspace.cut(&loaded.probe, &settings).lights;
                    (
                        refine_no_worse(&loaded.probe, cut, args.source.refine),
                        None,
                    )
                }
            };
            let picture = PreviewSettings {
                width: args.width.unwrap_or((loaded.probe.width() as u32).max(512)),
                exposure: args.exposure.map(|ev| 2f64.powf(ev)),
                axes: args.axes,
                cells: refine_cells,
            };
            let (img, _) = preview(&loaded.probe, &lights, ids.as_deref(), &picture);
            probecut::picture::save_png(&img, path)
        },
    )
}

pub(crate) fn render(args: RenderArgs) -> Result<ExitCode, probecut::Error> {
    if args.lights.is_empty() {
        return Err(probecut::Error::Settings(
            "--lights: give at least one count".into(),
        ));
    }
    for &n in &args.lights {
        check_count("--lights", n)?;
    }
    if !(8..=2048).contains(&args.size) {
        return Err(probecut::Error::Settings(format!(
            "--size {}: give 8 to 2048 pixels",
            args.size
        )));
    }
    let settings: Vec<probecut::cut::CutSettings> = args
        .lights
        .iter()
        .map(|&n| cut_settings(n, args.source.place, args.source.split))
        .collect::<Result<_, _>>()?;
    let tracks = tracks_file(args.tracks.as_deref())?;
    let recorded = tracks.as_ref().zip(args.tracks.as_deref());
    let mut workspace = probecut::cut::Workspace::default();
    pictures(
        &args.source,
        recorded,
        &args.output,
        "render",
        args.quiet,
        |f, loaded, path| {
            let sets: Vec<(usize, Vec<probecut::cut::Light>)> = match recorded {
                Some((file, file_path)) => {
                    let (lights, _) = file_lights(file, file_path, f, loaded)?;
                    vec![(lights.len(), lights)]
                }
                None => settings
                    .iter()
                    .map(|s| {
                        let cut = workspace.cut(&loaded.probe, s).lights;
                        (
                            s.lights(),
                            refine_no_worse(&loaded.probe, cut, args.source.refine),
                        )
                    })
                    .collect(),
            };
            let (img, errors) = probecut::picture::render::render(&loaded.probe, &sets, args.size);
            for e in errors.iter().filter(|_| !args.quiet) {
                eprintln!(
                    "probecut: {} lights: diffuse RMS {:.3}%, glossy RMS {:.2}%",
                    e.lights,
                    e.diffuse_rms * 100.0,
                    e.glossy_rms * 100.0
                );
            }
            probecut::picture::save_png(&img, path)
        },
    )
}
