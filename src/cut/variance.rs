//! Variance minimisation (Viriyothai & Debevec 2009): cut each region where the larger of
//! its two parts' energy-weighted spatial variances (spreads I, below) is smallest, trying
//! every boundary on both axes, with summed-area tables of the energy's first and second
//! moments so that each candidate costs O(1).
//!
//! Definitions (pixel units, x measured × sin θ at the region's centre row so that a step
//! in x compares with a step in y in angle, as in [`super::median::longest_axis`]):
//! - a region's variance  V(r) = s² · Var_e(x) + Var_e(y),  s = sin θ_centre(r),
//!   with Var_e the energy-weighted variance of the pixel centres' coordinates;
//! - its spread  I(r) = E(r) · V(r), the energy-weighted squared distance of its pixels
//!   from their centroid: the error of standing for the region with one point.
//!
//! The spread I, not the normalised variance V, is what is minimised: a part holding only a
//! sun has V ≈ 0 whatever else it holds. The region with the largest spread is split
//! first, not every region once per level. docs/accuracy.md gives the measurements.
//!
//! For any N: the region with the largest spread is split next, until there are N regions
//! (or every region is a single pixel with energy). A split never leaves a side with no
//! pixel with energy ([`super::median::feasible_boundaries`]).
//!
//! Precision: the moments are taken about the frame's centre and accumulated in f64. A
//! region's variance is a difference of moments, so for a region holding a tiny share of a
//! frame with a bright sun it can lose its digits; it is then clamped at zero, which can
//! make that region's split position poor but never makes a value NaN or a count wrong.

use super::median::{feasible_boundaries, halves, Axis, Candidate};
use super::sat::EnergyTable;
use super::Region;
use crate::probe::Probe;
use crate::sphere;
use std::collections::BinaryHeap;
use std::f64::consts::PI;

/// Summed-area tables of e·x, e·y, e·x², e·y² (e = Y·dΩ, x and y the pixel centre's
/// coordinates about the frame's centre), interleaved per entry.
#[derive(Debug, Clone, Default)]
pub struct MomentTable {
    width: usize,
    height: usize,
    table: Vec<[f64; 4]>,
}

impl MomentTable {
    /// The moment tables of a sanitised probe.
    #[must_use]
    pub fn new(probe: &Probe) -> Self {
        let mut t = MomentTable::default();
        t.rebuild(probe);
        t
    }

    /// Rebuilds the tables for another sanitised probe, reusing their memory.
    pub fn rebuild(&mut self, probe: &Probe) {
        let (w, h) = (probe.width, probe.height);
        let stride = w + 1;
        self.width = w;
        self.height = h;
        self.table.resize(stride * (h + 1), [0.0; 4]);
        self.table[..stride].fill([0.0; 4]);
        let d_omega = sphere::row_solid_angles(w, h);
        let (cx, cy) = (w as f64 * 0.5, h as f64 * 0.5);
        for y in 0..h {
            let yc = y as f64 + 0.5 - cy;
            let mut run = [0.0f64; 4];
            let (above, here) = self.table.split_at_mut((y + 1) * stride);
            let above = &above[y * stride..];
            here[0] = [0.0; 4];
            for x in 0..w {
                let e = probe.y(probe.rgb[y * w + x]) * d_omega[y];
                let xc = x as f64 + 0.5 - cx;
                let ex = e * xc;
                let ey = e * yc;
                run[0] += ex;
                run[1] += ey;
                run[2] += ex * xc;
                run[3] += ey * yc;
                let a = above[x + 1];
                here[x + 1] = [a[0] + run[0], a[1] + run[1], a[2] + run[2], a[3] + run[3]];
            }
        }
    }

    /// The table entry at grid corner (x, y), 0 ≤ x ≤ W, 0 ≤ y ≤ H.
    #[inline]
    #[must_use]
    pub fn corner(&self, x: usize, y: usize) -> [f64; 4] {
        self.table[y * (self.width + 1) + x]
    }

    /// Σ e·x, Σ e·y, Σ e·x², Σ e·y² over the region.
    #[inline]
    #[must_use]
    pub fn moments(&self, r: Region) -> [f64; 4] {
        let s = self.width + 1;
        let (x0, y0, x1, y1) = (r.x0 as usize, r.y0 as usize, r.x1 as usize, r.y1 as usize);
        let t = &self.table;
        let (a, b, c, d) = (
            t[y1 * s + x1],
            t[y1 * s + x0],
            t[y0 * s + x1],
            t[y0 * s + x0],
        );
        std::array::from_fn(|k| (a[k] - b[k]) - (c[k] - d[k]))
    }
}

/// The energy and moment tables a variance cut consults.
pub struct VarianceTables<'t> {
    pub energy: &'t EnergyTable,
    pub moments: &'t MomentTable,
}

