//! The lights as a USD text layer (`.usda`): one `UsdLux` `DistantLight` per track (or per
//! light, for a single untracked frame), animated with one time sample per frame.
//!
//! Conventions:
//! - Axes: probecut's directions are used as USD world coordinates unchanged: +Y up
//!   (`upAxis = "Y"`), the probe's centre along +Z, u = 0.25 along +X: OpenEXR's lat-long
//!   convention, which a UsdLux DomeLight textured with the same image follows, so the
//!   lights land on the dome's bright spots.
//! - A DistantLight shines along its local −Z. Its `xformOp:orient` is the shortest rotation
//!   taking local +Z to the light's direction (towards the light), so the light travels
//!   along −direction, from the light towards the scene.
//! - Brightness: `inputs:normalize = true`, under which a DistantLight's
//!   `inputs:intensity × inputs:color` is the irradiance it delivers at normal incidence.
//!   That is exactly a probecut light's `rgb` (Σ L·dΩ over its region): intensity is the
//!   luminance Y of rgb, and color is rgb / Y (luminance 1). A light of zero energy has
//!   intensity 0 and colour white.
//! - `inputs:angle`: the angular diameter (degrees) of the disc with the region's solid
//!   angle Ω = Δφ·(cos θ₀ − cos θ₁): 2·acos(1 − Ω/2π), capped just below 360.
//! - Time: time codes are frame numbers (`timeCodesPerSecond = 24`). In a frame where a
//!   track has no light, its intensity is 0 and its orientation, colour and angle hold the
//!   nearest frame's values, so nothing swings while it is off.
//! - `probecut:track` (custom int) holds the track id.

use crate::cut::Region;
use crate::io::lights_file::{FrameRecord, LightRecord, LightsFile};
use crate::probe::LUMINANCE;
use glam::{DQuat, DVec3};
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::io::Write;

/// Angular diameter (degrees) of the disc with the solid angle of `region` in a W×H frame.
pub fn region_angle_degrees(region: Region, width: usize, height: usize) -> f64 {
    if width == 0 || height == 0 {
        return 0.0;
    }
    let dphi = 2.0 * PI * region.width() as f64 / width as f64;
    let (t0, t1) = (
        PI * region.y0 as f64 / height as f64,
        PI * region.y1 as f64 / height as f64,
    );
    let omega = dphi * (t0.cos() - t1.cos());
    let c = (1.0 - omega / (2.0 * PI)).clamp(-1.0, 1.0);
    (2.0 * c.acos()).to_degrees().min(359.9)
}

/// The rotation taking local +Z to `direction`.
pub fn orientation(direction: DVec3) -> DQuat {
    let d = direction.normalize_or_zero();
    if d == DVec3::ZERO {
        return DQuat::IDENTITY;
    }
    DQuat::from_rotation_arc(DVec3::Z, d)
}

/// Intensity (luminance) and colour (rgb / luminance) of a light's rgb.
pub fn intensity_and_colour(rgb: [f64; 3]) -> (f64, [f64; 3]) {
    let y = LUMINANCE[0] * rgb[0] + LUMINANCE[1] * rgb[1] + LUMINANCE[2] * rgb[2];
    if y > 0.0 && y.is_finite() {
        (y, rgb.map(|c| c / y))
    } else {
        (0.0, [1.0; 3])
    }
}

/// One light's values at one frame.
#[derive(Clone, Copy)]
struct Sample {
    orient: DQuat,
    intensity: f64,
    colour: [f64; 3],
    angle: f64,
}

fn sample(l: &LightRecord, f: &FrameRecord) -> Sample {
    let (intensity, colour) = intensity_and_colour(l.rgb);
    Sample {
        orient: orientation(DVec3::from_array(l.direction)),
        intensity,
        colour,
        angle: region_angle_degrees(l.region, f.width, f.height),
    }
}

fn quat(q: DQuat) -> String {
    format!(
        "({}, {}, {}, {})",
        q.w as f32, q.x as f32, q.y as f32, q.z as f32
    )
}

fn colour(c: [f64; 3]) -> String {
    format!("({}, {}, {})", c[0] as f32, c[1] as f32, c[2] as f32)
}

/// Writes `file` as a USD text layer. A file with more than one frame must be tracked
/// (every light has a track id); Err names what is missing.
pub fn write_usda(file: &LightsFile, out: &mut dyn Write) -> std::io::Result<()> {
    let animated = file.frames.len() > 1;
    if animated && !file.is_tracked() {
        return Err(std::io::Error::other(
            "a lights file of several frames needs track ids for USD (run `probecut track`)",
        ));
    }
    let (first, last) = (
        file.frames.first().map_or(0, |f| f.frame),
        file.frames.last().map_or(0, |f| f.frame),
    );
    writeln!(out, "#usda 1.0")?;
    writeln!(out, "(")?;
    writeln!(
        out,
        "    doc = \"probecut lights: {} frame(s), {} lights per frame requested; rgb = intensity * color is irradiance at normal incidence\"",
        file.frames.len(),
        file.settings.lights
    )?;
    writeln!(out, "    upAxis = \"Y\"")?;
    writeln!(out, "    metersPerUnit = 1")?;
    if animated {
        writeln!(out, "    startTimeCode = {first}")?;
        writeln!(out, "    endTimeCode = {last}")?;
        writeln!(out, "    timeCodesPerSecond = 24")?;
    }
    writeln!(out, ")")?;
    writeln!(out)?;
    writeln!(out, "def Xform \"ProbeLights\"")?;
    writeln!(out, "{{")?;
    if animated {
        // Track id → its samples by frame.
        let mut tracks: BTreeMap<u64, BTreeMap<i64, Sample>> = BTreeMap::new();
        for f in &file.frames {
            for l in &f.lights {
                if let Some(t) = l.track {
                    tracks.entry(t).or_default().insert(f.frame, sample(l, f));
                }
            }
        }
        for (id, samples) in &tracks {
            write_track(out, *id, samples, &file.frames)?;
        }
    } else if let Some(f) = file.frames.first() {
        for (i, l) in f.lights.iter().enumerate() {
            let name = match l.track {
                Some(t) => format!("track_{t}"),
                None => format!("light_{i}"),
            };
            write_light(out, &name, l.track, Values::Still(sample(l, f)))?;
        }
    }
    writeln!(out, "}}")
}

