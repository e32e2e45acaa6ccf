//! Output formats of a lights file, and the one place that picks a writer for each:
//! JSON and CSV ([`super::lights_file`]) and the USD text layer ([`super::usda`]).

use super::lights_file::LightsFile;
use super::usda::{write_usda, UsdOptions};
use crate::error::{Error, Result};
use std::io::Write;
use std::path::Path;

/// Output formats of a lights file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OutputFormat {
    Json,
    Csv,
    /// A USD text layer (see [`super::usda`]).
    Usda(UsdOptions),
}

impl OutputFormat {
    /// The format an output file's extension names: `.json`, `.csv` or `.usda` (any case).
    /// None for no extension; Err for another one, naming the extensions known (binary
    /// `.usd`/`.usdc` get a message of their own: only the text layer is written).
    ///
    /// # Errors
    ///
    /// An extension that is not .json, .csv or .usda (binary USD has a message of its own).
    pub fn from_extension(path: &Path, usd: UsdOptions) -> Result<Option<Self>> {
        let Some(ext) = path.extension().and_then(|e| e.to_str()) else {
            return Ok(None);
        };
        let bad = |message: String| Error::Output {
            path: path.to_path_buf(),
            message,
        };
        match ext.to_ascii_lowercase().as_str() {
            "json" => Ok(Some(OutputFormat::Json)),
            "csv" => Ok(Some(OutputFormat::Csv)),
            "usda" => Ok(Some(OutputFormat::Usda(usd))),
            "usd" | "usdc" | "usdz" => Err(bad(format!(
                "probecut writes USD as a text layer only: name the file .usda (binary .{ext} \
                 can be made from it with `usdcat in.usda -o out.{ext}`)"
            ))),
            _ => Err(bad(format!(
                "unknown extension .{ext}: use .json, .csv or .usda, or name the format"
            ))),
        }
    }
}

impl LightsFile {
    /// Writes to `path` atomically, or to stdout when `path` is None.
    ///
    /// # Errors
    ///
    /// The output cannot be written (see [`crate::io::write_atomic`]).
    pub fn save(&self, path: Option<&Path>, format: OutputFormat) -> Result<()> {
        let write = |out: &mut dyn Write| match format {
            OutputFormat::Json => self.write_json(out),
            OutputFormat::Csv => self.write_csv(out),
            OutputFormat::Usda(options) => write_usda(self, &options, out),
        };
        match path {
            Some(p) => super::write_atomic(p, write),
            None => {
                let stdout = std::io::stdout();
                let mut lock = stdout.lock();
                write(&mut lock).map_err(|source| Error::Write {
                    path: "<stdout>".into(),
                    source,
                })
            }
        }
    }
}
