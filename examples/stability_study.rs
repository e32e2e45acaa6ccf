//! The stability study: every sequence kind of `tests/common/motions.rs` (turn, 3% noise, a
//! moving soft shadow, a slow antialiased sun, an exposure drift, a lamp switching on; 24
//! frames) and every combined shot (a turn with an exposure drift; that with a moving soft
//! shadow and noise; a lamp switching on during a turn; a sun moving under a drift; a turn
//! with a slow tilt; 32 frames), made from all ten probes of `sequences/probes/` and
//! `sequences/probes/more/`, 64 lights, cut per frame and coherently with each split,
//! measured against exact integration of every frame:
//!
//! `cargo run --release --example stability_study [PROBE [KIND]]`
//!
//! (PROBE is a name such as `courtyard` or `more/park`.) After the main table it prints,
//! for every shot, how the tracks follow the motion (whole-shot track turns against the
//! probe's, the largest share step, hand-overs, the worst pair's error flicker over the
//! median pair's), the rows whose excess flicker misses only by the exposure's part, and
//! last every target the shot misses.
//!
//! For each split it prints the coherent cut against the per-frame cut **of the same
//! split** (the targets of docs/stability.md): error ratio, excess- and error-flicker ratios, diffuse
//! TV ratio, glossy TV against the split's rigid ideal (frame 0's per-frame lights turned
//! with the probe) on the turn, error at the lamp's switch-on frame, and the light counts.
mod common;

use common::{motions, tracked, PROBES};
use probecut::measure::tracks::{track_turns, TrackTurns};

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

/// How one cut's tracks follow the shot.
struct Following {
    turns: Option<TrackTurns>,
    /// The largest change of one track's share between two frames.
    share_step: f64,
    handovers: usize,
    /// The worst pair's diffuse flicker ([`pair_flicker`]) over the median pair's (NaN
    /// when the median pair has none: a still shot with one event, or a drift, whose
    /// pairs' error flicker is rounding).
    spike: f64,
}

/// v ≤ limit (false for NaN).
fn at_most(v: f64, limit: f64) -> bool {
    v <= limit
}

/// Error flicker at most this is rounding: the cut's error did not change.
const ROUNDING: f64 = 1e-9;

/// Whether a shot's exposure drifts: it is held to the error flicker, which leaves the
/// gain out (under a gain g(t) that the cut follows, ΔL − ΔT = Δg·(L₀ − T₀): the excess
/// flicker of any cut that exposure does not decide is the gain step times its error).
/// Other shots are held to the excess flicker.
fn drifts(kind: &str) -> bool {
    kind.contains("drift")
}

/// The pairs' diffuse flicker a shot is held to ([`drifts`]), sorted.
fn pair_flicker(m: &Measures, drift: bool) -> Vec<f64> {
    let mut pairs: Vec<f64> = m
        .pairs
        .iter()
        .filter_map(|p| {
            if drift {
                p.diffuse_error_flicker
            } else {
                p.diffuse_excess_flicker
            }
        })
        .collect();
    pairs.sort_by(f64::total_cmp);
    pairs
}

/// Error flicker per-frame → coherent (÷), "rounding" where both are.
fn error_flicker(a: f64, b: f64) -> String {
    if a <= ROUNDING && b <= ROUNDING {
        "rounding".into()
    } else {
        format!("{a:.2e} → {b:.2e} ({:.1})", a / b)
    }
}

/// Whether the coherent cut's error flicker `b` is at least 3× lower than the per-frame
/// cut's `a` (or rounding).
fn flickers_less(a: f64, b: f64) -> bool {
    b <= ROUNDING || at_most(3.0, a / b)
}

fn following(
    tracked: &[probecut::measure::flicker::TrackedFrame],
    m: &Measures,
    drift: bool,
) -> Following {
    let pairs = pair_flicker(m, drift);
    let spike = match (pairs.last(), pairs.get(pairs.len() / 2)) {
        (Some(max), Some(med)) if *med > ROUNDING => max / med,
        _ => f64::NAN,
    };
    Following {
        turns: track_turns(tracked),
        share_step: m.summary.share_step.unwrap_or(0.0),
        handovers: m.handovers.len(),
        spike,
    }
}

