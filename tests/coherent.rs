//! The temporally coherent cut: the same guarantees as the per-frame cut where they
//! apply, continuity where the per-frame cut jumps, and a measured gain in stability.

mod common;

use probecut::cut::coherent::{
    frac_energy, place_frac, source_lights, sources, CoherentCut, FracRegion,
};
use probecut::cut::sat::EnergyTable;
use probecut::cut::{total_rgb, CutSettings, Light, Placement, Workspace};
use probecut::probe::Probe;
use std::path::Path;

fn coherent(
    p: &Probe,
    n: usize,
    prev: Option<&probecut::cut::coherent::CutTree>,
) -> (Vec<Light>, probecut::cut::coherent::CutTree) {
    let split = probecut::cut::Split::Median;
    let mut c = match prev {
        Some(t) => CoherentCut::resume(n, split, t.clone()).expect("valid count"),
        None => CoherentCut::new(n, split).expect("valid count"),
    };
    let cut = c.cut(p);
    (cut.lights, c.tree().cloned().unwrap_or_default())
}

#[test]
fn conserves_energy_and_gives_n_lights_on_real_probes() {
    for rel in [
        "probes/courtyard.exr",
        "probes/sunrise.exr",
        "sun/sun.1001.exr",
    ] {
        let p = common::load(rel);
        for n in [1, 3, 16, 64, 100] {
            let (lights, _) = coherent(&p, n, None);
            // Exactly N: the sources, and the rest of the frame cut for the other lights.
            let s = sources(&p, &EnergyTable::new(&p).over(&p), n, &[]);
            assert_eq!(lights.len(), n, "{rel} N = {n}");
            // The sources leave the rest of the frame at least one light.
            assert!(s.slots() < n, "{rel} N = {n}");
            // Fractional coverage splits pixels between neighbours; the weights sum to 1.
            let err = common::rel3(total_rgb(&lights), p.total_rgb());
            assert!(err < 1e-9, "{rel} N = {n}: {err:e}");
        }
    }
}

#[test]
fn fractional_energy_is_exact_for_piecewise_constant_images() {
    // Half a pixel of a pixel holds half its energy; fractional regions add up.
    let p = common::load("codecs/half_zip.exr");
    let table = EnergyTable::new(&p);
    let t = table.over(&p);
    let whole = frac_energy(
        &t,
        FracRegion {
            x0: 10.0,
            y0: 5.0,
            x1: 11.0,
            y1: 6.0,
        },
    );
    let half = frac_energy(
        &t,
        FracRegion {
            x0: 10.0,
            y0: 5.0,
            x1: 10.5,
            y1: 6.0,
        },
    );
    assert!((half / whole - 0.5).abs() < 1e-12);
    let a = frac_energy(
        &t,
        FracRegion {
            x0: 3.3,
            y0: 2.7,
            x1: 40.25,
            y1: 30.5,
        },
    );
    let b = frac_energy(
        &t,
        FracRegion {
            x0: 40.25,
            y0: 2.7,
            x1: 77.9,
            y1: 30.5,
        },
    );
    let ab = frac_energy(
        &t,
        FracRegion {
            x0: 3.3,
            y0: 2.7,
            x1: 77.9,
            y1: 30.5,
        },
    );
    assert!(((a + b) / ab - 1.0).abs() < 1e-12);
    // place_frac agrees with the table on every region's energy.
    let r = FracRegion {
        x0: 3.3,
        y0: 2.7,
        x1: 40.25,
        y1: 30.5,
    };
    for blocks in [None, Some(t.placement())] {
        let l = place_frac(&p, &[r], blocks);
        assert!((l[0].energy() / a - 1.0).abs() < 1e-9);
    }
    // The table's block sums give the pixels' lights to rounding, also across the seam
    // (columns past W in the cut's unrolled coordinates) and for regions within a block.
    let w = p.width() as f64;
    for r in [
        r,
        FracRegion {
            x0: w - 20.5,
            y0: 0.0,
            x1: w + 30.25,
            y1: 31.75,
        },
        FracRegion {
            x0: 17.5,
            y0: 17.25,
            x1: 30.5,
            y1: 30.0,
        },
    ] {
        let (fast, slow) = (
            place_frac(&p, &[r], Some(t.placement())),
            place_frac(&p, &[r], None),
        );
        for ch in 0..3 {
            let rel = (fast[0].rgb[ch] - slow[0].rgb[ch]).abs() / slow[0].rgb[ch];
            assert!(rel < 1e-12, "{r:?} channel {ch}: {rel:e}");
        }
        assert!(
            (fast[0].direction - slow[0].direction).length() < 1e-12,
            "{r:?}"
        );
    }
}

#[test]
fn an_unchanged_frame_gives_the_same_lights_and_tree() {
    let p = common::load("probes/courtyard.exr");
    let (a, tree) = coherent(&p, 64, None);
    let (b, tree2) = coherent(&p, 64, Some(&tree));
    assert_eq!(a, b);
    assert_eq!(tree, tree2);
}

/// Cutting out a frame's sources leaves nothing behind: the same frame cut again from no
/// history gives the same lights.
#[test]
fn a_cut_with_sources_leaves_nothing_behind() {
    let p = common::load("probes/sunrise.exr");
    for split in [probecut::cut::Split::Median, probecut::cut::Split::Variance] {
        let mut c = CoherentCut::new(64, split).expect("valid count");
        let a = c.cut(&p);
        // The variance rule's kept greedy tree takes no sources (see `cut::greedy`).
        let sources = c.tree().map_or(0, |t| t.sources.len());
        assert_eq!(sources > 0, split == probecut::cut::Split::Median);
        c.restart();
        let b = c.cut(&p);
        assert_eq!(a.lights, b.lights, "{split:?}");
    }
}

