//! What several commands share: how frames are read, where output goes, how lights are
//! matched, the checks on option values, and how failures are printed.

use clap::ValueEnum;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use probecut::colour::{self, Weights};
use probecut::cut::CutSettings;
// The library's enums are the option values (clap's ValueEnum, the `cli` feature).
pub(crate) use probecut::cut::{Placement, Split};
use probecut::io::frame::ReadOptions;
use probecut::io::lights_file::LightsFile;
use probecut::io::output::OutputFormat;
use probecut::io::sequence::{self};
use probecut::io::usda::UsdOptions;
pub(crate) use probecut::mapping::Mapping;
use probecut::measure::flicker::ExactFrame;
use probecut::pipeline::{self};
pub(crate) use probecut::probe::NonFinite;
use probecut::temporal::track::MatchSettings;
use std::path::PathBuf;
use std::process::ExitCode;

/// The frames a command reads: every command that reads frames takes them so.
#[derive(clap::Args)]
pub(crate) struct InputArgs {
    /// A probe, a pattern ('probe.####.exr', 'probe.%04d.exr'), a directory, or files
    #[arg(required = true)]
    pub(crate) inputs: Vec<String>,
    /// Frames to read: A-B, A-B:step or A-Bxstep, comma-separated (1001-1048x2,1100);
    /// frames of the list that have no file are reported
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    pub(crate) frames: Option<String>,
}

impl InputArgs {
    /// The frame list given, and the frames the inputs name (with those it lacks).
    pub(crate) fn resolve(
        &self,
    ) -> Result<(Option<sequence::FrameSet>, sequence::Resolved), probecut::Error> {
        let range = self
            .frames
            .as_deref()
            .map(sequence::FrameSet::parse)
            .transpose()?;
        let resolved = sequence::resolve(&self.inputs, range.as_ref())?;
        Ok((range, resolved))
    }
}

#[derive(clap::Args)]
pub(crate) struct PictureInputs {
    #[command(flatten)]
    pub(crate) input: InputArgs,
    /// How regions are cut (variance minimisation, or Debevec's median cut), as `extract`
    #[arg(long, value_enum, default_value_t = Split::Variance)]
    pub(crate) split: Split,
    /// Where each light sits in its region
    #[arg(long, value_enum, default_value_t = Placement::Centroid)]
    pub(crate) place: Placement,
    /// Refine the cut with up to K Lloyd iterations (each light to its cell's energy centroid)
    #[arg(long, value_name = "K", default_value_t = 0, allow_negative_numbers = true, value_parser = refine_count)]
    pub(crate) refine: usize,
    #[command(flatten)]
    pub(crate) read: ReadArgs,
    /// NaN and infinite pixels: refuse the frame, or count them as black
    #[arg(long, value_enum, default_value_t = NonFinite::Error)]
    pub(crate) nonfinite: NonFinite,
}

#[derive(clap::Args, Clone)]
pub(crate) struct MatchArgs {
    /// Largest angle (degrees) a light may move and keep its track [default: √(4π/N) rad]
    #[arg(long, value_name = "DEGREES", allow_negative_numbers = true, value_parser = gate_degrees)]
    pub(crate) gate: Option<f64>,
    /// Weight λ of |Δ ln E| in the matching cost x + x² + λ|Δ ln E|, x = θ/gate
    #[arg(long, default_value_t = 0.25, allow_negative_numbers = true, value_parser = non_negative)]
    pub(crate) energy_weight: f64,
}

impl MatchArgs {
    pub(crate) fn settings(&self) -> Result<MatchSettings, probecut::Error> {
        MatchSettings::new(self.gate, self.energy_weight)
            .map_err(|e| flagged("--gate or --energy-weight", e))
    }
}

