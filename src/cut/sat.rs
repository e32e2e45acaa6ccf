//! Summed-area tables over a lat-long frame, kept at block resolution.
//!
//! `S(x, y) = Σ_{x' < x, y' < y} v(x', y')` for a quantity v per pixel, so that the sum
//! over the half-open region [x0, x1) × [y0, y1) is
//! `S(x1, y1) − S(x0, y1) − S(x1, y0) + S(x0, y0)`.
//!
//! No table holds S at every pixel. With B = [`BLOCK`], X = ⌊x/B⌋ and Y = ⌊y/B⌋,
//!
//! `S(x, y) = C(X, Y) + δC(X, y) + δR(x, Y) + P(X, Y; x − XB, y − YB)`
//!
//! - C(X, Y) = S(XB, YB), at the block corners;
//! - δC(X, y) = Σ over [0, XB) × [YB, y): the column line, at every row of block column X;
//! - δR(x, Y) = Σ over [XB, x) × [0, YB): the row line, at every column of block row Y;
//! - P, the block's own pixels [XB, x) × [YB, y), taken from the frame (a block's partial
//!   sums are kept in a small direct-mapped cache, so that a cut probing along a region's
//!   edge reads each block once; a whole line of corners reads only the pixels between it
//!   and its blocks' edges, [`CoarseTable::line`]).
//!
//! So the tables take 2/B entries per pixel (one byte per pixel for an f64 quantity at
//! B = 16), filled while the rows stream in, and any prefix is exact to f64 rounding: four
//! sums, each of non-negative terms for a non-negative v, where a full table would have
//! one. A region of energy E in a frame of total T is good to ≈ 4ε·T/E relative. Every
//! value is summed in one fixed order, whatever the cache holds, so results do not depend
//! on the order of queries or the thread count.
//! Whether a region holds any energy at all is decided exactly, by counting pixels, never
//! by comparing a float sum with zero.

use super::axis::Axis;
use super::blocks::PlacementBlocks;
use crate::light::Region;
use crate::probe::{luminance_with, Probe};
use crate::sphere;
use std::cell::RefCell;

pub use super::blocks::BLOCK;

/// Blocks whose partial sums the cache holds at once (a power of two).
const SLOTS: usize = 512;

/// A quantity summed in the tables: f64 energy, or u32 counts (whose sums wrap, exactly, as
/// inclusion–exclusion of a count never goes negative); and the moments `[f64; 4]`, whose
/// region sums take the same four corners (`super::moments`).
pub trait Tabled: Copy + Default {
    #[must_use]
    fn plus(self, other: Self) -> Self;
    #[must_use]
    fn minus(self, other: Self) -> Self;
}

impl Tabled for f64 {
    #[inline]
    fn plus(self, other: Self) -> Self {
        self + other
    }
    #[inline]
    fn minus(self, other: Self) -> Self {
        self - other
    }
}

impl Tabled for [f64; 4] {
    #[inline]
    fn plus(self, o: Self) -> Self {
        [
            self[0] + o[0],
            self[1] + o[1],
            self[2] + o[2],
            self[3] + o[3],
        ]
    }
    #[inline]
    fn minus(self, o: Self) -> Self {
        [
            self[0] - o[0],
            self[1] - o[1],
            self[2] - o[2],
            self[3] - o[3],
        ]
    }
}

impl Tabled for u32 {
    #[inline]
    fn plus(self, other: Self) -> Self {
        self.wrapping_add(other)
    }
    #[inline]
    fn minus(self, other: Self) -> Self {
        self.wrapping_sub(other)
    }
}

/// Σ of a block's values in a row, in four interleaved lanes (independent addition chains)
/// added in a fixed order.
#[inline(always)]
fn block_sum<T: Tabled>(values: &[T]) -> T {
    let mut lanes = [T::default(); 4];
    let mut quads = values.chunks_exact(4);
    for q in &mut quads {
        for (l, &v) in lanes.iter_mut().zip(q) {
            *l = l.plus(v);
        }
    }
    for (l, &v) in lanes.iter_mut().zip(quads.remainder()) {
        *l = l.plus(v);
    }
    (lanes[0].plus(lanes[1])).plus(lanes[2].plus(lanes[3]))
}

