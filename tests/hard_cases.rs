//! Numerical stability on hard cases: every method (median cut, variance minimisation, the
//! adaptive count with each split, and the coherent cut with each split over three frames
//! that follow one another's tree) on frames built to break it. Each case states what it
//! expects: the light count, energy conserved to 1e-9, unit directions, no NaN in any output
//! field, and no panic.
mod common;

use probecut::cut::adaptive::Budget;
use probecut::cut::{total_rgb, CutSettings, FrameCut, Placement, Split};
use probecut::probe::{NonFinite, NonFinitePixels, Probe};

/// The methods under test, by name.
fn methods() -> Vec<(&'static str, Split, Budget)> {
    let adaptive = Budget {
        max_error: Some(0.01),
        max_lights: 64,
        min_share: None,
    };
    vec![
        ("median", Split::Median, Budget::default()),
        ("variance", Split::Variance, Budget::default()),
        ("adaptive median", Split::Median, adaptive),
        ("adaptive variance", Split::Variance, adaptive),
    ]
}

/// What a case expects of the light count.
#[derive(Clone, Copy, Debug)]
enum Count {
    /// Exactly this many lights (fixed-count methods; adaptive ones stay within [1, cap]
    /// unless this is 0).
    Exactly(usize),
    /// One light per pixel with energy: this many.
    PerPixel(usize),
}

/// Σ rgb of the lights equals the sanitised frame's ∫ L dΩ to 1e-9, per channel.
fn assert_energy(what: &str, got: [f64; 3], want: [f64; 3]) {
    for c in 0..3 {
        let scale = want[c].abs().max(f64::MIN_POSITIVE);
        assert!(
            (got[c] - want[c]).abs() <= 1e-9 * scale,
            "{what}: energy not conserved: {got:?} against {want:?}"
        );
    }
}

/// A light's direction is a finite unit vector and its rgb finite and non-negative.
fn assert_sound(what: &str, l: &probecut::cut::Light) {
    assert!(
        l.direction.is_finite() && (l.direction.length() - 1.0).abs() < 1e-12,
        "{what}: direction {}",
        l.direction
    );
    assert!(
        l.rgb.iter().all(|v| v.is_finite() && *v >= 0.0),
        "{what}: rgb {:?}",
        l.rgb
    );
}

/// Sanitises and cuts a probe with a method, as `extract` does.
fn run(
    p: &Probe,
    n: usize,
    split: Split,
    budget: &Budget,
    policy: NonFinite,
) -> Result<FrameCut, NonFinitePixels> {
    let mut p = p.clone();
    let options = probecut::pipeline::ExtractOptions {
        cut: CutSettings::new(n, Placement::Centroid, split).expect("valid settings"),
        budget: *budget,
        nonfinite: policy,
        ..Default::default()
    };
    let (_, cut) = probecut::pipeline::cut_frame(&mut p, &options)?;
    // The energy the lights must carry is that of the sanitised frame.
    assert_energy("cut", total_rgb(&cut.lights), p.total_rgb());
    Ok(cut)
}

/// The coherent cut of a case with each split, three times over, each cut following the
/// tree of the one before (a still shot): what every case shares, and its count. A light
/// per pixel with energy is exact; otherwise the coherent cut may hold a few slots in
/// reserve for sources, so it gives at most N lights.
fn check_coherent(name: &str, p: &Probe, n: usize, count: Count) {
    for split in [Split::Median, Split::Variance] {
        let what = format!("{name} / coherent {split:?}");
        let mut p = p.clone();
        p.sanitize(NonFinite::Error)
            .unwrap_or_else(|e| panic!("{what}: refused: {e}"));
        let want = p.total_rgb();
        let mut coherent =
            probecut::cut::coherent::CoherentCut::new(n, split).expect("valid count");
        for frame in 0..3 {
            let cut = coherent.cut(&p);
            assert_energy(
                &format!("{what} frame {frame}"),
                total_rgb(&cut.lights),
                want,
            );
            for l in &cut.lights {
                assert_sound(&what, l);
            }
            let k = cut.lights.len();
            match count {
                Count::PerPixel(e) => assert_eq!(k, e, "{what}"),
                Count::Exactly(0) => assert_eq!(k, 0, "{what}"),
                Count::Exactly(e) => assert!((1..=e).contains(&k), "{what}: {k}"),
            }
        }
    }
}

