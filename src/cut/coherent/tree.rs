//! The kept greedy tree of the coherent cut, for both split rules: the tree a per-frame
//! greedy cut builds, kept from frame to frame as the greedy made it, unbalanced.
//!
//! - **Variance rule** (`--split variance`): Viriyothai and Debevec's greedy variance split
//!   (the per-frame [`crate::cut::variance`] cut). The region with the largest spread I (the
//!   energy-weighted squared distance from its centroid) is split next, where the larger of
//!   its parts' spreads is smallest; so no leaf's spread exceeds that of a region it split.
//! - **Median rule** (`--split median`): the greedy form of the paper's median cut. The
//!   region with the most energy is split next, along its longer side, into halves of equal
//!   energy. With N a power of two and every region splittable this is the median cut's
//!   balanced tree itself; for any other N it is the greedy's order.
//!
//! Each frame:
//!
//! 1. every kept split is re-fitted to the frame on its kept axis at a sub-pixel position:
//!    where the parts' spreads are equal (variance; the continuous form of the greedy's
//!    min–max), or where their energies are (median). The position is kept while the parts'
//!    imbalance stays within a dead band (`DEAD_BAND`), and past that moves to the band's
//!    edge, but only when that is within `MAX_MOVE` pixels of where it was: a split
//!    follows content that moves (a sun, a shadow's edge), and holds still where the
//!    content changes in place (a lamp switching on, a shadow arriving), which step 2 then
//!    repairs locally. A kept split keeps its axis;
//! 2. the tree's discrete choices are repaired with hysteresis: while the largest leaf key
//!    (spread, or energy) is more than `REPAIR` × that of a node whose parts are both
//!    leaves, that node's parts are merged and the largest leaf is split (one light born,
//!    one gone, the rest untouched). The variance rule merges the node of the smallest
//!    spread. The median rule merges the node whose merge moves the least energy the least
//!    far (Ward's cost, [`Repair::cheapest_twig`]), not the one of least energy: in a median
//!    cut the darkest regions are the largest, and merging two of them moves light far.
//!    The count is brought to N in the greedy's own order, a split of the largest leaf or a
//!    merge of the node of least key (the greedy's last split) at a time, so that a change
//!    of count (a sun appearing, with lights of its own) is what a fresh cut would do.
//!
//! The first frame is the greedy cut itself, with sub-pixel splits, from the seam `first_turn`
//! of a turn past its content's (the coherent cut tries several and keeps the most
//! accurate). A lamp switching on is a leaf whose key jumps: the repair splits it, in that
//! frame, until the greedy's order holds again within `REPAIR`. The seam turns with the
//! lighting as in [`super`].

use super::frac::{
    choose_axis, frac_energy, frac_spread, halves, pixel_overlap, split_position,
    split_position_by, spread_from, CornerSums, FracRegion, GridMemo, DEAD_BAND,
};
use super::seam::{harmonics, turned_root};
use super::taken::{for_each_in, Taken};
use crate::cut::axis::Axis;
use crate::cut::sat::Energy;
use crate::cut::variance::Moments;

/// The farthest, in pixels, a kept split is re-fitted in one frame. A split whose re-fit
/// would move it farther keeps its position, so that a change in place does not move the
/// splits above it and every region below them.
pub(crate) const MAX_MOVE: f64 = 1.0;

/// A kept split at `kept` re-fitted to `moved`: `moved` if that is within `MAX_MOVE`,
/// else `kept`.
fn refit(kept: f64, moved: f64) -> f64 {
    if (moved - kept).abs() <= MAX_MOVE {
        moved
    } else {
        kept
    }
}

/// The repair's hysteresis: a merge-and-split happens only when the largest leaf spread is
/// more than this × the smallest spread of a node whose parts are both leaves.
pub(crate) const REPAIR: f64 = 1.25;

