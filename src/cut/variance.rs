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
use super::sat::{CoarseTable, Energy, Tabled};
use super::Region;
use crate::probe::{luminance_with, Probe};
use crate::sphere;
use std::collections::BinaryHeap;
use std::f64::consts::PI;

/// Coarse summed-area tables (see [`super::sat`]) of e·x, e·y, e·x², e·y² (e = Y·dΩ, x and
/// y the pixel centre's coordinates about the frame's centre), queried through
/// [`over`](Self::over) with the frame they were built from.
#[derive(Debug, Clone, Default)]
pub struct MomentTable {
    table: CoarseTable<[f64; 4]>,
    d_omega: Vec<f64>,
    weights: [f64; 3],
    width: usize,
    height: usize,
    /// x about the centre, per column (the value `moment_of` computes).
    xc: Vec<f64>,
    row: Vec<[f64; 4]>,
    energies: Vec<f64>,
    rows_in: usize,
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
        self.begin(w, h, probe.luminance);
        let mut energies = std::mem::take(&mut self.energies);
        energies.resize(w, 0.0);
        for (y, pixels) in probe.rgb.chunks_exact(w.max(1)).take(h).enumerate() {
            let dw = self.d_omega[y];
            for (e, &p) in energies.iter_mut().zip(pixels) {
                *e = luminance_with(&self.weights, p) * dw;
            }
            self.push_energies(&energies);
        }
        self.energies = energies;
    }

    /// Starts tables for a `width × height` frame whose rows' energies follow, top to
    /// bottom (e = Y·dΩ with Y = `luminance` · rgb, as [`super::sat::EnergyTable`] has them).
    pub fn begin(&mut self, width: usize, height: usize, luminance: [f64; 3]) {
        self.width = width;
        self.height = height;
        self.weights = luminance;
        self.d_omega = sphere::row_solid_angles(width, height);
        self.table.begin(width, height);
        self.row.resize(width, [0.0; 4]);
        self.xc = (0..width)
            .map(|x| x as f64 + 0.5 - width as f64 * 0.5)
            .collect();
        self.rows_in = 0;
    }

    /// Takes the next row's energies e(x, y). Rows beyond the height are ignored.
    #[inline(always)]
    pub fn push_energies(&mut self, energies: &[f64]) {
        let (w, h, y) = (self.width, self.height, self.rows_in);
        if y >= h || energies.len() != w {
            return;
        }
        let yc = y as f64 + 0.5 - h as f64 * 0.5;
        for ((m, &e), &xc) in self.row.iter_mut().zip(energies).zip(&self.xc) {
            let (ex, ey) = (e * xc, e * yc);
            *m = [ex, ey, ex * xc, ey * yc];
        }
        self.table.push_row(&self.row);
        self.rows_in += 1;
    }

    /// The tables with the frame they were built from, to be queried.
    #[must_use]
    pub fn over<'a>(&'a self, probe: &'a Probe) -> Moments<'a> {
        Moments {
            table: self,
            rgb: &probe.rgb,
        }
    }
}

/// (e·x, e·y, e·x², e·y²) of a pixel, with x and y its centre about the frame's centre.
#[inline]
fn moment_of(
    weights: &[f64; 3],
    d_omega: &[f64],
    w: usize,
    h: usize,
    rgb: [f32; 3],
    x: usize,
    y: usize,
) -> [f64; 4] {
    let e = luminance_with(weights, rgb) * d_omega[y];
    let xc = x as f64 + 0.5 - w as f64 * 0.5;
    let yc = y as f64 + 0.5 - h as f64 * 0.5;
    let (ex, ey) = (e * xc, e * yc);
    [ex, ey, ex * xc, ey * yc]
}

/// A [`MomentTable`] with the frame it was built from.
#[derive(Debug, Clone, Copy)]
pub struct Moments<'a> {
    table: &'a MomentTable,
    rgb: &'a [[f32; 3]],
}

