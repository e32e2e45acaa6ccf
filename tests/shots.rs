//! Real shots: several motions at once (`common::motions::shot`), as an HDR-video probe has
//! them. Exposure is not a decision; the coherent cut's tracks follow a turn whatever the
//! exposure does; the measures that see energy sliding between tracks see it.
mod common;

use common::motions;
use probecut::cut::adaptive::Budget;
use probecut::cut::{CutSettings, FrameCut, Light, Placement, Split};
use probecut::measure::tracks::{handovers, share_step, track_turns};
use probecut::pipeline::{cut_frames, quietly, CutMode, ExtractOptions};
use probecut::probe::Probe;
use probecut::temporal::track::MatchSettings;

/// A SplitMix64 draw in [0, 1).
fn draw(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

fn cut_all(frames: &[Probe], options: &ExtractOptions) -> Vec<FrameCut> {
    cut_frames(frames.to_vec(), options, &quietly)
        .expect("settings are valid")
        .into_iter()
        .map(|c| c.expect("frames are sanitised"))
        .collect()
}

/// Whether `b` is `a` with every rgb × `gain`: the same regions, the same directions (to
/// rounding of f32 pixels scaled by a gain), rgb in proportion.
fn same_but_gain(a: &[Light], b: &[Light], gain: f64) -> Result<(), String> {
    if a.len() != b.len() {
        return Err(format!("{} lights against {}", a.len(), b.len()));
    }
    for (i, (la, lb)) in a.iter().zip(b).enumerate() {
        if la.region != lb.region {
            return Err(format!(
                "light {i}: region {:?} against {:?}",
                la.region, lb.region
            ));
        }
        let angle = probecut::sphere::angle_between(la.direction, lb.direction);
        if angle > 1e-6 {
            return Err(format!("light {i}: directions {angle:e} rad apart"));
        }
        for c in 0..3 {
            let want = la.rgb[c] * gain;
            if (lb.rgb[c] - want).abs() > 1e-5 * want.abs().max(1e-30) {
                return Err(format!("light {i}: rgb[{c}] {} against {want}", lb.rgb[c]));
            }
        }
    }
    Ok(())
}

/// A global gain changes no cut decision: frames f(t)·s(t), s(t) drawn in [¼, 4] per frame,
/// are cut into the same regions and directions as f(t), with rgb × s(t). Checked on a
/// turning shot of both shipped probes, for both splits, per frame and coherently, with
/// the fixed count, `--max-error` and `--min-share`.
#[test]
fn exposure_is_not_a_decision() {
    let mut seed = 29u64;
    for name in ["probes/courtyard.exr", "probes/sunrise.exr"] {
        let base = common::load(name);
        let frames: Vec<Probe> = (0..6)
            .map(|f| motions::shot("turn+tilt", &base, f).unwrap())
            .collect();
        let gains: Vec<f64> = frames
            .iter()
            .map(|_| 0.25 * 16f64.powf(draw(&mut seed)))
            .collect();
        let scaled: Vec<Probe> = frames
            .iter()
            .zip(&gains)
            .map(|(p, &g)| p.scaled(g as f32))
            .collect();
        for split in [Split::Median, Split::Variance] {
            for mode in [CutMode::PerFrame, CutMode::Coherent] {
                let budgets = [
                    Budget::default(),
                    Budget::new(Some(0.02), 256, None).unwrap(),
                    Budget::new(None, 64, Some(0.01)).unwrap(),
                ];
                for budget in budgets {
                    // The coherent adaptive count is the variance split's.
                    if mode == CutMode::Coherent
                        && budget.max_error.is_some()
                        && split == Split::Median
                    {
                        continue;
                    }
                    let options = ExtractOptions {
                        cut: CutSettings::new(32, Placement::Centroid, split).unwrap(),
                        mode,
                        budget,
                        threads: Some(1),
                        ..ExtractOptions::default()
                    };
                    let (a, b) = (cut_all(&frames, &options), cut_all(&scaled, &options));
                    for (f, ((ca, cb), &g)) in a.iter().zip(&b).zip(&gains).enumerate() {
                        same_but_gain(&ca.lights, &cb.lights, g as f32 as f64).unwrap_or_else(
                            |e| {
                                panic!(
                                    "{name}, {split:?}, {mode:?}, {budget:?}, frame {f} × {g}: {e}"
                                )
                            },
                        );
                    }
                }
            }
        }
    }
}

/// The coherent cut's tracks turn with the probe when motions come together: under a turn
/// with a ±15% exposure drift, the same with a soft shadow crossing the brightest spot and
/// 2% noise, and a turn while the camera pitches and rolls (32 frames, the study's shots),
/// the energy-weighted median whole-shot track and the brightest turn within 10% of the
/// probe's 9.3°. Under the turn with the drift no track's share steps by more than 0.02
/// and no energy is handed from one track to another. Both splits, both shipped probes
/// (before the seam's turn fit was made gain-invariant the tracks turned 1–3° of 9.3°).
#[test]
fn tracks_follow_a_turn_when_motions_come_together() {
    for name in ["probes/courtyard.exr", "probes/sunrise.exr"] {
        let base = common::load(name);
        for kind in ["turn+drift", "turn+drift+shadow+noise", "turn+tilt"] {
            let frames: Vec<Probe> = (0..motions::SHOT_FRAMES)
                .map(|f| motions::shot(kind, &base, f).unwrap())
                .collect();
            let turn = motions::yaw(kind, motions::SHOT_FRAMES - 1);
            for split in [Split::Median, Split::Variance] {
                let options = ExtractOptions {
                    cut: CutSettings::new(64, Placement::Centroid, split).unwrap(),
                    mode: CutMode::Coherent,
                    ..ExtractOptions::default()
                };
                let lights: Vec<Vec<Light>> = cut_all(&frames, &options)
                    .into_iter()
                    .map(|c| c.lights)
                    .collect();
                assert!(
                    lights.iter().all(|l| l.len() == 64),
                    "{name} {kind} {split:?}: not 64 lights"
                );
                let tracked = common::tracked(lights, &MatchSettings::default());
                let turns = track_turns(&tracked).expect("whole-shot tracks");
                for got in [turns.median_deg, turns.brightest_deg] {
                    assert!(
                        (got - turn).abs() <= 0.1 * turn,
                        "{name} {kind} {split:?}: tracks turn {turns:?}, the probe {turn}°"
                    );
                }
                if kind != "turn+drift" {
                    continue;
                }
                let step = share_step(&tracked).expect("tracks").0;
                assert!(step <= 0.02, "{name} {split:?}: a share steps by {step}");
                let gate = MatchSettings::default().gate(64);
                let h = handovers(&tracked, gate);
                assert!(h.is_empty(), "{name} {split:?}: {h:?}");
            }
        }
    }
}
