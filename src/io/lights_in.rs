//! Lights files in every format probecut writes, read back for the pictures (`preview
//! --tracks`, `render --tracks`): the JSON lights file as it is, and the lights alone from
//! the CSV view and the USD layer, which do not record the frames' sizes or the settings.
//!
//! - CSV: one row per light (`frame, light, track, direction, uv, rgb, region`), as
//!   [`LightsFile::write_csv`] writes it.
//! - USD text layer ([`crate::io::usda`]): each `DistantLight` is a light, or a track of
//!   lights; its direction is its orientation applied to +Z, its rgb `intensity × color`,
//!   its lobe `angle`. A track has a light in a frame where its intensity is above 0 (the
//!   layer ramps born and ended tracks from and to 0). A layer without time samples is one
//!   frame. The residual DomeLight is not a light and is passed over.

use crate::error::{Error, Result};
use crate::io::lights_file::{FrameRecord, LightRecord, LightsFile, Settings, CSV_HEADER, FORMAT};
use crate::light::Region;
use glam::{DQuat, DVec3};
use std::collections::BTreeMap;
use std::path::Path;

/// A lights file read from any format, and whether it records its frames' sizes (JSON
/// does; the lights of the CSV view and the USD layer come with a size of 0, for the
/// frames they are shown over to give).
#[derive(Debug, Clone)]
pub struct AnyLights {
    pub file: LightsFile,
    pub sizes_known: bool,
}

/// Reads the lights file at `path` in the format its extension names: `.csv`, `.usda`, or
/// otherwise JSON ([`LightsFile::load`]).
///
/// # Errors
///
/// A file that cannot be read, a binary USD file, or text that is not what probecut writes
/// in that format (the message names the line); lights that fail [`LightsFile::check`].
pub fn load_any(path: &Path) -> Result<AnyLights> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let text = || {
        std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
    };
    let file = match ext.as_deref() {
        Some("csv") => from_csv(&text()?, path)?,
        Some("usda") => from_usda(&text()?, path)?,
        Some(binary @ ("usd" | "usdc" | "usdz")) => {
            return Err(Error::Input {
                path: path.to_path_buf(),
                message: format!(
                    "binary .{binary} is not read: probecut writes USD as a text layer (convert \
                     with `usdcat {} -o lights.usda`)",
                    path.display()
                ),
            })
        }
        _ => {
            return Ok(AnyLights {
                file: LightsFile::load(path)?,
                sizes_known: true,
            })
        }
    };
    file.check(path, false)?;
    Ok(AnyLights {
        file,
        sizes_known: false,
    })
}

/// A lights file of these frames' lights, with nothing else known.
fn lights_only(frames: Vec<(i64, Vec<LightRecord>)>) -> LightsFile {
    let most = frames.iter().map(|(_, l)| l.len()).max().unwrap_or(0);
    LightsFile {
        format: FORMAT.into(),
        settings: Settings {
            lights: most,
            place: Default::default(),
            nonfinite: "error".into(),
            layer: None,
            mapping: None,
            yaw_degrees: 0.0,
            coherent: false,
            split: Default::default(),
            max_error: None,
            max_lights: None,
            min_share: None,
            warmup: None,
            refine: None,
            residual: None,
        },
        tracking: None,
        smoothing: None,
        frames: frames
            .into_iter()
            .map(|(frame, lights)| FrameRecord {
                frame,
                file: String::new(),
                width: 0,
                height: 0,
                total_rgb: std::array::from_fn(|c| lights.iter().map(|l| l.rgb[c]).sum()),
                negative_pixels: 0,
                nonfinite_pixels: 0,
                energetic_pixels: 0,
                zero_energy: lights.is_empty(),
                error_estimate: None,
                luminance: crate::probe::LUMINANCE,
                residual: None,
                lights,
            })
            .collect(),
        failed: Vec::new(),
        missing: Default::default(),
    }
}

