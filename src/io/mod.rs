//! Everything that touches files: frame readers, sequence patterns, lights files.

pub mod exr_out;
pub mod frame;
pub mod lights_file;
pub mod lights_in;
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
    check_outputs(&[output], inputs)
}

/// [`check_output`] for several outputs (a residual image per frame): the inputs are
/// resolved once, and each directory is tried once.
///
/// # Errors
///
/// The first output that is one of the inputs, or whose directory cannot take a new file.
pub fn check_outputs<'a>(
    outputs: &[&Path],
    inputs: impl IntoIterator<Item = &'a Path>,
) -> Result<()> {
    let inputs: Vec<Known<'a>> = inputs.into_iter().map(Known::of).collect();
    let mut tried = std::collections::HashSet::new();
    for &output in outputs {
        check_not_an_input(output, &inputs)?;
        check_writable(output, &mut tried)?;
    }
    Ok(())
}

/// A file as an output is compared with it: its resolved path and (on Unix) its device
/// and inode.
struct Known<'a> {
    path: &'a Path,
    resolved: Option<std::path::PathBuf>,
    id: Option<(u64, u64)>,
}

impl<'a> Known<'a> {
    fn of(path: &'a Path) -> Self {
        #[cfg(unix)]
        let id = {
            use std::os::unix::fs::MetadataExt;
            std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
        };
        #[cfg(not(unix))]
        let id = None;
        Known {
            path,
            resolved: resolved(path),
            id,
        }
    }
}

/// The refusal of an existing output file `target` (`output` as given) that no one may
/// write: replacing it would undo what its owner asked for.
fn read_only(output: &Path, target: &Path) -> Option<Error> {
    let m = std::fs::metadata(target)
        .ok()
        .filter(std::fs::Metadata::is_file)?;
    m.permissions().readonly().then(|| Error::Output {
        path: output.to_path_buf(),
        message: "is read-only; make it writable (chmod u+w) or give another -o".into(),
    })
}

/// Refuses an output whose directory cannot take a new file, or an existing output that
/// is read-only. A directory already in `tried` took one.
fn check_writable(
    output: &Path,
    tried: &mut std::collections::HashSet<std::path::PathBuf>,
) -> Result<()> {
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
    if let Some(e) = read_only(output, &target) {
        return Err(e);
    }
    let dir = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if tried.contains(dir) {
        return Ok(());
    }
    let probe = dir.join(format!(".probecut-{}-check.tmp", std::process::id()));
    match std::fs::File::create_new(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            tried.insert(dir.to_path_buf());
            Ok(())
        }
        Err(source) => Err(Error::Write {
            path: output.to_path_buf(),
            source,
        }),
    }
}

fn check_not_an_input(output: &Path, inputs: &[Known<'_>]) -> Result<()> {
    let out = Known::of(output);
    if out.resolved.is_none() {
        return Ok(());
    }
    for input in inputs {
        let same_path = input.resolved.is_some() && input.resolved == out.resolved;
        let same_file = out.id.is_some() && input.id == out.id;
        if same_path || same_file {
            return Err(Error::Output {
                path: output.to_path_buf(),
                message: format!(
                    "is the input {}; writing it would replace the input (give another -o)",
                    input.path.display()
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
/// An existing output keeps its permissions; a read-only one is refused.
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
    if let Some(e) = read_only(path, path) {
        return Err(e);
    }
    // A replaced output keeps its mode (a 0600 file stays 0600).
    let mode = std::fs::metadata(path)
        .ok()
        .filter(std::fs::Metadata::is_file)
        .map(|m| m.permissions());
    remove_stale_temporaries(dir);
    let tmp = dir.join(format!(
        ".{name}.probecut-{}-{}-{}.tmp",
        run_tag(),
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| -> std::io::Result<()> {
        let file = std::fs::File::create_new(&tmp)?;
        let mut buf = std::io::BufWriter::new(file);
        write(&mut buf)?;
        let file = buf.into_inner().map_err(|e| e.into_error())?;
        if let Some(mode) = mode {
            file.set_permissions(mode)?;
        }
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(err)
}

/// What names this machine's and PID namespace's temporary files: 16 hex digits of a hash
/// of the host name and the PID namespace (`/proc/self/ns/pid`), so that a run elsewhere
/// (another farm node on a shared directory, another container) never takes them for its
/// own.
#[must_use]
pub fn run_tag() -> String {
    static TAG: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    TAG.get_or_init(|| {
        let mut id = String::new();
        #[cfg(unix)]
        {
            let mut host = [0u8; 256];
            // SAFETY: the buffer is valid for its length; gethostname NUL-terminates
            // within it or truncates.
            if unsafe { libc::gethostname(host.as_mut_ptr().cast(), host.len()) } == 0 {
                let end = host.iter().position(|&b| b == 0).unwrap_or(host.len());
                id.push_str(&String::from_utf8_lossy(&host[..end]));
            }
        }
        if let Ok(ns) = std::fs::read_link("/proc/self/ns/pid") {
            id.push('/');
            id.push_str(&ns.to_string_lossy());
        }
        // FNV-1a, 64 bits: stable across versions and builds.
        let hash = id.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
        });
        format!("{hash:016x}")
    })
    .clone()
}

/// A temporary file of another machine or PID namespace (or of a version before the tag)
/// is removed only once it is this old: its writer cannot be asked whether it runs, and
/// a temporary lives only while one output is written, which takes seconds.
pub const FOREIGN_TEMPORARY_AGE: std::time::Duration = std::time::Duration::from_secs(3600);

/// Removes the temporary files killed runs left in `dir`, those named
/// `.NAME.probecut-TAG-PID-K.tmp`: with this run's [`run_tag`], when process PID no longer
/// runs (on Unix; elsewhere none is); with another tag (or none: `.NAME.probecut-PID-K.tmp`
/// of earlier versions), when older than [`FOREIGN_TEMPORARY_AGE`]. Each directory is
/// looked at once per run, so writing many outputs into one directory (a picture per
/// frame) does not list it again for each.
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
    let tag = run_tag();
    for entry in entries.flatten() {
        let file = entry.file_name();
        let Some(temporary) = file.to_str().and_then(parse_temporary) else {
            continue;
        };
        let stale = match temporary {
            (Some(t), pid) if t == tag => pid != std::process::id() && !process_runs(pid),
            _ => entry
                .metadata()
                .and_then(|m| m.modified())
                .ok()
                .and_then(|t| t.elapsed().ok())
                .is_some_and(|age| age >= FOREIGN_TEMPORARY_AGE),
        };
        if stale {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// (tag, PID) of a temporary file's name: `.NAME.probecut-TAG-PID-K.tmp`, or `.NAME.probecut-
/// PID-K.tmp` (no tag) from earlier versions. None for any other name.
fn parse_temporary(file: &str) -> Option<(Option<&str>, u32)> {
    let (rest, k) = file.strip_suffix(".tmp")?.rsplit_once('-')?;
    k.parse::<u64>().ok()?;
    let (rest, pid) = rest.rsplit_once('-')?;
    let pid = pid.parse::<u32>().ok()?;
    if rest.ends_with(".probecut") {
        return Some((None, pid));
    }
    let (head, tag) = rest.rsplit_once('-')?;
    (head.ends_with(".probecut") && tag.len() == 16 && tag.bytes().all(|b| b.is_ascii_hexdigit()))
        .then_some((Some(tag), pid))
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
