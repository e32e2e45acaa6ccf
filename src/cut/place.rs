//! One light per region: its colour is the region's Σ L·dΩ per channel, its direction the
//! region's energy centroid on the sphere (or the region's centre).

use super::blocks::{PlacementBlocks, RegionSums, BLOCK};
use super::settings::Placement;
use crate::light::{Light, Region};
use crate::probe::Probe;
use crate::sphere::{self, PixelAngles};
use glam::DVec3;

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

/// Sums radiance, energy and energy-weighted direction over the pixels [x0, x1) × [y0, y1)
/// of a frame, in f64: from the whole blocks inside it, when `blocks` holds this frame's,
/// and the frame's pixels elsewhere (row by row).
pub(crate) fn rect_sums(
    probe: &Probe,
    angles: &PixelAngles,
    d_omega: &[f64],
    blocks: Option<&PlacementBlocks>,
    (x0, x1): (usize, usize),
    (y0, y1): (usize, usize),
) -> RegionSums {
    let w = probe.width;
    let blocks = blocks.filter(|b| b.complete_for(w, probe.height));
    let ((ix0, ix1), (iy0, iy1)) = match blocks {
        Some(b) => b.interior((x0, x1), (y0, y1)),
        None => ((x1, x1), (y1, y1)),
    };
    let mut sums = RegionSums::default();

    // Pixels: whole rows above and below the interior, its left and right strips beside it.
    let pixel_runs = |y: usize| -> [(usize, usize); 2] {
        if (iy0..iy1).contains(&y) && ix0 < ix1 {
            [(x0, ix0), (ix1, x1)]
        } else {
            [(x0, x1), (x1, x1)]
        }
    };
    for y in y0..y1 {
        let mut acc = [0.0f64; 6];
        for (a, b) in pixel_runs(y).into_iter().filter(|(a, b)| a < b) {
            accumulate_row(
                &probe.rgb[y * w + a..y * w + b],
                &angles.sin_lon[a..b],
                &angles.cos_lon[a..b],
                &probe.luminance,
                1.0,
                &mut acc,
            );
        }
        sums.add_row(acc, angles.sin_theta[y], angles.cos_theta[y], d_omega[y]);
    }
    if let Some(b) = blocks.filter(|_| ix0 < ix1 && iy0 < iy1) {
        let (bx0, bx1) = (ix0 / BLOCK, ix1.div_ceil(BLOCK));
        for by in iy0 / BLOCK..iy1.div_ceil(BLOCK) {
            for block in &b.blocks[by * b.bw + bx0..by * b.bw + bx1] {
                sums.add(block);
            }
        }
    }
    sums
}

/// [`rect_sums`] over a region.
fn region_sums(
    probe: &Probe,
    angles: &PixelAngles,
    d_omega: &[f64],
    blocks: Option<&PlacementBlocks>,
    r: Region,
) -> RegionSums {
    let span = |a: u32, b: u32| (a as usize, b as usize);
    rect_sums(
        probe,
        angles,
        d_omega,
        blocks,
        span(r.x0, r.x1),
        span(r.y0, r.y1),
    )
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
///
/// `blocks`, when they are this frame's, give the sums over the whole blocks inside each
/// region; the result is the same to rounding either way.
#[must_use]
pub fn place_lights(
    probe: &Probe,
    regions: &[Region],
    placement: Placement,
    blocks: Option<&PlacementBlocks>,
) -> Vec<Light> {
    let angles = PixelAngles::new(probe.width, probe.height);
    let d_omega = sphere::row_solid_angles(probe.width, probe.height);
    regions
        .iter()
        .map(|&region| {
            let sums = region_sums(probe, &angles, &d_omega, blocks, region);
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
                spread: crate::light::lobe(
                    sums.weighted_direction.length(),
                    sums.energy,
                    direction,
                    probe.width,
                    probe.height,
                ),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cut::sat::EnergyTable;

    /// A frame of noise with a bright spot, `w × h`.
    fn noise(w: usize, h: usize) -> Probe {
        let mut lcg = crate::testing::Lcg(7);
        let mut rgb = Vec::with_capacity(w * h);
        for _ in 0..w * h {
            let v = lcg.next_f32();
            rgb.push([v, 0.3 * v + 0.2, (1.0 - v) * 0.5]);
        }
        rgb[(h / 2) * w + w / 3] = [3e4, 2e4, 1e4];
        Probe::new(w, h, rgb).unwrap()
    }

    /// Regions across, along and inside block edges, at the frame's edges, and too small
    /// to hold a whole block.
    fn regions(w: u32, h: u32) -> Vec<Region> {
        let mut out = vec![
            Region::new(0, 0, w, h),
            Region::new(0, 0, w, 1),
            Region::new(1, 1, w - 1, h - 1),
            Region::new(w / 3, h / 4, w, h),
            Region::new(0, h / 2, (w / 2).max(1), h),
        ];
        for (x0, y0, x1, y1) in [
            (16, 16, 32, 32),
            (15, 17, 49, 33),
            (3, 2, 14, 15),
            (16, 0, 17, 40),
        ] {
            if x1 <= w && y1 <= h {
                out.push(Region::new(x0, y0, x1, y1));
            }
        }
        out
    }

    /// A light placed from the block sums equals the one placed from the pixels, to
    /// rounding: colour to 1e-12 relative, direction to 1e-12.
    #[test]
    fn block_sums_give_the_pixels_lights() {
        for (w, h) in [(64usize, 32usize), (50, 25), (7, 3), (100, 47), (256, 128)] {
            let p = noise(w, h);
            let table = EnergyTable::new(&p);
            let blocks = table.over(&p).placement();
            for r in regions(w as u32, h as u32) {
                let fast = place_lights(&p, &[r], Placement::Centroid, Some(blocks));
                let slow = place_lights(&p, &[r], Placement::Centroid, None);
                let (f, s) = (&fast[0], &slow[0]);
                for ch in 0..3 {
                    let rel = (f.rgb[ch] - s.rgb[ch]).abs() / s.rgb[ch].abs();
                    assert!(rel <= 1e-12, "{w}×{h} {r:?} channel {ch}: {rel:e}");
                }
                let d = (f.direction - s.direction).length();
                assert!(d <= 1e-12, "{w}×{h} {r:?}: direction off by {d:e}");
            }
        }
    }

    /// Block sums of another frame size, or of a frame whose rows have not all come in,
    /// are not used: the lights are the pixel path's, bit for bit.
    #[test]
    fn block_sums_of_another_frame_are_ignored() {
        let p = noise(64, 32);
        let other = noise(48, 32);
        let table = EnergyTable::new(&other);
        let mut partial = EnergyTable::default();
        partial.begin(64, 32, p.luminance);
        for row in p.rgb.chunks_exact(64).take(20) {
            partial.push_row(row);
        }
        let r = Region::new(0, 0, 64, 32);
        let slow = place_lights(&p, &[r], Placement::Centroid, None);
        for blocks in [table.over(&other).placement(), partial.over(&p).placement()] {
            let got = place_lights(&p, &[r], Placement::Centroid, Some(blocks));
            assert_eq!(got[0].rgb.map(f64::to_bits), slow[0].rgb.map(f64::to_bits));
            assert_eq!(got[0].direction, slow[0].direction);
        }
    }
}
