//! The parts of pixels taken out of a frame before its coherent cut (a source's), and
//! which of them a fractional region can cover.

use super::frac::FracRegion;

/// A part of one pixel taken out of the frame before its cut (a source's, see
/// [`super::sources`]): the cut sees the frame without it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Taken {
    pub x: usize,
    pub y: usize,
    /// The part of the pixel taken, in (0, 1].
    pub weight: f64,
    /// The energy taken, in the energy table's units.
    pub energy: f64,
}

impl Taken {
    /// Whether nothing of the pixel is left.
    pub fn emptied(&self) -> bool {
        self.weight >= 1.0
    }
}

/// The parts of `taken` (sorted by row) in the rows that [y0, y1) overlaps.
pub(crate) fn in_rows(taken: &[Taken], y0: f64, y1: f64) -> &[Taken] {
    let lo = taken.partition_point(|p| p.y as f64 + 1.0 <= y0);
    let hi = taken.partition_point(|p| (p.y as f64) < y1).max(lo);
    &taken[lo..hi]
}

/// Visits, in their order, the parts of `taken` (sorted by row, then column) whose pixels
/// region `r` of a frame `width` wide may cover (its columns unrolled past the frame's
/// right edge): the only ones that can count for it.
pub(crate) fn for_each_in(taken: &[Taken], r: FracRegion, width: usize, mut f: impl FnMut(&Taken)) {
    let band = in_rows(taken, r.y0, r.y1);
    let (y0, y1) = (
        r.y0.floor().max(0.0) as usize,
        r.y1.ceil().max(0.0) as usize,
    );
    // A band is read whole unless bisecting each row's columns (two runs, two bisections
    // each) costs less.
    let log = (usize::BITS - band.len().leading_zeros()) as usize;
    if band.len() <= 4 * log * (y1 - y0).max(1) {
        band.iter().for_each(f);
        return;
    }
    let (x0, x1) = (
        r.x0.floor().max(0.0) as usize,
        r.x1.ceil().max(0.0) as usize,
    );
    // Frame columns: the run past the edge (wrapped to the row's start), then the run
    // before it; a column both partly cover (a region almost W wide) is visited once.
    let high = (x0.min(width), x1.min(width));
    let low = (
        x0.saturating_sub(width).min(width),
        x1.saturating_sub(width).min(high.0),
    );
    let runs = [low, high];
    for y in y0..y1 {
        for (a, b) in runs.into_iter().filter(|(a, b)| a < b) {
            let s = band.partition_point(|p| (p.y, p.x) < (y, a));
            let e = band.partition_point(|p| (p.y, p.x) < (y, b));
            band[s..e.max(s)].iter().for_each(&mut f);
        }
    }
}
