//! Errors as values: each says what went wrong, where (file, frame), and what to do.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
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

    #[error("{path}: declares {width}×{height} = {pixels} pixels, more than --max-pixels {limit}; raise --max-pixels if the file is genuine", path = path.display())]
    TooLarge {
        path: PathBuf,
        width: usize,
        height: usize,
        pixels: u64,
        limit: u64,
    },

    #[error("{path}: a {width}×{height} frame needs about {needed} to read and cut, more than the memory budget of {budget}; give --max-memory if the machine has more", path = path.display())]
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

    #[error("{path}: no layer {layer:?} with R, G and B channels (found: {found})", path = path.display())]
    NoLayer {
        path: PathBuf,
        layer: String,
        found: String,
    },

    #[error("{path}: {count} pixels are NaN or infinite; pass --nonfinite zero to treat them as black", path = path.display())]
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

pub type Result<T, E = Error> = std::result::Result<T, E>;
