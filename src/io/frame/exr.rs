//! OpenEXR: the header's checks and what it declares, and the decode (rows streamed to a
//! sink as they complete), of the first part with R, G and B or of a named layer.

use super::decode::{check_size, frame_of, Declared, ReadOptions};
use super::open::Input;
use crate::colour::Primaries;
use crate::error::{Error, Result};
use crate::io::memory;
use crate::mapping::Mapping;
use crate::probe::{feed_rows, Probe, RowSink};
use std::path::Path;

/// The header of an OpenEXR input of `length` bytes: the first part's size, what it
/// declares, its metadata, and the bytes decoding needs beyond the frame (with `--layer`,
/// every part's channels as f32).
pub(super) fn header(
    input: Input<'_>,
    options: &ReadOptions,
    length: u64,
) -> Result<(usize, usize, Declared, exr::meta::MetaData, u64)> {
    let path = input.path();
    let meta = exr::meta::MetaData::read_from_buffered(input.reader()?.0, false)
        .map_err(|e| exr_err(path, e))?;
    let declared = declared(path, &meta, options)?;
    // Every chunk has an 8-byte offset and at least a 4-byte coordinate and an
    // 4-byte size: a file shorter than that is cut off, however large it claims to be.
    let chunks: u64 = meta.headers.iter().map(|h| h.chunk_count as u64).sum();
    if length < chunks.saturating_mul(16) {
        return Err(Error::Decode {
            path: path.to_path_buf(),
            format: "OpenEXR",
            message: format!(
                "truncated or corrupt: its header declares {chunks} chunks of pixels, \
                 which cannot fit in its {length} bytes"
            ),
            source: None,
        });
    }
    let first = meta.headers.first().ok_or_else(|| Error::Decode {
        path: path.to_path_buf(),
        format: "OpenEXR",
        message: "the header holds no part".into(),
        source: None,
    })?;
    let (w, h) = (first.layer_size.width(), first.layer_size.height());
    // --layer decodes every part's channels as f32 before one is kept.
    let decoded = match options.layer {
        Some(_) => meta
            .headers
            .iter()
            .map(|h| h.layer_size.area() as u64 * h.channels.list.len() as u64 * 4)
            .sum::<u64>(),
        None => 0,
    };
    Ok((w, h, declared, meta, decoded))
}

/// The mapping and primaries an EXR's header declares, after refusing what cannot be read
/// as it says: an absurd size, a cube map, a data window other than the display window.
fn declared(path: &Path, meta: &exr::meta::MetaData, options: &ReadOptions) -> Result<Declared> {
    let mut declared = Declared::default();
    for h in &meta.headers {
        check_size(
            path,
            h.layer_size.width(),
            h.layer_size.height(),
            options.max_pixels,
        )?;
        let display = h.shared_attributes.display_window;
        let (pos, size) = (h.own_attributes.layer_position, h.layer_size);
        if pos != display.position || size != display.size {
            return Err(Error::Input {
                path: path.to_path_buf(),
                message: format!(
                    "its data window ({}, {})–({}, {}) is not its display window ({}, {})–({}, \
                     {}); a probe must fill its whole image (crop or pad it to the display \
                     window, e.g. with oiiotool --fullpixels)",
                    pos.x(),
                    pos.y(),
                    pos.x() + size.width() as i32 - 1,
                    pos.y() + size.height() as i32 - 1,
                    display.position.x(),
                    display.position.y(),
                    display.position.x() + display.size.width() as i32 - 1,
                    display.position.y() + display.size.height() as i32 - 1,
                ),
            });
        }
        if let Some(env) = h.own_attributes.environment_map {
            match env {
                exr::meta::attribute::EnvironmentMap::LatitudeLongitude => {
                    declared.mapping = Some(Mapping::Latlong)
                }
                exr::meta::attribute::EnvironmentMap::Cube if options.mapping.is_none() => {
                    return Err(Error::CubeMap {
                        path: path.to_path_buf(),
                    });
                }
                exr::meta::attribute::EnvironmentMap::Cube => {}
            }
        }
        if let Some(c) = h.shared_attributes.chromaticities {
            let xy = |v: exr::math::Vec2<f32>| [v.x() as f64, v.y() as f64];
            declared.primaries = Some(Primaries {
                red: xy(c.red),
                green: xy(c.green),
                blue: xy(c.blue),
                white: xy(c.white),
            });
        }
    }
    Ok(declared)
}