/// One track's prim with a sample at every frame of the file.
fn write_track(
    out: &mut dyn Write,
    id: u64,
    samples: &BTreeMap<i64, Sample>,
    frames: &[FrameRecord],
) -> std::io::Result<()> {
    // At a frame without the track: the nearest frame's sample (the earlier on ties), off.
    let at = |frame: i64| -> Sample {
        if let Some(s) = samples.get(&frame) {
            return *s;
        }
        let before = samples.range(..frame).next_back();
        let after = samples.range(frame..).next();
        let nearest = match (before, after) {
            (Some(b), Some(a)) => {
                if frame - b.0 <= a.0 - frame {
                    b.1
                } else {
                    a.1
                }
            }
            (Some(b), None) => b.1,
            (None, Some(a)) => a.1,
            (None, None) => {
                return Sample {
                    orient: DQuat::IDENTITY,
                    intensity: 0.0,
                    colour: [1.0; 3],
                    angle: 0.0,
                }
            }
        };
        Sample {
            intensity: 0.0,
            ..*nearest
        }
    };
    let all: Vec<(i64, Sample)> = frames.iter().map(|f| (f.frame, at(f.frame))).collect();
    write_light(
        out,
        &format!("track_{id}"),
        Some(id),
        Values::Animated(&all),
    )
}

/// A light's values: one set, or one per frame.
enum Values<'a> {
    Still(Sample),
    Animated(&'a [(i64, Sample)]),
}

/// One DistantLight prim: each attribute a plain value or time samples.
fn write_light(
    out: &mut dyn Write,
    name: &str,
    track: Option<u64>,
    values: Values,
) -> std::io::Result<()> {
    let attr = |out: &mut dyn Write, decl: &str, value: &dyn Fn(&Sample) -> String| match &values {
        Values::Still(s) => writeln!(out, "        {decl} = {}", value(s)),
        Values::Animated(all) => {
            writeln!(out, "        {decl}.timeSamples = {{")?;
            for (frame, s) in all.iter() {
                writeln!(out, "            {frame}: {},", value(s))?;
            }
            writeln!(out, "        }}")
        }
    };
    writeln!(out, "    def DistantLight \"{name}\"")?;
    writeln!(out, "    {{")?;
    attr(out, "float inputs:angle", &|s| (s.angle as f32).to_string())?;
    attr(out, "color3f inputs:color", &|s| colour(s.colour))?;
    attr(out, "float inputs:intensity", &|s| {
        (s.intensity as f32).to_string()
    })?;
    writeln!(out, "        bool inputs:normalize = 1")?;
    attr(out, "quatf xformOp:orient", &|s| quat(s.orient))?;
    writeln!(
        out,
        "        uniform token[] xformOpOrder = [\"xformOp:orient\"]"
    )?;
    if let Some(t) = track {
        writeln!(out, "        custom int64 probecut:track = {t}")?;
    }
    writeln!(out, "    }}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_and_orientations() {
        // The whole frame is the whole sphere: capped below 360°.
        assert!((region_angle_degrees(Region::new(0, 0, 64, 32), 64, 32) - 359.9).abs() < 1e-9);
        // The upper half is a hemisphere: a disc of 180°.
        assert!((region_angle_degrees(Region::new(0, 0, 64, 16), 64, 32) - 180.0).abs() < 1e-9);
        for d in [
            DVec3::X,
            DVec3::NEG_Z,
            DVec3::new(0.3, -0.8, 0.52).normalize(),
            DVec3::NEG_Z * 1.0,
        ] {
            let q = orientation(d);
            assert!((q * DVec3::Z - d).length() < 1e-12, "{d}");
        }
        // Straight down the −Z axis (the antiparallel case) still maps +Z onto it.
        assert!((orientation(DVec3::NEG_Z) * DVec3::Z - DVec3::NEG_Z).length() < 1e-12);
        let (i, c) = intensity_and_colour([2.0, 1.0, 0.5]);
        assert!(
            (LUMINANCE[0] * c[0] + LUMINANCE[1] * c[1] + LUMINANCE[2] * c[2] - 1.0).abs() < 1e-12
        );
        assert!((c[0] * i - 2.0).abs() < 1e-12);
    }
}
