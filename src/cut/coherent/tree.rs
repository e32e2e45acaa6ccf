//! The tree walk: every frame cut with the previous frame's tree, axes and positions kept
//! with hysteresis.

use super::*;

/// How much longer the other side must be before a node changes axis.
pub const HYSTERESIS: f64 = 1.2;

/// How far (as a fraction of the region's energy) a kept split may drift from its target
/// before it moves: wide enough to calm noise and passing shadows, narrow enough that
/// splits do not lag moving content (the measurements are in docs/stability.md).
pub const DEAD_BAND: f64 = 0.005;

/// Cuts a frame into `n` fractional regions, following `previous` (the last frame's tree)
/// where hysteresis allows; returns the regions and this frame's tree.
///
/// A region at most one pixel wide and one pixel high is not split (splitting it would
/// only share one pixel between lights at one direction); the lights it cannot take go
/// on, in depth-first order, to the next part of the cut. Splits may fall inside a pixel:
/// requiring whole pixels on both sides makes leaves near a small sun switch on and off
/// as the sun moves (docs/stability.md).
#[must_use]
pub fn coherent_regions(
    t: &Energy,
    moments: Option<&Moments>,
    n: usize,
    previous: Option<&CutTree>,
) -> (Vec<FracRegion>, CutTree) {
    let width = t.width();
    let harmonics = harmonics(t);
    let previous_seam = previous
        .filter(|p| p.width == width)
        .map(|p| (p.seam, p.harmonics.as_slice()));
    let (seam, root) = turned_root(t, previous_seam, &harmonics, false);
    let mut cut = Coherent {
        table: t,
        moments,
        previous: previous.filter(|p| p.lights == n),
        tree: CutTree {
            lights: n,
            axes: Default::default(),
            positions: Default::default(),
            seam,
            harmonics,
            width,
            sources: 0,
            greedy: None,
        },
        leaves: Vec::with_capacity(n.min(t.width() * t.height())),
    };
    if n > 0 {
        let unplaced = cut.split_owed(root, n, (0, 0));
        // Lights no part could take (a frame with fewer than N pixels' worth of room)
        // stay unplaced: fewer lights, never a light without room.
        let _ = unplaced;
    }
    (cut.leaves, cut.tree)
}

pub(super) struct Coherent<'a> {
    table: &'a Energy<'a>,
    /// With moment tables, splits balance the parts' spread per light (see
    /// [`Coherent::balanced`]) instead of their energy.
    moments: Option<&'a Moments<'a>>,
    previous: Option<&'a CutTree>,
    tree: CutTree,
    leaves: Vec<FracRegion>,
}

impl Coherent<'_> {
    /// The split position where the parts' spreads per light owed are equal,
    /// I_a / k_a = I_b / k_b: I_a grows and I_b shrinks as s moves, so the position is
    /// unique and moves continuously with the lighting. The previous position is kept while
    /// the normalised imbalance (I_a/k_a − I_b/k_b) / (I_a/k_a + I_b/k_b) stays within
    /// 2·[`DEAD_BAND`].
    fn balanced(
        &self,
        m: &Moments,
        r: FracRegion,
        axis: Axis,
        ka: usize,
        kb: usize,
        kept: Option<f64>,
    ) -> f64 {
        let (start, end) = match axis {
            Axis::X => (r.x0, r.x1),
            Axis::Y => (r.y0, r.y1),
        };
        let imbalance = |s: f64| {
            let (a, b) = halves(r, axis, s);
            let (ia, ib) = (
                frac_spread(m, self.table, a) / ka as f64,
                frac_spread(m, self.table, b) / kb as f64,
            );
            if ia + ib > 0.0 {
                (ia - ib) / (ia + ib)
            } else {
                0.0
            }
        };
        if let Some(k) = kept.filter(|&k| k > start && k < end) {
            if imbalance(k).abs() <= 2.0 * DEAD_BAND {
                return k;
            }
        }
        // All spread in one point (no spread anywhere): split by energy instead.
        if imbalance(0.5 * (start + end)) == 0.0 && frac_spread(m, self.table, r) == 0.0 {
            return split_position(self.table, r, axis, ka as f64 / (ka + kb) as f64);
        }
        let (mut lo, mut hi) = (start, end);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if imbalance(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// The split position for a part holding `target` of the region's energy. The previous
    /// frame's position is kept while the fraction it gives stays within [`DEAD_BAND`] of
    /// the target; past that, the position moves only as far as the band's edge. So a
    /// split stays put under noise and small changes, and moves continuously, never
    /// jumping, when the lighting moves.
    fn position(&self, r: FracRegion, axis: Axis, target: f64, kept: Option<f64>) -> f64 {
        let (start, end) = match axis {
            Axis::X => (r.x0, r.x1),
            Axis::Y => (r.y0, r.y1),
        };
        let total = frac_energy(self.table, r);
        match kept {
            Some(k) if k > start && k < end && total > 0.0 => {
                let f = frac_energy(self.table, halves(r, axis, k).0) / total;
                if (f - target).abs() <= DEAD_BAND {
                    k
                } else {
                    let edge = target + DEAD_BAND * (f - target).signum();
                    split_position(self.table, r, axis, edge.clamp(0.0, 1.0))
                }
            }
            _ => split_position(self.table, r, axis, target),
        }
    }

    /// Cuts `r` for `owed` lights; returns how many it could not place.
    fn split_owed(&mut self, r: FracRegion, owed: usize, path: (u32, u128)) -> usize {
        if owed == 0 {
            return 0;
        }
        let tiny = r.x1 - r.x0 <= 1.0 && r.y1 - r.y0 <= 1.0;
        if owed == 1 || tiny || path.0 >= 127 {
            self.leaves.push(r);
            return owed - 1;
        }
        let axis = choose_axis(
            r,
            self.table.height(),
            self.previous.and_then(|p| p.axes.get(&path).copied()),
        );
        self.tree.axes.insert(path, axis);
        let first = owed / 2;
        let target = first as f64 / owed as f64;
        let seam = self.tree.seam;
        let to_abs = |v: f64| if axis == Axis::X { v + seam } else { v };
        let kept = self
            .previous
            .filter(|p| p.axes.get(&path) == Some(&axis))
            .and_then(|p| p.positions.get(&path).copied())
            .map(to_abs);
        let s = match self.moments {
            Some(m) => self.balanced(m, r, axis, first, owed - first, kept),
            None => self.position(r, axis, target, kept),
        };
        self.tree
            .positions
            .insert(path, if axis == Axis::X { s - seam } else { s });
        let (a, b) = halves(r, axis, s);
        let depth = path.0 + 1;
        let left = self.split_owed(a, first, (depth, path.1));
        self.split_owed(b, owed - first + left, (depth, path.1 | (1u128 << path.0)))
    }
}