pub(super) fn exr_err(path: &Path, e: exr::error::Error) -> Error {
    let message = match &e {
        exr::error::Error::Io(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            "file ends early (truncated?)".to_string()
        }
        exr::error::Error::Invalid(why) => format!("truncated or corrupt ({why})"),
        other => other.to_string(),
    };
    Error::Decode {
        path: path.to_path_buf(),
        format: "OpenEXR",
        message,
        source: Some(Box::new(e)),
    }
}

/// Pixel storage the exr reader fills: row-major RGB, each completed row handed to the
/// sink while rows complete in order.
struct Pixels<'s> {
    width: usize,
    rgb: Vec<[f32; 3]>,
    sink: Option<&'s mut dyn RowSink>,
    /// Rows handed to the sink so far.
    rows_out: usize,
    /// False once a row completed out of order: the rest are handed over after decoding.
    in_order: bool,
    /// The frame's memory could not be had: nothing is stored, and the read fails.
    out_of_memory: bool,
}

impl Pixels<'_> {
    #[inline]
    fn set(&mut self, x: usize, y: usize, rgb: [f32; 3]) {
        let w = self.width;
        let Some(p) = self.rgb.get_mut(y * w + x) else {
            return;
        };
        *p = rgb;
        if x + 1 == w {
            if self.in_order && y == self.rows_out {
                if let Some(sink) = self.sink.as_mut() {
                    sink.row(&mut self.rgb[y * w..(y + 1) * w]);
                }
                self.rows_out += 1;
            } else {
                self.in_order = false;
            }
        }
    }
}

/// `n` black pixels, or None if the memory cannot be had. The allocator's zeroed memory
/// (fresh pages are zero already, so a large frame is not written twice: once with zeros,
/// once by the decoder), backed by huge pages where the kernel allows.
fn zeroed_pixels(n: usize) -> Option<Vec<[f32; 3]>> {
    if n == 0 {
        return Some(Vec::new());
    }
    let layout = std::alloc::Layout::array::<[f32; 3]>(n).ok()?;
    // SAFETY: the layout's size is not zero (n > 0 and the element is 12 bytes).
    let ptr = unsafe { std::alloc::alloc_zeroed(layout) };
    if ptr.is_null() {
        return None;
    }
    // Before the decoder first writes it (fresh pages are faulted in on that write).
    memory::advise_huge_pages(ptr, layout.size());
    let ptr = ptr.cast::<[f32; 3]>();
    // SAFETY: `ptr` comes from the global allocator with the layout of exactly n elements
    // of this type (so capacity n), and all n are initialised: all-zero bits are 0.0f32.
    Some(unsafe { Vec::from_raw_parts(ptr, n, n) })
}

