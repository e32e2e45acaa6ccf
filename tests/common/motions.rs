//! Study sequences shared by the tests and `examples/stability_study.rs`.
#![allow(dead_code)]

use probecut::probe::Probe;

/// The sun fixture's sky (frame 1001 with each sun pixel replaced by the sky 4 rows above
/// it) under an antialiased sun disc of radius 1.6 px (the fixture sun's radiance, times
/// each pixel's covered area, 8×8 samples) whose centre moves 0.1 px (0.14°) per frame:
/// the slow sun.
pub fn slow_sun(fixture: &Probe, f: i64) -> Probe {
    let mut p = fixture.clone();
    for y in 0..p.height() {
        for x in 0..p.width() {
            if fixture.at(x, y)[0] > 100.0 {
                *p.at_mut(x, y) = fixture.at(x, y - 4);
            }
        }
    }
    let (cx, cy, radius) = (100.5 + 0.1 * f as f64, 43.5, 1.6);
    let sun = [4000.0f32, 3600.0, 3000.0];
    for y in 40..48 {
        for x in 95..110 {
            let c = covered(x as f64, y as f64, cx, cy, radius) as f32;
            let sky = p.at(x, y);
            *p.at_mut(x, y) = [0, 1, 2].map(|k| sky[k] * (1.0 - c) + sun[k] * c);
        }
    }
    p
}

/// The sequence kinds of the stability study, each 24 frames made from one base probe.
pub const KINDS: [&str; 6] = ["turn", "noise", "shadow", "sun", "drift", "lamp"];

/// The frame at which the `lamp` kind's lamp switches on.
pub const LAMP_ON: i64 = 12;

/// Frame `f` of sequence `kind` made from `base`:
/// - `turn`: the probe turning 0.25° per frame (linear interpolation in azimuth);
/// - `noise`: each pixel × (1 ± 3%), a different draw per frame;
/// - `shadow`: a soft shadow (down to 10%) of radius 12 px passing over the brightest pixel;
/// - `sun`: an antialiased sun (radius 1.6 px, a quarter of the probe's energy) moving
///   0.1 px (0.14° at 1024 px) per frame along a row 30° above the horizon;
/// - `drift`: the exposure drifting by ±¼ stop, 2^(¼ sin(2πf/24));
/// - `lamp`: a lamp (radius 3 px, a fifth of the probe's energy) below the horizon that
///   switches on at frame [`LAMP_ON`].
pub fn frame(kind: &str, base: &Probe, f: i64) -> Option<Probe> {
    Some(match kind {
        "turn" => base.turned(0.25 * f as f64),
        "noise" => noise(base, f),
        "shadow" => shadow(base, f),
        "sun" => {
            let (w, h) = (base.width() as f64, base.height() as f64);
            disc(base, 0.3 * w + 0.1 * f as f64, h / 3.0, 1.6, 0.25)
        }
        "drift" => {
            base.scaled(2f64.powf(0.25 * (std::f64::consts::TAU * f as f64 / 24.0).sin()) as f32)
        }
        "lamp" if f < LAMP_ON => base.clone(),
        "lamp" => {
            let (w, h) = (base.width() as f64, base.height() as f64);
            disc(base, 0.7 * w, 0.62 * h, 3.0, 0.2)
        }
        _ => return None,
    })
}

/// Each pixel × (1 ± 3%, uniform), a different draw per frame.
pub fn noise(b: &Probe, f: i64) -> Probe {
    noise_of(b, f, 0.03)
}

/// Each pixel × (1 ± `amount`, uniform with that standard deviation), a different draw per
/// frame.
pub fn noise_of(b: &Probe, f: i64, amount: f64) -> Probe {
    let mut p = b.clone();
    let mut seed = 0x9E37_79B9_7F4A_7C15u64 ^ (f as u64).wrapping_mul(0x1000_0000_01b3);
    for px in p.rgb_mut() {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
        *px = px.map(|c| c * (1.0 + amount * 3f64.sqrt() * (2.0 * u - 1.0)) as f32);
    }
    p
}

