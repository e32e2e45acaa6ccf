//! The variance split's moment tables, kept at line resolution on top of the energy table.
//!
//! With e = Y·dΩ and x, y a pixel centre's coordinates about the frame's centre, the
//! variance split needs the prefix moments over [0, x) × [0, y):
//!
//! Mx(x, y) = Σ e·x,  Mxx = Σ e·x²,  My = Σ e·y,  Myy = Σ e·y².
//!
//! Only two kinds of line are stored, every L = [`LINE`] pixels:
//! - along each column line x = jL (and x = W): Mx and Mxx at every row;
//! - along each row line y = iL (and y = H): My and Myy at every column.
//!
//! That is 4/L entries per pixel, 0.5 bytes per pixel of f64 at L = 64. The rest of a
//! corner comes from the energy table S (Σ e over [0, x) × [0, y), [`super::sat`]) by
//! summation by parts along the pixels between the corner and the nearest line. For a
//! column line at p < x, with F(k) = S(p + k, y) − S(p, y), n = x − p:
//!
//! Σ_{p ≤ x' < x} w(x')·(F(x' − p + 1) − F(x' − p)) = w(x − 1)·F(n) − Σ_{0 < k < n} F(k)·Δw(p + k)
//!
//! with Δw(x') = w(x') − w(x' − 1): 1 for w = x, 2x − 1 for w = x². The column energies
//! S(x' + 1, y) − S(x', y) are never formed, so each value carries the energy table's
//! rounding once, times the weight: the same order of error (ε·T·W/2 for Mx in a frame of
//! total energy T) as a table of the moments themselves. docs/performance.md measures it.
//!
//! A whole line of corners ([`Moments::line`]) is read from the energy table along the
//! line and, for the moment the line does not cross, from the frame's pixels between the
//! line and the nearest stored line (at most L/2 rows or columns).

use super::axis::Axis;
use super::sat::{Energy, Tabled};
use crate::light::Region;
use crate::probe::{luminance_with, Probe};
use crate::sphere;

/// The spacing, in pixels, of the stored moment lines.
pub const LINE: usize = 64;

/// The moment lines of a frame (see the module's comment), queried through
/// [`over`](Self::over) with the frame's energy table.
#[derive(Debug, Clone, Default)]
pub struct MomentTable {
    width: usize,
    height: usize,
    /// Column lines: W/L + 1, one more when L does not divide W.
    ncols: usize,
    /// (Mx, Mxx) at column line j, row y: entry y·ncols + j, 0 ≤ y ≤ H.
    cols: Vec<[f64; 2]>,
    /// (My, Myy) at row line i, column x: entry i·(W + 1) + x, 0 ≤ x ≤ W.
    rows: Vec<[f64; 2]>,
    /// x of each column's centre about the frame's centre, and y of each row's.
    xc: Vec<f64>,
    yc: Vec<f64>,
    /// While building: Σ over the rows so far of e·y and of e·y², per column.
    col_y: Vec<f64>,
    col_yy: Vec<f64>,
    /// Scratch for [`rebuild`](Self::rebuild)'s row energies.
    energies: Vec<f64>,
    rows_in: usize,
}

/// The number of lines every L pixels over [0, n], n included.
fn lines(n: usize) -> usize {
    n / LINE + 1 + usize::from(n % LINE != 0)
}

/// The position of line k over [0, n].
#[inline]
fn line_at(k: usize, n: usize) -> usize {
    (k * LINE).min(n)
}

/// The line over [0, n] nearest to v, and its position.
#[inline]
fn nearest(v: usize, n: usize) -> (usize, usize) {
    let k = ((v + LINE / 2) / LINE).min(lines(n) - 1);
    let at = line_at(k, n);
    // Past the last multiple of L, the line at n may be the nearer one.
    if k + 2 == lines(n) && n % LINE != 0 && n - v < v.abs_diff(at) {
        return (k + 1, n);
    }
    (k, at)
}

/// The line over [0, n] at or before v, and its position.
#[inline]
fn before(v: usize, n: usize) -> (usize, usize) {
    let k = if v >= n { lines(n) - 1 } else { v / LINE };
    (k, line_at(k, n))
}

