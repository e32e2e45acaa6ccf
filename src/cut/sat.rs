//! Summed-area tables over a lat-long frame.
//!
//! `S(x, y) = Σ_{x' < x, y' < y} e(x', y')`, stored (W+1)×(H+1) with a zero first row and
//! column, so the sum over the half-open region [x0, x1) × [y0, y1) is
//! `S(x1, y1) − S(x0, y1) − S(x1, y0) + S(x0, y0)`: four reads, any region size.
//!
//! Precision: an f64 entry near the frame's total T carries ≈ ε·T absolute error
//! (ε = 2⁻⁵³), so a region of energy E is good to ≈ ε·T/E relative: 1e-10 for a region
//! holding a millionth of the frame. Whether a region holds any energy at all is decided
//! exactly, by counting pixels, never by comparing a float sum with zero.

use super::Region;
use crate::probe::{
    feed_rows, luminance_with, sanitize_pixels, NonFinite, NonFinitePixels, PixelCounts, Probe,
    RowSink,
};
use crate::sphere;

/// A summed-area table of one quantity per pixel, accumulated in f64.
#[derive(Debug, Clone)]
pub struct SummedArea {
    width: usize,
    height: usize,
    table: Vec<f64>,
}

impl SummedArea {
    /// The table of `value(x, y)` over a `width × height` grid.
    pub fn new(width: usize, height: usize, mut value: impl FnMut(usize, usize) -> f64) -> Self {
        let stride = width + 1;
        let mut table = vec![0.0f64; stride * (height + 1)];
        for y in 0..height {
            let mut row = 0.0f64;
            for x in 0..width {
                row += value(x, y);
                table[(y + 1) * stride + x + 1] = table[y * stride + x + 1] + row;
            }
        }
        SummedArea {
            width,
            height,
            table,
        }
    }

    /// Σ of the quantity over the half-open region.
    #[inline]
    #[must_use]
    pub fn sum(&self, r: Region) -> f64 {
        region_sum(&self.table, self.width + 1, r)
    }

    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }
}

/// Inclusion–exclusion over a (W+1)-strided f64 table.
#[inline]
fn region_sum(t: &[f64], s: usize, r: Region) -> f64 {
    let (x0, y0, x1, y1) = (r.x0 as usize, r.y0 as usize, r.x1 as usize, r.y1 as usize);
    (t[y1 * s + x1] - t[y1 * s + x0]) - (t[y0 * s + x1] - t[y0 * s + x0])
}

/// The tables the cut consults: the energy e = Y·dΩ of every pixel (f64), and the exact
/// count of pixels whose energy is positive, which decides whether a region can be split
/// without leaving a side with no light in it. Most real frames have energy in every pixel
/// ("dense"): their count is the region's area, and no count table is kept.
///
/// Built row by row ([`begin`](Self::begin), [`push_row`](Self::push_row),
/// [`finish`](Self::finish)) so that a reader can hand each row over while it is still
/// in cache; [`rebuild`](Self::rebuild) does it for a whole probe.
#[derive(Debug, Clone, Default)]
pub struct EnergyTable {
    width: usize,
    height: usize,
    energy: Vec<f64>,
    /// Count table, valid only when `dense` is false.
    count: Vec<u32>,
    dense: bool,
    /// Solid angle of a pixel in each row.
    d_omega: Vec<f64>,
    /// Luminance weights of the frame's RGB.
    weights: [f64; 3],
    /// Energies, then running row sums, of the rows pushed but not yet in the table.
    scratch: Vec<f64>,
    pending: usize,
    rows_in: usize,
}

