//! How much tracked lights jump and flicker from frame to frame, and, given the source
//! frames, how much of that the lighting did not cause.
//!
//! Definitions (also written into every report.json under "definitions"):
//! - A move is a light present in two consecutive frames with the same track id; its
//!   weight is w = (E_a + E_b)/2, E the light's energy (Y of its rgb).
//! - jitter: Σ w·θ / Σ w over moves, θ the angle moved (degrees); p95: the w-weighted 95th
//!   percentile of θ; max: the largest θ.
//! - energy flicker: Σ w·|ln(E_b/E_a)| / Σ w over moves.
//! - churn: tracks ended + tracks begun between two frames.
//! - diffuse flicker: mean over the 1024 Fibonacci normals n of |E_b(n) − E_a(n)|, divided
//!   by the mean over n of (E_a(n) + E_b(n))/2, with E(n) the diffuse irradiance of the
//!   lights (luminance). glossy flicker: the same for a normalised Phong lobe of exponent 32
//!   on 64 Fibonacci axes.
//!
//! The diffuse measures take 1024 normals because their own noise must be far below what
//! they judge: on 64 normals the error of one light set turned with its probe (the same
//! lights, the normals meeting them elsewhere) ranged ±10% over eight turns, on 1024
//! ±0.5% (docs/stability.md). An exact diffuse value costs O(1) per row and normal; an
//! exact glossy one a pass over the row's pixels, so the glossy lobe keeps 64 axes.
//!
//! With the source frames, T(n) is the exact value (every pixel integrated), ΔL and ΔT the
//! frame-to-frame changes of the lights' and the exact values:
//! - TV ratio: Σ|ΔL| / Σ|ΔT| over frame pairs and normals (1 is ideal; above 1 the lights
//!   vary more than the lighting, below 1 they hide real change); null when Σ|ΔT| = 0.
//! - excess flicker: √(mean (ΔL − ΔT)²) over pairs and normals, divided by the mean of T
//!   over frames and normals: the flicker the sampling added.
//! - error flicker: √(mean (Δe)²) over pairs and normals of the error field
//!   e(n) = (L(n) − T(n)) / mean_n T, each frame's error relative to its own mean: how much
//!   the sampling's error changes. Under a constant exposure it is the excess flicker;
//!   under a gain g(t) that the cut follows (lights × g), ΔL − ΔT = Δg·(L₀ − T₀) is the
//!   gain step times the error, which the excess flicker counts and the error flicker does
//!   not (e is the same in every frame).
//! - error: per frame √(mean_n (L − T)²) / mean_n T; the summary is the mean over frames.

use crate::measure::irradiance::{lights_lobe, luminance3, Lobe, GLOSSY_EXPONENT};
use crate::sphere::{angle_between, fibonacci_sphere};
pub use crate::temporal::TrackedFrame;
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// Number of fixed Fibonacci normals the diffuse measures use.
pub const MEASURE_NORMALS: usize = 1024;

/// Number of fixed Fibonacci axes of the glossy lobe's measures.
pub const GLOSSY_AXES: usize = 64;

/// The normals of the diffuse measures.
#[must_use]
pub fn measure_normals() -> Vec<DVec3> {
    fibonacci_sphere(MEASURE_NORMALS)
}

/// The axes of the glossy measures.
#[must_use]
pub fn glossy_axes() -> Vec<DVec3> {
    fibonacci_sphere(GLOSSY_AXES)
}

/// The exact diffuse and glossy values of a frame on [`measure_normals`].
#[derive(Debug, Clone)]
pub struct ExactFrame {
    pub diffuse: Vec<[f64; 3]>,
    pub glossy: Vec<[f64; 3]>,
}

impl ExactFrame {
    /// Integrates every pixel of a (sanitised) frame.
    #[must_use]
    pub fn of(probe: &crate::probe::Probe) -> Self {
        use crate::measure::irradiance::exact_lobe;
        ExactFrame {
            diffuse: exact_lobe(probe, &measure_normals(), Lobe::Diffuse),
            glossy: exact_lobe(probe, &glossy_axes(), Lobe::Phong(GLOSSY_EXPONENT)),
        }
    }
}

/// Measures between two consecutive frames.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairMeasures {
    pub from: i64,
    pub to: i64,
    pub matched: usize,
    pub ended: usize,
    pub begun: usize,
    pub jitter_deg: f64,
    pub jitter_p95_deg: f64,
    pub jitter_max_deg: f64,
    pub energy_flicker: f64,
    pub diffuse_flicker: f64,
    pub glossy_flicker: f64,
    /// With exact values: this pair's diffuse excess flicker, √(mean_n (ΔL − ΔT)²) over
    /// the run's mean T (so pairs compare with each other and with the summary).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diffuse_excess_flicker: Option<f64>,
    /// With exact values: this pair's diffuse error flicker, √(mean_n (Δe)²).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diffuse_error_flicker: Option<f64>,
}

