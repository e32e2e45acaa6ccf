//! Frame readers: OpenEXR (the `exr` crate, single-threaded per file so that frames can be
//! decoded in parallel) and Radiance .hdr (the `image` crate). Every reader checks the size a
//! header declares before it allocates anything.
//!
//! Here the options, the header and the read; `open` opens a file or bytes and tells the
//! format from its first bytes; `exr` and `hdr` read each format's header and pixels;
//! `estimate` is the working memory a header admits.

use crate::error::{Error, Result};
use crate::io::memory;
use crate::mapping::{self, Mapping};
use crate::probe::{feed_rows, NoSink, Probe, RowSink};
use std::io::Read;
use std::path::Path;

mod decode;
mod estimate;
mod exr;
mod hdr;
mod open;

pub use decode::ReadOptions;
use open::{io_err, sniff_with_length, Input, Reader};
pub use open::{sniff, Format};

use decode::Declared;

/// Reads a lat-long frame as linear RGB radiance (alpha is ignored).
///
/// # Errors
///
/// See [`read_header`] and [`read_frame_with_header`].
pub fn read_frame(path: &Path, options: &ReadOptions) -> Result<Probe> {
    read_frame_into(path, options, &mut NoSink)
}

/// Reads a lat-long frame from the bytes of an OpenEXR or .hdr file in memory, exactly as
/// [`read_frame`] reads the file; `name` stands for the file in messages.
///
/// ```
/// use probecut::io::frame::{read_frame_from_bytes, ReadOptions};
/// // A 4×2 Radiance file: a header, then flat (uncompressed) RGBE pixels of radiance 1.
/// let mut hdr = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 2 +X 4\n".to_vec();
/// hdr.extend([128u8, 128, 128, 129].repeat(8));
/// let frame = read_frame_from_bytes("sky.hdr".as_ref(), &hdr, &ReadOptions::default())?;
/// assert_eq!((frame.width(), frame.height()), (4, 2));
/// assert_eq!(frame.at(3, 1), [1.0, 1.0, 1.0]);
/// # Ok::<(), probecut::Error>(())
/// ```
///
/// # Errors
///
/// As [`read_frame`], with `name` for the file.
pub fn read_frame_from_bytes(name: &Path, bytes: &[u8], options: &ReadOptions) -> Result<Probe> {
    let input = Input::Bytes(name, bytes);
    let header = read_input_header(input, options)?;
    read_input(input, header, options, &mut NoSink)
}

/// Reads a lat-long frame from a stream holding an OpenEXR or .hdr file (a socket, a
/// pipe, an archive member), as [`read_frame_from_bytes`] does once it has the bytes;
/// `name` stands for the stream in messages. A stream longer than `options.max_memory`
/// is refused before it is held.
///
/// # Errors
///
/// A stream that cannot be read or is longer than the memory budget, and everything
/// [`read_frame`] refuses.
pub fn read_frame_from_reader(
    name: &Path,
    reader: impl Read,
    options: &ReadOptions,
) -> Result<Probe> {
    let mut bytes = Vec::new();
    reader
        .take(options.max_memory.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|source| io_err(name, source))?;
    if bytes.len() as u64 > options.max_memory {
        return Err(Error::Input {
            path: name.to_path_buf(),
            message: format!(
                "the stream is longer than the memory budget of {}",
                memory::human(options.max_memory)
            ),
        });
    }
    read_frame_from_bytes(name, &bytes, options)
}

/// Reads a frame and hands each of its rows to `sink` (see [`read_frame_with_header`]).
///
/// # Errors
///
/// See [`read_header`] and [`read_frame_with_header`].
pub fn read_frame_into(
    path: &Path,
    options: &ReadOptions,
    sink: &mut dyn RowSink,
) -> Result<Probe> {
    let header = read_header(path, options)?;
    read_frame_with_header(path, header, options, sink)
}

/// A frame's header, read and checked before any pixel is: its size, what it declares,
/// and the memory reading and cutting it will take.
pub struct Header<'a> {
    width: usize,
    height: usize,
    /// The mapping the frame is read with: `--mapping`, else the file's, else lat-long.
    mapping: Mapping,
    /// The luminance weights of its RGB (see [`Weights::resolve`]).
    luminance: [f64; 3],
    source: HeaderSource<'a>,
    /// Bytes the frame needs at most: decoded pixels, the lat-long it is resampled into
    /// (another mapping, or a yaw), and the cut's tables.
    pub memory: u64,
}

impl Header<'_> {
    /// The width of the lat-long the frame is cut as (after resampling another mapping).
    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    /// The height of the lat-long the frame is cut as.
    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// The mapping the frame is read with.
    #[must_use]
    pub fn mapping(&self) -> Mapping {
        self.mapping
    }

    /// The luminance weights of the frame's RGB that the cut decides by (Y = w·rgb).
    #[must_use]
    pub fn luminance(&self) -> [f64; 3] {
        self.luminance
    }
}

enum HeaderSource<'a> {
    Exr(Box<::exr::meta::MetaData>),
    Hdr(image::codecs::hdr::HdrDecoder<Reader<'a>>),
}

