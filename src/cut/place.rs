//! One light per region: its colour is the region's Σ L·dΩ per channel, its direction the
//! region's energy centroid on the sphere (or the region's centre).

use super::{Light, Placement, Region};
use crate::probe::Probe;
use crate::sphere::{self, PixelAngles};
use glam::DVec3;

/// The sums over a region that define its light.
#[derive(Debug, Clone, Copy, Default)]
struct RegionSums {
    /// Σ L·dΩ per channel.
    rgb: [f64; 3],
    /// Σ e·d with e = Y·dΩ and d the pixel direction.
    weighted_direction: DVec3,
    /// Σ e.
    energy: f64,
}

/// Adds weight × Σ over the pixels of `row` of (R, G, B, Y, Y sin λ, Y cos λ) to `acc`,
/// with `sin_lon`/`cos_lon` the pixels' sin λ and cos λ: the one row kernel of every
/// placement (per-frame and coherent).
///
/// Pixel i goes into partial sum i mod 4 (four independent addition chains the compiler
/// can vectorise), and the four are added in a fixed order, so the result is the same on
/// every run and thread count.
#[inline]
pub(crate) fn accumulate_row(
    row: &[[f32; 3]],
    sin_lon: &[f64],
    cos_lon: &[f64],
    lum_w: &[f64; 3],
    weight: f64,
    acc: &mut [f64; 6],
) {
    const LANES: usize = 4;
    let n = row.len();
    let (sin, cos) = (&sin_lon[..n], &cos_lon[..n]);
    let mut s = [[0.0f64; 6]; LANES];
    let add = |s: &mut [f64; 6], p: &[f32; 3], sp: f64, cp: f64| {
        let (r, g, b) = (p[0] as f64, p[1] as f64, p[2] as f64);
        let lum = (lum_w[0] * r + lum_w[1] * g + lum_w[2] * b).max(0.0);
        s[0] += r;
        s[1] += g;
        s[2] += b;
        s[3] += lum;
        s[4] += lum * sp;
        s[5] += lum * cp;
    };
    let full = n / LANES * LANES;
    for ((p, sp), cp) in row[..full]
        .chunks_exact(LANES)
        .zip(sin[..full].chunks_exact(LANES))
        .zip(cos[..full].chunks_exact(LANES))
    {
        for j in 0..LANES {
            add(&mut s[j], &p[j], sp[j], cp[j]);
        }
    }
    for j in full..n {
        add(&mut s[j - full], &row[j], sin[j], cos[j]);
    }
    for (k, a) in acc.iter_mut().enumerate() {
        *a += ((s[0][k] + s[1][k]) + (s[2][k] + s[3][k])) * weight;
    }
}

/// Sums radiance, energy and energy-weighted direction over a region, row by row in f64.
fn region_sums(probe: &Probe, angles: &PixelAngles, d_omega: &[f64], r: Region) -> RegionSums {
    let mut sums = RegionSums::default();
    let (x0, x1) = (r.x0 as usize, r.x1 as usize);
    for y in r.y0 as usize..r.y1 as usize {
        let row = &probe.rgb[y * probe.width + x0..y * probe.width + x1];
        let mut acc = [0.0f64; 6];
        accumulate_row(
            row,
            &angles.sin_lon[x0..x1],
            &angles.cos_lon[x0..x1],
            &probe.luminance,
            1.0,
            &mut acc,
        );
        let [rr, gg, bb, ys, ysin, ycos] = acc;
        let w = d_omega[y];
        let (st, ct) = (angles.sin_theta[y], angles.cos_theta[y]);
        sums.rgb[0] += rr * w;
        sums.rgb[1] += gg * w;
        sums.rgb[2] += bb * w;
        sums.energy += ys * w;
        sums.weighted_direction += sphere::row_weighted_direction(st, ct, ys, ysin, ycos) * w;
    }
    sums
}

/// Direction through the centre of a region.
#[must_use]
pub fn region_center(r: Region, width: usize, height: usize) -> DVec3 {
    sphere::direction_from_uv(
        (r.x0 as f64 + r.x1 as f64) * 0.5 / width as f64,
        (r.y0 as f64 + r.y1 as f64) * 0.5 / height as f64,
    )
}

/// One light per region of a sanitised probe.
///
/// The centroid is the normalised Σ e·d; where the region's energy is spread so evenly
/// around the sphere that |Σ e·d| < 1e-9 Σ e (one light for a whole constant sphere),
/// no direction is preferred and the region's centre is used.
#[must_use]
pub fn place_lights(probe: &Probe, regions: &[Region], placement: Placement) -> Vec<Light> {
    let angles = PixelAngles::new(probe.width, probe.height);
    let d_omega = sphere::row_solid_angles(probe.width, probe.height);
    regions
        .iter()
        .map(|&region| {
            let sums = region_sums(probe, &angles, &d_omega, region);
            let center = || region_center(region, probe.width, probe.height);
            let direction = match placement {
                Placement::Center => center(),
                Placement::Centroid => {
                    let len = sums.weighted_direction.length();
                    if len > 1e-9 * sums.energy && len.is_finite() {
                        sums.weighted_direction / len
                    } else {
                        center()
                    }
                }
            };
            Light {
                direction,
                rgb: sums.rgb,
                region,
            }
        })
        .collect()
}
