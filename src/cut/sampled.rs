//! The Monte Carlo baseline of the paper's Fig. 2: N lights drawn by importance sampling the
//! energy e = Y·dΩ. Each draw picks pixel p with probability e_p / E (E = Σ e) and becomes a
//! light at p's direction with rgb = L_p·dΩ_p · E / (N·e_p), so that the light set is an
//! unbiased estimate of the frame and every light carries energy E / N.
//!
//! The random stream is SplitMix64 (Steele, Lea & Flood 2014), seeded per draw set, so a
//! seed gives the same lights on every machine and run.

use crate::light::{Light, Region};
use crate::probe::Probe;
use crate::sphere::{self, PixelAngles};

/// SplitMix64: a 64-bit generator with a one-word state; uniform in [0, 1) via the top 53
/// bits.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    #[must_use]
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// The cumulative energy of a frame's pixels in raster order, for drawing pixels in
/// proportion to their energy.
#[derive(Debug, Clone, Default)]
pub struct EnergyCdf {
    width: usize,
    /// cdf[i] = Σ_{j ≤ i} e_j.
    cdf: Vec<f64>,
}

impl EnergyCdf {
    /// The distribution of a sanitised probe.
    #[must_use]
    pub fn new(probe: &Probe) -> Self {
        let d_omega = sphere::row_solid_angles(probe.width, probe.height);
        let mut run = 0.0f64;
        let cdf = probe
            .rgb
            .iter()
            .enumerate()
            .map(|(i, &p)| {
                run += probe.y(p) * d_omega[i / probe.width.max(1)];
                run
            })
            .collect();
        EnergyCdf {
            width: probe.width,
            cdf,
        }
    }

    /// E: the frame's total energy.
    #[must_use]
    pub fn total(&self) -> f64 {
        self.cdf.last().copied().unwrap_or(0.0)
    }

    /// The pixel whose cumulative-energy interval holds ξ·E (ξ in [0, 1)); only pixels with
    /// energy have a non-empty interval.
    #[must_use]
    pub fn pixel(&self, xi: f64) -> usize {
        let target = xi * self.total();
        self.cdf
            .partition_point(|&c| c <= target)
            .min(self.cdf.len().saturating_sub(1))
    }
}

/// N lights importance-sampled from a sanitised probe with the given seed; none for a
/// frame with no energy.
#[must_use]
pub fn sampled_lights(probe: &Probe, cdf: &EnergyCdf, n: usize, seed: u64) -> Vec<Light> {
    let total = cdf.total();
    if n == 0 || total.is_nan() || total <= 0.0 {
        return Vec::new();
    }
    let angles = PixelAngles::new(probe.width, probe.height);
    let d_omega = sphere::row_solid_angles(probe.width, probe.height);
    let mut rng = SplitMix64::new(seed);
    (0..n)
        .map(|_| {
            let i = cdf.pixel(rng.next_f64());
            let (x, y) = (i % cdf.width, i / cdf.width);
            let p = probe.rgb[i];
            let e = probe.y(p) * d_omega[y];
            // e > 0: a pixel without energy has an empty interval and is never drawn.
            let scale = d_omega[y] * total / (n as f64 * e);
            let direction = angles.direction(x, y);
            Light {
                direction,
                spread: crate::light::lobe(e, e, direction, cdf.width, probe.height),
                rgb: [
                    p[0] as f64 * scale,
                    p[1] as f64 * scale,
                    p[2] as f64 * scale,
                ],
                region: Region::new(x as u32, y as u32, x as u32 + 1, y as u32 + 1),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_only_pixels_with_energy_and_carries_total() {
        let mut p = Probe::constant(16, 8, [0.0; 3]);
        *p.at_mut(3, 1) = [1.0, 2.0, 3.0];
        *p.at_mut(10, 6) = [4.0; 3];
        let cdf = EnergyCdf::new(&p);
        let lights = sampled_lights(&p, &cdf, 100, 7);
        assert_eq!(lights.len(), 100);
        let total: f64 = lights.iter().map(|l| l.energy()).sum();
        assert!((total / cdf.total() - 1.0).abs() < 1e-12);
        assert!(lights
            .iter()
            .all(|l| [(3, 1), (10, 6)].contains(&(l.region.x0, l.region.y0))));
        assert_eq!(lights, sampled_lights(&p, &cdf, 100, 7));
        assert!(sampled_lights(
            &Probe::constant(4, 2, [0.0; 3]),
            &EnergyCdf::new(&Probe::constant(4, 2, [0.0; 3])),
            5,
            1
        )
        .is_empty());
    }
}
