//! The probecut command line: parses arguments, calls the library, prints, sets the exit code.
//! Exit status: 0 success; 1 some frames failed (the others are still written); 2 unusable
//! input or arguments.

use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use probecut::colour::{self, Weights};
use probecut::cut::adaptive::Budget;
use probecut::cut::{CutSettings, Placement, Split};
use probecut::eval::{EvalSettings, Method};
use probecut::io::frame::ReadOptions;
use probecut::io::lights_file::{self, LightsFile};
use probecut::io::output::OutputFormat;
use probecut::io::sequence::{self, FrameSet};
use probecut::io::usda::UsdOptions;
use probecut::mapping::Mapping;
use probecut::measure::flicker::{self, ExactFrame};
use probecut::pipeline::{self, ExtractOptions};
use probecut::probe::NonFinite;
use probecut::report::{check, Report};
use probecut::temporal::smooth::SmoothSettings;
use probecut::temporal::track::MatchSettings;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "probecut",
    version,
    about = "Median-cut point lights for HDR light-probe sequences, stable over time",
    after_help = "Examples:\n  probecut extract 'shot/probe.####.exr' --lights 64 -o lights.json\n  probecut extract shot/ --frames 1001-1100 --lights 128 --format csv -o lights.csv\n  probecut extract probe.hdr --split variance --max-error 1% -o lights.json\n  probecut extract 'shot/probe.####.exr' --track --format usda -o lights.usda\n  probecut eval probe.exr --lights 4,16,64,256,1024 -o eval/\n  probecut preview probe.exr --lights 64 -o preview.png\n  probecut render probe.exr --lights 16,64,256 -o render.png"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Cut every frame of a lat-long HDR sequence into N lights of equal energy
    #[command(after_help = "Examples:\n  \
        probecut extract 'shot/probe.####.exr' --lights 64 -o lights.json\n  \
        probecut extract 'shot/probe.%04d.exr' --frames 1001-1100:2 -o lights.json\n  \
        probecut extract shot/ --frames 1001-1100 --lights 128 --format csv -o lights.csv\n  \
        probecut extract probe.hdr --lights 16            # one frame is a sequence of one\n  \
        probecut extract a.exr b.exr c.exr --layer diffuse --threads 2 -o lights.json\n  \
        probecut extract 'shot/probe.####.exr' --coherent --split variance --track -o tracks.json   # stable over time\n  \
        probecut extract probe.exr --split variance --max-error 1% --max-lights 256 -o lights.json\n  \
        probecut extract 'shot/probe.####.exr' --track --format usda -o lights.usda\n\n\
        Frames that cannot be read are listed under \"failed\" in the output and on stderr;\n\
        the others are still written, and the exit status is 1.")]
    Extract(ExtractArgs),
    /// Give every light a track id: consecutive frames matched by optimal assignment
    #[command(after_help = "Examples:\n  \
        probecut track lights.json -o tracks.json\n  \
        probecut track lights.json --gate 10 --energy-weight 0.5 -o tracks.json")]
    Track(TrackArgs),
    /// Measure jitter and flicker of a tracked sequence: report.json + report.html
    #[command(after_help = "Examples:\n  \
        probecut report tracks.json -o report/\n  \
        probecut report tracks.json --frames 'shot/probe.####.exr' -o report/   # adds the exact comparisons")]
    Report(ReportArgs),
    /// Smooth lights along their tracks. With --frames: directions smoothed along the
    /// tracks seed each frame's lights, whose energy and position come from that frame
    /// (one Lloyd step). Without: only the file's own lights are blended, which lowers
    /// jitter but cannot promise anything against the true lighting
    #[command(after_help = "Examples:\n  \
        probecut smooth tracks.json --frames 'shot/probe.####.exr' -o smooth.json   # recommended; prints before/after\n  \
        probecut smooth tracks.json -o smooth.json   # no frames: blends the lights only")]
    Smooth(SmoothArgs),
    /// Compare a report with a baseline report and limits: exit 0 ok, 1 worse, 2 unusable
    #[command(after_help = "Examples:\n  \
        probecut check report/report.json --baseline baseline.json --tolerance 5%\n  \
        probecut check report/report.json --max-jitter 1.0 --max-glossy-tv 1.5")]
    Check(CheckArgs),
    /// Join lights files of disjoint frame ranges (cut on several machines) into one
    #[command(after_help = "Example:\n  probecut merge part1.json part2.json -o all.json")]
    Merge(MergeArgs),
    /// Speed against error: every method and count timed and compared with exact integration
    #[command(after_help = "Examples:\n  \
        probecut eval probe.exr --lights 4,16,64,256,1024 -o eval/\n  \
        probecut eval a.exr b.hdr --methods median-centroid,variance --lights 64 -o eval/\n  \
        probecut eval 'shot/probe.####.exr' --frames 1001-1010:5 -o eval/\n\n\
        Writes eval.md (tables), eval.csv (every number) and eval.svg (diffuse error\n\
        against time, log-log). Times are medians on one thread, decode shown apart.")]
    Eval(EvalArgs),
    /// Draw a frame with its regions and lights (the paper's Fig. 1) as PNG
    #[command(after_help = "Examples:\n  \
        probecut preview probe.exr --lights 64 -o preview.png\n  \
        probecut preview 'shot/probe.####.exr' --lights 64 -o previews/   # one PNG per frame\n  \
        probecut preview 'shot/probe.####.exr' --tracks tracks.json -o previews/   # coloured by track\n\n\
        A disc's area is its light's share of the frame's energy (x 1/20 of the picture).")]
    Preview(PreviewArgs),
    /// Light a sphere with 16, 64, 256 lights beside the exact answer (the paper's Fig. 2)
    #[command(after_help = "Examples:\n  \
        probecut render probe.exr --lights 16,64,256 -o render.png\n  \
        probecut render 'shot/probe.####.exr' --frames 1001-1010 -o renders/   # one PNG per frame\n\n\
        Rows: diffuse sphere, its difference from exact, glossy sphere (Phong 32), its\n\
        difference; the RMS error is printed under each difference panel.")]
    Render(RenderArgs),
}

