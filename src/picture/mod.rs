//! Pictures: the paper's two figures as commands. [`preview`] draws a frame with its regions
//! and lights (Fig. 1); [`render`] lights a sphere with the lights beside the exact answer
//! (Fig. 2). Pure functions from frames and lights to 8-bit sRGB images; [`save_png`] is the
//! one place that writes one.

pub mod preview;
pub mod render;

use crate::error::Result;
use crate::probe::Probe;
use font8x8::UnicodeFonts;
use image::RgbImage;
use std::path::Path;

/// sRGB encoding of a linear value in [0, 1] (clamped), as an 8-bit code.
#[must_use]
pub fn srgb8(linear: f64) -> u8 {
    let v = if linear.is_nan() {
        0.0
    } else {
        linear.clamp(0.0, 1.0)
    };
    let s = if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

/// The exposure that maps a frame's log-average luminance to middle grey (0.18), the key
/// of Reinhard et al. 2002: 0.18 / exp(mean ln(Y + 1e-6)) over pixels with energy; 1 for a
/// frame with none.
#[must_use]
pub fn auto_exposure(probe: &Probe) -> f64 {
    let (mut sum, mut n) = (0.0f64, 0usize);
    for p in &probe.rgb {
        let y = probe.y(*p);
        if y > 0.0 {
            sum += (y + 1e-6).ln();
            n += 1;
        }
    }
    if n == 0 {
        return 1.0;
    }
    let k = 0.18 / (sum / n as f64).exp();
    if k.is_finite() && k > 0.0 {
        k
    } else {
        1.0
    }
}

/// Blends `colour` over pixel (x, y) with opacity `alpha`; pixels outside are ignored.
pub fn blend(img: &mut RgbImage, x: i64, y: i64, colour: [u8; 3], alpha: f64) {
    if x < 0 || y < 0 || x >= img.width() as i64 || y >= img.height() as i64 {
        return;
    }
    let p = img.get_pixel_mut(x as u32, y as u32);
    for c in 0..3 {
        p.0[c] = (p.0[c] as f64 * (1.0 - alpha) + colour[c] as f64 * alpha).round() as u8;
    }
}

/// Writes `text` with its top-left corner at (x, y), in the public-domain 8×8 font scaled by
/// `scale`; characters outside Basic Latin are drawn as '?'.
pub fn text(img: &mut RgbImage, x: i64, y: i64, text: &str, colour: [u8; 3], scale: i64) {
    for (i, ch) in text.chars().enumerate() {
        let glyph = font8x8::BASIC_FONTS
            .get(ch)
            .or_else(|| font8x8::BASIC_FONTS.get('?'))
            .unwrap_or([0; 8]);
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                if bits & (1 << col) != 0 {
                    for dy in 0..scale {
                        for dx in 0..scale {
                            blend(
                                img,
                                x + (i as i64 * 8 + col) * scale + dx,
                                y + row as i64 * scale + dy,
                                colour,
                                1.0,
                            );
                        }
                    }
                }
            }
        }
    }
}

/// Width in pixels of `text` drawn at `scale`.
#[must_use]
pub fn text_width(text: &str, scale: i64) -> i64 {
    text.chars().count() as i64 * 8 * scale
}

/// Writes an image as PNG, atomically.
///
/// # Errors
///
/// The PNG cannot be encoded or written.
pub fn save_png(img: &RgbImage, path: &Path) -> Result<()> {
    crate::io::write_atomic(path, |out| {
        img.write_with_encoder(image::codecs::png::PngEncoder::new(out))
            .map_err(std::io::Error::other)
    })
}

/// A colour per track id, spread round the hue circle (golden-ratio steps), bright enough to
/// read on a tone-mapped probe.
#[must_use]
pub fn track_colour(id: u64) -> [u8; 3] {
    let h = (id as f64 * 0.618_033_988_749_895).fract() * 6.0;
    let (s, v) = (0.85, 1.0);
    let i = h.floor() as i64 % 6;
    let f = h - h.floor();
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f)));
    let (r, g, b) = match i {
        0 => (v, t, p),
        1 => (q, v, p),
        2 => (p, v, t),
        3 => (p, q, v),
        4 => (t, p, v),
        _ => (v, p, q),
    };
    [r, g, b].map(|c| (c * 255.0).round() as u8)
}
