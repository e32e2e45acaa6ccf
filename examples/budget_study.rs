//! The count-budget study: `--max-error` on sequences. Each sequence kind of
//! `tests/common/motions.rs` named below (a turn, a lamp switching on, the same lamp switching
//! off, an exposure drift, noise; 24 frames) and every combined shot (`motions::SHOTS`, 32
//! frames) is made from the ten probes of `sequences/probes/` and `more/` and cut at a
//! diffuse error bound E (default 1%) two ways: the per-frame adaptive cut (each frame's smallest count, the
//! variance split) and the coherent adaptive cut ([`CoherentCut::adaptive`]). Both are
//! tracked and measured against exact integration of every frame.
//!
//! `cargo run --release --example budget_study [E]`
//!
//! It prints, for the coherent cut against the per-frame one: the worst frame's measured
//! error over E, the largest per-frame ratio of light counts, the counts' range, the
//! diffuse excess flicker of both and its ratio, the coherent cut's excess flicker over
//! that of the fixed-count coherent cut at its median count, how many times the count
//! changed, and the churn (tracks ended + begun) at those frames (frame:±n→churn).
//!
//! `cargo run --release --example budget_study -- --min-share S` does the same for a
//! minimum share S of each frame's energy per light at 64 lights: the per-frame variance
//! cut with `--min-share` against the coherent variance cut with it
//! ([`CoherentCut::with_min_share`]); the first column is then the smallest light's share
//! over S (at least 1 everywhere, by construction), and the error column the mean diffuse
//! errors of both.
mod common;

use common::{motions, tracked, PROBES};

use probecut::cut::adaptive::Budget;
use probecut::cut::coherent::{CoherentCut, CountBudget};
use probecut::cut::{CutSettings, Placement, Split};
use probecut::io::frame::read_frame;
use probecut::measure::flicker::{measure, ExactFrame};
use probecut::probe::NonFinite;
use rayon::prelude::*;

const FRAMES: i64 = 24;
const MAX_LIGHTS: usize = 256;

/// What is studied: an error bound E, or a minimum share S at 64 lights.
#[derive(Clone, Copy)]
enum Study {
    MaxError(f64),
    MinShare(f64),
}

