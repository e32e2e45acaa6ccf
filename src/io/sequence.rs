//! Frame sequences: a pattern with `####` or `%04d`, a directory, or explicit files, and an
//! optional frame range `A-B` or `A-B:step`.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// One frame of a sequence: its number and the file that should hold it (which may be
/// missing: the reader then reports it by number).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FrameSource {
    pub frame: i64,
    pub path: PathBuf,
}

/// Frames `first..=last`, every `step`-th.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameRange {
    pub first: i64,
    pub last: i64,
    pub step: i64,
}

impl FrameRange {
    /// Parses `A`, `A-B` or `A-B:step` (A ≤ B, step ≥ 1).
    pub fn parse(text: &str) -> Result<Self> {
        let bad = |why: &str| {
            Error::Sequence(format!(
                "--frames {text:?}: {why}; expected A-B or A-B:step, e.g. 1001-1100 or 1001-1100:2"
            ))
        };
        let (span, step) = match text.split_once(':') {
            Some((span, step)) => (
                span,
                step.trim()
                    .parse::<i64>()
                    .map_err(|_| bad("the step is not a whole number"))?,
            ),
            None => (text, 1),
        };
        let num = |s: &str| {
            s.trim()
                .parse::<i64>()
                .map_err(|_| bad("a frame number is not a whole number"))
        };
        // A leading '-' belongs to a negative first frame, not to the range.
        let (first, last) = match span.get(1..).and_then(|rest| rest.find('-')) {
            Some(i) => (num(&span[..i + 1])?, num(&span[i + 2..])?),
            None => {
                let n = num(span)?;
                (n, n)
            }
        };
        if step < 1 {
            return Err(bad("the step must be at least 1"));
        }
        if first > last {
            return Err(bad("the first frame is after the last"));
        }
        Ok(FrameRange { first, last, step })
    }

    pub fn contains(&self, frame: i64) -> bool {
        frame >= self.first && frame <= self.last && (frame - self.first) % self.step == 0
    }

    pub fn frames(&self) -> impl Iterator<Item = i64> {
        (self.first..=self.last).step_by(self.step as usize)
    }
}

/// A file-name pattern: `prefix` + frame number padded to `padding` digits + `suffix`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Pattern {
    pub dir: PathBuf,
    pub prefix: String,
    pub padding: usize,
    pub suffix: String,
}

impl Pattern {
    /// Parses `dir/name.####.exr` (padding = count of #) or `dir/name.%04d.exr`
    /// (`%d` = no padding). None if the file name holds no placeholder.
    pub fn parse(text: &str) -> Result<Option<Self>> {
        let path = Path::new(text);
        let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
            return Ok(None);
        };
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let bad = |why: &str| Error::Sequence(format!("pattern {text:?}: {why}"));
        if let Some(start) = name.find('#') {
            let padding = name[start..].chars().take_while(|&c| c == '#').count();
            let suffix = &name[start + padding..];
            if suffix.contains('#') {
                return Err(bad("it holds two runs of #; use one, e.g. probe.####.exr"));
            }
            return Ok(Some(Pattern {
                dir,
                prefix: name[..start].to_string(),
                padding,
                suffix: suffix.to_string(),
            }));
        }
        if let Some(start) = name.find('%') {
            let rest = &name[start + 1..];
            let Some(d) = rest.find('d') else {
                return Err(bad("a % placeholder must look like %04d or %d"));
            };
            let spec = &rest[..d];
            let padding = if spec.is_empty() {
                0
            } else if spec.starts_with('0') && spec.len() > 1 {
                spec[1..]
                    .parse::<usize>()
                    .map_err(|_| bad("a % placeholder must look like %04d or %d"))?
            } else {
                return Err(bad("a % placeholder must look like %04d or %d"));
            };
            return Ok(Some(Pattern {
                dir,
                prefix: name[..start].to_string(),
                padding,
                suffix: rest[d + 1..].to_string(),
            }));
        }
        Ok(None)
    }

    /// The file that holds `frame`.
    pub fn path(&self, frame: i64) -> PathBuf {
        let digits = if frame < 0 {
            format!("-{:0width$}", -frame, width = self.padding)
        } else {
            format!("{:0width$}", frame, width = self.padding)
        };
        self.dir
            .join(format!("{}{}{}", self.prefix, digits, self.suffix))
    }

    /// The frame number a file name stands for under this pattern, if it matches: the
    /// digits must be exactly `padding` long, or longer without a leading zero.
    pub fn frame_of(&self, name: &str) -> Option<i64> {
        let middle = name
            .strip_prefix(&self.prefix)?
            .strip_suffix(&self.suffix)?;
        let digits = middle.strip_prefix('-').unwrap_or(middle);
        if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        let exact = digits.len() == self.padding;
        let longer = digits.len() > self.padding && (!digits.starts_with('0') || digits == "0");
        if !(exact || longer) {
            return None;
        }
        middle.parse().ok()
    }

    /// The frames of this pattern present on disk, in frame order.
    pub fn scan(&self) -> Result<Vec<FrameSource>> {
        let entries = std::fs::read_dir(&self.dir).map_err(|source| Error::Io {
            path: self.dir.clone(),
            source,
        })?;
        let mut frames = Vec::new();
        for entry in entries.flatten() {
            if let Some(frame) = entry.file_name().to_str().and_then(|n| self.frame_of(n)) {
                frames.push(FrameSource {
                    frame,
                    path: self.path(frame),
                });
            }
        }
        frames.sort_by_key(|f| f.frame);
        frames.dedup_by_key(|f| f.frame);
        Ok(frames)
    }

    /// The pattern as the user would write it, e.g. `shot/probe.####.exr`.
    pub fn display(&self) -> String {
        let hashes = if self.padding == 0 {
            "%d".to_string()
        } else {
            "#".repeat(self.padding)
        };
        self.dir
            .join(format!("{}{}{}", self.prefix, hashes, self.suffix))
            .display()
            .to_string()
    }
}