/// Measures of one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameMeasures {
    pub frame: i64,
    pub lights: usize,
    /// Error against exact, with the source frames.
    pub diffuse_error: Option<f64>,
    pub glossy_error: Option<f64>,
}

/// The sequence's summary: what `check` compares.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub frames: usize,
    pub pairs: usize,
    pub jitter_deg: f64,
    pub jitter_p95_deg: f64,
    pub jitter_max_deg: f64,
    pub energy_flicker: f64,
    pub churn: f64,
    pub diffuse_flicker: f64,
    pub glossy_flicker: f64,
    pub diffuse_tv_ratio: Option<f64>,
    pub glossy_tv_ratio: Option<f64>,
    pub diffuse_excess_flicker: Option<f64>,
    pub glossy_excess_flicker: Option<f64>,
    /// The diffuse error flicker (see the module's definitions); absent in reports made
    /// before it was measured.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diffuse_error_flicker: Option<f64>,
    pub diffuse_error: Option<f64>,
    pub glossy_error: Option<f64>,
    /// Energy hand-overs between tracks ([`crate::measure::tracks::handovers`], within the
    /// default tracking gate of the frames' largest count); absent in reports made before
    /// it was measured.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub handovers: Option<usize>,
    /// The largest change of one track's share of its frame's energy between two frames.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub share_step: Option<f64>,
}

/// Everything measured over a sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct Measures {
    pub frames: Vec<FrameMeasures>,
    pub pairs: Vec<PairMeasures>,
    pub summary: Summary,
    /// Every energy hand-over between tracks, in frame order ([`Summary::handovers`]
    /// counts them).
    pub handovers: Vec<crate::measure::tracks::Handover>,
}

/// A move: (θ in degrees, |Δ ln E|, weight w).
type Move = (f64, f64, f64);

/// Σ w·key / Σ w over moves (0 for none).
fn weighted_mean(moves: &[Move], key: fn(&Move) -> f64) -> f64 {
    let wsum: f64 = moves.iter().map(|m| m.2).sum();
    if wsum > 0.0 {
        moves.iter().map(|m| key(m) * m.2).sum::<f64>() / wsum
    } else {
        0.0
    }
}

/// The w-weighted q-quantile of values (0 for none).
fn weighted_quantile(mut vw: Vec<(f64, f64)>, q: f64) -> f64 {
    vw.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = vw.iter().map(|p| p.1).sum();
    let mut acc = 0.0;
    for (v, w) in &vw {
        acc += w;
        if acc >= q * total {
            return *v;
        }
    }
    vw.last().map(|p| p.0).unwrap_or(0.0)
}

/// Relative frame-to-frame change of a lobe quantity: mean |b − a| / mean (a + b)/2.
fn relative_change(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    let (mut diff, mut mean) = (0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        let (x, y) = (luminance3(x), luminance3(y));
        diff += (y - x).abs();
        mean += 0.5 * (x + y);
    }
    if mean > 0.0 {
        diff / mean
    } else {
        0.0
    }
}

/// Accumulates Σ|ΔL|, Σ|ΔT|, Σ(ΔL − ΔT)², Σ(Δe)² and the count, for one lobe.
#[derive(Default)]
struct Against {
    tv_lights: f64,
    tv_true: f64,
    excess_sq: f64,
    error_sq: f64,
    count: usize,
}

/// The mean over normals of a lobe quantity's luminance.
fn mean_luminance(v: &[[f64; 3]]) -> f64 {
    v.iter().map(luminance3).sum::<f64>() / v.len().max(1) as f64
}

impl Against {
    fn add(&mut self, la: &[[f64; 3]], lb: &[[f64; 3]], ta: &[[f64; 3]], tb: &[[f64; 3]]) {
        let (ma, mb) = (mean_luminance(ta), mean_luminance(tb));
        for i in 0..la.len() {
            let (l0, l1) = (luminance3(&la[i]), luminance3(&lb[i]));
            let (t0, t1) = (luminance3(&ta[i]), luminance3(&tb[i]));
            let (dl, dt) = (l1 - l0, t1 - t0);
            self.tv_lights += dl.abs();
            self.tv_true += dt.abs();
            self.excess_sq += (dl - dt) * (dl - dt);
            if ma > 0.0 && mb > 0.0 {
                let de = (l1 - t1) / mb - (l0 - t0) / ma;
                self.error_sq += de * de;
            }
            self.count += 1;
        }
    }
    fn error_flicker(&self) -> Option<f64> {
        (self.count > 0).then(|| (self.error_sq / self.count as f64).sqrt())
    }
    fn tv_ratio(&self) -> Option<f64> {
        (self.tv_true > 0.0).then(|| self.tv_lights / self.tv_true)
    }
    fn excess(&self, mean_true: f64) -> Option<f64> {
        (self.count > 0 && mean_true > 0.0)
            .then(|| (self.excess_sq / self.count as f64).sqrt() / mean_true)
    }
}