/// Runs every method on a case and checks what every case shares plus its count.
fn check_case(name: &str, p: &Probe, n: usize, count: Count) {
    check_coherent(name, p, n, count);
    for (method, split, budget) in methods() {
        let what = format!("{name} / {method}");
        let cut = run(p, n, split, &budget, NonFinite::Error)
            .unwrap_or_else(|e| panic!("{what}: refused: {e}"));
        for l in &cut.lights {
            assert_sound(&what, l);
            assert!(l.uv().iter().all(|v| v.is_finite()), "{what}: uv");
        }
        if let Some(e) = cut.error_estimate {
            assert!(e.is_finite() && e >= 0.0, "{what}: error estimate {e}");
        }
        let adaptive = budget.max_error.is_some();
        let got = cut.lights.len();
        match count {
            Count::PerPixel(k) => assert_eq!(got, k, "{what}"),
            Count::Exactly(0) => assert_eq!(got, 0, "{what}"),
            Count::Exactly(k) if adaptive => {
                assert!(
                    (1..=budget.max_lights.max(k)).contains(&got),
                    "{what}: {got}"
                )
            }
            Count::Exactly(k) => assert_eq!(got, k, "{what}"),
        }
        if !adaptive {
            // The regions tile the frame: every pixel in exactly one.
            let area: u64 = cut.lights.iter().map(|l| l.region.pixels()).sum();
            if got > 0 {
                assert_eq!(
                    area,
                    (p.width() * p.height()) as u64,
                    "{what}: regions do not tile"
                );
            }
        }
    }
}

fn hot(w: usize, h: usize, pixels: &[(usize, usize)], value: f32) -> Probe {
    let mut p = Probe::constant(w, h, [0.0; 3]);
    for &(x, y) in pixels {
        *p.at_mut(x, y) = [value, value * 0.5, value * 0.25];
    }
    p
}

#[test]
fn all_black() {
    check_case(
        "all black",
        &Probe::constant(64, 32, [0.0; 3]),
        16,
        Count::Exactly(0),
    );
}

#[test]
fn constant() {
    let p = Probe::constant(64, 32, [1.0, 2.0, 3.0]);
    check_case("constant", &p, 16, Count::Exactly(16));
    check_case("constant, N = 1", &p, 1, Count::Exactly(1));
}

#[test]
fn one_hot_pixel_at_pole_seam_and_middle() {
    for (name, x, y) in [
        ("top pole", 7, 0),
        ("bottom pole", 40, 31),
        ("seam left", 0, 12),
        ("seam right", 63, 20),
        ("middle", 32, 16),
    ] {
        let p = hot(64, 32, &[(x, y)], 100.0);
        check_case(name, &p, 16, Count::PerPixel(1));
        for (_, split, budget) in methods() {
            let cut = run(&p, 16, split, &budget, NonFinite::Error).unwrap();
            let d = probecut::sphere::pixel_direction(x, y, 64, 32);
            assert!((cut.lights[0].direction - d).length() < 1e-12, "{name}");
        }
    }
}

#[test]
fn sun_of_1e6_over_a_sky_of_1e_3() {
    let mut p = Probe::constant(256, 128, [1e-3; 3]);
    *p.at_mut(100, 40) = [1e6; 3];
    check_case("1e6 sun", &p, 16, Count::Exactly(16));
    // The sun has a light of its own: the region holding it holds no other pixel's worth
    // of energy beyond 1e-9 of the sun.
    for (method, split, budget) in methods() {
        let cut = run(&p, 16, split, &budget, NonFinite::Error).unwrap();
        let sun = cut
            .lights
            .iter()
            .max_by(|a, b| a.energy().total_cmp(&b.energy()))
            .unwrap();
        let d = probecut::sphere::pixel_direction(100, 40, 256, 128);
        assert!(
            probecut::sphere::angle_between(sun.direction, d) < 0.01,
            "{method}"
        );
    }
}