/// The frames a command line names, in frame order.
///
/// - One pattern: every matching file on disk, or with `range` every frame of the range
///   (missing ones included, so they are reported by number).
/// - One directory: its .exr and .hdr files, which must form one numbered sequence.
/// - Files: numbered by the last run of digits in their names when every name has one and
///   the numbers differ (sorted by number), otherwise 0, 1, 2 … in the order given.
pub fn resolve(inputs: &[String], range: Option<FrameRange>) -> Result<Vec<FrameSource>> {
    let frames = match inputs {
        [] => {
            return Err(Error::Sequence(
                "no input: give a pattern, a directory or files".into(),
            ))
        }
        [one] => match Pattern::parse(one)? {
            Some(p) => from_pattern(&p, range)?,
            None if Path::new(one).is_dir() => {
                from_pattern(&directory_pattern(Path::new(one))?, range)?
            }
            None => from_files(inputs, range)?,
        },
        many => {
            for i in many {
                if Pattern::parse(i)?.is_some() || Path::new(i).is_dir() {
                    return Err(Error::Sequence(format!(
                        "{i:?}: a pattern or a directory must be the only input"
                    )));
                }
            }
            from_files(many, range)?
        }
    };
    if frames.is_empty() {
        let what = inputs.join(" ");
        return Err(Error::Sequence(match range {
            Some(r) => format!(
                "{what}: no frame in range {}-{}:{}",
                r.first, r.last, r.step
            ),
            None => format!("{what}: no frames found"),
        }));
    }
    Ok(frames)
}

fn from_pattern(p: &Pattern, range: Option<FrameRange>) -> Result<Vec<FrameSource>> {
    Ok(match range {
        Some(r) => r
            .frames()
            .map(|frame| FrameSource {
                frame,
                path: p.path(frame),
            })
            .collect(),
        None => p.scan()?,
    })
}

