//! Each light's lobe (`spread`, the lights file's `spread_degrees`, USD `inputs:angle`): the
//! uniform disc with the same mean resultant length as the light's energy. A sun gets its
//! own size, whatever the mode and wherever its region's box reaches.
mod common;

use glam::DVec3;
use probecut::cut::coherent::CoherentCut;
use probecut::cut::refine::refine;
use probecut::cut::{cut_probe, CutSettings, Light, Placement, Split};
use probecut::light::merged_spread;
use probecut::probe::Probe;
use probecut::sphere::{angle_between, direction_from_uv, pixel_direction};

const SUN_DEGREES: f64 = 0.5;

/// A `w`×`h` frame of a sky of radiance `sky` with a sun of angular diameter
/// [`SUN_DEGREES`] and radiance 35000 centred on `sun`, each pixel the fraction of its 8×8
/// sub-pixels inside the disc.
fn sun_frame(w: usize, h: usize, sun: DVec3, sky: f32) -> Probe {
    let cos_r = (0.5 * SUN_DEGREES).to_radians().cos();
    let near = (2.0 * SUN_DEGREES).to_radians().cos();
    let mut rgb = vec![[sky; 3]; w * h];
    for y in 0..h {
        for x in 0..w {
            if pixel_direction(x, y, w, h).dot(sun) < near {
                continue;
            }
            let mut inside = 0u32;
            for sy in 0..8 {
                for sx in 0..8 {
                    let u = (x as f64 + (sx as f64 + 0.5) / 8.0) / w as f64;
                    let v = (y as f64 + (sy as f64 + 0.5) / 8.0) / h as f64;
                    inside += u32::from(direction_from_uv(u, v).dot(sun) >= cos_r);
                }
            }
            let l = f64::from(sky) + 35000.0 * f64::from(inside) / 64.0;
            rgb[y * w + x] = [l as f32; 3];
        }
    }
    Probe::new(w, h, rgb).unwrap()
}

/// The lobe (degrees) of the lights within 2° of `sun`, merged.
fn sun_lobe(lights: &[Light], sun: DVec3) -> f64 {
    let parts: Vec<(f64, DVec3, f64)> = lights
        .iter()
        .filter(|l| angle_between(l.direction, sun) < 2f64.to_radians())
        .map(|l| (l.energy(), l.direction, l.spread))
        .collect();
    assert!(!parts.is_empty(), "no light at the sun");
    merged_spread(&parts).to_degrees()
}

/// A 0.5° sun gets a lobe of about 0.5° (within 15%) in every mode: per-frame median and
/// variance cuts, the coherent cut (which takes the sun as a source of several lights),
/// and `--refine`, at 16 and 64 lights; with the sun mid-frame and across the seam, where a
/// refined cell's box spans the whole width. No light's lobe is wider than the sphere.
#[test]
fn a_half_degree_sun_gets_a_half_degree_lobe_in_every_mode() {
    let (w, h) = (2048, 1024);
    for (name, sun) in [
        ("mid-frame", direction_from_uv(0.3, 0.35)),
        ("on the seam", direction_from_uv(0.0, 0.4)),
    ] {
        let p = sun_frame(w, h, sun, 0.0);
        for n in [16, 64] {
            for split in [Split::Median, Split::Variance] {
                let per_frame = cut_probe(
                    &p,
                    &CutSettings::new(n, Placement::Centroid, split).unwrap(),
                )
                .lights;
                let coherent = CoherentCut::new(n, split)
                    .expect("valid count")
                    .cut(&p)
                    .lights;
                let refined = refine(&p, &per_frame, 10);
                for (mode, lights) in [
                    ("per-frame", &per_frame),
                    ("coherent", &coherent),
                    ("refined", &refined),
                ] {
                    let lobe = sun_lobe(lights, sun);
                    eprintln!("{name} {n} {split:?} {mode}: {lobe:.3}°");
                    assert!(
                        (lobe / SUN_DEGREES - 1.0).abs() < 0.15,
                        "{name}, {n} lights, {split:?} {mode}: the sun's lobe is {lobe:.3}°"
                    );
                    assert!(lights
                        .iter()
                        .all(|l| (0.0..=std::f64::consts::TAU).contains(&l.spread)));
                }
            }
        }
    }
}

/// One light for a constant sphere has no direction and a lobe of the whole sphere; the
/// lights file and the USD layer record it as 180°, the widest a distant light can be.
#[test]
fn the_widest_lobe_is_written_as_180_degrees() {
    let dir = common::tempdir::TempDir::new();
    let json = dir.path().join("c.json");
    let o = common::probecut(&[
        "extract",
        "sequences/hard/constant.exr",
        "-n",
        "1",
        "-q",
        "-o",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let file = probecut::io::lights_file::LightsFile::load(&json).unwrap();
    assert_eq!(file.frames[0].lights[0].spread_degrees, Some(180.0));
}
