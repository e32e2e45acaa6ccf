//! Placement: one light per fractional region, its pixels weighted by coverage.

use super::frac::{coverage, FracRegion};
use super::taken::{in_rows, Taken};
use crate::cut::blocks::RegionSums;
use crate::cut::place::rect_sums;
use crate::light::Light;
use crate::probe::Probe;
use crate::sphere::{self, PixelAngles};

/// Σ over the pixels of `row` (frame columns `x0..`) of weight × (R, G, B, Y, Y sin λ,
/// Y cos λ), added to `acc` (the per-frame placement's row kernel).
pub(super) fn accumulate(
    row: &[[f32; 3]],
    x0: usize,
    angles: &PixelAngles,
    lum_w: &[f64; 3],
    weight: f64,
    acc: &mut [f64; 6],
) {
    crate::cut::place::accumulate_row(
        row,
        &angles.sin_lon[x0..],
        &angles.cos_lon[x0..],
        lum_w,
        weight,
        acc,
    );
}

/// One light per fractional region: Σ coverage · L · dΩ per channel, and the energy
/// centroid on the sphere (the region's centre where the energy has no direction). Lights
/// without energy are left out.
///
/// The region's whole pixels (whole rows, whole columns) are summed by
/// `rect_sums`, from `blocks` where they are this frame's;
/// the partly covered rows and columns around them pixel by pixel, weighted.
#[must_use]
pub fn place_frac(
    probe: &Probe,
    regions: &[FracRegion],
    blocks: Option<&crate::cut::blocks::PlacementBlocks>,
) -> Vec<Light> {
    place_frac_without(probe, regions, blocks, &[])
}

/// [`place_frac`] of the frame without the parts of pixels `taken` (a source's part, with
/// lights of its own), sorted by row.
#[must_use]
pub(crate) fn place_frac_without(
    probe: &Probe,
    regions: &[FracRegion],
    blocks: Option<&crate::cut::blocks::PlacementBlocks>,
    taken: &[Taken],
) -> Vec<Light> {
    debug_assert!(
        taken
            .windows(2)
            .all(|p| (p[0].y, p[0].x) <= (p[1].y, p[1].x)),
        "taken parts by row"
    );
    let (w, h) = (probe.width, probe.height);
    let angles = PixelAngles::new(w, h);
    let d_omega = sphere::row_solid_angles(w, h);
    let mut out = Vec::with_capacity(regions.len());
    for r in regions {
        let mut sums = RegionSums::default();
        let ys = r.y0.floor() as usize..(r.y1.ceil() as usize).min(h);
        // Columns in the cut's unrolled coordinates (past W after a moved seam): whole
        // columns [full_start, full_end), and at most one partly covered column at either
        // end (distinct: start < full_start ≤ full_end < end when both exist).
        let end = (r.x1.ceil() as usize).min(2 * w);
        let start = (r.x0.floor() as usize).min(end);
        let full_start = (r.x0.ceil() as usize).clamp(start, end);
        let full_end = (r.x1.floor() as usize).clamp(full_start, end);
        let partial = (start..full_start).chain(full_end..end);
        // Whole columns, as at most two runs of frame columns (before and after W).
        let whole_columns = [(full_start, full_end.min(w)), (full_start.max(w), full_end)]
            .into_iter()
            .filter(|(lo, hi)| lo < hi)
            .map(move |(lo, hi)| if lo < w { (lo, hi) } else { (lo - w, hi - w) });
        // Whole rows: coverage 1 exactly.
        let whole_rows = (r.y0.ceil() as usize).min(h)..(r.y1.floor() as usize).min(h);
        for (lo, hi) in whole_columns.clone().filter(|_| !whole_rows.is_empty()) {
            let core = rect_sums(
                probe,
                &angles,
                &d_omega,
                blocks,
                (lo, hi),
                (whole_rows.start, whole_rows.end),
            );
            sums.add(&core);
        }
        for y in ys {
            let wy = coverage(y, r.y0, r.y1) * d_omega[y];
            if wy == 0.0 {
                continue;
            }
            let row = &probe.rgb[y * w..(y + 1) * w];
            let mut acc = [0.0f64; 6];
            let in_core = whole_rows.contains(&y);
            for (px, hi) in whole_columns.clone().filter(|_| !in_core) {
                accumulate(&row[px..hi], px, &angles, &probe.luminance, 1.0, &mut acc);
            }
            for x in partial.clone() {
                let wx = coverage(x, r.x0, r.x1);
                if wx > 0.0 {
                    let px = if x < w { x } else { x - w };
                    accumulate(
                        &row[px..px + 1],
                        px,
                        &angles,
                        &probe.luminance,
                        wx,
                        &mut acc,
                    );
                }
            }
            sums.add_row(acc, angles.sin_theta[y], angles.cos_theta[y], wy);
        }
        // Less what was taken; what is left of a pixel taken whole is rounding, no light.
        let mut taken_energy = 0.0;
        for &Taken { x, y, weight, .. } in in_rows(taken, r.y0, r.y1) {
            let i = y * w + x;
            let ox = coverage(x, r.x0, r.x1) + coverage(x + w, r.x0, r.x1);
            let wy = coverage(y, r.y0, r.y1) * d_omega[y];
            if ox > 0.0 && wy > 0.0 {
                let mut acc = [0.0f64; 6];
                let px = &probe.rgb[i..i + 1];
                accumulate(px, x, &angles, &probe.luminance, -weight * ox, &mut acc);
                sums.add_row(acc, angles.sin_theta[y], angles.cos_theta[y], wy);
                taken_energy -= acc[3] * wy;
            }
        }
        let RegionSums {
            mut rgb,
            weighted_direction: dir,
            energy,
        } = sums;
        if energy.is_nan() || energy <= 1e-9 * taken_energy {
            continue;
        }
        if taken_energy > 0.0 {
            rgb = rgb.map(|c| c.max(0.0));
        }
        let len = dir.length();
        let direction = if len > 1e-9 * energy && len.is_finite() {
            dir / len
        } else {
            sphere::direction_from_uv(
                ((r.x0 + r.x1) * 0.5 / probe.width as f64).rem_euclid(1.0),
                (r.y0 + r.y1) * 0.5 / probe.height as f64,
            )
        };
        // Reported in frame columns: a region that crosses the frame's edge has x1 > W.
        let shift = if r.x0 >= probe.width as f64 {
            probe.width as f64
        } else {
            0.0
        };
        out.push(Light {
            direction,
            rgb,
            spread: crate::light::lobe(len, energy, direction, probe.width, probe.height),
            region: crate::light::Region::new(
                (r.x0 - shift).floor() as u32,
                r.y0.floor() as u32,
                (r.x1 - shift).ceil() as u32,
                r.y1.ceil() as u32,
            ),
        });
    }
    out
}
