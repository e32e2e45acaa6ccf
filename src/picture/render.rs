//! `probecut render`, the paper's Fig. 2: a sphere lit by the frame, once by exact
//! integration over every pixel and once per light set, with a false-colour difference
//! under each light panel and its RMS error printed. Two rows: a diffuse sphere
//! (irradiance E(n)), and a glossy one (the normalised Phong lobe of exponent 32 around the
//! mirror direction), since that is where point lights show. Noise-free by construction: it
//! evaluates irradiance at each pixel's normal, it does not trace paths.
//!
//! The view is orthographic from +Z (the probe's centre, u = 0.5) towards −Z, +Y up, so the
//! visible half of the sphere faces the middle half of the probe.

use super::{srgb8, text, text_width};
use crate::light::Light;
use crate::measure::irradiance::{exact_lobe, lights_lobe, luminance3, Lobe, GLOSSY_EXPONENT};
use crate::probe::Probe;
use glam::DVec3;
use image::{Rgb, RgbImage};

/// One panel's error against the exact panel of its row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PanelError {
    /// Lights in the set.
    pub lights: usize,
    /// Diffuse row: RMS over the sphere's pixels of the luminance difference, relative to
    /// the exact panel's mean luminance.
    pub diffuse_rms: f64,
    /// Glossy row: the same.
    pub glossy_rms: f64,
}

/// The sphere's pixels: (column, row) in a `size × size` panel and the normal there.
#[must_use]
pub fn sphere_normals(size: u32) -> Vec<(u32, u32, DVec3)> {
    let mut out = Vec::new();
    let r = size as f64 / 2.0;
    for py in 0..size {
        for px in 0..size {
            let x = (px as f64 + 0.5 - r) / r;
            let y = (r - py as f64 - 0.5) / r;
            let z2 = 1.0 - x * x - y * y;
            if z2 > 0.0 {
                out.push((px, py, DVec3::new(x, y, z2.sqrt())));
            }
        }
    }
    out
}

/// The mirror direction of the view (towards +Z) about a normal: 2(n·v)n − v.
fn mirror(n: DVec3) -> DVec3 {
    let v = DVec3::Z;
    (2.0 * n.dot(v) * n - v).normalize()
}

/// The largest of the nice values (1, 2, 5 × 10^k) not below `v`, for the difference scale.
fn nice_ceiling(v: f64) -> f64 {
    if !(v.is_finite() && v > 0.0) {
        return 0.01;
    }
    let e = v.log10().floor();
    let base = 10f64.powf(e);
    for m in [1.0, 2.0, 5.0, 10.0] {
        if m * base >= v * (1.0 - 1e-12) {
            return m * base;
        }
    }
    10.0 * base
}

/// A diverging false colour for d in [−1, 1]: blue below zero, white at zero, red above.
fn diverging(d: f64) -> [u8; 3] {
    let d = if d.is_nan() { 0.0 } else { d.clamp(-1.0, 1.0) };
    let fade = |t: f64| srgb8(1.0 - t);
    if d >= 0.0 {
        [255, fade(d), fade(d)]
    } else {
        [fade(-d), fade(-d), 255]
    }
}

const BACKGROUND: [u8; 3] = [40, 40, 40];
/// Space around panels, the caption under each, and the title above them (pixels).
const PAD: u32 = 8;
const CAPTION: u32 = 24;
const TITLE: u32 = 30;

/// Top-left corner of the panel in `row` (0 diffuse, 1 its difference, 2 glossy, 3 its
/// difference) and `col` (0 exact, then each light set) for spheres `size` pixels across.
#[must_use]
pub fn panel_origin(row: u32, col: u32, size: u32) -> (u32, u32) {
    (
        PAD + col * (size + PAD),
        TITLE + row * (size + CAPTION + PAD) + PAD,
    )
}
const LABEL: [u8; 3] = [235, 235, 235];