/// Keys within this relative difference are a tie, broken by the tree's depth-first order.
/// Both rules split a region into parts of equal key (spreads equal, or energies equal), so
/// sibling leaves tie by construction and only rounding (about 1e-13) tells them apart;
/// rounding differs between a frame and the frame × an exposure, or with a little noise,
/// and must decide nothing.
pub(crate) const TIE: f64 = 1e-9;

/// Whether key `a` is greater than key `b` by more than a `TIE`.
fn beats(a: f64, b: f64) -> bool {
    a > b + TIE * b.abs().max(a.abs())
}

/// Bisection steps for a split position (2⁻⁵⁰ of the region: below f64 resolution).
const BISECTION: usize = 50;

/// One node of the kept tree.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Node {
    Leaf,
    /// Split on `axis` at `position` (a row for [`Axis::Y`]; for [`Axis::X`], a column
    /// counted from the seam), into nodes `parts`.
    Split {
        axis: Axis,
        position: f64,
        parts: [usize; 2],
    },
}

/// What the next frame's cut starts from.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GreedyTree {
    nodes: Vec<Node>,
    /// Where the cut's root begins, in columns from the frame's left edge, in [0, W).
    pub seam: f64,
    pub harmonics: Vec<Vec<(f64, f64)>>,
    pub width: usize,
    pub height: usize,
}

impl GreedyTree {
    /// How many leaves (lights) the tree has.
    #[must_use]
    pub fn leaves(&self) -> usize {
        self.nodes.iter().filter(|n| **n == Node::Leaf).count()
    }
}

/// Which rule a greedy tree follows.
#[derive(Clone, Copy)]
pub enum Rule<'a> {
    /// The median rule: regions ranked and halved by energy.
    Median,
    /// The variance rule: regions ranked by spread I and split where the parts' spreads
    /// are equal, from these moment tables.
    Variance(&'a Moments<'a>),
}

struct Fit<'a> {
    t: &'a Energy<'a>,
    rule: Rule<'a>,
    seam: f64,
    /// What the cut does not see of the frame `t` tables, sorted by row.
    taken: &'a [Taken],
}

