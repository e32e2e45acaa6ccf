//! Pictures: the paper's two figures as commands. [`preview`] draws a frame with its regions
//! and lights (Fig. 1); [`render`] lights a sphere with the lights beside the exact answer
//! (Fig. 2). Pure functions from frames and lights to 8-bit sRGB images; [`save_png`] is the
//! one place that writes one.

pub mod preview;
pub mod render;

use crate::error::Result;
use crate::probe::Probe;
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

/// The captions' font: Droid Sans (Apache 2.0, `assets/fonts/`), bundled in the binary.
static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DroidSans.ttf");

/// The bundled font, parsed once (None only if the bundled bytes were not a font).
fn font() -> Option<&'static ab_glyph::FontRef<'static>> {
    static FONT: std::sync::OnceLock<Option<ab_glyph::FontRef<'static>>> =
        std::sync::OnceLock::new();
    FONT.get_or_init(|| ab_glyph::FontRef::try_from_slice(FONT_BYTES).ok())
        .as_ref()
}

/// The font's size for text drawn at `scale`: 12 px a line per unit of scale, the height the
/// 8×8 captions had with their spacing.
fn font_size(scale: i64) -> f32 {
    12.0 * scale.max(1) as f32
}

/// The glyphs of `text` laid out on one line at `scale`, from x = 0 along the baseline:
/// each one's id and pen position, with kerning; characters the font lacks become '?'.
fn layout(text: &str, scale: i64) -> (Vec<(ab_glyph::GlyphId, f32)>, f32) {
    use ab_glyph::{Font, ScaleFont};
    let Some(font) = font() else {
        return (Vec::new(), 0.0);
    };
    let scaled = font.as_scaled(font_size(scale));
    let mut pen = 0.0f32;
    let mut last: Option<ab_glyph::GlyphId> = None;
    let mut glyphs = Vec::new();
    for ch in text.chars() {
        let mut id = font.glyph_id(ch);
        if id.0 == 0 {
            id = font.glyph_id('?');
        }
        if let Some(prev) = last {
            pen += scaled.kern(prev, id);
        }
        glyphs.push((id, pen));
        pen += scaled.h_advance(id);
        last = Some(id);
    }
    (glyphs, pen)
}

/// Writes `text` with its top-left corner at (x, y) in the bundled font at `scale` (12 px
/// a line each), antialiased: each pixel blended by the glyph's coverage of it.
pub fn text(img: &mut RgbImage, x: i64, y: i64, text: &str, colour: [u8; 3], scale: i64) {
    use ab_glyph::{Font, ScaleFont};
    let Some(font) = font() else {
        return;
    };
    let size = font_size(scale);
    let ascent = font.as_scaled(size).ascent();
    let (glyphs, _) = layout(text, scale);
    for (id, pen) in glyphs {
        let glyph = id.with_scale_and_position(size, ab_glyph::point(pen, ascent));
        if let Some(outline) = font.outline_glyph(glyph) {
            let bounds = outline.px_bounds();
            outline.draw(|gx, gy, coverage| {
                blend(
                    img,
                    x + bounds.min.x as i64 + i64::from(gx),
                    y + bounds.min.y as i64 + i64::from(gy),
                    colour,
                    f64::from(coverage.clamp(0.0, 1.0)),
                );
            });
        }
    }
}

/// Width in pixels of `text` drawn at `scale`.
#[must_use]
pub fn text_width(text: &str, scale: i64) -> i64 {
    layout(text, scale).1.ceil() as i64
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
