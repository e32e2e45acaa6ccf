//! Compact sources: a small sun, found from the pixels that hold about a light's share of
//! the energy or more, cut out with its surroundings and given lights of its own.

use super::blob::source_lights;
use crate::cut::blocks::BLOCK;
use crate::cut::sat::Energy;
use crate::light::Light;
use crate::light::Region;
use crate::probe::Probe;
use crate::sphere;

/// A pixel's source weight rises from 0 at `SOURCE_OFF` times a light's share E/N of
/// the frame's energy to 1 at `SOURCE_ON` times it.
pub(crate) const SOURCE_OFF: f64 = 0.5;
pub(crate) const SOURCE_ON: f64 = 1.0;

/// The compact sources of a frame cut into `n` lights.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Sources {
    /// (pixel index y·W + x, weight in (0, 1]): the part of each pixel that a source's
    /// light holds, source by source ([`Source::pixels`]), each in pixel order.
    pub pixels: Vec<(usize, f64)>,
    /// The sources, the most energetic first.
    pub list: Vec<Source>,
}

/// One compact source of a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Source {
    /// Its pixels, a range of [`Sources::pixels`].
    pub pixels: std::ops::Range<usize>,
    /// How many lights it is cut into ([`super::source_lights`]).
    pub lights: usize,
    /// Its energy centroid (a unit vector), by which the next frame finds it.
    pub centre: glam::DVec3,
}

impl Sources {
    /// How many lights the sources take; the rest of the frame is cut for the n − slots
    /// other lights.
    #[must_use]
    pub fn slots(&self) -> usize {
        self.list.iter().map(|s| s.lights).sum()
    }

    /// Every source's lights: what it takes of its pixels, radiance × solid angle, cut
    /// into its count of parts of equal energy ([`super::source_lights`]).
    #[must_use]
    pub fn lights(&self, probe: &Probe, d_omega: &[f64]) -> Vec<Light> {
        self.list
            .iter()
            .flat_map(|s| source_lights(probe, d_omega, &self.pixels[s.pixels.clone()], s.lights))
            .collect()
    }
}

/// How far, in pixels (8-connected steps), a source reaches around each of its bright
/// pixels.
pub(crate) const HALO: usize = 2;

/// A pixel of a source's halo is taken at a weight that ramps from 0 at `HALO_OFF`
/// times a light's share E/N to 1 at `HALO_ON` times it: a faint sky round a sun stays
/// with the rest of the frame.
pub(crate) const HALO_OFF: f64 = 1e-3;
pub(crate) const HALO_ON: f64 = 2e-3;

/// A source asks for one light per (RMS radius / this)², so each of its lights stands for
/// a part about this wide.
pub(crate) const PIECE_RADIUS_DEG: f64 = 0.5;

/// A source is the last frame's source whose centroid is nearest, within this many degrees.
pub(crate) const MATCH_DEG: f64 = 2.0;