/// Summation by parts of the weights (w, w²), w(k) = `c0` + k, along a run of prefix values
/// s[0], s[1], … (s[k] = S at the run's k-th corner), taken one corner at a time:
/// (Σ w·Δs, Σ w²·Δs) over the run's first n pixels, Δs(k) = s[k + 1] − s[k], without
/// forming Δs. With F(k) = s[k] − s[0] it keeps Σ_{0 < k < n} F(k) and Σ F(k)·(2w(k) − 1).
struct ByParts {
    c0: f64,
    t1: f64,
    t2: f64,
}

impl ByParts {
    fn new(c0: f64) -> Self {
        ByParts {
            c0,
            t1: 0.0,
            t2: 0.0,
        }
    }

    /// Takes corner k's F(k), k = 1, 2, … in turn.
    #[inline]
    fn add(&mut self, k: usize, f: f64) {
        self.t1 += f;
        self.t2 += f * (2.0 * (self.c0 + k as f64) - 1.0);
    }

    /// The sums over the first n > 0 pixels, F(k) taken for 0 < k < n and f = F(n).
    #[inline]
    fn over(&self, n: usize, f: f64) -> [f64; 2] {
        let last = self.c0 + (n - 1) as f64;
        [last * f - self.t1, last * last * f - self.t2]
    }
}

/// [`ByParts`] over a whole run s[0..=n]: (Σ w·Δs, Σ w²·Δs) over its n pixels.
#[inline]
fn by_parts(s: &[f64], c0: f64) -> [f64; 2] {
    let n = s.len() - 1;
    if n == 0 {
        return [0.0; 2];
    }
    let mut sums = ByParts::new(c0);
    for (k, &v) in s.iter().enumerate().take(n).skip(1) {
        sums.add(k, v - s[0]);
    }
    sums.over(n, s[n] - s[0])
}

impl MomentTable {
    /// The moment lines of a sanitised probe.
    #[must_use]
    pub fn new(probe: &Probe) -> Self {
        let mut t = MomentTable::default();
        t.rebuild(probe);
        t
    }

    /// Rebuilds the lines for another sanitised probe, reusing their memory.
    pub fn rebuild(&mut self, probe: &Probe) {
        let (w, h) = (probe.width, probe.height);
        self.begin(w, h);
        let d_omega = sphere::row_solid_angles(w, h);
        let mut energies = std::mem::take(&mut self.energies);
        energies.resize(w, 0.0);
        for (y, pixels) in probe.rgb.chunks_exact(w.max(1)).take(h).enumerate() {
            for (e, &p) in energies.iter_mut().zip(pixels) {
                *e = luminance_with(&probe.luminance, p) * d_omega[y];
            }
            self.push_energies(&energies);
        }
        self.energies = energies;
    }

    /// Starts lines for a `width × height` frame whose rows' energies follow, top to
    /// bottom (e = Y·dΩ, as [`super::sat::EnergyTable`] has them).
    pub fn begin(&mut self, width: usize, height: usize) {
        self.width = width;
        self.height = height;
        self.ncols = lines(width);
        let refill = |v: &mut Vec<[f64; 2]>, n: usize| {
            v.clear();
            v.resize(n, [0.0; 2]);
        };
        refill(&mut self.cols, self.ncols * (height + 1));
        refill(&mut self.rows, lines(height) * (width + 1));
        for c in [&mut self.col_y, &mut self.col_yy] {
            c.clear();
            c.resize(width, 0.0);
        }
        let centre = |n: usize| move |i: usize| i as f64 + 0.5 - n as f64 * 0.5;
        self.xc = (0..width).map(centre(width)).collect();
        self.yc = (0..height).map(centre(height)).collect();
        self.rows_in = 0;
    }