/// The one numbered sequence of .exr/.hdr files in a directory, as a pattern.
fn directory_pattern(dir: &Path) -> Result<Pattern> {
    let entries = std::fs::read_dir(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut names: Vec<String> = entries
        .flatten()
        .filter_map(|e| e.file_name().to_str().map(str::to_string))
        .filter(|n| {
            let lower = n.to_ascii_lowercase();
            lower.ends_with(".exr") || lower.ends_with(".hdr")
        })
        .collect();
    names.sort();
    let mut patterns: Vec<Pattern> = Vec::new();
    for name in &names {
        let Some((start, end)) = last_digit_run(name) else {
            return Err(Error::Sequence(format!(
                "{}: {name:?} has no frame number; give the files or a pattern instead",
                dir.display()
            )));
        };
        let p = Pattern {
            dir: dir.to_path_buf(),
            prefix: name[..start].to_string(),
            padding: end - start,
            suffix: name[end..].to_string(),
        };
        match patterns
            .iter_mut()
            .find(|q| q.prefix == p.prefix && q.suffix == p.suffix)
        {
            Some(q) => q.padding = q.padding.min(p.padding),
            None => patterns.push(p),
        }
    }
    match patterns.len() {
        0 => Err(Error::Sequence(format!(
            "{}: no .exr or .hdr files",
            dir.display()
        ))),
        1 => Ok(patterns.remove(0)),
        _ => Err(Error::Sequence(format!(
            "{}: holds several sequences ({}); give one as a pattern",
            dir.display(),
            patterns
                .iter()
                .map(Pattern::display)
                .collect::<Vec<_>>()
                .join(", ")
        ))),
    }
}

/// Byte range of the last run of ASCII digits in a file name's stem.
fn last_digit_run(name: &str) -> Option<(usize, usize)> {
    let stem_end = name.rfind('.').unwrap_or(name.len());
    let bytes = name.as_bytes();
    let end = (0..stem_end).rev().find(|&i| bytes[i].is_ascii_digit())? + 1;
    let start = (0..end)
        .rev()
        .take_while(|&i| bytes[i].is_ascii_digit())
        .last()?;
    Some((start, end))
}

fn from_files(files: &[String], range: Option<FrameRange>) -> Result<Vec<FrameSource>> {
    let numbers: Option<Vec<i64>> = files
        .iter()
        .map(|f| {
            let name = Path::new(f).file_name()?.to_str()?;
            let (s, e) = last_digit_run(name)?;
            name[s..e].parse().ok()
        })
        .collect();
    let distinct = numbers.as_ref().is_some_and(|n| {
        let mut sorted = n.clone();
        sorted.sort();
        sorted.windows(2).all(|w| w[0] != w[1])
    });
    let mut frames: Vec<FrameSource> = files
        .iter()
        .enumerate()
        .map(|(i, f)| FrameSource {
            frame: match (&numbers, distinct) {
                (Some(n), true) => n[i],
                _ => i as i64,
            },
            path: PathBuf::from(f),
        })
        .collect();
    frames.sort_by_key(|f| f.frame);
    if let Some(r) = range {
        frames.retain(|f| r.contains(f.frame));
    }
    Ok(frames)
}

/// Frame numbers between the first and last of `frames` that are absent, assuming the
/// sequence's step is the smallest gap between its frames.
pub fn gaps(frames: &[FrameSource]) -> Vec<i64> {
    let step = frames
        .windows(2)
        .map(|w| w[1].frame - w[0].frame)
        .min()
        .unwrap_or(1)
        .max(1);
    let mut missing = Vec::new();
    for w in frames.windows(2) {
        let mut f = w[0].frame + step;
        while f < w[1].frame {
            missing.push(f);
            f += step;
        }
    }
    missing
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges() {
        assert_eq!(
            FrameRange::parse("1001-1100").unwrap(),
            FrameRange {
                first: 1001,
                last: 1100,
                step: 1
            }
        );
        assert_eq!(
            FrameRange::parse("1-9:2")
                .unwrap()
                .frames()
                .collect::<Vec<_>>(),
            vec![1, 3, 5, 7, 9]
        );
        assert_eq!(FrameRange::parse("7").unwrap().frames().count(), 1);
        assert_eq!(
            FrameRange::parse("-5-5").unwrap(),
            FrameRange {
                first: -5,
                last: 5,
                step: 1
            }
        );
        for bad in ["", "a-b", "10-1", "1-5:0", "1-5:x"] {
            assert!(FrameRange::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn patterns() {
        let p = Pattern::parse("shot/probe.####.exr").unwrap().unwrap();
        assert_eq!(p.path(1001), PathBuf::from("shot/probe.1001.exr"));
        assert_eq!(p.path(7), PathBuf::from("shot/probe.0007.exr"));
        assert_eq!(p.frame_of("probe.0007.exr"), Some(7));
        assert_eq!(p.frame_of("probe.12345.exr"), Some(12345));
        assert_eq!(p.frame_of("probe.007.exr"), None);
        assert_eq!(p.frame_of("probe.00007.exr"), None);
        assert_eq!(p.frame_of("probe.abcd.exr"), None);
        let q = Pattern::parse("a_%04d.hdr").unwrap().unwrap();
        assert_eq!(q.path(12), PathBuf::from("./a_0012.hdr"));
        let r = Pattern::parse("a_%d.hdr").unwrap().unwrap();
        assert_eq!(r.path(12), PathBuf::from("./a_12.hdr"));
        assert!(Pattern::parse("a.##.#.exr").is_err());
        assert!(Pattern::parse("a%x.exr").is_err());
        assert_eq!(Pattern::parse("plain.exr").unwrap(), None);
    }

    #[test]
    fn digit_runs_and_gaps() {
        assert_eq!(last_digit_run("shot12.0042.exr"), Some((7, 11)));
        assert_eq!(last_digit_run("probe.exr"), None);
        let f = |n: &[i64]| {
            n.iter()
                .map(|&frame| FrameSource {
                    frame,
                    path: PathBuf::new(),
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(gaps(&f(&[1, 2, 3, 6])), vec![4, 5]);
        assert_eq!(gaps(&f(&[2, 4, 8])), vec![6]);
        assert!(gaps(&f(&[5])).is_empty());
    }
}
