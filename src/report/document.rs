//! report.json: how a report was made, its measures, the brightest tracks over time, the
//! verdict of its limits, and the definitions.

use super::check;
use crate::error::{Error, Result};
use crate::measure::flicker::{
    definitions, FrameMeasures, Measures, PairMeasures, Summary, GLOSSY_AXES, MEASURE_NORMALS,
};
use crate::measure::irradiance::GLOSSY_EXPONENT;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The schema name of report.json.
pub const FORMAT: &str = "probecut.report/1";

/// How a report was made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReportSettings {
    /// The tracks file measured.
    pub tracks: String,
    /// Lights requested per frame when they were cut.
    pub lights: usize,
    /// Normals of the diffuse measures.
    pub normals: usize,
    /// Axes of the glossy measures (reports before 1024 diffuse normals used 64 for both).
    #[serde(default = "old_glossy_axes")]
    pub glossy_axes: usize,
    pub glossy_exponent: i32,
    /// Whether the source frames were integrated (exact comparisons present).
    pub exact: bool,
    /// How the lights were cut: `coherent` or `per-frame`.
    #[serde(default)]
    pub cut: String,
    #[serde(default)]
    pub split: crate::cut::Split,
    /// Frames cut before the first and not written (`--warmup`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warmup: Option<usize>,
}

impl ReportSettings {
    /// Whether a baseline's measures are these: the same normals and glossy axes (a measure
    /// on other normals is another estimate, whose differences would be read as a
    /// regression). Err says how they differ.
    ///
    /// # Errors
    ///
    /// The message naming both reports' normals and axes.
    pub fn same_measures(&self, now: &ReportSettings) -> std::result::Result<(), String> {
        let shape = |s: &ReportSettings| (s.normals, s.glossy_axes, s.glossy_exponent);
        if shape(self) == shape(now) {
            return Ok(());
        }
        Err(format!(
            "was measured on {} normals and {} glossy axes (exponent {}), this report on {} and {} \
             (exponent {}): make the baseline again with this probecut",
            self.normals,
            self.glossy_axes,
            self.glossy_exponent,
            now.normals,
            now.glossy_axes,
            now.glossy_exponent
        ))
    }
}

/// The glossy axes of a report that does not say: it used its `normals` for both lobes,
/// 64.
fn old_glossy_axes() -> usize {
    64
}

/// A whole report.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub format: String,
    pub settings: ReportSettings,
    pub summary: Summary,
    pub frames: Vec<FrameMeasures>,
    pub pairs: Vec<PairMeasures>,
    /// The brightest tracks (by total energy, at most [`TIMELINE_TRACKS`]) over time.
    #[serde(default)]
    pub tracks: Vec<TrackTimeline>,
    /// Every energy hand-over between tracks, in frame order
    /// ([`crate::measure::tracks::handovers`]).
    #[serde(default)]
    pub handovers: Vec<crate::measure::tracks::Handover>,
    /// The report against the limits it was made with (`report --baseline` or `--max-…`),
    /// each comparison passed or failed; None when none were given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verdict: Option<Vec<check::Finding>>,
    pub definitions: BTreeMap<String, String>,
}

/// How many of the brightest tracks the report follows over time.
pub const TIMELINE_TRACKS: usize = 8;

/// One track's light over time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackTimeline {
    pub track: u64,
    pub points: Vec<TrackPoint>,
}

/// A track's light in one frame: its direction as longitude and latitude (degrees, the
/// lat-long convention of [`crate::sphere`]) and its energy.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackPoint {
    pub frame: i64,
    pub longitude_deg: f64,
    pub latitude_deg: f64,
    pub energy: f64,
}

/// The [`TIMELINE_TRACKS`] tracks with the most energy over the sequence (ties: the lower
/// id), each with its light in every frame it has one.
#[must_use]
pub fn timelines(frames: &[crate::measure::flicker::TrackedFrame]) -> Vec<TrackTimeline> {
    let mut tracks: BTreeMap<u64, (f64, Vec<TrackPoint>)> = BTreeMap::new();
    for f in frames {
        for (l, &t) in f.lights.iter().zip(&f.tracks) {
            let d = l.direction.normalize_or_zero();
            let entry = tracks.entry(t).or_default();
            entry.0 += l.energy();
            entry.1.push(TrackPoint {
                frame: f.frame,
                longitude_deg: d.x.atan2(d.z).to_degrees(),
                latitude_deg: d.y.clamp(-1.0, 1.0).asin().to_degrees(),
                energy: l.energy(),
            });
        }
    }
    let mut all: Vec<(u64, (f64, Vec<TrackPoint>))> = tracks.into_iter().collect();
    all.sort_by(|a, b| b.1 .0.total_cmp(&a.1 .0).then(a.0.cmp(&b.0)));
    all.into_iter()
        .take(TIMELINE_TRACKS)
        .map(|(track, (_, points))| TrackTimeline { track, points })
        .collect()
}

