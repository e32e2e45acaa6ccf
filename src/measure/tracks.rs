//! How a shot's energy moves between tracks: each track's share of its frame's energy, the
//! hand-overs where one track's energy passes to a neighbour, and how far whole-shot tracks
//! turn. The per-frame diffuse measures hardly see a light that stays put while the energy
//! slides from it to the next one; these do.
//!
//! Definitions (also written into every report.json under "definitions"):
//! - A track's share in a frame is its light's energy (Y of rgb) over the frame's total.
//! - A hand-over is a frame pair in which a track present in both loses more than half of
//!   its share while another track, present in both and within the gate of it, gains at
//!   least half of what it lost.
//! - share step: the largest change of one track's share between two consecutive frames.
//! - A whole-shot track is present in every frame; its turn is the sum of its light's
//!   longitude changes (each wrapped to ±180°) over the shot, in degrees (positive towards
//!   larger longitude, i.e. from +Z towards +X).

use crate::temporal::TrackedFrame;
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// One hand-over between frames `from` and `to`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Handover {
    pub from: i64,
    pub to: i64,
    /// The track that lost energy, and its share before and after.
    pub losing_track: u64,
    pub share_before: f64,
    pub share_after: f64,
    /// The track within the gate that gained the most, and its share gained.
    pub gaining_track: u64,
    pub share_gained: f64,
    /// The angle between the two tracks' lights in frame `to`, in degrees.
    pub apart_deg: f64,
}

/// Each light's share of its frame's energy (0 for a frame without energy).
#[must_use]
pub fn shares(frame: &TrackedFrame) -> Vec<f64> {
    let energies: Vec<f64> = frame.lights.iter().map(|l| l.energy().max(0.0)).collect();
    let total: f64 = energies.iter().sum();
    energies
        .iter()
        .map(|e| if total > 0.0 { e / total } else { 0.0 })
        .collect()
}

/// A frame's tracks: id → (share, direction).
fn by_track(frame: &TrackedFrame) -> HashMap<u64, (f64, DVec3)> {
    frame
        .tracks
        .iter()
        .zip(shares(frame))
        .zip(&frame.lights)
        .map(|((&t, s), l)| (t, (s, l.direction)))
        .collect()
}

/// The tracks present in both frames, sorted by id: (id, share in a, share in b, direction
/// in b).
fn common_tracks(a: &TrackedFrame, b: &TrackedFrame) -> Vec<(u64, f64, f64, DVec3)> {
    let (ta, tb) = (by_track(a), by_track(b));
    let mut both: Vec<(u64, f64, f64, DVec3)> = ta
        .iter()
        .filter_map(|(&t, &(sa, _))| tb.get(&t).map(|&(sb, d)| (t, sa, sb, d)))
        .collect();
    both.sort_by_key(|c| c.0);
    both
}

/// The hand-overs of a tracked shot (see the module's definitions), in frame order, with
/// `gate` (radians) the distance within which a gaining track counts.
#[must_use]
pub fn handovers(frames: &[TrackedFrame], gate: f64) -> Vec<Handover> {
    let cos_gate = gate.min(std::f64::consts::PI).cos();
    let mut out = Vec::new();
    for pair in frames.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        let both = common_tracks(a, b);
        for &(t, sa, sb, d) in &both {
            let lost = sa - sb;
            if !(sa > 0.0 && sb < 0.5 * sa) {
                continue;
            }
            let gainer = both
                .iter()
                .filter(|&&(u, ua, ub, du)| {
                    u != t && ub - ua >= 0.5 * lost && d.dot(du) >= cos_gate
                })
                .fold(
                    None,
                    |best: Option<(u64, f64, DVec3)>, &(u, ua, ub, du)| match best {
                        Some(g) if g.1 >= ub - ua => Some(g),
                        _ => Some((u, ub - ua, du)),
                    },
                );
            if let Some((u, gained, du)) = gainer {
                out.push(Handover {
                    from: a.frame,
                    to: b.frame,
                    losing_track: t,
                    share_before: sa,
                    share_after: sb,
                    gaining_track: u,
                    share_gained: gained,
                    apart_deg: crate::sphere::angle_between(d, du).to_degrees(),
                });
            }
        }
    }
    out
}

/// The largest change of one track's share between two consecutive frames, with the pair
/// (`from` frame) where it happened; None without a track present in two frames.
#[must_use]
pub fn share_step(frames: &[TrackedFrame]) -> Option<(f64, i64)> {
    frames
        .windows(2)
        .flat_map(|p| {
            common_tracks(&p[0], &p[1])
                .into_iter()
                .map(move |(_, sa, sb, _)| ((sb - sa).abs(), p[0].frame))
        })
        // The largest step (the earliest pair on ties).
        .max_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)))
}

/// How far a shot's whole-shot tracks turn.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackTurns {
    /// How many tracks are present in every frame.
    pub tracks: usize,
    /// The energy-weighted median of their turns, in degrees.
    pub median_deg: f64,
    /// The turn of the one with the most energy over the shot, in degrees.
    pub brightest_deg: f64,
}