/// A percentage ("1%", "0.5") as a fraction.
fn percent(t: &str) -> Result<f64, std::num::ParseFloatError> {
    Ok(t.trim_end_matches('%').parse::<f64>()? / 100.0)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let study = match args.as_slice() {
        [flag, s] if flag == "--min-share" => Study::MinShare(percent(s)?),
        [e] => Study::MaxError(percent(e)?),
        _ => Study::MaxError(0.01),
    };
    let (target, share) = match study {
        Study::MaxError(e) => (Some(e), None),
        Study::MinShare(s) => (None, Some(s)),
    };
    let kinds = [
        "turn",
        "lamp",
        "lamp-off",
        "drift",
        "noise",
        "turn+drift",
        "turn+drift+shadow+noise",
        "lamp+turn",
        "sun+drift",
        "turn+tilt",
    ];
    let jobs: Vec<(&str, &str)> = PROBES
        .iter()
        .flat_map(|p| kinds.map(move |k| (*p, k)))
        .collect();
    let rows: Vec<String> =
        jobs.par_iter()
            .map(|&(probe, kind)| {
                let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                    .join(format!("sequences/probes/{probe}.exr"));
                let mut base = read_frame(&path, &Default::default()).expect("reads");
                base.sanitize(NonFinite::Error).expect("finite");
                // "lamp-off" is the lamp sequence backwards: the lamp switches off.
                let length = if motions::SHOTS.contains(&kind) {
                    motions::SHOT_FRAMES
                } else {
                    FRAMES
                };
                let order: Vec<i64> = match kind {
                    "lamp-off" => (0..length).rev().collect(),
                    _ => (0..length).collect(),
                };
                let made = if kind == "lamp-off" { "lamp" } else { kind };
                let frames: Vec<_> = order
                    .iter()
                    .map(|&f| motions::shot(made, &base, f).expect("kind"))
                    .collect();
                let exact: Vec<ExactFrame> = frames.iter().map(ExactFrame::of).collect();
                let settings = CutSettings::new(64, Placement::Centroid, Split::Variance).unwrap();
                let budget = Budget::new(target, MAX_LIGHTS, share).unwrap();
                let options = probecut::pipeline::ExtractOptions {
                    cut: settings,
                    budget,
                    nonfinite: NonFinite::Error,
                    ..Default::default()
                };
                let per_frame: Vec<_> = frames
                    .iter()
                    .map(|p| {
                        let mut p = p.clone();
                        probecut::pipeline::cut_frame(&mut p, &options)
                            .expect("finite")
                            .1
                    })
                    .collect();
                let mut cc = match target {
                    Some(max_error) => CoherentCut::adaptive(CountBudget {
                        max_error,
                        max_lights: MAX_LIGHTS,
                    }),
                    None => CoherentCut::new(64, Split::Variance).expect("valid count"),
                };
                if let Some(s) = share {
                    cc = cc.with_min_share(s).expect("a share");
                }
                let coherent: Vec<_> = frames.iter().map(|p| cc.cut(p)).collect();
                // The fixed-count coherent cut at the budgeted run's median count.
                let fixed_count = {
                    let mut n: Vec<usize> = coherent.iter().map(|c| c.lights.len()).collect();
                    n.sort_unstable();
                    n[n.len() / 2].max(1)
                };
                let mut fixed_cut = CoherentCut::new(fixed_count, Split::Variance).expect("valid count");
                let fixed: Vec<Vec<probecut::cut::Light>> =
                    frames.iter().map(|p| fixed_cut.cut(p).lights).collect();
                let fixed_flicker = measure(&tracked(fixed), Some(&exact))
                    .summary
                    .diffuse_excess_flicker
                    .unwrap_or(f64::NAN);
                // Error bound: the worst frame's error over E. Minimum share: the smallest
                // light's share of its frame over S.
                let worst = match study {
                    Study::MaxError(e) => {
                        coherent
                            .iter()
                            .filter_map(|c| c.error_estimate)
                            .fold(0.0, f64::max)
                            / e
                    }
                    Study::MinShare(s) => {
                        coherent
                            .iter()
                            .flat_map(|c| {
                                let total: f64 = c.lights.iter().map(|l| l.energy()).sum();
                                c.lights.iter().map(move |l| l.energy() / total)
                            })
                            .fold(f64::INFINITY, f64::min)
                            / s
                    }
                };
                let counts = |cuts: &[probecut::cut::FrameCut]| -> Vec<usize> {
                    cuts.iter().map(|c| c.lights.len()).collect()
                };
                let (np, nc) = (counts(&per_frame), counts(&coherent));
                let ratio = np
                    .iter()
                    .zip(&nc)
                    .map(|(a, b)| *b as f64 / *a as f64)
                    .fold(0.0, f64::max);
                let a = measure(
                    &tracked(per_frame.into_iter().map(|c| c.lights).collect()),
                    Some(&exact),
                );
                let b = measure(
                    &tracked(coherent.into_iter().map(|c| c.lights).collect()),
                    Some(&exact),
                );
                let births: Vec<String> = (1..nc.len())
                    .filter(|&i| nc[i] != nc[i - 1])
                    .map(|i| {
                        let p = &b.pairs[i - 1];
                        let step = nc[i] as i64 - nc[i - 1] as i64;
                        format!("{i}:{step:+}→{}", p.ended + p.begun)
                    })
                    .collect();
                let range = |v: &[usize]| {
                    format!(
                        "{}–{}",
                        v.iter().min().unwrap_or(&0),
                        v.iter().max().unwrap_or(&0)
                    )
                };
                let (fa, fb) = (
                    a.summary.diffuse_excess_flicker.unwrap_or(f64::NAN),
                    b.summary.diffuse_excess_flicker.unwrap_or(f64::NAN),
                );
                let errors = format!(
                    "{:.3}% → {:.3}%",
                    100.0 * a.summary.diffuse_error.unwrap_or(f64::NAN),
                    100.0 * b.summary.diffuse_error.unwrap_or(f64::NAN)
                );
                format!(
                "| {probe} | {kind} | {worst:.3} | {errors} | {:.2} | {} → {} | {fa:.2e} → {fb:.2e} ({:.1}) | {:.2} ({fixed_count}) | {} | {} |",
                ratio,
                range(&np),
                range(&nc),
                fa / fb,
                fb / fixed_flicker,
                births.len(),
                if births.is_empty() { "none".into() } else { births.join(", ") },
            )
            })
            .collect();
    let first = match study {
        Study::MaxError(_) => "worst error / E",
        Study::MinShare(_) => "least share / S",
    };
    println!(
        "| probe | kind | {first} | mean error per-frame → coherent | count ratio (max) | lights per-frame → coherent | excess flicker per-frame → coherent (÷) | excess flicker over the fixed-count coherent cut's (its count) | count changes | frame:±n→churn |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        println!("{r}");
    }
    Ok(())
}
