//! A decoded lat-long frame (linear RGB radiance) and the clean-up every frame gets
//! before it is cut: negative samples become zero, non-finite samples are an error or zero.

use crate::sphere;

/// Rec. 709 luminance weights on linear RGB, as in the paper: Y = 0.2125 R + 0.7154 G + 0.0721 B.
pub const LUMINANCE: [f64; 3] = [0.2125, 0.7154, 0.0721];

/// Monochrome energy Y of a linear RGB radiance.
#[inline]
#[must_use]
pub fn luminance(rgb: [f32; 3]) -> f64 {
    LUMINANCE[0] * rgb[0] as f64 + LUMINANCE[1] * rgb[1] as f64 + LUMINANCE[2] * rgb[2] as f64
}

/// Y = w · rgb for luminance weights `w`.
#[inline]
#[must_use]
pub fn luminance_with(w: &[f64; 3], rgb: [f32; 3]) -> f64 {
    // Clamped at 0: a space with an imaginary primary (ACES2065's blue has a negative
    // weight) can give a real, non-negative pixel a negative Y, which is no energy.
    (w[0] * rgb[0] as f64 + w[1] * rgb[1] as f64 + w[2] * rgb[2] as f64).max(0.0)
}

/// A lat-long frame: `width × height` pixels of linear RGB radiance, row-major from the top.
#[derive(Debug, Clone, PartialEq)]
///
/// The fields are private so that a probe always holds `width × height` pixels (made by
/// [`Probe::new`], or by a reader); read them with [`Probe::width`], [`Probe::height`],
/// [`Probe::rgb`] and [`Probe::luminance`].
pub struct Probe {
    pub(crate) width: usize,
    pub(crate) height: usize,
    pub(crate) rgb: Vec<[f32; 3]>,
    /// The weights of monochrome energy Y = w · rgb in the frame's RGB: the paper's
    /// [`LUMINANCE`] unless the file's primaries say otherwise ([`crate::colour`]).
    pub(crate) luminance: [f64; 3],
}

/// What to do with NaN and infinite samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum NonFinite {
    /// Refuse the frame (the default: such a frame is broken, not dark)
    #[default]
    Error,
    /// Count the whole pixel as black
    Zero,
}

/// A frame refused under [`NonFinite::Error`]: how many of its pixels hold a NaN or an
/// infinite sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NonFinitePixels(pub u64);

impl std::fmt::Display for NonFinitePixels {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} pixels are NaN or infinite", self.0)
    }
}

impl std::error::Error for NonFinitePixels {}

/// What [`Probe::sanitize`] found and changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PixelCounts {
    /// Pixels with at least one negative sample (set to zero: no energy, no colour).
    pub negative: u64,
    /// Pixels with at least one NaN or infinite sample.
    pub nonfinite: u64,
}

/// Receives a frame's rows top to bottom, each exactly once, so that work on a row can be
/// done while the row is still in cache (readers call it as they decode, where the file's
/// layout allows, and otherwise after the whole frame is decoded).
pub trait RowSink {
    /// The frame's size and luminance weights, before any row.
    fn begin(&mut self, width: usize, height: usize, luminance: [f64; 3]);
    /// The next row; the sink may change it in place (sanitising does).
    fn row(&mut self, row: &mut [[f32; 3]]);
}

/// A sink that does nothing.
pub struct NoSink;

impl RowSink for NoSink {
    fn begin(&mut self, _: usize, _: usize, _: [f64; 3]) {}
    fn row(&mut self, _: &mut [[f32; 3]]) {}
}

/// Hands every row of a decoded probe to a sink, from row `first` on.
pub fn feed_rows(probe: &mut Probe, first: usize, sink: &mut dyn RowSink) {
    let w = probe.width.max(1);
    for row in probe.rgb.chunks_exact_mut(w).take(probe.height).skip(first) {
        sink.row(row);
    }
}

/// Whether every sample is in [+0, ∞): its sign bit clear and its exponent not all ones
/// (which NaN and ∞ have, and which adding 1 to the exponent carries into the sign bit).
/// Integer operations only, which vectorise without SSE4 (the float comparisons do not:
/// the compiler rewrites them as class tests). −0.0 is reported, though it needs no fix.
#[inline]
fn all_in_zero_to_infinity(samples: &[f32]) -> bool {
    let flags = samples.iter().fold(0u32, |acc, &c| {
        let b = c.to_bits();
        acc | b | ((b & 0x7F80_0000) + 0x0080_0000)
    });
    flags & 0x8000_0000 == 0
}