/// The partial sums of recently read blocks: slot `id mod slots` (a power of two) holds
/// block `id`'s local table L(a, b) = Σ over its [0, a) × [0, b), for 1 ≤ a, b ≤ B.
#[derive(Debug, Clone, Default)]
struct BlockCache<T> {
    tags: Vec<usize>,
    local: Vec<T>,
}

/// The coarse summed-area table of one quantity (see the module's comment), built a row
/// at a time.
#[derive(Debug, Clone, Default)]
pub struct CoarseTable<T> {
    width: usize,
    height: usize,
    /// Block columns with a line: W/B + 1.
    bw: usize,
    /// C(X, Y), (H/B + 1) rows of `bw`.
    corners: Vec<T>,
    /// δC(X, y), (H + 1) rows of `bw`.
    cols: Vec<T>,
    /// δR(x, Y), (H/B + 1) rows of W + 1.
    rows: Vec<T>,
    /// While building: Σ of each column over the rows so far.
    column: Vec<T>,
    /// While building: δC(X, y) of the next row y, per block column.
    band: Vec<T>,
    /// While building: the row's prefix Σ_{x < XB} at each column line.
    at_lines: Vec<T>,
    pub(crate) rows_in: usize,
    cache: RefCell<BlockCache<T>>,
}

impl<T: Tabled> CoarseTable<T> {
    /// Starts a table for a `width × height` frame, reusing this one's memory.
    pub fn begin(&mut self, width: usize, height: usize) {
        let bw = width / BLOCK + 1;
        let bh = height / BLOCK + 1;
        self.width = width;
        self.height = height;
        self.bw = bw;
        let refill = |v: &mut Vec<T>, n: usize| {
            v.clear();
            v.resize(n, T::default());
        };
        refill(&mut self.corners, bw * bh);
        refill(&mut self.cols, bw * (height + 1));
        refill(&mut self.rows, (width + 1) * bh);
        refill(&mut self.column, width);
        refill(&mut self.band, bw);
        refill(&mut self.at_lines, bw);
        self.rows_in = 0;
        let cache = self.cache.get_mut();
        let slots = SLOTS.min((bw * bh).next_power_of_two());
        cache.tags.clear();
        cache.tags.resize(slots, usize::MAX);
    }

    /// Takes the next row's values v(x, y), x = 0…W−1. Rows beyond the height are ignored.
    #[inline(always)]
    pub fn push_row(&mut self, values: &[T]) {
        let (w, y) = (self.width, self.rows_in);
        if y >= self.height || values.len() != w {
            return;
        }
        let mut run = T::default();
        for (line, block) in self.at_lines.iter_mut().zip(values.chunks(BLOCK)) {
            *line = run;
            run = run.plus(block_sum(block));
        }
        if w % BLOCK == 0 {
            self.at_lines[w / BLOCK] = run;
        }
        for (c, &v) in self.column.iter_mut().zip(values) {
            *c = c.plus(v);
        }
        for (b, &l) in self.band.iter_mut().zip(&self.at_lines) {
            *b = b.plus(l);
        }
        let (bw, y1) = (self.bw, y + 1);
        if y1 % BLOCK == 0 {
            let yb = y1 / BLOCK;
            let (above, here) = self.corners.split_at_mut(yb * bw);
            for ((c, &a), b) in here[..bw]
                .iter_mut()
                .zip(&above[(yb - 1) * bw..])
                .zip(&mut self.band)
            {
                *c = a.plus(*b);
                *b = T::default();
            }
            let line = &mut self.rows[yb * (w + 1)..(yb + 1) * (w + 1)];
            for (x0, block) in (0..w).step_by(BLOCK).zip(self.column.chunks(BLOCK)) {
                let mut acc = T::default();
                for (i, &c) in block.iter().enumerate() {
                    line[x0 + i] = acc;
                    acc = acc.plus(c);
                }
                if x0 + block.len() == w {
                    line[w] = if w % BLOCK == 0 { T::default() } else { acc };
                }
            }
        }
        self.cols[y1 * bw..(y1 + 1) * bw].copy_from_slice(&self.band);
        self.rows_in = y1;
    }

