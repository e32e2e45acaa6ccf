//! Tracks: the lights of consecutive frames matched one to one, so that the same id in two
//! frames is the same light.
//!
//! Matching cost between a light a of one frame and b of the next:
//!   cost(a, b) = x + x² + λ · |ln(E_b / E_a)|,  x = θ(a, b) / gate
//! with θ the angle between their directions, E their energies (Y of rgb), λ the energy
//! weight (default 0.25: doubling the energy costs as much as moving 15% of the gate).
//! The x² term makes the cost grow faster than the angle, so that a group of like lights
//! moving together is matched as that motion: with x alone, a row of n equal lights
//! stepping one place costs the same as its last light jumping n places to the front, and
//! the solver may pick either. For small moves x dominates, so nearby lights are still
//! told apart by position before energy (docs/stability.md gives the measurements behind
//! both terms).
//! Pairs farther apart than the gate cannot match: a light that moves farther ends its
//! track and a new one begins. The default gate is the mean spacing of N lights on the
//! sphere, √(4π/N) radians (N the larger count of the two frames): 25.4° at 64 lights.

use super::assign::{assign_sparse, SparseCost, MAX_PAIRS};
use crate::light::Light;
use crate::sphere::angle_between;
use serde::{Deserialize, Serialize};

/// How lights are matched between frames.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MatchSettings {
    /// Largest angle (degrees) a matched light may move; None = √(4π/N) radians.
    pub gate_degrees: Option<f64>,
    /// λ, the weight of |Δ ln E| against x + x², x = θ / gate.
    pub energy_weight: f64,
}

impl MatchSettings {
    /// Matching with a gate of `gate_degrees` (None: the mean spacing of the lights) and
    /// energy weight λ.
    ///
    /// # Errors
    ///
    /// A gate outside (0°, 180°], or a weight that is negative or not finite.
    pub fn new(gate_degrees: Option<f64>, energy_weight: f64) -> crate::Result<Self> {
        if let Some(g) = gate_degrees {
            if !(g > 0.0 && g <= 180.0) {
                return Err(crate::Error::Settings(format!(
                    "a gate of {g}°: give an angle in (0, 180] degrees"
                )));
            }
        }
        if !(energy_weight >= 0.0 && energy_weight.is_finite()) {
            return Err(crate::Error::Settings(format!(
                "an energy weight of {energy_weight}: give a finite weight ≥ 0"
            )));
        }
        Ok(MatchSettings {
            gate_degrees,
            energy_weight,
        })
    }
}

impl Default for MatchSettings {
    fn default() -> Self {
        MatchSettings {
            gate_degrees: None,
            energy_weight: 0.25,
        }
    }
}

impl MatchSettings {
    /// The gate in radians for frames of `n` lights.
    #[must_use]
    pub fn gate(&self, n: usize) -> f64 {
        match self.gate_degrees {
            Some(d) => d.to_radians(),
            None => mean_spacing(n),
        }
    }

    /// These settings with a gate `scale` times as wide for frames of `n` lights (at most
    /// 180°).
    #[must_use]
    pub fn widened(&self, scale: f64, n: usize) -> MatchSettings {
        MatchSettings {
            gate_degrees: Some((self.gate(n) * scale).to_degrees().min(180.0)),
            ..*self
        }
    }
}

/// Mean spacing of `n` lights spread evenly over the sphere: √(4π/n) radians.
#[must_use]
pub fn mean_spacing(n: usize) -> f64 {
    (4.0 * std::f64::consts::PI / n.max(1) as f64).sqrt()
}

/// Matching cost of a → b, or +∞ when they cannot match (beyond the gate, or a light
/// without energy).
#[must_use]
pub fn match_cost(a: &Light, b: &Light, gate: f64, energy_weight: f64) -> f64 {
    if !a.direction.is_finite() || !b.direction.is_finite() {
        return f64::INFINITY;
    }
    // Cheap rejection of the many pairs far beyond the gate (directions are unit vectors;
    // the margin keeps pairs near the gate for the exact test below).
    if gate < std::f64::consts::PI
        && a.direction.dot(b.direction) < (gate * 1.01 + 1e-6).min(std::f64::consts::PI).cos()
    {
        return f64::INFINITY;
    }
    let theta = angle_between(a.direction, b.direction);
    let (ea, eb) = (a.energy(), b.energy());
    let usable = |e: f64| e > 0.0 && e.is_finite();
    if theta > gate || theta.is_nan() || !usable(ea) || !usable(eb) {
        return f64::INFINITY;
    }
    let x = theta / gate;
    x + x * x + energy_weight * (eb / ea).ln().abs()
}

/// Indices of `lights` in a canonical order (by region, which is unique within a frame;
/// then by direction and colour), so that the order lights are stored in cannot change a
/// match or an id.
fn canonical_order(lights: &[Light]) -> Vec<usize> {
    let key = |l: &Light| {
        let r = l.region;
        (
            [r.y0, r.x0, r.y1, r.x1],
            [
                l.direction.x,
                l.direction.y,
                l.direction.z,
                l.rgb[0],
                l.rgb[1],
                l.rgb[2],
            ]
            .map(f64::to_bits),
        )
    };
    let mut idx: Vec<usize> = (0..lights.len()).collect();
    idx.sort_by_key(|&i| key(&lights[i]));
    idx
}

/// Lights of `b` bucketed by a grid of cubes whose side is the gate's chord: a light of
/// `b` within the gate of a direction lies in one of the 27 cubes around it.
struct Neighbours {
    chord: f64,
    grid: std::collections::HashMap<[i64; 3], Vec<usize>>,
}