impl Moments<'_> {
    #[inline]
    fn value(&self, x: usize, y: usize) -> [f64; 4] {
        let t = self.table;
        moment_of(
            &t.weights,
            &t.d_omega,
            t.width,
            t.height,
            self.rgb[y * t.width + x],
            x,
            y,
        )
    }

    /// The table entry at grid corner (x, y), 0 ≤ x ≤ W, 0 ≤ y ≤ H.
    #[inline]
    #[must_use]
    pub fn corner(&self, x: usize, y: usize) -> [f64; 4] {
        self.table.table.prefix(x, y, |x, y| self.value(x, y))
    }

    /// Σ e·x, Σ e·y, Σ e·x², Σ e·y² over the region.
    #[inline]
    #[must_use]
    pub fn moments(&self, r: Region) -> [f64; 4] {
        self.table.table.sum(r, |x, y| self.value(x, y))
    }

    /// The table along a line of corners (see [`super::sat::CoarseTable::line`]).
    pub fn line(&self, along: Axis, at: usize, from: usize, to: usize, out: &mut Vec<[f64; 4]>) {
        self.table
            .table
            .line(along, at, from, to, |x, y| self.value(x, y), out);
    }
}

/// The energy and moment tables a variance cut consults.
pub struct VarianceTables<'t> {
    pub energy: Energy<'t>,
    pub moments: Moments<'t>,
}