    /// S(x, y) for 0 ≤ x ≤ W, 0 ≤ y ≤ H, with `value(x, y)` the pixel's quantity exactly
    /// as it was pushed.
    #[inline]
    pub fn prefix(&self, x: usize, y: usize, value: impl Fn(usize, usize) -> T) -> T {
        let (bx, by) = (x / BLOCK, y / BLOCK);
        let (a, b) = (x - bx * BLOCK, y - by * BLOCK);
        let s = self.corners[by * self.bw + bx]
            .plus(self.cols[y * self.bw + bx])
            .plus(self.rows[by * (self.width + 1) + x]);
        if a == 0 || b == 0 {
            return s;
        }
        s.plus(self.partial(bx, by, a, b, value))
    }

    /// P: Σ over [XB, XB + a) × [YB, YB + b), from the block's local table L(a, b) (entry
    /// (b − 1)·B + (a − 1)), its cache slot filled from the frame first if it holds another
    /// block.
    fn partial(
        &self,
        bx: usize,
        by: usize,
        a: usize,
        b: usize,
        value: impl Fn(usize, usize) -> T,
    ) -> T {
        let id = by * self.bw + bx;
        let mut cache = self.cache.borrow_mut();
        let cache = &mut *cache;
        let slot = id & (cache.tags.len() - 1);
        let local = &mut cache.local;
        if local.len() < cache.tags.len() * BLOCK * BLOCK {
            local.resize(cache.tags.len() * BLOCK * BLOCK, T::default());
        }
        let block = &mut local[slot * BLOCK * BLOCK..(slot + 1) * BLOCK * BLOCK];
        if cache.tags[slot] != id {
            let (x0, y0) = (bx * BLOCK, by * BLOCK);
            let bwid = BLOCK.min(self.width - x0);
            let bhgt = BLOCK.min(self.height - y0);
            for j in 0..bhgt {
                let mut run = T::default();
                for i in 0..bwid {
                    run = run.plus(value(x0 + i, y0 + j));
                    let above = if j > 0 {
                        block[(j - 1) * BLOCK + i]
                    } else {
                        T::default()
                    };
                    block[j * BLOCK + i] = above.plus(run);
                }
            }
            cache.tags[slot] = id;
        }
        block[(b - 1) * BLOCK + (a - 1)]
    }

    /// S(x, y) along one line of corners: for `Axis::X`, S(x, `at`) for x in `from..=to`;
    /// for `Axis::Y`, S(`at`, y) for y in `from..=to`; into `out`. The same values as
    /// [`prefix`](Self::prefix) one corner at a time, reading only the pixels between the
    /// line and its blocks' edges (and not the cache).
    pub fn line(
        &self,
        along: Axis,
        at: usize,
        from: usize,
        to: usize,
        value: impl Fn(usize, usize) -> T + Copy,
        out: &mut Vec<T>,
    ) {
        out.clear();
        let (w1, bw) = (self.width + 1, self.bw);
        let mut i = from;
        while i <= to {
            // The corners of this run share one block (X, Y) and one of a, b; each is
            // ((C + δC) + δR) + P, summed in the order `prefix` sums it.
            let end = to.min((i / BLOCK) * BLOCK + BLOCK - 1);
            let (fixed, start) = (at % BLOCK, i % BLOCK);
            let (bx, by) = match along {
                Axis::X => (i / BLOCK, at / BLOCK),
                Axis::Y => (at / BLOCK, i / BLOCK),
            };
            let c = self.corners[by * bw + bx];
            let n = end + 1 - i;
            let first = out.len();
            match along {
                Axis::X => {
                    let c = c.plus(self.cols[at * bw + bx]);
                    let rows = &self.rows[by * w1 + i..by * w1 + end + 1];
                    out.extend(rows.iter().map(|&r| c.plus(r)));
                }
                Axis::Y => {
                    let r = self.rows[by * w1 + at];
                    out.extend((i..=end).map(|y| c.plus(self.cols[y * bw + bx]).plus(r)));
                }
            }
            if fixed > 0 {
                // P from the frame's pixels between the line and the block's edge, summed
                // in the order the block cache sums them (each row's run from the block's
                // left edge, rows added top-down), so that the values are `prefix`'s.
                let (x0, y0) = (bx * BLOCK, by * BLOCK);
                let mut p = [T::default(); BLOCK];
                match along {
                    Axis::X => {
                        // p[a − 1] = P(a, b) for b = `fixed`.
                        for j in 0..fixed {
                            let mut run = T::default();
                            for (i, q) in p[..end - x0].iter_mut().enumerate() {
                                run = run.plus(value(x0 + i, y0 + j));
                                *q = q.plus(run);
                            }
                        }
                    }
                    Axis::Y => {
                        // p[b − 1] = P(a, b) for a = `fixed`.
                        let mut down = T::default();
                        for (j, q) in p[..end - y0].iter_mut().enumerate() {
                            let mut run = T::default();
                            for i in 0..fixed {
                                run = run.plus(value(x0 + i, y0 + j));
                            }
                            down = down.plus(run);
                            *q = down;
                        }
                    }
                }
                for (k, s) in out[first..first + n].iter_mut().enumerate() {
                    let moving = start + k;
                    if moving > 0 {
                        *s = s.plus(p[moving - 1]);
                    }
                }
            }
            i = end + 1;
        }
    }

