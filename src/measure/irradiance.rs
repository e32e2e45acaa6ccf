//! Light arriving through a lobe around a direction n, from a frame or from lights:
//! - diffuse irradiance E(n) = ∫ L(ω) max(0, n·ω) dω;
//! - a glossy (Phong) lobe G(r) = ∫ L(ω) (k+1)/(2π) max(0, r·ω)^k dω, normalised so a
//!   constant environment L gives G = L.
//!
//! "Exact" integrates over every pixel of the frame; from lights, each light is a point:
//! Σ rgb · lobe(n·d).

use crate::cut::Light;
use crate::probe::{Probe, LUMINANCE};
use crate::sphere::{self, PixelAngles};
use glam::DVec3;
use rayon::prelude::*;

/// The Phong exponent of the glossy lobe the reports use.
pub const GLOSSY_EXPONENT: i32 = 32;

/// A lobe: weight as a function of cos of the angle to its axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Lobe {
    /// max(0, c): diffuse irradiance.
    Diffuse,
    /// (k+1)/(2π) · max(0, c)^k: a normalised Phong lobe.
    Phong(i32),
}

impl Lobe {
    #[inline]
    pub fn weight(&self, c: f64) -> f64 {
        if c <= 0.0 {
            return 0.0;
        }
        match *self {
            Lobe::Diffuse => c,
            Lobe::Phong(k) => (k as f64 + 1.0) / (2.0 * std::f64::consts::PI) * c.powi(k),
        }
    }
}

/// Exact lobe integral at each axis: Σ over every pixel of L dΩ · lobe(n·d), in f64, the
/// axes in parallel.
pub fn exact_lobe(probe: &Probe, axes: &[DVec3], lobe: Lobe) -> Vec<[f64; 3]> {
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
    // Each axis is summed in pixel order on one thread: the same result for any thread count.
    axes.par_iter()
        .map(|n| {
            let mut e = [0.0f64; 3];
            for (d, rgb) in &pixels {
                let w = lobe.weight(n.dot(*d));
                if w > 0.0 {
                    for k in 0..3 {
                        e[k] += rgb[k] * w;
                    }
                }
            }
            e
        })
        .collect()
}

/// Lobe integral at each axis from point lights: Σ rgb · lobe(n·d).
pub fn lights_lobe(lights: &[Light], axes: &[DVec3], lobe: Lobe) -> Vec<[f64; 3]> {
    axes.iter()
        .map(|n| {
            let mut e = [0.0f64; 3];
            for l in lights {
                let w = lobe.weight(n.dot(l.direction));
                if w > 0.0 {
                    for k in 0..3 {
                        e[k] += l.rgb[k] * w;
                    }
                }
            }
            e
        })
        .collect()
}

/// Reference diffuse irradiance at each normal (every pixel of the frame).
pub fn exact_irradiance(probe: &Probe, normals: &[DVec3]) -> Vec<[f64; 3]> {
    exact_lobe(probe, normals, Lobe::Diffuse)
}

/// Diffuse irradiance at each normal from point lights.
pub fn lights_irradiance(lights: &[Light], normals: &[DVec3]) -> Vec<[f64; 3]> {
    lights_lobe(lights, normals, Lobe::Diffuse)
}

/// Luminance of an RGB value.
pub fn luminance3(e: &[f64; 3]) -> f64 {
    LUMINANCE[0] * e[0] + LUMINANCE[1] * e[1] + LUMINANCE[2] * e[2]
}

/// RMS and worst relative error of `approx` against `exact` (per axis, on luminance),
/// both relative to the mean exact luminance.
pub fn relative_errors(approx: &[[f64; 3]], exact: &[[f64; 3]]) -> (f64, f64) {
    let mean = exact.iter().map(luminance3).sum::<f64>() / exact.len().max(1) as f64;
    if mean == 0.0 {
        return (0.0, 0.0);
    }
    let (mut sq, mut worst) = (0.0f64, 0.0f64);
    for (a, e) in approx.iter().zip(exact) {
        let d = (luminance3(a) - luminance3(e)).abs() / mean;
        sq += d * d;
        worst = worst.max(d);
    }
    ((sq / exact.len() as f64).sqrt(), worst)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_environment_lobes() {
        // Diffuse: π·L; normalised Phong: L. Midpoint quadrature on 256×128 is good to
        // about 1e-3 for k = 32 (the lobe spans a few pixels' worth of curvature).
        let p = Probe::constant(256, 128, [1.0; 3]);
        let axes = crate::sphere::fibonacci_sphere(16);
        for e in exact_lobe(&p, &axes, Lobe::Diffuse) {
            assert!((e[1] / std::f64::consts::PI - 1.0).abs() < 1e-3, "{e:?}");
        }
        for g in exact_lobe(&p, &axes, Lobe::Phong(32)) {
            assert!((g[1] - 1.0).abs() < 5e-3, "{g:?}");
        }
    }
}
