//! `probecut extract`: cut every frame of a sequence.

use super::args::*;
use probecut::cut::adaptive::Budget;
use probecut::io::frame::ReadOptions;
use probecut::io::output::OutputFormat;
use probecut::io::sequence;
use probecut::pipeline::{self, CutMode, ExtractOptions};
use probecut::temporal::smooth::SmoothSettings;
use std::process::ExitCode;

#[derive(clap::Args)]
pub(crate) struct ExtractArgs {
    #[command(flatten)]
    pub(crate) input: InputArgs,
    /// Lights per frame (any count, not only powers of two)
    #[arg(short = 'n', long, default_value_t = 64, allow_negative_numbers = true, value_parser = count)]
    pub(crate) lights: usize,
    /// Where each light sits in its region
    #[arg(long, value_enum, default_value_t = Placement::Centroid)]
    pub(crate) place: Placement,
    /// How regions are cut: variance minimisation (more accurate for the same count on 28
    /// of 30 probe × count cases measured), or Debevec's median cut (the paper's, 2–9× faster
    /// to cut); the same for a frame alone and in its shot
    #[arg(long, value_enum, default_value_t = Split::Variance)]
    pub(crate) split: Split,
    /// Refine each frame's cut with up to K Lloyd iterations (each light moved to the energy
    /// centroid of the pixels nearest it), kept where it lowers the error; per-frame cuts only
    #[arg(long, value_name = "K", default_value_t = 0, allow_negative_numbers = true, value_parser = refine_count)]
    pub(crate) refine: usize,
    /// Per frame, the fewest lights whose diffuse RMS error is at most this (1% or 0.01);
    /// --lights is then ignored. On a coherent variance cut (a sequence's default) the
    /// count follows the lighting without popping: a light is born by splitting one region, and dies by
    /// merging two only when the frame meets 0.8 × the bound without it
    #[arg(long, value_name = "ERROR", allow_hyphen_values = true)]
    pub(crate) max_error: Option<String>,
    /// The most lights --max-error may use per frame
    #[arg(long, default_value_t = 1024, allow_negative_numbers = true, value_parser = count)]
    pub(crate) max_lights: usize,
    /// No light holds less than this share of its frame's energy (0.1% or 0.001): such
    /// lights merge into their nearest neighbour. On a coherent cut the tree keeps every
    /// region, and a light merged away in the last frame needs 1.25× the share to return
    #[arg(long, value_name = "SHARE", allow_hyphen_values = true)]
    pub(crate) min_share: Option<String>,
    #[command(flatten)]
    pub(crate) out: OutputArgs,
    #[command(flatten)]
    pub(crate) read: ReadArgs,
    /// NaN and infinite pixels: refuse the frame, or count them as black
    #[arg(long, value_enum, default_value_t = NonFinite::Error)]
    pub(crate) nonfinite: NonFinite,
    /// Refuse frames whose header declares more pixels than this (checked before decoding)
    #[arg(long, default_value_t = 1 << 28, allow_negative_numbers = true, value_parser = pixels)]
    pub(crate) max_pixels: u64,
    /// Worker threads (default: one per core; at most 4 × the cores); the output is identical
    /// for any count
    #[arg(long, allow_negative_numbers = true, value_parser = threads)]
    pub(crate) threads: Option<usize>,
    /// No progress bar
    #[arg(short, long)]
    pub(crate) quiet: bool,
    /// Temporally coherent cut, the default for a sequence (more than one frame, a
    /// --frames range, or --warmup): the split tree kept from frame to frame (axes and
    /// positions with hysteresis, the seam turning with the lighting, sub-pixel split
    /// positions), so lights move continuously; frames are cut in order. Either split keeps
    /// its per-frame greedy tree, with exactly N lights: the variance split (the default
    /// here) with the variance cut's accuracy; with `--split median` a small sun (pixels
    /// holding about a light's share of the energy) is cut out with lights of its own
    #[arg(long, conflicts_with = "independent")]
    pub(crate) coherent: bool,
    /// Cut every frame on its own, in parallel (the default for a single frame and with
    /// --refine): each frame cut alone, with no state from frame to frame
    #[arg(long)]
    pub(crate) independent: bool,
    /// Cut the K frames before the first (by frame number, those that exist) without
    /// writing them, so that a coherent chunk of a farm job starts from a settled tree
    #[arg(long, value_name = "K", default_value_t = 0, allow_negative_numbers = true, value_parser = warmup_count)]
    pub(crate) warmup: usize,
    /// Also give every light a track id (as `probecut track`)
    #[arg(long)]
    pub(crate) track: bool,
    #[command(flatten)]
    pub(crate) matching: MatchArgs,
    /// Also smooth along the tracks, reading the frames a second time for their energy (as
    /// `probecut smooth --frames`; implies --track)
    #[arg(long)]
    pub(crate) smooth: bool,
    /// Key lights plus a residual: each frame's compact bright sources (pixels holding about
    /// a light's share E/N of the energy or more, with their halo) become the lights, and
    /// the rest of the frame is kept as a residual image (dome) or its SH9 irradiance (sh9);
    /// lights + residual = the frame. Per frame; -n sets the share
    #[arg(long, value_enum, value_name = "KIND")]
    pub(crate) residual: Option<ResidualArg>,
    /// Smoothing window radius in frames
    #[arg(long, default_value_t = probecut::temporal::smooth::DEFAULT_RADIUS, allow_negative_numbers = true, value_parser = radius)]
    pub(crate) radius: usize,
}