    /// Takes the next row's energies e(x, y). Rows beyond the height are ignored.
    #[inline(always)]
    pub fn push_energies(&mut self, energies: &[f64]) {
        let (w, h, y) = (self.width, self.height, self.rows_in);
        if y >= h || energies.len() != w {
            return;
        }
        let nc = self.ncols;
        let (above, here) = self.cols.split_at_mut((y + 1) * nc);
        let (above, here) = (&above[y * nc..], &mut here[..nc]);
        // This row's Σ_{x' < x} (e·x, e·x²) at each column line, added to the line above;
        // each line's run summed in four lanes.
        let mut run = [0.0f64; 2];
        for (j, (e, xc)) in energies.chunks(LINE).zip(self.xc.chunks(LINE)).enumerate() {
            here[j] = [above[j][0] + run[0], above[j][1] + run[1]];
            let (mut l1, mut l2) = ([0.0f64; 4], [0.0f64; 4]);
            let (mut e4, mut x4) = (e.chunks_exact(4), xc.chunks_exact(4));
            for (e, xc) in (&mut e4).zip(&mut x4) {
                for i in 0..4 {
                    let ex = e[i] * xc[i];
                    l1[i] += ex;
                    l2[i] += ex * xc[i];
                }
            }
            for (i, (&e, &xc)) in e4.remainder().iter().zip(x4.remainder()).enumerate() {
                let ex = e * xc;
                l1[i] += ex;
                l2[i] += ex * xc;
            }
            let sum = |l: [f64; 4]| (l[0] + l[1]) + (l[2] + l[3]);
            run = [run[0] + sum(l1), run[1] + sum(l2)];
        }
        here[nc - 1] = [above[nc - 1][0] + run[0], above[nc - 1][1] + run[1]];
        let yc = self.yc[y];
        for ((cy, cyy), &e) in self.col_y.iter_mut().zip(&mut self.col_yy).zip(energies) {
            let ey = e * yc;
            *cy += ey;
            *cyy += ey * yc;
        }
        let y1 = y + 1;
        if y1 % LINE == 0 || y1 == h {
            let i = y1.div_ceil(LINE);
            let line = &mut self.rows[i * (w + 1)..(i + 1) * (w + 1)];
            let mut acc = [0.0f64; 2];
            for ((l, &cy), &cyy) in line.iter_mut().zip(&self.col_y).zip(&self.col_yy) {
                *l = acc;
                acc = [acc[0] + cy, acc[1] + cyy];
            }
            line[w] = acc;
        }
        self.rows_in = y1;
    }

    /// The lines with the frame's energy table (built from the same frame), to be queried.
    #[must_use]
    pub fn over<'a>(&'a self, energy: Energy<'a>) -> Moments<'a> {
        Moments {
            table: self,
            energy,
        }
    }

    /// The bytes the lines hold.
    #[must_use]
    pub fn bytes(&self) -> usize {
        (self.cols.capacity() + self.rows.capacity()) * 16
            + (self.col_y.capacity() + self.col_yy.capacity()) * 8
            + (self.xc.capacity() + self.yc.capacity() + self.energies.capacity()) * 8
    }
}

/// A [`MomentTable`] with the frame's energy table.
#[derive(Debug, Clone, Copy)]
pub struct Moments<'a> {
    table: &'a MomentTable,
    energy: Energy<'a>,
}

/// The most corners a run between a point and its nearest line holds.
const RUN: usize = LINE / 2 + 1;

