//! What every decoder shares: the options a frame is read with, what a header declares
//! before decoding, the size check, and the probe of decoded pixels.

use crate::colour::{Primaries, Weights};
use crate::error::{Error, Result};
use crate::mapping::Mapping;
use crate::probe::Probe;
use std::path::Path;

/// How frames are read.
#[derive(Debug, Clone, PartialEq)]
pub struct ReadOptions {
    /// EXR layer to read; `None` reads the first layer with R, G and B channels.
    pub layer: Option<String>,
    /// A header that declares more pixels than this is refused before decoding.
    pub max_pixels: u64,
    /// How pixels map to directions; `None` takes an EXR's `envmap` attribute, else
    /// lat-long. Other mappings are resampled into the lat-long that is cut.
    pub mapping: Option<Mapping>,
    /// Degrees to turn the input about +Y (a direction d becomes R_y(yaw)·d).
    pub yaw_degrees: f64,
    /// How the luminance weights are chosen.
    pub weights: Weights,
    /// A frame whose working memory (decoded frame plus tables, see
    /// [`super::Header::memory`]) would exceed this many bytes is refused before decoding.
    pub max_memory: u64,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            layer: None,
            max_pixels: 1 << 28,
            mapping: None,
            yaw_degrees: 0.0,
            weights: Weights::FromFile,
            max_memory: crate::io::memory::default_budget(),
        }
    }
}

/// What a file's header says about its pixels, before they are decoded.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Declared {
    pub(super) mapping: Option<Mapping>,
    pub(super) primaries: Option<Primaries>,
}

pub(super) fn check_size(path: &Path, width: usize, height: usize, limit: u64) -> Result<()> {
    let pixels = width as u64 * height as u64;
    if pixels > limit {
        return Err(Error::TooLarge {
            path: path.to_path_buf(),
            width,
            height,
            pixels,
            limit,
        });
    }
    Ok(())
}

/// The probe of a decoded file's pixels; a count that does not fit its size is an error
/// of that file.
pub(super) fn frame_of(
    path: &Path,
    width: usize,
    height: usize,
    rgb: Vec<[f32; 3]>,
) -> Result<Probe> {
    Probe::new(width, height, rgb).map_err(|e| Error::Input {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}
