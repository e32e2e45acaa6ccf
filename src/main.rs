//! The probecut command line: parses arguments, calls the library, prints, sets the exit code.
//! Exit status: 0 success; 1 some frames failed (the others are still written); 2 unusable
//! input or arguments.

use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use probecut::cut::{CutSettings, Placement};
use probecut::io::frame::ReadOptions;
use probecut::io::lights_file::OutputFormat;
use probecut::io::sequence::{self, FrameRange};
use probecut::pipeline::{self, ExtractOptions};
use probecut::probe::NonFinite;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "probecut",
    version,
    about = "Median-cut point lights for HDR light-probe sequences, stable over time",
    after_help = "Examples:\n  probecut extract 'shot/probe.####.exr' --lights 64 -o lights.json\n  probecut extract shot/ --frames 1001-1100 --lights 128 --format csv -o lights.csv\n  probecut extract probe.hdr --lights 16"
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
        probecut extract a.exr b.exr c.exr --layer diffuse --threads 2 -o lights.json\n\n\
        Frames that cannot be read are listed under \"failed\" in the output and on stderr;\n\
        the others are still written, and the exit status is 1.")]
    Extract(ExtractArgs),
}

#[derive(clap::Args)]
struct ExtractArgs {
    /// A pattern ('probe.####.exr', 'probe.%04d.exr'), a directory, or one or more files
    #[arg(required = true)]
    inputs: Vec<String>,
    /// Frames to cut: A-B or A-B:step (frames missing from the range are reported)
    #[arg(long, value_name = "A-B[:STEP]")]
    frames: Option<String>,
    /// Lights per frame (any count, not only powers of two)
    #[arg(short = 'n', long, default_value_t = 64)]
    lights: usize,
    /// Where each light sits in its region
    #[arg(long, value_enum, default_value_t = PlaceArg::Centroid)]
    place: PlaceArg,
    /// Output format
    #[arg(long, value_enum, default_value_t = FormatArg::Json)]
    format: FormatArg,
    /// Output file (written atomically); stdout when absent
    #[arg(short = 'o', long)]
    output: Option<PathBuf>,
    /// EXR layer to read (channels NAME.R/G/B, or the part named NAME)
    #[arg(long, value_name = "NAME")]
    layer: Option<String>,
    /// NaN and infinite pixels: refuse the frame, or count them as black
    #[arg(long, value_enum, default_value_t = NonFiniteArg::Error)]
    nonfinite: NonFiniteArg,
    /// Refuse frames whose header declares more pixels than this (checked before decoding)
    #[arg(long, default_value_t = 1 << 28)]
    max_pixels: u64,
    /// Worker threads (default: one per core); the output is identical for any count
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bar
    #[arg(short, long)]
    quiet: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum PlaceArg {
    /// Energy centroid on the sphere
    Centroid,
    /// Centre of the region
    Center,
}

#[derive(Clone, Copy, ValueEnum)]
enum FormatArg {
    Json,
    Csv,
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
    let range = args.frames.as_deref().map(FrameRange::parse).transpose()?;
    let frames = sequence::resolve(&args.inputs, range)?;
    if range.is_none() {
        let gaps = sequence::gaps(&frames);
        if !gaps.is_empty() {
            eprintln!(
                "probecut: warning: the sequence has gaps at frames {} (give --frames to treat them as failures)",
                list(&gaps)
            );
        }
    }
    let options = ExtractOptions {
        cut: CutSettings {
            lights: args.lights,
            placement: match args.place {
                PlaceArg::Centroid => Placement::Centroid,
                PlaceArg::Center => Placement::Center,
            },
        },
        read: ReadOptions {
            layer: args.layer,
            max_pixels: args.max_pixels,
        },
        nonfinite: match args.nonfinite {
            NonFiniteArg::Error => NonFinite::Error,
            NonFiniteArg::Zero => NonFinite::Zero,
        },
        threads: args.threads,
    };
    let pb = progress_bar(frames.len(), args.quiet);
    let file = pipeline::extract(&frames, &options, &pb)?;
    for f in &file.failed {
        eprintln!("probecut: frame {} failed: {}", f.frame, f.error);
    }
    let format = match args.format {
        FormatArg::Json => OutputFormat::Json,
        FormatArg::Csv => OutputFormat::Csv,
    };
    file.save(args.output.as_deref(), format)?;
    if file.failed.is_empty() {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!(
            "probecut: {} of {} frames failed: {}",
            file.failed.len(),
            frames.len(),
            list(&file.failed.iter().map(|f| f.frame).collect::<Vec<_>>())
        );
        Ok(ExitCode::from(1))
    }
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
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("probecut: error: {e}");
            ExitCode::from(2)
        }
    }
}
