//! The seam: azimuthal harmonics of a frame, how far the lighting has turned since the
//! previous frame, and where the cut's root begins.

use super::frac::FracRegion;
use crate::cut::sat::Energy;
use std::f64::consts::PI;
/// Azimuthal harmonics compared between frames to find a turn of the lighting, in each of
/// `BANDS` bands of rows.
pub(crate) const HARMONICS: usize = 8;
pub(crate) const BANDS: usize = 4;

/// Per band of rows, the k = 0..=HARMONICS coefficients of the band's column energies E_x:
/// Σ_x E_x e^(−2πik(x+½)/W), at index k (index 0 is the band's energy).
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

/// (cos, sin) of −2πk(x + ½)/W for k = 0..=HARMONICS (outer) and x = 0..W (inner).
fn trig_table(w: usize) -> TrigTable {
    (0..=HARMONICS)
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

/// Re⟨T_s p, c⟩ and |p|² for one band: T_s p is `prev` turned by s columns (harmonic k
/// times e^(−2πiks/W), the k-th power of harmonic 1's factor), c is `cur`.
fn turned_dot(prev: &[(f64, f64)], cur: &[(f64, f64)], s: f64, w: f64) -> (f64, f64) {
    let a = -2.0 * PI * s / w;
    let (c1, s1) = (a.cos(), a.sin());
    let (mut ck, mut sk) = (1.0, 0.0);
    let (mut dot, mut pp) = (0.0, 0.0);
    for (p, c) in prev.iter().zip(cur).skip(1) {
        (ck, sk) = (ck * c1 - sk * s1, ck * s1 + sk * c1);
        let (tr, ti) = (p.0 * ck - p.1 * sk, p.0 * sk + p.1 * ck);
        dot += c.0 * tr + c.1 * ti;
        pp += p.0 * p.0 + p.1 * p.1;
    }
    (dot, pp)
}

/// What a turn by s columns leaves unexplained of one band's change, as a fraction of the
/// band's size: min over a gain g ≥ 0 of |c − g·T_s p|² / |c|² = 1 − ρ², ρ = max(0,
/// Re⟨T_s p, c⟩) / (|p|·|c|). The band's own gain is fitted, so an exposure change, or a
/// band of sky dimming as a whole, is not a change a turn must explain.
fn unexplained(prev: &[(f64, f64)], cur: &[(f64, f64)], s: f64, w: f64) -> f64 {
    let cc = ac_size(cur);
    let (dot, pp) = turned_dot(prev, cur, s, w);
    if cc <= 0.0 || pp <= 0.0 {
        return 1.0;
    }
    let rho = dot.max(0.0) / (pp * cc).sqrt();
    (1.0 - rho * rho).max(0.0)
}

/// The most of a band's change a turn may leave unexplained for the band to count as
/// turned (see [`azimuth_shift`]).
pub(crate) const UNEXPLAINED: f64 = 0.5;

/// |c|² over a band's harmonics k ≥ 1: the size of its azimuthal structure.
fn ac_size(band: &[(f64, f64)]) -> f64 {
    band.iter().skip(1).map(|v| v.0 * v.0 + v.1 * v.1).sum()
}

/// The least azimuthal structure, |c_k≥1| / the band's energy, for a band to tell a turn:
/// a band as even as rounding leaves a constant sky (about 1e-16) has none.
pub(crate) const STRUCTURE: f64 = 1e-9;

/// Whether a band has azimuthal structure a turn can be read from (`STRUCTURE`).
fn structured(band: &[(f64, f64)]) -> bool {
    let energy = band.first().map_or(0.0, |dc| dc.0.abs());
    let ac = ac_size(band);
    ac > 0.0 && ac >= (STRUCTURE * energy).powi(2)
}

/// How many columns the lighting has turned from `prev` to `cur` (positive: towards +x),
/// or 0 when a turn of the whole sphere does not explain the change.
///
/// A turn by s columns multiplies every harmonic k of every band of rows by e^(−2πiks/W),
/// whatever the image (linear resampling included: it is a convolution). Each band is
/// compared up to a gain of its own (`unexplained`), so the fit and the test are the
/// same for a frame and the frame × any exposure: exposure is not a decision.
///
/// Each band's own turn is fitted (Newton steps from its first harmonic's phase change)
/// and s is their median, so one band whose content moves on its own (a shadow over the
/// sun, a moving sun) does not pull it; s is then refitted to the bands it explains. Only
/// bands with azimuthal structure (`structured`) count, and at least two must: one band
/// alone cannot tell a turn from its content moving. s is accepted when it leaves at most
/// `UNEXPLAINED` of the change unexplained in all counting bands but one (in every one
/// when fewer than four count). So a sun moving over a still sky, noise, dimming and a
/// shadow arriving, which do not turn the whole sphere, leave the seam where it is (a
/// turn would leave the still bands' change, or make it, unexplained), while a turn with a
/// shadow crossing its brightest band, under a drifting exposure, or with a slowly tilting
/// camera is found.
#[must_use]
pub fn azimuth_shift(prev: &[Vec<(f64, f64)>], cur: &[Vec<(f64, f64)>], width: usize) -> f64 {
    if prev.len() != cur.len() || prev.is_empty() || width == 0 {
        return 0.0;
    }
    let w = width as f64;
    let held: Vec<usize> = (0..cur.len())
        .filter(|&b| structured(&cur[b]) && structured(&prev[b]))
        .collect();
    if held.len() < 2 {
        return 0.0;
    }
    let left = |b: usize, s: f64| unexplained(&prev[b], &cur[b], s, w);
    // The turn that best explains `bands` together: Newton steps on the sum of their
    // unexplained fractions, from each band's first-harmonic phase change, the best kept.
    let fit = |bands: &[usize]| -> f64 {
        let objective = |s: f64| -> f64 { bands.iter().map(|&b| left(b, s)).sum() };
        let starts = bands.iter().filter_map(|&b| {
            let (p1, c1) = (prev[b].get(1)?, cur[b].get(1)?);
            let dphase = (c1.1 * p1.0 - c1.0 * p1.1).atan2(c1.0 * p1.0 + c1.1 * p1.1);
            Some(-dphase * w / (2.0 * PI))
        });
        let newton = |mut s: f64| {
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
            (objective(s), s)
        };
        starts
            .map(newton)
            .filter(|(r, s)| r.is_finite() && s.is_finite())
            .fold(None, |best: Option<(f64, f64)>, t| match best {
                Some(b) if b.0 <= t.0 => Some(b),
                _ => Some(t),
            })
            .map_or(0.0, |(_, s)| s)
    };
    let explained = |b: usize, s: f64| left(b, s) <= UNEXPLAINED * left(b, 0.0);
    let mut each: Vec<f64> = held.iter().map(|&b| fit(&[b])).collect();
    each.sort_by(f64::total_cmp);
    let m = each.len();
    let mut s = if m % 2 == 1 {
        each[m / 2]
    } else {
        0.5 * (each[m / 2 - 1] + each[m / 2])
    };
    let kept: Vec<usize> = held.iter().copied().filter(|&b| explained(b, s)).collect();
    if !kept.is_empty() && kept.len() < held.len() && 2 * kept.len() >= held.len() {
        s = fit(&kept);
    }
    let need = if held.len() >= 4 {
        held.len() - 1
    } else {
        held.len()
    };
    let count = held.iter().filter(|&&b| explained(b, s)).count();
    if s.is_finite() && s.abs() > 1e-3 && count >= need {
        s
    } else {
        0.0
    }
}

/// One band of rows' azimuthal harmonics: (real, imaginary) for k = 0…`HARMONICS` at
/// index k.
pub type Harmonics = Vec<(f64, f64)>;

/// The seam of a first frame, from its content: opposite the azimuth of the energy's first
/// harmonic (summed over the bands), so the brightest side is not cut in two, and so that a
/// fresh start anywhere in a turning shot (a farm chunk) puts the seam where a run from
/// the shot's start has turned it. A frame turned by s columns has its seam s further.
pub(super) fn content_seam(harmonics: &[Harmonics], width: usize) -> f64 {
    let (re, im) = harmonics
        .iter()
        .filter_map(|band| band.get(1))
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
/// a fixed seam. A first frame's is `first_turn` of a turn past its content's
/// ([`content_seam`]; see [`super::SEAM_CANDIDATES`]).
pub(crate) fn turned_root(
    t: &Energy,
    previous: Option<(f64, &[Harmonics])>,
    harmonics: &[Harmonics],
    first_turn: f64,
) -> (f64, FracRegion) {
    let width = t.width();
    let seam = match previous.filter(|_| width > 0) {
        Some((seam, h)) => (seam + azimuth_shift(h, harmonics, width)).rem_euclid(width as f64),
        None if width > 0 => {
            (content_seam(harmonics, width) + first_turn * width as f64).rem_euclid(width as f64)
        }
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
