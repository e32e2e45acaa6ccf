//! Measures of how well lights stand for a frame.

pub mod flicker;
pub mod irradiance;
pub(crate) mod sh9;
pub mod tracks;