impl Fit<'_> {
    /// The energy of a fractional region, without what was taken.
    fn energy(&self, r: FracRegion) -> f64 {
        let e = frac_energy(self.t, r);
        if self.taken.is_empty() {
            return e;
        }
        let w = self.t.width();
        let mut sum = 0.0;
        for_each_in(self.taken, r, w, |p| {
            sum += p.energy * pixel_overlap(r, p.x, p.y, w)
        });
        e - sum
    }

    /// The position along `axis` where the first part holds `fraction` of the region's
    /// energy (without what was taken).
    fn split_at(&self, r: FracRegion, axis: Axis, fraction: f64) -> f64 {
        if self.taken.is_empty() {
            split_position(self.t, r, axis, fraction)
        } else {
            split_position_by(|q| self.energy(q), r, axis, fraction)
        }
    }

    /// How many pixels with energy have their centres in `r`, without those emptied.
    fn centres_with_energy(&self, r: FracRegion) -> u64 {
        let w = self.t.width() as f64;
        let inside = |x: f64, y: f64| {
            let x = if x < r.x0 { x + w } else { x };
            (r.x0..r.x1).contains(&x) && (r.y0..r.y1).contains(&y)
        };
        let mut emptied = 0u64;
        for_each_in(self.taken, r, self.t.width(), |p| {
            if p.emptied() && inside(p.x as f64 + 0.5, p.y as f64 + 0.5) {
                emptied += 1;
            }
        });
        centres_with_energy(self.t, r).saturating_sub(emptied)
    }

    /// What the greedy order ranks regions by: spread I (variance rule) or energy (median
    /// rule).
    fn key(&self, r: FracRegion) -> f64 {
        match self.rule {
            Rule::Variance(m) => frac_spread(m, self.t, r),
            Rule::Median => self.energy(r).max(0.0),
        }
    }

    /// Whether a region whose [`key`](Self::key) is `key` can be split: it has spread
    /// (variance rule) or energy (median rule), and the centres of at least two pixels
    /// with energy lie in it (so no light is ever a sliver of a pixel another light holds).
    fn splittable(&self, r: FracRegion, key: f64) -> bool {
        key > 0.0 && self.centres_with_energy(r) >= 2
    }

    /// The median rule's split: the energy halves along the longer side (the previous
    /// frame's axis kept under `super::frac::HYSTERESIS`), the previous position kept
    /// while the first part's share stays within `DEAD_BAND` of ½ and the band's edge
    /// past it, if that is within `MAX_MOVE` pixels (else the previous position).
    fn halve(&self, r: FracRegion, kept: Option<(Axis, f64)>) -> (Axis, f64) {
        let axis = choose_axis(r, self.t.height(), kept.map(|(a, _)| a));
        let to_abs = |v: f64| if axis == Axis::X { v + self.seam } else { v };
        let (start, end) = span(r, axis);
        let total = self.energy(r);
        let k = kept
            .filter(|(a, _)| *a == axis)
            .map(|(_, p)| to_abs(p))
            .filter(|&k| k > start && k < end && total > 0.0);
        let s = match k {
            Some(k) => {
                let f = self.energy(halves(r, axis, k).0) / total;
                if (f - 0.5).abs() <= DEAD_BAND {
                    k
                } else {
                    let edge = 0.5 + DEAD_BAND * (f - 0.5).signum();
                    refit(k, self.split_at(r, axis, edge))
                }
            }
            None => self.split_at(r, axis, 0.5),
        };
        (axis, if axis == Axis::X { s - self.seam } else { s })
    }

    /// The position where the parts' imbalance (I_a − I_b)/(I_a + I_b) is `target` (it
    /// grows with s), by bisection.
    fn solve(splits: &Splits, target: f64) -> f64 {
        let (mut lo, mut hi) = span(splits.r, splits.axis);
        for _ in 0..BISECTION {
            let mid = 0.5 * (lo + hi);
            if splits.imbalance(mid) < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// The split on `axis`: where the parts' spreads are equal, or, given the previous
    /// frame's position, that position while the imbalance stays within the dead band and
    /// the band's edge past it. Returns (position, larger part's spread). A region whose
    /// spread is all in one point is split by energy in halves instead.
    fn split(&self, r: FracRegion, axis: Axis, kept: Option<f64>) -> (f64, f64) {
        let Rule::Variance(m) = self.rule else {
            return (split_position(self.t, r, axis, 0.5), 0.0);
        };
        let splits = Splits::new(m, self.t, r, axis);
        let cost = |s: f64| {
            let (a, b) = splits.parts(s);
            a.max(b)
        };
        if splits.whole() <= 0.0 {
            let s = split_position(self.t, r, axis, 0.5);
            return (s, cost(s));
        }
        let (start, end) = span(r, axis);
        let band = 2.0 * DEAD_BAND;
        let s = match kept.filter(|&k| k > start && k < end) {
            Some(k) => {
                let i = splits.imbalance(k);
                if i.abs() <= band {
                    k
                } else {
                    refit(k, Self::solve(&splits, band.copysign(i)))
                }
            }
            None => Self::solve(&splits, 0.0),
        };
        (s, cost(s))
    }

    /// The axis and position of a split: a kept split's axis, else the better one.
    fn choose(&self, r: FracRegion, kept: Option<(Axis, f64)>) -> (Axis, f64) {
        if let Rule::Median = self.rule {
            return self.halve(r, kept);
        }
        let to_abs = |axis: Axis, v: f64| if axis == Axis::X { v + self.seam } else { v };
        let (axis, s) = match kept {
            Some((axis, p)) => (axis, self.split(r, axis, Some(to_abs(axis, p))).0),
            None => {
                let [x, y] = [Axis::X, Axis::Y].map(|axis| (axis, self.split(r, axis, None)));
                let (axis, (s, _)) = if !beats(x.1 .1, y.1 .1) { x } else { y };
                (axis, s)
            }
        };
        let stored = if axis == Axis::X { s - self.seam } else { s };
        (axis, stored)
    }
}

/// A region's two parts' spreads as its split along one axis moves: the tables are read
/// once at the region's two edges across the axis, then at each position's two corners.
/// The values are those [`frac_spread`] gives each part.
struct Splits<'a> {
    t: &'a Energy<'a>,
    grid: GridMemo<'a>,
    r: FracRegion,
    axis: Axis,
    start: [CornerSums; 2],
    end: [CornerSums; 2],
}