/// One split's results on one sequence.
struct Row {
    split: Split,
    per_frame: Measures,
    /// The per-frame cut smoothed along its tracks, each frame's energy re-integrated.
    smoothed: Measures,
    coherent: Measures,
    rigid: Option<Measures>,
    counts: (usize, usize),
    per_frame_following: Following,
    coherent_following: Following,
    /// Farm chunks of a combined shot ([`farm`]).
    farm: Option<Farm>,
}

/// Frames per farm chunk of a combined shot: chunks [0, 10), [10, 20), [20, 32).
const CHUNK: i64 = 10;
/// Frames each chunk after the first cuts before its own and does not write.
const WARMUP: i64 = 8;

/// Farm chunks of a shot, each cut coherently on its own after a warm-up, merged, against
/// the whole run.
struct Farm {
    /// Each boundary pair's diffuse flicker ([`pair_flicker`]) over the whole run's
    /// median pair's.
    steps: Vec<f64>,
    /// The largest over the chunks' written frames (after the first chunk) of the
    /// energy-weighted mean angle from each chunk light to the nearest whole-run light, in
    /// degrees.
    offset_deg: f64,
}

fn farm(
    frames: &[probecut::probe::Probe],
    exact: &[ExactFrame],
    split: Split,
    whole: &[Vec<Light>],
    whole_measures: &Measures,
    kind: &str,
) -> Farm {
    let n = frames.len() as i64;
    let starts: Vec<i64> = (0..n)
        .step_by(CHUNK as usize)
        .filter(|&s| n - s >= CHUNK)
        .collect();
    let mut merged: Vec<Vec<Light>> = Vec::new();
    for (i, &start) in starts.iter().enumerate() {
        let end = starts.get(i + 1).copied().unwrap_or(n);
        let mut cut = CoherentCut::new(LIGHTS, split).expect("valid count");
        for f in (start - WARMUP).max(0)..end {
            let lights = cut.cut(&frames[f as usize]).lights;
            if f >= start {
                merged.push(lights);
            }
        }
    }
    let m = measure(&tracked(merged.clone()), Some(exact));
    let drift = drifts(kind);
    let pairs = pair_flicker(whole_measures, drift);
    let median = pairs.get(pairs.len() / 2).copied().unwrap_or(f64::NAN);
    let steps = starts[1..]
        .iter()
        .map(|&b| {
            let p = &m.pairs[b as usize - 1];
            let step = if drift {
                p.diffuse_error_flicker
            } else {
                p.diffuse_excess_flicker
            };
            step.unwrap_or(f64::NAN) / median
        })
        .collect();
    let offset_deg = (starts[1]..n)
        .map(|f| {
            let (chunk, run) = (&merged[f as usize], &whole[f as usize]);
            let (mut sum, mut weight) = (0.0, 0.0);
            for l in chunk {
                let nearest = run
                    .iter()
                    .map(|r| probecut::sphere::angle_between(l.direction, r.direction))
                    .fold(f64::INFINITY, f64::min);
                sum += l.energy() * nearest;
                weight += l.energy();
            }
            (sum / weight).to_degrees()
        })
        .fold(0.0, f64::max);
    Farm { steps, offset_deg }
}

