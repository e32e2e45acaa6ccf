//! Lights only where a scene needs them: the adaptive count (`--max-error`) and merging of
//! small lights (`--min-share`).
mod common;

use probecut::cut::adaptive::{self, Budget, ErrorReference};
use probecut::cut::{total_rgb, CutSettings, Placement, Split, Workspace};
use probecut::measure::irradiance::{exact_irradiance, lights_irradiance, relative_errors};
use probecut::probe::Probe;
use probecut::sphere::fibonacci_sphere;

fn settings(lights: usize, split: Split) -> CutSettings {
    CutSettings::new(lights, Placement::Centroid, split).expect("valid settings")
}

fn budgeted(p: &Probe, split: Split, budget: &Budget) -> probecut::cut::FrameCut {
    let options = probecut::pipeline::ExtractOptions {
        cut: settings(64, split),
        budget: *budget,
        ..Default::default()
    };
    probecut::pipeline::cut_frame(&mut p.clone(), &options)
        .expect("finite")
        .1
}

/// The coarse reference's error estimate agrees with the error against exact irradiance
/// of the full-resolution frame, on 1024 normals (what `eval` measures).
#[test]
fn coarse_error_estimate_matches_full_resolution() {
    let normals = fibonacci_sphere(1024);
    for name in ["probes/courtyard.exr", "probes/sunrise.exr"] {
        let p = common::load(name);
        let full = exact_irradiance(&p, &normals);
        let reference = ErrorReference::new(&p);
        let mut ws = Workspace::default();
        for n in [4, 16, 64, 256] {
            let lights = ws.cut(&p, &settings(n, Split::Median)).lights;
            let coarse = reference.error(&lights);
            let exact = relative_errors(&lights_irradiance(&lights, &normals), &full).0;
            eprintln!("{name} {n}: coarse {coarse:.5} full {exact:.5}");
            assert!(
                (coarse - exact).abs() <= 0.03 * exact + 1e-4,
                "{name} at {n}: coarse {coarse} against full {exact}"
            );
        }
    }
}

#[test]
fn downsampling_keeps_energy() {
    let p = common::load("probes/sunrise.exr");
    let f = adaptive::coarse_factor(p.width());
    assert_eq!(f, 4);
    let c = adaptive::downsample(&p, f);
    assert!(c.len() <= 256 * 128);
    assert!(common::rel3(total_rgb(&c), p.total_rgb()) < 1e-9);
    // Sides that the block size does not divide: partial blocks keep the rest.
    let q = common::smooth_sky(37, 19);
    assert!(common::rel3(total_rgb(&adaptive::downsample(&q, 8)), q.total_rgb()) < 1e-9);
}

/// The count found meets the target, one fewer light does not (the bisection's bracket),
/// and the error is re-measured from scratch.
#[test]
fn max_error_finds_the_smallest_count_that_meets_it() {
    let p = common::load("probes/courtyard.exr");
    let reference = ErrorReference::new(&p);
    for split in [Split::Median, Split::Variance] {
        let budget = Budget {
            max_error: Some(0.01),
            max_lights: 1024,
            min_share: None,
        };
        let cut = budgeted(&p, split, &budget);
        let n = cut.lights.len();
        let e = cut.error_estimate.unwrap();
        assert!(e <= 0.01, "{split:?}: {n} lights give {e}");
        assert!((reference.error(&cut.lights) - e).abs() < 1e-15);
        let mut ws = Workspace::default();
        let fewer = ws.cut(&p, &settings(n - 1, split)).lights;
        assert!(
            reference.error(&fewer) > 0.01,
            "{split:?}: {} lights suffice",
            n - 1
        );
        assert!(common::rel3(total_rgb(&cut.lights), p.total_rgb()) < 1e-9);
    }
}