/// Rows whose running sums are accumulated side by side (independent addition chains).
const ROWS: usize = 4;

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
        self.finish();
    }

    /// Starts tables for a `width × height` frame whose rows follow, top to bottom; energy
    /// is Y = `luminance` · rgb times the pixel's solid angle.
    pub fn begin(&mut self, width: usize, height: usize, luminance: [f64; 3]) {
        let stride = width + 1;
        self.weights = luminance;
        self.width = width;
        self.height = height;
        self.rows_in = 0;
        self.pending = 0;
        self.dense = true;
        self.d_omega = sphere::row_solid_angles(width, height);
        // Every entry is overwritten except the first row, zeroed here.
        self.energy.resize(stride * (height + 1), 0.0);
        self.energy[..stride].fill(0.0);
        self.scratch.resize(ROWS * width, 0.0);
    }

    /// Takes the next row (sanitised: no negative or non-finite samples). Rows beyond the
    /// height given to `begin` are ignored.
    pub fn push_row(&mut self, row: &[[f32; 3]]) {
        let (w, y) = (self.width, self.rows_in);
        if y >= self.height || row.len() != w {
            return;
        }
        let dw = self.d_omega[y];
        let k = self.pending;
        let e = &mut self.scratch[k * w..(k + 1) * w];
        for (e, &p) in e.iter_mut().zip(row) {
            *e = luminance_with(&self.weights, p) * dw;
        }
        let dark = e.iter().fold(false, |d, &v| d | (v == 0.0));
        if dark || !self.dense {
            self.count_row(y, row);
        }
        self.rows_in += 1;
        self.pending += 1;
        if self.pending == ROWS {
            self.flush();
        }
    }

    /// Completes the tables once every row has been pushed.
    pub fn finish(&mut self) {
        self.flush();
    }

    /// Turns the pending rows' energies into summed-area rows: running sums along each row
    /// (four rows' chains interleaved; within a row in pixel order, so the table is the
    /// same as one built a row at a time), plus the row above.
    fn flush(&mut self) {
        let (w, rows) = (self.width, self.pending);
        if rows == 0 {
            return;
        }
        let stride = w + 1;
        let mut run = [0.0f64; ROWS];
        if rows == ROWS {
            for x in 0..w {
                for k in 0..ROWS {
                    run[k] += self.scratch[k * w + x];
                    self.scratch[k * w + x] = run[k];
                }
            }
        } else {
            for k in 0..rows {
                for x in 0..w {
                    run[k] += self.scratch[k * w + x];
                    self.scratch[k * w + x] = run[k];
                }
            }
        }
        let y0 = self.rows_in - rows;
        for k in 0..rows {
            let y = y0 + k;
            let (above, here) = self.energy.split_at_mut((y + 1) * stride);
            let above = &above[y * stride + 1..];
            let here = &mut here[..stride];
            here[0] = 0.0;
            for ((s, &a), &p) in here[1..]
                .iter_mut()
                .zip(above)
                .zip(&self.scratch[k * w..(k + 1) * w])
            {
                *s = a + p;
            }
        }
        self.pending = 0;
    }

    /// Adds row y to the count table, starting the table at the first row with a dark
    /// pixel: every row above it is dense, so its counts are C(x, y) = x·y exactly.
    fn count_row(&mut self, y: usize, row: &[[f32; 3]]) {
        let w = self.width;
        let stride = w + 1;
        if self.dense {
            self.dense = false;
            self.count.resize(stride * (self.height + 1), 0);
            for yy in 0..=y {
                for x in 0..stride {
                    self.count[yy * stride + x] = (x * yy) as u32;
                }
            }
        }
        let (above, here) = self.count.split_at_mut((y + 1) * stride);
        let above = &above[y * stride..];
        here[0] = 0;
        let mut run = 0u32;
        for x in 0..w {
            run += u32::from(luminance_with(&self.weights, row[x]) > 0.0);
            here[x + 1] = above[x + 1] + run;
        }
    }

    /// Sanitises a probe (see [`Probe::sanitize`]) and builds its tables in one pass, each
    /// row cleaned while it is in cache. Err as `sanitize` does.
    ///
    /// # Errors
    ///
    /// [`NonFinitePixels`] (their count) under [`NonFinite::Error`].
    pub fn rebuild_sanitizing(
        &mut self,
        probe: &mut Probe,
        policy: NonFinite,
    ) -> Result<PixelCounts, NonFinitePixels> {
        let mut sink = SanitizingSink::new(self);
        sink.begin(probe.width, probe.height, probe.luminance);
        feed_rows(probe, 0, &mut sink);
        sink.finish(policy)
    }

    /// Σ e over the region (radiance-weighted solid angle, luminance units × sr).
    #[inline]
    #[must_use]
    pub fn energy(&self, r: Region) -> f64 {
        region_sum(&self.energy, self.width + 1, r)
    }

    /// Number of pixels in the region with positive energy (exact).
    #[inline]
    #[must_use]
    pub fn count(&self, r: Region) -> u64 {
        if self.dense {
            return r.pixels();
        }
        let s = self.width + 1;
        let t = &self.count;
        let (x0, y0, x1, y1) = (r.x0 as usize, r.y0 as usize, r.x1 as usize, r.y1 as usize);
        // Wrapping arithmetic: the inclusion–exclusion result is exact and non-negative.
        t[y1 * s + x1]
            .wrapping_sub(t[y1 * s + x0])
            .wrapping_sub(t[y0 * s + x1])
            .wrapping_add(t[y0 * s + x0]) as u64
    }

    /// S(x, y): Σ e over [0, x) × [0, y), for 0 ≤ x ≤ W, 0 ≤ y ≤ H.
    #[inline]
    #[must_use]
    pub fn prefix(&self, x: usize, y: usize) -> f64 {
        self.energy[y * (self.width + 1) + x]
    }

    /// True when every pixel has energy (no count table is kept).
    #[must_use]
    pub fn is_dense(&self) -> bool {
        self.dense
    }

    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// The whole frame as a region.
    #[must_use]
    pub fn full(&self) -> Region {
        Region::new(0, 0, self.width as u32, self.height as u32)
    }
}

/// Sanitises rows as they arrive and feeds them to an [`EnergyTable`]: the one place
/// where a decoded frame is cleaned and tabled in a single touch of each row.
pub struct SanitizingSink<'t> {
    table: &'t mut EnergyTable,
    counts: PixelCounts,
}

