//! Fractional summed-area geometry: energy and spread of regions with sub-pixel bounds,
//! exact for a piecewise-constant image, and the split position that gives a part a
//! target energy.

use crate::cut::axis::Axis;
use crate::cut::sat::Energy;
use crate::cut::variance::Moments;
use std::f64::consts::PI;
/// A region with fractional pixel bounds [x0, x1) × [y0, y1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FracRegion {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

/// How much longer the other side must be before a node changes axis.
pub(crate) const HYSTERESIS: f64 = 1.2;

/// How far (as a fraction of the region's energy) a kept split may drift from its target
/// before it moves: wide enough to calm noise and passing shadows, narrow enough that
/// splits do not lag moving content (the measurements are in docs/stability.md).
pub(crate) const DEAD_BAND: f64 = 0.005;

/// The grid cell of a W×H table's corners holding fractional (x, y), clamped to the table,
/// and the position within it: (ix, iy, tx, ty) with (x, y) = (ix + tx, iy + ty).
pub(super) fn cell(w: usize, h: usize, x: f64, y: f64) -> (usize, usize, f64, f64) {
    let x = x.clamp(0.0, w as f64);
    let y = y.clamp(0.0, h as f64);
    let ix = (x.floor() as usize).min(w.saturating_sub(1));
    let iy = (y.floor() as usize).min(h.saturating_sub(1));
    (ix, iy, x - ix as f64, y - iy as f64)
}

/// Bilinear interpolation between a cell's corner values a (top left), b (top right),
/// c (bottom left), d (bottom right).
pub(super) fn bilinear(a: f64, b: f64, c: f64, d: f64, tx: f64, ty: f64) -> f64 {
    let top = a * (1.0 - tx) + b * tx;
    let bottom = c * (1.0 - tx) + d * tx;
    top * (1.0 - ty) + bottom * ty
}

/// S(x, y) at fractional (x, y): the bilinear interpolation of the table, exact for a
/// piecewise-constant energy image. x may run on past W into the frame's second turn
/// round the sphere (a cut whose seam is not at x = 0): S(x + W, y) = S(x, y) + S(W, y).
pub(super) fn sat_at(t: &Energy, x: f64, y: f64) -> f64 {
    let (w, h) = (t.width(), t.height());
    if x > w as f64 && w > 0 {
        return sat_at(t, x - w as f64, y) + sat_at(t, w as f64, y);
    }
    let (ix, iy, tx, ty) = cell(w, h, x, y);
    let s = |xx: usize, yy: usize| t.prefix(xx, yy);
    bilinear(
        s(ix, iy),
        s(ix + 1, iy),
        s(ix, iy + 1),
        s(ix + 1, iy + 1),
        tx,
        ty,
    )
}

/// The tables at one fractional corner (x, y): S(x, y), bilinear like [`sat_at`], and
/// the moment table M(x, y) = (Σe·x, Σe·y, Σe·x², Σe·y²) over [0, x) × [0, y), bilinear
/// too; past x = W the second turn's pixels are counted at x + W, so a region across the
/// seam has continuous coordinates. A region's sums come from those at its four corners,
/// so corners that several regions share (a split's fixed edges, tried at many positions)
/// are read once.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CornerSums {
    e: f64,
    m: [f64; 4],
}

impl CornerSums {
    pub(crate) fn at(m: &Moments, t: &Energy, x: f64, y: f64) -> Self {
        Self::from_grid(t.width(), t.height(), x, y, &|ix, iy| {
            (t.prefix(ix, iy), m.corner(ix, iy))
        })
    }

    /// The sums at fractional (x, y) of a W×H frame from those at whole-pixel corners,
    /// `grid(ix, iy)` = (S, M) there.
    pub(crate) fn from_grid(
        w: usize,
        h: usize,
        x: f64,
        y: f64,
        grid: &impl Fn(usize, usize) -> (f64, [f64; 4]),
    ) -> Self {
        if x > w as f64 && w > 0 {
            let wf = w as f64;
            let b = Self::from_grid(w, h, x - wf, y, grid);
            let full = Self::from_grid(w, h, wf, y, grid);
            let eb = b.e;
            return CornerSums {
                e: b.e + full.e,
                m: [
                    full.m[0] + b.m[0] + wf * eb,
                    full.m[1] + b.m[1],
                    full.m[2] + b.m[2] + 2.0 * wf * b.m[0] + wf * wf * eb,
                    full.m[3] + b.m[3],
                ],
            };
        }
        let (ix, iy, tx, ty) = cell(w, h, x, y);
        let (a, b, c, d) = (
            grid(ix, iy),
            grid(ix + 1, iy),
            grid(ix, iy + 1),
            grid(ix + 1, iy + 1),
        );
        CornerSums {
            e: bilinear(a.0, b.0, c.0, d.0, tx, ty),
            m: std::array::from_fn(|k| bilinear(a.1[k], b.1[k], c.1[k], d.1[k], tx, ty)),
        }
    }
}