#[derive(clap::Args)]
struct PictureInputs {
    /// A probe, a pattern ('probe.####.exr'), a directory, or files
    #[arg(required = true)]
    inputs: Vec<String>,
    /// Frames of a sequence: A-B, A-B:step or A-Bxstep, comma-separated (1-10,20)
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    frames: Option<String>,
    /// How regions are cut
    #[arg(long, value_enum, default_value_t = SplitArg::Median)]
    split: SplitArg,
    /// Where each light sits in its region
    #[arg(long, value_enum, default_value_t = PlaceArg::Centroid)]
    place: PlaceArg,
    #[command(flatten)]
    read: ReadArgs,
    /// NaN and infinite pixels: refuse the frame, or count them as black
    #[arg(long, value_enum, default_value_t = NonFiniteArg::Error)]
    nonfinite: NonFiniteArg,
}

#[derive(clap::Args)]
struct PreviewArgs {
    #[command(flatten)]
    source: PictureInputs,
    /// Lights per frame
    #[arg(short = 'n', long, default_value_t = 64, allow_negative_numbers = true, value_parser = count)]
    lights: usize,
    /// Draw the lights of this tracked lights file (by frame number), coloured by track,
    /// instead of cutting
    #[arg(long)]
    tracks: Option<PathBuf>,
    /// Exposure in stops: radiance × 2^EV [default: the frame's log-average at 18% grey]
    #[arg(long, value_name = "EV", allow_negative_numbers = true)]
    exposure: Option<f64>,
    /// Picture width in pixels [default: the frame's, at least 512]
    #[arg(long)]
    width: Option<u32>,
    /// Mark the axes: +Z at the centre, +X a quarter in, +Y at the top
    #[arg(long)]
    axes: bool,
    /// Output PNG for one frame; a directory for several (preview.FRAME.png)
    #[arg(short = 'o', long, default_value = "preview.png")]
    output: PathBuf,
}

#[derive(clap::Args)]
struct RenderArgs {
    #[command(flatten)]
    source: PictureInputs,
    /// Light counts, one column each, comma separated
    #[arg(short = 'n', long, value_delimiter = ',', default_values_t = [16usize, 64, 256], allow_negative_numbers = true, value_parser = count)]
    lights: Vec<usize>,
    /// Sphere diameter in pixels
    #[arg(long, default_value_t = 128)]
    size: u32,
    /// Output PNG for one frame; a directory for several (render.FRAME.png)
    #[arg(short = 'o', long, default_value = "render.png")]
    output: PathBuf,
}

#[derive(clap::Args)]
struct EvalArgs {
    /// Probes: files, a pattern, or a directory (every frame is evaluated)
    #[arg(required = true)]
    inputs: Vec<String>,
    /// Frames of a sequence to evaluate: A-B, A-B:step or A-Bxstep, comma-separated
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    frames: Option<String>,
    /// Light counts, comma separated
    #[arg(short = 'n', long, value_delimiter = ',', default_values_t = [4usize, 16, 64, 256, 1024], allow_negative_numbers = true, value_parser = count)]
    lights: Vec<usize>,
    /// Methods, comma separated: median-centroid, median-center, variance, sh9, sampled
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "median-centroid,median-center,variance,sh9,sampled"
    )]
    methods: Vec<String>,
    /// Timed runs per measurement (the median is reported)
    #[arg(long, default_value_t = 7, allow_negative_numbers = true, value_parser = small_count)]
    repeats: usize,
    /// Seeds the sampled baseline's errors are averaged over
    #[arg(long, default_value_t = 16, allow_negative_numbers = true, value_parser = small_count_u64)]
    seeds: u64,
    /// Output directory for eval.md, eval.csv, eval.svg
    #[arg(short = 'o', long, default_value = "eval")]
    output: PathBuf,
    #[command(flatten)]
    read: ReadArgs,
    /// NaN and infinite pixels: refuse the frame, or count them as black
    #[arg(long, value_enum, default_value_t = NonFiniteArg::Error)]
    nonfinite: NonFiniteArg,
}

#[derive(clap::Args, Clone)]
struct MatchArgs {
    /// Largest angle (degrees) a light may move and keep its track [default: √(4π/N) rad]
    #[arg(long, value_name = "DEGREES", allow_negative_numbers = true, value_parser = gate_degrees)]
    gate: Option<f64>,
    /// Weight λ of |Δ ln E| in the matching cost x + x² + λ|Δ ln E|, x = θ/gate
    #[arg(long, default_value_t = 0.25, allow_negative_numbers = true, value_parser = non_negative)]
    energy_weight: f64,
}

