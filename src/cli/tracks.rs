//! The commands on lights files: `track`, `report`, `smooth`, `check`, `merge`.

use super::args::*;
use probecut::io::lights_file::{self, LightsFile};
use probecut::io::sequence::{self};
use probecut::measure::flicker::{self};
use probecut::pipeline::{self};
use probecut::report::{check, Report};
use probecut::temporal::smooth::SmoothSettings;
use probecut::temporal::track::MatchSettings;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub(crate) struct TrackArgs {
    /// A lights file from `extract`
    pub(crate) lights: PathBuf,
    #[command(flatten)]
    pub(crate) matching: MatchArgs,
    #[command(flatten)]
    pub(crate) out: OutputArgs,
    /// No notes on stderr (errors and warnings still print); taken by every command
    #[arg(short, long)]
    pub(crate) quiet: bool,
}

/// The residual domes of the file read from `input`, named from where `output` goes
/// (stdout: the current directory).
fn rebase(file: &mut LightsFile, input: &std::path::Path, output: Option<&std::path::Path>) {
    let dir = |p: &std::path::Path| {
        p.parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(std::path::Path::new("."))
            .to_path_buf()
    };
    let to = output
        .filter(|o| o.as_os_str() != "-")
        .map_or_else(|| std::path::PathBuf::from("."), dir);
    file.rebase_residuals(&dir(input), &to);
}

pub(crate) fn track(args: TrackArgs) -> Result<ExitCode, probecut::Error> {
    let settings = args.matching.settings()?;
    if let Some(out) = &args.out.output {
        probecut::io::check_output(out, [args.lights.as_path()])?;
    }
    let mut file = LightsFile::load(&args.lights)?;
    let format = args.out.format()?;
    pipeline::track(&mut file, &settings)?;
    rebase(&mut file, &args.lights, args.out.output.as_deref());
    file.save(args.out.output.as_deref(), format)?;
    Ok(ExitCode::SUCCESS)
}

#[derive(clap::Args)]
pub(crate) struct ReportArgs {
    /// A tracked lights file (from `track`, `smooth` or `extract --track`)
    pub(crate) tracks: PathBuf,
    #[command(flatten)]
    pub(crate) sources: SourceArgs,
    /// Output: a directory for report.html and report.json, a page `NAME.html` (with
    /// NAME.report.json beside it), or - for the JSON alone on stdout
    #[arg(short = 'o', long, default_value = "report")]
    pub(crate) output: PathBuf,
    /// The verdict at the top of the page: these limits (as `check` takes them), each
    /// passed or failed
    #[command(flatten)]
    pub(crate) limits: LimitArgs,
}

pub(crate) fn report(args: ReportArgs) -> Result<ExitCode, probecut::Error> {
    // `-o -`: the JSON on stdout, no page.
    let to_stdout = args.output.as_os_str() == "-";
    if !to_stdout {
        let (page, json) = Report::make_dir(&args.output)?;
        let mut inputs = vec![args.tracks.as_path()];
        inputs.extend(args.limits.baseline.as_deref());
        probecut::io::check_outputs(&[page.as_path(), json.as_path()], inputs)?;
    }
    let mut file = LightsFile::load(&args.tracks)?;
    if !file.is_tracked() {
        // As the USD export does: the default matching, said on stderr.
        eprintln!(
            "probecut: {} has no track ids; tracking it with the default matching (run \
             `probecut track` to choose the gate)",
            args.tracks.display()
        );
        pipeline::track(&mut file, &MatchSettings::default())?;
    }
    let exact = exact_for(&file, &args.tracks, &args.sources)?;
    let tracked = file.tracked_frames();
    let measures = flicker::measure(&tracked, exact.as_deref());
    let mut report = Report::new(
        &args.tracks.display().to_string(),
        &file.settings,
        exact.is_some(),
        measures,
        probecut::report::timelines(&tracked),
    );
    report.verdict = args.limits.findings(&args.tracks, &report)?;
    if to_stdout {
        let mut out = std::io::stdout().lock();
        report
            .write_json(&mut out)
            .and_then(|()| std::io::Write::flush(&mut out))
            .map_err(|source| probecut::Error::Write {
                path: "-".into(),
                source,
            })?;
        return Ok(ExitCode::SUCCESS);
    }
    let (page, json) = report.save(&args.output)?;
    if !args.sources.quiet {
        eprintln!("probecut: wrote {} and {}", page.display(), json.display());
    }
    Ok(ExitCode::SUCCESS)
}