/// Reads a frame's header and refuses what cannot be read as it declares, or would not
/// fit: more pixels than `max_pixels`, more working memory than `max_memory`.
///
/// # Errors
///
/// A file that cannot be opened or recognised, a header that cannot be read, a cube map, a
/// data window other than the display window, a layer asked of a .hdr, more pixels than
/// `max_pixels`, more memory than `max_memory`, an EXR shorter than its chunks, a size
/// that is not a lat-long (or a square disc, for another mapping), or luminance weights
/// that cannot be determined.
pub fn read_header<'a>(path: &'a Path, options: &ReadOptions) -> Result<Header<'a>> {
    read_input_header(Input::File(path), options)
}

/// [`read_header`] of a file or of bytes.
fn read_input_header<'a>(input: Input<'a>, options: &ReadOptions) -> Result<Header<'a>> {
    let path = input.path();
    let (format, length) = sniff_with_length(input)?;
    if format == Format::Hdr && options.layer.is_some() {
        return Err(Error::NoLayers {
            path: path.to_path_buf(),
        });
    }
    let (width, height, declared, source, decoded) = match format {
        Format::Exr => {
            let (w, h, declared, meta, decoded) = exr::header(input, options, length)?;
            (w, h, declared, HeaderSource::Exr(Box::new(meta)), decoded)
        }
        Format::Hdr => {
            let (w, h, decoder, decoded) = hdr::header(input, options)?;
            (
                w,
                h,
                Declared::default(),
                HeaderSource::Hdr(decoder),
                decoded,
            )
        }
    };
    let mapping = options.mapping.or(declared.mapping).unwrap_or_default();
    let memory = estimate::working_memory(width, height, mapping, options.yaw_degrees, decoded);
    if memory > options.max_memory {
        return Err(Error::OverBudget {
            path: path.to_path_buf(),
            width,
            height,
            needed: memory::human(memory),
            budget: memory::human(options.max_memory),
        });
    }
    let luminance = options
        .weights
        .resolve(declared.primaries)
        .map_err(|message| Error::Luminance {
            path: path.to_path_buf(),
            message,
        })?;
    let shape_ok = match mapping {
        Mapping::Latlong => width >= 2 && width == 2 * height,
        Mapping::Angular | Mapping::Mirrorball => width >= 2 && width == height,
    };
    if !shape_ok {
        return Err(match mapping {
            Mapping::Latlong => Error::NotLatLong {
                path: path.to_path_buf(),
                width,
                height,
            },
            _ => Error::NotSquare {
                path: path.to_path_buf(),
                width,
                height,
                mapping: mapping.name(),
            },
        });
    }
    Ok(Header {
        width,
        height,
        mapping,
        luminance,
        source,
        memory,
    })
}

/// Reads a frame whose header [`read_header`] has read, handing each of its rows to `sink`,
/// top to bottom. Scanline EXR files stored in increasing line order stream each row to
/// the sink as soon as it is decoded (while it is in cache); other layouts, and frames that
/// are resampled (another mapping, or a yaw), hand the rows over once the lat-long is
/// complete.
///
/// # Errors
///
/// Pixels that cannot be decoded (truncated or corrupt data, a missing layer), or memory
/// that cannot be allocated.
pub fn read_frame_with_header(
    path: &Path,
    header: Header<'_>,
    options: &ReadOptions,
    sink: &mut dyn RowSink,
) -> Result<Probe> {
    read_input(Input::File(path), header, options, sink)
}

/// [`read_frame_with_header`] of a file or of bytes.
fn read_input(
    input: Input<'_>,
    header: Header<'_>,
    options: &ReadOptions,
    sink: &mut dyn RowSink,
) -> Result<Probe> {
    let path = input.path();
    let (mapping, luminance) = (header.mapping, header.luminance);
    let direct = mapping == Mapping::Latlong && options.yaw_degrees == 0.0;
    let mut none = NoSink;
    let decode_sink: &mut dyn RowSink = if direct { sink } else { &mut none };
    let mut probe = match header.source {
        HeaderSource::Exr(meta) => exr::read_exr(input, &meta, options, luminance, decode_sink)?,
        HeaderSource::Hdr(decoder) => {
            let mut p = hdr::read_hdr(path, decoder)?;
            decode_sink.begin(p.width, p.height, luminance);
            feed_rows(&mut p, 0, decode_sink);
            p
        }
    };
    probe.luminance = luminance;
    if (probe.width, probe.height) != (header.width, header.height) {
        return Err(Error::Input {
            path: path.to_path_buf(),
            message: format!(
                "the pixels decoded are {}×{}, its header declares {}×{}",
                probe.width, probe.height, header.width, header.height
            ),
        });
    }
    if direct {
        return Ok(probe);
    }
    // Negative samples would deposit negative energy: clean before resampling (the sink
    // cleans again, finding nothing).
    probe
        .rgb
        .iter_mut()
        .for_each(|p| *p = p.map(|c| if c.is_nan() || c > 0.0 { c } else { 0.0 }));
    let mut latlong = match mapping {
        Mapping::Latlong => probe.turned(options.yaw_degrees),
        disc => mapping::disc_to_latlong(&probe, disc, options.yaw_degrees),
    };
    sink.begin(latlong.width, latlong.height, luminance);
    feed_rows(&mut latlong, 0, sink);
    Ok(latlong)
}