/// A soft shadow (down to 10%) of radius 12 px passing over the brightest pixel.
pub fn shadow(b: &Probe, f: i64) -> Probe {
    shadow_over(b, b, f)
}

/// [`shadow`] over `b`, passing over the brightest pixel of `of` (the same probe before a
/// turn, say).
pub fn shadow_over(b: &Probe, of: &Probe, f: i64) -> Probe {
    let i = (0..of.rgb().len())
        .max_by(|&x, &y| of.y(of.rgb()[x]).total_cmp(&of.y(of.rgb()[y])))
        .unwrap_or(0);
    let (sx, sy) = ((i % of.width()) as f64, (i / of.width()) as f64);
    let mut p = b.clone();
    let cx = sx - 36.0 + 3.0 * f as f64;
    for y in 0..p.height() {
        for x in 0..p.width() {
            let d = ((x as f64 - cx).powi(2) + (y as f64 - sy).powi(2)).sqrt();
            let shade = (0.1 + 0.9 * ((d - 12.0) / 6.0).clamp(0.0, 1.0)) as f32;
            *p.at_mut(x, y) = p.at(x, y).map(|c| c * shade);
        }
    }
    p
}

/// `b` with an antialiased white disc centred at pixel position (cx, cy) (continuous
/// coordinates) of `radius` px, bright enough to hold `share` of the result's energy.
pub fn disc(b: &Probe, cx: f64, cy: f64, radius: f64, share: f64) -> Probe {
    let mut p = b.clone();
    let total = {
        let t = b.total_rgb();
        b.luminance()[0] * t[0] + b.luminance()[1] * t[1] + b.luminance()[2] * t[2]
    };
    // The covered area of each pixel, 8×8 samples.
    let mut cover = Vec::new();
    let (x0, x1) = (
        (cx - radius).floor() as i64 - 1,
        (cx + radius).ceil() as i64 + 1,
    );
    let (y0, y1) = (
        (cy - radius).floor() as i64 - 1,
        (cy + radius).ceil() as i64 + 1,
    );
    for y in y0.max(0)..y1.min(b.height() as i64) {
        for x in x0..x1 {
            let c = covered(x as f64, y as f64, cx, cy, radius);
            if c > 0.0 {
                let xw = x.rem_euclid(b.width() as i64) as usize;
                cover.push((xw, y as usize, c));
            }
        }
    }
    let d_omega = probecut::sphere::row_solid_angles(b.width(), b.height());
    let area: f64 = cover.iter().map(|&(_, y, c)| c * d_omega[y]).sum();
    let radiance = (share / (1.0 - share) * total / area.max(1e-300)) as f32;
    for (x, y, c) in cover {
        let sky = p.at(x, y);
        *p.at_mut(x, y) = sky.map(|k| k * (1.0 - c as f32) + radiance * c as f32);
    }
    p
}

/// The share of pixel (x, y) (top-left corner) inside the disc of `radius` px centred at
/// (cx, cy), from 8×8 samples.
fn covered(x: f64, y: f64, cx: f64, cy: f64, radius: f64) -> f64 {
    let mut inside = 0;
    for j in 0..8 {
        for i in 0..8 {
            let (sx, sy) = (x + (i as f64 + 0.5) / 8.0, y + (j as f64 + 0.5) / 8.0);
            inside += i32::from((sx - cx).powi(2) + (sy - cy).powi(2) <= radius * radius);
        }
    }
    inside as f64 / 64.0
}

/// The combined shots of the stability study: several motions at once, as a real HDR-video
/// probe has them, each [`SHOT_FRAMES`] frames made from one base probe.
pub const SHOTS: [&str; 5] = [
    "turn+drift",
    "turn+drift+shadow+noise",
    "lamp+turn",
    "sun+drift",
    "turn+tilt",
];

/// Frames of a combined shot.
pub const SHOT_FRAMES: i64 = 32;

/// Degrees a combined shot's probe turns about +Y each frame (where it turns).
pub const SHOT_TURN: f64 = 0.3;