#[derive(clap::Args)]
pub(crate) struct SmoothArgs {
    /// A tracked lights file (an untracked one is tracked first, with default matching)
    pub(crate) tracks: PathBuf,
    #[command(flatten)]
    pub(crate) sources: SourceArgs,
    /// Window radius in frames (the window is 2r + 1 frames) [default: 10 with --frames, 4
    /// without]
    #[arg(long, allow_negative_numbers = true, value_parser = radius)]
    pub(crate) radius: Option<usize>,
    #[command(flatten)]
    pub(crate) out: OutputArgs,
}

pub(crate) fn smooth(args: SmoothArgs) -> Result<ExitCode, probecut::Error> {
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
    use probecut::temporal::smooth::{BLEND_RADIUS, DEFAULT_RADIUS};
    let settings = SmoothSettings {
        radius: args.radius.unwrap_or(if args.sources.frames.is_empty() {
            BLEND_RADIUS
        } else {
            DEFAULT_RADIUS
        }),
    };
    let before_frames = file.tracked_frames();
    // With the source frames, the smoothed directions get each frame's own energy; without
    // them only the file's own lights can be blended.
    let exact = if args.sources.frames.is_empty() {
        if !args.sources.quiet {
            eprintln!(
                "probecut: without --frames only the file's own lights are blended, which \
                 lowers jitter but cannot promise anything against the true lighting; give \
                 --frames 'shot/p.####.exr' for energy and positions from each frame"
            );
        }
        pipeline::smooth(&mut file, &settings);
        None
    } else {
        let found = sequence::resolve(&args.sources.frames, None)?.frames;
        let read = args.sources.read.options_for(&file, &args.tracks)?;
        let pb = progress_bar(file.frames.len(), args.sources.quiet);
        let nf = args.sources.nonfinite;
        let exact =
            pipeline::smooth_with_frames(&mut file, &settings, &found, &read, nf, &|| pb.inc(1));
        pb.finish_and_clear();
        Some(exact?)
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
    rebase(&mut file, &args.tracks, args.out.output.as_deref());
    file.save(args.out.output.as_deref(), format)?;
    Ok(ExitCode::SUCCESS)
}

#[derive(clap::Args)]
pub(crate) struct CheckArgs {
    /// The report.json to check
    pub(crate) report: PathBuf,
    #[command(flatten)]
    pub(crate) limits: LimitArgs,
    /// No notes on stderr (errors and warnings still print); taken by every command
    #[arg(short, long)]
    pub(crate) quiet: bool,
}

/// What a report is held to: a baseline report and absolute limits (`check`, and the
/// verdict at the top of `report`'s page).
#[derive(clap::Args)]
pub(crate) struct LimitArgs {
    /// A baseline report.json to compare with
    #[arg(long)]
    pub(crate) baseline: Option<PathBuf>,
    /// How much worse than the baseline a measure may get: 5% or 0.05
    #[arg(long, default_value = "5%")]
    pub(crate) tolerance: String,
    /// Largest allowed jitter (degrees)
    #[arg(long, allow_negative_numbers = true, value_parser = non_negative)]
    pub(crate) max_jitter: Option<f64>,
    /// Largest allowed energy flicker
    #[arg(long, allow_negative_numbers = true, value_parser = non_negative)]
    pub(crate) max_energy_flicker: Option<f64>,
    /// Largest allowed churn (tracks ended + begun per frame pair)
    #[arg(long, allow_negative_numbers = true, value_parser = non_negative)]
    pub(crate) max_churn: Option<f64>,
    /// Largest allowed diffuse total-variation ratio (needs a report made with --frames)
    #[arg(long, allow_negative_numbers = true, value_parser = non_negative)]
    pub(crate) max_diffuse_tv: Option<f64>,
    /// Largest allowed glossy total-variation ratio (needs a report made with --frames)
    #[arg(long, allow_negative_numbers = true, value_parser = non_negative)]
    pub(crate) max_glossy_tv: Option<f64>,
    /// Largest allowed diffuse excess flicker (needs a report made with --frames)
    #[arg(long, allow_negative_numbers = true, value_parser = non_negative)]
    pub(crate) max_diffuse_excess: Option<f64>,
    /// Largest allowed glossy excess flicker (needs a report made with --frames)
    #[arg(long, allow_negative_numbers = true, value_parser = non_negative)]
    pub(crate) max_glossy_excess: Option<f64>,
    /// Largest allowed diffuse error flicker: how much the error changes between frames,
    /// each relative to its own brightness, so an exposure drift adds nothing (needs a
    /// report made with --frames)
    #[arg(long, allow_negative_numbers = true, value_parser = non_negative)]
    pub(crate) max_error_flicker: Option<f64>,
    /// Most energy hand-overs allowed (a track losing over half its share to a neighbour
    /// in one frame pair), e.g. 0
    #[arg(long)]
    pub(crate) max_handovers: Option<u32>,
    /// Largest allowed change of one track's share of the frame's energy between two
    /// frames, e.g. 0.02
    #[arg(long, allow_negative_numbers = true, value_parser = non_negative)]
    pub(crate) max_share_step: Option<f64>,
}

impl LimitArgs {
    /// Every comparison of `now` (the summary of the report at `path`) with the baseline
    /// and the limits; None when neither is given.
    fn findings(
        &self,
        path: &std::path::Path,
        now: &Report,
    ) -> Result<Option<Vec<check::Finding>>, probecut::Error> {
        let tolerance = parse_fraction("--tolerance", &self.tolerance)?;
        let limits: Vec<(&'static str, f64)> = [
            ("jitter_deg", self.max_jitter),
            ("energy_flicker", self.max_energy_flicker),
            ("churn", self.max_churn),
            ("diffuse_tv_ratio", self.max_diffuse_tv),
            ("glossy_tv_ratio", self.max_glossy_tv),
            ("diffuse_excess_flicker", self.max_diffuse_excess),
            ("glossy_excess_flicker", self.max_glossy_excess),
            ("diffuse_error_flicker", self.max_error_flicker),
            ("handovers", self.max_handovers.map(f64::from)),
            ("share_step", self.max_share_step),
        ]
        .into_iter()
        .filter_map(|(n, v)| v.map(|v| (n, v)))
        .collect();
        if self.baseline.is_none() && limits.is_empty() {
            return Ok(None);
        }
        let mut found = Vec::new();
        if let Some(b) = &self.baseline {
            let baseline = Report::load(b)?;
            baseline
                .settings
                .same_measures(&now.settings)
                .map_err(|message| probecut::Error::Input {
                    path: b.clone(),
                    message,
                })?;
            found.extend(check::against_baseline(
                &baseline.summary,
                &now.summary,
                tolerance,
            ));
        }
        found.extend(
            check::against_limits(&now.summary, &limits).map_err(|name| {
                probecut::Error::Input {
                    path: path.to_path_buf(),
                    message: if matches!(name, "handovers" | "share_step") {
                        format!("has no {name} (it was made by an older probecut: make it again)")
                    } else {
                        format!(
                        "has no {name} (make the report with --frames for the exact comparisons)"
                    )
                    },
                }
            })?,
        );
        Ok(Some(found))
    }
}

pub(crate) fn check_reports(args: CheckArgs) -> Result<ExitCode, probecut::Error> {
    let now = Report::load(&args.report)?;
    let Some(found) = args.limits.findings(&args.report, &now)? else {
        return Err(probecut::Error::Settings(
            "check needs --baseline or at least one --max-… limit".into(),
        ));
    };
    let failed: Vec<&check::Finding> = found.iter().filter(|f| !f.passed).collect();
    if failed.is_empty() {
        println!("probecut check: ok ({} comparisons)", found.len());
        return Ok(ExitCode::SUCCESS);
    }
    let sig = probecut::report::significant;
    for r in &failed {
        let ratio = if r.baseline != 0.0 {
            format!("×{}", sig(r.now / r.baseline))
        } else {
            "from 0".into()
        };
        println!(
            "regressed: {}: {} → {} ({ratio}; {})",
            r.measure,
            sig(r.baseline),
            sig(r.now),
            r.bound
        );
    }
    println!(
        "probecut check: {} of {} comparisons failed",
        failed.len(),
        found.len()
    );
    Ok(ExitCode::from(1))
}

#[derive(clap::Args)]
pub(crate) struct MergeArgs {
    /// Lights files of disjoint frame ranges, made with the same settings
    #[arg(required = true)]
    pub(crate) parts: Vec<PathBuf>,
    #[command(flatten)]
    pub(crate) out: OutputArgs,
    /// No notes on stderr (errors and warnings still print); taken by every command
    #[arg(short, long)]
    pub(crate) quiet: bool,
}

pub(crate) fn merge(args: MergeArgs) -> Result<ExitCode, probecut::Error> {
    let format = args.out.format()?;
    if let Some(out) = &args.out.output {
        probecut::io::check_output(out, args.parts.iter().map(|p| p.as_path()))?;
    }
    let files = args
        .parts
        .iter()
        .map(|p| {
            LightsFile::load(p).map(|mut f| {
                rebase(&mut f, p, args.out.output.as_deref());
                (p.clone(), f)
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    if !args.quiet && files.iter().any(|(_, f)| f.tracking.is_some()) {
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
    let failed: Vec<(i64, String)> = merged
        .failed
        .iter()
        .map(|f| (f.frame, f.error.clone()))
        .collect();
    let named = (merged.frames.len() + merged.failed.len()) as u64 + merged.missing.count;
    Ok(print_failures(&failed, &merged.missing, named))
}
