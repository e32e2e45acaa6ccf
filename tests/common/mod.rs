//! Shared helpers for the integration tests.
#![allow(dead_code)]

pub mod motions;
pub mod tempdir;

use probecut::io::frame::{read_frame, ReadOptions};
use probecut::probe::{NonFinite, Probe};
use std::path::{Path, PathBuf};

/// The repository's root (where the README's commands run).
pub fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Runs the probecut binary with `args` in `cwd`.
pub fn probecut_in(args: &[&str], cwd: &Path) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_probecut"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("the binary runs")
}

/// Runs the probecut binary with `args` in the repository's root.
pub fn probecut(args: &[&str]) -> std::process::Output {
    probecut_in(args, repo())
}

/// A path under the repository's `sequences/` fixtures.
pub fn fixture(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("sequences")
        .join(rel)
}

/// Reads and sanitises a fixture frame (negatives to zero, non-finite refused).
pub fn load(rel: &str) -> Probe {
    let mut p = read_frame(&fixture(rel), &ReadOptions::default())
        .unwrap_or_else(|e| panic!("fixture {rel}: {e}"));
    p.sanitize(NonFinite::Error)
        .unwrap_or_else(|n| panic!("fixture {rel}: {n} non-finite pixels"));
    p
}

/// A smooth synthetic sky: brighter towards +Y and towards one azimuth, never zero.
pub fn smooth_sky(width: usize, height: usize) -> Probe {
    let mut p = Probe::constant(width, height, [0.0; 3]);
    for y in 0..height {
        for x in 0..width {
            let d = probecut::sphere::pixel_direction(x, y, width, height);
            let l = 1.0 + 0.8 * d.y + 0.4 * d.x;
            *p.at_mut(x, y) = [l as f32 * 0.9, l as f32, l as f32 * 1.2];
        }
    }
    p
}

/// Relative difference |a − b| / |b|, per channel, largest.
pub fn rel3(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3)
        .map(|c| {
            if b[c] == 0.0 {
                a[c].abs()
            } else {
                ((a[c] - b[c]) / b[c]).abs()
            }
        })
        .fold(0.0, f64::max)
}

/// Frames 1001, 1002, … of light sets, with track ids from
/// [`probecut::temporal::track::track_ids`] under `settings`.
pub fn tracked(
    frames: Vec<Vec<probecut::cut::Light>>,
    settings: &probecut::temporal::track::MatchSettings,
) -> Vec<probecut::measure::flicker::TrackedFrame> {
    let refs: Vec<&[probecut::cut::Light]> = frames.iter().map(|f| f.as_slice()).collect();
    let (ids, _) = probecut::temporal::track::track_ids(&refs, settings).expect("tracked");
    frames
        .into_iter()
        .zip(ids)
        .enumerate()
        .map(
            |(f, (lights, tracks))| probecut::measure::flicker::TrackedFrame {
                frame: 1001 + f as i64,
                lights,
                tracks,
            },
        )
        .collect()
}

/// The median cut's `n` lights of a sanitised probe, centroid placement.
pub fn median_lights(p: &Probe, n: usize) -> Vec<probecut::cut::Light> {
    use probecut::cut::{cut_probe, CutSettings, Placement, Split};
    cut_probe(
        p,
        &CutSettings::new(n, Placement::Centroid, Split::Median).expect("valid settings"),
    )
    .lights
}

/// `probecut extract INPUT -n 64 --residual KIND -q -o OUT EXTRA…` in the repository's root.
pub fn extract_residual(
    input: &str,
    kind: &str,
    out: &str,
    extra: &[&str],
) -> std::process::Output {
    let mut args = vec![
        "extract",
        input,
        "-n",
        "64",
        "--residual",
        kind,
        "-q",
        "-o",
        out,
    ];
    args.extend_from_slice(extra);
    probecut(&args)
}