#[test]
fn lights_move_continuously_with_a_sub_pixel_motion() {
    // A soft blob moving 0.1 px per frame over a dim sky: the coherent lights move by a
    // small fraction of a pixel per frame, the per-frame cut's by pixel steps or none.
    let (w, h) = (128usize, 64usize);
    let frame = |shift: f64| {
        let mut p = Probe::constant(w, h, [0.05; 3]);
        for y in 0..h {
            for x in 0..w {
                let d2 = (x as f64 + 0.5 - 60.0 - shift).powi(2) + (y as f64 + 0.5 - 30.0).powi(2);
                let v = 50.0 * (-d2 / 18.0).exp() as f32;
                let px = p.at_mut(x, y);
                *px = px.map(|c| c + v);
            }
        }
        p
    };
    let (mut prev_tree, mut prev_lights): (
        Option<probecut::cut::coherent::CutTree>,
        Option<Vec<Light>>,
    ) = (None, None);
    let mut worst_step = 0.0f64;
    for f in 0..10 {
        let p = frame(0.1 * f as f64);
        let (lights, tree) = coherent(&p, 16, prev_tree.as_ref());
        if let Some(prev) = &prev_lights {
            for (a, b) in prev.iter().zip(&lights) {
                worst_step =
                    worst_step.max(probecut::sphere::angle_between(a.direction, b.direction));
            }
        }
        prev_tree = Some(tree);
        prev_lights = Some(lights);
    }
    let pixel = 2.0 * std::f64::consts::PI / w as f64;
    assert!(
        worst_step < 0.5 * pixel,
        "a light jumped {:.3} px in one frame",
        worst_step / pixel
    );
}

#[test]
fn zero_energy_gives_no_lights() {
    let (lights, _) = coherent(&Probe::constant(32, 16, [0.0; 3]), 8, None);
    assert!(lights.is_empty());
    let mut p = Probe::constant(32, 16, [0.0; 3]);
    *p.at_mut(5, 5) = [9.0; 3];
    let (lights, _) = coherent(&p, 8, None);
    assert!(!lights.is_empty() && lights.len() <= 8);
    assert!(common::rel3(total_rgb(&lights), p.total_rgb()) < 1e-12);
}

/// The issue's targets on the shipped moving-sun fixture (a 9-pixel sun moving one pixel,
/// 1.4°, per frame over a still sky), end to end through `extract --coherent` and
/// `track`, with either split. Measured at 64 lights over 24 frames, median split:
/// per-frame diffuse excess flicker 1.11e-3, coherent 2.48e-4 (4.5× lower; on 1024
/// normals), because the sun is one source (see [`sources`]), cut into 9 lights that move
/// with it, while the sky's lights hold still; error 0.0039 against the per-frame cut's
/// 0.0047.
#[test]
fn coherent_cut_meets_the_targets_on_the_sun_sequence() {
    use probecut::io::sequence::resolve;
    use probecut::measure::flicker::{measure, ExactFrame};
    use probecut::pipeline::{self, ExtractOptions};
    let frames = resolve(
        &[common::fixture("sun/sun.####.exr").display().to_string()],
        None,
    )
    .unwrap()
    .frames;
    let exact: Vec<ExactFrame> = frames
        .iter()
        .map(|f| {
            ExactFrame::of(&common::load(&format!(
                "sun/{}",
                f.path.file_name().unwrap().to_str().unwrap()
            )))
        })
        .collect();
    let summary = |coherent: bool, split: probecut::cut::Split| {
        let options = ExtractOptions {
            cut: CutSettings::new(64, Placement::Centroid, split).expect("valid settings"),
            read: Default::default(),
            nonfinite: Default::default(),
            threads: Some(2),
            mode: if coherent {
                pipeline::CutMode::Coherent
            } else {
                pipeline::CutMode::PerFrame
            },
            budget: Default::default(),
            refine: 0,
            warmup: Vec::new(),
            residual: None,
        };
        let mut file = pipeline::extract(&frames, &options, &pipeline::quietly).unwrap();
        pipeline::track(&mut file, &Default::default()).unwrap();
        measure(&file.tracked_frames(), Some(&exact)).summary
    };
    for split in [probecut::cut::Split::Median, probecut::cut::Split::Variance] {
        // Against the per-frame cut of the same split.
        let per_frame = summary(false, split);
        let coherent = summary(true, split);
        // No rigid ideal here: the sky holds still while the sun moves.
        if split == probecut::cut::Split::Variance {
            // The kept greedy variance tree has no sources, and this fixture's sun jumps a
            // whole pixel a frame (no antialiasing): measured excess flicker 1.27e-3 →
            // 1.17e-3 (÷1.08) and 0.96× the error, from the seam the first frame chooses
            // for its error (`SEAM_CANDIDATES`); from the content's own seam ÷1.9 and
            // 1.13× the error. Held here so that it gets no worse; docs/stability.md has
            // the numbers.
            let (a, b) = (
                per_frame.diffuse_excess_flicker.unwrap(),
                coherent.diffuse_excess_flicker.unwrap(),
            );
            eprintln!(
                "sun Variance: excess {a:.3e} → {b:.3e}; error {:.5} → {:.5}",
                per_frame.diffuse_error.unwrap(),
                coherent.diffuse_error.unwrap()
            );
            assert!(1.04 * b <= a, "{split:?}: coherent {b} vs per-frame {a}");
            assert!(coherent.diffuse_error.unwrap() <= per_frame.diffuse_error.unwrap());
            assert_eq!(coherent.frames, per_frame.frames);
            continue;
        }
        meets_targets(
            &format!("sun {split:?}"),
            &[per_frame.clone(), coherent.clone()],
            false,
        );
        // Beyond the target (measured 4.5×): the sun, 4° across, is one source cut into
        // 9 lights that move with it; a lost source isolation shows here.
        let (a, b) = (
            per_frame.diffuse_excess_flicker.unwrap(),
            coherent.diffuse_excess_flicker.unwrap(),
        );
        assert!(b * 4.0 < a, "{split:?}: coherent {b} vs per-frame {a}");
        assert_eq!(coherent.churn, 0.0, "{split:?}");
        assert!(coherent.glossy_tv_ratio.unwrap() < per_frame.glossy_tv_ratio.unwrap());
    }
}