/// Says on stderr when `--threads` is above what a run starts
/// ([`pipeline::most_threads`], which caps it).
fn capped_threads(n: usize) -> usize {
    let most = pipeline::most_threads();
    if n > most {
        eprintln!(
            "probecut: --threads {n}: using {most} (4 × the {} cores available)",
            most / 4
        );
    }
    n
}

/// Says on stderr which frames' estimated error is above `--max-error` (they hit
/// `--max-lights`, or have no more pixels with energy): the bound was not reached there.
/// Each frame's `error_estimate` in the lights file holds the figure.
fn warn_missed_bound(file: &probecut::LightsFile, bound: f64, max_lights: usize) {
    let missed = file.over_error(bound);
    let Some(&(frame, worst)) = missed.iter().max_by(|a, b| a.1.total_cmp(&b.1)) else {
        return;
    };
    eprintln!(
        "probecut: warning: {} of {} frames miss --max-error {:.3}% (at most {max_lights} \
         lights): the worst, frame {frame}, is at {:.3}%; raise --max-lights or the bound \
         (each frame's error_estimate is in the output)",
        missed.len(),
        file.frames.len(),
        100.0 * bound,
        100.0 * worst
    );
}

pub(crate) fn extract(args: ExtractArgs) -> Result<ExitCode, probecut::Error> {
    let format = args.out.format()?;
    let (range, resolved) = args.input.resolve()?;
    let frames = resolved.frames;
    if range.is_none() {
        let gaps = sequence::gaps(&frames);
        if !gaps.is_empty() {
            eprintln!(
                "probecut: warning: the sequence has gaps: {gaps} (give --frames to treat them as failures)"
            );
        }
    }
    let warmup = match (args.warmup, frames.first()) {
        (0, _) | (_, None) => Vec::new(),
        (k, Some(first)) => {
            let found = sequence::warmup_frames(&args.input.inputs, first.frame, k);
            if found.is_empty() {
                eprintln!(
                    "probecut: --warmup {k}: no frame before {} among the inputs (give a \
                     pattern or a directory, not files, for warm-up frames); cutting cold",
                    first.frame
                );
            }
            found
        }
    };
    if let Some(out) = &args.out.output {
        probecut::io::check_output(out, frames.iter().chain(&warmup).map(|f| f.path.as_path()))?;
    }
    let coherent = args.coherent
        || (!args.independent
            && CutMode::default_for(
                frames.len(),
                range.is_some(),
                args.warmup,
                args.refine,
                args.residual.is_some(),
            ) == CutMode::Coherent);
    let residual = match args.residual {
        None => None,
        Some(ResidualArg::Sh9) => Some(pipeline::Residual::Sh9),
        Some(ResidualArg::Dome) => {
            let out = args
                .out
                .output
                .as_deref()
                .filter(|o| o.as_os_str() != "-")
                .ok_or_else(|| {
                    probecut::Error::Settings(
                        "--residual dome needs -o FILE: the residual images are written beside it"
                            .into(),
                    )
                })?;
            let dir = out
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .unwrap_or(std::path::Path::new("."))
                .to_path_buf();
            let stem = out
                .file_stem()
                .map_or_else(|| "lights".into(), |s| s.to_string_lossy().into_owned());
            let prefix = format!("{stem}.residual");
            let domes: Vec<std::path::PathBuf> = frames
                .iter()
                .map(|f| dir.join(pipeline::Residual::dome_name(&prefix, f.frame)))
                .collect();
            let domes: Vec<&std::path::Path> = domes.iter().map(|p| p.as_path()).collect();
            probecut::io::check_outputs(&domes, frames.iter().map(|f| f.path.as_path()))?;
            Some(pipeline::Residual::Dome { dir, prefix })
        }
    };
    if args.warmup > 0 && !coherent {
        eprintln!("probecut: --warmup has no effect on per-frame cuts (they carry no state)");
    }
    let options = ExtractOptions {
        warmup,
        cut: cut_settings(args.lights, args.place, args.split)?,
        refine: args.refine,
        read: ReadOptions {
            max_pixels: args.max_pixels,
            ..args.read.options()?
        },
        nonfinite: args.nonfinite,
        threads: args.threads.map(capped_threads),
        mode: if coherent {
            CutMode::Coherent
        } else {
            CutMode::PerFrame
        },
        budget: Budget::new(
            args.max_error
                .as_deref()
                .map(|t| parse_fraction("--max-error", t))
                .transpose()?,
            args.max_lights,
            args.min_share
                .as_deref()
                .map(|t| parse_fraction("--min-share", t))
                .transpose()?,
        )
        .map_err(|e| flagged("--max-error, --max-lights or --min-share", e))?,
        residual,
    };
    let matching = args.matching.settings()?;
    let started = std::time::Instant::now();
    let pb = progress_bar(frames.len(), args.quiet);
    let file = pipeline::extract(&frames, &options, &|| pb.inc(1));
    pb.finish_and_clear();
    let mut file = file?;
    if let Some(bound) = options.budget.max_error {
        warn_missed_bound(&file, bound, options.budget.max_lights);
    }
    let usda_needs_tracks = matches!(format, OutputFormat::Usda(_)) && file.frames.len() > 1;
    if usda_needs_tracks && !(args.track || args.smooth) {
        eprintln!("probecut: --format usda on a sequence: tracking the lights (one DistantLight per track)");
    }
    if args.track || args.smooth || usda_needs_tracks {
        pipeline::track(&mut file, &matching)?;
    }
    if args.smooth {
        // The frames are at hand: their own energy goes into the smoothed lights.
        let settings = SmoothSettings {
            radius: args.radius,
        };
        let pb = progress_bar(file.frames.len(), args.quiet);
        let smoothed = pipeline::smooth_with_frames(
            &mut file,
            &settings,
            &frames,
            &options.read,
            options.nonfinite,
            &|| pb.inc(1),
        );
        pb.finish_and_clear();
        smoothed?;
    }
    file.missing = resolved.missing;
    let failed: Vec<(i64, String)> = file
        .failed
        .iter()
        .map(|f| (f.frame, with_hint(&f.error, f.remedy)))
        .collect();
    let named = frames.len() as u64 + file.missing.count;
    if file.frames.is_empty() {
        // Nothing usable: an old output stays as it was. One input that failed is its error,
        // not "frame 0 failed".
        let to = args
            .out
            .output
            .as_ref()
            .map_or_else(String::new, |out| format!(" to {}", out.display()));
        if let ([(_, error)], 1) = (failed.as_slice(), named) {
            return Err(probecut::Error::Sequence(format!(
                "{error}; nothing was written{to}"
            )));
        }
        print_failures(&failed, &file.missing, named);
        return Err(probecut::Error::Sequence(format!(
            "no frame could be cut, so nothing was written{to}"
        )));
    }
    file.save(args.out.output.as_deref(), format)?;
    let code = print_failures(&failed, &file.missing, named);
    if !args.quiet {
        eprintln!(
            "probecut: {}",
            summary(&file, options.budget.max_error, started.elapsed())
        );
    }
    Ok(code)
}