/// Sets negative samples to zero and non-finite pixels to black, and counts both.
#[inline(always)]
pub fn sanitize_pixels(pixels: &mut [[f32; 3]]) -> PixelCounts {
    // Most blocks of a real frame are clean: test each block with one vectorisable pass
    // over the samples' bits, and fix only the blocks that fail.
    const BLOCK: usize = 256;
    let mut counts = PixelCounts::default();
    for block in pixels.chunks_mut(BLOCK) {
        if all_in_zero_to_infinity(block.as_flattened()) {
            continue;
        }
        for p in block {
            if !p.iter().all(|c| c.is_finite()) {
                counts.nonfinite += 1;
                *p = [0.0; 3];
            } else if p.iter().any(|&c| c < 0.0) {
                counts.negative += 1;
                *p = p.map(|c| c.max(0.0));
            }
        }
    }
    counts
}

impl Probe {
    /// A probe of the given pixels (row-major, top row first), with the paper's luminance
    /// weights. Err unless there are `width` × `height` ≥ 1 of them.
    ///
    /// ```
    /// use probecut::probe::Probe;
    /// let sky = Probe::new(8, 4, vec![[1.0, 1.0, 1.0]; 32])?;
    /// assert_eq!((sky.width(), sky.height()), (8, 4));
    /// assert!(Probe::new(8, 4, vec![[1.0; 3]; 31]).is_err());
    /// # Ok::<(), probecut::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// A side of 0, or a pixel count other than `width` × `height`.
    pub fn new(width: usize, height: usize, rgb: Vec<[f32; 3]>) -> crate::Result<Self> {
        if width == 0 || height == 0 || width.checked_mul(height) != Some(rgb.len()) {
            return Err(crate::Error::Shape {
                width,
                height,
                pixels: rgb.len(),
            });
        }
        Ok(Probe {
            width,
            height,
            rgb,
            luminance: LUMINANCE,
        })
    }

    /// A probe of one radiance everywhere (at least one pixel on each side).
    #[must_use]
    pub fn constant(width: usize, height: usize, rgb: [f32; 3]) -> Self {
        let (width, height) = (width.max(1), height.max(1));
        Probe {
            width,
            height,
            rgb: vec![rgb; width * height],
            luminance: LUMINANCE,
        }
    }

    /// Columns, W.
    #[inline]
    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows, H (W = 2H for a lat-long).
    #[inline]
    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// The pixels, row-major from the top.
    #[inline]
    #[must_use]
    pub fn rgb(&self) -> &[[f32; 3]] {
        &self.rgb
    }

    /// The pixels, to change in place (their count cannot change).
    #[inline]
    pub fn rgb_mut(&mut self) -> &mut [[f32; 3]] {
        &mut self.rgb
    }

    /// The pixels, given up.
    #[must_use]
    pub fn into_rgb(self) -> Vec<[f32; 3]> {
        self.rgb
    }

    /// The weights of monochrome energy Y = w · rgb in the frame's RGB.
    #[inline]
    #[must_use]
    pub fn luminance(&self) -> [f64; 3] {
        self.luminance
    }

    /// The same frame, with energy measured by weights `w` (for RGB in other primaries,
    /// see [`crate::colour`]).
    #[must_use]
    pub fn with_luminance(mut self, w: [f64; 3]) -> Self {
        self.luminance = w;
        self
    }

    /// Monochrome energy Y of a radiance in this frame's RGB.
    #[inline]
    #[must_use]
    pub fn y(&self, rgb: [f32; 3]) -> f64 {
        luminance_with(&self.luminance, rgb)
    }

    /// Radiance of pixel (x, y).
    #[inline]
    #[must_use]
    pub fn at(&self, x: usize, y: usize) -> [f32; 3] {
        self.rgb[y * self.width + x]
    }

    /// Mutable radiance of pixel (x, y).
    #[inline]
    pub fn at_mut(&mut self, x: usize, y: usize) -> &mut [f32; 3] {
        &mut self.rgb[y * self.width + x]
    }

    /// Sets negative samples to zero and handles non-finite pixels by `policy`.
    /// With [`NonFinite::Error`] and any non-finite pixel, returns their count as [`NonFinitePixels`]; the frame
    /// is then refused (its samples may already have been changed).
    ///
    /// # Errors
    ///
    /// [`NonFinitePixels`] (their count) under [`NonFinite::Error`] (the probe is
    /// unchanged).
    pub fn sanitize(&mut self, policy: NonFinite) -> Result<PixelCounts, NonFinitePixels> {
        let counts = sanitize_pixels(&mut self.rgb);
        if counts.nonfinite > 0 && policy == NonFinite::Error {
            return Err(NonFinitePixels(counts.nonfinite));
        }
        Ok(counts)
    }

