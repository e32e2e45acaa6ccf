//! The working memory of a frame, from its header: what the memory budget admits.

use crate::io::memory;
use crate::mapping::{self, Mapping};

/// Bytes a `width`×`height` frame read with `mapping` and `yaw_degrees` needs at most:
/// `decoded` bytes of the decoder's own, the decoded pixels, the lat-long it is resampled
/// into (another mapping, or a yaw), and the cut's tables.
pub(super) fn working_memory(
    width: usize,
    height: usize,
    mapping: Mapping,
    yaw_degrees: f64,
    decoded: u64,
) -> u64 {
    let pixels = width as u64 * height as u64;
    let resampled = match mapping {
        Mapping::Latlong if yaw_degrees == 0.0 => 0,
        // The turned copy.
        Mapping::Latlong => pixels * memory::FRAME_BYTES_PER_PIXEL,
        // The f64 lat-long the disc is splatted into, then its f32 copy.
        _ => {
            let h = mapping::latlong_height(width) as u64;
            2 * h * h * (24 + memory::FRAME_BYTES_PER_PIXEL)
        }
    };
    let cut_pixels = match mapping {
        Mapping::Latlong => pixels,
        _ => 2 * (mapping::latlong_height(width) as u64).pow(2),
    };
    decoded
        + pixels * memory::FRAME_BYTES_PER_PIXEL
        + resampled
        + cut_pixels * memory::TABLE_BYTES_PER_PIXEL
}