/// Decodes an EXR whose header `meta` [`exr_declared`] has checked.
pub(super) fn read_exr(
    input: Input<'_>,
    meta: &exr::meta::MetaData,
    options: &ReadOptions,
    luminance: [f64; 3],
    sink: &mut dyn RowSink,
) -> Result<Probe> {
    use exr::prelude::*;
    let path = input.path();
    if let Some(layer) = &options.layer {
        let mut p = read_exr_layer(input, meta, layer)?;
        sink.begin(p.width, p.height, luminance);
        feed_rows(&mut p, 0, sink);
        return Ok(p);
    }
    // The channels are checked from the header, before any pixel is decoded.
    let rgb = ["R", "G", "B"];
    if !meta
        .headers
        .iter()
        .any(|h| rgb.iter().all(|c| has_channel(h, c)))
    {
        return Err(crate::error::Error::NoLayer {
            path: path.to_path_buf(),
            layer: "(first with R, G, B)".into(),
            found: channel_summary(meta),
        });
    }
    let sink_slot = std::cell::RefCell::new(Some(sink));
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .specific_channels()
        .required("R")
        .required("G")
        .required("B")
        .collect_pixels(
            |size: Vec2<usize>, _| {
                let mut sink = sink_slot.borrow_mut().take();
                if let Some(s) = sink.as_mut() {
                    s.begin(size.width(), size.height(), luminance);
                }
                // An allocation that fails is an error of this frame, not an abort.
                let rgb = zeroed_pixels(size.width() * size.height());
                let out_of_memory = rgb.is_none();
                let rgb = rgb.unwrap_or_default();
                Pixels {
                    width: size.width(),
                    rgb,
                    sink: if out_of_memory { None } else { sink },
                    rows_out: 0,
                    in_order: true,
                    out_of_memory,
                }
            },
            |px: &mut Pixels, pos: Vec2<usize>, (r, g, b): (f32, f32, f32)| {
                px.set(pos.x(), pos.y(), [r, g, b])
            },
        )
        .first_valid_layer()
        .all_attributes()
        .non_parallel()
        .from_buffered(input.reader()?.0)
        .map_err(|e| exr_err(path, e))?;
    let pixels = image.layer_data.channel_data.pixels;
    let size = image.layer_data.size;
    if pixels.out_of_memory {
        return Err(crate::error::Error::Allocation {
            path: path.to_path_buf(),
            message: format!(
                "cannot allocate {} for its {}×{} pixels (the memory or the address space, \
                 `ulimit -v`, is full; fewer --threads leave more of it)",
                memory::human(size.area() as u64 * memory::FRAME_BYTES_PER_PIXEL),
                size.width(),
                size.height()
            ),
        });
    }
    let mut probe = frame_of(path, size.width(), size.height(), pixels.rgb)?;
    if let Some(sink) = pixels.sink {
        feed_rows(&mut probe, pixels.rows_out, sink);
    }
    Ok(probe)
}

/// Whether a part of an EXR has the channel `name`.
fn has_channel(h: &exr::meta::header::Header, name: &str) -> bool {
    h.channels.list.iter().any(|ch| ch.name.to_string() == name)
}

