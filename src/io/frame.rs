//! Frame readers: OpenEXR (the `exr` crate, single-threaded per file so that frames can be
//! decoded in parallel) and Radiance .hdr (the `image` crate). Every reader checks the size a
//! header declares before it allocates anything.

use crate::colour::{Primaries, Weights};
use crate::error::{Error, Result};
use crate::io::memory;
use crate::mapping::{self, Mapping};
use crate::probe::{feed_rows, NoSink, Probe, RowSink};
use std::io::{BufRead, BufReader, Cursor, Read, Seek};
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
    /// [`Header::memory`]) would exceed this many bytes is refused before decoding.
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
struct Declared {
    mapping: Option<Mapping>,
    primaries: Option<Primaries>,
}

/// Where a frame's bytes come from: a file, or bytes in memory with a name for messages.
#[derive(Clone, Copy)]
enum Input<'a> {
    File(&'a Path),
    Bytes(&'a Path, &'a [u8]),
}

/// A seekable byte stream, boxed so that files and memory take one path.
trait ReadSeek: BufRead + Seek + Send {}
impl<T: BufRead + Seek + Send> ReadSeek for T {}
type Reader<'a> = Box<dyn ReadSeek + 'a>;

impl<'a> Input<'a> {
    /// The name errors give: the file's path, or the name the bytes were given.
    fn path(&self) -> &'a Path {
        match *self {
            Input::File(path) | Input::Bytes(path, _) => path,
        }
    }

    /// A buffered reader from the first byte, and the length in bytes.
    fn reader(&self) -> Result<(Reader<'a>, u64)> {
        match *self {
            Input::File(path) => {
                let (file, length) = open(path)?;
                Ok((Box::new(BufReader::new(file)), length))
            }
            Input::Bytes(_, bytes) => Ok((Box::new(Cursor::new(bytes)), bytes.len() as u64)),
        }
    }
}

/// File formats recognised by their first bytes (not by their name).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Exr,
    Hdr,
}

/// The format of a file from its magic number.
///
/// # Errors
///
/// A file that cannot be opened (missing, not a regular file, unreadable) or whose first
/// bytes are neither OpenEXR's nor Radiance's.
pub fn sniff(path: &Path) -> Result<Format> {
    sniff_with_length(Input::File(path)).map(|(format, _)| format)
}

