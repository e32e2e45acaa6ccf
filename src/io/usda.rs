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
//!   largest of r, g, b and color is rgb / intensity, so the colour's largest component is
//!   1 (colour pickers clamp above 1). A light of zero energy has intensity 0 and colour
//!   white.
//! - `inputs:angle`: the angular diameter (degrees) of the light's lobe, as the lights file
//!   records it (`spread_degrees`: the uniform disc with the same mean resultant length as
//!   the light's energy, [`crate::light::lobe`]), at most 180.
//! - Time: time codes are frame numbers; `timeCodesPerSecond` and `framesPerSecond` are
//!   [`UsdOptions::fps`] (24 by default). A track has time samples only at the frames where
//!   it has a light, plus an intensity of 0 at the file's frame just before it appears and
//!   just after it goes (also around a gap), so a light is born and dies at zero intensity.
//!   Orientation, colour and angle are sampled where the track has a light only: USD holds
//!   the first and last values outside them, so nothing swings while a light is off.
//! - The layer's `defaultPrim` is the `ProbeLights` Xform, so a plain reference to the file
//!   composes the lights.
//! - `probecut:track` (custom int) holds the track id.
//! - With `extract --residual dome`, a DomeLight `residual` holds the residual images
//!   (`inputs:texture:file`, time-sampled per frame), intensity 1, no transform.

use crate::io::lights_file::{FrameRecord, LightRecord, LightsFile};
use glam::{DQuat, DVec3};
use std::collections::BTreeMap;
use std::io::Write;

/// The rotation taking local +Z to `direction`.
#[must_use]
pub fn orientation(direction: DVec3) -> DQuat {
    let d = direction.normalize_or_zero();
    if d == DVec3::ZERO {
        return DQuat::IDENTITY;
    }
    DQuat::from_rotation_arc(DVec3::Z, d)
}

/// Intensity and colour of a light's rgb: intensity = max(r, g, b) and colour = rgb /
/// intensity, so the colour's largest component is 1 (colour pickers clamp above 1) and
/// intensity × colour = rgb. A light of zero (or non-finite) energy has intensity 0 and
/// colour white.
#[must_use]
pub fn intensity_and_colour(rgb: [f64; 3]) -> (f64, [f64; 3]) {
    let m = rgb[0].max(rgb[1]).max(rgb[2]);
    if m > 0.0 && m.is_finite() {
        (m, rgb.map(|c| (c / m).max(0.0)))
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
        angle: l.spread_degrees_in(f.width, f.height),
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

/// How the USD layer is timed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UsdOptions {
    /// Frames per second: the layer's `timeCodesPerSecond` and `framesPerSecond`.
    pub fps: f64,
}

impl Default for UsdOptions {
    fn default() -> Self {
        UsdOptions { fps: 24.0 }
    }
}

/// Writes `file` as a USD text layer. A file with more than one frame must be tracked
/// (every light has a track id); Err names what is missing.
///
/// # Errors
///
/// What the writer returns.
pub fn write_usda(
    file: &LightsFile,
    options: &UsdOptions,
    out: &mut dyn Write,
) -> std::io::Result<()> {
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
        "    doc = \"probecut lights: {} frame(s), {}; rgb = intensity * color is irradiance at normal incidence\"",
        file.frames.len(),
        counts_asked(file)
    )?;
    writeln!(out, "    defaultPrim = \"ProbeLights\"")?;
    writeln!(out, "    upAxis = \"Y\"")?;
    writeln!(out, "    metersPerUnit = 1")?;
    if animated {
        writeln!(out, "    startTimeCode = {first}")?;
        writeln!(out, "    endTimeCode = {last}")?;
        writeln!(out, "    timeCodesPerSecond = {}", options.fps)?;
        writeln!(out, "    framesPerSecond = {}", options.fps)?;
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
    let domes: Vec<(i64, &str)> = file
        .frames
        .iter()
        .filter_map(|f| Some((f.frame, f.residual.as_ref()?.dome.as_deref()?)))
        .collect();
    if !domes.is_empty() {
        write_dome(out, &domes, animated)?;
    }
    writeln!(out, "}}")
}

/// The residual of `extract --residual dome` as a DomeLight: its lat-long image, frame by
/// frame, at intensity 1 and exposure 0 (the image's own radiance), with no transform (a
/// DomeLight's lat-long follows the OpenEXR convention in a Y-up stage, as the lights do).
/// The images are named relative to the layer (as the lights file names them from where
/// it is written).
fn write_dome(out: &mut dyn Write, domes: &[(i64, &str)], animated: bool) -> std::io::Result<()> {
    let asset = |name: &str| {
        if name.starts_with("../") || name.starts_with('/') {
            format!("@{name}@")
        } else {
            format!("@./{name}@")
        }
    };
    writeln!(out, "    def DomeLight \"residual\"")?;
    writeln!(out, "    {{")?;
    if animated {
        writeln!(out, "        asset inputs:texture:file.timeSamples = {{")?;
        for (frame, name) in domes {
            writeln!(out, "            {frame}: {},", asset(name))?;
        }
        writeln!(out, "        }}")?;
    } else {
        writeln!(
            out,
            "        asset inputs:texture:file = {}",
            asset(domes[0].1)
        )?;
    }
    writeln!(out, "        token inputs:texture:format = \"latlong\"")?;
    writeln!(out, "        float inputs:intensity = 1")?;
    writeln!(out, "        float inputs:exposure = 0")?;
    writeln!(out, "        custom string probecut:role = \"residual\"")?;
    writeln!(out, "    }}")
}

/// One track's prim: its samples where it has a light, and intensity 0 at the file's
/// frames next to those where it has none.
fn write_track(
    out: &mut dyn Write,
    id: u64,
    samples: &BTreeMap<i64, Sample>,
    frames: &[FrameRecord],
) -> std::io::Result<()> {
    let lit: Vec<(i64, Sample)> = samples.iter().map(|(&f, &s)| (f, s)).collect();
    // Intensity: the lit frames, and a zero at every unlit frame of the file that is next
    // to a lit one (the frame before a birth, the frame after a death).
    let mut intensity: Vec<(i64, f64)> = Vec::with_capacity(lit.len() + 2);
    for (i, f) in frames.iter().enumerate() {
        match samples.get(&f.frame) {
            Some(s) => intensity.push((f.frame, s.intensity)),
            None => {
                let lit_at = |j: Option<usize>| {
                    j.and_then(|j| frames.get(j))
                        .is_some_and(|g| samples.contains_key(&g.frame))
                };
                if lit_at(i.checked_sub(1)) || lit_at(Some(i + 1)) {
                    intensity.push((f.frame, 0.0));
                }
            }
        }
    }
    write_light(
        out,
        &format!("track_{id}"),
        Some(id),
        Values::Animated {
            lit: &lit,
            intensity: &intensity,
        },
    )
}

/// A light's values: one set, or time samples.
enum Values<'a> {
    Still(Sample),
    Animated {
        /// Every value at the frames where the track has a light.
        lit: &'a [(i64, Sample)],
        /// Intensity at those frames and the zeros around them.
        intensity: &'a [(i64, f64)],
    },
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
        Values::Animated { lit, .. } => {
            writeln!(out, "        {decl}.timeSamples = {{")?;
            for (frame, s) in lit.iter() {
                writeln!(out, "            {frame}: {},", value(s))?;
            }
            writeln!(out, "        }}")
        }
    };
    writeln!(out, "    def DistantLight \"{name}\"")?;
    writeln!(out, "    {{")?;
    attr(out, "float inputs:angle", &|s| (s.angle as f32).to_string())?;
    attr(out, "color3f inputs:color", &|s| colour(s.colour))?;
    match &values {
        Values::Still(s) => writeln!(
            out,
            "        float inputs:intensity = {}",
            s.intensity as f32
        )?,
        Values::Animated { intensity, .. } => {
            writeln!(out, "        float inputs:intensity.timeSamples = {{")?;
            for (frame, i) in intensity.iter() {
                writeln!(out, "            {frame}: {},", *i as f32)?;
            }
            writeln!(out, "        }}")?;
        }
    }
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