/// The lights of a CSV view ([`LightsFile::write_csv`]), grouped by frame in file order.
fn from_csv(text: &str, path: &Path) -> Result<LightsFile> {
    let refuse = |line: usize, message: String| Error::Input {
        path: path.to_path_buf(),
        message: format!("line {line}: {message}"),
    };
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, header)) if header.trim() == CSV_HEADER => {}
        _ => {
            return Err(refuse(
                1,
                format!("not a probecut lights CSV (its first line must be {CSV_HEADER})"),
            ))
        }
    }
    let mut frames: Vec<(i64, Vec<LightRecord>)> = Vec::new();
    for (i, line) in lines {
        let n = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if cells.len() != 15 {
            return Err(refuse(n, format!("{} fields, not 15", cells.len())));
        }
        let float = |k: usize| -> Result<f64> {
            cells[k].parse::<f64>().map_err(|_| {
                refuse(
                    n,
                    format!("field {} is not a number: {:?}", k + 1, cells[k]),
                )
            })
        };
        let whole = |k: usize| -> Result<u32> {
            cells[k].parse::<u32>().map_err(|_| {
                refuse(
                    n,
                    format!("field {} is not a pixel position: {:?}", k + 1, cells[k]),
                )
            })
        };
        let frame = cells[0].parse::<i64>().map_err(|_| {
            refuse(
                n,
                format!("the frame is not a whole number: {:?}", cells[0]),
            )
        })?;
        let track = match cells[2] {
            "" => None,
            t => Some(
                t.parse::<u64>()
                    .map_err(|_| refuse(n, format!("the track is not an id: {t:?}")))?,
            ),
        };
        let record = LightRecord {
            direction: [float(3)?, float(4)?, float(5)?],
            uv: [float(6)?, float(7)?],
            rgb: [float(8)?, float(9)?, float(10)?],
            region: Region {
                x0: whole(11)?,
                y0: whole(12)?,
                x1: whole(13)?,
                y1: whole(14)?,
            },
            spread_degrees: None,
            track,
        };
        let last = frames.last().map(|(f, _)| *f);
        if last == Some(frame) {
            if let Some((_, lights)) = frames.last_mut() {
                lights.push(record);
            }
        } else if frames.iter().any(|(f, _)| *f == frame) {
            return Err(refuse(
                n,
                format!("frame {frame} again, after other frames (rows are grouped by frame)"),
            ));
        } else {
            frames.push((frame, vec![record]));
        }
    }
    Ok(lights_only(frames))
}

/// One attribute of a light: a value for every time, or values at time codes.
#[derive(Debug, Default)]
struct Attribute {
    constant: Option<Vec<f64>>,
    samples: BTreeMap<i64, Vec<f64>>,
}

impl Attribute {
    /// The value at `frame`: its sample, else the constant.
    fn at(&self, frame: i64) -> Option<&[f64]> {
        self.samples
            .get(&frame)
            .or(self.constant.as_ref())
            .map(Vec::as_slice)
    }
}

/// A DistantLight's attributes as the USD layer writes them.
#[derive(Debug, Default)]
struct UsdLight {
    track: Option<u64>,
    intensity: Attribute,
    colour: Attribute,
    orient: Attribute,
    angle: Attribute,
}

impl UsdLight {
    /// The attributes read, by their USD names.
    const ATTRIBUTES: [&'static str; 4] = [
        "inputs:intensity",
        "inputs:color",
        "xformOp:orient",
        "inputs:angle",
    ];

    fn attribute(&mut self, name: &str) -> Option<&mut Attribute> {
        match name {
            "inputs:intensity" => Some(&mut self.intensity),
            "inputs:color" => Some(&mut self.colour),
            "xformOp:orient" => Some(&mut self.orient),
            "inputs:angle" => Some(&mut self.angle),
            _ => None,
        }
    }
}

/// The numbers of a USD value: `1.5`, `(1, 0.5, 0.25)`.
fn numbers(text: &str) -> Option<Vec<f64>> {
    text.trim()
        .trim_end_matches(',')
        .trim_start_matches('(')
        .trim_end_matches(')')
        .split(',')
        .map(|v| v.trim().parse::<f64>().ok())
        .collect()
}

