//! Everything that touches files: frame readers, sequence patterns, lights files.

pub mod exr_out;
pub mod frame;
pub mod lights_file;
pub mod memory;
pub mod output;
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

/// Checks an output before any work is done: it must not be one of the inputs (the same
/// canonical path through any symlink or `..`, or on Unix the same file by device and
/// inode, a hard link), since writing it would replace the input; and its directory must
/// take a new file (tried with an empty one, removed at once). `-`, devices and FIFOs are
/// written as they are and need no new file.
///
/// # Errors
///
/// The output is one of the inputs, or its directory cannot take a new file.
pub fn check_output<'a>(output: &Path, inputs: impl IntoIterator<Item = &'a Path>) -> Result<()> {
    check_not_an_input(output, inputs)?;
    check_writable(output)
}

/// Refuses an output whose directory cannot take a new file.
fn check_writable(output: &Path) -> Result<()> {
    if output.as_os_str() == "-"
        || std::fs::metadata(output).is_ok_and(|m| !m.is_file() && !m.is_dir())
    {
        return Ok(());
    }
    let target = std::fs::canonicalize(output).unwrap_or_else(|_| output.to_path_buf());
    if target.is_dir() {
        return Err(Error::Output {
            path: output.to_path_buf(),
            message: "is a directory; give a file name".into(),
        });
    }
    let dir = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let probe = dir.join(format!(".probecut-{}-check.tmp", std::process::id()));
    match std::fs::File::create_new(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(source) => Err(Error::Write {
            path: output.to_path_buf(),
            source,
        }),
    }
}

fn check_not_an_input<'a>(output: &Path, inputs: impl IntoIterator<Item = &'a Path>) -> Result<()> {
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
///
/// # Errors
///
/// The temporary file cannot be created, written, synced or renamed (it is removed), or a
/// device or FIFO cannot be opened.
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
    remove_stale_temporaries(dir);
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

/// Removes the temporary files killed runs left in `dir`: those named
/// `.NAME.probecut-PID-K.tmp` whose process no longer runs (on Unix; elsewhere none is
/// touched). Each directory is looked at once per run, so writing many outputs into one
/// directory (a picture per frame) does not list it again for each.
fn remove_stale_temporaries(dir: &Path) {
    static SEEN: std::sync::Mutex<Vec<std::path::PathBuf>> = std::sync::Mutex::new(Vec::new());
    {
        let mut seen = SEEN.lock().unwrap_or_else(|e| e.into_inner());
        if seen.iter().any(|d| d == dir) {
            return;
        }
        seen.push(dir.to_path_buf());
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let file = entry.file_name();
        let pid = file
            .to_str()
            .and_then(|f| f.strip_suffix(".tmp"))
            .and_then(|f| f.rsplit_once('-'))
            .and_then(|(rest, _)| rest.rsplit_once('-'))
            .filter(|(head, _)| head.ends_with(".probecut"))
            .and_then(|(_, pid)| pid.parse::<u32>().ok());
        if pid.is_some_and(|pid| pid != std::process::id() && !process_runs(pid)) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

#[cfg(unix)]
fn process_runs(pid: u32) -> bool {
    let Ok(pid) = libc::pid_t::try_from(pid) else {
        return true;
    };
    // SAFETY: signal 0 only asks whether the process exists; nothing is sent.
    let r = unsafe { libc::kill(pid, 0) };
    r == 0 || std::io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
}

#[cfg(not(unix))]
fn process_runs(_pid: u32) -> bool {
    true
}

/// Reads a JSON file of type `T` whose `format` field must be one of
/// `expected`; `what` names the kind of file in the error ("lights file", "report").
///
/// # Errors
///
/// A file that cannot be read, is not JSON, has no `format` or another one (named, with the
/// kind of file it is), or does not match the schema.
pub fn load_json<T: serde::de::DeserializeOwned>(
    path: &Path,
    what: &str,
    expected: &[&str],
) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let refuse = |message: String| Error::Input {
        path: path.to_path_buf(),
        message,
    };
    let json: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| refuse(format!("not a probecut {what}: not JSON ({e})")))?;
    // The format is looked at first, so a file of another kind is named as such.
    match json.get("format").and_then(|f| f.as_str()) {
        Some(found) if !expected.contains(&found) => {
            let kind = if found.starts_with("probecut.report") {
                "a probecut report"
            } else if found.starts_with("probecut.lights") {
                "a probecut lights file"
            } else {
                "of another kind"
            };
            return Err(refuse(format!(
                "its format is {found:?}, {kind}; a {what} ({:?}) is needed here",
                expected[0]
            )));
        }
        Some(_) => {}
        None => {
            return Err(refuse(format!(
                "not a probecut {what}: it has no \"format\" field"
            )))
        }
    }
    let value: T = serde_json::from_value(json)
        .map_err(|e| refuse(format!("not a valid probecut {what}: {e}")))?;
    Ok(value)
}
