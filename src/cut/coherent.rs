//! A temporally coherent median cut, for sequences: every frame is cut with the same tree
//! (the same sequence of ⌊k/2⌋/k splits, which depends on N only), each node keeps the
//! previous frame's split axis unless the other side has become clearly longer
//! (hysteresis) and its split position while the energy balance stays within a dead band,
//! the seam turns with the lighting, and splits fall at sub-pixel positions, so that
//! lights move and change continuously with the lighting instead of jumping a pixel or a
//! subtree at a time.
//!
//! Sub-pixel positions are exact: the summed-area table of a piecewise-constant image is
//! bilinear between its entries, so the energy of a region with fractional bounds, and the
//! position that gives a part a target energy, follow from it without approximation.
//! A region's light integrates its pixels weighted by how much of each the region covers;
//! coverages of neighbouring regions sum to one, so the lights still sum to ∫ L dΩ.
//!
//! Two split rules share the tree. With energy balance (the median cut's rule, what
//! `--coherent` uses) a node owed k lights puts ⌊k/2⌋/k of its energy in its first part.
//! `--coherent --split variance` uses the kept greedy variance tree of [`super::greedy`]
//! instead; given moment tables, [`coherent_regions`] still offers the earlier spread
//! balance, measured less accurate (docs/stability.md): a node splits where the parts'
//! spread per light owed is equal, I_a/k_a = I_b/k_b, with I the energy-weighted squared distance from
//! the part's centroid as in [`super::variance`]: a part with a compact sun needs few
//! lights however bright it is, and I_a grows while I_b shrinks along s, so the position
//! is unique and moves continuously.
//!
//! Before the tree, a frame's compact sources are cut out ([`sources`]): every pixel that
//! holds about a light's share E/N of the energy or more becomes a light of its own, so a
//! small sun moves as its pixels do while the rest of the frame, cut without it, holds
//! still; its weight ramps with its energy and the slots it takes keep their count with
//! hysteresis, so nothing jumps.
//!
//! Unlike the per-frame cut, a region may hold a fraction of a pixel, so a pixel just
//! below the source threshold can be shared by two lights at (almost) one direction, and
//! a region of a dark frame part may hold no energy: such lights are dropped, as are
//! source slots held in reserve with no pixel in them.

use super::median::Axis;
use super::sat::EnergyTable;
use super::variance::MomentTable;
use super::Light;
use crate::probe::Probe;
use crate::sphere::{self, PixelAngles};
use glam::DVec3;
use std::f64::consts::PI;

/// A region with fractional pixel bounds [x0, x1) × [y0, y1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FracRegion {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

/// What the next frame's cut starts from: the split axis of every internal node, keyed by
/// the node's path from the root (depth, and one bit per level: 0 = first part, 1 =
/// second); the seam; and the frame's low azimuthal harmonics, to tell how far the next
/// frame has turned.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CutTree {
    pub lights: usize,
    pub axes: std::collections::BTreeMap<(u32, u128), Axis>,
    /// Each internal node's split position: a row for [`Axis::Y`], a column counted from
    /// the seam for [`Axis::X`].
    pub positions: std::collections::BTreeMap<(u32, u128), f64>,
    /// Where the cut's root begins, in columns from the frame's left edge, in [0, W).
    pub seam: f64,
    /// Per band of rows, the first [`HARMONICS`] Fourier coefficients of the frame's
    /// column energies.
    pub harmonics: Vec<Vec<(f64, f64)>>,
    pub width: usize,
    /// How many pixels were cut out as compact sources (see [`sources`]); the tree's own
    /// `lights` are the rest.
    pub sources: usize,
    /// The kept greedy variance tree, for `--split variance` ([`super::greedy`]).
    pub greedy: Option<super::greedy::GreedyTree>,
}

/// Azimuthal harmonics compared between frames to find a turn of the lighting, in each of
/// [`BANDS`] bands of rows.
pub const HARMONICS: usize = 8;
pub const BANDS: usize = 4;