#[derive(clap::Args)]
pub(crate) struct SourceArgs {
    /// The source frames (pattern, directory or files), for the exact comparisons
    #[arg(long, value_name = "INPUT", num_args = 1..)]
    pub(crate) frames: Vec<String>,
    #[command(flatten)]
    pub(crate) read: ReadArgs,
    /// NaN and infinite pixels of the source frames
    #[arg(long, value_enum, default_value_t = NonFinite::Error)]
    pub(crate) nonfinite: NonFinite,
    /// No progress bar
    #[arg(short, long)]
    pub(crate) quiet: bool,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum ResidualArg {
    /// A lat-long OpenEXR per frame beside the output (OUT.residual.FRAME.exr), and in a
    /// USD layer a DomeLight textured with it
    Dome,
    /// Its nine SH irradiance coefficients per frame, in the lights file
    Sh9,
}

/// How frames are read: layer, mapping, orientation and colour.
#[derive(clap::Args, Clone)]
pub(crate) struct ReadArgs {
    /// EXR layer to read (channels NAME.R/G/B, or the part named NAME)
    #[arg(long, value_name = "NAME")]
    pub(crate) layer: Option<String>,
    /// How pixels map to directions [default: the EXR envmap attribute, else latlong].
    /// Angular and mirror-ball probes are square and are resampled to lat-long
    #[arg(long, value_enum)]
    pub(crate) mapping: Option<Mapping>,
    /// Turn the input by this many degrees about +Y (positive turns +Z towards +X)
    /// [default: 0, or what the lights file records where one is given]
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub(crate) yaw: Option<f64>,
    /// RGB primaries of the input, overriding an EXR chromaticities attribute: the
    /// luminance weights are the Y row of their RGB→XYZ matrix
    #[arg(long, value_enum, conflicts_with = "luminance_weights")]
    pub(crate) primaries: Option<PrimariesArg>,
    /// Luminance weights R,G,B, overriding the primaries [default: from the EXR
    /// chromaticities, else the paper's 0.2125,0.7154,0.0721]
    #[arg(long, value_name = "R,G,B", allow_hyphen_values = true)]
    pub(crate) luminance_weights: Option<String>,
    /// Memory budget for the frames in flight (e.g. 8G, 512M). A frame whose decoded
    /// pixels and tables would not fit fails alone, before it is decoded; frames that fit
    /// wait for room [default: 3/4 of the physical memory or of `ulimit -v`, if lower]
    #[arg(long, value_name = "SIZE", allow_hyphen_values = true)]
    pub(crate) max_memory: Option<String>,
}

impl ReadArgs {
    pub(crate) fn options(&self) -> Result<ReadOptions, probecut::Error> {
        let yaw = self.yaw.unwrap_or(0.0);
        if !yaw.is_finite() {
            return Err(probecut::Error::Settings(format!(
                "--yaw {yaw}: give a finite angle in degrees"
            )));
        }
        let weights = match (&self.luminance_weights, self.primaries) {
            (Some(w), _) => Weights::Fixed(
                colour::parse_weights(w)
                    .map_err(|e| probecut::Error::Settings(format!("--luminance-weights: {e}")))?,
            ),
            (None, Some(p)) => Weights::Primaries(p.primaries()),
            (None, None) => Weights::FromFile,
        };
        let defaults = ReadOptions::default();
        let max_memory = match &self.max_memory {
            Some(t) => probecut::io::memory::parse_bytes(t)
                .map_err(|e| probecut::Error::Settings(format!("--max-memory {e}")))?,
            None => defaults.max_memory,
        };
        Ok(ReadOptions {
            layer: self.layer.clone(),
            mapping: self.mapping,
            yaw_degrees: yaw,
            weights,
            max_memory,
            ..defaults
        })
    }