/// The figure: columns "exact" then each light set; rows diffuse, its difference, glossy,
/// its difference. Returns the picture and each light set's errors.
pub fn render(
    probe: &Probe,
    sets: &[(usize, Vec<Light>)],
    size: u32,
) -> (RgbImage, Vec<PanelError>) {
    let size = size.max(8);
    let pixels = sphere_normals(size);
    let normals: Vec<DVec3> = pixels.iter().map(|p| p.2).collect();
    let mirrors: Vec<DVec3> = normals.iter().map(|n| mirror(*n)).collect();
    let glossy = Lobe::Phong(GLOSSY_EXPONENT);
    let rows: [(Lobe, &[DVec3], &str); 2] = [
        (Lobe::Diffuse, &normals, "diffuse"),
        (glossy, &mirrors, "glossy"),
    ];
    let cols = 1 + sets.len() as u32;
    let width = PAD + cols * (size + PAD);
    let height = panel_origin(4, 0, size).1;
    let mut img = RgbImage::from_pixel(width, height, Rgb(BACKGROUND));
    let mut errors: Vec<PanelError> = sets
        .iter()
        .map(|(n, _)| PanelError {
            lights: *n,
            diffuse_rms: 0.0,
            glossy_rms: 0.0,
        })
        .collect();
    text(
        &mut img,
        PAD as i64,
        4,
        "diffuse and glossy (Phong 32); exact: every pixel",
        LABEL,
        1,
    );
    text(
        &mut img,
        PAD as i64,
        16,
        "difference: (lights - exact) / mean exact",
        LABEL,
        1,
    );
    for (row, (lobe, axes, name)) in rows.iter().enumerate() {
        let exact_rgb = exact_lobe(probe, axes, *lobe);
        let exact: Vec<f64> = exact_rgb.iter().map(luminance3).collect();
        let mean = exact.iter().sum::<f64>() / exact.len().max(1) as f64;
        // One exposure per row, from the exact panel (its mean luminance shown at 0.45 of
        // white); every panel of the row shares it, so brightness compares across panels.
        let exposure = if mean > 0.0 { 0.45 / mean } else { 1.0 };
        let approx: Vec<Vec<[f64; 3]>> = sets
            .iter()
            .map(|(_, l)| lights_lobe(l, axes, *lobe))
            .collect();
        let diffs: Vec<Vec<f64>> = approx
            .iter()
            .map(|a| {
                a.iter()
                    .zip(&exact)
                    .map(|(a, e)| {
                        if mean > 0.0 {
                            (luminance3(a) - e) / mean
                        } else {
                            0.0
                        }
                    })
                    .collect()
            })
            .collect();
        // The difference scale: the 95th percentile |d| of the fewest lights, rounded up.
        let scale = diffs
            .first()
            .map(|d| {
                let mut a: Vec<f64> = d.iter().map(|v| v.abs()).collect();
                a.sort_by(f64::total_cmp);
                a.get((a.len() as f64 * 0.95) as usize)
                    .copied()
                    .unwrap_or(0.0)
            })
            .map_or(0.01, nice_ceiling);
        let y_img = panel_origin(2 * row as u32, 0, size).1;
        let y_diff = panel_origin(2 * row as u32 + 1, 0, size).1;
        let draw = |img: &mut RgbImage, col: u32, y: u32, values: &[[u8; 3]]| {
            let x = panel_origin(0, col, size).0;
            for ((px, py, _), c) in pixels.iter().zip(values) {
                img.put_pixel(x + px, y + py, Rgb(*c));
            }
        };
        let shade = |v: &[[f64; 3]]| -> Vec<[u8; 3]> {
            v.iter().map(|e| e.map(|c| srgb8(c * exposure))).collect()
        };
        draw(&mut img, 0, y_img, &shade(&exact_rgb));
        let label = |img: &mut RgbImage, col: u32, y: u32, s: &str| {
            let x = panel_origin(0, col, size).0;
            let tx = x as i64 + (size as i64 - text_width(s, 1)) / 2;
            text(img, tx.max(x as i64), (y + size + 6) as i64, s, LABEL, 1);
        };
        label(&mut img, 0, y_img, &format!("exact {name}"));
        label(&mut img, 0, y_diff, &format!("scale ±{}%", fmt_pct(scale)));
        for (k, ((n, _), a)) in sets.iter().zip(&approx).enumerate() {
            let col = k as u32 + 1;
            draw(&mut img, col, y_img, &shade(a));
            let d = &diffs[k];
            draw(
                &mut img,
                col,
                y_diff,
                &d.iter().map(|v| diverging(v / scale)).collect::<Vec<_>>(),
            );
            let rms = (d.iter().map(|v| v * v).sum::<f64>() / d.len().max(1) as f64).sqrt();
            if row == 0 {
                errors[k].diffuse_rms = rms;
            } else {
                errors[k].glossy_rms = rms;
            }
            label(&mut img, col, y_img, &format!("{n} lights"));
            label(&mut img, col, y_diff, &format!("RMS {}%", fmt_pct(rms)));
        }
    }
    (img, errors)
}

/// A percentage with three significant digits.
fn fmt_pct(v: f64) -> String {
    let p = v * 100.0;
    if p >= 10.0 {
        format!("{p:.1}")
    } else if p >= 1.0 {
        format!("{p:.2}")
    } else {
        format!("{p:.3}")
    }
}