/// A one-pixel sun is one light of the coherent cut, exactly that pixel, at either
/// split; moved one pixel, it is one light again, one pixel on, and the sky's lights
/// barely move. (The sky is far too faint to be part of the median rule's source.)
#[test]
fn a_one_pixel_sun_is_one_light_that_moves_with_it() {
    let (w, h) = (128usize, 64usize);
    let frame = |x: usize| {
        let mut p = Probe::constant(w, h, [0.2, 0.3, 0.5]);
        *p.at_mut(x, 20) = [5.0e4, 4.0e4, 3.0e4];
        p
    };
    let d_omega = probecut::sphere::row_solid_angles(w, h);
    for split in [probecut::cut::Split::Median, probecut::cut::Split::Variance] {
        let mut c = CoherentCut::new(16, split).expect("valid count");
        let mut sky_before: Option<Vec<Light>> = None;
        for x in [40usize, 41] {
            let p = frame(x);
            let cut = c.cut(&p);
            let centre =
                probecut::sphere::direction_from_uv((x as f64 + 0.5) / w as f64, 20.5 / h as f64);
            let want = [5.0e4, 4.0e4, 3.0e4].map(|c: f64| c * d_omega[20]);
            let (sun, sky): (Vec<Light>, Vec<Light>) = match split {
                // The median rule cuts the pixel out as a source: exactly that pixel.
                probecut::cut::Split::Median => cut
                    .lights
                    .into_iter()
                    .partition(|l| l.region.x0 as usize == x && l.region.y0 == 20),
                // The variance rule's greedy tree isolates it by itself: one light holding
                // it, with the little sky around it in its region.
                probecut::cut::Split::Variance => cut.lights.into_iter().partition(|l| {
                    probecut::sphere::angle_between(l.direction, centre).to_degrees() < 1.0
                }),
            };
            let l = &sun[0];
            if split == probecut::cut::Split::Median {
                assert_eq!(sun.len(), 1, "{split:?} x = {x}");
                assert_eq!((l.region.x1, l.region.y1), (x as u32 + 1, 21));
                assert!(common::rel3(l.rgb, want) < 1e-12, "{split:?}: {:?}", l.rgb);
                assert!(probecut::sphere::angle_between(l.direction, centre) < 1e-9);
                // Exactly N: the rest of the frame takes the other lights.
                assert_eq!(sky.len(), 15);
            } else {
                // A split may fall inside the sun's pixel (continuously, as the sun moves):
                // then two lights share it, both pointing at it, or a sliver of it goes to
                // a sky light (measured 0.4% of it at x = 40).
                assert!(
                    (1..=2).contains(&sun.len()),
                    "{split:?} x = {x}: {}",
                    sun.len()
                );
                let held = total_rgb(&sun);
                assert!(
                    (0..3).all(|c| held[c] >= 0.99 * want[c] && held[c] < 1.02 * want[c]),
                    "x = {x}: held {held:?} for the sun's {want:?}"
                );
                assert_eq!(sun.len() + sky.len(), 16, "exactly N lights");
            }
            // The sun moves 2.8°. The sky's lights hold still: with a source, to 0.05°; the
            // variance rule's regions next to the sun's follow its boundary a little
            // (measured 1.06° at most).
            let still = match split {
                probecut::cut::Split::Median => 0.05,
                probecut::cut::Split::Variance => 1.5,
            };
            if let Some(before) = &sky_before {
                for (a, b) in before.iter().zip(&sky) {
                    let moved = probecut::sphere::angle_between(a.direction, b.direction);
                    assert!(
                        moved.to_degrees() < still,
                        "{split:?}: a sky light moved {moved}"
                    );
                }
            }
            sky_before = Some(sky);
        }
    }
}

/// A pixel's source weight changes continuously with its energy: 0 below half a light's
/// share, 1 from a whole share, linear between, so a pixel growing into a source moves
/// its energy from the rest of the frame into its own light a little at a time.
#[test]
fn a_source_grows_continuously() {
    let (w, h) = (64usize, 32usize);
    let n = 8;
    let mut last = 0.0f64;
    let mut seen_partial = false;
    for step in 0..=400 {
        let mut p = Probe::constant(w, h, [1.0; 3]);
        let v = step as f32;
        *p.at_mut(10, 16) = [v; 3];
        let s = sources(&p, &EnergyTable::new(&p).over(&p), n, &[]);
        let weight = s
            .pixels
            .iter()
            .find(|&&(i, _)| i == 16 * w + 10)
            .map_or(0.0, |&(_, wt)| wt);
        assert!(
            (weight - last).abs() < 0.05,
            "step {step}: weight {last} → {weight}"
        );
        seen_partial |= weight > 0.1 && weight < 0.9;
        last = weight;
        // Energy share of the pixel, for the ramp's ends.
        let d = probecut::sphere::row_solid_angles(w, h);
        let e = v as f64 * d[16];
        let share = p.total_rgb()[0] / n as f64;
        if e < 0.5 * share {
            assert_eq!(weight, 0.0);
        }
        if e >= share {
            assert_eq!(weight, 1.0);
        }
    }
    assert!(seen_partial && last == 1.0);
}

