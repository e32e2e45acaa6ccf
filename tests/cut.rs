//! The cut against the paper's definition and the hard cases.
#![allow(clippy::needless_range_loop)] // pixel sums read as Σ_y Σ_x, like the formulas

mod common;

use common::{load, rel3, smooth_sky};
use glam::DVec3;
use probecut::cut::{cut_probe, sat::EnergyTable, total_rgb, CutSettings, Placement};
use probecut::measure::irradiance::{exact_irradiance, lights_irradiance, relative_errors};
use probecut::probe::Probe;
use probecut::sphere::{fibonacci_sphere, pixel_direction};

fn cut(p: &Probe, n: usize) -> Vec<probecut::cut::Light> {
    cut_probe(
        p,
        &CutSettings::new(n, Placement::Centroid, probecut::cut::Split::Median)
            .expect("valid settings"),
    )
    .lights
}

#[test]
fn exactly_n_lights_for_any_n() {
    let probes = [
        ("smooth sky", smooth_sky(256, 128)),
        ("sun", load("sun/sun.1001.exr")),
        ("courtyard", load("probes/courtyard.exr")),
    ];
    for (name, p) in &probes {
        for n in [1, 2, 3, 5, 16, 64, 100, 256] {
            let lights = cut(p, n);
            assert_eq!(lights.len(), n, "{name}: {n} lights requested");
            assert!(
                lights.iter().all(|l| l.energy() > 0.0),
                "{name}: a light without energy at N = {n}"
            );
        }
    }
}

#[test]
fn energy_is_conserved_to_1e9() {
    // The lights partition the pixels, so their Σ rgb equals ∫L dΩ up to f64 summation
    // order (≈1e-15); 1e-9 is the bound.
    for rel in [
        "sun/sun.1010.exr",
        "probes/courtyard.exr",
        "probes/sunrise.exr",
        "hard/negative.exr",
    ] {
        let p = load(rel);
        let total = p.total_rgb();
        for n in [1, 7, 64, 256] {
            let err = rel3(total_rgb(&cut(&p, n)), total);
            assert!(err < 1e-9, "{rel} N = {n}: relative energy error {err:e}");
        }
    }
}

#[test]
fn regions_tile_the_frame() {
    let p = load("probes/sunrise.exr");
    for n in [3, 64, 100] {
        let lights = cut(&p, n);
        let area: u64 = lights.iter().map(|l| l.region.pixels()).sum();
        assert_eq!(
            area,
            (p.width() * p.height()) as u64,
            "N = {n}: regions must cover every pixel once"
        );
    }
}

