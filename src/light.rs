//! A light and the region of the frame it stands for: what the cut produces and every
//! later stage (tracking, smoothing, measures, outputs) consumes.

use crate::probe::LUMINANCE;
use crate::sphere;
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// A half-open pixel rectangle [x0, x1) × [y0, y1) of a lat-long frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(into = "[u32; 4]", from = "[u32; 4]")]
pub struct Region {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl Region {
    #[must_use]
    pub fn new(x0: u32, y0: u32, x1: u32, y1: u32) -> Self {
        Region { x0, y0, x1, y1 }
    }
    #[must_use]
    pub fn width(&self) -> u32 {
        self.x1 - self.x0
    }
    #[must_use]
    pub fn height(&self) -> u32 {
        self.y1 - self.y0
    }
    #[must_use]
    pub fn pixels(&self) -> u64 {
        self.width() as u64 * self.height() as u64
    }
}

impl From<Region> for [u32; 4] {
    fn from(r: Region) -> Self {
        [r.x0, r.y0, r.x1, r.y1]
    }
}

impl From<[u32; 4]> for Region {
    fn from(a: [u32; 4]) -> Self {
        Region::new(a[0], a[1], a[2], a[3])
    }
}

/// A directional light standing for one region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    /// Unit vector towards the light (the convention of [`crate::sphere`]).
    pub direction: DVec3,
    /// Σ over the region of radiance × solid angle, per channel (radiance units × sr).
    /// The diffuse irradiance it gives a normal n is rgb · max(0, n·direction).
    pub rgb: [f64; 3],
    /// The region it stands for.
    pub region: Region,
}

impl Light {
    /// The light's monochrome energy, Y of its rgb with the paper's weights (what tracking
    /// and the stability measures compare).
    #[must_use]
    pub fn energy(&self) -> f64 {
        self.energy_with(LUMINANCE)
    }

    /// Y = w · rgb for luminance weights `w`.
    #[must_use]
    pub fn energy_with(&self, w: [f64; 3]) -> f64 {
        w[0] * self.rgb[0] + w[1] * self.rgb[1] + w[2] * self.rgb[2]
    }

    /// Lat-long position of the light's direction.
    #[must_use]
    pub fn uv(&self) -> [f64; 2] {
        sphere::uv_from_direction(self.direction)
    }
}

/// Σ of the lights' rgb.
#[must_use]
pub fn total_rgb(lights: &[Light]) -> [f64; 3] {
    lights.iter().fold([0.0; 3], |mut t, l| {
        for c in 0..3 {
            t[c] += l.rgb[c];
        }
        t
    })
}
