//! Stability of per-frame cuts and of track smoothing on the shipped courtyard probe turning
//! 0.25° per frame (24 frames, linear interpolation in azimuth), at 64 lights:
//! `cargo run --release --example rotation_study`
use probecut::cut::{CutSettings, Placement, Workspace};
use probecut::io::frame::read_frame;
use probecut::measure::flicker::{measure, ExactFrame, TrackedFrame};
use probecut::probe::{NonFinite, Probe};
use probecut::temporal::smooth::{smooth, SmoothSettings};
use probecut::temporal::track::{track_ids, MatchSettings};

/// The probe turned about +Y by `degrees` (columns resampled linearly, wrapping the seam).
fn rotated(p: &Probe, degrees: f64) -> Probe {
    let shift = degrees / 360.0 * p.width as f64;
    let mut out = Probe::constant(p.width, p.height, [0.0; 3]);
    for y in 0..p.height {
        for x in 0..p.width {
            let sx = x as f64 + shift;
            let x0 = sx.floor();
            let t = (sx - x0) as f32;
            let a = p.at((x0 as usize) % p.width, y);
            let b = p.at((x0 as usize + 1) % p.width, y);
            *out.at_mut(x, y) = [0, 1, 2].map(|c| a[c] * (1.0 - t) + b[c] * t);
        }
    }
    out
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let name = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "courtyard".into());
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("sequences/probes/{name}.exr"));
    let mut base = read_frame(&src, &Default::default())?;
    base.sanitize(NonFinite::Error)
        .map_err(|n| format!("{n} non-finite"))?;
    let settings = CutSettings {
        lights: 64,
        placement: Placement::Centroid,
    };
    let mut ws = Workspace::default();
    let (mut frames, mut exact, mut totals) = (Vec::new(), Vec::new(), Vec::new());
    for f in 0..24 {
        let p = rotated(&base, 0.25 * f as f64);
        let lights = ws.cut(&p, &settings).lights;
        totals.push(probecut::cut::total_rgb(&lights));
        exact.push(ExactFrame::of(&p));
        frames.push(TrackedFrame {
            frame: f,
            lights,
            tracks: Vec::new(),
        });
    }
    let refs: Vec<&[probecut::cut::Light]> = frames.iter().map(|f| f.lights.as_slice()).collect();
    let (ids, _) = track_ids(&refs, &MatchSettings::default());
    for (f, t) in frames.iter_mut().zip(ids) {
        f.tracks = t;
    }
    let raw = measure(&frames, Some(&exact)).summary;
    let smoothed = measure(
        &smooth(&frames, &totals, &SmoothSettings::default()),
        Some(&exact),
    )
    .summary;
    println!(
        "{name}, 0.25°/frame, 64 lights:\n{:#?}\n--- smoothed:\n{:#?}",
        raw, smoothed
    );
    Ok(())
}
