//! Debevec's median cut: split every region along its longest side so that the two halves
//! hold the region's energy in the ratio of the lights each is owed.
//!
//! What the paper leaves open, fixed here:
//! - Any count N: a region owed k lights splits at energy fraction ⌊k/2⌋/k, the first part
//!   owed ⌊k/2⌋ and the second k − ⌊k/2⌋ (N = 2^m gives the paper's cut exactly).
//! - A region never splits so that one side has no pixel with energy. A region with a single
//!   such pixel is not split at all; the lights it was owed but cannot take go, one at a
//!   time, to the remaining splittable region with the most energy.
//! - When the energy along the longest side sits in one column (or row), the region splits
//!   along the other side instead.
//! - The split position is the pixel boundary whose left (upper) part is nearest the target
//!   energy, found by binary search over the summed-area table.

pub use super::axis::Axis;
use super::sat::Energy;
use crate::light::Region;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::f64::consts::PI;

/// The regions of an N-light median cut of the frame behind `table`.
/// Returns min(N, pixels with energy) regions, each holding at least one pixel with energy;
/// none for a frame with no energy.
#[must_use]
pub fn median_cut(table: &Energy, n: usize) -> Vec<Region> {
    let root = table.full();
    if n == 0 || table.count(root) == 0 {
        return Vec::new();
    }
    // Never more regions than pixels with energy, whatever N was asked.
    let mut leaves = Vec::with_capacity(n.min(table.count(root) as usize));
    let mut unplaced = 0usize;
    split_owed(table, root, n, &mut leaves, &mut unplaced);
    if unplaced > 0 {
        give_to_brightest(table, &mut leaves, unplaced);
    }
    leaves
}

/// Cuts `region` for `owed` lights, depth first, appending the final regions to `leaves`.
/// Lights that single-pixel regions cannot take are added to `unplaced`.
fn split_owed(
    table: &Energy,
    region: Region,
    owed: usize,
    leaves: &mut Vec<Region>,
    unplaced: &mut usize,
) {
    if owed == 1 || table.count(region) < 2 {
        leaves.push(region);
        *unplaced += owed - 1;
        return;
    }
    let first = owed / 2;
    let (a, b) = split(table, region, first as f64 / owed as f64);
    split_owed(table, a, first, leaves, unplaced);
    split_owed(table, b, owed - first, leaves, unplaced);
}

/// A leaf waiting in a heap: the largest key first, then the earliest leaf (determinism).
pub(crate) struct Candidate {
    pub key: f64,
    pub index: usize,
}