/// The frame's compact sources, given `previous`, the last frame's (centroid, lights).
///
/// - **Bright pixels.** A pixel holding about a light's share E/N of the frame's energy or
///   more is bright, with a weight c that changes continuously with the frame: it ramps
///   from 0 at `SOURCE_OFF`·E/N to 1 at `SOURCE_ON`·E/N (`t`, the frame's energy
///   table, gives E).
/// - **A source** is a connected group of the pixels within `HALO` pixels of a bright
///   one, each taken at the largest c of the bright pixels it is near: the source's lights
///   hold that part of the pixel, the rest of the frame the remainder. So an antialiased
///   sun's faint edge pixels are the sun's, not the edge of a dark region of the rest
///   whose light would swing towards the sun as it moves, and a sun whose pixels cross
///   the threshold one by one is still one source: the rest's light count, and so its
///   tree, does not change with them.
/// - **Its lights.** A source asks for (ρ / `PIECE_RADIUS_DEG`)² lights, ρ its energy's
///   RMS angular radius, rounded, at least one and at most its bright pixels; the last
///   frame's count for the same source (within `MATCH_DEG`) is kept while the ask stays
///   within one of it. A small sun is one light; a sun of nine pixels 4° across is nine,
///   cut by [`super::source_lights`] so that they move with it. A source spread thinly over
///   a large box (a chain of suns across the frame) is one light.
/// - At most n − 1 lights go to sources (the most energetic first), so that the rest of the
///   frame keeps one; the rest is cut for the other lights, so a frame has exactly n.
#[must_use]
pub fn sources(probe: &Probe, t: &Energy, n: usize, previous: &[(glam::DVec3, usize)]) -> Sources {
    let (w, h) = (probe.width, probe.height);
    let total = t.energy(t.full());
    if n < 2 || w == 0 || h == 0 || !(total > 0.0 && total.is_finite()) {
        return Sources::default();
    }
    let share = total / n as f64;
    let d_omega = sphere::row_solid_angles(w, h);
    let mut bright: Vec<(usize, f64)> = Vec::new();
    // Most pixels are far below a light's share, and a pixel's energy is at most its
    // block's: only blocks of the energy table whose sum reaches the ramp's foot
    // SOURCE_OFF · share (less a margin far above the sums' rounding) are looked at, pixel
    // by pixel, in f64, with the test that sets the weights.
    let foot_energy = SOURCE_OFF * share * (1.0 - 1e-6);
    let (wb, hb) = (w as u32, h as u32);
    for y0 in (0..hb).step_by(BLOCK) {
        let y1 = (y0 + BLOCK as u32).min(hb);
        for x0 in (0..wb).step_by(BLOCK) {
            let x1 = (x0 + BLOCK as u32).min(wb);
            if t.energy(Region::new(x0, y0, x1, y1)) < foot_energy {
                continue;
            }
            for y in y0 as usize..y1 as usize {
                for x in x0 as usize..x1 as usize {
                    let lum = probe.y(probe.rgb[y * w + x]);
                    if let Some(ramp) = ramp(lum, d_omega[y], share) {
                        bright.push((y * w + x, ramp));
                    }
                }
            }
        }
    }
    blobs(probe, &d_omega, &brightest(bright, n), n, previous, share)
}

