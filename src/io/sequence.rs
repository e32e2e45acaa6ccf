//! Frame sequences: a pattern (`####`, `@@@@`, `%04d`, `$F4`), a directory, or explicit
//! files, and an optional `--frames` list (`A-B`, `A-B:S`, `A-BxS`, comma-separated).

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
pub struct Span {
    first: i64,
    last: i64,
    /// At least 1 ([`Span::new`] checks it), so nothing divides by 0.
    step: i64,
}

impl Span {
    /// The frames first, first + step, … up to last; None unless first ≤ last and step ≥ 1.
    #[must_use]
    pub fn new(first: i64, last: i64, step: i64) -> Option<Self> {
        (first <= last && step >= 1).then_some(Span { first, last, step })
    }

    /// The first frame.
    #[must_use]
    pub fn first(&self) -> i64 {
        self.first
    }

    /// The last frame named (the last the step reaches is at or before it).
    #[must_use]
    pub fn last(&self) -> i64 {
        self.last
    }

    /// Every how many frames.
    #[must_use]
    pub fn step(&self) -> i64 {
        self.step
    }

    fn contains(&self, frame: i64) -> bool {
        frame >= self.first
            && frame <= self.last
            && (frame as i128 - self.first as i128) % self.step as i128 == 0
    }

    /// How many frames the span holds.
    fn len(&self) -> u128 {
        ((self.last as i128 - self.first as i128) / self.step as i128 + 1) as u128
    }
}

/// The frames a `--frames` list names: comma-separated spans `A`, `A-B`, `A-B:S` or
/// `A-BxS` (every S-th frame from A to B), any of them negative (`-10--1`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FrameSet {
    spans: Vec<Span>,
}

/// The most frames `--frames` may name: more than a day of footage at 100 fps; beyond it a
/// list is surely a typo, and expanding it would only exhaust memory.
pub const MAX_FRAMES: u128 = 10_000_000;

impl FrameSet {
    /// The frames first to last, each one (empty when first > last).
    #[must_use]
    pub fn range(first: i64, last: i64) -> Self {
        FrameSet {
            spans: Span::new(first, last, 1).into_iter().collect(),
        }
    }

    /// The spans, in the order given.
    #[must_use]
    pub fn spans(&self) -> &[Span] {
        &self.spans
    }

    /// Parses a comma-separated list of `A`, `A-B`, `A-B:S` and `A-BxS` (A ≤ B, S ≥ 1).
    /// `A:B` is refused (':' introduces a step), never read as the single frame A.
    ///
    /// # Errors
    ///
    /// A part that is not A, A-B, A-B:S or A-BxS with A ≤ B and S ≥ 1, or a list naming
    /// more than [`MAX_FRAMES`] frames.
    pub fn parse(text: &str) -> Result<Self> {
        let bad = |part: &str, why: &str| {
            Error::Sequence(format!(
                "frame range {text:?}: {part:?} {why}; expected A-B, A-B:step or A-Bxstep, \
                 comma-separated, e.g. 1001-1100, 1001-1100x2 or 1-10,20,30-40:5"
            ))
        };
        let mut spans = Vec::new();
        for part in text.split(',') {
            let part = part.trim();
            let (span, step) = match part.split_once([':', 'x']) {
                Some((span, step)) => {
                    let step: i64 = step
                        .trim()
                        .parse()
                        .map_err(|_| bad(part, "has a step that is not a whole number"))?;
                    (span, Some(step))
                }
                None => (part, None),
            };
            let num = |s: &str| {
                s.trim()
                    .parse::<i64>()
                    .map_err(|_| bad(part, "holds something that is not a frame number"))
            };
            // A leading '-' belongs to a negative first frame, not to the range.
            let (first, last) = match span.get(1..).and_then(|rest| rest.find('-')) {
                Some(i) => (num(&span[..i + 1])?, num(&span[i + 2..])?),
                None => {
                    if step.is_some() && part.contains(':') {
                        return Err(bad(
                            part,
                            "is not a range: write the frames from A to B as A-B (':' gives \
                             a step, as in A-B:2)",
                        ));
                    }
                    let n = num(span)?;
                    (n, n)
                }
            };
            let step = step.unwrap_or(1);
            if step < 1 {
                return Err(bad(part, "has a step below 1"));
            }
            if first > last {
                return Err(bad(part, "starts after it ends"));
            }
            spans.push(Span { first, last, step });
        }
        let set = FrameSet { spans };
        if set.distinct_up_to(MAX_FRAMES) > MAX_FRAMES {
            let count: u128 = set.spans.iter().map(Span::len).sum();
            return Err(Error::Sequence(format!(
                "frame range {text:?} names more than the {MAX_FRAMES} frames probecut reads in \
                 one run ({count} with repeats); cut a long shot in chunks"
            )));
        }
        Ok(set)
    }

