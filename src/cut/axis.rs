//! The two ways a region of a lat-long frame is cut in two.

/// The axis a region is cut across.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// Cut at a column: left and right parts.
    X,
    /// Cut at a row: upper and lower parts.
    Y,
}