impl MatchArgs {
    fn settings(&self) -> Result<MatchSettings, probecut::Error> {
        if let Some(g) = self.gate {
            if !(g > 0.0 && g <= 180.0) {
                return Err(probecut::Error::Settings(format!(
                    "--gate {g}: give an angle in (0, 180] degrees"
                )));
            }
        }
        if !(self.energy_weight >= 0.0 && self.energy_weight.is_finite()) {
            return Err(probecut::Error::Settings(format!(
                "--energy-weight {}: give a finite weight ≥ 0",
                self.energy_weight
            )));
        }
        Ok(MatchSettings {
            gate_degrees: self.gate,
            energy_weight: self.energy_weight,
        })
    }
}

#[derive(clap::Args)]
struct TrackArgs {
    /// A lights file from `extract`
    lights: PathBuf,
    #[command(flatten)]
    matching: MatchArgs,
    #[command(flatten)]
    out: OutputArgs,
}

#[derive(clap::Args)]
struct SourceArgs {
    /// The source frames (pattern, directory or files), for the exact comparisons
    #[arg(long, value_name = "INPUT", num_args = 1..)]
    frames: Vec<String>,
    #[command(flatten)]
    read: ReadArgs,
    /// NaN and infinite pixels of the source frames
    #[arg(long, value_enum, default_value_t = NonFiniteArg::Error)]
    nonfinite: NonFiniteArg,
    /// No progress bar
    #[arg(short, long)]
    quiet: bool,
}

#[derive(clap::Args)]
struct ReportArgs {
    /// A tracked lights file (from `track`, `smooth` or `extract --track`)
    tracks: PathBuf,
    #[command(flatten)]
    sources: SourceArgs,
    /// Output: a directory for report.html and report.json, or a page `NAME.html` (with
    /// report.json beside it)
    #[arg(short = 'o', long, default_value = "report")]
    output: PathBuf,
}

#[derive(clap::Args)]
struct SmoothArgs {
    /// A tracked lights file (an untracked one is tracked first, with default matching)
    tracks: PathBuf,
    #[command(flatten)]
    sources: SourceArgs,
    /// Window radius in frames (the window is 2r + 1 frames)
    #[arg(long, default_value_t = 2, allow_negative_numbers = true, value_parser = radius)]
    radius: usize,
    #[command(flatten)]
    out: OutputArgs,
}

#[derive(clap::Args)]
struct CheckArgs {
    /// The report.json to check
    report: PathBuf,
    /// A baseline report.json to compare with
    #[arg(long)]
    baseline: Option<PathBuf>,
    /// How much worse than the baseline a measure may get: 5% or 0.05
    #[arg(long, default_value = "5%")]
    tolerance: String,
    /// Largest allowed jitter (degrees)
    #[arg(long, allow_negative_numbers = true, value_parser = non_negative)]
    max_jitter: Option<f64>,
    /// Largest allowed energy flicker
    #[arg(long, allow_negative_numbers = true, value_parser = non_negative)]
    max_energy_flicker: Option<f64>,
    /// Largest allowed churn (tracks ended + begun per frame pair)
    #[arg(long, allow_negative_numbers = true, value_parser = non_negative)]
    max_churn: Option<f64>,
    /// Largest allowed diffuse total-variation ratio (needs a report made with --frames)
    #[arg(long, allow_negative_numbers = true, value_parser = non_negative)]
    max_diffuse_tv: Option<f64>,
    /// Largest allowed glossy total-variation ratio (needs a report made with --frames)
    #[arg(long, allow_negative_numbers = true, value_parser = non_negative)]
    max_glossy_tv: Option<f64>,
    /// Largest allowed diffuse excess flicker (needs a report made with --frames)
    #[arg(long, allow_negative_numbers = true, value_parser = non_negative)]
    max_diffuse_excess: Option<f64>,
    /// Largest allowed glossy excess flicker (needs a report made with --frames)
    #[arg(long, allow_negative_numbers = true, value_parser = non_negative)]
    max_glossy_excess: Option<f64>,
}

#[derive(clap::Args)]
struct MergeArgs {
    /// Lights files of disjoint frame ranges, made with the same settings
    #[arg(required = true)]
    parts: Vec<PathBuf>,
    #[command(flatten)]
    out: OutputArgs,
}