impl Moments<'_> {
    /// The two moments along `axis` at corner (x, y): (Mx, Mxx) from the column line
    /// nearest x, or (My, Myy) from the row line nearest y, and by parts along the pixels
    /// between.
    fn along(&self, axis: Axis, x: usize, y: usize) -> [f64; 2] {
        let t = self.table;
        let (v, n) = match axis {
            Axis::X => (x, t.width),
            Axis::Y => (y, t.height),
        };
        let (k, p) = nearest(v, n);
        let at = match axis {
            Axis::X => t.cols[y * t.ncols + k],
            Axis::Y => t.rows[k * (t.width + 1) + x],
        };
        if p == v {
            return at;
        }
        let (lo, hi) = (p.min(v), p.max(v));
        let mut s = [0.0; RUN];
        for (sv, u) in s.iter_mut().zip(lo..=hi) {
            *sv = match axis {
                Axis::X => self.energy.prefix(u, y),
                Axis::Y => self.energy.prefix(x, u),
            };
        }
        let r = by_parts(&s[..=hi - lo], lo as f64 + 0.5 - n as f64 * 0.5);
        if p < v {
            [at[0] + r[0], at[1] + r[1]]
        } else {
            [at[0] - r[0], at[1] - r[1]]
        }
    }

    /// (Mx, My, Mxx, Myy) at grid corner (x, y), 0 ≤ x ≤ W, 0 ≤ y ≤ H.
    #[inline]
    #[must_use]
    pub fn corner(&self, x: usize, y: usize) -> [f64; 4] {
        let ([mx, mxx], [my, myy]) = (self.along(Axis::X, x, y), self.along(Axis::Y, x, y));
        [mx, my, mxx, myy]
    }

    /// Σ e·x, Σ e·y, Σ e·x², Σ e·y² over the region.
    #[inline]
    #[must_use]
    pub fn moments(&self, r: Region) -> [f64; 4] {
        let (x0, y0, x1, y1) = (r.x0 as usize, r.y0 as usize, r.x1 as usize, r.y1 as usize);
        let c = |x, y| self.corner(x, y);
        (c(x1, y1).minus(c(x0, y1))).minus(c(x1, y0).minus(c(x0, y0)))
    }

    /// S and the moments along one line of corners, into `energy` and `out`: for
    /// `Axis::X`, at (x, `at`) for x in `from..=to`; for `Axis::Y`, at (`at`, y) for y in
    /// `from..=to`. `energy` holds what [`Energy::line`] gives, bit for bit. The two
    /// moments along the line come by parts from S along it, from the stored line before
    /// each corner; the other two from the line stored nearest `at`, and the frame's
    /// pixels between.
    pub fn line(
        &self,
        along: Axis,
        at: usize,
        from: usize,
        to: usize,
        energy: &mut Vec<f64>,
        out: &mut Vec<[f64; 4]>,
    ) {
        out.clear();
        energy.clear();
        let t = self.table;
        let (w, h) = (t.width, t.height);
        let (n_along, n_across) = match along {
            Axis::X => (w, h),
            Axis::Y => (h, w),
        };
        let centre = |v: usize, n: usize| v as f64 + 0.5 - n as f64 * 0.5;
        // The across moments: the stored line nearest `at`, and the band of pixels between.
        let (k_across, q) = nearest(at, n_across);
        let (band_lo, band_hi) = (q.min(at), q.max(at));
        let sign = if q <= at { 1.0 } else { -1.0 };
        let band_w = match along {
            Axis::X => &t.yc[band_lo..band_hi],
            Axis::Y => &t.xc[band_lo..band_hi],
        };
        let (mut s, mut seg) = (Vec::new(), [[0.0f64; 2]; LINE]);
        let mut v = from;
        while v <= to {
            // One run from a stored line along the axis, at p, to the corner before the
            // next: S along it, from p.
            let (k, p) = before(v, n_along);
            let end = if k + 1 < lines(n_along) {
                to.min(line_at(k + 1, n_along) - 1)
            } else {
                to
            };
            self.energy.line(along, at, p, end, &mut s);
            energy.extend_from_slice(&s[v - p..]);
            let stored_along = match along {
                Axis::X => t.cols[at * t.ncols + k],
                Axis::Y => t.rows[k * (w + 1) + at],
            };
            let c0 = centre(p, n_along);
            // The across band: at p by parts along the stored line p, then each pixel
            // column (or row) u of the run's Σ over the band, seg[u − p].
            let mut band = [0.0; 2];
            if band_hi > band_lo {
                let mut b = [0.0; RUN];
                for (val, u) in b.iter_mut().zip(band_lo..=band_hi) {
                    *val = match along {
                        Axis::X => self.energy.prefix(p, u),
                        Axis::Y => self.energy.prefix(u, p),
                    };
                }
                band = by_parts(&b[..=band_hi - band_lo], centre(band_lo, n_across));
                self.band_sums(along, p, end, band_lo, band_w, &mut seg);
            }
            let mut sums = ByParts::new(c0);
            for u in p..=end {
                let n = u - p;
                if u >= v {
                    // Along: the stored line at p plus, by parts, the run's pixels [p, u).
                    let a = if n == 0 {
                        stored_along
                    } else {
                        let r = sums.over(n, s[n] - s[0]);
                        [stored_along[0] + r[0], stored_along[1] + r[1]]
                    };
                    let stored = match along {
                        Axis::X => t.rows[k_across * (w + 1) + u],
                        Axis::Y => t.cols[u * t.ncols + k_across],
                    };
                    let c = [stored[0] + sign * band[0], stored[1] + sign * band[1]];
                    out.push(match along {
                        Axis::X => [a[0], c[0], a[1], c[1]],
                        Axis::Y => [c[0], a[0], c[1], a[1]],
                    });
                }
                if u == end {
                    break;
                }
                if n > 0 {
                    sums.add(n, s[n] - s[0]);
                }
                band = [band[0] + seg[n][0], band[1] + seg[n][1]];
            }
            v = end + 1;
        }
    }

    /// For each pixel column u in [p, end) (a line along x; for one along y, each pixel
    /// row), Σ over the band [lo, lo + weights.len()) across the line of (e·c, e·c²), c
    /// the band's coordinate (`weights`), summed across the band in ascending order.
    fn band_sums(
        &self,
        along: Axis,
        p: usize,
        end: usize,
        lo: usize,
        weights: &[f64],
        seg: &mut [[f64; 2]; LINE],
    ) {
        let seg = &mut seg[..end - p];
        seg.fill([0.0; 2]);
        match along {
            // Row by row of the band, each along the run's pixels.
            Axis::X => {
                for (b, &c) in (lo..).zip(weights) {
                    for (u, sg) in (p..end).zip(seg.iter_mut()) {
                        let ec = self.energy.e(u, b) * c;
                        sg[0] += ec;
                        sg[1] += ec * c;
                    }
                }
            }
            // Row by row of the run, each along the band's pixels.
            Axis::Y => {
                for (u, sg) in (p..end).zip(seg.iter_mut()) {
                    for (b, &c) in (lo..).zip(weights) {
                        let ec = self.energy.e(b, u) * c;
                        sg[0] += ec;
                        sg[1] += ec * c;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cut::sat::EnergyTable;
    use crate::cut::sink::SanitizingSink;
    use crate::probe::{feed_rows, NonFinite, RowSink};
    use crate::testing::Lcg;

    /// A noisy sky with a bright pixel and a black patch, W and H not multiples of L.
    fn sky(w: usize, h: usize, seed: u64) -> Probe {
        let mut rng = Lcg(seed);
        let mut p = Probe::constant(w, h, [0.0; 3]);
        for px in p.rgb.iter_mut() {
            let v = 0.05 + 2.0 * rng.next_f32();
            *px = [v, 0.6 * v + 0.1, 0.3 * v];
        }
        *p.at_mut(w / 3, h / 5) = [900.0, 800.0, 700.0];
        for y in h / 2..h / 2 + 9 {
            for x in w / 2..w / 2 + 11 {
                *p.at_mut(x, y) = [0.0; 3];
            }
        }
        p
    }

    /// Mx, My, Mxx, Myy over [0, x) × [0, y) at every corner, summed pixel by pixel, and
    /// each one's scale Σ |e·x^k| over the frame.
    fn direct(p: &Probe) -> (Vec<[f64; 4]>, [f64; 4]) {
        let (w, h) = (p.width, p.height);
        let d = sphere::row_solid_angles(w, h);
        let mut s = vec![[0.0f64; 4]; (w + 1) * (h + 1)];
        let mut scale = [0.0f64; 4];
        for y in 0..h {
            let mut row = [0.0f64; 4];
            for x in 0..w {
                let e = luminance_with(&p.luminance, p.at(x, y)) * d[y];
                let (xc, yc) = (
                    x as f64 + 0.5 - w as f64 / 2.0,
                    y as f64 + 0.5 - h as f64 / 2.0,
                );
                let m = [e * xc, e * yc, e * xc * xc, e * yc * yc];
                for k in 0..4 {
                    row[k] += m[k];
                    scale[k] += m[k].abs();
                    s[(y + 1) * (w + 1) + x + 1][k] = s[y * (w + 1) + x + 1][k] + row[k];
                }
            }
        }
        (s, scale)
    }

    fn close(got: [f64; 4], want: [f64; 4], scale: [f64; 4], what: &str) {
        for k in 0..4 {
            assert!(
                (got[k] - want[k]).abs() <= 1e-13 * scale[k],
                "{what} moment {k}: {} against {}",
                got[k],
                want[k]
            );
        }
    }

    #[test]
    fn lines_are_spaced_and_found_as_documented() {
        for n in [0usize, 1, 63, 64, 65, 150, 192] {
            let count = lines(n);
            assert_eq!(line_at(count - 1, n), n, "{n}");
            for v in 0..=n {
                let (k, at) = nearest(v, n);
                assert_eq!(at, line_at(k, n));
                assert!(v.abs_diff(at) <= LINE / 2, "{n} {v} {at}");
                let best = (0..count).map(|j| v.abs_diff(line_at(j, n))).min();
                assert_eq!(Some(v.abs_diff(at)), best, "{n} {v}");
                let (k, at) = before(v, n);
                assert_eq!(at, line_at(k, n));
                assert!(
                    at <= v && (k + 1 == count || v < line_at(k + 1, n)),
                    "{n} {v}"
                );
            }
        }
    }

    #[test]
    fn summation_by_parts_is_the_weighted_sum_of_the_steps() {
        // Integer values: both sides are exact.
        let s = [3.0, 7.0, 7.0, 12.0, 20.0, 21.0];
        for c0 in [-2.5, 0.5, 10.5] {
            let mut want = [0.0; 2];
            for k in 0..s.len() - 1 {
                let (wk, step) = (c0 + k as f64, s[k + 1] - s[k]);
                want[0] += wk * step;
                want[1] += wk * wk * step;
            }
            assert_eq!(by_parts(&s, c0), want, "{c0}");
        }
        assert_eq!(by_parts(&[5.0], 1.5), [0.0; 2]);
    }

    #[test]
    fn corners_and_lines_match_direct_sums_everywhere() {
        for (w, h) in [(150usize, 141usize), (64, 40), (200, 70)] {
            let p = sky(w, h, 11);
            let (want, scale) = direct(&p);
            let (e, m) = (EnergyTable::new(&p), MomentTable::new(&p));
            let e = e.over(&p);
            let m = m.over(e);
            for y in 0..=h {
                for x in 0..=w {
                    close(
                        m.corner(x, y),
                        want[y * (w + 1) + x],
                        scale,
                        &format!("({x}, {y})"),
                    );
                }
            }
            let (mut out, mut energy, mut reference) = (Vec::new(), Vec::new(), Vec::new());
            let bits = |v: &[f64]| v.iter().map(|e| e.to_bits()).collect::<Vec<_>>();
            let mut check = |along: Axis, at: usize, from: usize, to: usize| {
                m.line(along, at, from, to, &mut energy, &mut out);
                e.line(along, at, from, to, &mut reference);
                assert_eq!(bits(&energy), bits(&reference));
                assert_eq!(out.len(), to + 1 - from);
                for (v, &got) in (from..=to).zip(&out) {
                    let (x, y) = if along == Axis::X { (v, at) } else { (at, v) };
                    let what = format!("{along:?} line {at}: {v}");
                    close(got, want[y * (w + 1) + x], scale, &what);
                }
            };
            for at in (0..=h).step_by(7).chain([h]) {
                for (from, to) in [(0, w), (1, w - 1), (63, 65), (w / 2, w / 2), (70, w)] {
                    if from <= to && to <= w {
                        check(Axis::X, at, from, to);
                    }
                }
            }
            for at in (0..=w).step_by(5).chain([w]) {
                for (from, to) in [(0, h), (1, h - 1), (30, 39), (h, h)] {
                    if to <= h {
                        check(Axis::Y, at, from, to);
                    }
                }
            }
            let r = Region::new(3, 2, w as u32 - 5, h as u32 - 1);
            let c = |x: u32, y: u32| want[y as usize * (w + 1) + x as usize];
            let region: [f64; 4] = std::array::from_fn(|k| {
                (c(r.x1, r.y1)[k] - c(r.x0, r.y1)[k]) - (c(r.x1, r.y0)[k] - c(r.x0, r.y0)[k])
            });
            close(m.moments(r), region, scale, "region");
        }
    }

    #[test]
    fn lines_streamed_with_the_rows_match_lines_of_the_frame() {
        // Rows sanitised and tabled by the sink (a negative sample among them) give the
        // same lines, bit for bit, as the sanitised frame tabled afterwards.
        let mut p = sky(131, 70, 4);
        *p.at_mut(5, 9) = [-1.0, 2.0, 0.5];
        let mut streamed = p.clone();
        let (mut e, mut m) = (EnergyTable::default(), MomentTable::default());
        let mut sink = SanitizingSink::with_moments(&mut e, Some(&mut m));
        RowSink::begin(&mut sink, 131, 70, streamed.luminance);
        feed_rows(&mut streamed, 0, &mut sink);
        sink.finish(NonFinite::Error).unwrap();
        p.sanitize(NonFinite::Error).unwrap();
        assert_eq!(streamed, p);
        let reference = MomentTable::new(&p);
        let bits = |v: &[[f64; 2]]| {
            v.iter()
                .flat_map(|m| m.map(f64::to_bits))
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&m.cols), bits(&reference.cols));
        assert_eq!(bits(&m.rows), bits(&reference.rows));
    }

    #[test]
    fn the_lines_take_half_a_byte_per_pixel() {
        // 0.5 for the lines, and a few rows' worth of scratch.
        let p = Probe::constant(1024, 512, [1.0; 3]);
        let bytes = MomentTable::new(&p).bytes() as f64 / (1024.0 * 512.0);
        assert!((0.5..0.65).contains(&bytes), "{bytes}");
    }
}