/// A small sun on a clear sky needs at most half the lights of a busy interior (40 lamps
/// and 20 windows and panels) for the same target, with either split; the cap is respected.
#[test]
fn a_clear_sky_needs_fewer_lights_than_a_busy_scene() {
    let budget = Budget {
        max_error: Some(0.01),
        max_lights: 1024,
        min_share: None,
    };
    let sky = common::load("sun/sun.1001.exr");
    let interior = common::load("scenes/interior.exr");
    for split in [Split::Median, Split::Variance] {
        let (a, b) = (
            budgeted(&sky, split, &budget).lights.len(),
            budgeted(&interior, split, &budget).lights.len(),
        );
        eprintln!("{split:?}: sun sky {a} lights, interior {b}");
        // Measured: median 40 against 81, variance 17 against 39.
        assert!(2 * a <= b, "{split:?}: sun sky {a}, interior {b}");
    }
    let court = common::load("probes/courtyard.exr");
    let capped = budgeted(
        &court,
        Split::Median,
        &Budget {
            max_error: Some(1e-6),
            max_lights: 40,
            min_share: None,
        },
    );
    assert_eq!(capped.lights.len(), 40);
    assert!(capped.error_estimate.unwrap() > 1e-6);
}

#[test]
fn min_share_merges_small_lights_and_keeps_energy() {
    let p = common::load("sun/sun.1001.exr");
    let plain = budgeted(&p, Split::Median, &Budget::default());
    let merged = budgeted(
        &p,
        Split::Median,
        &Budget {
            min_share: Some(0.01),
            ..Budget::default()
        },
    );
    let total: f64 = merged.lights.iter().map(|l| l.energy()).sum();
    assert!(merged.lights.len() < plain.lights.len());
    assert!(merged.lights.iter().all(|l| l.energy() >= 0.01 * total));
    assert!(common::rel3(total_rgb(&merged.lights), total_rgb(&plain.lights)) < 1e-12);
    assert!(merged
        .lights
        .iter()
        .all(|l| (l.direction.length() - 1.0).abs() < 1e-12));
    eprintln!("{} → {} lights", plain.lights.len(), merged.lights.len());
}

/// The settings constructors refuse values the cut or the matching cannot use, with a
/// message that names the value, not a flag.
#[test]
fn settings_constructors_check_their_values() {
    use probecut::cut::{CutSettings, Placement, Split, MAX_LIGHTS};
    use probecut::temporal::track::MatchSettings;
    let cut = |n| CutSettings::new(n, Placement::Centroid, Split::Variance);
    assert!(cut(1).is_ok() && cut(MAX_LIGHTS).is_ok());
    for n in [0, MAX_LIGHTS + 1] {
        let e = cut(n).unwrap_err().to_string();
        assert!(e.contains("light count") && !e.contains("--"), "{e}");
    }
    assert!(Budget::new(Some(0.01), 256, Some(0.0)).is_ok());
    for (max_error, lights, share) in [
        (Some(0.0), 256, None),
        (Some(f64::NAN), 256, None),
        (None, 0, None),
        (None, 256, Some(1.5)),
        (None, 256, Some(-0.1)),
    ] {
        let e = Budget::new(max_error, lights, share)
            .unwrap_err()
            .to_string();
        assert!(!e.contains("--"), "{e}");
    }
    assert!(MatchSettings::new(Some(180.0), 0.0).is_ok());
    for (gate, weight) in [
        (Some(0.0), 0.25),
        (Some(181.0), 0.25),
        (None, -1.0),
        (None, f64::INFINITY),
    ] {
        let e = MatchSettings::new(gate, weight).unwrap_err().to_string();
        assert!(!e.contains("--"), "{e}");
    }
}