fn study(probe: &str, kind: &str) -> Result<Vec<Row>, String> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("sequences/probes/{probe}.exr"));
    let shot = motions::SHOTS.contains(&kind);
    let length = if shot { motions::SHOT_FRAMES } else { FRAMES };
    let mut base = read_frame(&path, &Default::default()).map_err(|e| e.to_string())?;
    base.sanitize(NonFinite::Error)
        .map_err(|n| format!("{n} non-finite pixels"))?;
    let frames: Vec<_> = (0..length)
        .map(|f| motions::shot(kind, &base, f).ok_or(format!("unknown kind {kind:?}")))
        .collect::<Result<_, _>>()?;
    let exact: Vec<ExactFrame> = frames.iter().map(ExactFrame::of).collect();
    let mut rows = Vec::new();
    for split in [Split::Median, Split::Variance] {
        let settings =
            CutSettings::new(LIGHTS, Placement::Centroid, split).expect("valid settings");
        let mut ws = Workspace::default();
        let per_frame: Vec<Vec<Light>> =
            frames.iter().map(|p| ws.cut(p, &settings).lights).collect();
        let mut cut = CoherentCut::new(LIGHTS, split).expect("valid count");
        let coherent: Vec<Vec<Light>> = frames.iter().map(|p| cut.cut(p).lights).collect();
        let counts = coherent
            .iter()
            .map(Vec::len)
            .fold((usize::MAX, 0), |(lo, hi), n| (lo.min(n), hi.max(n)));
        let rigid = (kind == "turn").then(|| {
            let first = &per_frame[0];
            let turned = (0..length)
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
        let whole = coherent.clone();
        let coherent = tracked(coherent);
        let (per_frame_measures, coherent_measures) = (
            measure(&per_frame, Some(&exact)),
            measure(&coherent, Some(&exact)),
        );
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
        let farm = shot.then(|| farm(&frames, &exact, split, &whole, &coherent_measures, kind));
        rows.push(Row {
            farm,
            split,
            smoothed: measure(&smoothed, Some(&exact)),
            per_frame_following: following(&per_frame, &per_frame_measures, drifts(kind)),
            coherent_following: following(&coherent, &coherent_measures, drifts(kind)),
            per_frame: per_frame_measures,
            coherent: coherent_measures,
            rigid,
            counts,
        });
    }
    Ok(rows)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let probes: Vec<String> = match std::env::args().nth(1) {
        Some(p) => vec![p],
        None => PROBES.iter().map(|p| p.to_string()).collect(),
    };
    let kinds: Vec<String> = match std::env::args().nth(2) {
        Some(k) => vec![k],
        None => motions::KINDS
            .iter()
            .chain(&motions::SHOTS)
            .map(|k| k.to_string())
            .collect(),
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
        "| probe | kind | split | error per-frame → coherent (×) | excess flicker per-frame → coherent (÷) | error flicker per-frame → coherent (÷) | diffuse TV | glossy TV (rigid) | lamp-on error (×) | lights |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (probe, kind, rows) in &results {
        for r in rows {
            let (a, b) = (&r.per_frame.summary, &r.coherent.summary);
            let v = |x: Option<f64>| x.unwrap_or(f64::NAN);
            let (ea, eb) = (v(a.diffuse_error), v(b.diffuse_error));
            let (fa, fb) = (v(a.diffuse_excess_flicker), v(b.diffuse_excess_flicker));
            let (ra, rb) = (v(a.diffuse_error_flicker), v(b.diffuse_error_flicker));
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
                "| {probe} | {kind} | {:?} | {:.3}% → {:.3}% ({:.2}) | {:.2e} → {:.2e} ({:.1}) | {} | {:.3} | {glossy} | {lamp} | {}–{} |",
                r.split,
                ea * 100.0,
                eb * 100.0,
                eb / ea,
                fa,
                fb,
                fa / fb,
                error_flicker(ra, rb),
                v(b.diffuse_tv_ratio),
                r.counts.0,
                r.counts.1,
            );
        }
    }
    println!();
    println!("How the tracks follow the motion (per-frame → coherent): whole-shot tracks' turn (energy-weighted median, brightest) against the probe's, the largest share step, hand-overs, and the worst pair's flicker over the median pair's (excess flicker; error flicker under a drift):");
    println!();
    println!("| probe | kind | split | probe turn | median track | brightest track | share step | hand-overs | worst/median pair |");
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut misses = Vec::new();
    let mut floor = Vec::new();
    for (probe, kind, rows) in &results {
        let length = if motions::SHOTS.contains(&kind.as_str()) {
            motions::SHOT_FRAMES
        } else {
            FRAMES
        };
        let turn = motions::yaw(kind, length - 1);
        for r in rows {
            let (a, b) = (&r.per_frame_following, &r.coherent_following);
            let t = |f: &Following, g: fn(&TrackTurns) -> f64| f.turns.as_ref().map_or(f64::NAN, g);
            let (med, bright) = (
                |t: &TrackTurns| t.median_deg,
                |t: &TrackTurns| t.brightest_deg,
            );
            println!(
                "| {probe} | {kind} | {:?} | {turn:.1}° | {:.1}° → {:.1}° | {:.1}° → {:.1}° | {:.3} → {:.3} | {} → {} | {:.1} → {:.1} |",
                r.split,
                t(a, med),
                t(b, med),
                t(a, bright),
                t(b, bright),
                a.share_step,
                b.share_step,
                a.handovers,
                b.handovers,
                a.spike,
                b.spike,
            );
            // The targets of a shot (docs/stability.md), for the coherent cut against the
            // per-frame cut of the same split.
            let v = |x: Option<f64>| x.unwrap_or(f64::NAN);
            let (sa, sb) = (&r.per_frame.summary, &r.coherent.summary);
            let error = v(sb.diffuse_error) / v(sa.diffuse_error);
            let flicker = v(sa.diffuse_excess_flicker) / v(sb.diffuse_excess_flicker);
            let (ra, rb) = (v(sa.diffuse_error_flicker), v(sb.diffuse_error_flicker));
            let mut miss = Vec::new();
            if !at_most(error, 1.10) {
                miss.push(format!("error ×{error:.2}"));
            }
            if !drifts(kind) {
                if !at_most(3.0, flicker) {
                    miss.push(format!("flicker ÷{flicker:.1}"));
                }
            } else if !flickers_less(ra, rb) {
                miss.push(format!(
                    "flicker ÷{flicker:.1} (error flicker ÷{:.1})",
                    ra / rb
                ));
            } else if !at_most(3.0, flicker) {
                floor.push(format!(
                    "| {probe} | {kind} | {:?} | ÷{flicker:.1} | {} |",
                    r.split,
                    error_flicker(ra, rb)
                ));
            }
            if r.counts != (LIGHTS, LIGHTS) {
                miss.push(format!("lights {}–{}", r.counts.0, r.counts.1));
            }
            if turn != 0.0 {
                for (name, got) in [("median", t(b, med)), ("brightest", t(b, bright))] {
                    if !at_most((got - turn).abs(), 0.1 * turn.abs()) {
                        miss.push(format!("{name} track {got:.1}° of {turn:.1}°"));
                    }
                }
            }
            if kind.contains("turn") && kind.contains("drift") && !at_most(b.share_step, 0.02) {
                miss.push(format!("share step {:.3}", b.share_step));
            }
            // A shot still until one event (the lamp) has no median pair to compare with.
            if b.spike.is_finite() && !at_most(b.spike, 5.0) {
                miss.push(format!("spike {:.1}", b.spike));
            }
            if !miss.is_empty() {
                misses.push(format!(
                    "| {probe} | {kind} | {:?} | {} |",
                    r.split,
                    miss.join("; ")
                ));
            }
        }
    }
    println!();
    println!("Farm chunks of the combined shots (coherent cut; chunks of {CHUNK} frames, the last 12, each after {WARMUP} warm-up frames, merged): each boundary step's diffuse flicker over the whole run's median step (excess; error flicker under a drift), and the largest energy-weighted mean angle of a chunk's lights from the whole run's:");
    println!();
    println!("| probe | kind | split | boundary steps (× median) | lights from the whole run's |");
    println!("|---|---|---|---|---|");
    for (probe, kind, rows) in &results {
        for r in rows {
            let Some(f) = &r.farm else { continue };
            let steps: Vec<String> = f.steps.iter().map(|s| format!("{s:.2}")).collect();
            println!(
                "| {probe} | {kind} | {:?} | {} | {:.3}° |",
                r.split,
                steps.join(", "),
                f.offset_deg
            );
            let worst = f.steps.iter().copied().fold(0.0, f64::max);
            if !at_most(worst, 2.0) || !at_most(f.offset_deg, 0.5) {
                misses.push(format!(
                    "| {probe} | {kind} | {:?} | farm: steps {}, lights {:.2}° from the whole run's |",
                    r.split,
                    steps.join("/"),
                    f.offset_deg
                ));
            }
        }
    }
    println!();
    println!("Shots with an exposure drift whose excess flicker is less than 3× lower only by the exposure's part (their error flicker, which leaves it out, is ≥ 3× lower; under a gain g(t) that the cut follows, ΔL − ΔT = Δg·(L₀ − T₀), so the excess flicker of two such cuts is in the ratio of their errors): {} rows", floor.len());
    println!();
    println!(
        "| probe | kind | split | excess flicker (÷) | error flicker per-frame → coherent (÷) |"
    );
    println!("|---|---|---|---|---|");
    for f in &floor {
        println!("{f}");
    }
    println!();
    println!("Targets missed (error ≤ 1.10×, excess flicker ≥ 3× lower (the error flicker under a drift), exactly {LIGHTS} lights, tracks within 10% of the turn, share step ≤ 0.02 under a turn with a drift, worst pair ≤ 5× the median pair; farm boundary steps ≤ 2× the median step and chunk lights within 0.5° of the whole run's): {} lines for {} rows", misses.len(), 2 * results.len());
    println!();
    println!("| probe | kind | split | missed |");
    println!("|---|---|---|---|");
    for m in &misses {
        println!("{m}");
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
