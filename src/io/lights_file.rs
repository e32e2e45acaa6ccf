//! The lights file: JSON schema `probecut.lights/2` (the source of truth) and a CSV view
//! with one row per light.
//!
//! Version 2 writes directions in OpenEXR's lat-long convention ([`crate::sphere`]).
//! Version 1 files used the same layout with directions turned 180° about +Y; they are
//! converted on load (x and z negated; uv and regions, which are pixel positions, are the
//! same in both).

use crate::cut::{Light, Placement, Region, Split};
use crate::error::{Error, Result};
use crate::io::sequence::Missing;
use crate::probe::NonFinite;
use crate::temporal::smooth::SmoothSettings;
use crate::temporal::track::MatchSettings;
use crate::temporal::TrackedFrame;
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;
use std::path::PathBuf;

/// The schema name written into every lights file.
pub const FORMAT: &str = "probecut.lights/2";

/// The header row of the CSV view.
pub const CSV_HEADER: &str =
    "frame,light,track,dir_x,dir_y,dir_z,u,v,r,g,b,region_x0,region_y0,region_x1,region_y1";

/// The schema of files written before the OpenEXR lat-long convention; read by converting.
pub const FORMAT_V1: &str = "probecut.lights/1";

/// How the lights were made (what `merge` requires to agree).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// Lights requested per frame.
    pub lights: usize,
    pub place: Placement,
    /// `error` or `zero`.
    pub nonfinite: String,
    /// EXR layer read, if not the first with R, G, B.
    pub layer: Option<String>,
    /// The mapping given on the command line (None: each file's envmap attribute, else
    /// lat-long). Regions and `width`/`height` always refer to the lat-long that was cut.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mapping: Option<crate::mapping::Mapping>,
    /// Degrees the input was turned about +Y before the cut.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub yaw_degrees: f64,
    /// The temporally coherent cut (sub-pixel splits, tree kept from frame to frame).
    #[serde(default)]
    pub coherent: bool,
    /// How regions are cut in two (files written before the option are median cuts).
    #[serde(default)]
    pub split: Split,
    /// Target diffuse RMS error per frame (a fraction) when the count is adaptive.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_error: Option<f64>,
    /// The cap on the adaptive count.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_lights: Option<usize>,
    /// Lights below this share of their frame's energy were merged into a neighbour.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_share: Option<f64>,
    /// Frames cut before the first (and not written) so that a coherent chunk starts from a
    /// settled tree: how many there were (`--warmup`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warmup: Option<usize>,
    /// Lloyd iterations after each frame's cut (`--refine`), when there were any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refine: Option<usize>,
    /// `--residual dome|sh9`: the lights are each frame's keys, the rest is a residual.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub residual: Option<String>,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

fn paper_luminance() -> [f64; 3] {
    crate::probe::LUMINANCE
}

impl Settings {
    #[must_use]
    pub fn nonfinite_name(n: NonFinite) -> String {
        match n {
            NonFinite::Error => "error".into(),
            NonFinite::Zero => "zero".into(),
        }
    }
}

/// One light as stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LightRecord {
    /// Unit vector towards the light.
    pub direction: [f64; 3],
    /// Lat-long position of `direction`.
    pub uv: [f64; 2],
    /// Σ L·dΩ over the region, per channel.
    pub rgb: [f64; 3],
    /// Pixel rectangle [x0, y0, x1, y1), half-open.
    pub region: Region,
    /// Angular diameter (degrees, at most 180) of the light's lobe: the uniform disc with
    /// the same mean resultant length as its energy ([`crate::light::lobe`]). Absent in
    /// files written before it was recorded; then the disc of the region's solid angle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spread_degrees: Option<f64>,
    /// Track id (after `track`): the same id in two frames is the same light.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub track: Option<u64>,
}

impl From<&Light> for LightRecord {
    fn from(l: &Light) -> Self {
        LightRecord {
            direction: l.direction.to_array(),
            uv: l.uv(),
            rgb: l.rgb,
            region: l.region,
            spread_degrees: Some(spread_degrees(l.spread)),
            track: None,
        }
    }
}

/// A lobe diameter (radians) as the file records it: degrees, at most 180 (renderers take
/// no wider distant light; the lobe of a light wider than a hemisphere is that wide).
#[must_use]
pub fn spread_degrees(spread: f64) -> f64 {
    spread.to_degrees().clamp(0.0, 180.0)
}