    #[must_use]
    pub fn contains(&self, frame: i64) -> bool {
        self.spans.iter().any(|s| s.contains(frame))
    }

    /// Every frame named, in increasing order, each once.
    #[must_use]
    pub fn frames(&self) -> Vec<i64> {
        self.iter().collect()
    }

    /// Every frame named, in increasing order, each once, produced lazily: a merge of the
    /// spans, each of which is already in order, through a heap of each span's next frame
    /// (log of the spans per frame: 4000 spans took 190 s when each frame scanned them all).
    pub fn iter(&self) -> impl Iterator<Item = i64> + '_ {
        use std::cmp::Reverse;
        let mut next: std::collections::BinaryHeap<Reverse<(i64, usize)>> = self
            .spans
            .iter()
            .enumerate()
            .map(|(i, s)| Reverse((s.first, i)))
            .collect();
        std::iter::from_fn(move || {
            let Reverse((least, _)) = *next.peek()?;
            while let Some(&Reverse((frame, i))) = next.peek() {
                if frame != least {
                    break;
                }
                next.pop();
                let s = &self.spans[i];
                if let Some(f) = frame.checked_add(s.step).filter(|&f| f <= s.last) {
                    next.push(Reverse((f, i)));
                }
            }
            Some(least)
        })
    }

    /// How many distinct frames the set names, counted up to `most` + 1 (spans may
    /// overlap: 1-6000000,1-6000000 names 6000000).
    fn distinct_up_to(&self, most: u128) -> u128 {
        let sum: u128 = self.spans.iter().map(Span::len).sum();
        if sum <= most {
            // Overlaps only lower the count, which is already within the bound.
            return sum;
        }
        self.iter()
            .take(usize::try_from(most + 1).unwrap_or(usize::MAX))
            .count() as u128
    }
}

/// The frames a range names that have no file: how many, and the first few.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Missing {
    pub count: u64,
    /// The first [`Missing::SHOWN`] missing frames, in order.
    pub first: Vec<i64>,
}

impl Missing {
    /// How many missing frame numbers are kept to be shown.
    pub const SHOWN: usize = 10;

    fn add(&mut self, frame: i64) {
        self.count += 1;
        if self.first.len() < Self::SHOWN {
            self.first.push(frame);
        }
    }

    /// True when no frame is missing (the lights file then leaves the field out).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// The missing frames of two disjoint ranges together.
    #[must_use]
    pub fn join(&self, other: &Missing) -> Missing {
        let mut first: Vec<i64> = self.first.iter().chain(&other.first).copied().collect();
        first.sort_unstable();
        first.truncate(Self::SHOWN);
        Missing {
            count: self.count + other.count,
            first,
        }
    }
}

impl std::fmt::Display for Missing {
    /// `3 frames (1003, 1007, 1008)` or `999997 frames (1, 2, …, 10 and 999987 more)`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let shown: Vec<String> = self.first.iter().map(i64::to_string).collect();
        let more = self.count.saturating_sub(self.first.len() as u64);
        let noun = if self.count == 1 { "frame" } else { "frames" };
        write!(f, "{} {noun} ({}", self.count, shown.join(", "))?;
        if more > 0 {
            write!(f, " and {more} more")?;
        }
        write!(f, ")")
    }
}

/// The frames a command line names: those with a file, and those a range names that have
/// none.
#[derive(Debug, Clone, Default)]
pub struct Resolved {
    pub frames: Vec<FrameSource>,
    pub missing: Missing,
}

impl std::fmt::Display for FrameSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (i, s) in self.spans.iter().enumerate() {
            let sep = if i == 0 { "" } else { "," };
            match (s.first == s.last, s.step) {
                (true, _) => write!(f, "{sep}{}", s.first)?,
                (false, 1) => write!(f, "{sep}{}-{}", s.first, s.last)?,
                (false, k) => write!(f, "{sep}{}-{}x{k}", s.first, s.last)?,
            }
        }
        Ok(())
    }
}

