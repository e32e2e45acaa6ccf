//! `probecut preview`, the paper's Fig. 1: the frame tone-mapped for display, each region's
//! boundary drawn, and each light as a disc at its direction whose area is its share of the
//! frame's energy.

use super::{blend, srgb8, text, text_width, track_colour};
use crate::light::Light;
use crate::probe::Probe;
use image::{Rgb, RgbImage};

/// How a preview is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreviewSettings {
    /// Picture width in pixels (height = width / 2).
    pub width: u32,
    /// Linear scale applied to radiance before display; None = [`super::auto_exposure`].
    pub exposure: Option<f64>,
    /// Mark the axes of the lat-long convention ([`crate::sphere`]): +Z at the centre,
    /// +X at u = ¼, −X at u = ¾, −Z at the seam, +Y at the top, −Y at the bottom.
    pub axes: bool,
    /// Draw each light's Voronoi cell (the directions nearer it than any other light)
    /// instead of its rectangular region: the cells of refined lights.
    pub cells: bool,
}

/// Colour of the axis marks.
pub const AXES_COLOUR: [u8; 3] = [255, 255, 255];

/// Where each axis lands in a w × h picture, and its label: (x, y, label). ±Y are on the
/// centre column, at the top and bottom rows.
#[must_use]
pub fn axis_marks(w: u32, h: u32) -> [(f64, f64, &'static str); 7] {
    let (w, h) = (w as f64, h as f64);
    [
        (0.0, h / 2.0, "-Z"),
        (w / 4.0, h / 2.0, "+X"),
        (w / 2.0, h / 2.0, "+Z"),
        (3.0 * w / 4.0, h / 2.0, "-X"),
        (w, h / 2.0, "-Z"),
        (w / 2.0, 0.0, "+Y"),
        (w / 2.0, h, "-Y"),
    ]
}

/// Dashed lines at the four horizontal axes and the horizon, each labelled.
fn draw_axes(img: &mut RgbImage) {
    let (w, h) = (img.width(), img.height());
    let scale = (w as i64 / 512).max(1);
    let dashed = |i: u32| (i / (4 * scale as u32)) % 2 == 0;
    for (x, _, _) in &axis_marks(w, h)[..4] {
        let x = (*x as i64).clamp(0, w as i64 - 1);
        for y in (0..h).filter(|&y| dashed(y)) {
            blend(img, x, y as i64, AXES_COLOUR, 0.6);
        }
    }
    for x in (0..w).filter(|&x| dashed(x)) {
        blend(img, x as i64, (h / 2) as i64, AXES_COLOUR, 0.6);
    }
    let pad = 3 * scale;
    for (x, y, label) in axis_marks(w, h) {
        let tw = text_width(label, scale);
        let th = 8 * scale;
        let tx = (x as i64 + pad).min(w as i64 - tw - pad).max(pad);
        let ty = (y as i64 + pad).min(h as i64 - th - pad).max(pad);
        text(img, tx, ty, label, AXES_COLOUR, scale);
    }
}

/// Where a light's disc was drawn: centre (in picture pixels, continuous) and radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Marker {
    pub x: f64,
    pub y: f64,
    pub radius: f64,
    pub colour: [u8; 3],
}

/// A disc's area is its light's share of the frame's energy times this fraction of the
/// picture's area: 64 equal lights get discs of 1/1280 of the picture each.
pub const AREA_PER_SHARE: f64 = 0.05;

/// Colour of the lights' discs when no track colours them.
pub const LIGHT_COLOUR: [u8; 3] = [255, 48, 48];
/// Colour of region boundaries.
pub const BOUNDARY_COLOUR: [u8; 3] = [255, 214, 0];