impl LightRecord {
    /// The light, in a frame of `width`×`height` (which gives the lobe of a record
    /// written before lobes were recorded: the disc of its region's solid angle).
    #[must_use]
    pub fn light(&self, width: usize, height: usize) -> Light {
        Light {
            direction: DVec3::from_array(self.direction),
            rgb: self.rgb,
            region: self.region,
            spread: self.spread_degrees.map_or_else(
                || crate::light::region_disc(self.region, width, height),
                f64::to_radians,
            ),
        }
    }

    /// The lobe diameter in degrees, at most 180: as recorded, or for a record without one
    /// the disc of its region's solid angle in a `width`×`height` frame.
    #[must_use]
    pub fn spread_degrees_in(&self, width: usize, height: usize) -> f64 {
        self.spread_degrees.unwrap_or_else(|| {
            spread_degrees(crate::light::region_disc(self.region, width, height))
        })
    }
}

/// One frame's lights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameRecord {
    pub frame: i64,
    pub file: String,
    pub width: usize,
    pub height: usize,
    /// ∫ L dΩ of the frame per channel: the Σ rgb of its lights, whose regions tile it.
    pub total_rgb: [f64; 3],
    /// Pixels with a negative sample, counted as zero.
    pub negative_pixels: u64,
    /// Pixels with a NaN or infinite sample, counted as zero (only with --nonfinite zero).
    pub nonfinite_pixels: u64,
    /// Pixels with positive energy; fewer than the lights requested means one light each.
    pub energetic_pixels: u64,
    /// True when the frame has no energy at all (and so no lights).
    pub zero_energy: bool,
    /// With `--max-error`: the estimated diffuse RMS error of this frame's lights (a
    /// fraction), whose count is the length of `lights`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error_estimate: Option<f64>,
    /// The luminance weights of the frame's RGB that the cut's decisions used (Y = w·rgb):
    /// from the file's chromaticities, an override, or the paper's.
    #[serde(default = "paper_luminance")]
    pub luminance: [f64; 3],
    /// With `--residual`: what the key lights leave of the frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub residual: Option<ResidualRecord>,
    pub lights: Vec<LightRecord>,
}

/// What a frame's key lights leave (`extract --residual`), which with them sums to the
/// frame; `total_rgb` is then the frame's, lights and residual together.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResidualRecord {
    /// `--residual dome`: the residual lat-long image (OpenEXR, float RGB, the frame's size
    /// and convention), relative to the lights file's directory.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dome: Option<String>,
    /// `--residual sh9`: the residual's nine SH irradiance coefficients per channel,
    /// E(n) = Σ E_lm · Y_lm(n) ([`crate::cut::keys::irradiance_sh9`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sh9: Option<[[f64; 3]; 9]>,
    /// ∫ L dΩ of the residual per channel.
    pub total_rgb: [f64; 3],
    /// `--residual sh9`: the diffuse RMS error (a fraction) of the key lights plus the SH9
    /// irradiance against exact integration of the frame, at 256 normals.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diffuse_error: Option<f64>,
}

impl FrameRecord {
    /// Refuses a source frame of another size than the lat-long this frame was cut from:
    /// its regions and exact values would not correspond.
    ///
    /// # Errors
    ///
    /// A source frame whose size differs from the frame's record.
    pub fn check_source(&self, source: &Path, probe: &crate::probe::Probe) -> Result<()> {
        if (probe.width, probe.height) == (self.width, self.height) {
            return Ok(());
        }
        Err(Error::Input {
            path: source.to_path_buf(),
            message: format!(
                "is {}×{} (as read), but frame {} of the lights file was cut from {}×{}; \
                 give the frames the file was cut from, read the same way",
                probe.width, probe.height, self.frame, self.width, self.height
            ),
        })
    }
}

/// A frame that could not be cut.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FailedFrame {
    pub frame: i64,
    pub file: String,
    pub error: String,
    /// The setting that would change the outcome (not stored in the file).
    #[serde(skip)]
    pub remedy: Option<crate::error::Remedy>,
    /// Whether it failed only for want of memory (not stored in the file).
    #[serde(skip)]
    pub allocation: bool,
}

impl FailedFrame {
    /// The failure of one frame of a sequence.
    #[must_use]
    pub fn new(source: &crate::io::sequence::FrameSource, error: &crate::error::Error) -> Self {
        FailedFrame {
            frame: source.frame,
            file: source.path.display().to_string(),
            error: error.to_string(),
            remedy: error.remedy(),
            allocation: matches!(error, crate::error::Error::Allocation { .. }),
        }
    }
}