/// The turns of the whole-shot tracks (see the module's definitions); None when no track
/// is present in every frame of at least two.
#[must_use]
pub fn track_turns(frames: &[TrackedFrame]) -> Option<TrackTurns> {
    if frames.len() < 2 {
        return None;
    }
    // Per track: (frames present, Σ energy, Σ Δlongitude, last longitude).
    let mut tracks: HashMap<u64, (usize, f64, f64, f64)> = HashMap::new();
    for f in frames {
        for (l, &t) in f.lights.iter().zip(&f.tracks) {
            let lon = l.direction.x.atan2(l.direction.z).to_degrees();
            let e = tracks.entry(t).or_insert((0, 0.0, 0.0, lon));
            let step = (lon - e.3 + 180.0).rem_euclid(360.0) - 180.0;
            *e = (e.0 + 1, e.1 + l.energy().max(0.0), e.2 + step, lon);
        }
    }
    let mut whole: Vec<(u64, f64, f64)> = tracks
        .into_iter()
        .filter(|(_, v)| v.0 == frames.len())
        .map(|(t, v)| (t, v.1, v.2))
        .collect();
    whole.sort_by_key(|w| w.0);
    // The most energy (the lower id on ties).
    let brightest = whole
        .iter()
        .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))?
        .2;
    let mut by_turn: Vec<(f64, f64)> = whole.iter().map(|w| (w.2, w.1)).collect();
    by_turn.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = by_turn.iter().map(|w| w.1).sum();
    let mut acc = 0.0;
    let mut median = by_turn.last().map_or(0.0, |w| w.0);
    for (turn, e) in &by_turn {
        acc += e;
        if acc >= 0.5 * total {
            median = *turn;
            break;
        }
    }
    Some(TrackTurns {
        tracks: whole.len(),
        median_deg: median,
        brightest_deg: brightest,
    })
}

/// The definitions of these measures, for report.json.
#[must_use]
pub fn definitions() -> Vec<(&'static str, &'static str)> {
    vec![
        (
            "handovers",
            "frame pairs in which a track present in both loses more than half of its share of the frame's energy while another track, present in both and within the tracking gate of it, gains at least half of what it lost",
        ),
        (
            "share_step",
            "the largest change of one track's share of its frame's energy between two consecutive frames",
        ),
        (
            "track_turn_deg",
            "for tracks present in every frame: the sum of the light's longitude changes over the shot (degrees, positive from +Z towards +X); median is energy-weighted, brightest is the track with the most energy",
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::Light;
    use crate::sphere::direction_from_uv;

    fn light(u: f64, v: f64, e: f32) -> Light {
        Light {
            direction: direction_from_uv(u, v),
            rgb: [e as f64; 3],
            region: crate::light::Region::new(0, 0, 1, 1),
            spread: 0.0,
        }
    }

    fn frame(f: i64, lights: Vec<Light>, tracks: Vec<u64>) -> TrackedFrame {
        TrackedFrame {
            frame: f,
            lights,
            tracks,
        }
    }

    /// Energy passing from one light to its neighbour is a hand-over; the same change
    /// between lights farther apart than the gate, or a loss of less than half, is not.
    #[test]
    fn a_share_passing_to_a_neighbour_is_a_handover() {
        let a = frame(
            1,
            vec![
                light(0.5, 0.5, 6.0),
                light(0.51, 0.5, 1.0),
                light(0.2, 0.5, 3.0),
            ],
            vec![10, 11, 12],
        );
        let b = frame(
            2,
            vec![
                light(0.5, 0.5, 1.0),
                light(0.51, 0.5, 6.0),
                light(0.2, 0.5, 3.0),
            ],
            vec![10, 11, 12],
        );
        let h = handovers(&[a.clone(), b.clone()], 10f64.to_radians());
        assert_eq!(h.len(), 1, "{h:?}");
        assert_eq!((h[0].losing_track, h[0].gaining_track), (10, 11));
        assert!((h[0].share_before - 0.6).abs() < 1e-12 && (h[0].share_gained - 0.5).abs() < 1e-12);
        assert!((share_step(&[a.clone(), b.clone()]).unwrap().0 - 0.5).abs() < 1e-12);
        // The gainer is 3.6° away: a gate of 1° does not hold it.
        assert!(handovers(&[a.clone(), b], 1f64.to_radians()).is_empty());
        // A loss of less than half is no hand-over.
        let c = frame(
            2,
            vec![
                light(0.5, 0.5, 4.0),
                light(0.51, 0.5, 3.0),
                light(0.2, 0.5, 3.0),
            ],
            vec![10, 11, 12],
        );
        assert!(handovers(&[a, c], 10f64.to_radians()).is_empty());
    }

    /// Tracks that turn by 1° a frame turn by 1° × pairs; the median and the brightest are
    /// told apart; a track missing from a frame is not a whole-shot track.
    #[test]
    fn whole_shot_tracks_turn_with_their_lights() {
        let frames: Vec<TrackedFrame> = (0..5)
            .map(|f| {
                let du = -(f as f64) / 360.0; // u falls: longitude rises by 1° a frame
                let mut lights = vec![
                    light(0.5 + du, 0.4, 1.0),
                    light(0.3 + du, 0.6, 2.0),
                    light(0.7 + 2.0 * du, 0.5, 5.0),
                ];
                let mut tracks = vec![1, 2, 3];
                if f == 2 {
                    lights.push(light(0.1, 0.5, 100.0));
                    tracks.push(4);
                }
                frame(f, lights, tracks)
            })
            .collect();
        let t = track_turns(&frames).unwrap();
        assert_eq!(t.tracks, 3);
        assert!((t.brightest_deg - 8.0).abs() < 1e-9, "{t:?}");
        assert!((t.median_deg - 8.0).abs() < 1e-9, "{t:?}");
    }

    /// A track crossing the seam (longitude ±180°) turns by its small steps, not by 360°.
    #[test]
    fn a_turn_across_the_seam_is_unwrapped() {
        let frames: Vec<TrackedFrame> = (0..4)
            .map(|f| {
                frame(
                    f,
                    vec![light((0.002 - 0.001 * f as f64).rem_euclid(1.0), 0.5, 1.0)],
                    vec![7],
                )
            })
            .collect();
        let t = track_turns(&frames).unwrap();
        assert!((t.median_deg - 3.0 * 0.36).abs() < 1e-9, "{t:?}");
    }
}