#[derive(clap::Args)]
struct ExtractArgs {
    /// A pattern ('probe.####.exr', 'probe.%04d.exr'), a directory, or one or more files
    #[arg(required = true)]
    inputs: Vec<String>,
    /// Frames to cut: A-B, A-B:step or A-Bxstep, comma-separated (1001-1048x2,1100); frames
    /// missing from the list are reported
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    frames: Option<String>,
    /// Lights per frame (any count, not only powers of two)
    #[arg(short = 'n', long, default_value_t = 64, allow_negative_numbers = true, value_parser = count)]
    lights: usize,
    /// Where each light sits in its region
    #[arg(long, value_enum, default_value_t = PlaceArg::Centroid)]
    place: PlaceArg,
    /// How regions are cut: Debevec's median cut, or variance minimisation (more accurate
    /// for the same count, about 3× slower per frame)
    #[arg(long, value_enum, default_value_t = SplitArg::Median)]
    split: SplitArg,
    /// Per frame, the fewest lights whose diffuse RMS error is at most this (1% or 0.01);
    /// --lights is then ignored
    #[arg(long, value_name = "ERROR")]
    max_error: Option<String>,
    /// The most lights --max-error may use per frame
    #[arg(long, default_value_t = 1024, allow_negative_numbers = true, value_parser = count)]
    max_lights: usize,
    /// Merge lights holding less than this share of their frame's energy (0.1% or 0.001)
    /// into their nearest neighbour
    #[arg(long, value_name = "SHARE")]
    min_share: Option<String>,
    #[command(flatten)]
    out: OutputArgs,
    #[command(flatten)]
    read: ReadArgs,
    /// NaN and infinite pixels: refuse the frame, or count them as black
    #[arg(long, value_enum, default_value_t = NonFiniteArg::Error)]
    nonfinite: NonFiniteArg,
    /// Refuse frames whose header declares more pixels than this (checked before decoding)
    #[arg(long, default_value_t = 1 << 28, allow_negative_numbers = true, value_parser = pixels)]
    max_pixels: u64,
    /// Worker threads (default: one per core); the output is identical for any count
    #[arg(long, allow_negative_numbers = true, value_parser = threads)]
    threads: Option<usize>,
    /// No progress bar
    #[arg(short, long)]
    quiet: bool,
    /// Temporally coherent cut: the split tree kept from frame to frame (axes and positions
    /// with hysteresis, the seam turning with the lighting, sub-pixel split positions), so
    /// lights move continuously; frames are cut in order. With `--split variance` it keeps
    /// the per-frame greedy variance tree (exactly N lights, the variance cut's accuracy):
    /// the recommended mode for sequences. With the median split a pixel holding about a
    /// light's share of the energy is a light of its own, and a few of the N lights may be
    /// held in reserve for a growing sun
    #[arg(long)]
    coherent: bool,
    /// Cut the K frames before the first (by frame number, those that exist) without
    /// writing them, so that a coherent chunk of a farm job starts from a settled tree
    #[arg(long, value_name = "K", default_value_t = 0)]
    warmup: usize,
    /// Also give every light a track id (as `probecut track`)
    #[arg(long)]
    track: bool,
    #[command(flatten)]
    matching: MatchArgs,
    /// Also smooth along the tracks (as `probecut smooth`; implies --track)
    #[arg(long)]
    smooth: bool,
    /// Smoothing window radius in frames
    #[arg(long, default_value_t = 2, allow_negative_numbers = true, value_parser = radius)]
    radius: usize,
}

#[derive(Clone, Copy, ValueEnum)]
enum PlaceArg {
    /// Energy centroid on the sphere
    Centroid,
    /// Centre of the region
    Center,
}

#[derive(Clone, Copy, ValueEnum)]
enum SplitArg {
    /// Equal energy across the longest side (the paper)
    Median,
    /// The cut that minimises the larger part's energy-weighted spatial variance
    Variance,
}

/// How frames are read: layer, mapping, orientation and colour.
#[derive(clap::Args, Clone)]
struct ReadArgs {
    /// EXR layer to read (channels NAME.R/G/B, or the part named NAME)
    #[arg(long, value_name = "NAME")]
    layer: Option<String>,
    /// How pixels map to directions [default: the EXR envmap attribute, else latlong].
    /// Angular and mirror-ball probes are square and are resampled to lat-long
    #[arg(long, value_enum)]
    mapping: Option<MappingArg>,
    /// Turn the input by this many degrees about +Y (positive turns +Z towards +X)
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    yaw: f64,
    /// RGB primaries of the input, overriding an EXR chromaticities attribute: the
    /// luminance weights are the Y row of their RGB→XYZ matrix
    #[arg(long, value_enum, conflicts_with = "luminance_weights")]
    primaries: Option<PrimariesArg>,
    /// Luminance weights R,G,B, overriding the primaries [default: from the EXR
    /// chromaticities, else the paper's 0.2125,0.7154,0.0721]
    #[arg(long, value_name = "R,G,B")]
    luminance_weights: Option<String>,
    /// Memory budget for the frames in flight (e.g. 8G, 512M). A frame whose decoded
    /// pixels and tables would not fit fails alone, before it is decoded; frames that fit
    /// wait for room [default: 3/4 of the physical memory or of `ulimit -v`, if lower]
    #[arg(long, value_name = "SIZE", allow_hyphen_values = true)]
    max_memory: Option<String>,
}