/// The sources grown from bright pixels `cores` (index, weight c): every pixel with
/// energy within `HALO` of a bright pixel q is taken at weight max c(q) over those q;
/// the 8-connected groups of taken pixels (wrapping round the seam) are the sources, each
/// with its lights (see [`sources`]), at most n − 1 lights in all, the most energetic
/// source first.
fn blobs(
    probe: &Probe,
    d_omega: &[f64],
    cores: &[(usize, f64)],
    n: usize,
    previous: &[(glam::DVec3, usize)],
    share: f64,
) -> Sources {
    let (w, h) = (probe.width, probe.height);
    let r = HALO as isize;
    let energy = |j: usize| probe.y(probe.rgb[j]) * d_omega[j / w];
    // (pixel, weight, bright) of every pixel a bright one reaches, sorted by pixel, each
    // at the largest weight it is given.
    let mut taken: Vec<(usize, f64, bool)> = Vec::new();
    for &(i, c) in cores {
        let (x, y) = ((i % w) as isize, (i / w) as isize);
        for dy in -r..=r {
            let yy = y + dy;
            if yy < 0 || yy >= h as isize {
                continue;
            }
            for dx in -r..=r {
                let xx = (x + dx).rem_euclid(w as isize);
                let j = yy as usize * w + xx as usize;
                let g = ((energy(j) / share - HALO_OFF) / (HALO_ON - HALO_OFF)).clamp(0.0, 1.0);
                if g.is_nan() || g <= 0.0 {
                    continue;
                }
                taken.push((j, c * g, j == i));
            }
        }
    }
    taken.sort_by(|a, b| a.0.cmp(&b.0).then(b.1.total_cmp(&a.1)));
    let mut merged: Vec<(usize, f64, bool)> = Vec::with_capacity(taken.len());
    for t in taken {
        match merged.last_mut() {
            // The first of a pixel's entries has its largest weight.
            Some(m) if m.0 == t.0 => m.2 |= t.2,
            _ => merged.push(t),
        }
    }
    let taken = merged;
    let find = |j: usize| taken.binary_search_by_key(&j, |t| t.0).ok();
    // Connected groups, by a flood over the taken pixels.
    let mut group = vec![usize::MAX; taken.len()];
    let mut groups: Vec<Vec<(usize, f64)>> = Vec::new();
    let mut bright_in: Vec<usize> = Vec::new();
    for start in 0..taken.len() {
        if group[start] != usize::MAX {
            continue;
        }
        let g = groups.len();
        let (mut members, mut bright) = (Vec::new(), 0);
        let mut stack = vec![start];
        group[start] = g;
        while let Some(k) = stack.pop() {
            let (i, weight, is_bright) = taken[k];
            members.push((i, weight));
            bright += usize::from(is_bright);
            let (x, y) = ((i % w) as isize, (i / w) as isize);
            for dy in -1..=1isize {
                let yy = y + dy;
                if yy < 0 || yy >= h as isize {
                    continue;
                }
                for dx in -1..=1isize {
                    let j = yy as usize * w + (x + dx).rem_euclid(w as isize) as usize;
                    if let Some(q) = find(j).filter(|&q| group[q] == usize::MAX) {
                        group[q] = g;
                        stack.push(q);
                    }
                }
            }
        }
        members.sort_by_key(|m| m.0);
        groups.push(members);
        bright_in.push(bright);
    }
    // (energy, pixels, bright pixels) of each source.
    let mut ranked: Vec<(f64, Members, usize)> = groups
        .into_iter()
        .zip(bright_in)
        .map(|(m, b)| (m.iter().map(|&(i, wt)| wt * energy(i)).sum(), m, b))
        .collect();
    ranked.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1[0].0.cmp(&b.1[0].0)));
    let cos_match = MATCH_DEG.to_radians().cos();
    let mut out = Sources::default();
    let mut left = n.saturating_sub(1);
    for (_, m, bright) in ranked {
        if left == 0 {
            break;
        }
        let (centre, t) = extent(probe, d_omega, &m);
        // The last frame's count for this source (the nearest within MATCH_DEG) is kept
        // while the target stays within one light of it. (An ask of at most one gives one
        // light whatever was kept: no search.)
        let kept = previous
            .iter()
            .filter(|_| t > 1.0)
            .filter(|p| p.0.dot(centre) > cos_match)
            .max_by(|a, b| a.0.dot(centre).total_cmp(&b.0.dot(centre)))
            .map(|p| p.1)
            .filter(|&k| (t - k as f64).abs() < 1.0);
        // At most one light per bright pixel: a one-pixel sun is one light however wide
        // the pixel. A source sparse in its box is one light (see `source_lights`).
        let bright = if super::blob::windowed(probe, &m) {
            bright.max(1)
        } else {
            1
        };
        let k = kept
            .unwrap_or((t.round() as usize).max(1))
            .min(bright)
            .min(left);
        left -= k;
        let start = out.pixels.len();
        out.pixels.extend(m);
        out.list.push(Source {
            pixels: start..out.pixels.len(),
            lights: k,
            centre,
        });
    }
    out
}

/// A source of pixels `m` (index, weight): its energy centroid, and how many lights it
/// asks for, (ρ / `PIECE_RADIUS_DEG`)² with ρ its energy's RMS angular distance from the
/// centroid (unrounded): one for a sun smaller than a light's reach, more as it grows.
fn extent(probe: &Probe, d_omega: &[f64], m: &[(usize, f64)]) -> (glam::DVec3, f64) {
    let (w, h) = (probe.width, probe.height);
    let (mut sum, mut e) = (glam::DVec3::ZERO, 0.0);
    for &(i, wt) in m {
        let ei = wt * probe.y(probe.rgb[i]) * d_omega[i / w];
        sum += sphere::pixel_direction(i % w, i / w, w, h) * ei;
        e += ei;
    }
    let len = sum.length();
    if !(len > 0.0 && e > 0.0) {
        return (glam::DVec3::Y, 1.0);
    }
    // Σ e |d − c|² / Σ e = 2 (1 − |Σ e d| / Σ e) for unit d and the centroid c.
    let rho2 = (2.0 * (1.0 - len / e)).max(0.0);
    (sum / len, rho2 / PIECE_RADIUS_DEG.to_radians().powi(2))
}

/// A source's pixels: (index, weight), in pixel order.
type Members = Vec<(usize, f64)>;

