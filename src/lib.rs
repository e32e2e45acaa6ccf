//! probecut: median-cut point lights for every frame of an HDR light-probe sequence.
//!
//! The pipeline, one module per stage: read ([`io`]) → cut ([`cut`]) → measure ([`measure`]),
//! wired for whole sequences by [`pipeline`]. The math modules ([`sphere`], [`cut`],
//! [`measure`]) are pure functions with no I/O.

// Per-channel and per-row sums are written as index loops because they read like the
// formulas they implement (Σ_c, Σ_y); clippy's iterator rewrite would hide that.
#![allow(clippy::needless_range_loop)]

pub mod colour;
pub mod cut;
pub mod error;
pub mod eval;
pub mod io;
pub mod light;
pub mod mapping;
pub mod measure;
pub mod picture;
pub mod pipeline;
pub mod probe;
pub mod report;
pub mod sphere;
pub mod temporal;

pub use error::{Error, Result};