/// The lights of a USD text layer written by probecut ([`crate::io::usda`]).
fn from_usda(text: &str, path: &Path) -> Result<LightsFile> {
    let refuse = |line: usize, message: String| Error::Input {
        path: path.to_path_buf(),
        message: format!("line {line}: {message}"),
    };
    if !text.trim_start().starts_with("#usda") {
        return Err(refuse(1, "not a USD text layer (no #usda header)".into()));
    }
    let mut lights: Vec<UsdLight> = Vec::new();
    // The attribute of the last light whose time samples the next lines hold.
    let mut sampling: Option<&'static str> = None;
    let mut in_light = false;
    for (i, raw) in text.lines().enumerate() {
        let (n, line) = (i + 1, raw.trim());
        if line.starts_with("def ") {
            in_light = line.starts_with("def DistantLight");
            if in_light {
                lights.push(UsdLight::default());
            }
            continue;
        }
        let Some(light) = lights.last_mut().filter(|_| in_light) else {
            continue;
        };
        if let Some(name) = sampling {
            if line.starts_with('}') {
                sampling = None;
                continue;
            }
            let Some((time, value)) = line.split_once(':') else {
                return Err(refuse(
                    n,
                    format!("a time sample of {name} is not `time: value`"),
                ));
            };
            let (Ok(time), Some(value)) = (time.trim().parse::<f64>(), numbers(value)) else {
                return Err(refuse(
                    n,
                    format!("cannot read the time sample {line:?} of {name}"),
                ));
            };
            if let Some(a) = light.attribute(name) {
                a.samples.insert(time.round() as i64, value);
            }
            continue;
        }
        if let Some(rest) = line.strip_prefix("custom int64 probecut:track =") {
            light.track =
                Some(rest.trim().parse::<u64>().map_err(|_| {
                    refuse(n, format!("the track id {:?} is not an id", rest.trim()))
                })?);
            continue;
        }
        let Some((declaration, value)) = line.split_once('=') else {
            continue;
        };
        let name = declaration.split_whitespace().last().unwrap_or("");
        let (name, timed) = match name.strip_suffix(".timeSamples") {
            Some(base) => (base, true),
            None => (name, false),
        };
        let Some(known) = UsdLight::ATTRIBUTES.into_iter().find(|k| *k == name) else {
            continue;
        };
        if timed {
            sampling = Some(known);
        } else if let Some(a) = light.attribute(known) {
            a.constant = Some(numbers(value).ok_or_else(|| {
                refuse(
                    n,
                    format!("cannot read the value of {known}: {:?}", value.trim()),
                )
            })?);
        }
    }
    // Every time code any light is sampled at is a frame; a layer with none is one frame.
    let mut times: Vec<i64> = lights
        .iter()
        .flat_map(|l| l.intensity.samples.keys().copied())
        .collect();
    times.sort_unstable();
    times.dedup();
    if times.is_empty() {
        times.push(0);
    }
    let frames = times
        .iter()
        .map(|&t| {
            let records = lights
                .iter()
                .filter_map(|l| {
                    let intensity = *l.intensity.at(t)?.first()?;
                    let colour = l.colour.at(t).unwrap_or(&[1.0, 1.0, 1.0]);
                    let q = l.orient.at(t)?;
                    let lit = intensity > 0.0 && intensity.is_finite();
                    if !lit || colour.len() != 3 || q.len() != 4 {
                        return None;
                    }
                    let quat = DQuat::from_xyzw(q[1], q[2], q[3], q[0]).normalize();
                    let d = (quat * DVec3::Z).normalize();
                    Some(LightRecord {
                        direction: d.to_array(),
                        uv: crate::sphere::uv_from_direction(d),
                        rgb: std::array::from_fn(|c| intensity * colour[c]),
                        region: Region {
                            x0: 0,
                            y0: 0,
                            x1: 0,
                            y1: 0,
                        },
                        spread_degrees: l.angle.at(t).and_then(|a| a.first().copied()),
                        track: l.track,
                    })
                })
                .collect();
            (t, records)
        })
        .collect();
    Ok(lights_only(frames))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::usda::{write_usda, UsdOptions};

    fn tracked_file() -> LightsFile {
        let mut rgb = vec![[1.0f32, 0.9, 0.8]; 64 * 32];
        rgb[9 * 64 + 20] = [4000.0, 3500.0, 3000.0];
        let probe = crate::probe::Probe::new(64, 32, rgb).expect("a probe");
        let cut = crate::cut::cut_probe(
            &probe,
            &crate::cut::CutSettings::new(
                8,
                crate::cut::Placement::Centroid,
                crate::cut::Split::Variance,
            )
            .expect("settings"),
        );
        let record = |frame: i64| FrameRecord {
            frame,
            file: String::new(),
            width: 64,
            height: 32,
            total_rgb: crate::cut::total_rgb(&cut.lights),
            negative_pixels: 0,
            nonfinite_pixels: 0,
            energetic_pixels: cut.energetic_pixels,
            zero_energy: false,
            error_estimate: None,
            luminance: crate::probe::LUMINANCE,
            residual: None,
            lights: cut
                .lights
                .iter()
                .enumerate()
                .map(|(i, l)| LightRecord {
                    track: Some(i as u64),
                    ..LightRecord::from(l)
                })
                .collect(),
        };
        let mut file = lights_only(Vec::new());
        file.frames = vec![record(7), record(8)];
        file.tracking = Some(crate::temporal::track::MatchSettings::default());
        file
    }

    /// The USD layer and the CSV view read back to the file's lights: tracks and frames
    /// exactly, directions and rgb within the layer's f32 (the CSV's are exact).
    #[test]
    fn the_usd_layer_and_the_csv_view_read_back_to_the_lights() {
        let file = tracked_file();
        let mut usda = Vec::new();
        write_usda(&file, &UsdOptions::default(), &mut usda).expect("written");
        let back = from_usda(
            std::str::from_utf8(&usda).expect("text"),
            Path::new("t.usda"),
        )
        .expect("read");
        let mut csv = Vec::new();
        file.write_csv(&mut csv).expect("written");
        let exact =
            from_csv(std::str::from_utf8(&csv).expect("text"), Path::new("t.csv")).expect("read");
        for (got, want) in [(&back, &file), (&exact, &file)] {
            assert_eq!(got.frames.len(), 2);
            for (g, w) in got.frames.iter().zip(&want.frames) {
                assert_eq!(g.frame, w.frame);
                assert_eq!(g.lights.len(), w.lights.len());
                for (a, b) in g.lights.iter().zip(&w.lights) {
                    assert_eq!(a.track, b.track);
                    let (da, db) = (
                        DVec3::from_array(a.direction),
                        DVec3::from_array(b.direction),
                    );
                    assert!(crate::sphere::angle_between(da, db) < 1e-5, "{da} vs {db}");
                    for c in 0..3 {
                        assert!((a.rgb[c] - b.rgb[c]).abs() <= 1e-6 * b.rgb[c].abs().max(1e-3));
                    }
                }
            }
        }
        assert_eq!(exact.frames[0].lights, {
            let mut l = file.frames[0].lights.clone();
            for x in &mut l {
                x.spread_degrees = None;
            }
            l
        });
    }

    #[test]
    fn malformed_text_is_refused_with_its_line() {
        let bad = [
            ("t.csv", "frame,light\n"),
            ("t.csv", &format!("{CSV_HEADER}\n1,0,,1,0,0,0.5,0.5,1,1,1,0,0,1\n")),
            ("t.csv", &format!("{CSV_HEADER}\n1,0,,x,0,0,0.5,0.5,1,1,1,0,0,1,1\n")),
            ("t.usda", "not usd"),
            (
                "t.usda",
                "#usda 1.0\ndef DistantLight \"a\"\n{\n float inputs:intensity.timeSamples = {\n  1: nope,\n }\n}\n",
            ),
        ];
        for (name, text) in bad {
            let path = Path::new(name);
            let r = if name.ends_with("csv") {
                from_csv(text, path)
            } else {
                from_usda(text, path)
            };
            let e = r.expect_err(text).to_string();
            assert!(e.contains(name) && e.contains("line"), "{e}");
        }
    }
}
