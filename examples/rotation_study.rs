//! Stability of per-frame cuts, track smoothing and the coherent cut (with either split
//! rule: `coherent` balances energy, `coherent-v` spread per light) at 64 lights over 24
//! frames made from a shipped probe, against exact integration of every frame:
//! `cargo run --release --example rotation_study -- PROBE MOTION`
//! with PROBE `courtyard` or `sunrise` and MOTION one of
//! - `rotate`: the probe turning 0.25° per frame (linear interpolation in azimuth); the
//!   rigid ideal (frame 0's lights turned with it) is shown too;
//! - `noise`: the probe static, each pixel scaled by 1 + 3% Gaussian-like noise per frame;
//! - `shadow`: a soft shadow (down to 10%) passing over the brightest pixel.
//!
//! PROBE `sun` takes the shipped fixture `sequences/sun` as it is (a small sun moving one
//! pixel per frame over a still sky; there is no rigid ideal), or with MOTION `slow` the
//! fixture's sky under an antialiased sun moving 0.1 px (0.14°) per frame.
//!
//! `rigid` turns the per-frame cut's frame 0, `rigid-v` the variance coherent cut's.
//! With `PER_FRAME=1` it also prints each frame's diffuse error, per-frame against
//! coherent.
#[path = "../tests/common/motions.rs"]
mod motions;