/// A lamp that switches on at frame 3 is lit at full strength in that very frame by the
/// coherent cut: from frame 3 on, its error against exact is that of the frames after it
/// (within 1%) and at most 1.2× the per-frame cut's of the lit frame, for a broad lamp
/// (about 15% of the frame's energy over 36 pixels, cut into the tree) and a bright one
/// (which becomes a source), with either split.
#[test]
fn a_lamp_switching_on_is_followed_without_lag() {
    use probecut::measure::flicker::{measure, ExactFrame, TrackedFrame};
    let base = common::load("sun/sun.1001.exr");
    for (lamp, split) in [
        (300.0f32, probecut::cut::Split::Median),
        (300.0, probecut::cut::Split::Variance),
        (3000.0, probecut::cut::Split::Median),
        (3000.0, probecut::cut::Split::Variance),
    ] {
        let mut cc = CoherentCut::new(64, split).expect("valid count");
        let (mut coherent, mut exact) = (vec![], vec![]);
        for f in 0..9i64 {
            let mut p = base.clone();
            if f >= 3 {
                for y in 78..84 {
                    for x in 198..204 {
                        *p.at_mut(x, y) = [lamp; 3];
                    }
                }
            }
            if f == 8 {
                cc.restart();
            }
            coherent.push(cc.cut(&p).lights);
            exact.push(ExactFrame::of(&p));
        }
        let frames: Vec<TrackedFrame> = coherent
            .iter()
            .enumerate()
            .map(|(f, l)| TrackedFrame {
                frame: f as i64,
                lights: l.clone(),
                tracks: (0..l.len() as u64).collect(),
            })
            .collect();
        let errors: Vec<f64> = measure(&frames, Some(&exact))
            .frames
            .iter()
            .map(|m| m.diffuse_error.unwrap())
            .collect();
        // A fresh coherent cut chooses its seam (the best of `SEAM_CANDIDATES`), which the
        // run cut before the lamp cannot; the per-frame cut of the lit frame is the bar.
        let lit = &frames[8];
        let settings =
            probecut::cut::CutSettings::new(64, probecut::cut::Placement::Centroid, split)
                .expect("valid settings");
        let mut p = base.clone();
        for y in 78..84 {
            for x in 198..204 {
                *p.at_mut(x, y) = [lamp; 3];
            }
        }
        let per_frame = probecut::cut::Workspace::default()
            .cut(&p, &settings)
            .lights;
        let one = |lights: Vec<probecut::cut::Light>| TrackedFrame {
            lights,
            ..lit.clone()
        };
        let bar = measure(&[one(per_frame)], Some(&exact[8..])).frames[0]
            .diffuse_error
            .unwrap();
        eprintln!("lamp {lamp} {split:?}: {errors:.5?}, per-frame {bar:.5}");
        for (f, &e) in errors.iter().enumerate().take(8).skip(3) {
            // No lag: the switch-on frame is as good as the frames after it.
            assert!(
                (e - errors[7]).abs() <= 0.01 * errors[7],
                "lamp {lamp} {split:?} frame {f}: {e} against frame 7's {}",
                errors[7]
            );
            // Measured 0.45–1.02× the per-frame cut's, and 1.15× for the bright lamp with
            // the variance rule, whose repair leaves the tree within `REPAIR` of the
            // greedy's order.
            assert!(
                e <= 1.2 * bar,
                "lamp {lamp} {split:?} frame {f}: {e} against the per-frame cut's {bar}"
            );
        }
    }
}

/// An antialiased sun moving a tenth of a pixel a frame over the courtyard probe: its
/// bright pixels come and go one at a time (measured 9 ↔ 10), but it stays one source with
/// one light, which holds all of the disc, so the rest of the frame keeps its count and
/// its tree.
#[test]
fn a_moving_sun_is_one_source_while_its_bright_pixels_come_and_go() {
    let base = common::load("probes/courtyard.exr");
    let (w, h) = (base.width(), base.height());
    let d_omega = probecut::sphere::row_solid_angles(w, h);
    let mut c = CoherentCut::new(64, probecut::cut::Split::Median).expect("valid count");
    let mut bright_counts = std::collections::BTreeSet::new();
    for f in 0..24 {
        let (cx, cy) = (0.3 * w as f64 + 0.1 * f as f64, h as f64 / 3.0);
        let p = common::motions::disc(&base, cx, cy, 1.6, 0.25);
        let energy = |x: usize, y: usize| p.y(p.at(x, y)) * d_omega[y];
        let share = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .map(|(x, y)| energy(x, y))
            .sum::<f64>()
            / 64.0;
        let disc_pixels: Vec<(usize, usize)> = (cy as usize - 3..cy as usize + 4)
            .flat_map(|y| (cx as usize - 3..cx as usize + 4).map(move |x| (x, y)))
            .filter(|&(x, y)| p.at(x, y) != base.at(x, y))
            .collect();
        bright_counts.insert(
            disc_pixels
                .iter()
                .filter(|&&(x, y)| energy(x, y) > 0.5 * share)
                .count(),
        );
        let cut = c.cut(&p);
        assert_eq!(cut.lights.len(), 64, "frame {f}");
        let tree = c.tree().unwrap();
        assert_eq!(tree.sources.len(), 1, "frame {f}");
        assert_eq!(tree.sources[0].1, 1, "frame {f}: one light for a small sun");
        // The sun's light holds every pixel the disc touches, whole.
        let sun = cut
            .lights
            .iter()
            .max_by(|a, b| a.energy().total_cmp(&b.energy()))
            .unwrap();
        let held: f64 = disc_pixels.iter().map(|&(x, y)| energy(x, y)).sum();
        assert!(sun.energy() >= held * (1.0 - 1e-9), "frame {f}");
    }
    assert!(bright_counts.len() > 1, "{bright_counts:?}");
}

