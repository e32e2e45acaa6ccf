//! Opening a frame: a file (regular files only) or bytes in memory, and its format from its
//! first bytes.

use crate::error::{Error, Result};
use std::io::{BufRead, BufReader, Cursor, Read, Seek};
use std::path::Path;

/// Where a frame's bytes come from: a file, or bytes in memory with a name for messages.
#[derive(Clone, Copy)]
pub(super) enum Input<'a> {
    File(&'a Path),
    Bytes(&'a Path, &'a [u8]),
}

/// A seekable byte stream, boxed so that files and memory take one path.
pub(super) trait ReadSeek: BufRead + Seek + Send {}
impl<T: BufRead + Seek + Send> ReadSeek for T {}
pub(super) type Reader<'a> = Box<dyn ReadSeek + 'a>;

impl<'a> Input<'a> {
    /// The name errors give: the file's path, or the name the bytes were given.
    pub(super) fn path(&self) -> &'a Path {
        match *self {
            Input::File(path) | Input::Bytes(path, _) => path,
        }
    }

    /// A buffered reader from the first byte, and the length in bytes.
    pub(super) fn reader(&self) -> Result<(Reader<'a>, u64)> {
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
pub(super) fn sniff_with_length(input: Input<'_>) -> Result<(Format, u64)> {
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

/// Opens a frame for reading, with its length. Only a regular file (or a link to one) is opened: a FIFO
/// would block until something writes to it, and a device or directory is no frame.
pub(super) fn open(path: &Path) -> Result<(std::fs::File, u64)> {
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

pub(super) fn io_err(path: &Path, source: std::io::Error) -> Error {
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
