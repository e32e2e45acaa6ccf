//! The stability study: every sequence kind of `tests/common/motions.rs` (turn, 3% noise, a
//! moving soft shadow, a slow antialiased sun, an exposure drift, a lamp switching on), made
//! from both shipped probes, 64 lights, 24 frames, cut per frame and coherently with each
//! split, measured against exact integration of every frame:
//!
//! `cargo run --release --example stability_study [PROBE [KIND]]`
//!
//! For each split it prints the coherent cut against the per-frame cut **of the same
//! split** (the targets of docs/stability.md): error ratio, excess-flicker ratio, diffuse
//! TV ratio, glossy TV against the split's rigid ideal (frame 0's per-frame lights turned
//! with the probe) on the turn, error at the lamp's switch-on frame, and the light counts.
mod common;

use common::{motions, tracked};

use probecut::cut::coherent::CoherentCut;
use probecut::cut::{CutSettings, Light, Placement, Split, Workspace};
use probecut::io::frame::read_frame;
use probecut::measure::flicker::{measure, ExactFrame, Measures};
use probecut::probe::NonFinite;
use probecut::temporal::smooth::{smooth_with_probes, SmoothSettings};
use probecut::temporal::track::MatchSettings;
use rayon::prelude::*;

const LIGHTS: usize = 64;
const FRAMES: i64 = 24;

/// One split's results on one sequence.
struct Row {
    split: Split,
    per_frame: Measures,
    /// The per-frame cut smoothed along its tracks, each frame's energy re-integrated.
    smoothed: Measures,
    coherent: Measures,
    rigid: Option<Measures>,
    counts: (usize, usize),
}