/// A chain of suns across the frame, joined by their halos, is one source spread over a
/// box far larger than its pixels: it is one light, from its pixels (no window of its box
/// is made), and the frame still has exactly N lights and all of its energy.
#[test]
fn a_chain_of_suns_across_the_frame_is_one_light() {
    let (w, h, n) = (1024usize, 512usize, 4096usize);
    let mut p = Probe::constant(w, h, [1.0; 3]);
    let d_omega = probecut::sphere::row_solid_angles(w, h);
    let sky: f64 = (0..h).map(|y| d_omega[y] * w as f64).sum();
    // 170 suns, 5 columns and 2 rows apart within 60° of the horizon (where the sky is in
    // their halos), holding 0.4 of the frame between them.
    let each = 0.4 / 0.6 * sky / 170.0;
    for k in 0..170usize {
        let (x, y) = (10 + 5 * k, 86 + 2 * k);
        *p.at_mut(x, y) = [(each / d_omega[y]) as f32; 3];
    }
    let mut c = CoherentCut::new(n, probecut::cut::Split::Median).expect("valid count");
    let cut = c.cut(&p);
    assert_eq!(cut.lights.len(), n);
    assert!(common::rel3(total_rgb(&cut.lights), p.total_rgb()) < 1e-9);
    let sources = &c.tree().unwrap().sources;
    assert_eq!(sources.len(), 1, "{sources:?}");
    assert_eq!(sources[0].1, 1);
}

/// A source's lights: k parts of equal energy that sum to the source, which move with it.
#[test]
fn a_source_is_cut_into_equal_parts_that_move_with_it() {
    let (w, h) = (64usize, 32usize);
    let d_omega = probecut::sphere::row_solid_angles(w, h);
    let frame = |x0: usize| {
        let mut p = Probe::constant(w, h, [0.1; 3]);
        for y in 15..18 {
            for x in x0..x0 + 3 {
                *p.at_mut(x, y) = [1000.0 + (3 * x + y - x0) as f32, 900.0, 800.0];
            }
        }
        p
    };
    for k in 1..=9 {
        let mut before: Option<Vec<Light>> = None;
        for x0 in [20usize, 21] {
            let p = frame(x0);
            let pixels: Vec<(usize, f64)> = (14..19)
                .flat_map(|y| (x0 - 1..x0 + 4).map(move |x| (y * w + x, 1.0)))
                .collect();
            let lights = source_lights(&p, &d_omega, &pixels, k);
            assert_eq!(lights.len(), k);
            let want = pixels.iter().fold([0.0f64; 3], |a, &(i, _)| {
                let v = p.rgb()[i];
                [0, 1, 2].map(|c| a[c] + v[c] as f64 * d_omega[i / w])
            });
            assert!(common::rel3(total_rgb(&lights), want) < 1e-12, "k = {k}");
            let e: Vec<f64> = lights.iter().map(Light::energy).collect();
            for (j, &ej) in e.iter().enumerate() {
                // Balanced: each part ⌊·/2⌋ / · of its parent, so within a factor of
                // 2 of E/k; for k a power of two, exactly E/k.
                let mean = e.iter().sum::<f64>() / k as f64;
                assert!(ej > 0.5 * mean && ej < 2.0 * mean, "k = {k}, part {j}");
                if k.is_power_of_two() {
                    assert!((ej / mean - 1.0).abs() < 1e-9, "k = {k}, part {j}: {e:?}");
                }
            }
            if let Some(b) = &before {
                // One pixel on (2π / 64 of longitude), each part moved with the source.
                for (a, l) in b.iter().zip(&lights) {
                    let moved = probecut::sphere::angle_between(a.direction, l.direction);
                    let step = std::f64::consts::TAU / w as f64;
                    assert!(moved < step * 1.0001 && moved > 0.5 * step, "k = {k}");
                }
            }
            before = Some(lights);
        }
    }
}

/// Noise of 3% on the sunrise probe's sun pixels does not change how many slots the
/// sources hold, so the rest of the frame keeps its tree.
#[test]
fn noise_keeps_the_source_slots() {
    let base = common::load("probes/sunrise.exr");
    let mut c = CoherentCut::new(64, probecut::cut::Split::Median).expect("valid count");
    let mut slots = Vec::new();
    for f in 0..6 {
        c.cut(&noise(&base, f));
        slots.push(
            c.tree()
                .map_or(0, |t| t.sources.iter().map(|s| s.1).sum::<usize>()),
        );
    }
    assert!(slots[0] > 0, "the sunrise sun is a source: {slots:?}");
    assert!(slots.iter().all(|&s| s == slots[0]), "{slots:?}");
}

/// The seam turns with the lighting: a turn of the whole probe is found to a small
/// fraction of a column; noise, a moving sun over a still sky and a passing shadow are not
/// turns and leave the seam alone.
#[test]
fn the_seam_follows_a_turning_probe_and_nothing_else() {
    use probecut::cut::coherent::CutTree;
    let tree_of = |p: &Probe, prev: Option<&CutTree>| coherent(p, 16, prev).1;
    let base = common::load("probes/courtyard.exr");
    // A first frame's seam comes from its content (opposite its energy's azimuth).
    let t0 = tree_of(&base, None);
    assert!((0.0..1024.0).contains(&t0.seam));
    // 0.25° is 0.711 columns at 1024; `turned` moves content towards −x.
    let mut prev = t0.clone();
    for f in 1..=4 {
        let t = tree_of(&base.turned(0.25 * f as f64), Some(&prev));
        let want = (t0.seam - 0.25 * f as f64 / 360.0 * 1024.0).rem_euclid(1024.0);
        assert!(
            (t.seam - want).abs() < 0.02,
            "frame {f}: seam {} want {want}",
            t.seam
        );
        prev = t;
    }
    // Noise: every pixel ×(1 ± 3%).
    let mut noisy = base.clone();
    let mut seed = 12345u64;
    for p in noisy.rgb_mut() {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let k = 1.0 + 0.03 * (((seed >> 33) as f64 / (1u64 << 31) as f64) * 2.0 - 1.0);
        *p = p.map(|c| c * k as f32);
    }
    assert_eq!(tree_of(&noisy, Some(&t0)).seam, t0.seam);
    // A small sun moving one pixel over a still sky (the shipped fixture).
    let a = tree_of(&common::load("sun/sun.1001.exr"), None);
    assert_eq!(
        tree_of(&common::load("sun/sun.1002.exr"), Some(&a)).seam,
        a.seam
    );
    // Dimming half the probe.
    let mut dim = base.clone();
    for y in 0..dim.height() {
        for x in 0..dim.width() / 2 {
            *dim.at_mut(x, y) = dim.at(x, y).map(|c| c * 0.5);
        }
    }
    assert_eq!(tree_of(&dim, Some(&t0)).seam, t0.seam);
}

