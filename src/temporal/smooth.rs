//! Smoothing along tracks: less flicker, no lag on real change, and every frame keeps its
//! own total energy. With the source frames ([`reintegrate`]) the smoothed directions get
//! each frame's own energy; without them ([`smooth`]) the lights' energies are smoothed too.
//!
//! For a light of track t at frame f, over the frames g of the same track with
//! |g − f| ≤ r:
//! - direction: the local linear fit d(g) ≈ a + b·(g − f), weighted by energy ×
//!   (r + 1 − |g − f|), taken at g = f and normalised. For a light moving at constant speed
//!   that is its position now, with no lag, also at a track's ends, where the window is
//!   one-sided. (A plain weighted mean has no lag only in a symmetric window, which leaves a
//!   track's first and last frames unsmoothed.)
//! - energy (without the frames): the median of ln E over the window cut symmetrically at
//!   the track's ends, so that it never leans to one side. A median passes a real step
//!   through unchanged, at the frame it happens (a light that switches on is at full
//!   strength at once), and removes the one-frame wobbles of split boundaries.
//!
//! Each light keeps its own colour, scaled to the smoothed energy; then each frame's
//! lights are scaled per channel so that their Σ rgb is again that frame's ∫ L dΩ.
//!
//! With the frames, the directions are smoothed as seeds along tracks of their own: the
//! lights matched afresh within `SEED_GATE` times the tracking gate, so that a light a
//! per-frame cut moved farther than the tracking gate glides over the window instead of
//! jumping; its cell's centroid, not the seed, is where the light then sits.

use super::track::{track_ids, track_ids_widened, MatchSettings, TooCrowded};
use super::TrackedFrame;
use crate::light::Light;
use crate::probe::Probe;
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How tracks are smoothed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SmoothSettings {
    /// Window radius r in frames (the window is 2r + 1 frames).
    pub radius: usize,
}

/// The default window radius with the frames: 10 (measured in docs/stability.md: on the
/// per-frame cuts of the study, with the seeds' wider matching, it lowers excess flicker
/// at least 2× on the turn, the shadow and the noise, where 4 and 8 did not, and never
/// raised the error).
pub const DEFAULT_RADIUS: usize = 10;

/// The default window radius without the frames ([`smooth`]): 4. Its median of ln E
/// lags real change over a long window: at radius 10 a shadow passing over sunrise's sun
/// gave 17× the per-frame cut's error, at 4 it gives 1.4× (docs/stability.md).
pub const BLEND_RADIUS: usize = 4;

/// How much wider than the tracking gate the matching is along which `smooth --frames`
/// smooths its seeds ([`seed_directions`]): where a per-frame cut's tree changes, a light
/// jumps farther than the tracking gate and its track ends; matched within twice the gate,
/// the jump is spread over the window instead of taken at once (measured in
/// docs/stability.md).
pub(crate) const SEED_GATE: f64 = 2.0;

