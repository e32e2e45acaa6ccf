//! A light and the region of the frame it stands for: what the cut produces and every
//! later stage (tracking, smoothing, measures, outputs) consumes.

use crate::probe::LUMINANCE;
use crate::sphere;
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A half-open pixel rectangle [x0, x1) × [y0, y1) of a lat-long frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(into = "[u32; 4]", from = "[u32; 4]")]
pub struct Region {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl Region {
    /// The one pixel of a W×H lat-long frame that lat-long position `uv` falls in.
    #[must_use]
    pub fn pixel_at(uv: [f64; 2], width: usize, height: usize) -> Region {
        let cell = |t: f64, n: usize| {
            let n = n.max(1);
            ((t.clamp(0.0, 1.0) * n as f64) as usize).min(n - 1) as u32
        };
        let (x, y) = (cell(uv[0], width), cell(uv[1], height));
        Region {
            x0: x,
            y0: y,
            x1: x + 1,
            y1: y + 1,
        }
    }

    #[must_use]
    pub fn new(x0: u32, y0: u32, x1: u32, y1: u32) -> Self {
        Region { x0, y0, x1, y1 }
    }
    #[must_use]
    pub fn width(&self) -> u32 {
        self.x1 - self.x0
    }
    #[must_use]
    pub fn height(&self) -> u32 {
        self.y1 - self.y0
    }
    #[must_use]
    pub fn pixels(&self) -> u64 {
        self.width() as u64 * self.height() as u64
    }
}

impl From<Region> for [u32; 4] {
    fn from(r: Region) -> Self {
        [r.x0, r.y0, r.x1, r.y1]
    }
}

impl From<[u32; 4]> for Region {
    fn from(a: [u32; 4]) -> Self {
        Region::new(a[0], a[1], a[2], a[3])
    }
}

/// A directional light standing for one region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    /// Unit vector towards the light (the convention of [`crate::sphere`]).
    pub direction: DVec3,
    /// Σ over the region of radiance × solid angle, per channel (radiance units × sr).
    /// The diffuse irradiance it gives a normal n is rgb · max(0, n·direction).
    pub rgb: [f64; 3],
    /// The region it stands for.
    pub region: Region,
    /// Angular diameter (radians) of its lobe: the uniform disc whose energy has the same
    /// mean resultant length as the light's energy about its direction, pixels counted as
    /// discs of their own solid angle ([`lobe`]). What renderers take as a distant light's
    /// angle (USD `inputs:angle`, Blender's sun angle).
    pub spread: f64,
}

/// Angular diameter (radians) of the disc with the solid angle of `region` in a W×H frame,
/// Ω = Δλ·(cos θ₀ − cos θ₁): 2·acos(1 − Ω/2π). The lobe of a light known only by its
/// region (a lights file written before lobes were recorded).
#[must_use]
pub fn region_disc(region: Region, width: usize, height: usize) -> f64 {
    if width == 0 || height == 0 {
        return 0.0;
    }
    let dphi = 2.0 * PI * region.width() as f64 / width as f64;
    let (t0, t1) = (
        PI * region.y0 as f64 / height as f64,
        PI * region.y1 as f64 / height as f64,
    );
    let omega = dphi * (t0.cos() - t1.cos());
    2.0 * (1.0 - omega / (2.0 * PI)).clamp(-1.0, 1.0).acos()
}

/// The lobe diameter (radians) of a light at `direction` whose energy Σe has resultant
/// |Σ e·d| = `resultant`, with d the pixel centres' directions of a `width`×`height` frame:
/// the cap with the same mean resultant length once each pixel is taken as the cap of its
/// own solid angle dΩ = (2π/W)(π/H)·cos φ at the light's latitude φ. Spreads add as
/// 1 − R does (for small angles, the mean squared angle): 1 − R_lobe = (1 − |Σe·d|/Σe) +
/// dΩ/4π. So one pixel's light gets that pixel's disc, and a uniform cap its own diameter.
/// 0 for a light without energy.
#[must_use]
pub fn lobe(resultant: f64, energy: f64, direction: DVec3, width: usize, height: usize) -> f64 {
    if !(energy > 0.0 && resultant.is_finite() && width > 0 && height > 0) {
        return 0.0;
    }
    let cos_lat = (1.0 - direction.y * direction.y).max(0.0).sqrt();
    let pixel = (2.0 * PI / width as f64) * (PI / height as f64) * cos_lat;
    let r = (resultant / energy).min(1.0) - pixel / (4.0 * PI);
    sphere::cap_diameter(r)
}