impl Report {
    /// The report of measures `m` of the tracks file `tracks`, cut with `cut`, following
    /// the brightest of `timeline`'s tracks.
    #[must_use]
    pub fn new(
        tracks: &str,
        cut: &crate::io::lights_file::Settings,
        exact: bool,
        m: Measures,
        timeline: Vec<TrackTimeline>,
    ) -> Self {
        Report {
            format: FORMAT.into(),
            settings: ReportSettings {
                tracks: tracks.into(),
                lights: cut.lights,
                normals: MEASURE_NORMALS,
                glossy_axes: GLOSSY_AXES,
                glossy_exponent: GLOSSY_EXPONENT,
                exact,
                cut: if cut.coherent {
                    "coherent"
                } else {
                    "per-frame"
                }
                .into(),
                split: cut.split,
                warmup: cut.warmup,
            },
            summary: m.summary,
            frames: m.frames,
            pairs: m.pairs,
            tracks: timeline,
            handovers: m.handovers,
            verdict: None,
            definitions: definitions()
                .into_iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
        }
    }

    /// Where [`Report::save`] writes for `-o out`: `out` ending in `.html` is the page
    /// itself, with `NAME.report.json` beside it for `NAME.html` (`report.json` for
    /// `report.html`): never a name another page or a baseline may hold (a fixed
    /// `report.json` beside `new.html` replaced it), nor the page's own stem, which could be
    /// the lights file (`tracks.html` beside `tracks.json`). Anything else is a directory
    /// that gets report.html and report.json. Returns (html, json).
    #[must_use]
    pub fn paths(out: &Path) -> (PathBuf, PathBuf) {
        let is_html = out
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("html") || e.eq_ignore_ascii_case("htm"));
        if is_html {
            let stem = out
                .file_stem()
                .map_or_else(|| "report".into(), |s| s.to_string_lossy().into_owned());
            let json = if stem == "report" {
                "report.json".to_string()
            } else {
                format!("{stem}.report.json")
            };
            (out.to_path_buf(), out.with_file_name(json))
        } else {
            (out.join("report.html"), out.join("report.json"))
        }
    }

    /// Creates the directory the page and the JSON go into, if needed; returns their paths.
    ///
    /// # Errors
    ///
    /// The directory cannot be created.
    pub fn make_dir(out: &Path) -> Result<(PathBuf, PathBuf)> {
        let (html_path, json_path) = Self::paths(out);
        if html_path.parent() == Some(out) && out.exists() && !out.is_dir() {
            return Err(Error::Input {
                path: out.to_path_buf(),
                message: "exists and is not a directory: give a directory (for report.html \
                          and report.json), a NAME.html, or - for the JSON on stdout"
                    .into(),
            });
        }
        if let Some(dir) = html_path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| Error::Write {
                path: dir.to_path_buf(),
                source,
            })?;
        }
        Ok((html_path, json_path))
    }

    /// Writes the report's JSON (what report.json holds) to `out`.
    ///
    /// # Errors
    ///
    /// What the writer returns.
    pub fn write_json(&self, out: &mut dyn std::io::Write) -> std::io::Result<()> {
        serde_json::to_writer_pretty(&mut *out, self)?;
        out.write_all(b"\n")
    }

    /// Reads a report.json, checking its schema name.
    ///
    /// # Errors
    ///
    /// A file that cannot be read or is not a report (see [`crate::io::load_json`]).
    pub fn load(path: &Path) -> Result<Self> {
        crate::io::load_json(path, "report", &[FORMAT])
    }
}

/// A value in 3 significant digits: fixed point from 0.001 to 99999, scientific outside;
/// whole numbers below 100000 as they are.
#[must_use]
pub fn significant(v: f64) -> String {
    if !v.is_finite() {
        return "—".into();
    }
    if v == v.round() && v.abs() < 1e5 {
        return format!("{v:.0}");
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let t = format!("{v:.2e}");
        // 2.50e-4 → 2.5e-4; 3.00e-5 → 3e-5
        return match t.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => t,
        };
    }
    let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
    format!("{v:.decimals$}")
}