use probecut::cut::{CutSettings, Placement, Split, Workspace};
use probecut::io::frame::read_frame;
use probecut::measure::flicker::{measure, ExactFrame, TrackedFrame};
use probecut::probe::NonFinite;
use probecut::temporal::smooth::{smooth, SmoothSettings};
use probecut::temporal::track::{track_ids, MatchSettings};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let name = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "courtyard".into());
    let motion = std::env::args().nth(2).unwrap_or_else(|| "rotate".into());
    let step = 0.25;
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(if name == "sun" {
        "sequences/sun/sun.1001.exr".to_string()
    } else {
        format!("sequences/probes/{name}.exr")
    });
    let mut base = read_frame(&src, &Default::default())?;
    base.sanitize(NonFinite::Error)
        .map_err(|n| format!("{n} non-finite"))?;
    let settings = CutSettings {
        lights: 64,
        placement: Placement::Centroid,
        split: probecut::cut::Split::Median,
    };
    let mut ws = Workspace::default();
    let (mut frames, mut coherent, mut rigid, mut exact, mut totals) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut coherent_v, mut rigid_v) = (Vec::new(), Vec::new());
    let (mut tree, mut tree_v) = (None, None);
    // The brightest pixel, for the shadow.
    let (sx, sy) = {
        let i = (0..base.rgb.len())
            .max_by(|&a, &b| {
                probecut::probe::luminance(base.rgb[a])
                    .total_cmp(&probecut::probe::luminance(base.rgb[b]))
            })
            .unwrap_or(0);
        ((i % base.width) as f64, (i / base.width) as f64)
    };
    let mut seed = 0x9E3779B97F4A7C15u64;
    for f in 0..24 {
        let p = match motion.as_str() {
            "slow" if name == "sun" => motions::slow_sun(&base, f),
            _ if name == "sun" => {
                let mut p = read_frame(
                    &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                        .join(format!("sequences/sun/sun.{}.exr", 1001 + f)),
                    &Default::default(),
                )?;
                p.sanitize(NonFinite::Error)
                    .map_err(|n| format!("{n} non-finite"))?;
                p
            }
            "rotate" => base.turned(step * f as f64),
            "noise" => {
                let mut p = base.clone();
                for px in &mut p.rgb {
                    // Sum of 4 uniforms: near-Gaussian, σ = 3%.
                    let mut g = 0.0;
                    for _ in 0..4 {
                        seed ^= seed << 13;
                        seed ^= seed >> 7;
                        seed ^= seed << 17;
                        g += (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                    }
                    let k = (1.0 + 0.03 * g * 3f64.sqrt()) as f32;
                    *px = px.map(|c| c * k);
                }
                p
            }
            "shadow" => {
                // A soft-edged disc of radius 12 px crossing the sun from left to right.
                let mut p = base.clone();
                let cx = sx - 36.0 + 3.0 * f as f64;
                for y in 0..p.height {
                    for x in 0..p.width {
                        let d = ((x as f64 - cx).powi(2) + (y as f64 - sy).powi(2)).sqrt();
                        let shade = 0.1 + 0.9 * ((d - 12.0) / 6.0).clamp(0.0, 1.0);
                        let px = p.at_mut(x, y);
                        *px = px.map(|c| c * shade as f32);
                    }
                }
                p
            }
            other => {
                return Err(format!("unknown motion {other:?}: rotate, noise or shadow").into())
            }
        };
        let lights = ws.cut(&p, &settings).lights;
        let (c, t) = ws.coherent_tabled(&p, 64, Split::Median, tree.as_ref());
        tree = Some(t);
        let (cv, tv) = ws.coherent_tabled(&p, 64, Split::Variance, tree_v.as_ref());
        tree_v = Some(tv);
        coherent_v.push(TrackedFrame {
            frame: f,
            lights: cv.lights,
            tracks: Vec::new(),
        });
        totals.push(probecut::cut::total_rgb(&lights));
        exact.push(ExactFrame::of(&p));
        frames.push(TrackedFrame {
            frame: f,
            lights,
            tracks: Vec::new(),
        });
        coherent.push(TrackedFrame {
            frame: f,
            lights: c.lights,
            tracks: Vec::new(),
        });
    }
    // The rigid ideal: frame 0's lights turned with the environment (the per-frame cut's,
    // and the variance-split coherent cut's own).
    let turn = |first: &[probecut::cut::Light], out: &mut Vec<TrackedFrame>| {
        for f in 0..24 {
            let lights: Vec<probecut::cut::Light> = first
                .iter()
                .map(|l| {
                    let [u, v] = l.uv();
                    let u = (u - step * f as f64 / 360.0).rem_euclid(1.0);
                    probecut::cut::Light {
                        direction: probecut::sphere::direction_from_uv(u, v),
                        ..*l
                    }
                })
                .collect();
            let n = lights.len() as u64;
            out.push(TrackedFrame {
                frame: f,
                lights,
                tracks: (0..n).collect(),
            });
        }
    };
    turn(&frames[0].lights, &mut rigid);
    turn(&coherent_v[0].lights, &mut rigid_v);
    for set in [&mut frames, &mut coherent, &mut coherent_v] {
        let refs: Vec<&[probecut::cut::Light]> = set.iter().map(|f| f.lights.as_slice()).collect();
        let (ids, _) = track_ids(&refs, &MatchSettings::default());
        for (f, t) in set.iter_mut().zip(ids) {
            f.tracks = t;
        }
    }
    let row = |label: &str, s: &probecut::measure::flicker::Summary| {
        let o = |v: Option<f64>| v.map(|v| format!("{v:.7}")).unwrap_or_default();
        println!(
            "{label:<10} jitter {:.3}° churn {:.2} | diffuse tv {} excess {} err {} | glossy tv {} excess {} err {}",
            s.jitter_deg,
            s.churn,
            o(s.diffuse_tv_ratio),
            o(s.diffuse_excess_flicker),
            o(s.diffuse_error),
            o(s.glossy_tv_ratio),
            o(s.glossy_excess_flicker),
            o(s.glossy_error)
        );
    };
    println!("{name}, {motion}, 64 lights, 24 frames");
    row("per-frame", &measure(&frames, Some(&exact)).summary);
    row(
        "smoothed",
        &measure(
            &smooth(&frames, &totals, &SmoothSettings::default()),
            Some(&exact),
        )
        .summary,
    );
    row("coherent", &measure(&coherent, Some(&exact)).summary);
    row("coherent-v", &measure(&coherent_v, Some(&exact)).summary);
    if motion == "rotate" && name != "sun" {
        row("rigid", &measure(&rigid, Some(&exact)).summary);
        row("rigid-v", &measure(&rigid_v, Some(&exact)).summary);
    }
    if std::env::var("PER_FRAME").is_ok() {
        let a = measure(&frames, Some(&exact));
        let b = measure(&coherent, Some(&exact));
        for (x, y) in a.frames.iter().zip(&b.frames) {
            println!(
                "frame {:2}: diffuse error per-frame {:.5} coherent {:.5}",
                x.frame,
                x.diffuse_error.unwrap_or(0.0),
                y.diffuse_error.unwrap_or(0.0)
            );
        }
    }
    Ok(())
}