/// The lobe diameter of the union of lobes: (energy, direction, spread) of each part;
/// their resultants add as vectors (each part's R · E · d).
#[must_use]
pub fn merged_spread(parts: &[(f64, DVec3, f64)]) -> f64 {
    let (mut sum, mut energy) = (DVec3::ZERO, 0.0);
    for &(e, d, spread) in parts {
        sum += d * (e * sphere::cap_resultant(spread));
        energy += e;
    }
    if energy > 0.0 && sum.is_finite() {
        sphere::cap_diameter((sum.length() / energy).min(1.0))
    } else {
        0.0
    }
}

impl Light {
    /// The light's monochrome energy, Y of its rgb with the paper's weights (what tracking
    /// and the stability measures compare).
    #[must_use]
    pub fn energy(&self) -> f64 {
        self.energy_with(LUMINANCE)
    }

    /// Y = w · rgb for luminance weights `w`.
    #[must_use]
    pub fn energy_with(&self, w: [f64; 3]) -> f64 {
        w[0] * self.rgb[0] + w[1] * self.rgb[1] + w[2] * self.rgb[2]
    }

    /// Lat-long position of the light's direction.
    #[must_use]
    pub fn uv(&self) -> [f64; 2] {
        sphere::uv_from_direction(self.direction)
    }
}

/// Σ of the lights' rgb.
#[must_use]
pub fn total_rgb(lights: &[Light]) -> [f64; 3] {
    lights.iter().fold([0.0; 3], |mut t, l| {
        for c in 0..3 {
            t[c] += l.rgb[c];
        }
        t
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Σ e·d and Σ e of a uniform cap of half-angle `alpha` about +Y, by rings.
    fn cap_sums(alpha: f64) -> (f64, f64) {
        let rings = 20_000;
        let (mut resultant, mut energy) = (0.0, 0.0);
        for k in 0..rings {
            let t = alpha * (k as f64 + 0.5) / rings as f64;
            let e = t.sin();
            resultant += e * t.cos();
            energy += e;
        }
        (resultant, energy)
    }

    /// A uniform cap's lobe is its own diameter (the pixel term aside, in a frame so fine
    /// that a pixel is negligible); a lobe never leaves [0, 2π].
    #[test]
    fn a_uniform_cap_gets_its_own_diameter() {
        for degrees in [0.5f64, 5.0, 40.0, 120.0, 180.0, 300.0] {
            let alpha = 0.5 * degrees.to_radians();
            let (r, e) = cap_sums(alpha);
            let got = lobe(r, e, DVec3::Y, 1 << 20, 1 << 19).to_degrees();
            assert!((got / degrees - 1.0).abs() < 1e-3, "{degrees}°: {got}°");
        }
        assert_eq!(lobe(0.0, 0.0, DVec3::Y, 64, 32), 0.0);
        assert!((lobe(0.0, 1.0, DVec3::X, 64, 32) - 2.0 * PI).abs() < 1e-12);
    }

    /// One pixel's light gets the disc of that pixel's solid angle.
    #[test]
    fn one_pixel_gets_its_own_disc() {
        let (w, h) = (1024, 512);
        for y in [3usize, 100, 256] {
            let d = sphere::pixel_direction(17, y, w, h);
            let omega = sphere::pixel_solid_angle(y, w, h);
            let disc = 2.0 * (1.0 - omega / (2.0 * PI)).acos();
            let got = lobe(2.5, 2.5, d, w, h);
            assert!(
                (got / disc - 1.0).abs() < 1e-6,
                "row {y}: {got} against {disc}"
            );
        }
    }

    /// Two halves of a cap, merged, have the cap's lobe; merging a lobe with itself
    /// changes nothing.
    #[test]
    fn merged_halves_have_the_whole_lobe() {
        let alpha = 30f64.to_radians();
        // An inner cap and the ring around it, both about +Y.
        let (rw, ew) = cap_sums(alpha);
        let whole = sphere::cap_diameter(rw / ew);
        let (ri, ei) = cap_sums(0.5 * alpha);
        let (ro, eo) = (rw - ri, ew - ei);
        let parts = [
            (ei, DVec3::Y, sphere::cap_diameter(ri / ei)),
            (eo, DVec3::Y, sphere::cap_diameter(ro / eo)),
        ];
        assert!((merged_spread(&parts) / whole - 1.0).abs() < 1e-6);
        let one = [(1.0, DVec3::X, 0.3), (2.0, DVec3::X, 0.3)];
        assert!((merged_spread(&one) - 0.3).abs() < 1e-12);
    }
}
