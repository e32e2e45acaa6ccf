//! Diffuse irradiance E(n) = ∫ L(ω) max(0, n·ω) dω: exactly (every pixel of a frame) and
//! from a set of lights (Σ rgb · max(0, n·d)).

use crate::cut::Light;
use crate::probe::Probe;
use crate::sphere::{self, PixelAngles};
use glam::DVec3;

/// Reference irradiance at each normal: brute-force integration over every pixel,
/// Σ_p L(p) dΩ(p) max(0, n·d(p)), in f64.
pub fn exact_irradiance(probe: &Probe, normals: &[DVec3]) -> Vec<[f64; 3]> {
    let angles = PixelAngles::new(probe.width, probe.height);
    let d_omega = sphere::row_solid_angles(probe.width, probe.height);
    // Each pixel as a tiny light: its direction and L·dΩ.
    let mut pixels = Vec::with_capacity(probe.rgb.len());
    for y in 0..probe.height {
        for x in 0..probe.width {
            let p = probe.at(x, y);
            if p != [0.0; 3] {
                let w = d_omega[y];
                pixels.push((
                    angles.direction(x, y),
                    [p[0] as f64 * w, p[1] as f64 * w, p[2] as f64 * w],
                ));
            }
        }
    }
    normals
        .iter()
        .map(|n| {
            let mut e = [0.0f64; 3];
            for (d, rgb) in &pixels {
                let c = n.dot(*d);
                if c > 0.0 {
                    for k in 0..3 {
                        e[k] += rgb[k] * c;
                    }
                }
            }
            e
        })
        .collect()
}

/// Irradiance at each normal from point lights: Σ rgb · max(0, n·d).
pub fn lights_irradiance(lights: &[Light], normals: &[DVec3]) -> Vec<[f64; 3]> {
    normals
        .iter()
        .map(|n| {
            let mut e = [0.0f64; 3];
            for l in lights {
                let c = n.dot(l.direction);
                if c > 0.0 {
                    for k in 0..3 {
                        e[k] += l.rgb[k] * c;
                    }
                }
            }
            e
        })
        .collect()
}

/// RMS and worst relative error of `approx` against `exact` (per normal, on the
/// luminance of the irradiance), both relative to the mean exact luminance.
pub fn relative_errors(approx: &[[f64; 3]], exact: &[[f64; 3]]) -> (f64, f64) {
    let y = |e: &[f64; 3]| {
        crate::probe::LUMINANCE
            .iter()
            .zip(e)
            .map(|(w, v)| w * v)
            .sum::<f64>()
    };
    let mean = exact.iter().map(y).sum::<f64>() / exact.len().max(1) as f64;
    if mean == 0.0 {
        return (0.0, 0.0);
    }
    let (mut sq, mut worst) = (0.0f64, 0.0f64);
    for (a, e) in approx.iter().zip(exact) {
        let d = (y(a) - y(e)).abs() / mean;
        sq += d * d;
        worst = worst.max(d);
    }
    ((sq / exact.len() as f64).sqrt(), worst)
}
