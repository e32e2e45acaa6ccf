//! Time: lights matched across frames into tracks, and smoothed along them.

pub mod assign;
pub mod smooth;
pub mod track;