/// Per band of rows, the k = 1..=HARMONICS coefficients of the band's column energies E_x:
/// Σ_x E_x e^(−2πik(x+½)/W).
pub(crate) fn harmonics(t: &EnergyTable) -> Vec<Vec<(f64, f64)>> {
    let (w, h) = (t.width(), t.height());
    let trig: Vec<Vec<(f64, f64)>> = (1..=HARMONICS)
        .map(|k| {
            (0..w)
                .map(|x| {
                    let a = -2.0 * PI * k as f64 * (x as f64 + 0.5) / w as f64;
                    (a.cos(), a.sin())
                })
                .collect()
        })
        .collect();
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
fn turn_residual(prev: &[(f64, f64)], cur: &[(f64, f64)], s: f64, w: f64) -> f64 {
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

/// How much longer the other side must be before a node changes axis.
pub const HYSTERESIS: f64 = 1.2;

/// How far (as a fraction of the region's energy) a kept split may drift from its target
/// before it moves. Measured at 64 lights over 24 frames (diffuse excess flicker, against
/// no band): sunrise with 3% noise 0.00092 → 0.00017, courtyard under a passing shadow
/// 0.00034 → 0.00016, the turning probes unchanged; but the shipped moving-sun fixture,
/// before its sun became [`sources`], 0.00044 → 0.00058 (splits lag a moving sun). Bands
/// of 0.01–0.25 calm noise and shadows further and make moving content flicker more: 0.1
/// gave 0.0046 on that fixture, 4× the per-frame cut's.
pub const DEAD_BAND: f64 = 0.005;

/// The grid cell of a W×H table's corners holding fractional (x, y), clamped to the table,
/// and the position within it: (ix, iy, tx, ty) with (x, y) = (ix + tx, iy + ty).
fn cell(w: usize, h: usize, x: f64, y: f64) -> (usize, usize, f64, f64) {
    let x = x.clamp(0.0, w as f64);
    let y = y.clamp(0.0, h as f64);
    let ix = (x.floor() as usize).min(w.saturating_sub(1));
    let iy = (y.floor() as usize).min(h.saturating_sub(1));
    (ix, iy, x - ix as f64, y - iy as f64)
}

/// Bilinear interpolation between a cell's corner values a (top left), b (top right),
/// c (bottom left), d (bottom right).
fn bilinear(a: f64, b: f64, c: f64, d: f64, tx: f64, ty: f64) -> f64 {
    let top = a * (1.0 - tx) + b * tx;
    let bottom = c * (1.0 - tx) + d * tx;
    top * (1.0 - ty) + bottom * ty
}

/// S(x, y) at fractional (x, y): the bilinear interpolation of the table, exact for a
/// piecewise-constant energy image. x may run on past W into the frame's second turn
/// round the sphere (a cut whose seam is not at x = 0): S(x + W, y) = S(x, y) + S(W, y).
fn sat_at(t: &EnergyTable, x: f64, y: f64) -> f64 {
    let (w, h) = (t.width(), t.height());
    if x > w as f64 && w > 0 {
        return sat_at(t, x - w as f64, y) + sat_at(t, w as f64, y);
    }
    let (ix, iy, tx, ty) = cell(w, h, x, y);
    let s = |xx: usize, yy: usize| t.prefix(xx, yy);
    bilinear(
        s(ix, iy),
        s(ix + 1, iy),
        s(ix, iy + 1),
        s(ix + 1, iy + 1),
        tx,
        ty,
    )
}

/// The moment table M(x, y) = (Σe·x, Σe·y, Σe·x², Σe·y²) over [0, x) × [0, y) at fractional
/// (x, y), bilinear like [`sat_at`]; past x = W the second turn's pixels are counted at
/// x + W, so a region across the seam has continuous coordinates.
fn moment_at(m: &MomentTable, t: &EnergyTable, x: f64, y: f64) -> [f64; 4] {
    let (w, h) = (t.width(), t.height());
    if x > w as f64 && w > 0 {
        let wf = w as f64;
        let (b, full, eb) = (
            moment_at(m, t, x - wf, y),
            moment_at(m, t, wf, y),
            sat_at(t, x - wf, y),
        );
        return [
            full[0] + b[0] + wf * eb,
            full[1] + b[1],
            full[2] + b[2] + 2.0 * wf * b[0] + wf * wf * eb,
            full[3] + b[3],
        ];
    }
    let (ix, iy, tx, ty) = cell(w, h, x, y);
    let (a, b, c, d) = (
        m.corner(ix, iy),
        m.corner(ix + 1, iy),
        m.corner(ix, iy + 1),
        m.corner(ix + 1, iy + 1),
    );
    std::array::from_fn(|k| bilinear(a[k], b[k], c[k], d[k], tx, ty))
}

/// The spread Σ e·|p − p̄|² of a fractional region (pixel units, x × sin θ at its centre,
/// as [`super::variance`]), 0 when it holds no energy.
pub(crate) fn frac_spread(m: &MomentTable, t: &EnergyTable, r: FracRegion) -> f64 {
    let e = frac_energy(t, r);
    if e.is_nan() || e <= 0.0 {
        return 0.0;
    }
    let (a, b, c, d) = (
        moment_at(m, t, r.x1, r.y1),
        moment_at(m, t, r.x0, r.y1),
        moment_at(m, t, r.x1, r.y0),
        moment_at(m, t, r.x0, r.y0),
    );
    let [mx, my, mxx, myy]: [f64; 4] = std::array::from_fn(|k| (a[k] - b[k]) - (c[k] - d[k]));
    let theta = PI * (r.y0 + r.y1) * 0.5 / t.height() as f64;
    let s = theta.sin();
    let vx = (mxx / e - (mx / e).powi(2)).max(0.0);
    let vy = (myy / e - (my / e).powi(2)).max(0.0);
    let v = e * (s * s * vx + vy);
    if v.is_finite() {
        v
    } else {
        0.0
    }
}

/// Energy of a fractional region.
pub fn frac_energy(t: &EnergyTable, r: FracRegion) -> f64 {
    (sat_at(t, r.x1, r.y1) - sat_at(t, r.x0, r.y1))
        - (sat_at(t, r.x1, r.y0) - sat_at(t, r.x0, r.y0))
}

pub(crate) fn halves(r: FracRegion, axis: Axis, s: f64) -> (FracRegion, FracRegion) {
    match axis {
        Axis::X => (FracRegion { x1: s, ..r }, FracRegion { x0: s, ..r }),
        Axis::Y => (FracRegion { y1: s, ..r }, FracRegion { y0: s, ..r }),
    }
}

/// The axis for a node: the longer side (width × sin θ at the centre row against height),
/// but the previous frame's axis while the other side is less than `HYSTERESIS` × longer.
pub(crate) fn choose_axis(r: FracRegion, height: usize, previous: Option<Axis>) -> Axis {
    let theta = PI * (r.y0 + r.y1) * 0.5 / height as f64;
    let wx = (r.x1 - r.x0) * theta.sin();
    let wy = r.y1 - r.y0;
    match previous {
        Some(Axis::X) if wy <= HYSTERESIS * wx => Axis::X,
        Some(Axis::Y) if wx <= HYSTERESIS * wy => Axis::Y,
        _ if wx >= wy => Axis::X,
        _ => Axis::Y,
    }
}

/// The position s along `axis` where the first part holds `fraction` of the region's
/// energy: binary search over whole-pixel boundaries, then the exact linear solution
/// within the pixel (energy is linear in s there).
pub(crate) fn split_position(t: &EnergyTable, r: FracRegion, axis: Axis, fraction: f64) -> f64 {
    let total = frac_energy(t, r);
    let target = fraction * total;
    let (start, end) = match axis {
        Axis::X => (r.x0, r.x1),
        Axis::Y => (r.y0, r.y1),
    };
    let before = |s: f64| frac_energy(t, halves(r, axis, s).0);
    if total.is_nan() || total <= 0.0 {
        return start + fraction * (end - start);
    }
    // Boundaries: start, the whole pixels inside, end.
    let (mut lo, mut hi) = (start.ceil() as i64, end.floor() as i64);
    let mut a = start;
    let mut b = end;
    // Find the smallest whole boundary with before ≥ target.
    if lo <= hi {
        let mut found = None;
        while lo <= hi {
            let mid = lo + (hi - lo) / 2;
            if before(mid as f64) >= target {
                found = Some(mid);
                hi = mid - 1;
            } else {
                lo = mid + 1;
            }
        }
        match found {
            Some(m) => {
                b = m as f64;
                a = ((m - 1) as f64).max(start);
            }
            None => a = (end.floor()).max(start),
        }
    }
    let (ea, eb) = (before(a), before(b));
    if eb > ea {
        (a + (target - ea) / (eb - ea) * (b - a)).clamp(a, b)
    } else {
        a
    }
}

/// A pixel's source weight rises from 0 at [`SOURCE_OFF`] times a light's share E/N of
/// the frame's energy to 1 at [`SOURCE_ON`] times it.
pub const SOURCE_OFF: f64 = 0.5;
pub const SOURCE_ON: f64 = 1.0;

/// The compact sources of a frame cut into `n` lights.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Sources {
    /// Light slots held for sources; the rest of the frame is cut for n − slots lights.
    pub slots: usize,
    /// (pixel index y·W + x, weight in (0, 1]), brightest first (ties in pixel order):
    /// the part of each pixel that is a light of its own.
    pub pixels: Vec<(usize, f64)>,
}

/// The frame's compact sources: pixels holding about a light's share E/N of the energy
/// or more. Such a pixel is given a light of its own, exactly itself: a finer split would
/// only share it between lights at one direction, and a coarser one would blur a small
/// sun that the reference integrates pixel by pixel. So a one-pixel sun is one light, and
/// a sun of nine pixels moving over a still sky is nine lights moving with it while the
/// rest of the frame, cut without it, holds still.
///
/// `t` is the frame's energy table, for E. Everything here changes continuously with the
/// frame, so that lights do not jump: a pixel's weight w ramps from 0 at
/// [`SOURCE_OFF`]·E/N to 1 at [`SOURCE_ON`]·E/N (its light holds w of the pixel, the rest
/// of the frame the other 1 − w), and the number of slots, which sets the rest's tree, is
/// kept from `previous` while it still holds every pixel of non-zero weight and no more
/// than twice as many plus two. When it must change it becomes c + 1 + ⌊c/4⌋ for the c
/// pixels of non-zero weight, so a source that grows a little finds room. Slots without a
/// pixel give no light. At most n − 1 slots are held, so the rest of the frame keeps a
/// light.
pub fn sources(probe: &Probe, t: &EnergyTable, n: usize, previous: Option<usize>) -> Sources {
    let (w, h) = (probe.width, probe.height);
    let total = t.energy(t.full());
    if n < 2 || w == 0 || h == 0 || !(total > 0.0 && total.is_finite()) {
        return Sources::default();
    }
    let share = total / n as f64;
    let d_omega = sphere::row_solid_angles(w, h);
    let mut bright: Vec<(usize, f64)> = Vec::new();
    // Most pixels are far below a light's share: each block of a row is first tested in
    // f32 with a margin (one vectorisable pass), and only blocks that may hold a pixel
    // above the ramp's foot, luminance > SOURCE_OFF · share / dΩ, are looked at in f64.
    const BLOCK: usize = 32;
    let l32 = probe.luminance.map(|c| c as f32);
    for (y, row) in probe.rgb.chunks_exact(w).take(h).enumerate() {
        let foot = SOURCE_OFF * share / d_omega[y];
        let foot32 = (foot * (1.0 - 1e-3)) as f32;
        for (b, block) in row.chunks(BLOCK).enumerate() {
            let any = block.iter().fold(false, |any, p| {
                any | (l32[0] * p[0] + l32[1] * p[1] + l32[2] * p[2] > foot32)
            });
            if !any {
                continue;
            }
            for (k, &p) in block.iter().enumerate() {
                let lum = probe.y(p);
                if lum > foot {
                    let ramp = (lum * d_omega[y] / share - SOURCE_OFF) / (SOURCE_ON - SOURCE_OFF);
                    if ramp > 0.0 {
                        bright.push((y * w + b * BLOCK + k, ramp));
                    }
                }
            }
        }
    }
    bright.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let c = bright.len();
    let slots = match previous {
        Some(p) if c <= p && p <= 2 * c + 2 => p,
        _ if c == 0 => 0,
        _ => c + 1 + c / 4,
    }
    .min(n - 1);
    bright.truncate(slots);
    for p in &mut bright {
        p.1 = p.1.min(1.0);
    }
    Sources {
        slots,
        pixels: bright,
    }
}

/// One band of rows' azimuthal harmonics: (real, imaginary) for k = 1…[`HARMONICS`].
pub type Harmonics = Vec<(f64, f64)>;

/// The seam of a first frame, from its content: opposite the azimuth of the energy's first
/// harmonic (summed over the bands), so the brightest side is not cut in two, and so that a
/// fresh start anywhere in a turning shot (a farm chunk) puts the seam where a run from
/// the shot's start has turned it. A frame turned by s columns has its seam s further.
fn content_seam(harmonics: &[Harmonics], width: usize) -> f64 {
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
/// a fixed seam. A first frame's is 0, or with `from_content` comes from its content
/// ([`content_seam`]).
pub(crate) fn turned_root(
    t: &EnergyTable,
    previous: Option<(f64, &[Harmonics])>,
    harmonics: &[Harmonics],
    from_content: bool,
) -> (f64, FracRegion) {
    let width = t.width();
    let seam = match previous.filter(|_| width > 0) {
        Some((seam, h)) => (seam + azimuth_shift(h, harmonics, width)).rem_euclid(width as f64),
        None if from_content && width > 0 => content_seam(harmonics, width),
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

/// Cuts a frame into `n` fractional regions, following `previous` (the last frame's tree)
/// where hysteresis allows; returns the regions and this frame's tree.
///
/// A region at most one pixel wide and one pixel high is not split (splitting it would
/// only share one pixel between lights at one direction); the lights it cannot take go
/// on, in depth-first order, to the next part of the cut. (Requiring whole pixels on both
/// sides of every split was tried: it makes leaves near a small sun switch on and off as
/// the sun moves, and on the sunrise probe turning 0.25°/frame raised the diffuse excess
/// flicker from 0.00012 to 0.0026 for no gain in error.)
pub fn coherent_regions(
    t: &EnergyTable,
    moments: Option<&MomentTable>,
    n: usize,
    previous: Option<&CutTree>,
) -> (Vec<FracRegion>, CutTree) {
    let width = t.width();
    let harmonics = harmonics(t);
    let previous_seam = previous
        .filter(|p| p.width == width)
        .map(|p| (p.seam, p.harmonics.as_slice()));
    let (seam, root) = turned_root(t, previous_seam, &harmonics, false);
    let mut cut = Coherent {
        table: t,
        moments,
        previous: previous.filter(|p| p.lights == n),
        tree: CutTree {
            lights: n,
            axes: Default::default(),
            positions: Default::default(),
            seam,
            harmonics,
            width,
            sources: 0,
            greedy: None,
        },
        leaves: Vec::with_capacity(n.min(t.width() * t.height())),
    };
    if n > 0 {
        let unplaced = cut.split_owed(root, n, (0, 0));
        // Lights no part could take (a frame with fewer than N pixels' worth of room)
        // stay unplaced: fewer lights, never a light without room.
        let _ = unplaced;
    }
    (cut.leaves, cut.tree)
}

struct Coherent<'a> {
    table: &'a EnergyTable,
    /// With moment tables, splits balance the parts' spread per light (see
    /// [`Coherent::balanced`]) instead of their energy.
    moments: Option<&'a MomentTable>,
    previous: Option<&'a CutTree>,
    tree: CutTree,
    leaves: Vec<FracRegion>,
}

impl Coherent<'_> {
    /// The split position where the parts' spreads per light owed are equal,
    /// I_a / k_a = I_b / k_b: I_a grows and I_b shrinks as s moves, so the position is
    /// unique and moves continuously with the lighting. The previous position is kept while
    /// the normalised imbalance (I_a/k_a − I_b/k_b) / (I_a/k_a + I_b/k_b) stays within
    /// 2·[`DEAD_BAND`].
    fn balanced(
        &self,
        m: &MomentTable,
        r: FracRegion,
        axis: Axis,
        ka: usize,
        kb: usize,
        kept: Option<f64>,
    ) -> f64 {
        let (start, end) = match axis {
            Axis::X => (r.x0, r.x1),
            Axis::Y => (r.y0, r.y1),
        };
        let imbalance = |s: f64| {
            let (a, b) = halves(r, axis, s);
            let (ia, ib) = (
                frac_spread(m, self.table, a) / ka as f64,
                frac_spread(m, self.table, b) / kb as f64,
            );
            if ia + ib > 0.0 {
                (ia - ib) / (ia + ib)
            } else {
                0.0
            }
        };
        if let Some(k) = kept.filter(|&k| k > start && k < end) {
            if imbalance(k).abs() <= 2.0 * DEAD_BAND {
                return k;
            }
        }
        // All spread in one point (no spread anywhere): split by energy instead.
        if imbalance(0.5 * (start + end)) == 0.0 && frac_spread(m, self.table, r) == 0.0 {
            return split_position(self.table, r, axis, ka as f64 / (ka + kb) as f64);
        }
        let (mut lo, mut hi) = (start, end);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if imbalance(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// The split position for a part holding `target` of the region's energy. The previous
    /// frame's position is kept while the fraction it gives stays within [`DEAD_BAND`] of
    /// the target; past that, the position moves only as far as the band's edge. So a
    /// split stays put under noise and small changes, and moves continuously, never
    /// jumping, when the lighting moves.
    fn position(&self, r: FracRegion, axis: Axis, target: f64, kept: Option<f64>) -> f64 {
        let (start, end) = match axis {
            Axis::X => (r.x0, r.x1),
            Axis::Y => (r.y0, r.y1),
        };
        let total = frac_energy(self.table, r);
        match kept {
            Some(k) if k > start && k < end && total > 0.0 => {
                let f = frac_energy(self.table, halves(r, axis, k).0) / total;
                if (f - target).abs() <= DEAD_BAND {
                    k
                } else {
                    let edge = target + DEAD_BAND * (f - target).signum();
                    split_position(self.table, r, axis, edge.clamp(0.0, 1.0))
                }
            }
            _ => split_position(self.table, r, axis, target),
        }
    }

    /// Cuts `r` for `owed` lights; returns how many it could not place.
    fn split_owed(&mut self, r: FracRegion, owed: usize, path: (u32, u128)) -> usize {
        if owed == 0 {
            return 0;
        }
        let tiny = r.x1 - r.x0 <= 1.0 && r.y1 - r.y0 <= 1.0;
        if owed == 1 || tiny || path.0 >= 127 {
            self.leaves.push(r);
            return owed - 1;
        }
        let axis = choose_axis(
            r,
            self.table.height(),
            self.previous.and_then(|p| p.axes.get(&path).copied()),
        );
        self.tree.axes.insert(path, axis);
        let first = owed / 2;
        let target = first as f64 / owed as f64;
        let seam = self.tree.seam;
        let to_abs = |v: f64| if axis == Axis::X { v + seam } else { v };
        let kept = self
            .previous
            .filter(|p| p.axes.get(&path) == Some(&axis))
            .and_then(|p| p.positions.get(&path).copied())
            .map(to_abs);
        let s = match self.moments {
            Some(m) => self.balanced(m, r, axis, first, owed - first, kept),
            None => self.position(r, axis, target, kept),
        };
        self.tree
            .positions
            .insert(path, if axis == Axis::X { s - seam } else { s });
        let (a, b) = halves(r, axis, s);
        let depth = path.0 + 1;
        let left = self.split_owed(a, first, (depth, path.1));
        self.split_owed(b, owed - first + left, (depth, path.1 | (1u128 << path.0)))
    }
}

/// Coverage of pixel i by [lo, hi): the length of [i, i + 1) ∩ [lo, hi).
fn coverage(i: usize, lo: f64, hi: f64) -> f64 {
    ((i as f64 + 1.0).min(hi) - (i as f64).max(lo)).max(0.0)
}

/// Σ over the pixels of `row` (frame columns `x0..`, `sin λ`/`cos λ` from `angles`) of
/// weight × (R, G, B, Y, Y sin λ, Y cos λ), added to `acc`.
fn accumulate(
    row: &[[f32; 3]],
    x0: usize,
    angles: &PixelAngles,
    lum_w: &[f64; 3],
    weight: f64,
    acc: &mut [f64; 6],
) {
    let n = row.len();
    let (sin, cos) = (&angles.sin_lon[x0..x0 + n], &angles.cos_lon[x0..x0 + n]);
    // Four interleaved partial sums (pixel i into sum i mod 4), added in a fixed order:
    // shorter dependency chains, and the same result every run.
    let mut s = [[0.0f64; 6]; 4];
    let add = |s: &mut [f64; 6], p: &[f32; 3], sp: f64, cp: f64| {
        let (r, g, b) = (p[0] as f64, p[1] as f64, p[2] as f64);
        let lum = (lum_w[0] * r + lum_w[1] * g + lum_w[2] * b).max(0.0);
        s[0] += r;
        s[1] += g;
        s[2] += b;
        s[3] += lum;
        s[4] += lum * sp;
        s[5] += lum * cp;
    };
    let quads = n / 4 * 4;
    for ((p, sp), cp) in row[..quads]
        .chunks_exact(4)
        .zip(sin[..quads].chunks_exact(4))
        .zip(cos[..quads].chunks_exact(4))
    {
        for j in 0..4 {
            add(&mut s[j], &p[j], sp[j], cp[j]);
        }
    }
    for j in quads..n {
        add(&mut s[j - quads], &row[j], sin[j], cos[j]);
    }
    for (k, a) in acc.iter_mut().enumerate() {
        *a += ((s[0][k] + s[1][k]) + (s[2][k] + s[3][k])) * weight;
    }
}

/// One light per fractional region: Σ coverage · L · dΩ per channel, and the energy
/// centroid on the sphere (the region's centre where the energy has no direction). Lights
/// without energy are left out.
pub fn place_frac(probe: &Probe, regions: &[FracRegion]) -> Vec<Light> {
    let (w, h) = (probe.width, probe.height);
    let angles = PixelAngles::new(w, h);
    let d_omega = sphere::row_solid_angles(w, h);
    let mut out = Vec::with_capacity(regions.len());
    for r in regions {
        let (mut rgb, mut dir, mut energy) = ([0.0f64; 3], DVec3::ZERO, 0.0f64);
        let ys = r.y0.floor() as usize..(r.y1.ceil() as usize).min(h);
        // Columns in the cut's unrolled coordinates (past W after a moved seam): whole
        // columns [full_start, full_end), and at most one partly covered column at either
        // end (distinct: start < full_start ≤ full_end < end when both exist).
        let end = (r.x1.ceil() as usize).min(2 * w);
        let start = (r.x0.floor() as usize).min(end);
        let full_start = (r.x0.ceil() as usize).clamp(start, end);
        let full_end = (r.x1.floor() as usize).clamp(full_start, end);
        let partial = (start..full_start).chain(full_end..end);
        for y in ys {
            let wy = coverage(y, r.y0, r.y1) * d_omega[y];
            if wy == 0.0 {
                continue;
            }
            let row = &probe.rgb[y * w..(y + 1) * w];
            let mut acc = [0.0f64; 6];
            // Whole columns, as at most two runs of frame columns (before and after W).
            for (lo, hi) in [(full_start, full_end.min(w)), (full_start.max(w), full_end)] {
                if lo < hi {
                    let px = if lo < w { lo } else { lo - w };
                    accumulate(
                        &row[px..px + (hi - lo)],
                        px,
                        &angles,
                        &probe.luminance,
                        1.0,
                        &mut acc,
                    );
                }
            }
            for x in partial.clone() {
                let wx = coverage(x, r.x0, r.x1);
                if wx > 0.0 {
                    let px = if x < w { x } else { x - w };
                    accumulate(
                        &row[px..px + 1],
                        px,
                        &angles,
                        &probe.luminance,
                        wx,
                        &mut acc,
                    );
                }
            }
            let [sr, sg, sb, sy, ssin, scos] = acc;
            rgb[0] += sr * wy;
            rgb[1] += sg * wy;
            rgb[2] += sb * wy;
            energy += sy * wy;
            let (st, ct) = (angles.sin_theta[y], angles.cos_theta[y]);
            dir += sphere::row_weighted_direction(st, ct, sy, ssin, scos) * wy;
        }
        if energy.is_nan() || energy <= 0.0 {
            continue;
        }
        let len = dir.length();
        let direction = if len > 1e-9 * energy && len.is_finite() {
            dir / len
        } else {
            sphere::direction_from_uv(
                ((r.x0 + r.x1) * 0.5 / probe.width as f64).rem_euclid(1.0),
                (r.y0 + r.y1) * 0.5 / probe.height as f64,
            )
        };
        // Reported in frame columns: a region that crosses the frame's edge has x1 > W.
        let shift = if r.x0 >= probe.width as f64 {
            probe.width as f64
        } else {
            0.0
        };
        out.push(Light {
            direction,
            rgb,
            region: super::Region::new(
                (r.x0 - shift).floor() as u32,
                r.y0.floor() as u32,
                (r.x1 - shift).ceil() as u32,
                r.y1.ceil() as u32,
            ),
        });
    }
    out
}
