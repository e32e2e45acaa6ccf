//! Order-2 spherical harmonics (9 coefficients per channel), the diffuse baseline of
//! Ramamoorthi & Hanrahan 2001: project the frame onto the real SH basis, then evaluate a
//! zonal lobe by the Funk–Hecke theorem, lobe(n) = Σ_l a_l Σ_m L_lm Y_lm(n).
//!
//! a_l = 2π ∫₋₁¹ k(c) P_l(c) dc for the lobe's kernel k:
//! - diffuse, k(c) = max(0, c): a = (π, 2π/3, π/4);
//! - normalised Phong, k(c) = (s+1)/(2π) max(0, c)^s: a = (1, (s+1)/(s+2), s/(s+3)).
//!   Nine coefficients cannot hold a lobe that narrow; the glossy value is reported only to
//!   show that.

use super::irradiance::Lobe;
use crate::probe::Probe;
use crate::sphere::{self, PixelAngles};
use glam::DVec3;
use std::f64::consts::PI;

/// The nine real SH basis functions at a unit direction (any orthonormal real basis gives
/// the same lobe values; this is the usual one with (x, y, z) = d).
#[must_use]
pub fn basis(d: DVec3) -> [f64; 9] {
    let (x, y, z) = (d.x, d.y, d.z);
    [
        0.282_094_791_773_878_1,
        0.488_602_511_902_919_9 * y,
        0.488_602_511_902_919_9 * z,
        0.488_602_511_902_919_9 * x,
        1.092_548_430_592_079 * x * y,
        1.092_548_430_592_079 * y * z,
        0.315_391_565_252_520_05 * (3.0 * z * z - 1.0),
        1.092_548_430_592_079 * x * z,
        0.546_274_215_296_039_5 * (x * x - y * y),
    ]
}

/// A frame's projection onto the nine basis functions, per channel: Σ L·Y_lm·dΩ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sh9 {
    pub coefficients: [[f64; 3]; 9],
}

impl Sh9 {
    /// Projects a sanitised probe (every pixel, f64).
    #[must_use]
    pub fn project(probe: &Probe) -> Sh9 {
        let angles = PixelAngles::new(probe.width, probe.height);
        let d_omega = sphere::row_solid_angles(probe.width, probe.height);
        let mut c = [[0.0f64; 3]; 9];
        for y in 0..probe.height {
            let mut row = [[0.0f64; 3]; 9];
            for x in 0..probe.width {
                let p = probe.at(x, y);
                if p == [0.0; 3] {
                    continue;
                }
                let b = basis(angles.direction(x, y));
                for (k, bk) in b.iter().enumerate() {
                    for ch in 0..3 {
                        row[k][ch] += p[ch] as f64 * bk;
                    }
                }
            }
            for k in 0..9 {
                for ch in 0..3 {
                    c[k][ch] += row[k][ch] * d_omega[y];
                }
            }
        }
        Sh9 { coefficients: c }
    }

    /// The lobe's band weights a_0, a_1, a_2.
    #[must_use]
    pub fn band_weights(lobe: Lobe) -> [f64; 3] {
        match lobe {
            Lobe::Diffuse => [PI, 2.0 * PI / 3.0, PI / 4.0],
            Lobe::Phong(s) => {
                let s = s as f64;
                [1.0, (s + 1.0) / (s + 2.0), s / (s + 3.0)]
            }
        }
    }

    /// The lobe integral at each axis from the nine coefficients.
    #[must_use]
    pub fn lobe(&self, axes: &[DVec3], lobe: Lobe) -> Vec<[f64; 3]> {
        let a = Self::band_weights(lobe);
        const BAND: [usize; 9] = [0, 1, 1, 1, 2, 2, 2, 2, 2];
        axes.iter()
            .map(|n| {
                let b = basis(*n);
                let mut e = [0.0f64; 3];
                for k in 0..9 {
                    for ch in 0..3 {
                        e[ch] += a[BAND[k]] * self.coefficients[k][ch] * b[k];
                    }
                }
                e
            })
            .collect()
    }

    /// ∫ L dΩ per channel: L_00 / Y_00.
    #[must_use]
    pub fn total_rgb(&self) -> [f64; 3] {
        self.coefficients[0].map(|c| c / 0.282_094_791_773_878_1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::irradiance::exact_lobe;

    #[test]
    fn basis_is_orthonormal_on_the_sphere() {
        let dirs = sphere::fibonacci_sphere(20000);
        let w = 4.0 * PI / dirs.len() as f64;
        for i in 0..9 {
            for j in 0..9 {
                let s: f64 = dirs.iter().map(|d| basis(*d)[i] * basis(*d)[j] * w).sum();
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((s - want).abs() < 2e-3, "{i},{j}: {s}");
            }
        }
    }

    #[test]
    fn reproduces_low_frequency_lighting_exactly() {
        // L = 1 + 0.5·d.y + 0.3·d.x·d.z is band-limited to l ≤ 2, so SH9 irradiance equals
        // the brute-force integral (up to quadrature).
        let (w, h) = (256, 128);
        let mut p = Probe::constant(w, h, [0.0; 3]);
        for y in 0..h {
            for x in 0..w {
                let d = sphere::pixel_direction(x, y, w, h);
                let l = (1.0 + 0.5 * d.y + 0.3 * d.x * d.z) as f32;
                *p.at_mut(x, y) = [l, 0.5 * l, 2.0 * l];
            }
        }
        let axes = sphere::fibonacci_sphere(64);
        let sh = Sh9::project(&p);
        let exact = exact_lobe(&p, &axes, Lobe::Diffuse);
        for (a, b) in sh.lobe(&axes, Lobe::Diffuse).iter().zip(&exact) {
            for ch in 0..3 {
                assert!((a[ch] / b[ch] - 1.0).abs() < 1e-3, "{a:?} {b:?}");
            }
        }
        let total = p.total_rgb();
        for ch in 0..3 {
            assert!((sh.total_rgb()[ch] / total[ch] - 1.0).abs() < 1e-12);
        }
    }
}