/// A file-name pattern: `prefix` + frame number padded to `padding` characters + `suffix`.
/// Padding follows printf's `%0Nd`: the width counts a minus sign, so frame −2 under a
/// padding of 4 is `-002`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Pattern {
    pub dir: PathBuf,
    pub prefix: String,
    pub padding: usize,
    pub suffix: String,
}

/// The widest padding a pattern may ask for.
pub const MAX_PADDING: usize = 32;

/// What [`placeholder`] says of a name with two kinds of placeholder.
const TWO_KINDS: &str =
    "it holds two kinds of frame placeholder (#### or @@@@, $F, %04d); use one, e.g. probe.####.exr";

/// The placeholder of a file name: (start, length in bytes, padding), if any.
fn placeholder(name: &str) -> std::result::Result<Option<(usize, usize, usize)>, &'static str> {
    let run = |c: char| {
        let start = name.find(c)?;
        let len = name[start..].chars().take_while(|&d| d == c).count();
        Some((start, len, len))
    };
    // Two kinds of placeholder in one name (sun.####.%04d.exr) are refused.
    if ["#", "@", "$F", "%"]
        .iter()
        .filter(|k| name.contains(*k))
        .count()
        > 1
    {
        return Err(TWO_KINDS);
    }
    // `####` (Nuke, Houdini's output names) and `@@@@` (Katana, Clarisse): one per digit.
    for c in ['#', '@'] {
        if let Some(found @ (start, len, _)) = run(c) {
            if name[start + len..].contains(c) {
                return Err("it holds two runs of the placeholder; use one, e.g. probe.####.exr");
            }
            return Ok(Some(found));
        }
    }
    // `$F4` / `$F` (Houdini): padded to the digit after F, or not at all.
    if let Some(start) = name.find("$F") {
        let digits = name[start + 2..]
            .bytes()
            .take_while(u8::is_ascii_digit)
            .count();
        let padding = match digits {
            0 => 0,
            _ => name[start + 2..start + 2 + digits]
                .parse()
                .map_err(|_| "$F must be followed by a padding such as $F4")?,
        };
        return Ok(Some((start, 2 + digits, padding)));
    }
    // `%04d` / `%d` (printf).
    if let Some(start) = name.find('%') {
        const BAD: &str = "a % placeholder must look like %04d or %d";
        let rest = &name[start + 1..];
        let d = rest.find('d').ok_or(BAD)?;
        let spec = &rest[..d];
        let padding = if spec.is_empty() {
            0
        } else if spec.starts_with('0') && spec.len() > 1 {
            spec[1..].parse::<usize>().map_err(|_| BAD)?
        } else {
            return Err(BAD);
        };
        return Ok(Some((start, d + 2, padding)));
    }
    Ok(None)
}