impl<'a> Splits<'a> {
    fn new(m: &'a Moments<'a>, t: &'a Energy<'a>, r: FracRegion, axis: Axis) -> Self {
        let (lo, hi) = span(r, axis);
        let grid = GridMemo::new(m, t);
        let (start, end) = (edge(&grid, r, axis, lo), edge(&grid, r, axis, hi));
        Splits {
            t,
            grid,
            r,
            axis,
            start,
            end,
        }
    }

    /// The spread of the part between the lines across the axis at `pa` < `pb`, with
    /// their corners' sums `a` and `b`.
    fn between(&self, a: [CornerSums; 2], pa: f64, b: [CornerSums; 2], pb: f64) -> f64 {
        let h = self.t.height();
        match self.axis {
            Axis::X => spread_from([a[0], b[0], a[1], b[1]], self.r.y0, self.r.y1, h),
            Axis::Y => spread_from([a[0], a[1], b[0], b[1]], pa, pb, h),
        }
    }

    /// The whole region's spread.
    fn whole(&self) -> f64 {
        let (lo, hi) = span(self.r, self.axis);
        self.between(self.start, lo, self.end, hi)
    }

    /// The parts' spreads (I_a, I_b) with the split at s.
    fn parts(&self, s: f64) -> (f64, f64) {
        let (lo, hi) = span(self.r, self.axis);
        let mid = edge(&self.grid, self.r, self.axis, s);
        (
            self.between(self.start, lo, mid, s),
            self.between(mid, s, self.end, hi),
        )
    }

    /// The parts' imbalance (I_a − I_b)/(I_a + I_b) at position s (0 when neither holds
    /// spread).
    fn imbalance(&self, s: f64) -> f64 {
        let (ia, ib) = self.parts(s);
        if ia + ib > 0.0 {
            (ia - ib) / (ia + ib)
        } else {
            0.0
        }
    }
}

/// The tables at the two corners of the line across `axis` at position p in region r:
/// (p, y0) and (p, y1) for a split in x, (x0, p) and (x1, p) for one in y.
fn edge(grid: &GridMemo, r: FracRegion, axis: Axis, p: f64) -> [CornerSums; 2] {
    match axis {
        Axis::X => [grid.at(p, r.y0), grid.at(p, r.y1)],
        Axis::Y => [grid.at(r.x0, p), grid.at(r.x1, p)],
    }
}

/// How many pixels with energy have their centres in `r` (columns past the frame's right
/// edge, after a turned seam, wrap round).
fn centres_with_energy(t: &Energy, r: FracRegion) -> u64 {
    let w = t.width() as i64;
    // Pixel i's centre i + ½ lies in [lo, hi) for i in [⌈lo − ½⌉, ⌈hi − ½⌉).
    let first = |v: f64| (v - 0.5).ceil().max(0.0) as i64;
    let (x0, x1) = (first(r.x0), first(r.x1).min(2 * w));
    let (y0, y1) = (first(r.y0), first(r.y1).min(t.height() as i64));
    if x0 >= x1 || y0 >= y1 {
        return 0;
    }
    let rows = |a: i64, b: i64| {
        if a >= b {
            0
        } else {
            t.count(crate::light::Region::new(
                a as u32, y0 as u32, b as u32, y1 as u32,
            ))
        }
    };
    rows(x0.min(w), x1.min(w)) + rows(x0.max(w) - w, x1.max(w) - w)
}

