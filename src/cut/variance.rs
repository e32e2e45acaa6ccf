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

use super::axis::Axis;
use super::median::{feasible_boundaries, halves, Candidate};
pub use super::moments::{MomentTable, Moments};
use super::sat::{Energy, Tabled};
use crate::light::Region;
use std::collections::BinaryHeap;
use std::f64::consts::PI;

/// A region and its spread I.
pub type Part = (Region, f64);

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
    /// boundary on ties: X before Y, left to right): each part with its spread.
    #[must_use]
    pub fn split(&self, r: Region) -> (Part, Part) {
        let h = self.energy.height();
        let spread =
            |e: f64, m: [f64; 4], p: Region| e * variance_of(e, self.energy.count(p), m, p, h);
        let mut best: Option<(f64, Part, Part)> = None;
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
            let (near, far) = (near as usize, far as usize);
            // Along the region's whole span, so that its corners are the lines' ends.
            let (first, last) = (start as usize, end as usize);
            self.moments.line(axis, near, first, last, &mut e0, &mut m0);
            self.moments.line(axis, far, first, last, &mut e1, &mut m1);
            let n = last - first;
            let ((es, ee), (ms, me)) = (
                ((e0[0], e1[0]), (e0[n], e1[n])),
                ((m0[0], m1[0]), (m0[n], m1[n])),
            );
            for s in lo..=hi {
                let k = (s - start) as usize;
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
                let (ia, ib) = (spread(ea, ma, a), spread(eb, mb, b));
                if best.as_ref().map_or(true, |(c, ..)| ia.max(ib) < *c) {
                    best = Some((ia.max(ib), (a, ia), (b, ib)));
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
                let (a, b) = halves(r, axis, s);
                ((a, self.spread(a)), (b, self.spread(b)))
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
    let push = |heap: &mut BinaryHeap<Candidate>, (r, key): (Region, f64), index: usize| {
        if tables.energy.count(r) >= 2 {
            heap.push(Candidate { key, index });
        }
    };
    push(&mut heap, (root, tables.spread(root)), 0);
    while leaves.len() < n {
        let Some(Candidate { index, .. }) = heap.pop() else {
            break;
        };
        let (a, b) = tables.split(leaves[index]);
        leaves[index] = a.0;
        leaves.push(b.0);
        push(&mut heap, a, index);
        push(&mut heap, b, leaves.len() - 1);
    }
    leaves
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cut::sat::EnergyTable;
    use crate::probe::Probe;

    #[test]
    fn two_spots_split_between_them() {
        // Two bright pixels on a black frame: the best cut separates them, leaving two
        // zero-variance parts.
        let mut p = Probe::constant(32, 16, [0.0; 3]);
        *p.at_mut(5, 8) = [1.0; 3];
        *p.at_mut(25, 8) = [1.0; 3];
        let (e, m) = (EnergyTable::new(&p), MomentTable::new(&p));
        let e = e.over(&p);
        let m = m.over(e);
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

#[cfg(test)]
mod precision {
    use super::*;
    use crate::cut::sat::EnergyTable;
    use crate::probe::Probe;
    use crate::testing::Lcg;

    /// Σ with Neumaier's compensation.
    fn sum(values: impl Iterator<Item = f64>) -> f64 {
        let (mut s, mut c) = (0.0f64, 0.0f64);
        for v in values {
            let t = s + v;
            c += if s.abs() >= v.abs() {
                (s - t) + v
            } else {
                (v - t) + s
            };
            s = t;
        }
        s + c
    }

    /// I(r) by two compensated passes about the region's own centroid.
    fn spread_direct(p: &Probe, r: Region) -> f64 {
        let (w, h) = (p.width, p.height);
        let d = crate::sphere::row_solid_angles(w, h);
        let px = || {
            (r.y0 as usize..r.y1 as usize)
                .flat_map(move |y| (r.x0 as usize..r.x1 as usize).map(move |x| (x, y)))
        };
        let e = |x: usize, y: usize| crate::probe::luminance_with(&p.luminance, p.at(x, y)) * d[y];
        let big = sum(px().map(|(x, y)| e(x, y)));
        if big <= 0.0 {
            return 0.0;
        }
        let mx = sum(px().map(|(x, y)| e(x, y) * x as f64)) / big;
        let my = sum(px().map(|(x, y)| e(x, y) * y as f64)) / big;
        let theta = std::f64::consts::PI * (r.y0 as f64 + r.y1 as f64) * 0.5 / h as f64;
        let s2 = theta.sin().powi(2);
        sum(px().map(|(x, y)| {
            let (dx, dy) = (x as f64 - mx, y as f64 - my);
            e(x, y) * (s2 * dx * dx + dy * dy)
        }))
    }

    /// The spreads of 386 small regions (4 to 5000 pixels) of each shipped probe, from
    /// the tables, against two compensated passes over their pixels: RMS relative error
    /// under 1.2e-7 (7.6e-8 and 7.8e-8 measured; the moment tables before the lines had
    /// 1.8e-7 and 1.9e-7), and none worse than 3e-6.
    #[test]
    fn small_regions_spreads_match_compensated_sums() {
        for probe in ["courtyard", "sunrise"] {
            let path = format!(
                "{}/sequences/probes/{probe}.exr",
                env!("CARGO_MANIFEST_DIR")
            );
            // Read with the exr crate itself: the cut does not depend on `io`.
            let image = exr::prelude::read_first_rgba_layer_from_file(
                &path,
                |size, _| Probe::constant(size.width(), size.height(), [0.0; 3]),
                |p: &mut Probe, at, (r, g, b, _): (f32, f32, f32, f32)| {
                    *p.at_mut(at.x(), at.y()) = [r, g, b];
                },
            )
            .expect("a shipped probe");
            let mut p = image.layer_data.channel_data.pixels;
            p.sanitize(crate::probe::NonFinite::Zero).expect("finite");
            let (et, mt) = (EnergyTable::new(&p), MomentTable::new(&p));
            let e = et.over(&p);
            let t = VarianceTables {
                energy: e,
                moments: mt.over(e),
            };
            let mut rng = Lcg(2024);
            let (mut sq, mut n, mut worst) = (0.0f64, 0usize, 0.0f64);
            while n < 386 {
                let rw = 1 + (rng.next_f32() * 100.0) as u32;
                let rh = 1 + (rng.next_f32() * 50.0) as u32;
                if !(4..=5000).contains(&(rw * rh)) {
                    continue;
                }
                let x0 = (rng.next_f32() * (p.width as u32 - rw) as f32) as u32;
                let y0 = (rng.next_f32() * (p.height as u32 - rh) as f32) as u32;
                let r = Region::new(x0, y0, x0 + rw, y0 + rh);
                let want = spread_direct(&p, r);
                if want <= 0.0 {
                    continue;
                }
                let rel = (t.spread(r) - want).abs() / want;
                sq += rel * rel;
                worst = worst.max(rel);
                n += 1;
            }
            let rms = (sq / n as f64).sqrt();
            assert!(
                rms < 1.2e-7 && worst < 3e-6,
                "{probe}: rms {rms:.3e}, worst {worst:.3e}"
            );
        }
    }
}