/// What the lights per frame were, for the layer's doc: the count asked, or under a budget
/// the counts that came out and what was asked ("38-44 lights per frame (--max-error 1%,
/// at most 1024)").
fn counts_asked(file: &LightsFile) -> String {
    let s = &file.settings;
    let (least, most) = file.light_counts();
    let came = if least == most {
        format!("{most} lights per frame")
    } else {
        format!("{least}-{most} lights per frame")
    };
    let mut asked = Vec::new();
    if let Some(e) = s.max_error {
        asked.push(format!("--max-error {}%", 100.0 * e));
        if let Some(m) = s.max_lights {
            asked.push(format!("at most {m}"));
        }
    }
    if let Some(share) = s.min_share {
        asked.push(format!("{} cut, --min-share {}%", s.lights, 100.0 * share));
    }
    if asked.is_empty() {
        format!("{} lights per frame requested", s.lights)
    } else {
        format!("{came} ({})", asked.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::Region;

    #[test]
    fn angles_and_orientations() {
        // A record without a lobe: the disc of its region. The whole frame is the whole
        // sphere, capped at 180°; the upper half is a hemisphere, a disc of 180°; a
        // half of that (half the longitudes) 120°: 1 − cos 60° = Ω/2π = ½.
        let record = |r: Region| LightRecord {
            direction: [0.0, 1.0, 0.0],
            uv: [0.5, 0.0],
            rgb: [1.0; 3],
            region: r,
            spread_degrees: None,
            track: None,
        };
        for (r, want) in [
            (Region::new(0, 0, 64, 32), 180.0),
            (Region::new(0, 0, 64, 16), 180.0),
            (Region::new(0, 0, 32, 16), 120.0),
        ] {
            let got = record(r).spread_degrees_in(64, 32);
            assert!((got - want).abs() < 1e-9, "{r:?}: {got}");
        }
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
        assert_eq!((i, c), (2.0, [1.0, 0.5, 0.25]));
        assert_eq!(intensity_and_colour([0.0; 3]), (0.0, [1.0; 3]));
    }
}
