//! Stability reports: `report.json` (settings, per-frame and per-pair measures, summary,
//! definitions) and a self-contained `report.html`; and the comparison `check` makes.

pub mod check;
pub mod eval;
pub mod html;

use crate::error::{Error, Result};
use crate::measure::flicker::{
    definitions, FrameMeasures, Measures, PairMeasures, Summary, NORMALS,
};
use crate::measure::irradiance::GLOSSY_EXPONENT;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The schema name of report.json.
pub const FORMAT: &str = "probecut.report/1";

/// How a report was made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReportSettings {
    /// The tracks file measured.
    pub tracks: String,
    /// Lights requested per frame when they were cut.
    pub lights: usize,
    pub normals: usize,
    pub glossy_exponent: i32,
    /// Whether the source frames were integrated (exact comparisons present).
    pub exact: bool,
}

/// A whole report.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub format: String,
    pub settings: ReportSettings,
    pub summary: Summary,
    pub frames: Vec<FrameMeasures>,
    pub pairs: Vec<PairMeasures>,
    pub definitions: BTreeMap<String, String>,
}

impl Report {
    pub fn new(tracks: &str, lights: usize, exact: bool, m: Measures) -> Self {
        Report {
            format: FORMAT.into(),
            settings: ReportSettings {
                tracks: tracks.into(),
                lights,
                normals: NORMALS,
                glossy_exponent: GLOSSY_EXPONENT,
                exact,
            },
            summary: m.summary,
            frames: m.frames,
            pairs: m.pairs,
            definitions: definitions()
                .into_iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
        }
    }

    /// Writes report.json and report.html into `dir` (created if needed), atomically.
    pub fn save(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir).map_err(|source| Error::Write {
            path: dir.to_path_buf(),
            source,
        })?;
        crate::io::write_atomic(&dir.join("report.json"), |out| {
            serde_json::to_writer_pretty(&mut *out, self)?;
            out.write_all(b"\n")
        })?;
        let page = html::render(self);
        crate::io::write_atomic(&dir.join("report.html"), |out| {
            out.write_all(page.as_bytes())
        })
    }

    /// Reads a report.json, checking its schema name.
    pub fn load(path: &Path) -> Result<Self> {
        crate::io::load_json(path, "report", &[FORMAT], |r: &Report| &r.format)
    }
}