impl VarianceTables<'_> {
    /// V(r): the region's energy-weighted spatial variance (pixel² units, x × sin θ).
    #[must_use]
    pub fn variance(&self, r: Region) -> f64 {
        let e = self.energy.energy(r);
        variance_of(
            e,
            self.energy.count(r),
            self.moments.moments(r),
            r,
            self.energy.height(),
        )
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
        let h = self.energy.height();
        let spread =
            |e: f64, m: [f64; 4], p: Region| e * variance_of(e, self.energy.count(p), m, p, h);
        let mut best: Option<(f64, Region, Region)> = None;
        let (mut e0, mut e1, mut m0, mut m1) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for axis in [Axis::X, Axis::Y] {
            let Some((lo, hi)) = feasible_boundaries(&self.energy, r, axis) else {
                continue;
            };
            // The table at every boundary s on the region's two edges across the axis
            // (rows y0 and y1 for a split in x, columns x0 and x1 for one in y), and at
            // the region's corners: each part's sums from four of them.
            let (near, far, start, end) = match axis {
                Axis::X => (r.y0, r.y1, r.x0, r.x1),
                Axis::Y => (r.x0, r.x1, r.y0, r.y1),
            };
            let (near, far, lo_, hi_) = (near as usize, far as usize, lo as usize, hi as usize);
            self.energy.line(axis, near, lo_, hi_, &mut e0);
            self.energy.line(axis, far, lo_, hi_, &mut e1);
            self.moments.line(axis, near, lo_, hi_, &mut m0);
            self.moments.line(axis, far, lo_, hi_, &mut m1);
            let corner = |s: u32, across: usize| match axis {
                Axis::X => (s as usize, across),
                Axis::Y => (across, s as usize),
            };
            let e_at = |s: u32, across: usize| {
                let (x, y) = corner(s, across);
                self.energy.prefix(x, y)
            };
            let m_at = |s: u32, across: usize| {
                let (x, y) = corner(s, across);
                self.moments.corner(x, y)
            };
            let (es, ee) = (
                (e_at(start, near), e_at(start, far)),
                (e_at(end, near), e_at(end, far)),
            );
            let (ms, me) = (
                (m_at(start, near), m_at(start, far)),
                (m_at(end, near), m_at(end, far)),
            );
            for s in lo..=hi {
                let k = (s - lo) as usize;
                let (a, b) = halves(r, axis, s);
                // Corners (c00, c10, c01, c11) of each part, c_ij at (x_i, y_j), so that
                // its sum is (c11 − c01) − (c10 − c00), as a region's sum is.
                let (ea, eb, ma, mb) = match axis {
                    Axis::X => (
                        part(es.0, e0[k], es.1, e1[k]),
                        part(e0[k], ee.0, e1[k], ee.1),
                        part(ms.0, m0[k], ms.1, m1[k]),
                        part(m0[k], me.0, m1[k], me.1),
                    ),
                    Axis::Y => (
                        part(es.0, es.1, e0[k], e1[k]),
                        part(e0[k], e1[k], ee.0, ee.1),
                        part(ms.0, ms.1, m0[k], m1[k]),
                        part(m0[k], m1[k], me.0, me.1),
                    ),
                };
                let cost = spread(ea, ma, a).max(spread(eb, mb, b));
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

/// A region's sum from the table at its corners c_ij = S(x_i, y_j): (c11 − c01) − (c10 − c00).
#[inline]
fn part<T: Tabled>(c00: T, c10: T, c01: T, c11: T) -> T {
    (c11.minus(c01)).minus(c10.minus(c00))
}

/// V of a region (see [`VarianceTables::variance`]) from its energy e, its count of pixels
/// with energy and its moments, in a frame `height` rows high.
fn variance_of(e: f64, count: u64, m: [f64; 4], r: Region, height: usize) -> f64 {
    if e <= 0.0 || count < 2 {
        return 0.0;
    }
    let [mx, my, mxx, myy] = m;
    let theta = PI * (r.y0 as f64 + r.y1 as f64) * 0.5 / height as f64;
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
    use crate::cut::sat::EnergyTable;

    #[test]
    fn moments_match_direct_sums() {
        // Across blocks of the coarse tables, with a region edge inside a block.
        let mut p = Probe::constant(40, 24, [0.1; 3]);
        *p.at_mut(3, 2) = [5.0; 3];
        *p.at_mut(30, 19) = [2.0, 1.0, 0.5];
        let (e, m) = (EnergyTable::new(&p), MomentTable::new(&p));
        let (e, m) = (e.over(&p), m.over(&p));
        let r = Region::new(2, 1, 35, 21);
        let d = sphere::row_solid_angles(40, 24);
        let mut direct = [0.0f64; 4];
        for y in 1..21 {
            for x in 2..35 {
                let w = p.y(p.at(x, y)) * d[y];
                let (xc, yc) = (x as f64 + 0.5 - 20.0, y as f64 + 0.5 - 12.0);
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
            energy: e,
            moments: m,
        };
        assert!(t.variance(r) > 0.0);
    }

    #[test]
    fn moments_streamed_with_the_rows_match_moments_of_the_frame() {
        // Rows sanitised and tabled by the sink (a negative sample among them) give the
        // same moment tables, bit for bit, as the sanitised frame tabled afterwards.
        let mut p = Probe::constant(37, 21, [0.2; 3]);
        for (i, px) in p.rgb.iter_mut().enumerate() {
            *px = [(i % 7) as f32 * 0.3, (i % 5) as f32, 0.25];
        }
        *p.at_mut(5, 9) = [-1.0, 2.0, 0.5];
        let mut streamed = p.clone();
        let (mut e, mut m) = (EnergyTable::default(), MomentTable::default());
        let mut sink = crate::cut::sat::SanitizingSink::with_moments(&mut e, Some(&mut m));
        crate::probe::RowSink::begin(&mut sink, 37, 21, streamed.luminance);
        crate::probe::feed_rows(&mut streamed, 0, &mut sink);
        sink.finish(crate::probe::NonFinite::Error).unwrap();
        p.sanitize(crate::probe::NonFinite::Error).unwrap();
        assert_eq!(streamed, p);
        let reference = MomentTable::new(&p);
        let (a, b) = (m.over(&p), reference.over(&p));
        for y in 0..=21 {
            for x in 0..=37 {
                assert_eq!(a.corner(x, y), b.corner(x, y), "({x}, {y})");
            }
        }
    }

    #[test]
    fn two_spots_split_between_them() {
        // Two bright pixels on a black frame: the best cut separates them, leaving two
        // zero-variance parts.
        let mut p = Probe::constant(32, 16, [0.0; 3]);
        *p.at_mut(5, 8) = [1.0; 3];
        *p.at_mut(25, 8) = [1.0; 3];
        let (e, m) = (EnergyTable::new(&p), MomentTable::new(&p));
        let (e, m) = (e.over(&p), m.over(&p));
        let t = VarianceTables {
            energy: e,
            moments: m,
        };
        let regions = variance_cut(&t, 2);
        assert_eq!(regions.len(), 2);
        assert!(regions.iter().all(|r| e.count(*r) == 1));
        assert_eq!(variance_cut(&t, 5).len(), 2);
    }
}
