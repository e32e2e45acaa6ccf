//! Radiance .hdr: the header, and the decode through the `image` crate.

use super::decode::{check_size, frame_of, ReadOptions};
use super::open::{Input, Reader};
use crate::error::{Error, Result};
use crate::io::memory;
use crate::probe::Probe;
use std::path::Path;

/// The header of a Radiance input: its size, its decoder, and the bytes decoding needs
/// beyond the frame (image decodes into a buffer of its own first).
pub(super) fn header<'a>(
    input: Input<'a>,
    options: &ReadOptions,
) -> Result<(
    usize,
    usize,
    image::codecs::hdr::HdrDecoder<Reader<'a>>,
    u64,
)> {
    use image::ImageDecoder;
    let path = input.path();
    let decoder =
        image::codecs::hdr::HdrDecoder::new(input.reader()?.0).map_err(|e| hdr_err(path, e))?;
    let (w, h) = decoder.dimensions();
    check_size(path, w as usize, h as usize, options.max_pixels)?;
    // image decodes into a buffer of its own before the frame is filled.
    let decoded = w as u64 * h as u64 * memory::FRAME_BYTES_PER_PIXEL;
    Ok((w as usize, h as usize, decoder, decoded))
}

fn hdr_err(path: &Path, e: image::ImageError) -> Error {
    Error::Decode {
        path: path.to_path_buf(),
        format: "Radiance HDR",
        message: e.to_string(),
        source: Some(Box::new(e)),
    }
}

/// Decodes a Radiance .hdr file whose header [`header`] has checked.
pub(super) fn read_hdr(
    path: &Path,
    mut decoder: image::codecs::hdr::HdrDecoder<Reader<'_>>,
) -> Result<Probe> {
    use image::ImageDecoder;
    let (w, h) = decoder.dimensions();
    // Our own limits have been applied; image's default 512 MiB cap would refuse 16k probes.
    decoder
        .set_limits(image::Limits::no_limits())
        .map_err(|e| hdr_err(path, e))?;
    let img = image::DynamicImage::from_decoder(decoder)
        .map_err(|e| hdr_err(path, e))?
        .into_rgb32f();
    let rgb = img.pixels().map(|p| p.0).collect();
    frame_of(path, w as usize, h as usize, rgb)
}