    /// ∫ L dΩ per channel: Σ over pixels of radiance × pixel solid angle, in f64.
    #[must_use]
    pub fn total_rgb(&self) -> [f64; 3] {
        let d_omega = sphere::row_solid_angles(self.width, self.height);
        let mut total = [0.0f64; 3];
        for (y, row) in self.rgb.chunks_exact(self.width.max(1)).enumerate() {
            let mut row_sum = [0.0f64; 3];
            for p in row {
                for c in 0..3 {
                    row_sum[c] += p[c] as f64;
                }
            }
            for c in 0..3 {
                total[c] += row_sum[c] * d_omega[y];
            }
        }
        total
    }

    /// The probe turned about +Y: each row resampled linearly at columns x + W·degrees/360
    /// (wrapping across the seam), so the content moves towards −x; Σ over a row is kept
    /// exactly. Used to make turning sequences for tests and studies.
    #[must_use]
    pub fn turned(&self, degrees: f64) -> Probe {
        let w = self.width;
        let mut out = Probe {
            luminance: self.luminance,
            ..Probe::constant(w, self.height, [0.0; 3])
        };
        if w == 0 {
            return out;
        }
        let shift = (degrees / 360.0 * w as f64).rem_euclid(w as f64);
        let (whole, t) = (shift.floor() as usize, (shift - shift.floor()) as f32);
        for y in 0..self.height {
            for x in 0..w {
                let a = self.at((x + whole) % w, y);
                let b = self.at((x + whole + 1) % w, y);
                *out.at_mut(x, y) = [0, 1, 2].map(|c| a[c] * (1.0 - t) + b[c] * t);
            }
        }
        out
    }

    /// Multiplies every sample by `k`.
    #[must_use]
    pub fn scaled(&self, k: f32) -> Probe {
        Probe {
            width: self.width,
            height: self.height,
            luminance: self.luminance,
            rgb: self
                .rgb
                .iter()
                .map(|p| [p[0] * k, p[1] * k, p[2] * k])
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bit test accepts exactly [+0, ∞): every class of sample at both signs, NaNs of
    /// any payload, and each at every position of a block.
    #[test]
    fn the_clean_test_accepts_exactly_zero_to_infinity() {
        let clean = [
            0.0,
            f32::MIN_POSITIVE / 4.0,
            f32::MIN_POSITIVE,
            1.0,
            35000.0,
            f32::MAX,
        ];
        let dirty = [
            -0.0,
            -f32::MIN_POSITIVE / 4.0,
            -1.0,
            f32::MIN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::from_bits(0x7F80_0001),
            f32::from_bits(0xFFC0_0000),
            f32::from_bits(0xFFFF_FFFF),
        ];
        assert!(all_in_zero_to_infinity(&clean));
        assert!(all_in_zero_to_infinity(&[]));
        for d in dirty {
            for at in 0..clean.len() {
                let mut v = clean.to_vec();
                v[at] = d;
                assert!(!all_in_zero_to_infinity(&v), "{:#x} at {at}", d.to_bits());
            }
        }
    }

    #[test]
    fn sanitize_counts_and_clamps() {
        let mut p = Probe::constant(4, 2, [1.0, 1.0, 1.0]);
        *p.at_mut(0, 0) = [-0.1, 1.0, 1.0];
        *p.at_mut(1, 0) = [f32::NAN, 1.0, 1.0];
        *p.at_mut(2, 1) = [1.0, f32::INFINITY, 1.0];
        let mut q = p.clone();
        assert_eq!(q.sanitize(NonFinite::Error), Err(NonFinitePixels(2)));
        let mut q = p.clone();
        let counts = q.sanitize(NonFinite::Zero).unwrap();
        assert_eq!(
            counts,
            PixelCounts {
                negative: 1,
                nonfinite: 2
            }
        );
        assert_eq!(q.at(0, 0), [0.0, 1.0, 1.0]);
        assert_eq!(q.at(1, 0), [0.0; 3]);
        assert_eq!(q.at(2, 1), [0.0; 3]);
    }

    #[test]
    fn constant_total_is_four_pi() {
        let t = Probe::constant(512, 256, [2.0, 1.0, 0.5]).total_rgb();
        let four_pi = 4.0 * std::f64::consts::PI;
        // Midpoint rule over sin θ: relative error ≈ π²/(24 H²) ≈ 6e-6 at H = 256.
        for (c, l) in t.iter().zip([2.0, 1.0, 0.5]) {
            assert!((c / (l * four_pi) - 1.0).abs() < 1e-5);
        }
    }
}
