//! What the study programs share: the study motions (from the tests) and tracking.
#![allow(dead_code)]

#[path = "../../tests/common/motions.rs"]
pub mod motions;

use probecut::cut::Light;
use probecut::measure::flicker::TrackedFrame;
use probecut::temporal::track::{track_ids, MatchSettings};

/// The ten probes: the two shipped at 1024×512, and the eight of `more/` at 512×256.
pub const PROBES: [&str; 10] = [
    "courtyard",
    "sunrise",
    "more/apartment",
    "more/bridge",
    "more/dawn",
    "more/hall",
    "more/lobby",
    "more/park",
    "more/sunrise",
    "more/workshop",
];

/// Frames 0, 1, … of light sets, with track ids under the default matching.
pub fn tracked(lights: Vec<Vec<Light>>) -> Vec<TrackedFrame> {
    let refs: Vec<&[Light]> = lights.iter().map(Vec::as_slice).collect();
    let (ids, _) = track_ids(&refs, &MatchSettings::default()).expect("tracked");
    lights
        .into_iter()
        .zip(ids)
        .enumerate()
        .map(|(f, (lights, tracks))| TrackedFrame {
            frame: f as i64,
            lights,
            tracks,
        })
        .collect()
}