impl VarianceTables<'_> {
    /// V(r): the region's energy-weighted spatial variance (pixel² units, x × sin θ).
    #[must_use]
    pub fn variance(&self, r: Region) -> f64 {
        let e = self.energy.energy(r);
        if e <= 0.0 || self.energy.count(r) < 2 {
            return 0.0;
        }
        let [mx, my, mxx, myy] = self.moments.moments(r);
        let theta = PI * (r.y0 as f64 + r.y1 as f64) * 0.5 / self.energy.height() as f64;
        let s = theta.sin();
        let var_x = (mxx / e - (mx / e) * (mx / e)).max(0.0);
        let var_y = (myy / e - (my / e) * (my / e)).max(0.0);
        let v = s * s * var_x + var_y;
        if v.is_finite() {
            v
        } else {
            0.0
        }
    }

    /// I(r) = E(r)·V(r): the energy-weighted squared spread of the region.
    #[must_use]
    pub fn spread(&self, r: Region) -> f64 {
        self.energy.energy(r) * self.variance(r)
    }

    /// The split of a region with at least two pixels with energy that minimises the larger
    /// of its parts' spreads I, over every feasible boundary of both axes (the first such
    /// boundary on ties: X before Y, left to right).
    #[must_use]
    pub fn split(&self, r: Region) -> (Region, Region) {
        let mut best: Option<(f64, Region, Region)> = None;
        for axis in [Axis::X, Axis::Y] {
            let Some((lo, hi)) = feasible_boundaries(self.energy, r, axis) else {
                continue;
            };
            for s in lo..=hi {
                let (a, b) = halves(r, axis, s);
                let cost = self.spread(a).max(self.spread(b));
                if best.as_ref().map_or(true, |(c, _, _)| cost < *c) {
                    best = Some((cost, a, b));
                }
            }
        }
        match best {
            Some((_, a, b)) => (a, b),
            // Unreachable for a region with two pixels with energy (they differ in a
            // column or a row); split at the middle of the longer side.
            None => {
                let (axis, s) = if r.width() >= r.height() {
                    (Axis::X, (r.x0 + r.x1) / 2)
                } else {
                    (Axis::Y, (r.y0 + r.y1) / 2)
                };
                halves(r, axis, s)
            }
        }
    }
}

/// The regions of an N-light variance cut: min(N, pixels with energy) regions, each with at
/// least one pixel with energy; none for a frame with no energy.
#[must_use]
pub fn variance_cut(tables: &VarianceTables, n: usize) -> Vec<Region> {
    let root = tables.energy.full();
    if n == 0 || tables.energy.count(root) == 0 {
        return Vec::new();
    }
    let mut leaves = vec![root];
    let mut heap = BinaryHeap::new();
    let push = |heap: &mut BinaryHeap<Candidate>, r: Region, index: usize| {
        if tables.energy.count(r) >= 2 {
            heap.push(Candidate {
                key: tables.spread(r),
                index,
            });
        }
    };
    push(&mut heap, root, 0);
    while leaves.len() < n {
        let Some(Candidate { index, .. }) = heap.pop() else {
            break;
        };
        let (a, b) = tables.split(leaves[index]);
        leaves[index] = a;
        leaves.push(b);
        push(&mut heap, a, index);
        push(&mut heap, b, leaves.len() - 1);
    }
    leaves
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments_match_direct_sums() {
        let mut p = Probe::constant(16, 8, [0.1; 3]);
        *p.at_mut(3, 2) = [5.0; 3];
        *p.at_mut(12, 6) = [2.0, 1.0, 0.5];
        let (e, m) = (EnergyTable::new(&p), MomentTable::new(&p));
        let r = Region::new(2, 1, 14, 7);
        let d = sphere::row_solid_angles(16, 8);
        let mut direct = [0.0f64; 4];
        for y in 1..7 {
            for x in 2..14 {
                let w = p.y(p.at(x, y)) * d[y];
                let (xc, yc) = (x as f64 + 0.5 - 8.0, y as f64 + 0.5 - 4.0);
                direct[0] += w * xc;
                direct[1] += w * yc;
                direct[2] += w * xc * xc;
                direct[3] += w * yc * yc;
            }
        }
        let got = m.moments(r);
        for k in 0..4 {
            assert!(
                (got[k] - direct[k]).abs() < 1e-12,
                "{k}: {got:?} {direct:?}"
            );
        }
        let t = VarianceTables {
            energy: &e,
            moments: &m,
        };
        assert!(t.variance(r) > 0.0);
    }

    #[test]
    fn two_spots_split_between_them() {
        // Two bright pixels on a black frame: the best cut separates them, leaving two
        // zero-variance parts.
        let mut p = Probe::constant(32, 16, [0.0; 3]);
        *p.at_mut(5, 8) = [1.0; 3];
        *p.at_mut(25, 8) = [1.0; 3];
        let (e, m) = (EnergyTable::new(&p), MomentTable::new(&p));
        let t = VarianceTables {
            energy: &e,
            moments: &m,
        };
        let regions = variance_cut(&t, 2);
        assert_eq!(regions.len(), 2);
        assert!(regions.iter().all(|r| e.count(*r) == 1));
        assert_eq!(variance_cut(&t, 5).len(), 2);
    }
}