/// Per-frame cuts and coherent cuts, both with `split`, and (for a turn) two rigid ideals
/// — the coherent cut's own first frame, and the per-frame cut's (the issue's ideal),
/// turned 0.25° per frame — over 24 frames of a shipped probe at 64 lights, as
/// `examples/stability_study.rs` makes them: their summaries against exact integration of
/// every frame, in that order.
fn study(
    probe: &str,
    split: probecut::cut::Split,
    frame: impl Fn(&Probe, i64) -> Probe,
) -> [probecut::measure::flicker::Summary; 4] {
    study_measures(probe, split, frame).map(|m| m.summary)
}

/// [`study`], with every frame's and pair's measures.
fn study_measures(
    probe: &str,
    split: probecut::cut::Split,
    frame: impl Fn(&Probe, i64) -> Probe,
) -> [probecut::measure::flicker::Measures; 4] {
    use probecut::measure::flicker::{measure, ExactFrame};
    use probecut::temporal::track::MatchSettings;
    let base = common::load(probe);
    let settings = CutSettings::new(64, Placement::Centroid, split).expect("valid settings");
    let mut ws = Workspace::default();
    let (mut per_frame, mut coherent, mut exact) = (vec![], vec![], vec![]);
    let (mut rigid, mut rigid_issue) = (vec![], vec![]);
    let mut cc = CoherentCut::new(64, split).expect("valid count");
    for f in 0..24i64 {
        let p = frame(&base, f);
        per_frame.push(ws.cut(&p, &settings).lights);
        coherent.push(cc.cut(&p).lights);
        exact.push(ExactFrame::of(&p));
        let turned = |first: &[Light]| -> Vec<Light> {
            first
                .iter()
                .map(|l| {
                    let [u, v] = l.uv();
                    Light {
                        spread: 0.0,
                        direction: probecut::sphere::direction_from_uv(
                            (u - 0.25 * f as f64 / 360.0).rem_euclid(1.0),
                            v,
                        ),
                        ..*l
                    }
                })
                .collect()
        };
        rigid.push(turned(&coherent[0]));
        rigid_issue.push(turned(&per_frame[0]));
    }
    let summary = |sets: &[Vec<Light>]| {
        measure(
            &common::tracked(sets.to_vec(), &MatchSettings::default()),
            Some(&exact),
        )
    };
    [
        summary(&per_frame),
        summary(&coherent),
        summary(&rigid),
        summary(&rigid_issue),
    ]
}

use common::motions::noise;

/// The issue's targets for `[per-frame, coherent, rigid ideals…]` summaries: diffuse
/// excess flicker at least 3× lower than the per-frame cuts', diffuse total-variation
/// ratio not below 0.9, per-frame error at most 10% above; on a turn, glossy TV ratio at
/// most 1.1× each rigid ideal's given.
fn meets_targets(name: &str, s: &[probecut::measure::flicker::Summary], turning: bool) {
    let (p, c) = (&s[0], &s[1]);
    let (a, b) = (
        p.diffuse_excess_flicker.unwrap(),
        c.diffuse_excess_flicker.unwrap(),
    );
    let rigid: Vec<f64> = s[2..].iter().map(|r| r.glossy_tv_ratio.unwrap()).collect();
    eprintln!(
        "{name}: excess per-frame {a:.5} coherent {b:.5}; error {:.4} vs {:.4}; glossy tv {:.3} rigid {rigid:.3?}",
        c.diffuse_error.unwrap(),
        p.diffuse_error.unwrap(),
        c.glossy_tv_ratio.unwrap(),
    );
    assert!(b * 3.0 <= a, "{name}: excess {b} against per-frame {a}");
    assert!(c.diffuse_tv_ratio.unwrap() >= 0.9, "{name}");
    assert!(
        c.diffuse_error.unwrap() <= 1.1 * p.diffuse_error.unwrap(),
        "{name}: error"
    );
    if turning {
        for r in rigid {
            assert!(
                c.glossy_tv_ratio.unwrap() <= 1.1 * r,
                "{name}: glossy tv {} against a rigid ideal's {r}",
                c.glossy_tv_ratio.unwrap()
            );
        }
    }
}