    /// Σ of the quantity over the half-open region.
    #[inline]
    pub fn sum(&self, r: Region, value: impl Fn(usize, usize) -> T + Copy) -> T {
        let (x0, y0, x1, y1) = (r.x0 as usize, r.y0 as usize, r.x1 as usize, r.y1 as usize);
        let s = |x, y| self.prefix(x, y, value);
        (s(x1, y1).minus(s(x0, y1))).minus(s(x1, y0).minus(s(x0, y0)))
    }

    /// The bytes the tables hold (the cache included).
    #[must_use]
    pub fn bytes(&self) -> usize {
        let n = self.corners.capacity()
            + self.cols.capacity()
            + self.rows.capacity()
            + self.column.capacity()
            + self.band.capacity()
            + self.at_lines.capacity()
            + self.cache.borrow().local.capacity();
        n * std::mem::size_of::<T>()
    }
}

/// The tables the cut consults: the energy e = Y·dΩ of every pixel (f64), and the exact
/// count of pixels whose energy is positive, which decides whether a region can be split
/// without leaving a side with no light in it. Most real frames have energy in every pixel
/// ("dense"): their count is the region's area, and no count table is kept.
///
/// Built row by row ([`begin`](Self::begin), then [`push_row`](Self::push_row) for each
/// row) so that a reader can hand each row over while it is still
/// in cache; [`rebuild`](Self::rebuild) does it for a whole probe. Queried through
/// [`over`](Self::over), with the frame it was built from.
#[derive(Debug, Clone, Default)]
pub struct EnergyTable {
    width: usize,
    height: usize,
    energy: CoarseTable<f64>,
    /// Count table, valid only when `dense` is false.
    count: CoarseTable<u32>,
    dense: bool,
    /// Solid angle of a pixel in each row.
    d_omega: Vec<f64>,
    /// Luminance weights of the frame's RGB.
    weights: [f64; 3],
    /// The light placement's block sums.
    placement: PlacementBlocks,
    /// The energies of the row being pushed, and its positive-energy flags.
    pub(crate) scratch: Vec<f64>,
    flags: Vec<u32>,
    pub(crate) rows_in: usize,
}

impl EnergyTable {
    /// Builds the tables for a sanitised probe (no negative or non-finite samples).
    /// Energy per pixel is e = Y·dΩ with dΩ = (2π/W)(π/H)·sin θ.
    #[must_use]
    pub fn new(probe: &Probe) -> Self {
        let mut t = EnergyTable::default();
        t.rebuild(probe);
        t
    }

    /// Rebuilds the tables for another sanitised probe, reusing their memory (a sequence's
    /// frames then cost no fresh allocation, and no page faults, per frame).
    pub fn rebuild(&mut self, probe: &Probe) {
        self.begin(probe.width, probe.height, probe.luminance);
        for row in probe
            .rgb
            .chunks_exact(probe.width.max(1))
            .take(probe.height)
        {
            self.push_row(row);
        }
    }

    /// Starts tables for a `width × height` frame whose rows follow, top to bottom; energy
    /// is Y = `luminance` · rgb times the pixel's solid angle.
    pub fn begin(&mut self, width: usize, height: usize, luminance: [f64; 3]) {
        self.weights = luminance;
        self.width = width;
        self.height = height;
        self.rows_in = 0;
        self.dense = true;
        self.d_omega = sphere::row_solid_angles(width, height);
        self.energy.begin(width, height);
        self.placement.begin(width, height);
        self.scratch.resize(width, 0.0);
    }

