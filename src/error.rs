//! Errors as values: each says what went wrong, where (file, frame), and what to do.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    #[error("{path}: no such file", path = path.display())]
    Missing { path: PathBuf },

    #[error("{path}: cannot read: {source}", path = path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },

    #[error("{path}: not an OpenEXR or Radiance .hdr file (unrecognised first bytes)", path = path.display())]
    UnknownFormat { path: PathBuf },

    #[error("{path}: cannot decode {format}: {message}", path = path.display())]
    Decode {
        path: PathBuf,
        format: &'static str,
        message: String,
        /// The decoder's own error, when there is one.
        #[source]
        source: Option<Box<dyn std::error::Error + Send + Sync>>,
    },

    #[error("{path}: declares {width}×{height} = {pixels} pixels, more than the limit of {limit}", path = path.display())]
    TooLarge {
        path: PathBuf,
        width: usize,
        height: usize,
        pixels: u64,
        limit: u64,
    },

    #[error("{path}: a {width}×{height} frame needs about {needed} to read and cut, more than the memory budget of {budget}", path = path.display())]
    OverBudget {
        path: PathBuf,
        width: usize,
        height: usize,
        needed: String,
        budget: String,
    },

    #[error("{path}: {width}×{height} is not a lat-long probe (width must be twice the height, and at least 2×1)", path = path.display())]
    NotLatLong {
        path: PathBuf,
        width: usize,
        height: usize,
    },

    #[error("{path}: a Radiance .hdr file has no layers (they are an OpenEXR feature)", path = path.display())]
    NoLayers { path: PathBuf },

    #[error("{path}: {message}", path = path.display())]
    Luminance { path: PathBuf, message: String },

    #[error("{path}: {width}×{height} is not square, as a probe of mapping {mapping} must be", path = path.display())]
    NotSquare {
        path: PathBuf,
        width: usize,
        height: usize,
        mapping: &'static str,
    },

    #[error("{path}: its envmap attribute says cube map, which probecut does not read; convert it to lat-long (e.g. with OpenEXR's exrenvmap -l)", path = path.display())]
    CubeMap { path: PathBuf },

    #[error("cannot track frames {first} and {second}: more than {pairs} pairs of their lights lie within the gate of each other (at most {limit}); a smaller gate is needed")]
    Crowded {
        first: i64,
        second: i64,
        pairs: u64,
        limit: u64,
    },

    #[error("{path}: no layer {layer:?} with R, G and B channels (found: {found})", path = path.display())]
    NoLayer {
        path: PathBuf,
        layer: String,
        found: String,
    },

    #[error("{path}: {count} pixels are NaN or infinite", path = path.display())]
    NonFinite { path: PathBuf, count: u64 },

    #[error("a {width}×{height} frame needs {width}·{height} pixels, and {pixels} were given")]
    Shape {
        width: usize,
        height: usize,
        pixels: usize,
    },

    #[error("{0}")]
    Sequence(String),

    #[error("{path}: {message}", path = path.display())]
    Input { path: PathBuf, message: String },

    /// Memory the frame needs could not be allocated (the address space or the machine is
    /// full): with other frames in flight it is retried alone.
    #[error("{path}: {message}", path = path.display())]
    Allocation { path: PathBuf, message: String },

    #[error("cannot write {path}: {source}", path = path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },

    #[error("{path}: {message}", path = path.display())]
    Output { path: PathBuf, message: String },

    #[error("{0}")]
    Settings(String),
}

/// The setting that would change an error's outcome, when one would: the library names
/// the setting, and a front end (the command line) names its own way of giving it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Remedy {
    /// A larger pixel limit (the frame may be genuine).
    PixelLimit,
    /// A larger memory budget (the machine may have more).
    MemoryBudget,
    /// Reading non-finite pixels as black instead of refusing the frame.
    NonFiniteAsBlack,
    /// Explicit primaries or luminance weights.
    Luminance,
    /// An explicit mapping (the file's own may be wrong).
    Mapping,
    /// A narrower matching gate.
    SmallerGate,
    /// A square image: an angular map or a mirror ball, which `--mapping` names.
    DiscMapping,
}

impl Error {
    /// The setting that would change this outcome, if any.
    #[must_use]
    pub fn remedy(&self) -> Option<Remedy> {
        match self {
            Error::TooLarge { .. } => Some(Remedy::PixelLimit),
            Error::OverBudget { .. } => Some(Remedy::MemoryBudget),
            Error::NonFinite { .. } => Some(Remedy::NonFiniteAsBlack),
            Error::Luminance { .. } => Some(Remedy::Luminance),
            Error::NotSquare { .. } | Error::CubeMap { .. } => Some(Remedy::Mapping),
            Error::Crowded { .. } => Some(Remedy::SmallerGate),
            Error::NotLatLong { width, height, .. } if width == height => Some(Remedy::DiscMapping),
            _ => None,
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