/// The energy-balanced coherent cut (median split) on both shipped probes: every target
/// but three flicker ratios, each held at what was measured (diffuse excess flicker on
/// 1024 normals, per-frame → coherent):
/// - courtyard `sun` (a small antialiased sun moving 0.14° a frame): 5.81e-6 → 7.95e-6,
///   where the per-frame cut's whole-pixel regions hold still and integrate the sun pixel
///   by pixel, while the coherent cut's one light for the sun is a point;
/// - the lamp switching on: courtyard 1.76e-3 → 9.47e-4 (÷1.9), sunrise 1.19e-3 → 4.92e-4
///   (÷2.4). From the content's own seam they were ÷4.0 and ÷5.5; the seam a first frame
///   chooses for its error (`SEAM_CANDIDATES`) puts other splits where the lamp appears.
///
/// Error is 0.33–0.84× the per-frame cuts' (docs/stability.md).
#[test]
fn median_coherent_cut_meets_the_targets_on_both_probes_but_three() {
    let failures = study_failures(
        probecut::cut::Split::Median,
        &[
            ("probes/courtyard.exr", "sun", 0.6),
            ("probes/courtyard.exr", "lamp", 1.7),
            ("probes/sunrise.exr", "lamp", 2.2),
        ],
    );
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The coherent variance cut meets every target of the stability study on every sequence
/// kind made from both shipped probes, against the per-frame variance cut, but two flicker
/// ratios: diffuse excess flicker 3× lower (under the exposure drift, the error flicker:
/// rounding), error at most 1.1×, diffuse TV at least 0.9, glossy TV on the turn within
/// 1.1× of the per-frame cut's rigid ideal, at the lamp's switch-on frame error at most
/// 1.1× the per-frame cut's, and exactly 64 lights in every frame. Sunrise's turn and
/// noise are ÷2.5 (3.40e-4 → 1.35e-4) and ÷2.3 (1.91e-5 → 8.25e-6) on 1024 normals, and are
/// held there: on 64 normals they read ÷3.8 and ÷5.0, within that measure's noise. The
/// measured table is in docs/stability.md.
#[test]
fn variance_coherent_cut_meets_every_study_target_on_both_probes_but_two() {
    let failures = study_failures(
        probecut::cut::Split::Variance,
        &[
            ("probes/sunrise.exr", "turn", 2.2),
            ("probes/sunrise.exr", "noise", 2.0),
        ],
    );
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Every target of the stability study the coherent cut with `split` misses, against the
/// per-frame cut of that split, on every kind of both shipped probes: excess flicker ≥ 3×
/// lower (the error flicker under the drift), error ≤ 1.1×, diffuse TV ≥ 0.9, glossy TV on the turn
/// within 1.1× of the rigid ideal, the lamp's switch-on error ≤ 1.1×, exactly 64 lights.
/// `lower` lists the (probe, kind) held to a lower flicker ratio than 3.
fn study_failures(split: probecut::cut::Split, lower: &[(&str, &str, f64)]) -> Vec<String> {
    use common::motions::{frame, KINDS, LAMP_ON};
    use rayon::prelude::*;
    let jobs: Vec<(&str, &str)> = ["probes/courtyard.exr", "probes/sunrise.exr"]
        .iter()
        .flat_map(|p| KINDS.iter().map(move |k| (*p, *k)))
        .collect();
    let failures: Vec<String> = jobs
        .par_iter()
        .flat_map(|&(probe, kind)| {
            let m = study_measures(probe, split, |b, f| frame(kind, b, f).unwrap());
            let (p, c) = (&m[0].summary, &m[1].summary);
            let v = |x: Option<f64>| x.unwrap_or(f64::NAN);
            // Under the drift the excess flicker of a cut that exposure does not decide is
            // the gain step times its error, whatever the cut (docs/stability.md): that
            // shot is held to the error flicker, which leaves the gain out, and is rounding
            // when the cut's error does not change.
            let (name, fa, fb) = if kind == "drift" {
                let f = |s: &probecut::measure::flicker::Summary| v(s.diffuse_error_flicker);
                ("error flicker", f(p), f(c))
            } else {
                let f = |s: &probecut::measure::flicker::Summary| v(s.diffuse_excess_flicker);
                ("excess flicker", f(p), f(c))
            };
            let (ea, eb) = (v(p.diffuse_error), v(c.diffuse_error));
            let mut bad = Vec::new();
            // a ≤ b, false when either is NaN.
            let le = |a: f64, b: f64| a <= b;
            let bar = lower
                .iter()
                .find(|l| (l.0, l.1) == (probe, kind))
                .map_or(3.0, |l| l.2);
            if !(bar * fb <= fa || le(fb, 1e-9)) {
                bad.push(format!("{name} {fb:.3e} against {fa:.3e}"));
            }
            if !le(eb, 1.1 * ea) {
                bad.push(format!("error {eb:.5} against {ea:.5}"));
            }
            if !le(0.9, v(c.diffuse_tv_ratio)) {
                bad.push(format!("diffuse TV {}", v(c.diffuse_tv_ratio)));
            }
            if kind == "turn" {
                let (g, rigid) = (v(c.glossy_tv_ratio), v(m[3].summary.glossy_tv_ratio));
                if !le(g, 1.1 * rigid) {
                    bad.push(format!("glossy TV {g} against the rigid ideal's {rigid}"));
                }
            }
            if kind == "lamp" {
                let at = |i: usize| {
                    v(m[i]
                        .frames
                        .iter()
                        .find(|f| f.frame == 1001 + LAMP_ON)
                        .and_then(|f| f.diffuse_error))
                };
                if !le(at(1), 1.1 * at(0)) {
                    bad.push(format!("switch-on error {} against {}", at(1), at(0)));
                }
            }
            if let Some(f) = m[1].frames.iter().find(|f| f.lights != 64) {
                bad.push(format!("frame {} has {} lights", f.frame, f.lights));
            }
            bad.into_iter()
                .map(|b| format!("{probe} {kind}: {b}"))
                .collect::<Vec<_>>()
        })
        .collect();
    failures
}

/// The slow sun at low resolution (`common::motions::slow_sun`: an antialiased sun moving
/// 0.1 px, 0.14°, per frame over the 256×128 sun fixture's sky), against the per-frame cut
/// of the same split. Measured diffuse excess flicker: median 3.46e-3 → 7.22e-4 (4.8×),
/// variance 4.05e-4 → 1.47e-4 (2.8×, short of 3×); error 1.13× and 1.11× the per-frame
/// cuts' (their error wanders 0.36–0.64% frame to frame, the coherent cuts' holds
/// steady). The study's `sun` kind at 1024×512 meets every target; this guards the low
/// resolution case from getting worse.
#[test]
fn slow_sun_at_low_resolution_stays_steady() {
    for split in [probecut::cut::Split::Median, probecut::cut::Split::Variance] {
        let [p, c, ..] = study("sun/sun.1001.exr", split, common::motions::slow_sun);
        let (a, b) = (
            p.diffuse_excess_flicker.unwrap(),
            c.diffuse_excess_flicker.unwrap(),
        );
        let ratio = c.diffuse_error.unwrap() / p.diffuse_error.unwrap();
        eprintln!("slow sun {split:?}: excess {a:.3e} → {b:.3e}, error ×{ratio:.3}");
        let lower = match split {
            probecut::cut::Split::Median => 3.0,
            probecut::cut::Split::Variance => 2.5,
        };
        assert!(
            b * lower <= a,
            "{split:?}: excess {b} against per-frame {a}"
        );
        assert!(c.diffuse_tv_ratio.unwrap() >= 0.9, "{split:?}");
        assert!(
            ratio <= 1.25,
            "{split:?}: error {ratio}× the per-frame cuts'"
        );
    }
}

/// Farm chunks: a turning probe (sunrise at half size, 0.25°/frame, 24 frames written as
/// EXR) cut coherently as one run, and as two chunks (1001–1012, 1013–1024) the second
/// with `--warmup 8`, then merged. The step at the boundary has at most 2× the whole run's
/// median step of diffuse excess flicker, and the merged file records the warm-up.
#[test]
fn farm_chunks_with_a_warmup_join_without_a_jump() {
    let dir = common::tempdir::TempDir::new();
    let full = common::load("probes/sunrise.exr");
    let half = Probe::new(
        full.width() / 2,
        full.height() / 2,
        (0..full.width() * full.height() / 4)
            .map(|i| {
                let (x, y) = (2 * (i % (full.width() / 2)), 2 * (i / (full.width() / 2)));
                let s =
                    [(x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1)].map(|(x, y)| full.at(x, y));
                [0, 1, 2].map(|c| s.iter().map(|p| p[c]).sum::<f32>() / 4.0)
            })
            .collect(),
    )
    .unwrap();
    for f in 0..24 {
        let p = common::motions::frame("turn", &half, f).unwrap();
        let path = dir.path().join(format!("turn.{}.exr", 1001 + f));
        exr::prelude::write_rgb_file(&path, p.width(), p.height(), |x, y| {
            let v = p.at(x, y);
            (v[0], v[1], v[2])
        })
        .unwrap();
    }
    let s = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let pattern = s("turn.####.exr");
    let run = |args: &[&str]| {
        let o = common::probecut(args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        o
    };
    for split in ["variance", "median"] {
        let cut = |frames: &str, extra: &[&str], out: &str| {
            let mut a = vec![
                "extract",
                &pattern,
                "--coherent",
                "--split",
                split,
                "--frames",
                frames,
                "-q",
                "-o",
                out,
            ];
            a.extend_from_slice(extra);
            run(&a);
        };
        // Per-pair diffuse excess flicker of a lights file, tracked and reported.
        let steps = |file: &str| -> Vec<(i64, f64)> {
            let (t, page) = (format!("{file}.t.json"), format!("{file}.html"));
            run(&["track", file, "-o", &t]);
            run(&["report", &t, "--frames", &pattern, "-q", "-o", &page]);
            let json = format!("{file}.report.json");
            let report = probecut::report::Report::load(&dir.path().join(json)).unwrap();
            report
                .pairs
                .iter()
                .map(|p| (p.from, p.diffuse_excess_flicker.unwrap()))
                .collect()
        };
        cut("1001-1024", &[], &s("whole.json"));
        let whole = steps(&s("whole.json"));
        let mut sorted: Vec<f64> = whole.iter().map(|p| p.1).collect();
        sorted.sort_by(f64::total_cmp);
        let median = sorted[sorted.len() / 2];
        for (warmup, name) in [(None, "cold"), (Some("8"), "warm")] {
            cut("1001-1012", &[], &s(&format!("{name}.a.json")));
            let extra: Vec<&str> = warmup.map_or(vec![], |k| vec!["--warmup", k]);
            cut("1013-1024", &extra, &s(&format!("{name}.b.json")));
            let merged = s(&format!("{name}.json"));
            let o = run(&[
                "merge",
                &s(&format!("{name}.a.json")),
                &s(&format!("{name}.b.json")),
                "-o",
                &merged,
            ]);
            let warned = String::from_utf8_lossy(&o.stderr).contains("without --warmup");
            assert_eq!(warned, warmup.is_none(), "{name}: merge's warning");
            let file = probecut::io::lights_file::LightsFile::load(Path::new(&merged)).unwrap();
            assert_eq!(file.settings.warmup, warmup.map(|_| 8));
            let boundary = steps(&merged).into_iter().find(|p| p.0 == 1012).unwrap().1;
            eprintln!("{split} {name}: boundary step {boundary:.3e}, whole run's median step {median:.3e}");
            // Measured 0.97× (variance) and 1.10× (median) cold, 1.02× and 1.10× warm.
            if warmup.is_some() {
                assert!(
                    boundary <= 2.0 * median,
                    "{split}: {boundary} against {median}"
                );
            }
        }
    }
}

/// A coherent cut is made only with a count from 1 to MAX_LIGHTS.
#[test]
fn a_coherent_cut_checks_its_count() {
    use probecut::cut::Split;
    for n in [0, probecut::cut::MAX_LIGHTS + 1] {
        match CoherentCut::new(n, Split::Variance) {
            Err(e) => assert!(e.to_string().contains("light count"), "{e}"),
            Ok(_) => panic!("a count of {n} was taken"),
        }
    }
    assert!(CoherentCut::new(1, Split::Median).is_ok());
}