    /// Takes the next row (sanitised: no negative or non-finite samples). Rows beyond the
    /// height given to `begin` are ignored.
    ///
    /// Compiled for AVX2 where the CPU has it (`crate::simd::wide`, the same bits).
    pub fn push_row(&mut self, row: &[[f32; 3]]) {
        crate::simd::wide(
            #[inline(always)]
            || self.push_row_body(row),
        );
    }

    #[inline(always)]
    pub(crate) fn push_row_body(&mut self, row: &[[f32; 3]]) {
        let (w, y) = (self.width, self.rows_in);
        if y >= self.height || row.len() != w {
            return;
        }
        let dw = self.d_omega[y];
        for (e, &p) in self.scratch.iter_mut().zip(row) {
            *e = luminance_with(&self.weights, p) * dw;
        }
        self.energy.push_row(&self.scratch);
        self.placement.push_row(row, &self.scratch, dw);
        let dark = self.scratch.iter().fold(false, |d, &v| d | (v == 0.0));
        if dark || !self.dense {
            self.count_row(y);
        }
        self.rows_in += 1;
    }

    /// Adds row y (whose energies are in `scratch`) to the count table, starting the table
    /// at the first row with a dark pixel: every row above it has a count of 1 per pixel.
    fn count_row(&mut self, y: usize) {
        let w = self.width;
        if self.dense {
            self.dense = false;
            self.count.begin(w, self.height);
            self.flags.clear();
            self.flags.resize(w, 1);
            for _ in 0..y {
                self.count.push_row(&self.flags);
            }
        }
        for (f, &e) in self.flags.iter_mut().zip(&self.scratch) {
            *f = u32::from(e > 0.0);
        }
        self.count.push_row(&self.flags);
    }

    /// The tables with the frame they were built from, to be queried.
    #[must_use]
    pub fn over<'a>(&'a self, probe: &'a Probe) -> Energy<'a> {
        Energy {
            table: self,
            rgb: &probe.rgb,
        }
    }

    /// The bytes the tables hold.
    #[must_use]
    pub fn bytes(&self) -> usize {
        self.energy.bytes()
            + if self.dense { 0 } else { self.count.bytes() }
            + self.placement.bytes()
            + (self.d_omega.capacity() + self.scratch.capacity()) * 8
            + self.flags.capacity() * 4
    }
}

/// An [`EnergyTable`] with the frame it was built from: region energies and counts.
#[derive(Debug, Clone, Copy)]
pub struct Energy<'a> {
    table: &'a EnergyTable,
    rgb: &'a [[f32; 3]],
}

