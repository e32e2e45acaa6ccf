//! probecut: median-cut point lights for every frame of an HDR light-probe sequence.
//!
//! The pipeline, one module per stage: read ([`io`]) → cut ([`cut`]) → match and smooth
//! ([`temporal`]) → measure and report ([`measure`], [`report`]), wired for whole
//! sequences by [`pipeline`]. The math modules ([`sphere`], [`cut`], [`measure`],
//! [`temporal`]) are pure functions with no I/O.
//!
//! Frames need not come from files. A lat-long frame in memory, cut into 16 lights whose
//! energy is the frame's, then two frames of a sequence cut coherently and tracked:
//!
//! The names most programs need are at the crate's root; the modules hold the rest.
//!
//! ```
//! use probecut::{cut_probe, total_rgb, track_ids, CoherentCut, CutSettings, MatchSettings};
//! use probecut::{Placement, Probe, Split};
//!
//! // A 64×32 sky of radiance 1 with a small bright sun.
//! let (w, h) = (64, 32);
//! let mut rgb = vec![[1.0f32; 3]; w * h];
//! rgb[10 * w + 20] = [5000.0, 4000.0, 3000.0];
//! let frame = Probe::new(w, h, rgb)?;
//!
//! let settings = CutSettings::new(16, Placement::Centroid, Split::Variance)?;
//! let cut = cut_probe(&frame, &settings);
//! assert_eq!(cut.lights.len(), 16);
//! let (lights, exact) = (total_rgb(&cut.lights), frame.total_rgb());
//! assert!((lights[0] / exact[0] - 1.0).abs() < 1e-9); // Σ rgb = ∫ L dΩ
//!
//! // A sequence: the same tree followed from frame to frame, then track ids.
//! let mut coherent = CoherentCut::new(16, Split::Variance)?;
//! let first = coherent.cut(&frame).lights;
//! let second = coherent.cut(&frame).lights;
//! let (ids, _) = track_ids(&[&first, &second], &MatchSettings::default()).expect("tracked");
//! assert_eq!(ids[0], ids[1]); // an unchanged frame keeps every light's track
//! # Ok::<(), probecut::Error>(())
//! ```

// Per-channel and per-row sums are written as index loops because they read like the
// formulas they implement (Σ_c, Σ_y); clippy's iterator rewrite would hide that.
#![allow(clippy::needless_range_loop)]
// Of the pedantic lints, these two are kept: every public function that can fail says how,
// and a value that is computed to be used cannot be dropped by accident.
#![warn(clippy::missing_errors_doc, clippy::must_use_candidate)]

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
mod simd;
pub mod sphere;
pub mod temporal;
#[cfg(test)]
mod testing;
pub mod voronoi;

pub use cut::adaptive::Budget;
pub use cut::coherent::CoherentCut;
pub use cut::{cut_probe, CutSettings, FrameCut, Placement, Split, Workspace, MAX_LIGHTS};
pub use error::{Error, Remedy, Result};
pub use io::frame::{read_frame, read_frame_from_bytes, read_frame_from_reader, ReadOptions};
pub use io::lights_file::LightsFile;
pub use light::{total_rgb, Light, Region};
pub use measure::irradiance::{exact_irradiance, lights_irradiance};
pub use pipeline::{extract, CutMode, ExtractOptions};
pub use probe::{NonFinite, Probe};
pub use temporal::track::{track_ids, MatchSettings};