    /// The read options for the source frames of the lights file at `path`: the layer,
    /// mapping, yaw and luminance weights it records, unless a flag gives the same; a flag
    /// that contradicts the record is refused (the frames would be read otherwise than
    /// they were cut, and every comparison would be wrong).
    pub(crate) fn options_for(
        &self,
        file: &LightsFile,
        path: &std::path::Path,
    ) -> Result<ReadOptions, probecut::Error> {
        let read = self.options()?;
        let s = &file.settings;
        let refuse = |flag: &str, given: String, recorded: String| probecut::Error::Input {
            path: path.to_path_buf(),
            message: format!(
                "was cut with {recorded}, but {flag} {given} was given: the frames would be read \
                 otherwise than they were cut; drop {flag} (the recorded setting is used)"
            ),
        };
        if let Some(layer) = self.layer.as_ref().filter(|l| Some(*l) != s.layer.as_ref()) {
            return Err(refuse(
                "--layer",
                layer.clone(),
                s.layer
                    .as_ref()
                    .map_or_else(|| "the first RGB layer".into(), |l| format!("--layer {l}")),
            ));
        }
        if let Some(m) = self.mapping {
            if Some(m) != s.mapping {
                return Err(refuse(
                    "--mapping",
                    m.name().into(),
                    s.mapping.map_or_else(
                        || "each file's own mapping".into(),
                        |r| format!("--mapping {}", r.name()),
                    ),
                ));
            }
        }
        if let Some(yaw) = self.yaw {
            if yaw != s.yaw_degrees {
                return Err(refuse(
                    "--yaw",
                    yaw.to_string(),
                    format!("--yaw {}", s.yaw_degrees),
                ));
            }
        }
        // The weights the frames were cut with, when they all had the same.
        let recorded = file.frames.first().map(|f| f.luminance);
        let same = recorded.filter(|w| file.frames.iter().all(|f| f.luminance == *w));
        let given = self.luminance_weights.is_some() || self.primaries.is_some();
        match same {
            Some(w) if given => {
                let g = read
                    .weights
                    .resolve(None)
                    .map_err(probecut::Error::Settings)?;
                let close = g
                    .iter()
                    .zip(&w)
                    .all(|(a, b)| (a - b).abs() <= 1e-12 * (a.abs() + b.abs()));
                if !close {
                    return Err(refuse(
                        "--luminance-weights/--primaries",
                        format!("{g:?}"),
                        format!("luminance weights {w:?}"),
                    ));
                }
            }
            None if given => {
                return Err(refuse(
                    "--luminance-weights/--primaries",
                    "weights".into(),
                    "each file's own luminance weights".into(),
                ))
            }
            _ => {}
        }
        Ok(file.read_options(read))
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum PrimariesArg {
    Rec709,
    Srgb,
    Rec2020,
    Acescg,
    Aces2065,
}

impl PrimariesArg {
    pub(crate) fn primaries(self) -> colour::Primaries {
        match self {
            PrimariesArg::Rec709 | PrimariesArg::Srgb => colour::REC709,
            PrimariesArg::Rec2020 => colour::REC2020,
            PrimariesArg::Acescg => colour::ACESCG,
            PrimariesArg::Aces2065 => colour::ACES2065,
        }
    }
}

/// Where and how a lights file is written.
#[derive(clap::Args)]
pub(crate) struct OutputArgs {
    /// Output file (written atomically); its extension picks the format (.json, .csv,
    /// .usda). Stdout (JSON) when absent
    #[arg(short = 'o', long)]
    pub(crate) output: Option<PathBuf>,
    /// Output format, overriding the extension of -o
    #[arg(long, value_enum)]
    pub(crate) format: Option<FormatArg>,
    /// Frames per second of a USD layer (timeCodesPerSecond and framesPerSecond)
    #[arg(long, default_value_t = 24.0, allow_negative_numbers = true)]
    pub(crate) fps: f64,
}

impl OutputArgs {
    /// The format: --format, else the extension of -o, else JSON.
    pub(crate) fn format(&self) -> Result<OutputFormat, probecut::Error> {
        if !(self.fps > 0.0 && self.fps.is_finite()) {
            return Err(probecut::Error::Settings(format!(
                "--fps {}: give a positive number of frames per second",
                self.fps
            )));
        }
        let usd = UsdOptions { fps: self.fps };
        Ok(match self.format {
            Some(FormatArg::Json) => OutputFormat::Json,
            Some(FormatArg::Csv) => OutputFormat::Csv,
            Some(FormatArg::Usda) => OutputFormat::Usda(usd),
            None => match &self.output {
                Some(p) => OutputFormat::from_extension(p, usd)?.unwrap_or(OutputFormat::Json),
                None => OutputFormat::Json,
            },
        })
    }
}

#[derive(Clone, Copy, PartialEq, ValueEnum)]
pub(crate) enum FormatArg {
    Json,
    Csv,
    /// A USD text layer: one DistantLight per track, animated per frame
    Usda,
}

pub(crate) fn progress_bar(len: usize, quiet: bool) -> ProgressBar {
    if quiet || len < 2 {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::with_draw_target(Some(len as u64), ProgressDrawTarget::stderr());
    if let Ok(style) =
        ProgressStyle::with_template("{bar:40} {pos}/{len} frames  {per_sec}  eta {eta}")
    {
        pb.set_style(style);
    }
    pb
}

/// An error's message, with the flag that would change its outcome when there is one.
pub(crate) fn with_hint(message: &str, remedy: Option<probecut::error::Remedy>) -> String {
    use probecut::error::Remedy;
    let hint = match remedy {
        None => return message.to_string(),
        Some(Remedy::PixelLimit) => "raise --max-pixels if the file is genuine",
        Some(Remedy::MemoryBudget) => "give --max-memory if the machine has more",
        Some(Remedy::NonFiniteAsBlack) => "pass --nonfinite zero to treat them as black",
        Some(Remedy::Luminance) => "give --primaries or --luminance-weights",
        Some(Remedy::Mapping) => "give --mapping if the file's own is wrong",
        Some(Remedy::SmallerGate) => "give a smaller --gate",
        Some(Remedy::DiscMapping) => {
            "a square image is an angular map or a mirror ball: give --mapping angular or \
             --mapping mirrorball"
        }
    };
    format!("{message}; {hint}")
}

/// Prints the frames that failed (the first [`SHOWN_FAILURES`] with their errors) and the
/// frames that have no file, and gives the exit status: 0 when there are none, else 1.
pub(crate) fn print_failures(
    failed: &[(i64, String)],
    missing: &sequence::Missing,
    named: u64,
) -> ExitCode {
    for (frame, error) in failed.iter().take(SHOWN_FAILURES) {
        eprintln!("probecut: frame {frame} failed: {error}");
    }
    if failed.len() > SHOWN_FAILURES {
        eprintln!(
            "probecut: … and {} more failures (every one is listed in the output's \"failed\")",
            failed.len() - SHOWN_FAILURES
        );
    }
    if !missing.is_empty() {
        eprintln!("probecut: {missing} of the {named} named have no file");
    }
    if failed.is_empty() && missing.is_empty() {
        return ExitCode::SUCCESS;
    }
    if !failed.is_empty() {
        let numbers: Vec<i64> = failed.iter().map(|f| f.0).collect();
        let shown = list(&numbers[..numbers.len().min(SHOWN_FAILURES)]);
        let more = if numbers.len() > SHOWN_FAILURES {
            ", …"
        } else {
            ""
        };
        eprintln!(
            "probecut: {} of {named} frames failed: {shown}{more}",
            failed.len()
        );
    }
    ExitCode::from(1)
}

/// How many failed frames are printed one per line; the rest are counted.
pub(crate) const SHOWN_FAILURES: usize = 20;

/// The exact values of the lights file's frames, when source frames are given.
pub(crate) fn exact_for(
    file: &LightsFile,
    path: &std::path::Path,
    sources: &SourceArgs,
) -> Result<Option<Vec<ExactFrame>>, probecut::Error> {
    if sources.frames.is_empty() {
        return Ok(None);
    }
    let found = sequence::resolve(&sources.frames, None)?.frames;
    let read = sources.read.options_for(file, path)?;
    let pb = progress_bar(file.frames.len(), sources.quiet);
    let exact = pipeline::exact_frames(file, &found, &read, sources.nonfinite, &|| pb.inc(1));
    pb.finish_and_clear();
    exact.map(Some)
}

/// The most lights any command makes per frame: more than the pixels of a 2K frame; beyond
/// it a count is surely a typo, and would only exhaust memory.
pub(crate) use probecut::cut::MAX_LIGHTS;

/// Checks a light count given to option `name`: 1 ≤ n ≤ [`MAX_LIGHTS`].
pub(crate) fn check_count(name: &str, n: usize) -> Result<(), probecut::Error> {
    probecut::cut::check_count("light count", n)
        .map(|_| ())
        .map_err(|e| flagged(name, e))
}

/// A library error about a setting, with the option that gave it.
pub(crate) fn flagged(name: &str, e: probecut::Error) -> probecut::Error {
    match e {
        probecut::Error::Settings(m) => probecut::Error::Settings(format!("{name}: {m}")),
        other => other,
    }
}

/// A whole number from `low` to `high`, as an option's value.
pub(crate) fn whole(text: &str, low: u64, high: u64) -> Result<u64, String> {
    match text.trim().parse::<i128>() {
        Ok(n) if n >= low as i128 && n <= high as i128 => Ok(n as u64),
        Ok(_) => Err(format!("must be a whole number from {low} to {high}")),
        Err(_) => Err(format!(
            "{text:?} is not a whole number (from {low} to {high})"
        )),
    }
}

/// Warm-up frames: 0 to 1000000.
pub(crate) fn warmup_count(text: &str) -> Result<usize, String> {
    whole(text, 0, 1_000_000).map(|n| n as usize)
}

/// Lloyd iterations: 0 to 1000.
pub(crate) fn refine_count(text: &str) -> Result<usize, String> {
    whole(text, 0, 1000).map(|n| n as usize)
}

/// A light count: 1 to [`MAX_LIGHTS`].
pub(crate) fn count(text: &str) -> Result<usize, String> {
    whole(text, 1, MAX_LIGHTS as u64).map(|n| n as usize)
}

/// A small positive count (repeats).
pub(crate) fn small_count(text: &str) -> Result<usize, String> {
    whole(text, 1, 10_000).map(|n| n as usize)
}

/// A small positive count (seeds).
pub(crate) fn small_count_u64(text: &str) -> Result<u64, String> {
    whole(text, 1, 10_000)
}

/// Worker threads: 1 to 4096.
pub(crate) fn threads(text: &str) -> Result<usize, String> {
    whole(text, 1, 4096).map(|n| n as usize)
}

/// A smoothing radius in frames: 0 to 100000.
pub(crate) fn radius(text: &str) -> Result<usize, String> {
    whole(text, 0, 100_000).map(|n| n as usize)
}

/// A pixel limit: at least 1, at most 2^40.
pub(crate) fn pixels(text: &str) -> Result<u64, String> {
    whole(text, 1, 1 << 40)
}

/// A finite number ≥ 0.
pub(crate) fn non_negative(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        Ok(_) => Err("must be a finite number ≥ 0".into()),
        Err(_) => Err(format!("{text:?} is not a number")),
    }
}

/// A gate angle in degrees: above 0, at most 180.
pub(crate) fn gate_degrees(text: &str) -> Result<f64, String> {
    match non_negative(text) {
        Ok(v) if v > 0.0 && v <= 180.0 => Ok(v),
        _ => Err("must be an angle in degrees above 0 and at most 180".into()),
    }
}

/// A percentage (5%) or a fraction (0.05), finite and ≥ 0, for the option `name`.
pub(crate) fn parse_fraction(name: &str, t: &str) -> Result<f64, probecut::Error> {
    let bad = || {
        probecut::Error::Settings(format!(
            "{name} {t:?}: give a percentage like 5% or a fraction like 0.05"
        ))
    };
    let v = match t.strip_suffix('%') {
        Some(p) => p.trim().parse::<f64>().map_err(|_| bad())? / 100.0,
        None => t.trim().parse::<f64>().map_err(|_| bad())?,
    };
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(bad())
    }
}

pub(crate) fn cut_settings(
    lights: usize,
    placement: Placement,
    split: Split,
) -> Result<CutSettings, probecut::Error> {
    CutSettings::new(lights, placement, split).map_err(|e| flagged("--lights", e))
}

/// Frame numbers as a short list: 1001-1003, 1007.
pub(crate) fn list(frames: &[i64]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < frames.len() {
        let mut j = i;
        while j + 1 < frames.len() && frames[j + 1] == frames[j] + 1 {
            j += 1;
        }
        parts.push(if j > i {
            format!("{}-{}", frames[i], frames[j])
        } else {
            frames[i].to_string()
        });
        i = j + 1;
    }
    parts.join(", ")
}