impl Pattern {
    /// Parses `dir/name.####.exr`, `name.@@@@.exr` (padding = count of # or @),
    /// `name.%04d.exr`, `name.$F4.exr` (`%d`, `$F` = no padding). None if the file name
    /// holds no placeholder.
    ///
    /// # Errors
    ///
    /// Two runs of a placeholder, a malformed `%` or `$F`, or a padding above
    /// [`MAX_PADDING`].
    pub fn parse(text: &str) -> Result<Option<Self>> {
        let path = Path::new(text);
        let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
            return Ok(None);
        };
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let found =
            placeholder(name).map_err(|why| Error::Sequence(format!("pattern {text:?}: {why}")))?;
        if let Some((_, _, padding)) = found {
            if padding > MAX_PADDING {
                return Err(Error::Sequence(format!(
                    "pattern {text:?}: a frame number padded to {padding} digits; the most is \
                     {MAX_PADDING} (a 64-bit frame number has at most 19)"
                )));
            }
        }
        Ok(found.map(|(start, len, padding)| Pattern {
            dir,
            prefix: name[..start].to_string(),
            padding,
            suffix: name[start + len..].to_string(),
        }))
    }

    /// The file that holds `frame`.
    #[must_use]
    pub fn path(&self, frame: i64) -> PathBuf {
        self.dir.join(format!(
            "{}{:0width$}{}",
            self.prefix,
            frame,
            self.suffix,
            width = self.padding
        ))
    }

    /// The frame number a file name stands for under this pattern, if it matches: the
    /// number (with its sign) must be exactly `padding` long, or longer without a leading
    /// zero; so it is the name [`Pattern::path`] gives that frame.
    #[must_use]
    pub fn frame_of(&self, name: &str) -> Option<i64> {
        let middle = name
            .strip_prefix(&self.prefix)?
            .strip_suffix(&self.suffix)?;
        let digits = middle.strip_prefix('-').unwrap_or(middle);
        if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        let frame: i64 = middle.parse().ok()?;
        (self.path(frame).file_name()?.to_str()? == name).then_some(frame)
    }

    /// The frames of this pattern present on disk, in frame order.
    ///
    /// # Errors
    ///
    /// The directory cannot be read.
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
    #[must_use]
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
/// The frames a warm-up of `k` frames cuts before frame `first`: those the inputs name
/// with numbers `first − k` to `first − 1` that have a file (explicit files name only
/// themselves, so a warm-up needs a pattern or a directory). A `k` above a million is a
/// million.
#[must_use]
pub fn warmup_frames(inputs: &[String], first: i64, k: usize) -> Vec<FrameSource> {
    if k == 0 {
        return Vec::new();
    }
    let k = i64::try_from(k).unwrap_or(i64::MAX).min(1_000_000);
    let before = FrameSet::range(first.saturating_sub(k), first.saturating_sub(1));
    resolve(inputs, Some(&before))
        .map(|r| r.frames)
        .unwrap_or_default()
}

/// - One pattern: every matching file on disk, or with `range` those of the range's frames
///   that have a file; the others are counted in [`Resolved::missing`], never expanded, so
///   a wide range costs only the files that exist.
/// - One directory: its .exr and .hdr files, which must form one numbered sequence.
/// - Files: numbered by the last run of digits in their names when every name has one and
///   the numbers differ (sorted by number), otherwise 0, 1, 2 … in the order given.
///
/// # Errors
///
/// No input, a pattern or directory among several inputs, a pattern that matches nothing
/// (the message lists what the directory holds), a directory of several sequences, or a
/// range none of whose frames has a file.
pub fn resolve(inputs: &[String], range: Option<&FrameSet>) -> Result<Resolved> {
    let resolved = match inputs {
        [] => {
            return Err(Error::Sequence(
                "no input: give a pattern, a directory or files".into(),
            ))
        }
        // An existing file is that file, whatever its name holds ('probe #1.exr').
        [one] if Path::new(one).is_file() => from_files(inputs, range)?,
        [one] => match Pattern::parse(one)? {
            Some(p) => from_pattern(&p, range)?,
            None if Path::new(one).is_dir() => {
                from_pattern(&directory_pattern(Path::new(one))?, range)?
            }
            None => from_files(inputs, range)?,
        },
        many => {
            for i in many.iter().filter(|i| !Path::new(i.as_str()).is_file()) {
                if Pattern::parse(i)?.is_some() || Path::new(i).is_dir() {
                    return Err(Error::Sequence(format!(
                        "{i:?}: a pattern or a directory must be the only input"
                    )));
                }
            }
            from_files(many, range)?
        }
    };
    if resolved.frames.is_empty() {
        let what = inputs.join(" ");
        return Err(Error::Sequence(match range {
            Some(r) if resolved.missing.count > 0 => format!(
                "{what}: none of the frames of {r} has a file ({} missing)",
                resolved.missing
            ),
            Some(r) => format!("{what}: no frame in the range {r}"),
            None => format!("{what}: no frames found"),
        }));
    }
    Ok(resolved)
}

fn from_pattern(p: &Pattern, range: Option<&FrameSet>) -> Result<Resolved> {
    if !p.dir.is_dir() {
        return Err(Error::Sequence(format!(
            "pattern {}: the directory {} does not exist",
            p.display(),
            p.dir.display()
        )));
    }
    let on_disk = p.scan()?;
    if on_disk.is_empty() {
        return Err(Error::Sequence(format!(
            "pattern {} matches no file in {}; it holds {}",
            p.display(),
            p.dir.display(),
            summary(&p.dir)
        )));
    }
    Ok(within(on_disk, range))
}