/// The exposure of a combined shot's frame f: ±15% over the shot, 1 + 0.15 sin(2πf/32).
pub fn exposure(f: i64) -> f32 {
    (1.0 + 0.15 * (std::f64::consts::TAU * f as f64 / SHOT_FRAMES as f64).sin()) as f32
}

/// How far the probe of `kind` (a single motion or a combined shot) has turned about +Y at
/// frame f, in degrees of longitude (towards +X): what its tracks should follow.
pub fn yaw(kind: &str, f: i64) -> f64 {
    match kind {
        "turn" => 0.25 * f as f64,
        k if k.contains("turn") => SHOT_TURN * f as f64,
        _ => 0.0,
    }
}

/// Frame `f` of a single motion ([`frame`]) or of a combined shot:
/// - `turn+drift`: turning [`SHOT_TURN`] per frame under the [`exposure`] drift;
/// - `turn+drift+shadow+noise`: that, with a soft shadow crossing the brightest spot as it
///   turns and each pixel × (1 ± 2%);
/// - `lamp+turn`: turning, with the `lamp` switching on at frame [`LAMP_ON`] (it turns with
///   the probe);
/// - `sun+drift`: the `sun` moving under the exposure drift;
/// - `turn+tilt`: turning, while the camera pitches (0 → 1.5°) and rolls (±1°) slowly.
pub fn shot(kind: &str, base: &Probe, f: i64) -> Option<Probe> {
    let yaw = yaw(kind, f);
    Some(match kind {
        "turn+drift" => base.turned(yaw).scaled(exposure(f)),
        "turn+drift+shadow+noise" => {
            noise_of(&shadow_over(base, base, f).turned(yaw), f, 0.02).scaled(exposure(f))
        }
        "lamp+turn" => frame("lamp", base, f)?.turned(yaw),
        "sun+drift" => frame("sun", base, f)?.scaled(exposure(f)),
        "turn+tilt" => {
            let t = f as f64 / (SHOT_FRAMES - 1) as f64;
            let pitch = 1.5 * t;
            let roll = (std::f64::consts::TAU * t).sin();
            rotated(base, yaw, pitch, roll)
        }
        _ => frame(kind, base, f)?,
    })
}

/// `b` seen by a camera turned `yaw` degrees about +Y (content towards larger longitude,
/// as [`Probe::turned`]), then pitched about +X and rolled about +Z by the given degrees:
/// each pixel samples `b` bilinearly (wrapping in longitude) in its rotated direction.
pub fn rotated(b: &Probe, yaw: f64, pitch: f64, roll: f64) -> Probe {
    use glam::{DMat3, DVec3};
    let (w, h) = (b.width(), b.height());
    // A direction d of the output sees b at R⁻¹ d.
    let r = DMat3::from_rotation_y(yaw.to_radians())
        * DMat3::from_rotation_x(pitch.to_radians())
        * DMat3::from_rotation_z(roll.to_radians());
    let inverse = r.transpose();
    let mut p = b.clone();
    for y in 0..h {
        for x in 0..w {
            let d: DVec3 = inverse * probecut::sphere::pixel_direction(x, y, w, h);
            let [u, v] = probecut::sphere::uv_from_direction(d);
            let (fx, fy) = (
                u * w as f64 - 0.5,
                (v * h as f64 - 0.5).clamp(0.0, h as f64 - 1.0),
            );
            let (x0, y0) = (fx.floor(), fy.floor());
            let (tx, ty) = ((fx - x0) as f32, (fy - y0) as f32);
            let xa = (x0 as i64).rem_euclid(w as i64) as usize;
            let xb = (xa + 1) % w;
            let ya = y0 as usize;
            let yb = (ya + 1).min(h - 1);
            let (a, bb, c, dd) = (b.at(xa, ya), b.at(xb, ya), b.at(xa, yb), b.at(xb, yb));
            *p.at_mut(x, y) = [0, 1, 2].map(|k| {
                (a[k] * (1.0 - tx) + bb[k] * tx) * (1.0 - ty)
                    + (c[k] * (1.0 - tx) + dd[k] * tx) * ty
            });
        }
    }
    p
}
