//! Key lights and a residual: a frame's compact bright sources (suns, lamps) as lights of
//! their own, and the rest of the frame as an image (`extract --residual dome`) or as its
//! nine spherical-harmonic irradiance coefficients (`--residual sh9`).
//!
//! The keys are what the coherent median cut takes as sources (`coherent::sources`):
//! pixels holding about a light's share E/N of the frame's energy or more, with their
//! halo, each source cut into lights by its share (`coherent::source_lights`). A pixel
//! a source takes at weight w gives w·L to the keys and keeps (1 − w)·L in the residual, so
//! keys + residual = the frame, pixel by pixel; a frame without such pixels has no keys
//! and is all residual.

use crate::cut::coherent::sources;
use crate::cut::sat::EnergyTable;
use crate::light::Light;
use crate::measure::sh9::Sh9;
use crate::probe::Probe;
use crate::sphere;

/// A frame split into key lights and what they leave.
#[derive(Debug, Clone)]
pub struct Keys {
    /// The compact sources' lights: Σ w·L·dΩ over the parts of pixels they take.
    pub lights: Vec<Light>,
    /// The frame without what the keys took: (1 − w)·L at every pixel.
    pub residual: Probe,
    /// The frame's pixels with positive energy.
    pub energetic_pixels: u64,
}

/// The key lights of a sanitised probe at the share of `n` lights, and its residual.
#[must_use]
pub fn keys(probe: &Probe, n: usize) -> Keys {
    let table = EnergyTable::new(probe);
    let energy = table.over(probe);
    let found = sources(probe, &energy, n, &[]);
    let d_omega = sphere::row_solid_angles(probe.width, probe.height);
    let lights: Vec<Light> = found.lights(probe, &d_omega);
    let mut residual = probe.clone();
    for &(i, w) in &found.pixels {
        let keep = (1.0 - w).max(0.0) as f32;
        for c in &mut residual.rgb[i] {
            *c *= keep;
        }
    }
    Keys {
        lights,
        residual,
        energetic_pixels: energy.count_all(),
    }
}

/// The diffuse RMS error (a fraction) of key lights plus a residual's SH9 irradiance
/// against exact integration of `probe`, at 256 normals (as `eval` measures it).
#[must_use]
pub fn keys_and_sh9_error(probe: &Probe, lights: &[Light], sh9: &[[f64; 3]; 9]) -> f64 {
    use crate::measure::irradiance::{exact_irradiance, lights_irradiance, relative_errors};
    let normals = sphere::fibonacci_sphere(256);
    let exact = exact_irradiance(probe, &normals);
    let mut approx = lights_irradiance(lights, &normals);
    for (e, &n) in approx.iter_mut().zip(&normals) {
        let ambient = sh9_irradiance_at(sh9, n);
        (0..3).for_each(|c| e[c] += ambient[c]);
    }
    relative_errors(&approx, &exact).0
}

/// The nine spherical-harmonic coefficients of the irradiance of a probe, per channel:
/// E_lm = Â_l · L_lm with L_lm = Σ L·Y_lm·dΩ (`Sh9::project`) and Â = (π, 2π/3, π/4)
/// (Ramamoorthi and Hanrahan, 2001), so that E(n) = Σ E_lm · Y_lm(n) in the real basis
/// 0.282095; 0.488603·(y, z, x); 1.092548·(xy, yz); 0.315392·(3z² − 1); 1.092548·xz;
/// 0.546274·(x² − y²), in that order, with (x, y, z) the direction (y up).
#[must_use]
pub fn irradiance_sh9(probe: &Probe) -> [[f64; 3]; 9] {
    const BAND: [usize; 9] = [0, 1, 1, 1, 2, 2, 2, 2, 2];
    let a = Sh9::band_weights(crate::measure::irradiance::Lobe::Diffuse);
    let l = Sh9::project(probe).coefficients;
    std::array::from_fn(|k| l[k].map(|c| c * a[BAND[k]]))
}

/// The diffuse irradiance at `normal` of SH9 irradiance coefficients (as
/// [`irradiance_sh9`] gives them): Σ E_lm·Y_lm(n).
#[must_use]
pub fn sh9_irradiance_at(sh9: &[[f64; 3]; 9], normal: glam::DVec3) -> [f64; 3] {
    let b = crate::measure::sh9::basis(normal);
    std::array::from_fn(|ch| (0..9).map(|k| sh9[k][ch] * b[k]).sum())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sky with a sun: keys + residual = the frame pixel by pixel (the residual in f32),
    /// the keys hold the sun, the residual keeps the sky.
    #[test]
    fn keys_and_residual_sum_to_the_frame() {
        let (w, h) = (128, 64);
        let mut rgb = vec![[0.5f32, 0.6, 0.8]; w * h];
        rgb[20 * w + 40] = [5e4, 4e4, 3e4];
        rgb[20 * w + 41] = [2e4, 1.6e4, 1.2e4];
        let p = Probe::new(w, h, rgb).unwrap();
        let k = keys(&p, 64);
        assert!(!k.lights.is_empty());
        let total = p.total_rgb();
        let (keys_rgb, rest) = (crate::light::total_rgb(&k.lights), k.residual.total_rgb());
        for c in 0..3 {
            let sum = keys_rgb[c] + rest[c];
            assert!(
                (sum / total[c] - 1.0).abs() < 1e-6,
                "{c}: {sum} against {}",
                total[c]
            );
        }
        // The sun is nearly all in the keys; the sky far from it is untouched.
        assert!(k.residual.at(40, 20)[0] < 0.01 * 5e4);
        assert_eq!(k.residual.at(100, 50), [0.5, 0.6, 0.8]);
        // A frame without compact sources has no keys.
        let flat = Probe::constant(w, h, [1.0; 3]);
        let k = keys(&flat, 64);
        assert!(k.lights.is_empty());
        assert_eq!(k.residual.rgb, flat.rgb);
    }

    /// A constant sky's SH9 irradiance is π·L everywhere, as the lights of its cut give.
    #[test]
    fn sh9_irradiance_of_a_constant_sky() {
        let p = Probe::constant(256, 128, [1.0, 2.0, 0.5]);
        let sh = irradiance_sh9(&p);
        for n in sphere::fibonacci_sphere(16) {
            let e = sh9_irradiance_at(&sh, n);
            for (c, want) in [1.0, 2.0, 0.5].into_iter().enumerate() {
                let want = std::f64::consts::PI * want;
                assert!((e[c] / want - 1.0).abs() < 1e-3, "{n}: {e:?}");
            }
        }
    }
}