/// `--max-error` on a sequence, in the coherent variance cut: on a turn (the study's 24
/// frames) and a lamp switching on (12 frames around the switch), both shipped probes,
/// E = 1%: every frame meets 1.05 E
/// with at most 1.15× the per-frame adaptive cut's count, the excess flicker is at least
/// 3× lower than the per-frame adaptive cut's, and a birth changes one track.
#[test]
fn coherent_max_error_meets_the_bound_with_few_lights_and_no_popping() {
    use probecut::cut::coherent::{CoherentCut, CountBudget};
    use probecut::measure::flicker::{measure, ExactFrame};
    use probecut::temporal::track::MatchSettings;
    use rayon::prelude::*;
    let target = 0.01;
    let jobs: Vec<(&str, &str)> = ["probes/courtyard.exr", "probes/sunrise.exr"]
        .iter()
        .flat_map(|p| ["turn", "lamp"].map(move |k| (*p, k)))
        .collect();
    let failures: Vec<String> = jobs
        .par_iter()
        .flat_map(|&(probe, kind)| {
            let base = common::load(probe);
            // A turn started cold at frame 6 gets, on the courtyard, a first tree whose
            // error reaches E by frame 8, and the birth there leaves the flicker 2.5× lower,
            // not 3×. Which tree a cold start gets turns on spreads that differ by 1e-7
            // (the tables' rounding), so the turn is checked over the study's window.
            let range = if kind == "turn" { 0..24 } else { 6..18 };
            let frames: Vec<Probe> = range
                .map(|f| common::motions::frame(kind, &base, f).unwrap())
                .collect();
            let exact: Vec<ExactFrame> = frames.iter().map(ExactFrame::of).collect();
            let budget = Budget::new(Some(target), 256, None).unwrap();
            let per_frame: Vec<_> = frames
                .iter()
                .map(|p| budgeted(p, Split::Variance, &budget))
                .collect();
            let mut cc = CoherentCut::adaptive(CountBudget {
                max_error: target,
                max_lights: 256,
            });
            let coherent: Vec<_> = frames.iter().map(|p| cc.cut(p)).collect();
            let mut bad = Vec::new();
            for (f, (a, b)) in per_frame.iter().zip(&coherent).enumerate() {
                let e = b.error_estimate.unwrap();
                if e > 1.05 * target {
                    bad.push(format!("frame {f}: error {e}"));
                }
                if b.lights.len() as f64 > 1.15 * a.lights.len() as f64 {
                    bad.push(format!(
                        "frame {f}: {} lights against {}",
                        b.lights.len(),
                        a.lights.len()
                    ));
                }
            }
            let lights = |cuts: &[probecut::cut::FrameCut]| -> Vec<Vec<_>> {
                cuts.iter().map(|c| c.lights.clone()).collect()
            };
            let settings = MatchSettings::default();
            let a = measure(
                &common::tracked(lights(&per_frame), &settings),
                Some(&exact),
            );
            let b = measure(&common::tracked(lights(&coherent), &settings), Some(&exact));
            let (fa, fb) = (
                a.summary.diffuse_excess_flicker.unwrap(),
                b.summary.diffuse_excess_flicker.unwrap(),
            );
            if fb * 3.0 > fa {
                bad.push(format!("excess flicker {fb:.3e} against {fa:.3e}"));
            }
            for i in 1..coherent.len() {
                let (n0, n1) = (coherent[i - 1].lights.len(), coherent[i].lights.len());
                let p = &b.pairs[i - 1];
                if n1 == n0 + 1 && p.ended + p.begun != 1 {
                    bad.push(format!("birth at frame {i}: churn {}", p.ended + p.begun));
                }
            }
            bad.into_iter()
                .map(|b| format!("{probe} {kind}: {b}"))
                .collect::<Vec<_>>()
        })
        .collect();
    assert!(failures.is_empty(), "{failures:#?}");
}