impl<'a> Energy<'a> {
    /// The light placement's block sums of the frame.
    #[must_use]
    pub fn placement(&self) -> &'a PlacementBlocks {
        &self.table.placement
    }

    /// e(x, y), exactly as it was tabled.
    #[inline]
    pub(crate) fn e(&self, x: usize, y: usize) -> f64 {
        let t = self.table;
        luminance_with(&t.weights, self.rgb[y * t.width + x]) * t.d_omega[y]
    }

    /// Σ e over the region (radiance-weighted solid angle, luminance units × sr).
    #[inline]
    #[must_use]
    pub fn energy(&self, r: Region) -> f64 {
        self.table.energy.sum(r, |x, y| self.e(x, y))
    }

    /// Number of pixels in the region with positive energy (exact).
    #[inline]
    #[must_use]
    pub fn count(&self, r: Region) -> u64 {
        if self.table.dense {
            return r.pixels();
        }
        u64::from(
            self.table
                .count
                .sum(r, |x, y| u32::from(self.e(x, y) > 0.0)),
        )
    }

    /// Number of pixels in the frame with positive energy.
    #[must_use]
    pub fn count_all(&self) -> u64 {
        self.count(self.full())
    }

    /// S(x, y): Σ e over [0, x) × [0, y), for 0 ≤ x ≤ W, 0 ≤ y ≤ H.
    #[inline]
    #[must_use]
    pub fn prefix(&self, x: usize, y: usize) -> f64 {
        self.table.energy.prefix(x, y, |x, y| self.e(x, y))
    }

    /// S along a line of corners (see [`CoarseTable::line`]).
    pub fn line(&self, along: Axis, at: usize, from: usize, to: usize, out: &mut Vec<f64>) {
        self.table
            .energy
            .line(along, at, from, to, |x, y| self.e(x, y), out);
    }

    /// True when every pixel has energy (no count table is kept).
    #[must_use]
    pub fn is_dense(&self) -> bool {
        self.table.dense
    }

    #[must_use]
    pub fn width(&self) -> usize {
        self.table.width
    }

    #[must_use]
    pub fn height(&self) -> usize {
        self.table.height
    }

    /// The whole frame as a region.
    #[must_use]
    pub fn full(&self) -> Region {
        Region::new(0, 0, self.table.width as u32, self.table.height as u32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cut::moments::MomentTable;
    use crate::cut::sink::SanitizingSink;
    use crate::probe::{luminance, NonFinite, RowSink};

    /// The row sink gives the same bits whichever build of it the CPU runs (AVX2 or the
    /// portable one): sanitised pixels, counts, and every table, on a frame with noise, a
    /// sun, dark, negative and non-finite pixels and a width that is not a multiple of 16.
    #[test]
    fn row_sink_builds_agree_to_the_bit() {
        let (w, h) = (83usize, 41usize);
        let mut lcg = crate::testing::Lcg(5);
        let mut rgb: Vec<[f32; 3]> = (0..w * h)
            .map(|_| {
                let v = lcg.next_f32();
                [v, v * v, 1.0 - v]
            })
            .collect();
        rgb[10 * w + 7] = [4e4, 3e4, 2e4];
        rgb[3] = [0.0; 3];
        rgb[w + 1] = [-0.25, 0.5, -0.0];
        rgb[20 * w + 30] = [f32::NAN, 1.0, 1.0];
        let tabled = |portable: bool| {
            let (mut table, mut moments) = (EnergyTable::default(), MomentTable::default());
            let mut pixels = rgb.clone();
            let mut sink = SanitizingSink::with_moments(&mut table, Some(&mut moments));
            sink.begin(w, h, crate::probe::LUMINANCE);
            for row in pixels.chunks_exact_mut(w) {
                if portable {
                    sink.row_body(row);
                } else {
                    sink.row(row);
                }
            }
            let counts = sink
                .finish(NonFinite::Zero)
                .map(|c| (c.negative, c.nonfinite));
            format!("{pixels:?} {counts:?} {table:?} {moments:?}")
        };
        assert_eq!(tabled(false), tabled(true));
    }

    /// S(x, y) summed pixel by pixel, the reference the coarse tables must reproduce.
    fn brute(v: &impl Fn(usize, usize) -> f64, x: usize, y: usize) -> f64 {
        (0..y)
            .flat_map(|yy| (0..x).map(move |xx| (xx, yy)))
            .map(|(xx, yy)| v(xx, yy))
            .sum()
    }

    #[test]
    fn coarse_prefixes_match_direct_sums_at_every_corner() {
        // Sizes below, at and across the block side, whole and partial blocks.
        for (w, h) in [(1, 1), (7, 5), (16, 16), (37, 19), (33, 48), (50, 35)] {
            let v = |x: usize, y: usize| ((x * 7 + y * 13) % 11) as f64 + 0.25;
            let mut t = CoarseTable::<f64>::default();
            t.begin(w, h);
            for y in 0..h {
                let row: Vec<f64> = (0..w).map(|x| v(x, y)).collect();
                t.push_row(&row);
            }
            for y in 0..=h {
                for x in 0..=w {
                    // Small integers and quarters: every sum is exact in f64.
                    assert_eq!(t.prefix(x, y, v), brute(&v, x, y), "{w}×{h} at ({x}, {y})");
                }
            }
            // Lines of corners give the same values, along both axes.
            let mut line = Vec::new();
            for y in 0..=h {
                for from in [0, w / 3] {
                    t.line(Axis::X, y, from, w, v, &mut line);
                    let want: Vec<f64> = (from..=w).map(|x| t.prefix(x, y, v)).collect();
                    assert_eq!(line, want, "{w}×{h} row {y} from {from}");
                }
            }
            for x in 0..=w {
                t.line(Axis::Y, x, h / 2, h, v, &mut line);
                let want: Vec<f64> = (h / 2..=h).map(|y| t.prefix(x, y, v)).collect();
                assert_eq!(line, want, "{w}×{h} column {x}");
            }
            // Corners read in reverse order (other blocks evicted in between) agree.
            for y in (0..=h).rev() {
                for x in (0..=w).rev() {
                    assert_eq!(t.prefix(x, y, v), brute(&v, x, y));
                }
            }
        }
    }

    #[test]
    fn energy_table_matches_pixel_sums() {
        let (w, h) = (45, 38);
        let mut p = Probe::constant(w, h, [0.0; 3]);
        for (i, px) in p.rgb.iter_mut().enumerate() {
            *px = [(i % 7) as f32 * 0.3 + 0.1, (i % 5) as f32, 0.25];
        }
        let t = EnergyTable::new(&p);
        let t = t.over(&p);
        assert!(t.is_dense());
        let d = sphere::row_solid_angles(w, h);
        let e = |x: usize, y: usize| luminance(p.at(x, y)) * d[y];
        let total = brute(&e, w, h);
        for (x0, y0, x1, y1) in [
            (0, 0, 45, 38),
            (3, 4, 4, 5),
            (10, 0, 30, 38),
            (17, 15, 33, 37),
        ] {
            let r = Region::new(x0, y0, x1, y1);
            let direct: f64 = (y0..y1)
                .flat_map(|y| (x0..x1).map(move |x| (x as usize, y as usize)))
                .map(|(x, y)| e(x, y))
                .sum();
            assert!((t.energy(r) - direct).abs() <= 1e-14 * total, "{r:?}");
            assert_eq!(t.count(r), r.pixels());
        }
    }

    #[test]
    fn count_table_starts_at_the_first_dark_row() {
        // Dense rows first, then dark pixels from row 20 on (the table starts lazily there):
        // every prefix count must equal a brute-force count.
        let mut p = Probe::constant(35, 40, [1.0; 3]);
        for &(x, y) in &[(2, 20), (8, 21), (0, 39), (34, 39), (17, 33)] {
            *p.at_mut(x, y) = [0.0; 3];
        }
        let table = EnergyTable::new(&p);
        let t = table.over(&p);
        assert!(!t.is_dense());
        for y1 in 0..=40u32 {
            for x1 in 0..=35u32 {
                let r = Region::new(0, 0, x1, y1);
                let brute = (0..y1 as usize)
                    .flat_map(|y| (0..x1 as usize).map(move |x| (x, y)))
                    .filter(|&(x, y)| luminance(p.at(x, y)) > 0.0)
                    .count() as u64;
                assert_eq!(t.count(r), brute, "{r:?}");
            }
        }
        // A later frame without dark pixels is dense again with the same workspace.
        let mut table = table;
        let q = Probe::constant(35, 40, [1.0; 3]);
        table.rebuild(&q);
        assert!(table.over(&q).is_dense());
    }

    #[test]
    fn counts_are_exact() {
        let mut p = Probe::constant(8, 4, [0.0; 3]);
        *p.at_mut(1, 1) = [1.0, 1.0, 1.0];
        *p.at_mut(6, 3) = [0.0, 0.0, 1e-30];
        let table = EnergyTable::new(&p);
        let t = table.over(&p);
        assert!(!t.is_dense());
        assert_eq!(t.count(t.full()), 2);
        assert_eq!(t.count(Region::new(0, 0, 4, 4)), 1);
        assert_eq!(t.count(Region::new(2, 0, 6, 4)), 0);
        // Its energy (≈3e-33) is below what any f64 prefix sum near the other pixel's
        // 0.04 can resolve (ε·T/E ≫ 1); the count table still knows it is there.
        assert_eq!(t.count(Region::new(6, 3, 7, 4)), 1);
    }

    #[test]
    fn the_tables_take_about_one_byte_per_pixel() {
        let p = Probe::constant(2048, 1024, [1.0; 3]);
        let t = EnergyTable::new(&p);
        let bytes = t.bytes() as f64 / (2048.0 * 1024.0);
        assert!(bytes < 1.6, "{bytes} bytes per pixel");
    }
}