/// A whole lights file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LightsFile {
    pub format: String,
    pub settings: Settings,
    /// How the track ids were made, once `track` has run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tracking: Option<MatchSettings>,
    /// How the lights were smoothed, once `smooth` has run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub smoothing: Option<SmoothSettings>,
    pub frames: Vec<FrameRecord>,
    pub failed: Vec<FailedFrame>,
    /// Frames `--frames` named that have no file: counted, with the first few numbers.
    #[serde(default, skip_serializing_if = "Missing::is_empty")]
    pub missing: Missing,
}

impl LightsFile {
    /// The frames whose estimated error (`--max-error`'s `error_estimate`) is above
    /// `bound`, with that error, in frame order: where the bound was not reached.
    #[must_use]
    pub fn over_error(&self, bound: f64) -> Vec<(i64, f64)> {
        self.frames
            .iter()
            .filter_map(|f| Some((f.frame, f.error_estimate?)))
            .filter(|&(_, e)| e > bound)
            .collect()
    }

    /// `base` with what this file records of how its frames were read: the layer, the
    /// mapping, the yaw, and the luminance weights when every frame has the same ones
    /// (otherwise `base`'s), so that source frames read with it are the frames that were
    /// cut.
    #[must_use]
    pub fn read_options(
        &self,
        base: crate::io::frame::ReadOptions,
    ) -> crate::io::frame::ReadOptions {
        let s = &self.settings;
        let recorded = self.frames.first().map(|f| f.luminance);
        let same = recorded.filter(|w| self.frames.iter().all(|f| f.luminance == *w));
        crate::io::frame::ReadOptions {
            layer: s.layer.clone(),
            mapping: s.mapping,
            yaw_degrees: s.yaw_degrees,
            weights: same.map_or(base.weights, crate::colour::Weights::Fixed),
            ..base
        }
    }
}

impl LightsFile {
    /// Writes the file as pretty JSON.
    ///
    /// # Errors
    ///
    /// What the writer returns.
    pub fn write_json(&self, out: &mut dyn Write) -> std::io::Result<()> {
        serde_json::to_writer_pretty(&mut *out, self)?;
        out.write_all(b"\n")
    }

    /// Writes one CSV row per light (frame, index in frame, track, direction, uv, rgb,
    /// region). Failed frames have no rows; they are on stderr and in the JSON.
    ///
    /// # Errors
    ///
    /// What the writer returns.
    pub fn write_csv(&self, out: &mut dyn Write) -> std::io::Result<()> {
        writeln!(out, "{CSV_HEADER}")?;
        for f in &self.frames {
            for (i, l) in f.lights.iter().enumerate() {
                let [x, y, z] = l.direction;
                let [u, v] = l.uv;
                let [r, g, b] = l.rgb;
                let [x0, y0, x1, y1]: [u32; 4] = l.region.into();
                let track = l.track.map(|t| t.to_string()).unwrap_or_default();
                writeln!(
                    out,
                    "{},{i},{track},{x},{y},{z},{u},{v},{r},{g},{b},{x0},{y0},{x1},{y1}",
                    f.frame
                )?;
            }
        }
        Ok(())
    }

    /// Reads a lights file, checking its schema name and that every light is usable: a
    /// finite unit direction, finite rgb, a region inside its frame (x1 may pass the width
    /// by less than a turn: the region wraps the seam), and one track id per light in a
    /// frame (a hand-edited file may hold anything).
    ///
    /// A version 1 file is converted to version 2: its directions are turned 180° about +Y
    /// into OpenEXR's lat-long convention.
    ///
    /// # Errors
    ///
    /// A file that cannot be read, is not JSON, is of another kind or version, or holds a
    /// light that fails a check above; the message names the file, frame and light.
    pub fn load(path: &Path) -> Result<Self> {
        let mut file: LightsFile = super::load_json(path, "lights file", &[FORMAT, FORMAT_V1])?;
        if file.format == FORMAT_V1 {
            for l in file.frames.iter_mut().flat_map(|f| f.lights.iter_mut()) {
                l.direction = [-l.direction[0], l.direction[1], -l.direction[2]];
            }
            file.format = FORMAT.to_string();
        }
        file.check(path, true)?;
        Ok(file)
    }
}

