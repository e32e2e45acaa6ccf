//! Time: lights matched across frames into tracks, and smoothed along them.

pub(crate) mod assign;
pub mod smooth;
pub mod track;

use crate::light::Light;

/// One frame's lights with their track ids.
#[derive(Debug, Clone)]
pub struct TrackedFrame {
    pub frame: i64,
    pub lights: Vec<Light>,
    pub tracks: Vec<u64>,
}
