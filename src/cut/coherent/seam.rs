//! The seam: azimuthal harmonics of a frame, how far the lighting has turned since the
//! previous frame, and where the cut's root begins.

use super::*;

/// Azimuthal harmonics compared between frames to find a turn of the lighting, in each of
/// [`BANDS`] bands of rows.
pub const HARMONICS: usize = 8;
pub const BANDS: usize = 4;

/// Per band of rows, the k = 1..=HARMONICS coefficients of the band's column energies E_x:
/// Σ_x E_x e^(−2πik(x+½)/W).
pub(crate) fn harmonics(t: &Energy) -> Vec<Vec<(f64, f64)>> {
    let (w, h) = (t.width(), t.height());
    TRIG.with_borrow_mut(|(width, trig)| {
        if *width != w || trig.is_empty() {
            *trig = trig_table(w);
            *width = w;
        }
        band_harmonics(t, h, trig)
    })
}

thread_local! {
    /// The last width's [`trig_table`]: a sequence's frames share one width, and the
    /// table is 8·W sines and cosines.
    static TRIG: std::cell::RefCell<(usize, TrigTable)> =
        const { std::cell::RefCell::new((0, Vec::new())) };
}

/// (cos, sin) per harmonic k (outer) and column x (inner).
type TrigTable = Vec<Vec<(f64, f64)>>;

/// (cos, sin) of −2πk(x + ½)/W for k = 1..=HARMONICS (outer) and x = 0..W (inner).
fn trig_table(w: usize) -> TrigTable {
    (1..=HARMONICS)
        .map(|k| {
            (0..w)
                .map(|x| {
                    let a = -2.0 * PI * k as f64 * (x as f64 + 0.5) / w as f64;
                    (a.cos(), a.sin())
                })
                .collect()
        })
        .collect()
}

/// [`harmonics`] with the width's trig table.
fn band_harmonics(t: &Energy, h: usize, trig: &[Vec<(f64, f64)>]) -> Vec<Vec<(f64, f64)>> {
    let w = t.width();
    (0..BANDS)
        .map(|b| {
            let (y0, y1) = (b * h / BANDS, (b + 1) * h / BANDS);
            let column = |x: usize| {
                (t.prefix(x + 1, y1) - t.prefix(x, y1)) - (t.prefix(x + 1, y0) - t.prefix(x, y0))
            };
            let columns: Vec<f64> = (0..w).map(column).collect();
            trig.iter()
                .map(|tk| {
                    tk.iter()
                        .zip(&columns)
                        .fold((0.0, 0.0), |(re, im), ((c, s), e)| (re + e * c, im + e * s))
                })
                .collect()
        })
        .collect()
}

/// Σ_k |c_k − p_k e^(−2πiks/W)|²: what a turn by s columns leaves unexplained.
pub(super) fn turn_residual(prev: &[(f64, f64)], cur: &[(f64, f64)], s: f64, w: f64) -> f64 {
    prev.iter()
        .zip(cur)
        .enumerate()
        .map(|(i, (p, c))| {
            let a = -2.0 * PI * (i + 1) as f64 * s / w;
            let (ca, sa) = (a.cos(), a.sin());
            let (tr, ti) = (p.0 * ca - p.1 * sa, p.0 * sa + p.1 * ca);
            (c.0 - tr).powi(2) + (c.1 - ti).powi(2)
        })
        .sum()
}