/// The tables at whole-pixel corners, remembered: a split's bisection reads the same few
/// grid cells at every step once it is within a pixel, so each is read from the tables
/// once. The values are the tables' own, so sums are those [`CornerSums::at`] gives.
pub(crate) struct GridMemo<'a> {
    m: &'a Moments<'a>,
    t: &'a Energy<'a>,
    /// (ix, iy, S, M) of the corners read last, and the slot to be replaced next.
    slots: std::cell::RefCell<([GridEntry; MEMO_SLOTS], usize)>,
}

/// (ix, iy, S, M) at a whole-pixel corner.
type GridEntry = (usize, usize, f64, [f64; 4]);

/// Whole-pixel corners a [`GridMemo`] holds: a split's two moving corners touch eight,
/// and a region across the seam eight more.
const MEMO_SLOTS: usize = 16;

impl<'a> GridMemo<'a> {
    pub(crate) fn new(m: &'a Moments<'a>, t: &'a Energy<'a>) -> Self {
        GridMemo {
            m,
            t,
            slots: std::cell::RefCell::new((
                [(usize::MAX, usize::MAX, 0.0, [0.0; 4]); MEMO_SLOTS],
                0,
            )),
        }
    }

    /// (S, M) at whole-pixel corner (ix, iy).
    fn grid(&self, ix: usize, iy: usize) -> (f64, [f64; 4]) {
        let mut memo = self.slots.borrow_mut();
        let (slots, next) = &mut *memo;
        if let Some(e) = slots.iter().find(|e| e.0 == ix && e.1 == iy) {
            return (e.2, e.3);
        }
        let value = (self.t.prefix(ix, iy), self.m.corner(ix, iy));
        slots[*next] = (ix, iy, value.0, value.1);
        *next = (*next + 1) % MEMO_SLOTS;
        value
    }

    /// [`CornerSums::at`] (x, y).
    pub(crate) fn at(&self, x: f64, y: f64) -> CornerSums {
        CornerSums::from_grid(self.t.width(), self.t.height(), x, y, &|ix, iy| {
            self.grid(ix, iy)
        })
    }
}

/// The spread Σ e·|p − p̄|² of a fractional region (pixel units, x × sin θ at its centre,
/// as [`crate::cut::variance`]), 0 when it holds no energy.
pub(crate) fn frac_spread(m: &Moments, t: &Energy, r: FracRegion) -> f64 {
    let at = |x: f64, y: f64| CornerSums::at(m, t, x, y);
    spread_from(
        [
            at(r.x0, r.y0),
            at(r.x1, r.y0),
            at(r.x0, r.y1),
            at(r.x1, r.y1),
        ],
        r.y0,
        r.y1,
        t.height(),
    )
}

/// The spread of the region [x0, x1) × [`y0`, `y1`) from the sums at its corners
/// (x0, y0), (x1, y0), (x0, y1), (x1, y1), in a frame `height` rows high.
pub(crate) fn spread_from(c: [CornerSums; 4], y0: f64, y1: f64, height: usize) -> f64 {
    let [c00, c10, c01, c11] = c;
    let e = (c11.e - c01.e) - (c10.e - c00.e);
    if e.is_nan() || e <= 0.0 {
        return 0.0;
    }
    let [mx, my, mxx, myy]: [f64; 4] =
        std::array::from_fn(|k| (c11.m[k] - c01.m[k]) - (c10.m[k] - c00.m[k]));
    let theta = PI * (y0 + y1) * 0.5 / height as f64;
    let s = theta.sin();
    let vx = (mxx / e - (mx / e).powi(2)).max(0.0);
    let vy = (myy / e - (my / e).powi(2)).max(0.0);
    let v = e * (s * s * vx + vy);
    if v.is_finite() {
        v
    } else {
        0.0
    }
}

/// Energy of a fractional region.
#[must_use]
pub fn frac_energy(t: &Energy, r: FracRegion) -> f64 {
    (sat_at(t, r.x1, r.y1) - sat_at(t, r.x0, r.y1))
        - (sat_at(t, r.x1, r.y0) - sat_at(t, r.x0, r.y0))
}

/// Coverage of pixel i by [lo, hi): the length of [i, i + 1) ∩ [lo, hi).
pub(super) fn coverage(i: usize, lo: f64, hi: f64) -> f64 {
    ((i as f64 + 1.0).min(hi) - (i as f64).max(lo)).max(0.0)
}

/// How much of pixel (x, y) of a W-wide frame the fractional region `r` covers (its
/// columns past W wrap round to 0), in [0, 1].
pub(crate) fn pixel_overlap(r: FracRegion, x: usize, y: usize, width: usize) -> f64 {
    (coverage(x, r.x0, r.x1) + coverage(x + width, r.x0, r.x1)) * coverage(y, r.y0, r.y1)
}