#[test]
fn smooth_images_give_near_equal_energies() {
    // On a smooth sky each split can miss the median by at most one row or column of a
    // region; at 64 lights on 512×256 that is a few percent of a light's share.
    let p = smooth_sky(512, 256);
    let lights = cut(&p, 64);
    let mean = lights.iter().map(|l| l.energy()).sum::<f64>() / 64.0;
    let worst = lights
        .iter()
        .map(|l| (l.energy() / mean - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 0.08,
        "worst light energy off the mean by {:.1}%",
        worst * 100.0
    );
}

#[test]
fn constant_environment_gives_pi_l() {
    // The bounds: RMS ≤ 1% and worst ≤ 3% at 64 lights, worst ≤ 0.6% at 256
    // (a faithful median cut measures 0.85% / 2.6% and 0.53%).
    let p = Probe::constant(512, 256, [1.0, 1.0, 1.0]);
    let normals = fibonacci_sphere(1024);
    let exact = vec![[std::f64::consts::PI; 3]; normals.len()];
    let (rms64, worst64) = relative_errors(&lights_irradiance(&cut(&p, 64), &normals), &exact);
    let (rms256, worst256) = relative_errors(&lights_irradiance(&cut(&p, 256), &normals), &exact);
    eprintln!("constant: 64 lights rms {rms64:.4} worst {worst64:.4}; 256 lights rms {rms256:.4} worst {worst256:.4}");
    assert!(
        rms64 <= 0.01 && worst64 <= 0.03,
        "64 lights: rms {rms64}, worst {worst64}"
    );
    assert!(worst256 <= 0.006, "256 lights: worst {worst256}");
}

#[test]
fn lights_irradiance_approaches_exact_on_a_real_probe() {
    // Not a bound from the paper, a regression guard: more lights, less error, and 256
    // lights within a few percent RMS on a real probe with a sun.
    let p = load("probes/sunrise.exr");
    let normals = fibonacci_sphere(256);
    let exact = exact_irradiance(&p, &normals);
    let errs: Vec<f64> = [16, 64, 256]
        .iter()
        .map(|&n| relative_errors(&lights_irradiance(&cut(&p, n), &normals), &exact).0)
        .collect();
    eprintln!("sunrise diffuse RMS at 16/64/256: {errs:?}");
    assert!(errs[0] > errs[1] && errs[1] > errs[2], "{errs:?}");
    assert!(errs[2] < 0.02, "{errs:?}");
}

#[test]
fn scaling_the_input_scales_rgb_only() {
    // k = 4 is a power of two: every f64 product scales exactly, so the cut is identical
    // and rgb scales exactly; k = 3 scales rgb to rounding (1e-12).
    let p = load("probes/courtyard.exr");
    let base = cut(&p, 64);
    for k in [4.0f32, 3.0] {
        let scaled = cut(&p.scaled(k), 64);
        assert_eq!(scaled.len(), base.len());
        for (a, b) in base.iter().zip(&scaled) {
            assert_eq!(a.region, b.region, "k = {k}: the regions must not move");
            assert!(
                (a.direction - b.direction).length() < 1e-12,
                "k = {k}: direction moved"
            );
            let want = a.rgb.map(|c| c * k as f64);
            assert!(
                rel3(b.rgb, want) < 1e-12,
                "k = {k}: rgb {:?} vs {want:?}",
                b.rgb
            );
        }
    }
}

#[test]
fn a_hot_pixel_gets_one_light_at_its_centre() {
    // The centroid of one pixel is its centre direction, normalised: exact to rounding.
    let (w, h) = (64, 32);
    for (x, y) in [
        (10, 0),
        (50, 31),
        (0, 16),
        (63, 16),
        (20, 12),
        (0, 0),
        (63, 31),
    ] {
        let mut p = Probe::constant(w, h, [0.0; 3]);
        *p.at_mut(x, y) = [5.0, 4.0, 3.0];
        for n in [1, 4, 64] {
            let lights = cut(&p, n);
            assert_eq!(
                lights.len(),
                1,
                "pixel ({x},{y}): one light for one pixel with energy, N = {n}"
            );
            let want = pixel_direction(x, y, w, h);
            assert!(
                (lights[0].direction - want).length() < 1e-14,
                "pixel ({x},{y}): {} vs {want}",
                lights[0].direction
            );
        }
    }
}

#[test]
fn one_pixel_sun_gets_one_light_and_the_sky_the_rest() {
    let mut p = smooth_sky(256, 128);
    *p.at_mut(100, 40) = [3e5, 3e5, 3e5];
    let lights = cut(&p, 16);
    assert_eq!(lights.len(), 16);
    let sun: Vec<_> = lights
        .iter()
        .filter(|l| {
            l.region.x0 <= 100 && l.region.x1 > 100 && l.region.y0 <= 40 && l.region.y1 > 40
        })
        .collect();
    assert_eq!(sun.len(), 1);
    assert_eq!(
        sun[0].region.pixels(),
        1,
        "the sun's region must shrink to its pixel"
    );
    assert!((sun[0].direction - pixel_direction(100, 40, 256, 128)).length() < 1e-12);
}

#[test]
fn a_pixel_pair_across_the_seam_gives_a_light_on_the_seam() {
    // Pixels at x = 0 and x = W−1 of row 16: the sphere centroid is on the seam (−Z side),
    // where an image-space centroid would put it at the opposite side of the sphere.
    let p = load("hard/hot_seam.exr");
    let lights = cut(&p, 1);
    assert_eq!(lights.len(), 1);
    let d = lights[0].direction;
    let want = (pixel_direction(0, 16, 64, 32) + pixel_direction(63, 16, 64, 32)).normalize();
    assert!((d - want).length() < 1e-12, "{d} vs {want}");
    assert!(d.z < -0.99, "{d}");
    assert_eq!(cut(&p, 2).len(), 2);
    assert_eq!(
        cut(&p, 5).len(),
        2,
        "two pixels with energy give two lights"
    );
}

#[test]
fn fewer_pixels_than_lights_and_no_energy() {
    let mut p = Probe::constant(32, 16, [0.0; 3]);
    for (x, y) in [(1, 1), (5, 9), (30, 15)] {
        *p.at_mut(x, y) = [1.0; 3];
    }
    let fc = cut_probe(
        &p,
        &CutSettings::new(64, Placement::Centroid, probecut::cut::Split::Median)
            .expect("valid settings"),
    );
    assert_eq!((fc.lights.len(), fc.energetic_pixels), (3, 3));
    let black = Probe::constant(32, 16, [0.0; 3]);
    let fc = cut_probe(
        &black,
        &CutSettings::new(64, Placement::Centroid, probecut::cut::Split::Median)
            .expect("valid settings"),
    );
    assert_eq!((fc.lights.len(), fc.energetic_pixels), (0, 0));
}

#[test]
fn center_placement_uses_the_region_centre() {
    let p = load("sun/sun.1001.exr");
    let lights = cut_probe(
        &p,
        &CutSettings::new(16, Placement::Center, probecut::cut::Split::Median)
            .expect("valid settings"),
    )
    .lights;
    for l in &lights {
        let r = l.region;
        let want = probecut::sphere::direction_from_uv(
            (r.x0 + r.x1) as f64 / 2.0 / 256.0,
            (r.y0 + r.y1) as f64 / 2.0 / 128.0,
        );
        assert!((l.direction - want).length() < 1e-15);
    }
}

#[test]
fn tiny_images() {
    for (rel, pixels) in [("hard/tiny_2x1.exr", 2), ("hard/tiny_4x2.exr", 8)] {
        let p = load(rel);
        for n in [1, 2, 3, 8, 100] {
            let lights = cut(&p, n);
            assert_eq!(lights.len(), n.min(pixels), "{rel} N = {n}");
            assert!(rel3(total_rgb(&lights), p.total_rgb()) < 1e-12);
            assert!(lights
                .iter()
                .all(|l| l.direction.is_finite() && l.rgb.iter().all(|c| c.is_finite())));
        }
    }
}

/// Σ e over a region, summed pixel by pixel in f64 in row order (the reference).
fn direct_energy(p: &Probe, r: probecut::cut::Region) -> f64 {
    let d = probecut::sphere::row_solid_angles(p.width(), p.height());
    let mut s = 0.0;
    for y in r.y0 as usize..r.y1 as usize {
        for x in r.x0 as usize..r.x1 as usize {
            s += probecut::probe::luminance(p.at(x, y)) * d[y];
        }
    }
    s
}

#[test]
fn f64_table_stays_exact_at_8k_with_a_bright_sun() {
    // 8192×4096 sky of 1e-3 with a 1e6 sun of 5×5 pixels. An f32 table holds prefix sums
    // near the frame total (~1e2) with 24-bit mantissas: a small region's sum comes out of
    // differences of large numbers and loses whole percent. The f64 table must agree with
    // direct summation to 1e-9 relative on every region tested.
    let (w, h) = (8192usize, 4096usize);
    let mut p = Probe::constant(w, h, [1e-3; 3]);
    for y in 1400..1405 {
        for x in 3000..3005 {
            *p.at_mut(x, y) = [1e6; 3];
        }
    }
    let tables = EnergyTable::new(&p);
    let table = tables.over(&p);
    // An f32 summed-area table built the same way, for contrast.
    let stride = w + 1;
    let d = probecut::sphere::row_solid_angles(w, h);
    let mut t32 = vec![0f32; stride * (h + 1)];
    for y in 0..h {
        let mut row = 0f32;
        for x in 0..w {
            row += (probecut::probe::luminance(p.at(x, y)) * d[y]) as f32;
            t32[(y + 1) * stride + x + 1] = t32[y * stride + x + 1] + row;
        }
    }
    let sum32 = |r: probecut::cut::Region| {
        let (x0, y0, x1, y1) = (r.x0 as usize, r.y0 as usize, r.x1 as usize, r.y1 as usize);
        ((t32[y1 * stride + x1] - t32[y1 * stride + x0])
            - (t32[y0 * stride + x1] - t32[y0 * stride + x0])) as f64
    };
    use probecut::cut::Region;
    // An f64 table's entries carry ≈ ε·T absolute error (T ≈ 15, the frame's energy), so a
    // region of energy E is good to ≈ ε·T/E relative: 1e-9 down to E ≈ 1e-6 T, a light's share
    // at N = 10⁶. The regions below go down to that share; f32 (ε = 6e-8) fails them by percent.
    let regions = [
        Region::new(6900, 2900, 7156, 3156), // 256² of sky late in the table: 2e-6 T
        Region::new(6000, 2000, 8192, 4096), // a large sky quadrant
        Region::new(2990, 1390, 3010, 1410), // around the sun
        Region::new(1000, 2048, 1256, 2304), // 256² of sky mid-table
    ];
    let mut worst32 = 0.0f64;
    for r in regions {
        let want = direct_energy(&p, r);
        eprintln!("{r:?}: share {:.1e}", want / table.energy(table.full()));
        let got = table.energy(r);
        let e64 = ((got - want) / want).abs();
        let e32 = ((sum32(r) - want) / want).abs();
        worst32 = worst32.max(e32);
        assert!(e64 < 1e-9, "{r:?}: f64 table off by {e64:e}");
    }
    assert!(
        worst32 > 0.01,
        "an f32 table should lose whole percent here (worst {worst32:e})"
    );
    // And the cut itself still conserves energy and gives the sun few lights.
    let lights = cut(&p, 64);
    assert_eq!(lights.len(), 64);
    assert!(rel3(total_rgb(&lights), p.total_rgb()) < 1e-9);
}

#[test]
fn directions_are_sphere_centroids() {
    // Each direction is the normalised Σ e·d over its region (brute force here, to 1e-12).
    // A narrow region's centroid lies inside it (to a pixel); a band many tens of degrees
    // wide has its centroid pulled towards the pole, off the band: that is the geometry of
    // the sphere, and the reason irradiance needs the sphere centroid, not the image one.
    let p = load("probes/courtyard.exr");
    let (w, h) = (p.width(), p.height());
    let d_omega = probecut::sphere::row_solid_angles(w, h);
    for l in cut(&p, 100) {
        assert!((l.direction.length() - 1.0).abs() < 1e-12);
        let r = l.region;
        let mut sum = DVec3::ZERO;
        for y in r.y0 as usize..r.y1 as usize {
            for x in r.x0 as usize..r.x1 as usize {
                sum += pixel_direction(x, y, w, h)
                    * probecut::probe::luminance(p.at(x, y))
                    * d_omega[y];
            }
        }
        assert!((l.direction - sum.normalize()).length() < 1e-12, "{r:?}");
        if r.width() as usize * 12 <= w && r.height() as usize * 6 <= h {
            let [u, v] = l.uv();
            let (x, y) = (u * w as f64, v * h as f64);
            let inside = x >= r.x0 as f64 - 1.0
                && x <= r.x1 as f64 + 1.0
                && y >= r.y0 as f64 - 1.0
                && y <= r.y1 as f64 + 1.0;
            assert!(inside, "{r:?}: centroid at ({x},{y})");
        }
    }
}

/// Variance minimisation against median cut on the shipped probes (1024 normals, as
/// `eval`): measured 0.28× and 0.21× the diffuse RMS at 64 lights, 0.59× and 0.57× at 16.
/// Guarded at 0.4× (64) and 0.7× (16); the glossy lobe at 64 lights too (0.31×, 0.28×).
#[test]
fn variance_split_beats_median_cut_on_real_probes() {
    use probecut::measure::irradiance::{exact_lobe, lights_lobe, Lobe};
    let normals = fibonacci_sphere(1024);
    for name in ["probes/courtyard.exr", "probes/sunrise.exr"] {
        let p = load(name);
        let exact_d = exact_lobe(&p, &normals, Lobe::Diffuse);
        let exact_g = exact_lobe(&p, &normals, Lobe::Phong(32));
        let errors = |n: usize, split| {
            let lights = cut_probe(
                &p,
                &CutSettings::new(n, Placement::Centroid, split).expect("valid settings"),
            )
            .lights;
            assert_eq!(lights.len(), n);
            (
                relative_errors(&lights_lobe(&lights, &normals, Lobe::Diffuse), &exact_d).0,
                relative_errors(&lights_lobe(&lights, &normals, Lobe::Phong(32)), &exact_g).0,
            )
        };
        use probecut::cut::Split::{Median, Variance};
        for (n, bound) in [(16, 0.7), (64, 0.4)] {
            let (m, v) = (errors(n, Median), errors(n, Variance));
            eprintln!("{name} {n}: median {m:?}, variance {v:?}");
            assert!(
                v.0 < bound * m.0,
                "{name} {n}: diffuse {} against {}",
                v.0,
                m.0
            );
            if n == 64 {
                assert!(
                    v.1 < 0.4 * m.1,
                    "{name} {n}: glossy {} against {}",
                    v.1,
                    m.1
                );
            }
        }
    }
}

/// The pipeline over frames in memory gives, per frame and coherently, the cuts of the
/// library's own cut functions, in the frames' order, for any thread count; a frame with
/// a NaN is that frame's error only.
#[test]
fn cut_frames_over_an_iterator_equals_the_cuts_frame_by_frame() {
    use probecut::pipeline::{cut_frames, quietly, CutMode, ExtractOptions};
    use probecut::{CoherentCut, Split};
    let frames: Vec<Probe> = (1001..=1006)
        .map(|f| common::load(&format!("sun/sun.{f}.exr")))
        .collect();
    for (mode, split) in [
        (CutMode::PerFrame, Split::Median),
        (CutMode::PerFrame, Split::Variance),
        (CutMode::Coherent, Split::Variance),
    ] {
        let settings = CutSettings::new(32, Placement::Centroid, split).unwrap();
        let mut coherent = CoherentCut::new(32, split).expect("valid count");
        let want: Vec<_> = frames
            .iter()
            .map(|p| match mode {
                CutMode::PerFrame => cut_probe(p, &settings).lights,
                CutMode::Coherent => coherent.cut(p).lights,
            })
            .collect();
        for threads in [1, 2, 3] {
            let options = ExtractOptions {
                cut: settings,
                mode,
                threads: Some(threads),
                ..ExtractOptions::default()
            };
            let got = cut_frames(frames.clone(), &options, &quietly).unwrap();
            let got: Vec<_> = got.into_iter().map(|c| c.unwrap().lights).collect();
            assert_eq!(got, want, "{mode:?} {split:?} at {threads} threads");
        }
    }
    let mut broken = frames.clone();
    broken[2].rgb_mut()[7] = [f32::NAN, 0.0, 0.0];
    let got = cut_frames(broken, &ExtractOptions::default(), &quietly).unwrap();
    let failed: Vec<usize> = (0..got.len()).filter(|&i| got[i].is_err()).collect();
    assert_eq!(failed, vec![2]);
}
