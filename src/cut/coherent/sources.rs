//! Compact sources: pixels holding about a light's share of the energy or more, each cut
//! out as a light of its own.

use super::*;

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
    bright.truncate(n - 1);
    for p in &mut bright {
        p.1 = p.1.min(1.0);
    }
    Sources { pixels: bright }
}
