//! `probecut eval`: speed against error for every method and count.

use super::args::*;
use probecut::eval::{EvalSettings, Method};
use probecut::io::sequence;
use probecut::pipeline::{self};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub(crate) struct EvalArgs {
    #[command(flatten)]
    pub(crate) input: InputArgs,
    /// Light counts, comma separated
    #[arg(short = 'n', long, value_delimiter = ',', default_values_t = [4usize, 16, 64, 256, 1024], allow_negative_numbers = true, value_parser = count)]
    pub(crate) lights: Vec<usize>,
    /// Methods, comma separated: median-centroid, median-center, variance, sh9, sampled
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "median-centroid,median-center,variance,sh9,sampled"
    )]
    pub(crate) methods: Vec<String>,
    /// Add the variance cut refined by up to K Lloyd iterations (method variance-refined)
    #[arg(long, value_name = "K", default_value_t = 0, allow_negative_numbers = true, value_parser = refine_count)]
    pub(crate) refine: usize,
    /// Timed runs per measurement (the median is reported)
    #[arg(long, default_value_t = 7, allow_negative_numbers = true, value_parser = small_count)]
    pub(crate) repeats: usize,
    /// Seeds the sampled baseline's errors are averaged over
    #[arg(long, default_value_t = 16, allow_negative_numbers = true, value_parser = small_count_u64)]
    pub(crate) seeds: u64,
    /// Output directory for eval.md, eval.csv, eval.svg
    #[arg(short = 'o', long, default_value = "eval")]
    pub(crate) output: PathBuf,
    #[command(flatten)]
    pub(crate) read: ReadArgs,
    /// NaN and infinite pixels: refuse the frame, or count them as black
    #[arg(long, value_enum, default_value_t = NonFinite::Error)]
    pub(crate) nonfinite: NonFinite,
    /// No notes on stderr (errors and warnings still print); taken by every command
    #[arg(short, long)]
    pub(crate) quiet: bool,
}

pub(crate) fn eval(args: EvalArgs) -> Result<ExitCode, probecut::Error> {
    let methods = args
        .methods
        .iter()
        .map(|m| {
            Method::from_name(m.trim()).ok_or_else(|| {
                probecut::Error::Settings(format!(
                    "--methods: unknown method {m:?} (median-centroid, median-center, variance, sh9, sampled, variance-refined)"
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
    let (_, resolved) = args.input.resolve()?;
    if !resolved.missing.is_empty() {
        eprintln!("probecut: {} have no file", resolved.missing);
    }
    let frames = resolved.frames;
    // Every output checked before the work, as extract's: the directory is made now, and
    // what was made for it is removed again if the run fails.
    let made: Vec<std::path::PathBuf> = args
        .output
        .ancestors()
        .take_while(|a| !a.as_os_str().is_empty() && std::fs::symlink_metadata(a).is_err())
        .map(std::path::Path::to_path_buf)
        .collect();
    let result = (|| {
        probecut::report::eval_outputs::make_dir(&args.output)?;
        let outputs = probecut::report::eval_outputs::files(&args.output);
        let outputs: Vec<&std::path::Path> = outputs.iter().map(|p| p.as_path()).collect();
        probecut::io::check_outputs(&outputs, frames.iter().map(|f| f.path.as_path()))?;
        evaluate(&args, &frames, methods)
    })();
    if result.is_err() {
        for dir in &made {
            // Only what is still empty: nothing else is touched.
            let _ = std::fs::remove_dir(dir);
        }
    }
    result
}

/// Measures every method on `frames` and writes the tables into `args.output`.
fn evaluate(
    args: &EvalArgs,
    frames: &[sequence::FrameSource],
    methods: Vec<Method>,
) -> Result<ExitCode, probecut::Error> {
    let mut methods = methods;
    if args.refine > 0 && !methods.contains(&Method::VarianceRefined) {
        methods.push(Method::VarianceRefined);
    }
    let settings = EvalSettings {
        refine: if args.refine > 0 { args.refine } else { 10 },
        methods,
        counts: args.lights.clone(),
        repeats: args.repeats.max(1),
        seeds: args.seeds.max(1),
        ..EvalSettings::default()
    };
    let read = args.read.options()?;
    let mut rows = Vec::new();
    for source in frames {
        let name = source
            .path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| source.path.display().to_string());
        if !args.quiet {
            eprintln!("probecut eval: {name}");
        }
        let (loaded, decode_ms) =
            pipeline::timed_load(source, &read, args.nonfinite, settings.repeats)?;
        rows.extend(probecut::eval::evaluate(
            &name,
            &loaded.probe,
            decode_ms,
            &settings,
        ));
    }
    probecut::report::eval_outputs::save(&rows, &args.output)?;
    if !args.quiet {
        eprintln!("probecut: wrote {}", args.output.join("eval.md").display());
    }
    Ok(ExitCode::SUCCESS)
}