impl PartialEq for Candidate {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Candidate {}
impl PartialOrd for Candidate {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Candidate {
    fn cmp(&self, other: &Self) -> Ordering {
        self.key
            .total_cmp(&other.key)
            .then_with(|| other.index.cmp(&self.index))
    }
}

/// Splits the splittable leaves with the most energy in two, one extra light per split,
/// until `unplaced` lights are placed or every leaf holds a single pixel with energy.
fn give_to_brightest(table: &Energy, leaves: &mut Vec<Region>, mut unplaced: usize) {
    let mut heap: BinaryHeap<Candidate> = leaves
        .iter()
        .enumerate()
        .filter(|(_, r)| table.count(**r) >= 2)
        .map(|(index, r)| Candidate {
            key: table.energy(*r),
            index,
        })
        .collect();
    while unplaced > 0 {
        let Some(Candidate { index, .. }) = heap.pop() else {
            break;
        };
        let (a, b) = split(table, leaves[index], 0.5);
        leaves[index] = a;
        leaves.push(b);
        for i in [index, leaves.len() - 1] {
            if table.count(leaves[i]) >= 2 {
                heap.push(Candidate {
                    key: table.energy(leaves[i]),
                    index: i,
                });
            }
        }
        unplaced -= 1;
    }
}

/// The longer side of a region: its width is measured × sin θ at the region's centre row
/// (the paper's cos of latitude), so that it compares with the height in angle.
#[must_use]
pub fn longest_axis(region: Region, height: usize) -> Axis {
    let theta = PI * (region.y0 as f64 + region.y1 as f64) * 0.5 / height as f64;
    let width = region.width() as f64 * theta.sin();
    if width >= region.height() as f64 {
        Axis::X
    } else {
        Axis::Y
    }
}

/// The part of `region` before boundary `s` (columns x0..s or rows y0..s) and after it.
#[must_use]
pub fn halves(region: Region, axis: Axis, s: u32) -> (Region, Region) {
    match axis {
        Axis::X => (Region { x1: s, ..region }, Region { x0: s, ..region }),
        Axis::Y => (Region { y1: s, ..region }, Region { y0: s, ..region }),
    }
}

/// Extent of a region along an axis, as (start, end) boundaries.
fn extent(region: Region, axis: Axis) -> (u32, u32) {
    match axis {
        Axis::X => (region.x0, region.x1),
        Axis::Y => (region.y0, region.y1),
    }
}

/// Smallest boundary s in [lo, hi] for which `pred(s)` holds, assuming it is monotone;
/// `hi` when it holds nowhere below.
fn first_boundary(mut lo: u32, mut hi: u32, pred: impl Fn(u32) -> bool) -> u32 {
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if pred(mid) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    lo
}

/// The boundaries s along `axis` that leave at least one pixel with energy on each side,
/// as the inclusive range [lo, hi]: lo is just after the first column (row) holding energy,
/// hi is at the last one. None when all such pixels share one column (row).
#[must_use]
pub fn feasible_boundaries(table: &Energy, region: Region, axis: Axis) -> Option<(u32, u32)> {
    let (start, end) = extent(region, axis);
    let total = table.count(region);
    let before = |s: u32| table.count(halves(region, axis, s).0);
    let lo = first_boundary(start + 1, end, |s| before(s) > 0);
    let hi = first_boundary(start + 1, end, |s| before(s) == total) - 1;
    (lo <= hi).then_some((lo, hi))
}

/// Splits a region with at least two pixels with energy so that the first part holds the
/// fraction `fraction` of its energy, as nearly as a pixel boundary allows; both parts keep
/// at least one pixel with energy.
#[must_use]
pub fn split(table: &Energy, region: Region, fraction: f64) -> (Region, Region) {
    let preferred = longest_axis(region, table.height());
    let other = match preferred {
        Axis::X => Axis::Y,
        Axis::Y => Axis::X,
    };
    let (axis, (lo, hi)) = feasible_boundaries(table, region, preferred)
        .map(|b| (preferred, b))
        .or_else(|| feasible_boundaries(table, region, other).map(|b| (other, b)))
        .unwrap_or_else(|| {
            // Unreachable for a region with two pixels with energy: they differ in a
            // column or a row. Fall back to the middle of the preferred side.
            let (start, end) = extent(region, preferred);
            (preferred, ((start + end) / 2, (start + end) / 2))
        });
    let target = fraction * table.energy(region);
    let before = |s: u32| table.energy(halves(region, axis, s).0);
    let s = first_boundary(lo, hi, |s| before(s) >= target);
    let s = if s > lo && (target - before(s - 1)) <= (before(s) - target) {
        s - 1
    } else {
        s
    };
    halves(region, axis, s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::probe::Probe;

    use crate::cut::sat::EnergyTable;

    #[test]
    fn boundaries_keep_energy_on_both_sides() {
        let mut p = Probe::constant(16, 8, [0.0; 3]);
        *p.at_mut(3, 2) = [1.0; 3];
        *p.at_mut(9, 5) = [1.0; 3];
        let table = EnergyTable::new(&p);
        let t = table.over(&p);
        assert_eq!(feasible_boundaries(&t, t.full(), Axis::X), Some((4, 9)));
        assert_eq!(feasible_boundaries(&t, t.full(), Axis::Y), Some((3, 5)));
        let mut q = Probe::constant(16, 8, [0.0; 3]);
        *q.at_mut(3, 2) = [1.0; 3];
        *q.at_mut(3, 6) = [1.0; 3];
        let table = EnergyTable::new(&q);
        let t = table.over(&q);
        assert_eq!(feasible_boundaries(&t, t.full(), Axis::X), None);
        let (a, b) = split(&t, t.full(), 0.5);
        assert_eq!((t.count(a), t.count(b)), (1, 1));
    }

    #[test]
    fn adjacent_pixels_split_between_them() {
        let mut p = Probe::constant(8, 4, [0.0; 3]);
        *p.at_mut(4, 1) = [1.0; 3];
        *p.at_mut(5, 1) = [1.0; 3];
        let table = EnergyTable::new(&p);
        let t = table.over(&p);
        assert_eq!(feasible_boundaries(&t, t.full(), Axis::X), Some((5, 5)));
        let (a, b) = split(&t, t.full(), 0.5);
        assert_eq!((a.x1, b.x0), (5, 5));
    }

    #[test]
    fn split_halves_energy_of_a_constant_row_band() {
        let p = Probe::constant(64, 32, [1.0; 3]);
        let table = EnergyTable::new(&p);
        let t = table.over(&p);
        let (a, b) = split(&t, t.full(), 0.5);
        assert_eq!((a.x1, b.x0), (32, 32));
        let (a, _) = split(&t, t.full(), 0.25);
        assert_eq!(a.x1, 16);
    }
}