impl LightsFile {
    /// The checks every lights file passes on load ([`LightsFile::load`]): with
    /// `sizes_known`, a plausible frame size and regions inside it; always unit, finite
    /// directions, finite rgb, ordered regions and one track id per light in a frame.
    ///
    /// # Errors
    ///
    /// The first light or frame that fails, named by frame and light.
    pub fn check(&self, path: &Path, sizes_known: bool) -> Result<()> {
        for f in &self.frames {
            let refuse = |message: String| Error::Input {
                path: path.to_path_buf(),
                message,
            };
            if sizes_known
                && (f.width == 0
                    || f.height == 0
                    || (f.width as u64).saturating_mul(f.height as u64) > 1 << 34)
            {
                return Err(refuse(format!(
                    "frame {}: a {}×{} frame cannot have been cut",
                    f.frame, f.width, f.height
                )));
            }
            let mut ids = std::collections::HashSet::new();
            for (i, l) in f.lights.iter().enumerate() {
                let d = DVec3::from_array(l.direction);
                let r = l.region;
                let problem = if !d.is_finite() || (d.length() - 1.0).abs() > 1e-6 {
                    format!("direction {:?} is not a unit vector", l.direction)
                } else if !l.rgb.iter().all(|c| c.is_finite()) {
                    "rgb is not finite".into()
                } else if r.x0 > r.x1 || r.y0 > r.y1 {
                    "region has x0 > x1 or y0 > y1".into()
                } else if sizes_known
                    && (r.x0 as usize >= f.width.max(1)
                        || r.x1 as usize > r.x0 as usize + f.width
                        || r.y1 as usize > f.height)
                {
                    // x1 may pass the width by less than a turn: the region wraps the seam.
                    format!(
                        "region {:?} reaches outside the {}×{} frame",
                        <[u32; 4]>::from(r),
                        f.width,
                        f.height
                    )
                } else if l.track.is_some_and(|t| !ids.insert(t)) {
                    format!(
                        "track id {} is also another light's in this frame",
                        l.track.unwrap_or_default()
                    )
                } else {
                    continue;
                };
                return Err(refuse(format!("frame {}, light {i}: {problem}", f.frame)));
            }
        }
        Ok(())
    }
}

impl LightsFile {
    /// The frames as tracked lights (lights without an id get none: an untracked file
    /// gives every light its own id, so nothing matches).
    #[must_use]
    pub fn tracked_frames(&self) -> Vec<TrackedFrame> {
        let mut next = 0u64;
        self.frames
            .iter()
            .map(|f| TrackedFrame {
                frame: f.frame,
                lights: f
                    .lights
                    .iter()
                    .map(|l| l.light(f.width, f.height))
                    .collect(),
                tracks: f
                    .lights
                    .iter()
                    .map(|l| {
                        l.track.unwrap_or_else(|| {
                            next += 1;
                            u64::MAX - next
                        })
                    })
                    .collect(),
            })
            .collect()
    }

    /// Replaces every frame's lights (same frames, same order) and their track ids.
    pub fn set_tracked_frames(&mut self, frames: &[TrackedFrame]) {
        for (rec, tf) in self.frames.iter_mut().zip(frames) {
            rec.lights = tf
                .lights
                .iter()
                .zip(&tf.tracks)
                .map(|(l, &t)| LightRecord {
                    track: Some(t),
                    ..LightRecord::from(l)
                })
                .collect();
        }
    }

    /// Whether every light has a track id.
    #[must_use]
    pub fn is_tracked(&self) -> bool {
        self.tracking.is_some()
            && self
                .frames
                .iter()
                .all(|f| f.lights.iter().all(|l| l.track.is_some()))
    }
}

/// The smallest warm-up of the chunks that do not start the shot (all but the one with the
/// earliest frame): what every boundary of a merged coherent run was cut with. None when
/// one of them had none.
#[must_use]
pub fn later_chunks_warmup(files: &[(PathBuf, LightsFile)]) -> Option<usize> {
    let start = |f: &LightsFile| f.frames.iter().map(|r| r.frame).min();
    let mut chunks: Vec<&LightsFile> = files.iter().map(|(_, f)| f).collect();
    chunks.sort_by_key(|f| start(f));
    chunks
        .iter()
        .skip(1)
        .map(|f| f.settings.warmup)
        .try_fold(usize::MAX, |m, w| w.map(|w| m.min(w)))
        .filter(|&m| m != usize::MAX)
}