/// The picture, and where each light was drawn (in the order of `lights`). `tracks`, when
/// given, holds each light's track id, which chooses its colour.
#[must_use]
pub fn preview(
    probe: &Probe,
    lights: &[Light],
    tracks: Option<&[u64]>,
    settings: &PreviewSettings,
) -> (RgbImage, Vec<Marker>) {
    let w = settings.width.max(2);
    let h = (w / 2).max(1);
    let exposure = settings
        .exposure
        .unwrap_or_else(|| super::auto_exposure(probe));
    let mut img = RgbImage::new(w, h);
    // Each picture pixel averages the frame's pixels it covers (box filter), or takes the
    // nearest one when the picture is larger.
    let (sx, sy) = (
        probe.width as f64 / w as f64,
        probe.height as f64 / h as f64,
    );
    for py in 0..h {
        let y0 = (py as f64 * sy) as usize;
        let y1 = (((py + 1) as f64 * sy).ceil() as usize).clamp(y0 + 1, probe.height.max(1));
        for px in 0..w {
            let x0 = (px as f64 * sx) as usize;
            let x1 = (((px + 1) as f64 * sx).ceil() as usize).clamp(x0 + 1, probe.width.max(1));
            let mut acc = [0.0f64; 3];
            let mut n = 0.0;
            for y in y0..y1.min(probe.height) {
                for x in x0..x1.min(probe.width) {
                    let p = probe.at(x, y);
                    for c in 0..3 {
                        acc[c] += p[c] as f64;
                    }
                    n += 1.0;
                }
            }
            let n = if n > 0.0 { n } else { 1.0 };
            img.put_pixel(px, py, Rgb(acc.map(|v| srgb8(v / n * exposure))));
        }
    }
    if settings.cells {
        draw_cells(&mut img, lights);
    } else {
        // Region boundaries: the left and top edge of every region (the right and bottom edges
        // are the next region's left and top, or the frame's border). A region of the coherent
        // cut may run past the right edge (x1 > W): it wraps round to the left.
        let to_px = |x: u32| (x as f64 / probe.width.max(1) as f64 * w as f64).floor() as i64;
        let to_py = |y: u32| (y as f64 / probe.height.max(1) as f64 * h as f64).floor() as i64;
        for l in lights {
            let r = l.region;
            let (x0, x1, y0, y1) = (to_px(r.x0), to_px(r.x1), to_py(r.y0), to_py(r.y1));
            let wrap = |x: i64| x.rem_euclid(w as i64);
            for x in x0..x1.max(x0 + 1) {
                blend(&mut img, wrap(x), y0, BOUNDARY_COLOUR, 0.7);
            }
            for y in y0..y1.max(y0 + 1) {
                blend(&mut img, wrap(x0), y, BOUNDARY_COLOUR, 0.7);
            }
        }
    }
    // Discs, largest first so that small lights stay visible on top.
    let total: f64 = lights.iter().map(|l| l.energy().max(0.0)).sum();
    let picture_area = w as f64 * h as f64;
    let markers: Vec<Marker> = lights
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let [u, v] = l.uv();
            let share = if total > 0.0 {
                l.energy().max(0.0) / total
            } else {
                0.0
            };
            Marker {
                x: u * w as f64,
                y: v * h as f64,
                radius: (share * AREA_PER_SHARE * picture_area / std::f64::consts::PI)
                    .sqrt()
                    .max(2.0),
                colour: tracks
                    .and_then(|t| t.get(i))
                    .map_or(LIGHT_COLOUR, |&id| track_colour(id)),
            }
        })
        .collect();
    let mut order: Vec<usize> = (0..markers.len()).collect();
    order.sort_by(|&a, &b| {
        markers[b]
            .radius
            .total_cmp(&markers[a].radius)
            .then(a.cmp(&b))
    });
    for &i in &order {
        disc(&mut img, &markers[i]);
    }
    if settings.axes {
        draw_axes(&mut img);
    }
    (img, markers)
}

/// The boundaries of the lights' Voronoi cells: a picture pixel whose nearest light (by
/// angle, the first on ties) differs from its left or upper neighbour's, or across the
/// seam from the last column's.
fn draw_cells(img: &mut RgbImage, lights: &[Light]) {
    if lights.is_empty() {
        return;
    }
    let (w, h) = (img.width(), img.height());
    let nearest = |px: u32, py: u32| -> usize {
        let d = crate::sphere::direction_from_uv(
            (px as f64 + 0.5) / w as f64,
            (py as f64 + 0.5) / h as f64,
        );
        let mut best = (f64::NEG_INFINITY, 0);
        for (i, l) in lights.iter().enumerate() {
            let c = d.dot(l.direction);
            if c > best.0 {
                best = (c, i);
            }
        }
        best.1
    };
    let cells: Vec<usize> = (0..h)
        .flat_map(|py| (0..w).map(move |px| (px, py)))
        .map(|(px, py)| nearest(px, py))
        .collect();
    let at = |px: u32, py: u32| cells[(py * w + px) as usize];
    for py in 0..h {
        for px in 0..w {
            let here = at(px, py);
            let left = at(if px == 0 { w - 1 } else { px - 1 }, py);
            let up = if py == 0 { here } else { at(px, py - 1) };
            if here != left || here != up {
                blend(img, px as i64, py as i64, BOUNDARY_COLOUR, 0.7);
            }
        }
    }
}

/// A filled disc with a dark outline, wrapping across the left–right seam.
fn disc(img: &mut RgbImage, m: &Marker) {
    let w = img.width() as i64;
    let r = m.radius;
    let reach = r.ceil() as i64 + 1;
    let (cx, cy) = (m.x.floor() as i64, m.y.floor() as i64);
    for dy in -reach..=reach {
        for dx in -reach..=reach {
            let (x, y) = (cx + dx, cy + dy);
            // Distance from the pixel centre to the disc's centre.
            let d = ((x as f64 + 0.5 - m.x).powi(2) + (y as f64 + 0.5 - m.y).powi(2)).sqrt();
            let xw = x.rem_euclid(w);
            if d <= r - 1.0 {
                blend(img, xw, y, m.colour, 1.0);
            } else if d <= r {
                blend(img, xw, y, [0, 0, 0], 0.85);
            }
        }
    }
}