/// The ramp of a pixel of luminance `lum` and solid angle `d_omega` (see [`sources`]),
/// unclamped, when it is above the foot; a light's share of the frame is `share`.
fn ramp(lum: f64, d_omega: f64, share: f64) -> Option<f64> {
    if lum <= SOURCE_OFF * share / d_omega {
        return None;
    }
    let ramp = (lum * d_omega / share - SOURCE_OFF) / (SOURCE_ON - SOURCE_OFF);
    (ramp > 0.0).then_some(ramp)
}

/// The sources of a frame cut into `n` lights from its pixels above the foot (index,
/// ramp): the n − 1 brightest, weights clamped to 1.
fn brightest(mut bright: Vec<(usize, f64)>, n: usize) -> Vec<(usize, f64)> {
    bright.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    bright.truncate(n - 1);
    for p in &mut bright {
        p.1 = p.1.min(1.0);
    }
    bright
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cut::sat::EnergyTable;

    /// Every pixel's weight from the definition, with no block skipped.
    fn every_pixel(probe: &Probe, n: usize) -> Sources {
        let (w, h) = (probe.width, probe.height);
        let t = EnergyTable::new(probe);
        let share = t.over(probe).energy(t.over(probe).full()) / n as f64;
        let d_omega = sphere::row_solid_angles(w, h);
        let mut bright = Vec::new();
        for y in 0..h {
            for x in 0..w {
                if let Some(r) = ramp(probe.y(probe.rgb[y * w + x]), d_omega[y], share) {
                    bright.push((y * w + x, r));
                }
            }
        }
        blobs(probe, &d_omega, &brightest(bright, n), n, &[], share)
    }

    #[test]
    fn skipping_dark_blocks_finds_every_source() {
        // Sizes that are not multiples of the block, a sun on a block corner, pixels at
        // the ramp's foot (where a block sum just reaches it), and a frame whose bright
        // pixels spread over many blocks.
        let mut cases = Vec::new();
        for (w, h) in [(37usize, 21usize), (64, 32), (100, 50)] {
            let mut p = Probe::constant(w, h, [0.05; 3]);
            for (i, px) in p.rgb.iter_mut().enumerate() {
                let v = ((i * 7919) % 101) as f32 * 0.01;
                *px = [v, 0.5 * v, 0.25];
            }
            *p.at_mut(15, 15) = [400.0, 380.0, 350.0];
            *p.at_mut(16, 16) = [90.0; 3];
            *p.at_mut(w - 1, h - 1) = [60.0; 3];
            cases.push(p.clone());
            // A patch of equal pixels across block lines, each about two lights' shares.
            for y in 13..19 {
                for x in 13..19 {
                    *p.at_mut(x, y) = [300.0 + (x * y) as f32, 290.0, 280.0];
                }
            }
            cases.push(p);
        }
        // A block holding exactly a pixel at the foot and nothing else.
        let (w, h, n) = (64usize, 32usize, 8usize);
        let d = sphere::row_solid_angles(w, h);
        let mut p = Probe::constant(w, h, [0.0; 3]);
        *p.at_mut(40, 20) = [1000.0; 3];
        // With f the pixel's energy and T0 the rest's: f = SOURCE_OFF · (T0 + f) / N at the
        // foot; the pixel is put 3e-7 above it (more than f32's rounding, less than the
        // skip's margin).
        let rest = 1000.0f32 as f64 * d[20];
        let foot = SOURCE_OFF * rest / (n as f64 - SOURCE_OFF);
        *p.at_mut(3, 5) = [(foot / d[5] * (1.0 + 3e-7)) as f32; 3];
        let at_foot = every_pixel(&p, n);
        assert!(at_foot
            .pixels
            .iter()
            .any(|&(i, wt)| i == 5 * w + 3 && wt < 1e-5));
        cases.push(p);
        for (k, p) in cases.iter().enumerate() {
            for n in [2, 8, 64, 300] {
                let t = EnergyTable::new(p);
                let got = sources(p, &t.over(p), n, &[]);
                assert_eq!(got, every_pixel(p, n), "case {k}, N = {n}");
            }
        }
        assert!(cases.iter().any(|p| every_pixel(p, 64).pixels.len() > 20));
    }
}
