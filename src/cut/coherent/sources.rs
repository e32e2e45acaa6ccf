//! Compact sources: pixels holding about a light's share of the energy or more, each cut
//! out as a light of its own.

use super::*;
use crate::cut::sat::BLOCK;
use crate::cut::Region;

/// A pixel's source weight rises from 0 at [`SOURCE_OFF`] times a light's share E/N of
/// the frame's energy to 1 at [`SOURCE_ON`] times it.
pub const SOURCE_OFF: f64 = 0.5;
pub const SOURCE_ON: f64 = 1.0;

/// The compact sources of a frame cut into `n` lights.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Sources {
    /// (pixel index y·W + x, weight in (0, 1]), brightest first (ties in pixel order):
    /// the part of each pixel that is a light of its own.
    pub pixels: Vec<(usize, f64)>,
}

impl Sources {
    /// How many pixels are sources; the rest of the frame is cut for n − slots lights.
    #[must_use]
    pub fn slots(&self) -> usize {
        self.pixels.len()
    }
}

/// The frame's compact sources: pixels holding about a light's share E/N of the energy
/// or more. Such a pixel is given a light of its own, exactly itself: a finer split would
/// only share it between lights at one direction, and a coarser one would blur a small
/// sun that the reference integrates pixel by pixel. So a one-pixel sun is one light, and
/// a sun of nine pixels moving over a still sky is nine lights moving with it while the
/// rest of the frame, cut without it, holds still.
///
/// `t` is the frame's energy table, for E. A pixel's weight w changes continuously with
/// the frame: it ramps from 0 at [`SOURCE_OFF`]·E/N to 1 at [`SOURCE_ON`]·E/N (its light
/// holds w of the pixel, the rest of the frame the other 1 − w). Every pixel of non-zero
/// weight is a source, at most n − 1 of them (the brightest), so that the rest of the frame
/// keeps a light; the rest is cut for the other lights, so a frame has exactly n, and a
/// change of count is one split or merge of the kept tree. (Slots kept with hysteresis and
/// held in reserve left frames with fewer lights and cost accuracy: docs/stability.md.)
#[must_use]
pub fn sources(probe: &Probe, t: &Energy, n: usize) -> Sources {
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
    brightest(bright, n)
}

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
fn brightest(mut bright: Vec<(usize, f64)>, n: usize) -> Sources {
    bright.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    bright.truncate(n - 1);
    for p in &mut bright {
        p.1 = p.1.min(1.0);
    }
    Sources { pixels: bright }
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
        brightest(bright, n)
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
                let got = sources(p, &t.over(p), n);
                assert_eq!(got, every_pixel(p, n), "case {k}, N = {n}");
            }
        }
        assert!(cases.iter().any(|p| every_pixel(p, 64).slots() > 20));
    }
}