/// How many columns the lighting has turned from `prev` to `cur` (positive: towards +x),
/// or 0 when a turn of the whole sphere does not explain the change.
///
/// A turn by s columns multiplies every harmonic k of every band of rows by e^(−2πiks/W),
/// whatever the image (linear resampling included: it is a convolution). s is fitted to
/// all bands at once (each band weighted by its own size, so a bright sun does not outvote
/// the sky), by Newton steps from the first harmonic's phase. It is accepted only when, in
/// every band, the turned previous frame explains at least 3/4 of the change. So a sun
/// moving over a still sky, noise and dimming, which do not turn the whole sphere, leave
/// the seam where it is.
#[must_use]
pub fn azimuth_shift(prev: &[Vec<(f64, f64)>], cur: &[Vec<(f64, f64)>], width: usize) -> f64 {
    if prev.len() != cur.len() || prev.is_empty() || width == 0 {
        return 0.0;
    }
    let w = width as f64;
    let size = |c: &[(f64, f64)]| c.iter().map(|v| v.0 * v.0 + v.1 * v.1).sum::<f64>();
    let weights: Vec<f64> = cur
        .iter()
        .map(|c| {
            let n = size(c);
            if n > 0.0 {
                1.0 / n
            } else {
                0.0
            }
        })
        .collect();
    let objective = |s: f64| -> f64 {
        prev.iter()
            .zip(cur)
            .zip(&weights)
            .map(|((p, c), wt)| wt * turn_residual(p, c, s, w))
            .sum()
    };
    // The start: the first harmonic's phase change in the band with the most energy.
    let Some(band) = (0..cur.len()).max_by(|&a, &b| size(&cur[a]).total_cmp(&size(&cur[b]))) else {
        return 0.0;
    };
    let (Some(p1), Some(c1)) = (prev[band].first(), cur[band].first()) else {
        return 0.0;
    };
    let dphase = (c1.1 * p1.0 - c1.0 * p1.1).atan2(c1.0 * p1.0 + c1.1 * p1.1);
    let mut s = -dphase * w / (2.0 * PI);
    let h = 1e-3;
    for _ in 0..20 {
        let (r0, rp, rm) = (objective(s), objective(s + h), objective(s - h));
        let d1 = (rp - rm) / (2.0 * h);
        let d2 = (rp - 2.0 * r0 + rm) / (h * h);
        if d2.is_nan() || d2 <= 0.0 {
            break;
        }
        let step = (d1 / d2).clamp(-1.0, 1.0);
        s -= step;
        if step.abs() < 1e-9 {
            break;
        }
    }
    let explained = prev.iter().zip(cur).all(|(p, c)| {
        let (before, after) = (turn_residual(p, c, 0.0, w), turn_residual(p, c, s, w));
        size(c) == 0.0 || after <= 0.25 * before
    });
    if s.is_finite() && s.abs() > 1e-3 && explained {
        s
    } else {
        0.0
    }
}

/// One band of rows' azimuthal harmonics: (real, imaginary) for k = 1…[`HARMONICS`].
pub type Harmonics = Vec<(f64, f64)>;

/// The seam of a first frame, from its content: opposite the azimuth of the energy's first
/// harmonic (summed over the bands), so the brightest side is not cut in two, and so that a
/// fresh start anywhere in a turning shot (a farm chunk) puts the seam where a run from
/// the shot's start has turned it. A frame turned by s columns has its seam s further.
pub(super) fn content_seam(harmonics: &[Harmonics], width: usize) -> f64 {
    let (re, im) = harmonics
        .iter()
        .filter_map(|band| band.first())
        .fold((0.0, 0.0), |(a, b), &(re, im)| (a + re, b + im));
    if re == 0.0 && im == 0.0 || !(re.is_finite() && im.is_finite()) {
        return 0.0;
    }
    // c₁ = Σ E_x e^(−2πi(x+½)/W): the energy's azimuth is at x + ½ = −arg(c₁)·W/2π.
    let peak = -im.atan2(re) / (2.0 * PI) * width as f64 - 0.5;
    (peak + 0.5 * width as f64).rem_euclid(width as f64)
}

/// The cut's seam and root region for a frame with these `harmonics`: the seam turns with
/// the lighting (see [`azimuth_shift`]) from the previous frame's (seam, harmonics), so
/// that a turning probe is cut the same way each frame instead of having its content cross
/// a fixed seam. A first frame's comes from its content ([`content_seam`]).
pub(crate) fn turned_root(
    t: &Energy,
    previous: Option<(f64, &[Harmonics])>,
    harmonics: &[Harmonics],
) -> (f64, FracRegion) {
    let width = t.width();
    let seam = match previous.filter(|_| width > 0) {
        Some((seam, h)) => (seam + azimuth_shift(h, harmonics, width)).rem_euclid(width as f64),
        None if width > 0 => content_seam(harmonics, width),
        None => 0.0,
    };
    let seam = if seam < width as f64 { seam } else { 0.0 };
    let root = FracRegion {
        x0: seam,
        y0: 0.0,
        x1: seam + width as f64,
        y1: t.height() as f64,
    };
    (seam, root)
}
