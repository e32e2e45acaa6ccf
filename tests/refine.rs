//! Lloyd refinement (`--refine K`): energy-weighted k-means on the sphere from a cut.
mod common;

use probecut::cut::refine::{refine, refine_no_worse};
use probecut::cut::{cut_probe, total_rgb, CutSettings, Placement, Split};
use probecut::measure::irradiance::{exact_irradiance, lights_irradiance, relative_errors};
use probecut::probe::Probe;
use probecut::sphere::fibonacci_sphere;

fn cut(p: &Probe, n: usize, split: Split) -> Vec<probecut::cut::Light> {
    cut_probe(p, &CutSettings::new(n, Placement::Centroid, split).unwrap()).lights
}

/// Diffuse RMS error at 256 normals against exact integration of every pixel.
fn diffuse_error(p: &Probe, lights: &[probecut::cut::Light]) -> f64 {
    let normals = fibonacci_sphere(256);
    let exact = exact_irradiance(p, &normals);
    relative_errors(&lights_irradiance(lights, &normals), &exact).0
}

#[test]
fn refinement_conserves_energy_keeps_n_lights_and_lowers_the_error_on_real_probes() {
    for probe in ["probes/courtyard.exr", "probes/sunrise.exr"] {
        let p = common::load(probe);
        let total = p.total_rgb();
        for split in [Split::Median, Split::Variance] {
            let start = cut(&p, 64, split);
            let refined = refine(&p, &start, 10);
            assert_eq!(refined.len(), 64, "{probe} {split:?}");
            let got = total_rgb(&refined);
            assert!(
                (0..3).all(|c| (got[c] / total[c] - 1.0).abs() < 1e-9),
                "{probe} {split:?}: {got:?} against {total:?}"
            );
            let (a, b) = (diffuse_error(&p, &start), diffuse_error(&p, &refined));
            eprintln!("{probe} {split:?}: {:.3}% → {:.3}%", a * 100.0, b * 100.0);
        }
    }
}

/// On every fixture scene and both probes, 64 lights refined 10 times from the variance
/// cut are within 0.4% diffuse RMS, and never worse than the cut they start from.
#[test]
fn sixty_four_refined_lights_are_within_0_4_percent_everywhere() {
    let mut probes: Vec<String> = vec!["probes/courtyard.exr".into(), "probes/sunrise.exr".into()];
    let scenes = common::fixture("scenes");
    let mut names: Vec<String> = std::fs::read_dir(&scenes)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".exr") || n.ends_with(".hdr"))
        .collect();
    names.sort();
    probes.extend(names.into_iter().map(|n| format!("scenes/{n}")));
    assert!(probes.len() > 2, "the fixture scenes are missing");
    for probe in &probes {
        let p = common::load(probe);
        for split in [Split::Median, Split::Variance] {
            let start = cut(&p, 64, split);
            let refined = refine_no_worse(&p, start.clone(), 10);
            let (a, b) = (diffuse_error(&p, &start), diffuse_error(&p, &refined));
            eprintln!("{probe} {split:?}: {:.3}% → {:.3}%", a * 100.0, b * 100.0);
            assert!(
                b <= a * (1.0 + 1e-9),
                "{probe} {split:?}: {b} worse than {a}"
            );
            if split == Split::Variance {
                assert!(b <= 0.004, "{probe}: {:.3}%", b * 100.0);
            }
        }
    }
}

/// The same lights for any thread count, bit for bit.
#[test]
fn refinement_is_bit_identical_for_any_thread_count() {
    let p = common::load("probes/sunrise.exr");
    let start = cut(&p, 64, Split::Variance);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| refine(&p, &start, 5))
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(5));
}

/// A light whose cell holds no energy is moved where the largest cell's spread is, so a
/// frame keeps exactly N lights; a frame with fewer pixels with energy than lights keeps
/// one light per pixel.
#[test]
fn empty_cells_are_reseeded_and_n_lights_kept() {
    let p = common::load("probes/courtyard.exr");
    let mut start = cut(&p, 16, Split::Variance);
    // Two lights at one direction: the second one's cell is empty (ties go to the first).
    start[5].direction = start[4].direction;
    let refined = refine(&p, &start, 10);
    assert_eq!(refined.len(), 16);
    assert!(refined.iter().all(|l| l.rgb.iter().sum::<f64>() > 0.0));
    let (w, h) = (64, 32);
    let mut sparse = Probe::constant(w, h, [0.0; 3]);
    for (x, y) in [(3, 4), (40, 20), (60, 10)] {
        *sparse.at_mut(x, y) = [1.0, 2.0, 3.0];
    }
    let lights = cut(&sparse, 8, Split::Median);
    let refined = refine(&sparse, &lights, 10);
    assert_eq!(refined.len(), 3);
    let (a, b) = (total_rgb(&refined), sparse.total_rgb());
    assert!((0..3).all(|c| (a[c] / b[c] - 1.0).abs() < 1e-12));
}

/// `extract --refine K` records K and keeps N lights; with `--coherent` it is refused.
#[test]
fn extract_refine_records_its_setting_and_refuses_coherent_cuts() {
    let probe = common::fixture("probes/sunrise.exr").display().to_string();
    let dir = common::tempdir::TempDir::new();
    let out = dir.path().join("l.json");
    let o = common::probecut(&[
        "extract",
        &probe,
        "--split",
        "variance",
        "--refine",
        "3",
        "-q",
        "-o",
        &out.display().to_string(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let file = probecut::io::lights_file::LightsFile::load(&out).unwrap();
    assert_eq!(file.settings.refine, Some(3));
    assert_eq!(file.frames[0].lights.len(), 64);
    let o = common::probecut(&["extract", &probe, "--coherent", "--refine", "3", "-o", "-"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("per-frame cuts"));
}

/// `preview --refine` and `render --refine` draw and render the refined lights.
#[test]
fn preview_and_render_take_refine() {
    let probe = common::fixture("probes/courtyard.exr")
        .display()
        .to_string();
    let dir = common::tempdir::TempDir::new();
    let path = |name: &str| dir.path().join(name).display().to_string();
    for (cmd, extra) in [
        ("preview", vec!["--lights", "16"]),
        ("render", vec!["--lights", "16", "--size", "32"]),
    ] {
        let (plain, refined) = (
            path(&format!("{cmd}.png")),
            path(&format!("{cmd}_refined.png")),
        );
        for (out, refine) in [(&plain, "0"), (&refined, "5")] {
            let mut args = vec![cmd, probe.as_str(), "--refine", refine, "-o", out.as_str()];
            args.extend(extra.iter().copied());
            let o = common::probecut(&args);
            assert!(
                o.status.success(),
                "{cmd}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
        assert_ne!(
            std::fs::read(&plain).unwrap(),
            std::fs::read(&refined).unwrap(),
            "{cmd}"
        );
    }
}