/// What a run did, in one line: frames cut, failed and missing; lights per frame (min–max);
/// the cut; under an error bound the worst error reached; the time taken.
fn summary(
    file: &probecut::io::lights_file::LightsFile,
    bound: Option<f64>,
    took: std::time::Duration,
) -> String {
    let (least, most) = file.light_counts();
    let lights = if file.frames.len() == 1 {
        format!("{most} lights")
    } else if least == most {
        format!("{most} lights each")
    } else {
        format!("{least}–{most} lights a frame")
    };
    let s = &file.settings;
    let cut = format!(
        "{} cut, {} split",
        if s.coherent { "coherent" } else { "per-frame" },
        format!("{:?}", s.split).to_lowercase()
    );
    let error = match bound {
        Some(b) => {
            let worst = file
                .frames
                .iter()
                .filter_map(|f| f.error_estimate)
                .fold(0.0f64, f64::max);
            format!(", worst error {:.3}% (bound {}%)", 100.0 * worst, 100.0 * b)
        }
        None => String::new(),
    };
    format!(
        "cut {} frame{} ({} failed, {} missing) into {lights}, {cut}{error}, in {:.2} s",
        file.frames.len(),
        if file.frames.len() == 1 { "" } else { "s" },
        file.failed.len(),
        file.missing.count,
        took.as_secs_f64()
    )
}