/// The frames of `found` (in frame order) that `range` names, and the range's frames that
/// none of them is (missing); all of `found` without a range.
fn within(found: Vec<FrameSource>, range: Option<&FrameSet>) -> Resolved {
    let Some(range) = range else {
        return Resolved {
            frames: found,
            missing: Missing::default(),
        };
    };
    // Both are in frame order: walk them together.
    let mut resolved = Resolved::default();
    let mut found = found.into_iter().peekable();
    for frame in range.iter() {
        while found.next_if(|f| f.frame < frame).is_some() {}
        match found.next_if(|f| f.frame == frame) {
            Some(f) => resolved.frames.push(f),
            None => resolved.missing.add(frame),
        }
    }
    resolved
}

/// What a directory holds, for an error message: its numbered sequences as patterns with
/// their frame counts, then other files, at most eight entries.
fn summary(dir: &Path) -> String {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return "nothing readable".into();
    };
    let mut names: Vec<String> = entries
        .flatten()
        .filter_map(|e| e.file_name().to_str().map(str::to_string))
        .filter(|n| !n.starts_with('.'))
        .collect();
    names.sort();
    let mut groups: Vec<(String, usize)> = Vec::new();
    for name in &names {
        let key = match signed_digit_run(name) {
            Some((start, end)) => format!(
                "{}{}{}",
                &name[..start],
                "#".repeat(end - start),
                &name[end..]
            ),
            None => name.clone(),
        };
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, n)) => *n += 1,
            None => groups.push((key, 1)),
        }
    }
    if groups.is_empty() {
        return "no files".into();
    }
    let shown: Vec<String> = groups
        .iter()
        .take(8)
        .map(|(k, n)| match n {
            1 => k.clone(),
            _ => format!("{k} ({n} files)"),
        })
        .collect();
    let more = groups.len().saturating_sub(8);
    let tail = if more > 0 {
        format!(" and {more} more")
    } else {
        String::new()
    };
    format!("{}{tail}", shown.join(", "))
}