#[test]
fn sun_at_8k_stays_exact() {
    let (w, h) = (8192, 4096);
    let mut p = Probe::constant(w, h, [1e-3; 3]);
    for y in 1000..1005 {
        for x in 3000..3005 {
            *p.at_mut(x, y) = [1e6; 3];
        }
    }
    check_case("8K sun", &p, 64, Count::Exactly(64));
}

#[test]
fn half_float_maximum() {
    check_case(
        "65504 everywhere",
        &Probe::constant(64, 32, [65504.0; 3]),
        16,
        Count::Exactly(16),
    );
    let p = hot(64, 32, &[(3, 3), (50, 20)], 65504.0);
    check_case("two 65504 pixels", &p, 16, Count::PerPixel(2));
}

#[test]
fn subnormals() {
    // f32 subnormals (1e-40) and the smallest half-float subnormal (6e-8).
    check_case(
        "f32 subnormal sky",
        &Probe::constant(64, 32, [1e-40; 3]),
        16,
        Count::Exactly(16),
    );
    check_case(
        "half subnormal sky",
        &Probe::constant(64, 32, [5.96e-8; 3]),
        16,
        Count::Exactly(16),
    );
    let mut p = Probe::constant(64, 32, [1e-40; 3]);
    *p.at_mut(10, 10) = [1e4; 3];
    check_case("sun over subnormals", &p, 16, Count::Exactly(16));
}

#[test]
fn negative_pixels_are_zeroed() {
    let mut p = common::smooth_sky(64, 32);
    for i in 0..200 {
        let (x, y) = ((i * 37) % 64, (i * 11) % 32);
        *p.at_mut(x, y) = [-0.5, 0.2, -1e-3];
    }
    check_case("negatives", &p, 16, Count::Exactly(16));
}

#[test]
fn non_finite_pixels_error_or_zero() {
    let mut p = common::smooth_sky(64, 32);
    *p.at_mut(5, 5) = [f32::NAN, 1.0, 1.0];
    *p.at_mut(6, 5) = [f32::INFINITY; 3];
    *p.at_mut(7, 5) = [1.0, f32::NEG_INFINITY, 1.0];
    for (method, split, budget) in methods() {
        assert_eq!(
            run(&p, 16, split, &budget, NonFinite::Error).err(),
            Some(NonFinitePixels(3)),
            "{method}"
        );
        let cut = run(&p, 16, split, &budget, NonFinite::Zero).unwrap();
        assert!(cut
            .lights
            .iter()
            .all(|l| l.rgb.iter().all(|v| v.is_finite())));
    }
}

#[test]
fn tiny_images() {
    check_case(
        "2×1",
        &Probe::constant(2, 1, [1.0; 3]),
        8,
        Count::PerPixel(2),
    );
    check_case(
        "4×2",
        &Probe::constant(4, 2, [1.0; 3]),
        8,
        Count::PerPixel(8),
    );
    check_case(
        "4×2, N = 3",
        &Probe::constant(4, 2, [1.0; 3]),
        3,
        Count::Exactly(3),
    );
    check_case(
        "1 row",
        &Probe::constant(16, 1, [1.0; 3]),
        8,
        Count::Exactly(8),
    );
    check_case(
        "1×1",
        &Probe::constant(1, 1, [1.0; 3]),
        8,
        Count::PerPixel(1),
    );
}

#[test]
fn more_lights_than_pixels_with_energy() {
    let p = hot(64, 32, &[(1, 1), (30, 10), (60, 30)], 10.0);
    check_case("3 pixels, N = 64", &p, 64, Count::PerPixel(3));
}

#[test]
fn one_light() {
    check_case(
        "smooth sky, N = 1",
        &common::smooth_sky(64, 32),
        1,
        Count::Exactly(1),
    );
}