impl Default for SmoothSettings {
    fn default() -> Self {
        SmoothSettings {
            radius: DEFAULT_RADIUS,
        }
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

/// Each track's (frame index, light index) in frame order.
fn tracks_of(frames: &[TrackedFrame]) -> BTreeMap<u64, Vec<(usize, usize)>> {
    let mut tracks: BTreeMap<u64, Vec<(usize, usize)>> = BTreeMap::new();
    for (f, fr) in frames.iter().enumerate() {
        for (i, &t) in fr.tracks.iter().enumerate() {
            tracks.entry(t).or_default().push((f, i));
        }
    }
    tracks
}

/// The members of a track within r frames of its k-th member (frame f), each with its
/// frame offset t = g − f and triangle weight r + 1 − |t| ≥ 1: on both sides as far as the
/// track reaches (one-sided at its ends), or, `symmetric`, as many frames before as after
/// (a window that never leans to one side). A track that skips frames has fewer.
fn window<'m>(
    members: &'m [(usize, usize)],
    frames: &'m [TrackedFrame],
    k: usize,
    r: usize,
    symmetric: bool,
) -> impl Iterator<Item = (&'m (usize, usize), f64, f64)> + 'm {
    let number = move |g: usize| frames[g].frame;
    let f = number(members[k].0);
    let near = move |m: &&(usize, usize)| number(m.0).abs_diff(f) <= r as u64;
    let mut before = members[..k].iter().rev().take(r).take_while(near).count();
    let mut after = members[k + 1..].iter().take(r).take_while(near).count();
    if symmetric {
        before = before.min(after);
        after = before;
    }
    members[k - before..=k + after].iter().map(move |m| {
        let t = (number(m.0) - f) as f64;
        (m, t, r as f64 + 1.0 - t.abs())
    })
}

/// The smoothed direction of every light: along its track, the value at the light's own
/// frame of the straight line d(t) = a + b·t fitted to the directions of the frames within
/// r of it by least squares weighted by energy × (r + 1 − |t|), normalised (a local linear
/// fit). For a light moving at constant speed that is its position now: no lag, also at a
/// track's ends, where the window is one-sided. Where the window holds one frame, the
/// light's own direction.
#[must_use]
pub fn smooth_directions(frames: &[TrackedFrame], settings: &SmoothSettings) -> Vec<Vec<DVec3>> {
    let mut out: Vec<Vec<DVec3>> = frames
        .iter()
        .map(|f| f.lights.iter().map(|l| l.direction).collect())
        .collect();
    for members in tracks_of(frames).values() {
        for (k, &(f, i)) in members.iter().enumerate() {
            // Weighted sums S = Σw, S_t = Σw·t, S_tt = Σw·t², S_d = Σw·d, S_td = Σw·t·d.
            let (mut s, mut s_t, mut s_tt) = (0.0, 0.0, 0.0);
            let (mut s_d, mut s_td) = (DVec3::ZERO, DVec3::ZERO);
            for (&(g, j), t, tri) in window(members, frames, k, settings.radius, false) {
                let l = &frames[g].lights[j];
                let w = l.energy() * tri;
                s += w;
                s_t += w * t;
                s_tt += w * t * t;
                s_d += l.direction * w;
                s_td += l.direction * (w * t);
            }
            // a = (S_tt·S_d − S_t·S_td) / (S·S_tt − S_t²); with one frame (or no energy)
            // the determinant is 0 and the weighted mean is the fit.
            let det = s * s_tt - s_t * s_t;
            let fit = if det > 1e-12 * s * s_tt {
                (s_d * s_tt - s_td * s_t) / det
            } else {
                s_d
            };
            if let Some(d) = fit.try_normalize() {
                out[f][i] = d;
            }
        }
    }
    out
}

/// Smooths every track without the source frames; `totals` holds each frame's ∫ L dΩ
/// (the frame's `total_rgb`). Directions as [`smooth_directions`]; energy: the median of
/// ln E over the same window, each light keeping its own colour; then each frame's lights
/// are scaled per channel so that their Σ rgb is again that frame's ∫ L dΩ. This can only
/// move energy between the lights a frame already has: it lowers jitter and energy
/// flicker but promises nothing against the true lighting, which it never sees (measured:
/// it raises the excess flicker of per-frame cuts). Its radius should be short,
/// [`BLEND_RADIUS`] (the median lags real change over a long window), not the default
/// that suits the frames. With the frames, use [`reintegrate`].
#[must_use]
pub fn smooth(
    frames: &[TrackedFrame],
    totals: &[[f64; 3]],
    settings: &SmoothSettings,
) -> Vec<TrackedFrame> {
    let directions = smooth_directions(frames, settings);
    let mut out: Vec<TrackedFrame> = frames.to_vec();
    for members in tracks_of(frames).values() {
        for (k, &(f, i)) in members.iter().enumerate() {
            let mut logs: Vec<f64> = window(members, frames, k, settings.radius, true)
                .map(|(&(g, j), _, _)| frames[g].lights[j].energy().max(f64::MIN_POSITIVE).ln())
                .collect();
            let energy = median(&mut logs).exp();
            let own = &frames[f].lights[i];
            let scale = if own.energy() > 0.0 {
                energy / own.energy()
            } else {
                1.0
            };
            out[f].lights[i] = Light {
                direction: directions[f][i],
                rgb: own.rgb.map(|c| c * scale),
                region: own.region,
                spread: own.spread,
            };
        }
    }
    for (fr, total) in out.iter_mut().zip(totals) {
        let sum = crate::light::total_rgb(&fr.lights);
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

/// The seeds `smooth --frames` gives each frame: the lights matched afresh, with a gate
/// `SEED_GATE` times the one `matching` gives (the file's tracking), and each light's
/// direction smoothed along those tracks ([`smooth_directions`]).
///
/// # Errors
///
/// The first pair of frames with too many pairs within the wider gate.
pub fn seed_directions(
    frames: &[TrackedFrame],
    settings: &SmoothSettings,
    matching: &MatchSettings,
) -> Result<Vec<Vec<DVec3>>, TooCrowded> {
    let lights: Vec<&[Light]> = frames.iter().map(|f| f.lights.as_slice()).collect();
    let (ids, _) = track_ids_widened(&lights, matching, SEED_GATE)?;
    let seeds: Vec<TrackedFrame> = frames
        .iter()
        .zip(ids)
        .map(|(f, tracks)| TrackedFrame {
            tracks,
            ..f.clone()
        })
        .collect();
    Ok(smooth_directions(&seeds, settings))
}

/// Smooths tracked frames whose probes are in memory (`probes[k]` is frame k, sanitised):
/// [`seed_directions`], then [`reintegrate`] each frame, then tracks the smoothed lights
/// under `matching`. What `smooth --frames` does.
///
/// # Errors
///
/// The first pair of frames too crowded to match (within the seeds' wider gate or the
/// tracking gate).
pub fn smooth_with_probes(
    frames: &[TrackedFrame],
    probes: &[Probe],
    settings: &SmoothSettings,
    matching: &MatchSettings,
) -> Result<Vec<TrackedFrame>, TooCrowded> {
    let directions = seed_directions(frames, settings, matching)?;
    let lights = frames
        .iter()
        .zip(probes)
        .zip(&directions)
        .map(|((f, p), d)| reintegrate(p, &f.lights, d))
        .collect();
    tracked_afresh(frames, lights, matching)
}

/// The smoothed `lights` of each of `frames`, tracked under `matching`: they glide where
/// the input's jumped, so their tracks are not the input's.
///
/// # Errors
///
/// The first pair of frames too crowded to match.
pub fn tracked_afresh(
    frames: &[TrackedFrame],
    lights: Vec<Vec<Light>>,
    matching: &MatchSettings,
) -> Result<Vec<TrackedFrame>, TooCrowded> {
    let refs: Vec<&[Light]> = lights.iter().map(Vec::as_slice).collect();
    let (ids, _) = track_ids(&refs, matching)?;
    Ok(frames
        .iter()
        .zip(lights)
        .zip(ids)
        .map(|((f, lights), tracks)| TrackedFrame {
            frame: f.frame,
            lights,
            tracks,
        })
        .collect())
}

/// One frame's lights from smoothed directions d_i, with the frame's own energy: each
/// pixel goes to its nearest d_i (largest n·d, the first on ties), and light i gets that
/// cell's rgb_i = Σ L·dΩ and sits at the cell's energy centroid (one Lloyd step from the
/// smoothed directions, [`crate::voronoi::voronoi_cells`]; the smoothed direction where
/// the cell has no energy). So the lights sum to the frame's ∫ L dΩ exactly, their
/// energies and positions come from the frame, and they move as smoothly as the cells'
/// seeds do. Each light keeps the region of the cut it came from (its cell is not a
/// rectangle).
#[must_use]
pub fn reintegrate(probe: &Probe, lights: &[Light], directions: &[DVec3]) -> Vec<Light> {
    lights
        .iter()
        .zip(directions)
        .zip(crate::voronoi::voronoi_cells(probe, directions))
        .map(|((l, &direction), cell)| {
            let direction = cell.centroid.unwrap_or(direction);
            Light {
                direction,
                rgb: cell.rgb,
                region: l.region,
                spread: crate::light::lobe(
                    cell.resultant,
                    cell.energy,
                    direction,
                    probe.width(),
                    probe.height(),
                ),
            }
        })
        .collect()
}
