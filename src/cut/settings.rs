//! How a frame is cut (split rule, placement, count) and what a cut gives.

use crate::light::Light;
use serde::{Deserialize, Serialize};

/// Where in its region a light is put.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Placement {
    /// Energy centroid on the sphere (normalised Σ e·d over the region)
    #[default]
    Centroid,
    /// Centre of the region
    Center,
}

/// How a region is chosen and cut in two (the variants' comments are the command line's
/// help; the modules are [`super::median`] and `variance`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Split {
    /// Equal energy across the longest side (the paper)
    #[default]
    Median,
    /// The cut that minimises the larger part's energy-weighted spatial variance
    Variance,
}

/// How a frame is cut: made by [`CutSettings::new`], which checks the count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct CutSettings {
    /// Lights requested per frame.
    pub(crate) lights: usize,
    pub(crate) placement: Placement,
    pub(crate) split: Split,
}

/// The most lights a frame may be cut into (2²²: a light per pixel of a 4K × 2K probe
/// and more; beyond it the tables, not the lights, are the frame's size).
pub const MAX_LIGHTS: usize = 1 << 22;

/// A light count is 1 to [`MAX_LIGHTS`].
///
/// # Errors
///
/// A count outside that range, named by `what` ("light count", "most lights").
pub fn check_count(what: &str, lights: usize) -> crate::Result<usize> {
    if (1..=MAX_LIGHTS).contains(&lights) {
        Ok(lights)
    } else {
        Err(crate::Error::Settings(format!(
            "{what} {lights}: give a count from 1 to {MAX_LIGHTS}"
        )))
    }
}

impl CutSettings {
    /// Settings for `lights` lights per frame.
    ///
    /// # Errors
    ///
    /// A count outside 1 to [`MAX_LIGHTS`].
    pub fn new(lights: usize, placement: Placement, split: Split) -> crate::Result<Self> {
        Ok(CutSettings {
            lights: check_count("light count", lights)?,
            placement,
            split,
        })
    }

    /// Lights requested per frame (1 to [`MAX_LIGHTS`]).
    #[must_use]
    pub fn lights(&self) -> usize {
        self.lights
    }

    /// Where each light is put in its region.
    #[must_use]
    pub fn placement(&self) -> Placement {
        self.placement
    }

    /// How regions are cut in two.
    #[must_use]
    pub fn split(&self) -> Split {
        self.split
    }
}

/// The lights of one frame and what the cut saw.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameCut {
    pub lights: Vec<Light>,
    /// Pixels with positive energy (a frame with fewer than N gets one light per pixel).
    pub energetic_pixels: u64,
    /// With a target error ([`super::adaptive::Budget::max_error`]): the estimated diffuse RMS
    /// error of these lights.
    pub error_estimate: Option<f64>,
}
