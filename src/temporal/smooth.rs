//! Smoothing along tracks: less flicker, no lag on real change, and every frame keeps its
//! own total energy.
//!
//! For a light of track t at frame f, over the frames g of the same track with
//! |g − f| ≤ r, the window cut symmetrically at the track's ends (so a window never leans
//! to one side, which is what would make it lag):
//! - energy: the median of ln E. A median passes a real step through unchanged, at the
//!   frame it happens (a light that switches on is at full strength at once), and removes
//!   the one-frame wobbles of split boundaries.
//! - direction: the normalised mean of directions weighted by energy × (r + 1 − |g − f|).
//!   For a light moving at constant speed that mean is its position now: no lag.
//!
//! Each light keeps its own colour, scaled to the smoothed energy; then each frame's
//! lights are scaled per channel so that their Σ rgb is again that frame's ∫ L dΩ.

use crate::cut::Light;
use crate::measure::flicker::TrackedFrame;
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How tracks are smoothed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SmoothSettings {
    /// Window radius r in frames (the window is 2r + 1 frames).
    pub radius: usize,
}

impl Default for SmoothSettings {
    fn default() -> Self {
        SmoothSettings { radius: 2 }
    }
}

/// Median of a non-empty slice (mean of the middle two for an even count).
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Smooths every track; `totals` holds each frame's ∫ L dΩ (the frame's `total_rgb`).
/// Returns new frames with the same tracks, lights and regions.
pub fn smooth(
    frames: &[TrackedFrame],
    totals: &[[f64; 3]],
    settings: &SmoothSettings,
) -> Vec<TrackedFrame> {
    // Each track's (frame index, light index) in frame order.
    let mut tracks: BTreeMap<u64, Vec<(usize, usize)>> = BTreeMap::new();
    for (f, fr) in frames.iter().enumerate() {
        for (i, &t) in fr.tracks.iter().enumerate() {
            tracks.entry(t).or_default().push((f, i));
        }
    }
    let mut out: Vec<TrackedFrame> = frames.to_vec();
    let r = settings.radius;
    for members in tracks.values() {
        for (k, &(f, i)) in members.iter().enumerate() {
            // Symmetric window within the track: as many frames before as after.
            let reach = r.min(k).min(members.len() - 1 - k);
            let window = &members[k - reach..=k + reach];
            let light = |&(g, j): &(usize, usize)| &frames[g].lights[j];
            let mut logs: Vec<f64> = window
                .iter()
                .map(|m| light(m).energy().max(f64::MIN_POSITIVE).ln())
                .collect();
            let energy = median(&mut logs).exp();
            let mut dir = DVec3::ZERO;
            for m in window {
                let tri = (r + 1 - m.0.abs_diff(f)) as f64;
                dir += light(m).direction * light(m).energy() * tri;
            }
            let own = &frames[f].lights[i];
            let scale = if own.energy() > 0.0 {
                energy / own.energy()
            } else {
                1.0
            };
            out[f].lights[i] = Light {
                direction: dir.try_normalize().unwrap_or(own.direction),
                rgb: own.rgb.map(|c| c * scale),
                region: own.region,
            };
        }
    }
    for (fr, total) in out.iter_mut().zip(totals) {
        let sum = crate::cut::total_rgb(&fr.lights);
        for c in 0..3 {
            if sum[c] > 0.0 {
                let k = total[c] / sum[c];
                for l in &mut fr.lights {
                    l.rgb[c] *= k;
                }
            }
        }
    }
    out
}
