//! Lat-long frames written as OpenEXR: the residual dome of `extract --residual dome`.

use crate::error::{Error, Result};
use crate::probe::Probe;
use std::path::Path;

/// Writes `probe` to `path` as a scanline OpenEXR of float R, G, B (ZIP-compressed, lossless),
/// atomically ([`crate::io::write_atomic`]): the frame's size, rows top to bottom, so the
/// same lat-long convention as the frame it came from.
///
/// # Errors
///
/// The image cannot be encoded or the file cannot be written.
pub fn write_exr(path: &Path, probe: &Probe) -> Result<()> {
    use exr::prelude::{
        Encoding, Image, Layer, LayerAttributes, SpecificChannels, Vec2, WritableImage,
    };
    let (w, h) = (probe.width, probe.height);
    let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
        let p = probe.rgb[y * w + x];
        (p[0], p[1], p[2])
    });
    let layer = Layer::new(
        (w, h),
        LayerAttributes::default(),
        Encoding::SMALL_LOSSLESS,
        channels,
    );
    let mut bytes = std::io::Cursor::new(Vec::new());
    Image::from_layer(layer)
        .write()
        .to_buffered(&mut bytes)
        .map_err(|e| Error::Write {
            path: path.to_path_buf(),
            source: std::io::Error::other(e.to_string()),
        })?;
    crate::io::write_atomic(path, |out| out.write_all(bytes.get_ref()))
}