/// RMS of (L − T) over normals relative to the mean of T.
fn frame_error(l: &[[f64; 3]], t: &[[f64; 3]]) -> f64 {
    let mean = mean_luminance(t);
    if mean <= 0.0 {
        return 0.0;
    }
    let sq: f64 = l
        .iter()
        .zip(t)
        .map(|(a, b)| (luminance3(a) - luminance3(b)).powi(2))
        .sum();
    (sq / t.len() as f64).sqrt() / mean
}

/// Measures a tracked sequence; `exact` (one per frame, same order) adds the comparisons
/// against the true lighting.
pub fn measure(frames: &[TrackedFrame], exact: Option<&[ExactFrame]>) -> Measures {
    let normals = measure_normals();
    let diffuse: Vec<Vec<[f64; 3]>> = frames
        .iter()
        .map(|f| lights_lobe(&f.lights, &normals, Lobe::Diffuse))
        .collect();
    let axes = glossy_axes();
    let glossy: Vec<Vec<[f64; 3]>> = frames
        .iter()
        .map(|f| lights_lobe(&f.lights, &axes, Lobe::Phong(GLOSSY_EXPONENT)))
        .collect();
    let exact = exact.filter(|e| e.len() == frames.len());

    let mut pairs = Vec::new();
    let mut moves: Vec<Move> = Vec::new();
    for f in 1..frames.len() {
        let (a, b) = (&frames[f - 1], &frames[f]);
        let in_b: HashMap<u64, usize> = b.tracks.iter().enumerate().map(|(i, &t)| (t, i)).collect();
        let mut pair_moves: Vec<Move> = Vec::new();
        for (i, t) in a.tracks.iter().enumerate() {
            if let Some(&j) = in_b.get(t) {
                let (la, lb) = (&a.lights[i], &b.lights[j]);
                let (ea, eb) = (la.energy(), lb.energy());
                let theta = angle_between(la.direction, lb.direction).to_degrees();
                let de = if ea > 0.0 && eb > 0.0 {
                    (eb / ea).ln().abs()
                } else {
                    0.0
                };
                pair_moves.push((theta, de, 0.5 * (ea + eb)));
            }
        }
        let matched = pair_moves.len();
        pairs.push(PairMeasures {
            from: a.frame,
            to: b.frame,
            matched,
            ended: a.lights.len().saturating_sub(matched),
            begun: b.lights.len().saturating_sub(matched),
            jitter_deg: weighted_mean(&pair_moves, |m| m.0),
            jitter_p95_deg: weighted_quantile(
                pair_moves.iter().map(|m| (m.0, m.2)).collect(),
                0.95,
            ),
            jitter_max_deg: pair_moves.iter().map(|m| m.0).fold(0.0, f64::max),
            energy_flicker: weighted_mean(&pair_moves, |m| m.1),
            diffuse_flicker: relative_change(&diffuse[f - 1], &diffuse[f]),
            glossy_flicker: relative_change(&glossy[f - 1], &glossy[f]),
            diffuse_excess_flicker: None,
            diffuse_error_flicker: None,
        });
        moves.extend(pair_moves);
    }

    let frame_measures: Vec<FrameMeasures> = frames
        .iter()
        .enumerate()
        .map(|(f, fr)| FrameMeasures {
            frame: fr.frame,
            lights: fr.lights.len(),
            diffuse_error: exact.map(|e| frame_error(&diffuse[f], &e[f].diffuse)),
            glossy_error: exact.map(|e| frame_error(&glossy[f], &e[f].glossy)),
        })
        .collect();

    let (mut d_against, mut g_against) = (Against::default(), Against::default());
    let (mut d_mean, mut g_mean) = (None, None);
    if let Some(e) = exact {
        for f in 1..frames.len() {
            d_against.add(
                &diffuse[f - 1],
                &diffuse[f],
                &e[f - 1].diffuse,
                &e[f].diffuse,
            );
            g_against.add(&glossy[f - 1], &glossy[f], &e[f - 1].glossy, &e[f].glossy);
        }
        let over_frames = |lobe: fn(&ExactFrame) -> &[[f64; 3]]| {
            e.iter().map(|x| mean_luminance(lobe(x))).sum::<f64>() / frames.len().max(1) as f64
        };
        d_mean = Some(over_frames(|x| &x.diffuse));
        g_mean = Some(over_frames(|x| &x.glossy));
        for (f, pair) in (1..frames.len()).zip(pairs.iter_mut()) {
            let mut one = Against::default();
            one.add(
                &diffuse[f - 1],
                &diffuse[f],
                &e[f - 1].diffuse,
                &e[f].diffuse,
            );
            pair.diffuse_excess_flicker = d_mean.and_then(|m| one.excess(m));
            pair.diffuse_error_flicker = one.error_flicker();
        }
    }
    let mean_of = |v: Vec<f64>| {
        if v.is_empty() {
            0.0
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    let errors = |k: fn(&FrameMeasures) -> Option<f64>| -> Option<f64> {
        let v: Vec<f64> = frame_measures.iter().filter_map(k).collect();
        (!v.is_empty()).then(|| mean_of(v))
    };
    let handovers = crate::measure::tracks::handovers(frames, handover_gate(frames));
    let summary = Summary {
        frames: frames.len(),
        pairs: pairs.len(),
        jitter_deg: weighted_mean(&moves, |m| m.0),
        jitter_p95_deg: weighted_quantile(moves.iter().map(|m| (m.0, m.2)).collect(), 0.95),
        jitter_max_deg: moves.iter().map(|m| m.0).fold(0.0, f64::max),
        energy_flicker: weighted_mean(&moves, |m| m.1),
        churn: mean_of(pairs.iter().map(|p| (p.ended + p.begun) as f64).collect()),
        diffuse_flicker: mean_of(pairs.iter().map(|p| p.diffuse_flicker).collect()),
        glossy_flicker: mean_of(pairs.iter().map(|p| p.glossy_flicker).collect()),
        diffuse_tv_ratio: exact.and(d_against.tv_ratio()),
        glossy_tv_ratio: exact.and(g_against.tv_ratio()),
        diffuse_excess_flicker: d_mean.and_then(|m| d_against.excess(m)),
        glossy_excess_flicker: g_mean.and_then(|m| g_against.excess(m)),
        diffuse_error_flicker: exact.and(d_against.error_flicker()),
        diffuse_error: errors(|f| f.diffuse_error),
        glossy_error: errors(|f| f.glossy_error),
        handovers: Some(handovers.len()),
        share_step: crate::measure::tracks::share_step(frames).map(|s| s.0),
    };
    Measures {
        frames: frame_measures,
        pairs,
        summary,
        handovers,
    }
}

/// The gate within which a track gaining energy counts as taking a hand-over: the default
/// tracking gate of the frames' largest light count.
fn handover_gate(frames: &[TrackedFrame]) -> f64 {
    let n = frames.iter().map(|f| f.lights.len()).max().unwrap_or(1);
    crate::temporal::track::MatchSettings::default().gate(n.max(1))
}

/// Each summary measure's definition, for report.json.
#[must_use]
pub fn definitions() -> Vec<(&'static str, &'static str)> {
    let mut all = vec![
        ("move", "a light present in two consecutive frames with the same track id; weight w = (E_a + E_b)/2, E = Y of the light's rgb"),
        ("jitter_deg", "sum(w * theta) / sum(w) over moves, theta = angle moved in degrees"),
        ("jitter_p95_deg", "w-weighted 95th percentile of theta over moves"),
        ("jitter_max_deg", "largest theta over moves"),
        ("energy_flicker", "sum(w * |ln(E_b / E_a)|) / sum(w) over moves"),
        ("churn", "tracks ended + tracks begun per frame pair, mean over pairs"),
        ("diffuse_flicker", "per pair: mean over 1024 Fibonacci normals of |E_b(n) - E_a(n)| / mean over n of (E_a(n) + E_b(n))/2, E = diffuse irradiance of the lights (luminance); mean over pairs"),
        ("glossy_flicker", "as diffuse_flicker for a normalised Phong lobe (exponent 32) on 64 Fibonacci axes"),
        ("diffuse_tv_ratio", "sum |dL| / sum |dT| over frame pairs and normals; L from the lights, T exact (every pixel); 1 is ideal; null if sum |dT| = 0 or without source frames"),
        ("glossy_tv_ratio", "as diffuse_tv_ratio for the glossy lobe"),
        ("diffuse_excess_flicker", "sqrt(mean (dL - dT)^2) over frame pairs and normals / mean T over frames and normals: the flicker the sampling added"),
        ("glossy_excess_flicker", "as diffuse_excess_flicker for the glossy lobe"),
        ("diffuse_error_flicker", "sqrt(mean (de)^2) over frame pairs and normals, e = (L - T) / mean_n T of each frame: how much the sampling's error changes; a global exposure change the lights follow adds nothing to it, where it adds the gain step times the error to diffuse_excess_flicker"),
        ("diffuse_error", "per frame sqrt(mean_n (L - T)^2) / mean_n T; mean over frames"),
        ("glossy_error", "as diffuse_error for the glossy lobe"),
    ];
    all.extend(crate::measure::tracks::definitions());
    all
}