/// The settings in which `a` and `b` differ, as `name a here, b there` (their recorded
/// names and values; warm-up aside), comma-separated.
fn settings_differences(a: &Settings, b: &Settings) -> String {
    let value = |s: &Settings| serde_json::to_value(s).unwrap_or_default();
    let (a, b) = (value(a), value(b));
    let (Some(a), Some(b)) = (a.as_object(), b.as_object()) else {
        return "their settings differ".into();
    };
    let mut keys: Vec<&String> = a
        .keys()
        .chain(b.keys())
        .filter(|k| *k != "warmup")
        .collect();
    keys.sort();
    keys.dedup();
    let shown = |v: Option<&serde_json::Value>| v.map_or_else(|| "none".into(), |v| v.to_string());
    keys.into_iter()
        .filter(|k| a.get(*k) != b.get(*k))
        .map(|k| format!("{k} {} here, {} there", shown(a.get(k)), shown(b.get(k))))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `path` (relative to the current directory, or absolute) relative to directory `dir`,
/// through `..` where they part; None when either cannot be resolved (a directory that
/// does not exist) or they share no root.
#[must_use]
pub fn relative_to(path: &Path, dir: &Path) -> Option<PathBuf> {
    let absolute = |p: &Path| -> Option<PathBuf> {
        let p = if p.as_os_str().is_empty() {
            Path::new(".")
        } else {
            p
        };
        p.canonicalize().ok()
    };
    let (file, name) = (path.parent()?, path.file_name()?);
    let (from, to) = (absolute(file)?.join(name), absolute(dir)?);
    let (a, b): (Vec<_>, Vec<_>) = (from.components().collect(), to.components().collect());
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    if common == 0 {
        return None;
    }
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &a[common..] {
        out.push(c);
    }
    Some(out)
}

impl LightsFile {
    /// The fewest and the most lights a frame has (0, 0 without frames).
    #[must_use]
    pub fn light_counts(&self) -> (usize, usize) {
        let counts = self.frames.iter().map(|f| f.lights.len());
        (counts.clone().min().unwrap_or(0), counts.max().unwrap_or(0))
    }

    /// Renames the residual domes of a file read from directory `from` so that they resolve
    /// from directory `to`, where it is written (`track`, `smooth` and `merge` may write
    /// elsewhere than the file they read). A dome that cannot be resolved is left as named.
    pub fn rebase_residuals(&mut self, from: &Path, to: &Path) {
        for f in &mut self.frames {
            if let Some(dome) = f.residual.as_mut().and_then(|r| r.dome.as_mut()) {
                if let Some(p) = relative_to(&from.join(&*dome), to) {
                    *dome = p.to_string_lossy().into_owned();
                }
            }
        }
    }
}

/// Joins lights files of disjoint frame ranges (cut on several machines) into one, in frame
/// order. Refuses different settings and any frame (cut or failed) in two files. Track ids
/// and smoothing are dropped, because ids of separate files are unrelated: track the
/// merged file. The warm-up may differ (a shot's first chunk has no frames before it); the
/// merged file records the smallest warm-up of the chunks after the first.
///
/// # Errors
///
/// No files, settings that differ, or a frame in two files.
pub fn merge(files: &[(PathBuf, LightsFile)]) -> Result<LightsFile> {
    let Some((first_path, first)) = files.first() else {
        return Err(Error::Settings(
            "merge needs at least one lights file".into(),
        ));
    };
    let mut owner: std::collections::BTreeMap<i64, &PathBuf> = Default::default();
    let mut frames = Vec::new();
    let mut failed = Vec::new();
    let mut missing = Missing::default();
    let without_warmup = |s: &Settings| Settings {
        warmup: None,
        ..s.clone()
    };
    for (path, file) in files {
        if without_warmup(&file.settings) != without_warmup(&first.settings) {
            return Err(Error::Input {
                path: path.clone(),
                message: format!(
                    "was cut with other settings than {}: {}; cut every chunk the same way",
                    first_path.display(),
                    settings_differences(&file.settings, &first.settings)
                ),
            });
        }
        let numbers = file
            .frames
            .iter()
            .map(|f| f.frame)
            .chain(file.failed.iter().map(|f| f.frame));
        for n in numbers {
            if let Some(other) = owner.insert(n, path) {
                return Err(Error::Input {
                    path: path.clone(),
                    message: format!(
                        "frame {n} is also in {}; the ranges overlap",
                        other.display()
                    ),
                });
            }
        }
        frames.extend(file.frames.iter().cloned().map(|mut f| {
            for l in &mut f.lights {
                l.track = None;
            }
            f
        }));
        failed.extend(file.failed.iter().cloned());
        missing = missing.join(&file.missing);
    }
    frames.sort_by_key(|f| f.frame);
    failed.sort_by_key(|f| f.frame);
    // A frame one chunk missed and another cut (its file came later) is not missing.
    let before = missing.first.len();
    missing.first.retain(|n| !owner.contains_key(n));
    missing.count -= (before - missing.first.len()) as u64;
    Ok(LightsFile {
        format: FORMAT.into(),
        settings: Settings {
            warmup: later_chunks_warmup(files),
            ..first.settings.clone()
        },
        tracking: None,
        smoothing: None,
        frames,
        failed,
        missing,
    })
}
