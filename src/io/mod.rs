//! Everything that touches files: frame readers, sequence patterns, lights files.

pub mod frame;
pub mod lights_file;
pub mod memory;
pub mod sequence;
pub mod usda;

use crate::error::{Error, Result};
use std::io::Write;
use std::path::Path;

/// The file `path` names, as far as it can be told without creating it: its canonical path
/// when it exists, else its canonical directory joined with its name.
fn resolved(path: &Path) -> Option<std::path::PathBuf> {
    if let Ok(p) = path.canonicalize() {
        return Some(p);
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    Some(dir.canonicalize().ok()?.join(path.file_name()?))
}

/// Refuses an output that is one of the inputs: the same canonical path (through any
/// symlink or `..`), or, on Unix, the same file by device and inode (a hard link). Writing
/// it would replace the input with the output.
pub fn check_output_is_not_an_input<'a>(
    output: &Path,
    inputs: impl IntoIterator<Item = &'a Path>,
) -> Result<()> {
    let Some(out) = resolved(output) else {
        return Ok(());
    };
    #[cfg(unix)]
    let out_id = {
        use std::os::unix::fs::MetadataExt;
        std::fs::metadata(&out).ok().map(|m| (m.dev(), m.ino()))
    };
    for input in inputs {
        let same_path = resolved(input).is_some_and(|p| p == out);
        #[cfg(unix)]
        let same_file = {
            use std::os::unix::fs::MetadataExt;
            out_id.is_some() && std::fs::metadata(input).ok().map(|m| (m.dev(), m.ino())) == out_id
        };
        #[cfg(not(unix))]
        let same_file = false;
        if same_path || same_file {
            return Err(Error::Output {
                path: output.to_path_buf(),
                message: format!(
                    "is the input {}; writing it would replace the input (give another -o)",
                    input.display()
                ),
            });
        }
    }
    Ok(())
}

/// Writes `path` atomically: the bytes go to a new temporary file beside it, which is
/// flushed to disk and renamed over `path` only once complete, so a killed run never
/// leaves a half-written file. On any error the temporary file is removed.
///
/// What is not a regular file is written as it is: `-` is stdout; an existing device or
/// FIFO (`/dev/null`, `/dev/stdout`, a pipe) is opened and written directly, never
/// replaced; a symlink is followed and its target replaced atomically, so the link stays.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let err = |source| Error::Write {
        path: path.to_path_buf(),
        source,
    };
    if path.as_os_str() == "-" {
        let stdout = std::io::stdout();
        let mut lock = stdout.lock();
        return write(&mut lock).and_then(|()| lock.flush()).map_err(err);
    }
    let target;
    let path = match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => {
            target = path.canonicalize().map_err(err)?;
            target.as_path()
        }
        _ => path,
    };
    if std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir()) {
        let mut file = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(err)?;
        return write(&mut file).and_then(|()| file.flush()).map_err(err);
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(
        ".{name}.probecut-{}-{}.tmp",
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| -> std::io::Result<()> {
        let file = std::fs::File::create_new(&tmp)?;
        let mut buf = std::io::BufWriter::new(file);
        write(&mut buf)?;
        let file = buf.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(err)
}

/// Reads a JSON file of type `T` whose `format` field (given by `format_of`) must be one of
/// `expected`; `what` names the kind of file in the error ("lights file", "report").
pub fn load_json<T: serde::de::DeserializeOwned>(
    path: &Path,
    what: &str,
    expected: &[&str],
    format_of: impl Fn(&T) -> &str,
) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let value: T = serde_json::from_str(&text).map_err(|e| Error::Input {
        path: path.to_path_buf(),
        message: format!("not a probecut {what}: {e}"),
    })?;
    let found = format_of(&value);
    if !expected.contains(&found) {
        return Err(Error::Input {
            path: path.to_path_buf(),
            message: format!("format is {found:?}, expected {:?}", expected[0]),
        });
    }
    Ok(value)
}
