//! Light arriving through a lobe around a direction n, from a frame or from lights:
//! - diffuse irradiance E(n) = ∫ L(ω) max(0, n·ω) dω;
//! - a glossy (Phong) lobe G(r) = ∫ L(ω) (k+1)/(2π) max(0, r·ω)^k dω, normalised so a
//!   constant environment L gives G = L.
//!
//! "Exact" integrates over every pixel of the frame; from lights, each light is a point:
//! Σ rgb · lobe(n·d).

use crate::light::Light;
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
    #[must_use]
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

/// Every pixel with light as a point: direction and L·dΩ, stored by component so that the
/// integration loop over pixels runs as straight vector arithmetic.
struct PixelPoints {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    rgb: [Vec<f64>; 3],
}

impl PixelPoints {
    fn of(probe: &Probe) -> Self {
        let angles = PixelAngles::new(probe.width, probe.height);
        let d_omega = sphere::row_solid_angles(probe.width, probe.height);
        let n = probe.rgb.iter().filter(|p| **p != [0.0; 3]).count();
        let mut pts = PixelPoints {
            x: Vec::with_capacity(n),
            y: Vec::with_capacity(n),
            z: Vec::with_capacity(n),
            rgb: [
                Vec::with_capacity(n),
                Vec::with_capacity(n),
                Vec::with_capacity(n),
            ],
        };
        for y in 0..probe.height {
            for x in 0..probe.width {
                let p = probe.at(x, y);
                if p != [0.0; 3] {
                    let d = angles.direction(x, y);
                    pts.x.push(d.x);
                    pts.y.push(d.y);
                    pts.z.push(d.z);
                    for c in 0..3 {
                        pts.rgb[c].push(p[c] as f64 * d_omega[y]);
                    }
                }
            }
        }
        pts
    }

    /// Σ over the points of rgb · lobe(n·d), in point order. Points behind the axis are
    /// skipped by a branch that neighbouring pixels make predictable (they lie on the same
    /// side of the axis in long runs).
    fn integrate(&self, n: DVec3, lobe: Lobe) -> [f64; 3] {
        match lobe {
            Lobe::Diffuse => self.sum(n, |c| c),
            // The reports' exponent, as five squarings.
            Lobe::Phong(32) => {
                let k = 33.0 / (2.0 * std::f64::consts::PI);
                self.sum(n, |c| {
                    let c2 = c * c;
                    let c4 = c2 * c2;
                    let c8 = c4 * c4;
                    let c16 = c8 * c8;
                    k * (c16 * c16)
                })
            }
            Lobe::Phong(_) => self.sum(n, |c| lobe.weight(c)),
        }
    }

    fn sum(&self, n: DVec3, weight: impl Fn(f64) -> f64) -> [f64; 3] {
        let mut acc = [0.0f64; 3];
        for k in 0..self.x.len() {
            let c = n.x * self.x[k] + n.y * self.y[k] + n.z * self.z[k];
            if c > 0.0 {
                let w = weight(c);
                for ch in 0..3 {
                    acc[ch] += w * self.rgb[ch][k];
                }
            }
        }
        acc
    }
}

/// Exact lobe integral at each axis: Σ over every pixel of L dΩ · lobe(n·d), in f64, the
/// axes in parallel (each axis summed in a fixed order on one thread: the same result for
/// any thread count).
#[must_use]
pub fn exact_lobe(probe: &Probe, axes: &[DVec3], lobe: Lobe) -> Vec<[f64; 3]> {
    let points = PixelPoints::of(probe);
    axes.par_iter()
        .map(|n| points.integrate(*n, lobe))
        .collect()
}

/// Lobe integral at each axis from point lights: Σ rgb · lobe(n·d).
#[must_use]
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
#[must_use]
pub fn exact_irradiance(probe: &Probe, normals: &[DVec3]) -> Vec<[f64; 3]> {
    exact_lobe(probe, normals, Lobe::Diffuse)
}

/// Diffuse irradiance at each normal from point lights.
#[must_use]
pub fn lights_irradiance(lights: &[Light], normals: &[DVec3]) -> Vec<[f64; 3]> {
    lights_lobe(lights, normals, Lobe::Diffuse)
}

/// Luminance of an RGB value.
#[must_use]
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