fn span(r: FracRegion, axis: Axis) -> (f64, f64) {
    match axis {
        Axis::X => (r.x0, r.x1),
        Axis::Y => (r.y0, r.y1),
    }
}

/// Cuts a frame into `n` fractional regions by the kept greedy tree (see the module's
/// comment; `rule`), following
/// `previous` where hysteresis allows; returns the regions (depth first) and this frame's
/// tree. The cut sees the frame `t` tables without the parts `taken` (a frame's sources,
/// sorted by row); its seam turns with the whole frame, sources included, whose pixels
/// change as a sun crosses them and would hide the turn.
#[must_use]
pub fn greedy_regions(
    t: &Energy,
    rule: Rule,
    n: usize,
    previous: Option<&GreedyTree>,
    first_turn: f64,
    taken: &[Taken],
) -> (Vec<FracRegion>, GreedyTree) {
    let (width, height) = (t.width(), t.height());
    let harmonics = harmonics(t);
    let previous = previous.filter(|p| p.width == width && p.height == height && width > 0);
    let (seam, root) = turned_root(
        t,
        previous.map(|p| (p.seam, p.harmonics.as_slice())),
        &harmonics,
        first_turn,
    );
    debug_assert!(
        taken
            .windows(2)
            .all(|p| (p[0].y, p[0].x) <= (p[1].y, p[1].x)),
        "taken parts by row"
    );
    let fit = Fit {
        t,
        rule,
        seam,
        taken,
    };
    let mut nodes = previous.map_or_else(|| vec![Node::Leaf], |p| p.nodes.clone());
    if nodes.is_empty() {
        nodes.push(Node::Leaf);
    }
    let mut regions = vec![root; nodes.len()];
    // 1. Re-fit every kept split, parents before their parts.
    let mut stack = vec![0usize];
    while let Some(i) = stack.pop() {
        if let Node::Split {
            axis,
            position,
            parts,
        } = nodes[i]
        {
            let (axis, position) = fit.choose(regions[i], Some((axis, position)));
            let s = if axis == Axis::X {
                position + seam
            } else {
                position
            };
            let (a, b) = halves(regions[i], axis, s);
            regions[parts[0]] = a;
            regions[parts[1]] = b;
            nodes[i] = Node::Split {
                axis,
                position,
                parts,
            };
            stack.extend([parts[1], parts[0]]);
        }
    }
    // 2. The count, then the greedy order within REPAIR, a split or a merge at a time.
    let mut tree = Repair {
        fit: &fit,
        nodes,
        regions,
    };
    let spreads =
        |tree: &Repair| -> Vec<f64> { tree.regions.iter().map(|&r| fit.key(r)).collect() };
    let mut spread = spreads(&tree);
    let mut leaves = tree.leaf_count();
    // The node the repair merges: the least spread (variance), the least Ward's cost
    // (median). A change of count undoes the greedy's last split instead (below).
    let twig = |tree: &Repair, spread: &[f64]| match fit.rule {
        Rule::Variance(_) => tree.smallest_twig(spread),
        Rule::Median => tree.cheapest_twig(spread),
    };
    while leaves < n {
        let Some(i) = tree.largest_leaf(&spread) else {
            break;
        };
        tree.split_leaf(i, &mut spread);
        leaves += 1;
    }
    while leaves > n {
        let Some(j) = tree.smallest_twig(&spread) else {
            break;
        };
        tree.merge(j);
        leaves -= 1;
    }
    for _ in 0..n {
        let (Some(i), Some(j)) = (tree.largest_leaf(&spread), twig(&tree, &spread)) else {
            break;
        };
        let parent_of_i = matches!(tree.nodes[j], Node::Split { parts, .. } if parts.contains(&i));
        if parent_of_i || spread[i] <= REPAIR * spread[j] {
            break;
        }
        tree.merge(j);
        tree.split_leaf(i, &mut spread);
    }
    tree.finish(seam, harmonics, width, height)
}