impl ReadArgs {
    fn options(&self) -> Result<ReadOptions, probecut::Error> {
        if !self.yaw.is_finite() {
            return Err(probecut::Error::Settings(format!(
                "--yaw {}: give a finite angle in degrees",
                self.yaw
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
            mapping: self.mapping.map(MappingArg::mapping),
            yaw_degrees: self.yaw,
            weights,
            max_memory,
            ..defaults
        })
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum MappingArg {
    Latlong,
    Angular,
    Mirrorball,
}

impl MappingArg {
    fn mapping(self) -> Mapping {
        match self {
            MappingArg::Latlong => Mapping::Latlong,
            MappingArg::Angular => Mapping::Angular,
            MappingArg::Mirrorball => Mapping::Mirrorball,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum PrimariesArg {
    Rec709,
    Srgb,
    Rec2020,
    Acescg,
    Aces2065,
}

impl PrimariesArg {
    fn primaries(self) -> colour::Primaries {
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
struct OutputArgs {
    /// Output file (written atomically); its extension picks the format (.json, .csv,
    /// .usda). Stdout (JSON) when absent
    #[arg(short = 'o', long)]
    output: Option<PathBuf>,
    /// Output format, overriding the extension of -o
    #[arg(long, value_enum)]
    format: Option<FormatArg>,
    /// Frames per second of a USD layer (timeCodesPerSecond and framesPerSecond)
    #[arg(long, default_value_t = 24.0)]
    fps: f64,
}

impl OutputArgs {
    /// The format: --format, else the extension of -o, else JSON.
    fn format(&self) -> Result<OutputFormat, probecut::Error> {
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
enum FormatArg {
    Json,
    Csv,
    /// A USD text layer: one DistantLight per track, animated per frame
    Usda,
}

#[derive(Clone, Copy, ValueEnum)]
enum NonFiniteArg {
    Error,
    Zero,
}

fn progress_bar(len: usize, quiet: bool) -> ProgressBar {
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

fn extract(args: ExtractArgs) -> Result<ExitCode, probecut::Error> {
    check_count("--lights", args.lights)?;
    check_count("--max-lights", args.max_lights)?;
    let format = args.out.format()?;
    let range = args.frames.as_deref().map(FrameSet::parse).transpose()?;
    let resolved = sequence::resolve(&args.inputs, range.as_ref())?;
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
            let k = i64::try_from(k).unwrap_or(i64::MAX).min(1_000_000);
            let before = FrameSet {
                spans: vec![sequence::Span {
                    first: first.frame.saturating_sub(k),
                    last: first.frame.saturating_sub(1),
                    step: 1,
                }],
            };
            sequence::resolve(&args.inputs, Some(&before))
                .map(|r| r.frames)
                .unwrap_or_default()
        }
    };
    if let Some(out) = &args.out.output {
        probecut::io::check_output(out, frames.iter().chain(&warmup).map(|f| f.path.as_path()))?;
    }
    if !warmup.is_empty() && !args.coherent {
        eprintln!("probecut: --warmup has no effect on per-frame cuts (they carry no state)");
    }
    let options = ExtractOptions {
        warmup,
        cut: cut_settings(args.lights, args.place, args.split),
        read: ReadOptions {
            max_pixels: args.max_pixels,
            ..args.read.options()?
        },
        nonfinite: nonfinite(args.nonfinite),
        threads: args.threads,
        coherent: args.coherent,
        budget: Budget {
            max_error: args
                .max_error
                .as_deref()
                .map(|t| parse_fraction("--max-error", t))
                .transpose()?,
            max_lights: args.max_lights,
            min_share: args
                .min_share
                .as_deref()
                .map(|t| parse_fraction("--min-share", t))
                .transpose()?,
        },
    };
    if options.budget.max_error.is_some_and(|e| e <= 0.0) || args.max_lights == 0 {
        return Err(probecut::Error::Settings(
            "--max-error needs a target above 0 and --max-lights at least 1".into(),
        ));
    }
    if options.budget.min_share.is_some_and(|s| s > 1.0) {
        return Err(probecut::Error::Settings(
            "--min-share is a share of the frame's energy: give at most 100% (1.0)".into(),
        ));
    }
    let matching = args.matching.settings()?;
    let pb = progress_bar(frames.len(), args.quiet);
    let mut file = pipeline::extract(&frames, &options, &pb)?;
    let usda_needs_tracks = matches!(format, OutputFormat::Usda(_)) && file.frames.len() > 1;
    if usda_needs_tracks && !(args.track || args.smooth) {
        eprintln!("probecut: --format usda on a sequence: tracking the lights (one DistantLight per track)");
    }
    if args.track || args.smooth || usda_needs_tracks {
        pipeline::track(&mut file, &matching)?;
    }
    if args.smooth {
        pipeline::smooth(
            &mut file,
            &SmoothSettings {
                radius: args.radius,
            },
        );
    }
    file.missing = resolved.missing;
    let failed: Vec<(i64, &str)> = file
        .failed
        .iter()
        .map(|f| (f.frame, f.error.as_str()))
        .collect();
    let named = frames.len() as u64 + file.missing.count;
    if file.frames.is_empty() {
        // Nothing usable: an old output stays as it was.
        print_failures(&failed, &file.missing, named);
        return Err(probecut::Error::Sequence(format!(
            "no frame could be cut, so nothing was written{}",
            match &args.out.output {
                Some(out) => format!(" to {}", out.display()),
                None => String::new(),
            }
        )));
    }
    file.save(args.out.output.as_deref(), format)?;
    Ok(print_failures(&failed, &file.missing, named))
}

/// Prints the frames that failed (the first [`SHOWN_FAILURES`] with their errors) and the
/// frames that have no file, and gives the exit status: 0 when there are none, else 1.
fn print_failures(failed: &[(i64, &str)], missing: &sequence::Missing, named: u64) -> ExitCode {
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
const SHOWN_FAILURES: usize = 20;

fn nonfinite(n: NonFiniteArg) -> NonFinite {
    match n {
        NonFiniteArg::Error => NonFinite::Error,
        NonFiniteArg::Zero => NonFinite::Zero,
    }
}

fn track(args: TrackArgs) -> Result<ExitCode, probecut::Error> {
    let settings = args.matching.settings()?;
    if let Some(out) = &args.out.output {
        probecut::io::check_output(out, [args.lights.as_path()])?;
    }
    let mut file = LightsFile::load(&args.lights)?;
    let format = args.out.format()?;
    pipeline::track(&mut file, &settings)?;
    file.save(args.out.output.as_deref(), format)?;
    Ok(ExitCode::SUCCESS)
}

/// The exact values of the lights file's frames, when source frames are given.
fn exact_for(
    file: &LightsFile,
    sources: &SourceArgs,
) -> Result<Option<Vec<ExactFrame>>, probecut::Error> {
    if sources.frames.is_empty() {
        return Ok(None);
    }
    let found = sequence::resolve(&sources.frames, None)?.frames;
    let read = sources.read.options()?;
    let pb = progress_bar(file.frames.len(), sources.quiet);
    pipeline::exact_frames(file, &found, &read, nonfinite(sources.nonfinite), &pb).map(Some)
}

fn report(args: ReportArgs) -> Result<ExitCode, probecut::Error> {
    let (page, json) = Report::make_dir(&args.output)?;
    for out in [&page, &json] {
        probecut::io::check_output(out, [args.tracks.as_path()])?;
    }
    let file = LightsFile::load(&args.tracks)?;
    if !file.is_tracked() {
        return Err(probecut::Error::Input {
            path: args.tracks.clone(),
            message: "has no track ids; run `probecut track` on it first".into(),
        });
    }
    let exact = exact_for(&file, &args.sources)?;
    let tracked = file.tracked_frames();
    let measures = flicker::measure(&tracked, exact.as_deref());
    let report = Report::new(
        &args.tracks.display().to_string(),
        &file.settings,
        exact.is_some(),
        measures,
        probecut::report::timelines(&tracked),
    );
    let page = report.save(&args.output)?;
    eprintln!("probecut: wrote {}", page.display());
    Ok(ExitCode::SUCCESS)
}

fn smooth(args: SmoothArgs) -> Result<ExitCode, probecut::Error> {
    let format = args.out.format()?;
    if let Some(out) = &args.out.output {
        probecut::io::check_output(out, [args.tracks.as_path()])?;
    }
    let mut file = LightsFile::load(&args.tracks)?;
    if !file.is_tracked() {
        eprintln!(
            "probecut: {} has no track ids; tracking it with the default matching",
            args.tracks.display()
        );
        pipeline::track(&mut file, &MatchSettings::default())?;
    }
    let settings = SmoothSettings {
        radius: args.radius,
    };
    let before_frames = file.tracked_frames();
    // With the source frames, the smoothed directions get each frame's own energy; without
    // them only the file's own lights can be blended.
    let exact = if args.sources.frames.is_empty() {
        pipeline::smooth(&mut file, &settings);
        None
    } else {
        let found = sequence::resolve(&args.sources.frames, None)?.frames;
        let read = args.sources.read.options()?;
        let pb = progress_bar(file.frames.len(), args.sources.quiet);
        let nf = nonfinite(args.sources.nonfinite);
        Some(pipeline::smooth_with_frames(
            &mut file, &settings, &found, &read, nf, &pb,
        )?)
    };
    if exact.is_some() {
        let before = flicker::measure(&before_frames, exact.as_deref()).summary;
        let after = flicker::measure(&file.tracked_frames(), exact.as_deref()).summary;
        eprintln!("{:<24} {:>12} {:>12}", "measure", "per-frame", "smoothed");
        for ((name, b, _), (_, a, _)) in check::measures(&before)
            .into_iter()
            .zip(check::measures(&after))
        {
            let f = |v: Option<f64>| v.map(|v| format!("{v:.5}")).unwrap_or_else(|| "—".into());
            eprintln!("{name:<24} {:>12} {:>12}", f(b), f(a));
        }
    }
    file.save(args.out.output.as_deref(), format)?;
    Ok(ExitCode::SUCCESS)
}

/// The most lights any command makes per frame: more than the pixels of a 2K frame; beyond
/// it a count is surely a typo, and would only exhaust memory.
const MAX_LIGHTS: usize = 1 << 22;

/// Checks a light count given to option `name`: 1 ≤ n ≤ [`MAX_LIGHTS`].
fn check_count(name: &str, n: usize) -> Result<(), probecut::Error> {
    if (1..=MAX_LIGHTS).contains(&n) {
        Ok(())
    } else {
        Err(probecut::Error::Settings(format!(
            "{name} {n}: give a count from 1 to {MAX_LIGHTS}"
        )))
    }
}

/// A whole number from `low` to `high`, as an option's value.
fn whole(text: &str, low: u64, high: u64) -> Result<u64, String> {
    match text.trim().parse::<i128>() {
        Ok(n) if n >= low as i128 && n <= high as i128 => Ok(n as u64),
        Ok(_) => Err(format!("must be a whole number from {low} to {high}")),
        Err(_) => Err(format!(
            "{text:?} is not a whole number (from {low} to {high})"
        )),
    }
}

/// A light count: 1 to [`MAX_LIGHTS`].
fn count(text: &str) -> Result<usize, String> {
    whole(text, 1, MAX_LIGHTS as u64).map(|n| n as usize)
}

/// A small positive count (repeats).
fn small_count(text: &str) -> Result<usize, String> {
    whole(text, 1, 10_000).map(|n| n as usize)
}

/// A small positive count (seeds).
fn small_count_u64(text: &str) -> Result<u64, String> {
    whole(text, 1, 10_000)
}

/// Worker threads: 1 to 4096.
fn threads(text: &str) -> Result<usize, String> {
    whole(text, 1, 4096).map(|n| n as usize)
}

/// A smoothing radius in frames: 0 to 100000.
fn radius(text: &str) -> Result<usize, String> {
    whole(text, 0, 100_000).map(|n| n as usize)
}

/// A pixel limit: at least 1, at most 2^40.
fn pixels(text: &str) -> Result<u64, String> {
    whole(text, 1, 1 << 40)
}

/// A finite number ≥ 0.
fn non_negative(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        Ok(_) => Err("must be a finite number ≥ 0".into()),
        Err(_) => Err(format!("{text:?} is not a number")),
    }
}

/// A gate angle in degrees: above 0, at most 180.
fn gate_degrees(text: &str) -> Result<f64, String> {
    match non_negative(text) {
        Ok(v) if v > 0.0 && v <= 180.0 => Ok(v),
        _ => Err("must be an angle in degrees above 0 and at most 180".into()),
    }
}

/// A percentage (5%) or a fraction (0.05), finite and ≥ 0, for the option `name`.
fn parse_fraction(name: &str, t: &str) -> Result<f64, probecut::Error> {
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

fn check_reports(args: CheckArgs) -> Result<ExitCode, probecut::Error> {
    let tolerance = parse_fraction("--tolerance", &args.tolerance)?;
    let limits: Vec<(&'static str, f64)> = [
        ("jitter_deg", args.max_jitter),
        ("energy_flicker", args.max_energy_flicker),
        ("churn", args.max_churn),
        ("diffuse_tv_ratio", args.max_diffuse_tv),
        ("glossy_tv_ratio", args.max_glossy_tv),
        ("diffuse_excess_flicker", args.max_diffuse_excess),
        ("glossy_excess_flicker", args.max_glossy_excess),
    ]
    .into_iter()
    .filter_map(|(n, v)| v.map(|v| (n, v)))
    .collect();
    if args.baseline.is_none() && limits.is_empty() {
        return Err(probecut::Error::Settings(
            "check needs --baseline or at least one --max-… limit".into(),
        ));
    }
    let now = Report::load(&args.report)?;
    let mut found = Vec::new();
    if let Some(b) = &args.baseline {
        let baseline = Report::load(b)?;
        found.extend(check::against_baseline(
            &baseline.summary,
            &now.summary,
            tolerance,
        ));
    }
    found.extend(
        check::against_limits(&now.summary, &limits).map_err(|name| probecut::Error::Input {
            path: args.report.clone(),
            message: format!(
                "has no {name} (make the report with --frames for the exact comparisons)"
            ),
        })?,
    );
    if found.is_empty() {
        println!(
            "probecut check: ok ({} measures compared)",
            check::measures(&now.summary)
                .iter()
                .filter(|m| m.1.is_some())
                .count()
        );
        return Ok(ExitCode::SUCCESS);
    }
    for r in &found {
        println!(
            "regressed: {}: {} → {} ({})",
            r.measure, r.baseline, r.now, r.bound
        );
    }
    Ok(ExitCode::from(1))
}

fn merge(args: MergeArgs) -> Result<ExitCode, probecut::Error> {
    let format = args.out.format()?;
    if let Some(out) = &args.out.output {
        probecut::io::check_output(out, args.parts.iter().map(|p| p.as_path()))?;
    }
    let files = args
        .parts
        .iter()
        .map(|p| LightsFile::load(p).map(|f| (p.clone(), f)))
        .collect::<Result<Vec<_>, _>>()?;
    if files.iter().any(|(_, f)| f.tracking.is_some()) {
        eprintln!(
            "probecut: track ids are dropped by merge; run `probecut track` on the merged file"
        );
    }
    let merged = lights_file::merge(&files)?;
    if merged.settings.coherent && files.len() > 1 && merged.settings.warmup.is_none() {
        eprintln!(
            "probecut: warning: these are coherent chunks cut without --warmup: each chunk's \
             first frame starts from a fresh tree, so the lights may jump at the boundaries; \
             cut each chunk with --warmup 8 (or more) to start it from a settled tree"
        );
    }
    merged.save(args.out.output.as_deref(), format)?;
    Ok(if merged.failed.is_empty() && merged.missing.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn eval(args: EvalArgs) -> Result<ExitCode, probecut::Error> {
    let methods = args
        .methods
        .iter()
        .map(|m| {
            Method::from_name(m.trim()).ok_or_else(|| {
                probecut::Error::Settings(format!(
                    "--methods: unknown method {m:?} (median-centroid, median-center, variance, sh9, sampled)"
                ))
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    if args.lights.is_empty() {
        return Err(probecut::Error::Settings(
            "--lights: give at least one count".into(),
        ));
    }
    for &n in &args.lights {
        check_count("--lights", n)?;
    }
    let range = args.frames.as_deref().map(FrameSet::parse).transpose()?;
    let resolved = sequence::resolve(&args.inputs, range.as_ref())?;
    if !resolved.missing.is_empty() {
        eprintln!("probecut: {} have no file", resolved.missing);
    }
    let frames = resolved.frames;
    let settings = EvalSettings {
        methods,
        counts: args.lights,
        repeats: args.repeats.max(1),
        seeds: args.seeds.max(1),
        ..EvalSettings::default()
    };
    let read = args.read.options()?;
    let mut rows = Vec::new();
    for source in &frames {
        let name = source
            .path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| source.path.display().to_string());
        eprintln!("probecut eval: {name}");
        let (loaded, decode_ms) =
            pipeline::timed_load(source, &read, nonfinite(args.nonfinite), settings.repeats)?;
        rows.extend(probecut::eval::evaluate(
            &name,
            &loaded.probe,
            decode_ms,
            &settings,
        ));
    }
    probecut::report::eval_outputs::save(&rows, &args.output)?;
    eprintln!("probecut: wrote {}", args.output.join("eval.md").display());
    Ok(ExitCode::SUCCESS)
}

/// Where each frame's picture goes: `output` itself for one frame, `output/NAME.FRAME.png`
/// for several. Err when several frames are asked to go into one .png file.
fn picture_paths(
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

/// Draws a picture of every frame with `draw`, which writes the frame's PNG to the path
/// given; failures are listed and the other frames still drawn (exit 1), as in extract.
fn pictures(
    source: &PictureInputs,
    output: &std::path::Path,
    name: &str,
    mut draw: impl FnMut(
        &sequence::FrameSource,
        &pipeline::LoadedFrame,
        &std::path::Path,
    ) -> Result<(), probecut::Error>,
) -> Result<ExitCode, probecut::Error> {
    let range = source.frames.as_deref().map(FrameSet::parse).transpose()?;
    let resolved = sequence::resolve(&source.inputs, range.as_ref())?;
    let frames = resolved.frames;
    let paths = picture_paths(output, name, &frames)?;
    let read = source.read.options()?;
    let mut errors = Vec::new();
    for (f, path) in frames.iter().zip(&paths) {
        let result = pipeline::load_frame(f, &read, nonfinite(source.nonfinite))
            .and_then(|loaded| draw(f, &loaded, path));
        match result {
            Ok(()) => eprintln!("probecut: wrote {}", path.display()),
            Err(e) if frames.len() == 1 && resolved.missing.is_empty() => return Err(e),
            Err(e) => errors.push((f.frame, e.to_string())),
        }
    }
    let failed: Vec<(i64, &str)> = errors.iter().map(|(f, e)| (*f, e.as_str())).collect();
    let named = frames.len() as u64 + resolved.missing.count;
    Ok(print_failures(&failed, &resolved.missing, named))
}

fn cut_settings(lights: usize, place: PlaceArg, split: SplitArg) -> CutSettings {
    CutSettings {
        lights,
        placement: match place {
            PlaceArg::Centroid => Placement::Centroid,
            PlaceArg::Center => Placement::Center,
        },
        split: match split {
            SplitArg::Median => Split::Median,
            SplitArg::Variance => Split::Variance,
        },
    }
}

fn preview(args: PreviewArgs) -> Result<ExitCode, probecut::Error> {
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
    let tracks = args.tracks.as_deref().map(LightsFile::load).transpose()?;
    let settings = cut_settings(args.lights, args.source.place, args.source.split);
    let mut workspace = probecut::cut::Workspace::default();
    pictures(&args.source, &args.output, "preview", |f, loaded, path| {
        let (lights, ids) = match &tracks {
            Some(file) => {
                let record = file
                    .frames
                    .iter()
                    .find(|r| r.frame == f.frame)
                    .ok_or_else(|| {
                        probecut::Error::Sequence(format!(
                            "frame {} is not in {}",
                            f.frame,
                            args.tracks
                                .as_deref()
                                .map(|p| p.display().to_string())
                                .unwrap_or_default()
                        ))
                    })?;
                record.check_source(&f.path, &loaded.probe)?;
                let lights: Vec<_> = record.lights.iter().map(|l| l.light()).collect();
                let ids: Option<Vec<u64>> = record.lights.iter().map(|l| l.track).collect();
                (lights, ids)
            }
            None => (workspace.cut(&loaded.probe, &settings).lights, None),
        };
        let picture = PreviewSettings {
            width: args.width.unwrap_or((loaded.probe.width as u32).max(512)),
            exposure: args.exposure.map(|ev| 2f64.powf(ev)),
            axes: args.axes,
        };
        let (img, _) = preview(&loaded.probe, &lights, ids.as_deref(), &picture);
        probecut::picture::save_png(&img, path)
    })
}

fn render(args: RenderArgs) -> Result<ExitCode, probecut::Error> {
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
    let mut workspace = probecut::cut::Workspace::default();
    pictures(&args.source, &args.output, "render", |_, loaded, path| {
        let sets: Vec<(usize, Vec<probecut::cut::Light>)> = args
            .lights
            .iter()
            .map(|&n| {
                (
                    n,
                    workspace
                        .cut(
                            &loaded.probe,
                            &cut_settings(n, args.source.place, args.source.split),
                        )
                        .lights,
                )
            })
            .collect();
        let (img, errors) = probecut::picture::render::render(&loaded.probe, &sets, args.size);
        for e in &errors {
            eprintln!(
                "probecut: {} lights: diffuse RMS {:.3}%, glossy RMS {:.2}%",
                e.lights,
                e.diffuse_rms * 100.0,
                e.glossy_rms * 100.0
            );
        }
        probecut::picture::save_png(&img, path)
    })
}

/// Frame numbers as a short list: 1001-1003, 1007.
fn list(frames: &[i64]) -> String {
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

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Extract(args) => extract(args),
        Command::Track(args) => track(args),
        Command::Report(args) => report(args),
        Command::Smooth(args) => smooth(args),
        Command::Check(args) => check_reports(args),
        Command::Merge(args) => merge(args),
        Command::Eval(args) => eval(args),
        Command::Preview(args) => preview(args),
        Command::Render(args) => render(args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("probecut: error: {e}");
            ExitCode::from(2)
        }
    }
}