/// [`sniff`], and the input's length in bytes.
fn sniff_with_length(input: Input<'_>) -> Result<(Format, u64)> {
    let path = input.path();
    let (mut file, length) = input.reader()?;
    let mut magic = [0u8; 4];
    let n = read_up_to(&mut file, &mut magic).map_err(|source| io_err(path, source))?;
    // Other images, said by name (PNG and JPEG hold no light a probe can give).
    let other = |what: &str| Error::Input {
        path: path.to_path_buf(),
        message: format!(
            "is a {what}; probecut reads OpenEXR and Radiance .hdr (convert it with e.g. \
             oiiotool, keeping its linear values)"
        ),
    };
    match &magic[..n] {
        [0x76, 0x2f, 0x31, 0x01] => Ok((Format::Exr, length)),
        [b'#', b'?', ..] => Ok((Format::Hdr, length)),
        [] => Err(Error::Input {
            path: path.to_path_buf(),
            message: "is empty (0 bytes)".into(),
        }),
        [0x89, b'P', b'N', b'G'] => Err(other("PNG image, not an HDR probe")),
        [0xff, 0xd8, 0xff, ..] => Err(other("JPEG image, not an HDR probe")),
        [b'I', b'I', 42, 0] | [b'M', b'M', 0, 42] => Err(other("TIFF image")),
        _ => Err(Error::UnknownFormat {
            path: path.to_path_buf(),
        }),
    }
}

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
    Exr(Box<exr::meta::MetaData>),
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
            let meta = exr::meta::MetaData::read_from_buffered(input.reader()?.0, false)
                .map_err(|e| exr_err(path, e))?;
            let declared = exr_declared(path, &meta, options)?;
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
            (w, h, declared, HeaderSource::Exr(Box::new(meta)), decoded)
        }
        Format::Hdr => {
            use image::ImageDecoder;
            let decoder = image::codecs::hdr::HdrDecoder::new(input.reader()?.0)
                .map_err(|e| hdr_err(path, e))?;
            let (w, h) = decoder.dimensions();
            check_size(path, w as usize, h as usize, options.max_pixels)?;
            // image decodes into a buffer of its own before the frame is filled.
            let decoded = w as u64 * h as u64 * memory::FRAME_BYTES_PER_PIXEL;
            let d = Declared::default();
            (
                w as usize,
                h as usize,
                d,
                HeaderSource::Hdr(decoder),
                decoded,
            )
        }
    };
    let mapping = options.mapping.or(declared.mapping).unwrap_or_default();
    let pixels = width as u64 * height as u64;
    let resampled = match mapping {
        Mapping::Latlong if options.yaw_degrees == 0.0 => 0,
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
    let memory = decoded
        + pixels * memory::FRAME_BYTES_PER_PIXEL
        + resampled
        + cut_pixels * memory::TABLE_BYTES_PER_PIXEL;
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
        HeaderSource::Exr(meta) => read_exr(input, &meta, options, luminance, decode_sink)?,
        HeaderSource::Hdr(decoder) => {
            let mut p = read_hdr(path, decoder)?;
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

/// The mapping and primaries an EXR's header declares, after refusing what cannot be read
/// as it says: an absurd size, a cube map, a data window other than the display window.
fn exr_declared(
    path: &Path,
    meta: &exr::meta::MetaData,
    options: &ReadOptions,
) -> Result<Declared> {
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

/// Opens a frame for reading, with its length. Only a regular file (or a link to one) is opened: a FIFO
/// would block until something writes to it, and a device or directory is no frame.
fn open(path: &Path) -> Result<(std::fs::File, u64)> {
    let meta = std::fs::metadata(path).map_err(|source| {
        if source.kind() != std::io::ErrorKind::NotFound {
            return io_err(path, source);
        }
        match std::fs::read_link(path) {
            Ok(target) => Error::Input {
                path: path.to_path_buf(),
                message: format!(
                    "is a dangling symbolic link (to {}, which does not exist)",
                    target.display()
                ),
            },
            Err(_) => Error::Missing {
                path: path.to_path_buf(),
            },
        }
    })?;
    if !meta.is_file() {
        let what = if meta.is_dir() {
            "a directory"
        } else {
            special_kind(&meta)
        };
        return Err(Error::Input {
            path: path.to_path_buf(),
            message: format!("is {what}, not a regular file; a frame must be a file"),
        });
    }
    let file = std::fs::File::open(path).map_err(|source| io_err(path, source))?;
    Ok((file, meta.len()))
}

#[cfg(unix)]
fn special_kind(meta: &std::fs::Metadata) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    let t = meta.file_type();
    if t.is_fifo() {
        "a FIFO (named pipe)"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_char_device() || t.is_block_device() {
        "a device"
    } else {
        "not a file"
    }
}

#[cfg(not(unix))]
fn special_kind(_: &std::fs::Metadata) -> &'static str {
    "not a file"
}

fn io_err(path: &Path, source: std::io::Error) -> Error {
    Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn read_up_to(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..])? {
            0 => break,
            k => n += k,
        }
    }
    Ok(n)
}

fn check_size(path: &Path, width: usize, height: usize, limit: u64) -> Result<()> {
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

fn exr_err(path: &Path, e: exr::error::Error) -> Error {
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
fn read_exr(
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

/// The probe of a decoded file's pixels; a count that does not fit its size is an error
/// of that file.
fn frame_of(path: &Path, width: usize, height: usize, rgb: Vec<[f32; 3]>) -> Result<Probe> {
    Probe::new(width, height, rgb).map_err(|e| Error::Input {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

fn hdr_err(path: &Path, e: image::ImageError) -> Error {
    Error::Decode {
        path: path.to_path_buf(),
        format: "Radiance HDR",
        message: e.to_string(),
        source: Some(Box::new(e)),
    }
}

/// Decodes a Radiance .hdr file whose header [`read_header`] has checked.
fn read_hdr(path: &Path, mut decoder: image::codecs::hdr::HdrDecoder<Reader<'_>>) -> Result<Probe> {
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