struct Repair<'a> {
    fit: &'a Fit<'a>,
    nodes: Vec<Node>,
    regions: Vec<FracRegion>,
}

impl Repair<'_> {
    fn leaf_count(&self) -> usize {
        self.live().filter(|&i| self.nodes[i] == Node::Leaf).count()
    }

    /// The nodes reachable from the root, depth first.
    fn live(&self) -> impl Iterator<Item = usize> + '_ {
        let mut stack = vec![0usize];
        std::iter::from_fn(move || {
            let i = stack.pop()?;
            if let Node::Split { parts, .. } = self.nodes[i] {
                stack.extend([parts[1], parts[0]]);
            }
            Some(i)
        })
    }

    /// The splittable leaf with the largest spread (the first on ties, depth first);
    /// `spread` holds each node's key.
    fn largest_leaf(&self, spread: &[f64]) -> Option<usize> {
        // A leaf that cannot beat the best so far is not asked whether it can be split.
        self.live()
            .filter(|&i| self.nodes[i] == Node::Leaf)
            .fold(None, |best: Option<usize>, i| match best {
                Some(b) if !beats(spread[i], spread[b]) => Some(b),
                _ if self.fit.splittable(self.regions[i], spread[i]) => Some(i),
                _ => best,
            })
    }

    /// The node whose parts are both leaves with the smallest spread (the first on ties).
    fn smallest_twig(&self, spread: &[f64]) -> Option<usize> {
        self.live()
            .filter(|&i| match self.nodes[i] {
                Node::Split { parts, .. } => parts.iter().all(|&p| self.nodes[p] == Node::Leaf),
                Node::Leaf => false,
            })
            .fold(None, |best: Option<usize>, i| match best {
                Some(b) if !beats(spread[b], spread[i]) => Some(b),
                _ => Some(i),
            })
    }

    /// The node whose parts are both leaves and whose merge costs least (the first on
    /// ties), by Ward's cost: merging parts of energies e_a, e_b whose centres are d_a, d_b
    /// adds e_a·e_b/(e_a + e_b)·|d_a − d_b|² to the spread, which is how far the merged
    /// light's irradiance moves from the two lights'. The parts' centres stand in for
    /// their centroids: the median rule keeps no moment tables, and the parts' energy
    /// medians, tried instead, measured worse (docs/stability.md). `energy` is each node's.
    fn cheapest_twig(&self, energy: &[f64]) -> Option<usize> {
        let (w, h) = (self.fit.t.width() as f64, self.fit.t.height() as f64);
        let centre = |r: FracRegion| {
            let u = (0.5 * (r.x0 + r.x1) / w).rem_euclid(1.0);
            crate::sphere::direction_from_uv(u, 0.5 * (r.y0 + r.y1) / h)
        };
        let cost = |a: usize, b: usize| {
            let (ea, eb) = (energy[a], energy[b]);
            if ea + eb > 0.0 {
                ea * eb / (ea + eb)
                    * (centre(self.regions[a]) - centre(self.regions[b])).length_squared()
            } else {
                0.0
            }
        };
        self.live()
            .filter_map(|i| match self.nodes[i] {
                Node::Split { parts: [a, b], .. }
                    if self.nodes[a] == Node::Leaf && self.nodes[b] == Node::Leaf =>
                {
                    Some((i, cost(a, b)))
                }
                _ => None,
            })
            .fold(None, |best: Option<(usize, f64)>, (i, c)| match best {
                Some(b) if !beats(b.1, c) => Some(b),
                _ => Some((i, c)),
            })
            .map(|(i, _)| i)
    }

    /// Splits leaf i where the greedy would, appending its two parts.
    fn split_leaf(&mut self, i: usize, spread: &mut Vec<f64>) {
        let (axis, position) = self.fit.choose(self.regions[i], None);
        let s = if axis == Axis::X {
            position + self.fit.seam
        } else {
            position
        };
        let (a, b) = halves(self.regions[i], axis, s);
        let parts = [self.nodes.len(), self.nodes.len() + 1];
        self.nodes.extend([Node::Leaf, Node::Leaf]);
        self.regions.extend([a, b]);
        spread.extend([self.fit.key(a), self.fit.key(b)]);
        self.nodes[i] = Node::Split {
            axis,
            position,
            parts,
        };
    }

    /// Makes node j (whose parts are leaves) a leaf.
    fn merge(&mut self, j: usize) {
        self.nodes[j] = Node::Leaf;
    }

    /// The leaves' regions depth first, and the tree compacted to its live nodes.
    fn finish(
        self,
        seam: f64,
        harmonics: Vec<Vec<(f64, f64)>>,
        width: usize,
        height: usize,
    ) -> (Vec<FracRegion>, GreedyTree) {
        let order: Vec<usize> = self.live().collect();
        let mut index = vec![usize::MAX; self.nodes.len()];
        for (k, &i) in order.iter().enumerate() {
            index[i] = k;
        }
        let nodes = order
            .iter()
            .map(|&i| match self.nodes[i] {
                Node::Split {
                    axis,
                    position,
                    parts,
                } => Node::Split {
                    axis,
                    position,
                    parts: parts.map(|p| index[p]),
                },
                Node::Leaf => Node::Leaf,
            })
            .collect();
        let leaves = order
            .iter()
            .filter(|&&i| self.nodes[i] == Node::Leaf)
            .map(|&i| self.regions[i])
            .collect();
        (
            leaves,
            GreedyTree {
                nodes,
                seam,
                harmonics,
                width,
                height,
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cut::sat::EnergyTable;
    use crate::cut::variance::MomentTable;
    use crate::probe::Probe;
    use crate::testing::Lcg;

    /// `for_each_in` visits exactly the taken parts a region can cover, in their order, for
    /// regions that cross the seam, lie past it, and span few or many rows.
    #[test]
    fn for_each_in_visits_the_parts_a_region_can_cover() {
        let (w, h) = (40usize, 20usize);
        let mut rng = Lcg(7);
        for dense in [5usize, 300] {
            let mut taken: Vec<Taken> = (0..dense)
                .map(|_| Taken {
                    x: (rng.next_f32() * w as f32) as usize % w,
                    y: (rng.next_f32() * h as f32) as usize % h,
                    weight: 1.0,
                    energy: 1.0,
                })
                .collect();
            taken.sort_by_key(|p| (p.y, p.x));
            taken.dedup_by_key(|p| (p.y, p.x));
            for _ in 0..500 {
                let x0 = rng.next_f32() as f64 * 2.0 * w as f64;
                let x1 = (x0 + rng.next_f32() as f64 * w as f64).min(2.0 * w as f64);
                let y0 = rng.next_f32() as f64 * h as f64;
                let y1 = (y0 + rng.next_f32() as f64 * h as f64).min(h as f64);
                let r = FracRegion { x0, y0, x1, y1 };
                let want: Vec<(usize, usize)> = taken
                    .iter()
                    .filter(|p| pixel_overlap(r, p.x, p.y, w) > 0.0)
                    .map(|p| (p.y, p.x))
                    .collect();
                let mut got = Vec::new();
                for_each_in(&taken, r, w, |p| got.push((p.y, p.x)));
                let got: Vec<(usize, usize)> = got
                    .into_iter()
                    .filter(|&(y, x)| pixel_overlap(r, x, y, w) > 0.0)
                    .collect();
                assert_eq!(got, want, "{r:?}");
            }
        }
    }

    /// A random sky with a bright pixel and a lamp, and a turned copy of it.
    fn sky(w: usize, h: usize, seed: u64) -> Probe {
        let mut rng = Lcg(seed);
        let mut p = Probe::constant(w, h, [0.0; 3]);
        for y in 0..h {
            for x in 0..w {
                let v = 0.2 + rng.next_f32();
                *p.at_mut(x, y) = [v, 0.8 * v, 0.6 * v];
            }
        }
        *p.at_mut(w / 3, h / 4) = [4000.0; 3];
        for y in h / 2..h / 2 + 3 {
            for x in 2 * w / 3..2 * w / 3 + 4 {
                *p.at_mut(x, y) = [60.0; 3];
            }
        }
        p
    }

    /// Both rules' regions tile the frame (areas sum to W·H, the seam's wrap included),
    /// there are exactly N of them, and a frame cut from its own tree is cut the same way.
    #[test]
    fn regions_tile_the_frame_exactly_n_and_repeat() {
        let p = sky(96, 48, 7);
        let (t, m) = (EnergyTable::new(&p), MomentTable::new(&p));
        let t = t.over(&p);
        let m = m.over(t);
        for rule in [Rule::Median, Rule::Variance(&m)] {
            for n in [1, 5, 16, 33] {
                let (regions, tree) = greedy_regions(&t, rule, n, None, 0.0, &[]);
                assert_eq!(regions.len(), n);
                let area: f64 = regions.iter().map(|r| (r.x1 - r.x0) * (r.y1 - r.y0)).sum();
                assert!((area / (96.0 * 48.0) - 1.0).abs() < 1e-12, "{area}");
                let (again, tree2) = greedy_regions(&t, rule, n, Some(&tree), 0.0, &[]);
                assert_eq!(again, regions);
                assert_eq!(tree2, tree);
            }
        }
    }

    /// The median rule's repair is local: a lamp switching on is given more lights in
    /// that frame, paid for by merges elsewhere, and most regions
    /// stay exactly as they were.
    #[test]
    fn a_lamp_is_split_and_paid_for_by_local_merges() {
        let (w, h) = (96usize, 48usize);
        let mut rng = Lcg(3);
        let mut dark = Probe::constant(w, h, [0.0; 3]);
        for px in dark.rgb_mut() {
            let v = 0.5 + 0.1 * rng.next_f32();
            *px = [v; 3];
        }
        let mut lit = dark.clone();
        for y in 30..34 {
            for x in 20..24 {
                *lit.at_mut(x, y) = [40.0; 3];
            }
        }
        let n = 16;
        let t0 = EnergyTable::new(&dark);
        let (before, tree) = greedy_regions(&t0.over(&dark), Rule::Median, n, None, 0.0, &[]);
        let t1 = EnergyTable::new(&lit);
        let (after, _) = greedy_regions(&t1.over(&lit), Rule::Median, n, Some(&tree), 0.0, &[]);
        assert_eq!(after.len(), n);
        // Past the seam, columns run on beyond W.
        let on_lamp = |r: &FracRegion| {
            let x = |a: f64| r.x0 < a + 4.0 && r.x1 > a;
            (x(20.0) || x(20.0 + w as f64)) && r.y0 < 34.0 && r.y1 > 30.0
        };
        let count = |rs: &[FracRegion]| rs.iter().filter(|r| on_lamp(r)).count();
        assert!(count(&after) > count(&before), "{before:?}\n{after:?}");
        let same = |a: &FracRegion, b: &FracRegion| {
            [a.x0 - b.x0, a.x1 - b.x1, a.y0 - b.y0, a.y1 - b.y1]
                .iter()
                .all(|d| d.abs() < 1e-9)
        };
        let kept = after
            .iter()
            .filter(|r| before.iter().any(|b| same(r, b)))
            .count();
        assert!(kept >= n / 2, "{kept} of {n} kept: {before:?}\n{after:?}");
    }
}
