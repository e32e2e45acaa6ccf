//! Stability reports: `report.json` (settings, per-frame and per-pair measures, summary,
//! definitions) and a self-contained `report.html`; and the comparison `check` makes.

pub mod check;
mod document;
pub mod eval_outputs;
pub(crate) mod html;

pub use document::{
    significant, timelines, Report, ReportSettings, TrackPoint, TrackTimeline, FORMAT,
    TIMELINE_TRACKS,
};

use crate::error::Result;
use std::path::{Path, PathBuf};

impl Report {
    /// Writes the page and the JSON where [`Report::paths`] says (a directory is created if
    /// needed), each atomically. Returns (the page's path, the JSON's).
    ///
    /// # Errors
    ///
    /// The directory cannot be created or a file cannot be written.
    pub fn save(&self, out: &Path) -> Result<(PathBuf, PathBuf)> {
        let (html_path, json_path) = Self::make_dir(out)?;
        crate::io::write_atomic(&json_path, |out| self.write_json(out))?;
        let page = html::render(self);
        crate::io::write_atomic(&html_path, |out| out.write_all(page.as_bytes()))?;
        Ok((html_path, json_path))
    }
}