/// The one numbered sequence of .exr/.hdr files in a directory, as a pattern.
fn directory_pattern(dir: &Path) -> Result<Pattern> {
    let entries = std::fs::read_dir(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let (mut names, mut not_utf8) = (Vec::new(), 0usize);
    for e in entries.flatten() {
        match e.file_name().to_str() {
            Some(n) => names.push(n.to_string()),
            None => not_utf8 += 1,
        }
    }
    names.retain(|n| {
        let lower = n.to_ascii_lowercase();
        lower.ends_with(".exr") || lower.ends_with(".hdr")
    });
    if names.is_empty() && not_utf8 > 0 {
        return Err(Error::Sequence(format!(
            "{}: no .exr or .hdr files with UTF-8 names ({not_utf8} name{} not UTF-8, which \
             probecut cannot match against a pattern: rename them)",
            dir.display(),
            if not_utf8 == 1 { " is" } else { "s are" }
        )));
    }
    names.sort();
    // Names by (prefix, suffix): each one's frame text, sign included.
    let mut groups: Vec<(String, String, Vec<&str>)> = Vec::new();
    for name in &names {
        let Some((start, end)) = signed_digit_run(name) else {
            return Err(Error::Sequence(format!(
                "{}: {name:?} has no frame number; give the files or a pattern instead",
                dir.display()
            )));
        };
        let (prefix, suffix) = (&name[..start], &name[end..]);
        match groups.iter_mut().find(|g| g.0 == prefix && g.1 == suffix) {
            Some(g) => g.2.push(&name[start..end]),
            None => groups.push((prefix.into(), suffix.into(), vec![&name[start..end]])),
        }
    }
    let mut patterns: Vec<Pattern> = Vec::new();
    for (prefix, suffix, numbers) in groups {
        // printf's width: a number written with a leading zero ("0001", "-002") has exactly
        // the padding's width; one without ("5", "-2", "1001") is at least as wide as it.
        let digits = |n: &str| n.trim_start_matches('-').to_string();
        let padded: Vec<usize> = numbers
            .iter()
            .filter(|n| digits(n).len() > 1 && digits(n).starts_with('0'))
            .map(|n| n.len())
            .collect();
        let mut widths = padded;
        widths.sort_unstable();
        widths.dedup();
        let pattern = |padding: usize| Pattern {
            dir: dir.to_path_buf(),
            prefix: prefix.clone(),
            padding,
            suffix: suffix.clone(),
        };
        let width = match widths.as_slice() {
            [] => numbers.iter().map(|n| n.len()).min(),
            [w] => Some(*w),
            _ => None,
        };
        match width {
            Some(w) if numbers.iter().all(|n| n.len() >= w) => patterns.push(pattern(w)),
            // Widths no one padding writes (p.0001 … with p.5, or p.001 with p.0001):
            // several sequences, one for each width.
            _ => {
                let mut seen: Vec<usize> = numbers.iter().map(|n| n.len()).collect();
                seen.sort_unstable();
                seen.dedup();
                patterns.extend(seen.into_iter().map(pattern));
            }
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

/// Byte range of a file name's frame number: the last run of ASCII digits in its stem,
/// with a '-' before it when that '-' does not follow a letter or digit ("p.-002.exr" is
/// frame −2, as printf's %04d writes it; "shot-0001.exr" is frame 1).
fn signed_digit_run(name: &str) -> Option<(usize, usize)> {
    let (start, end) = last_digit_run(name)?;
    let bytes = name.as_bytes();
    let signed = start > 0
        && bytes[start - 1] == b'-'
        && (start == 1 || !bytes[start - 2].is_ascii_alphanumeric());
    Some((if signed { start - 1 } else { start }, end))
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

/// Files named one by one, numbered by their names' last run of digits (by their order
/// when those are not distinct); with a range, the range's frames without a file among
/// them are missing, as for a pattern.
fn from_files(files: &[String], range: Option<&FrameSet>) -> Result<Resolved> {
    let numbers: Option<Vec<i64>> = files
        .iter()
        .map(|f| {
            let name = Path::new(f).file_name()?.to_str()?;
            let (s, e) = signed_digit_run(name)?;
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
    Ok(within(frames, range))
}

/// Frame numbers between the first and last of `frames` that are absent, assuming the
/// sequence's step is the smallest gap between its frames; counted, not listed, so that
/// frames 1 and 1000000000 cost nothing.
#[must_use]
pub fn gaps(frames: &[FrameSource]) -> Missing {
    let step = frames
        .windows(2)
        .map(|w| w[1].frame.saturating_sub(w[0].frame))
        .min()
        .unwrap_or(1)
        .max(1);
    let mut missing = Missing::default();
    for w in frames.windows(2) {
        let absent = (w[1].frame as i128 - w[0].frame as i128) / step as i128 - 1;
        let room = (Missing::SHOWN - missing.first.len()) as i128;
        for k in 1..=absent.min(room) {
            missing.first.push(w[0].frame + k as i64 * step);
        }
        missing.count += absent.max(0) as u64;
    }
    missing
}

#[cfg(test)]
mod tests {

    /// A span is made only with first ≤ last and a step of at least 1: a step of 0 divided
    /// by zero when a public field let it in (issue 33 item 3).
    #[test]
    fn spans_are_checked_when_made() {
        assert_eq!(Span::new(5, 1, 1), None);
        assert_eq!(Span::new(1, 5, 0), None);
        assert_eq!(Span::new(1, 5, -2), None);
        let s = Span::new(-3, 5, 2).unwrap();
        assert_eq!((s.first(), s.last(), s.step(), s.len()), (-3, 5, 2, 5));
        assert!(FrameSet::range(3, 1).frames().is_empty());
        assert_eq!(FrameSet::range(-1, 1).frames(), [-1, 0, 1]);
    }

    /// Overlapping spans with steps give each frame once, in order.
    #[test]
    fn overlapping_spans_give_each_frame_once_in_order() {
        let set = FrameSet::parse("10-20:5,1-12,11-11,18-22x2,-3--1").unwrap();
        assert_eq!(
            set.frames(),
            vec![-3, -2, -1, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 15, 18, 20, 22]
        );
        assert_eq!(
            set.distinct_up_to(100),
            22,
            "within the bound: the sum of the spans"
        );
        assert_eq!(
            set.distinct_up_to(10),
            11,
            "past it: counted, up to the bound + 1"
        );
    }

    use super::*;

    fn frames(text: &str) -> Vec<i64> {
        FrameSet::parse(text).unwrap().frames()
    }

    #[test]
    fn ranges() {
        assert_eq!(frames("1001-1004"), vec![1001, 1002, 1003, 1004]);
        assert_eq!(frames("1-9:2"), vec![1, 3, 5, 7, 9]);
        assert_eq!(frames("1-9x2"), vec![1, 3, 5, 7, 9]);
        assert_eq!(frames("7"), vec![7]);
        assert_eq!(frames("-5-5:5"), vec![-5, 0, 5]);
        assert_eq!(frames("-10--8"), vec![-10, -9, -8]);
        assert_eq!(frames("-3"), vec![-3]);
        // Comma lists are unions, in order, each frame once.
        assert_eq!(
            frames("20, 1-3,2-4x2,30-34:4"),
            vec![1, 2, 3, 4, 20, 30, 34]
        );
        assert_eq!(FrameSet::parse("1-9x2,12").unwrap().to_string(), "1-9x2,12");
        assert!(FrameSet::parse("1-5").unwrap().contains(3));
        assert!(!FrameSet::parse("1-5:2").unwrap().contains(4));
        for bad in ["", "a-b", "10-1", "1-5:0", "1-5:x", "1-5x-1", "1,,2", "1-"] {
            assert!(FrameSet::parse(bad).is_err(), "{bad}");
        }
        // A:B is refused with a message that says how to write a range.
        let e = FrameSet::parse("1001:1048").unwrap_err().to_string();
        assert!(e.contains("1001-1048") || e.contains("A-B"), "{e}");
        // Absurd lists are refused before anything is expanded.
        for huge in [
            "0-9223372036854775807",
            "1-1000000000",
            "-9223372036854775808-0",
        ] {
            let e = FrameSet::parse(huge).unwrap_err().to_string();
            assert!(e.contains("more than"), "{huge}: {e}");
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
        assert!(Pattern::parse("a.@@.@.exr").is_err());
        // Houdini's $F4 and $F, Katana's @@@@.
        let h = Pattern::parse("shot/probe.$F4.exr").unwrap().unwrap();
        assert_eq!(h.path(12), PathBuf::from("shot/probe.0012.exr"));
        assert_eq!(h.frame_of("probe.0012.exr"), Some(12));
        let h0 = Pattern::parse("probe_$F.exr").unwrap().unwrap();
        assert_eq!(h0.path(12), PathBuf::from("./probe_12.exr"));
        let k = Pattern::parse("probe.@@@@.exr").unwrap().unwrap();
        assert_eq!(k.path(7), PathBuf::from("./probe.0007.exr"));
        // Negative frames follow printf: %04d of −2 is -002, under every placeholder.
        for text in ["p.%04d.exr", "p.####.exr", "p.$F4.exr", "p.@@@@.exr"] {
            let n = Pattern::parse(text).unwrap().unwrap();
            assert_eq!(n.path(-2), PathBuf::from("./p.-002.exr"), "{text}");
            assert_eq!(n.frame_of("p.-002.exr"), Some(-2), "{text}");
            assert_eq!(n.frame_of("p.-0002.exr"), None, "{text}");
            assert_eq!(n.frame_of("p.-12345.exr"), Some(-12345), "{text}");
        }
        assert!(Pattern::parse("a%x.exr").is_err());
        // Absurd paddings are refused, not allocated.
        for wide in [
            "a.%065536d.exr",
            "a.$F99999999999999999999.exr",
            "a.%099999999999999999999d.exr",
        ] {
            assert!(Pattern::parse(wide).is_err(), "{wide}");
        }
        assert!(Pattern::parse(&format!("a.{}.exr", "#".repeat(40))).is_err());
        assert!(Pattern::parse("a.%032d.exr").unwrap().is_some());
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
        assert_eq!(gaps(&f(&[1, 2, 3, 6])).first, vec![4, 5]);
        assert_eq!(gaps(&f(&[2, 4, 8])).first, vec![6]);
        assert_eq!(gaps(&f(&[5])).count, 0);
        // Far-apart frames are counted, not listed.
        let wide = gaps(&f(&[1, 2, 1_000_000_000]));
        assert_eq!(wide.count, 999_999_997);
        assert_eq!(wide.first, (3..13).collect::<Vec<_>>());
        assert_eq!(
            wide.to_string(),
            "999999997 frames (3, 4, 5, 6, 7, 8, 9, 10, 11, 12 and 999999987 more)"
        );
    }
}