pub(crate) fn halves(r: FracRegion, axis: Axis, s: f64) -> (FracRegion, FracRegion) {
    match axis {
        Axis::X => (FracRegion { x1: s, ..r }, FracRegion { x0: s, ..r }),
        Axis::Y => (FracRegion { y1: s, ..r }, FracRegion { y0: s, ..r }),
    }
}

/// The axis for a node: the longer side (width × sin θ at the centre row against height),
/// but the previous frame's axis while the other side is less than `HYSTERESIS` × longer.
pub(crate) fn choose_axis(r: FracRegion, height: usize, previous: Option<Axis>) -> Axis {
    let theta = PI * (r.y0 + r.y1) * 0.5 / height as f64;
    let wx = (r.x1 - r.x0) * theta.sin();
    let wy = r.y1 - r.y0;
    match previous {
        Some(Axis::X) if wy <= HYSTERESIS * wx => Axis::X,
        Some(Axis::Y) if wx <= HYSTERESIS * wy => Axis::Y,
        _ if wx >= wy => Axis::X,
        _ => Axis::Y,
    }
}

/// The position s along `axis` where the first part holds `fraction` of the region's
/// energy: binary search over whole-pixel boundaries, then the exact linear solution
/// within the pixel (energy is linear in s there).
pub(crate) fn split_position(t: &Energy, r: FracRegion, axis: Axis, fraction: f64) -> f64 {
    split_position_by(|q| frac_energy(t, q), r, axis, fraction)
}

/// [`split_position`] for the energy of a piecewise-constant image given as the energy of
/// a fractional region (linear in s within a pixel, as a table's is).
pub(crate) fn split_position_by(
    energy: impl Fn(FracRegion) -> f64,
    r: FracRegion,
    axis: Axis,
    fraction: f64,
) -> f64 {
    let total = energy(r);
    let target = fraction * total;
    let (start, end) = match axis {
        Axis::X => (r.x0, r.x1),
        Axis::Y => (r.y0, r.y1),
    };
    let before = |s: f64| energy(halves(r, axis, s).0);
    if total.is_nan() || total <= 0.0 {
        return start + fraction * (end - start);
    }
    // Boundaries: start, the whole pixels inside, end.
    let (mut lo, mut hi) = (start.ceil() as i64, end.floor() as i64);
    let mut a = start;
    let mut b = end;
    // Find the smallest whole boundary with before ≥ target.
    if lo <= hi {
        let mut found = None;
        while lo <= hi {
            let mid = lo + (hi - lo) / 2;
            if before(mid as f64) >= target {
                found = Some(mid);
                hi = mid - 1;
            } else {
                lo = mid + 1;
            }
        }
        match found {
            Some(m) => {
                b = m as f64;
                a = ((m - 1) as f64).max(start);
            }
            None => a = (end.floor()).max(start),
        }
    }
    let (ea, eb) = (before(a), before(b));
    if eb > ea {
        (a + (target - ea) / (eb - ea) * (b - a)).clamp(a, b)
    } else {
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cut::sat::EnergyTable;
    use crate::cut::variance::MomentTable;
    use crate::probe::Probe;
    use crate::testing::Lcg;

    #[test]
    fn remembered_corners_give_the_tables_sums_bit_for_bit() {
        // Points in and across blocks, on whole pixels, past the seam (x > W), and runs of
        // points within one cell (a bisection's last steps), more than the memo holds.
        let (w, h) = (70usize, 36usize);
        let mut rng = Lcg(7);
        let mut p = Probe::constant(w, h, [0.0; 3]);
        for px in p.rgb.iter_mut() {
            let v = 0.1 + 5.0 * rng.next_f32();
            *px = [v, 0.7 * v, 0.3 * v];
        }
        let (e, m) = (EnergyTable::new(&p), MomentTable::new(&p));
        let t = e.over(&p);
        let m = m.over(t);
        let grid = GridMemo::new(&m, &t);
        let mut points = Vec::new();
        for _ in 0..400 {
            let x = rng.next_f32() as f64 * 2.0 * w as f64;
            let y = rng.next_f32() as f64 * h as f64;
            points.push((x, y));
            points.push((x.floor(), y.floor()));
            for k in 1..4 {
                points.push((x.floor() + 0.25 * k as f64, y));
            }
        }
        points.push((w as f64, h as f64));
        points.push((2.0 * w as f64, 0.0));
        for (x, y) in points {
            let (a, b) = (grid.at(x, y), CornerSums::at(&m, &t, x, y));
            assert_eq!(a.e.to_bits(), b.e.to_bits(), "({x}, {y})");
            for k in 0..4 {
                assert_eq!(a.m[k].to_bits(), b.m[k].to_bits(), "({x}, {y}) moment {k}");
            }
        }
    }
}