fn study(probe: &str, kind: &str) -> Result<Vec<Row>, String> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("sequences/probes/{probe}.exr"));
    let mut base = read_frame(&path, &Default::default()).map_err(|e| e.to_string())?;
    base.sanitize(NonFinite::Error)
        .map_err(|n| format!("{n} non-finite pixels"))?;
    let frames: Vec<_> = (0..FRAMES)
        .map(|f| motions::frame(kind, &base, f).ok_or(format!("unknown kind {kind:?}")))
        .collect::<Result<_, _>>()?;
    let exact: Vec<ExactFrame> = frames.iter().map(ExactFrame::of).collect();
    let mut rows = Vec::new();
    for split in [Split::Median, Split::Variance] {
        let settings = CutSettings {
            lights: LIGHTS,
            placement: Placement::Centroid,
            split,
        };
        let mut ws = Workspace::default();
        let per_frame: Vec<Vec<Light>> =
            frames.iter().map(|p| ws.cut(p, &settings).lights).collect();
        let mut cut = CoherentCut::new(LIGHTS, split);
        let coherent: Vec<Vec<Light>> = frames.iter().map(|p| cut.cut(p).lights).collect();
        let counts = coherent
            .iter()
            .map(Vec::len)
            .fold((usize::MAX, 0), |(lo, hi), n| (lo.min(n), hi.max(n)));
        let rigid = (kind == "turn").then(|| {
            let first = &per_frame[0];
            let turned = (0..FRAMES)
                .map(|f| {
                    first
                        .iter()
                        .map(|l| {
                            let [u, v] = l.uv();
                            let u = (u - 0.25 * f as f64 / 360.0).rem_euclid(1.0);
                            Light {
                                direction: probecut::sphere::direction_from_uv(u, v),
                                ..*l
                            }
                        })
                        .collect()
                })
                .collect();
            measure(&tracked(turned), Some(&exact))
        });
        let per_frame = tracked(per_frame);
        let smoothed = smooth_with_probes(
            &per_frame,
            &frames,
            &SmoothSettings::default(),
            &MatchSettings::default(),
        )
        .map_err(|e| {
            format!(
                "smoothing: frames {} and {} too crowded",
                e.pair,
                e.pair + 1
            )
        })?;
        rows.push(Row {
            split,
            smoothed: measure(&smoothed, Some(&exact)),
            per_frame: measure(&per_frame, Some(&exact)),
            coherent: measure(&tracked(coherent), Some(&exact)),
            rigid,
            counts,
        });
    }
    Ok(rows)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let probes: Vec<String> = match std::env::args().nth(1) {
        Some(p) => vec![p],
        None => vec!["courtyard".into(), "sunrise".into()],
    };
    let kinds: Vec<String> = match std::env::args().nth(2) {
        Some(k) => vec![k],
        None => motions::KINDS.iter().map(|k| k.to_string()).collect(),
    };
    let jobs: Vec<(String, String)> = probes
        .iter()
        .flat_map(|p| kinds.iter().map(move |k| (p.clone(), k.clone())))
        .collect();
    let results: Vec<Result<Vec<Row>, String>> =
        jobs.par_iter().map(|(p, k)| study(p, k)).collect();
    let results: Vec<(String, String, Vec<Row>)> = jobs
        .into_iter()
        .zip(results)
        .map(|((p, k), r)| r.map(|r| (p, k, r)))
        .collect::<Result<_, _>>()?;
    println!(
        "| probe | kind | split | error per-frame → coherent (×) | excess flicker per-frame → coherent (÷) | diffuse TV | glossy TV (rigid) | lamp-on error (×) | lights |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for (probe, kind, rows) in &results {
        for r in rows {
            let (a, b) = (&r.per_frame.summary, &r.coherent.summary);
            let v = |x: Option<f64>| x.unwrap_or(f64::NAN);
            let (ea, eb) = (v(a.diffuse_error), v(b.diffuse_error));
            let (fa, fb) = (v(a.diffuse_excess_flicker), v(b.diffuse_excess_flicker));
            let glossy = match &r.rigid {
                Some(rigid) => format!(
                    "{:.3} ({:.3})",
                    v(b.glossy_tv_ratio),
                    v(rigid.summary.glossy_tv_ratio)
                ),
                None => format!("{:.3}", v(b.glossy_tv_ratio)),
            };
            let lamp = if *kind == "lamp" {
                let at = |m: &Measures| {
                    m.frames
                        .iter()
                        .find(|f| f.frame == motions::LAMP_ON)
                        .and_then(|f| f.diffuse_error)
                        .unwrap_or(f64::NAN)
                };
                format!("{:.2}", at(&r.coherent) / at(&r.per_frame))
            } else {
                String::new()
            };
            println!(
                "| {probe} | {kind} | {:?} | {:.3}% → {:.3}% ({:.2}) | {:.2e} → {:.2e} ({:.1}) | {:.3} | {glossy} | {lamp} | {}–{} |",
                r.split,
                ea * 100.0,
                eb * 100.0,
                eb / ea,
                fa,
                fb,
                fa / fb,
                v(b.diffuse_tv_ratio),
                r.counts.0,
                r.counts.1,
            );
        }
    }
    println!();
    println!("`smooth --frames` on the per-frame cut (directions along tracks, each frame's own energy):");
    println!();
    println!("| probe | kind | split | excess flicker per-frame → smoothed (÷) | error per-frame → smoothed (×) |");
    println!("|---|---|---|---|---|");
    for (probe, kind, rows) in &results {
        for r in rows {
            let v = |x: Option<f64>| x.unwrap_or(f64::NAN);
            let (a, b) = (&r.per_frame.summary, &r.smoothed.summary);
            println!(
                "| {probe} | {kind} | {:?} | {:.2e} → {:.2e} ({:.1}) | {:.3}% → {:.3}% ({:.2}) |",
                r.split,
                v(a.diffuse_excess_flicker),
                v(b.diffuse_excess_flicker),
                v(a.diffuse_excess_flicker) / v(b.diffuse_excess_flicker),
                v(a.diffuse_error) * 100.0,
                v(b.diffuse_error) * 100.0,
                v(b.diffuse_error) / v(a.diffuse_error),
            );
        }
    }
    Ok(())
}