impl RowSink for SanitizingSink<'_> {
    fn begin(&mut self, width: usize, height: usize, luminance: [f64; 3]) {
        self.counts = PixelCounts::default();
        self.table.begin(width, height, luminance);
    }

    /// Cleans the next row in place and adds it to the table.
    fn row(&mut self, row: &mut [[f32; 3]]) {
        let c = sanitize_pixels(row);
        self.counts.negative += c.negative;
        self.counts.nonfinite += c.nonfinite;
        self.table.push_row(row);
    }
}

impl<'t> SanitizingSink<'t> {
    pub fn new(table: &'t mut EnergyTable) -> Self {
        SanitizingSink {
            table,
            counts: PixelCounts::default(),
        }
    }

    /// Completes the table; Err for non-finite pixels under [`NonFinite::Error`].
    ///
    /// # Errors
    ///
    /// [`NonFinitePixels`] (their count) under [`NonFinite::Error`].
    pub fn finish(self, policy: NonFinite) -> Result<PixelCounts, NonFinitePixels> {
        self.table.finish();
        if self.counts.nonfinite > 0 && policy == NonFinite::Error {
            return Err(NonFinitePixels(self.counts.nonfinite));
        }
        Ok(self.counts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::probe::luminance;

    #[test]
    fn region_sums_match_direct_sums() {
        let (w, h) = (37, 19);
        let v = |x: usize, y: usize| ((x * 7 + y * 13) % 11) as f64 + 0.25;
        let sat = SummedArea::new(w, h, v);
        for r in [
            Region::new(0, 0, 37, 19),
            Region::new(3, 4, 4, 5),
            Region::new(10, 0, 30, 19),
            Region::new(5, 5, 5, 9),
        ] {
            let mut direct = 0.0;
            for y in r.y0..r.y1 {
                for x in r.x0..r.x1 {
                    direct += v(x as usize, y as usize);
                }
            }
            assert_eq!(sat.sum(r), direct, "{r:?}");
        }
    }

    #[test]
    fn interleaved_rows_match_one_row_at_a_time() {
        // 4 + 4 + 3 rows: both the interleaved and the remainder path.
        let mut p = Probe::constant(13, 11, [0.0; 3]);
        for (i, px) in p.rgb.iter_mut().enumerate() {
            *px = [(i % 7) as f32 * 0.3 + 0.1, (i % 5) as f32, 0.25];
        }
        let t = EnergyTable::new(&p);
        assert!(t.is_dense());
        let d = sphere::row_solid_angles(13, 11);
        let reference = SummedArea::new(13, 11, |x, y| luminance(p.at(x, y)) * d[y]);
        for y1 in 0..=11 {
            for x1 in 0..=13 {
                let r = Region::new(0, 0, x1, y1);
                assert_eq!(t.energy(r), reference.sum(r), "{r:?}");
                assert_eq!(t.count(r), r.pixels());
            }
        }
    }

    #[test]
    fn count_table_starts_at_the_first_dark_row() {
        // Dense rows first, then dark pixels from row 6 on (the table starts lazily there):
        // every prefix count must equal a brute-force count.
        let mut p = Probe::constant(9, 11, [1.0; 3]);
        for &(x, y) in &[(2, 6), (8, 7), (0, 10), (4, 10)] {
            *p.at_mut(x, y) = [0.0; 3];
        }
        let t = EnergyTable::new(&p);
        assert!(!t.is_dense());
        for y1 in 0..=11u32 {
            for x1 in 0..=9u32 {
                let r = Region::new(0, 0, x1, y1);
                let brute = (0..y1 as usize)
                    .flat_map(|y| (0..x1 as usize).map(move |x| (x, y)))
                    .filter(|&(x, y)| luminance(p.at(x, y)) > 0.0)
                    .count() as u64;
                assert_eq!(t.count(r), brute, "{r:?}");
            }
        }
        // A later frame without dark pixels is dense again with the same workspace.
        let mut t = t;
        t.rebuild(&Probe::constant(9, 11, [1.0; 3]));
        assert!(t.is_dense());
    }

    #[test]
    fn counts_are_exact() {
        let mut p = Probe::constant(8, 4, [0.0; 3]);
        *p.at_mut(1, 1) = [1.0, 1.0, 1.0];
        *p.at_mut(6, 3) = [0.0, 0.0, 1e-30];
        let t = EnergyTable::new(&p);
        assert!(!t.is_dense());
        assert_eq!(t.count(t.full()), 2);
        assert_eq!(t.count(Region::new(0, 0, 4, 4)), 1);
        assert_eq!(t.count(Region::new(2, 0, 6, 4)), 0);
        // Its energy (≈3e-33) is below what any f64 prefix sum near the other pixel's
        // 0.04 can resolve (ε·T/E ≫ 1); the count table still knows it is there.
        assert_eq!(t.count(Region::new(6, 3, 7, 4)), 1);
    }
}