impl Neighbours {
    fn new(b: &[Light], gate: f64) -> Self {
        let chord = 2.0 * (gate.min(std::f64::consts::PI) / 2.0).sin() * 1.01 + 1e-9;
        let mut n = Neighbours {
            chord,
            grid: Default::default(),
        };
        for (j, l) in b.iter().enumerate() {
            if l.direction.is_finite() {
                n.grid.entry(n.cell(l.direction)).or_default().push(j);
            }
        }
        n
    }

    fn cell(&self, d: glam::DVec3) -> [i64; 3] {
        (d / self.chord).floor().as_i64vec3().to_array()
    }

    /// Indices of the lights that may lie within the gate of `d`, in increasing order.
    fn near(&self, d: glam::DVec3) -> Vec<usize> {
        if !d.is_finite() {
            return Vec::new();
        }
        let [x, y, z] = self.cell(d);
        let mut out = Vec::new();
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(js) = self.grid.get(&[x + dx, y + dy, z + dz]) {
                        out.extend_from_slice(js);
                    }
                }
            }
        }
        out.sort_unstable();
        out
    }
}

/// For each light of `a`, the light of `b` it continues as (optimal assignment on
/// [`match_cost`]), or None. Only the pairs within the gate are built and solved (see
/// `assign_sparse`), so memory grows with the lights, not with their square. Err when
/// more than `MAX_PAIRS` pairs lie within the gate (a gate far wider than the lights'
/// spacing), with their count.
///
/// # Errors
///
/// Err(count) when more than `MAX_PAIRS` pairs lie within the gate.
pub fn match_frames(
    a: &[Light],
    b: &[Light],
    settings: &MatchSettings,
) -> Result<Vec<Option<usize>>, usize> {
    let gate = settings.gate(a.len().max(b.len()));
    let (oa, ob) = (canonical_order(a), canonical_order(b));
    let cb: Vec<Light> = ob.iter().map(|&j| b[j]).collect();
    let neighbours = Neighbours::new(&cb, gate);
    let mut cost = SparseCost::new(cb.len());
    for &i in &oa {
        let near = neighbours.near(a[i].direction);
        cost.push_row(
            near.into_iter()
                .map(|j| (j, match_cost(&a[i], &cb[j], gate, settings.energy_weight))),
        )?;
    }
    let m = assign_sparse(&cost);
    let mut out = vec![None; a.len()];
    for (ci, cj) in m.iter().enumerate() {
        if let Some(cj) = cj {
            out[oa[ci]] = Some(ob[*cj]);
        }
    }
    Ok(out)
}

/// Frames that could not be matched: the pair (`pair`, `pair` + 1) has `pairs` pairs of
/// lights within the gate, too many to solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TooCrowded {
    pub pair: usize,
    pub pairs: usize,
}

impl TooCrowded {
    /// The error, with the frames' numbers.
    #[must_use]
    pub fn error(&self, first: i64, second: i64) -> crate::Error {
        crate::Error::Crowded {
            first,
            second,
            pairs: self.pairs as u64,
            limit: MAX_PAIRS as u64,
        }
    }
}

/// A track id for every light of every frame. Ids are given in frame order, and within a
/// frame to the lights that begin a track in canonical order, so they are deterministic.
/// Also returns each pair's matches (for light i of frame f, its index in frame f + 1).
///
/// # Errors
///
/// The first pair of frames with too many pairs within the gate ([`TooCrowded`]).
pub fn track_ids(frames: &[&[Light]], settings: &MatchSettings) -> Result<TrackIds, TooCrowded> {
    track_ids_with(frames, |_| *settings)
}

/// As [`track_ids`], with each pair matched under a gate `scale` times the one `settings`
/// give it: the wider tracks along which `smooth --frames` smooths its seeds.
///
/// # Errors
///
/// As [`track_ids`].
pub fn track_ids_widened(
    frames: &[&[Light]],
    settings: &MatchSettings,
    scale: f64,
) -> Result<TrackIds, TooCrowded> {
    track_ids_with(frames, |n| settings.widened(scale, n))
}

/// [`track_ids`] with the settings of each pair from `settings(n)`, n the larger light
/// count of the pair's two frames.
fn track_ids_with(
    frames: &[&[Light]],
    settings: impl Fn(usize) -> MatchSettings,
) -> Result<TrackIds, TooCrowded> {
    let mut next = 0u64;
    let mut ids: Vec<Vec<u64>> = Vec::with_capacity(frames.len());
    let mut matches = Vec::with_capacity(frames.len().saturating_sub(1));
    for (f, lights) in frames.iter().enumerate() {
        let mut here: Vec<Option<u64>> = vec![None; lights.len()];
        if f > 0 {
            let pair = settings(frames[f - 1].len().max(lights.len()));
            let m = match_frames(frames[f - 1], lights, &pair)
                .map_err(|pairs| TooCrowded { pair: f - 1, pairs })?;
            for (i, j) in m.iter().enumerate() {
                if let Some(j) = j {
                    here[*j] = Some(ids[f - 1][i]);
                }
            }
            matches.push(m);
        }
        for i in canonical_order(lights) {
            if here[i].is_none() {
                here[i] = Some(next);
                next += 1;
            }
        }
        ids.push(here.into_iter().map(|id| id.unwrap_or_default()).collect());
    }
    Ok((ids, matches))
}

/// Every frame's track ids, and each pair's matches (for light i of frame f, its index in
/// frame f + 1).
pub type TrackIds = (Vec<Vec<u64>>, Vec<Vec<Option<usize>>>);