/// Every part's name and channels, for an error message.
fn channel_summary(meta: &exr::meta::MetaData) -> String {
    meta.headers
        .iter()
        .map(|h| {
            let names: Vec<String> = h.channels.list.iter().map(|c| c.name.to_string()).collect();
            match &h.own_attributes.layer_name {
                Some(n) => format!("part \"{n}\": {}", names.join(",")),
                None => names.join(","),
            }
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// Reads the layer `name`: either the channels `name.R`, `name.G`, `name.B` of any part
/// (the single-part layout of most compositors), or the R, G, B channels of the part whose
/// name is `name` (multi-part files).
fn read_exr_layer(input: Input<'_>, meta: &exr::meta::MetaData, name: &str) -> Result<Probe> {
    let path = input.path();
    use exr::prelude::*;
    let prefixed = [
        format!("{name}.R"),
        format!("{name}.G"),
        format!("{name}.B"),
    ];
    let part = meta.headers.iter().position(|h| {
        prefixed.iter().all(|c| has_channel(h, c))
            || (h
                .own_attributes
                .layer_name
                .as_ref()
                .map(|n| n.to_string())
                .as_deref()
                == Some(name)
                && ["R", "G", "B"].iter().all(|c| has_channel(h, c)))
    });
    let no_layer = || crate::error::Error::NoLayer {
        path: path.to_path_buf(),
        layer: name.to_string(),
        found: channel_summary(meta),
    };
    let part = part.ok_or_else(no_layer)?;
    let wanted: [String; 3] = if prefixed.iter().all(|c| has_channel(&meta.headers[part], c)) {
        prefixed
    } else {
        ["R".into(), "G".into(), "B".into()]
    };
    // Decode every part's channels, then keep the one asked for; only this path pays for it.
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .non_parallel()
        .from_buffered(input.reader()?.0)
        .map_err(|e| exr_err(path, e))?;
    let layer = image.layer_data.get(part).ok_or_else(no_layer)?;
    let (w, h) = (layer.size.width(), layer.size.height());
    let channel = |c: &str| {
        layer
            .channel_data
            .list
            .iter()
            .find(|ch| ch.name.to_string() == c)
            .ok_or_else(no_layer)
    };
    let (r, g, b) = (
        channel(&wanted[0])?,
        channel(&wanted[1])?,
        channel(&wanted[2])?,
    );
    let rgb = (0..w * h)
        .map(|i| {
            [
                r.sample_data.value_by_flat_index(i).to_f32(),
                g.sample_data.value_by_flat_index(i).to_f32(),
                b.sample_data.value_by_flat_index(i).to_f32(),
            ]
        })
        .collect();
    frame_of(path, w, h, rgb)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows handed over while the pixels come in order, as a sink sees them.
    #[derive(Default)]
    struct Rows(Vec<Vec<[f32; 3]>>);

    impl RowSink for Rows {
        fn begin(&mut self, _: usize, _: usize, _: [f64; 3]) {}
        fn row(&mut self, row: &mut [[f32; 3]]) {
            self.0.push(row.to_vec());
        }
    }

    /// The frame the decoder leaves for pixel writes in any order, in the allocator's
    /// zeroed memory: every written pixel holds its last value, every other one is black,
    /// and writes below the frame are dropped; the rows handed over while in order are
    /// the finished rows.
    #[test]
    fn pixels_in_any_order_fill_a_black_frame() {
        let (w, h) = (5usize, 4usize);
        let value = |x: usize, y: usize, pass: usize| [x as f32, y as f32, pass as f32 + 1.0];
        let in_order: Vec<(usize, usize)> =
            (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).collect();
        let tiles: Vec<(usize, usize)> = [(0, 3), (3, 5)]
            .into_iter()
            .flat_map(|(a, b)| (0..h).flat_map(move |y| (a..b).map(move |x| (x, y))))
            .collect();
        let bottom_up: Vec<(usize, usize)> = (0..h)
            .rev()
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .collect();
        let holes: Vec<(usize, usize)> = in_order
            .iter()
            .copied()
            .filter(|&(x, y)| (x + 2 * y) % 3 != 0)
            .collect();
        let twice: Vec<(usize, usize)> = in_order.iter().chain(&in_order[3..9]).copied().collect();
        let outside = vec![(0, 0), (0, h), (2, h + 1), (1, 0)];
        for (name, order) in [
            ("in order", in_order),
            ("tiles", tiles),
            ("bottom up", bottom_up),
            ("holes", holes),
            ("twice", twice),
            ("outside", outside),
        ] {
            let mut expected = vec![[0.0f32; 3]; w * h];
            let mut sink = Rows::default();
            let mut px = Pixels {
                width: w,
                rgb: zeroed_pixels(w * h).unwrap(),
                sink: Some(&mut sink),
                rows_out: 0,
                in_order: true,
                out_of_memory: false,
            };
            let mut seen = std::collections::HashMap::new();
            for (x, y) in order {
                let pass = seen.entry((x, y)).and_modify(|p| *p += 1).or_insert(0);
                px.set(x, y, value(x, y, *pass));
                if x < w && y < h {
                    expected[y * w + x] = value(x, y, *pass);
                }
            }
            let rows_out = px.rows_out;
            assert_eq!(px.rgb, expected, "{name}");
            for (y, row) in sink.0.iter().enumerate().take(rows_out) {
                let done: Vec<[f32; 3]> = (0..w).map(|x| expected[y * w + x]).collect();
                if name == "in order" || name == "tiles" {
                    assert_eq!(*row, done, "{name}: row {y}");
                }
            }
        }
    }
}