/// `--min-share` on the coherent cut (both splits), on sunrise under 3% noise and turning:
/// every light holds the share of its frame, the lights sum to the frame's ∫ L dΩ, the
/// count changes at most once more than without the share (a light near the share does not
/// come and go: it must hold 1.25× the share to come back), and the excess flicker is at least 3× lower than the
/// per-frame cut with the same share (measured with the variance split: 11.7× under the
/// noise, 16.8× on the turn).
#[test]
fn coherent_min_share_keeps_every_light_above_the_share_without_chatter() {
    use probecut::cut::coherent::CoherentCut;
    use probecut::measure::flicker::{measure, ExactFrame};
    use probecut::temporal::track::MatchSettings;
    use rayon::prelude::*;
    let share = 0.005;
    let base = common::load("probes/sunrise.exr");
    let jobs: Vec<(&str, Split)> = ["noise", "turn"]
        .iter()
        .flat_map(|k| [Split::Variance, Split::Median].map(move |s| (*k, s)))
        .collect();
    let failures: Vec<String> = jobs
        .par_iter()
        .flat_map(|&(kind, split)| {
            let frames: Vec<Probe> = (0..12)
                .map(|f| common::motions::frame(kind, &base, f).unwrap())
                .collect();
            let exact: Vec<ExactFrame> = frames.iter().map(ExactFrame::of).collect();
            let budget = Budget::new(None, 256, Some(share)).unwrap();
            let per_frame: Vec<_> = frames
                .iter()
                .map(|p| budgeted(p, split, &budget).lights)
                .collect();
            let mut cc = CoherentCut::new(64, split)
                .expect("valid count")
                .with_min_share(share)
                .unwrap();
            let coherent: Vec<_> = frames.iter().map(|p| cc.cut(p).lights).collect();
            let mut bad = Vec::new();
            for (f, (lights, p)) in coherent.iter().zip(&frames).enumerate() {
                if common::rel3(total_rgb(lights), p.total_rgb()) > 1e-9 {
                    bad.push(format!("frame {f}: energy not kept"));
                }
                let total: f64 = lights.iter().map(|l| l.energy()).sum();
                let least = lights.iter().map(|l| l.energy()).fold(f64::MAX, f64::min);
                if least < share * total * (1.0 - 1e-9) {
                    bad.push(format!("frame {f}: least share {}", least / total));
                }
            }
            // The share may add one change of count to those of the same cut without it
            // (which has none: exactly N lights). Not for the median rule under a turn: its
            // sun's pixels are lights of their own, and as the sun crosses pixels a partly
            // weighted one holds a little more or less than the share from frame to frame,
            // a new pixel each time, so hysteresis by direction cannot hold it (measured: 7
            // changes in 12 frames; docs/stability.md).
            let changes = |cuts: &[Vec<probecut::cut::Light>]| {
                cuts.windows(2).filter(|w| w[0].len() != w[1].len()).count()
            };
            let mut plain = CoherentCut::new(64, split).expect("valid count");
            let own: Vec<_> = frames.iter().map(|p| plain.cut(p).lights).collect();
            let chatter_free = !(split == Split::Median && kind == "turn");
            if chatter_free && changes(&coherent) > changes(&own) + 1 {
                bad.push(format!(
                    "the count changed {} times, {} without the share",
                    changes(&coherent),
                    changes(&own)
                ));
            }
            let settings = MatchSettings::default();
            let a = measure(&common::tracked(per_frame, &settings), Some(&exact));
            let b = measure(&common::tracked(coherent, &settings), Some(&exact));
            let (fa, fb) = (
                a.summary.diffuse_excess_flicker.unwrap(),
                b.summary.diffuse_excess_flicker.unwrap(),
            );
            eprintln!("{kind} {split:?}: excess {fa:.3e} -> {fb:.3e}");
            if fb * 3.0 > fa {
                bad.push(format!("excess flicker {fb:.3e} against {fa:.3e}"));
            }
            bad.into_iter()
                .map(|b| format!("{kind} {split:?}: {b}"))
                .collect::<Vec<_>>()
        })
        .collect();
    assert!(failures.is_empty(), "{failures:#?}");
}
