//! The cut: a frame's energy divided into regions, one light per region.
//!
//! `cut_probe` = summed-area tables ([`sat`]) → regions ([`median`]) → lights ([`place`]).

pub mod adaptive;
pub mod axis;
pub mod blocks;
pub mod coherent;
pub mod keys;
pub mod median;
pub(crate) mod moments;
pub mod place;
pub mod refine;
pub(crate) mod sampled;
pub mod sat;
pub mod sink;
pub(crate) mod variance;

mod settings;
mod workspace;

pub use crate::light::{total_rgb, Light, Region};
pub use settings::{check_count, CutSettings, FrameCut, Placement, Split, MAX_LIGHTS};
pub use workspace::{cut_probe, FrameTables, Workspace};
