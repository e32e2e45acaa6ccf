//! Tracking speed: one frame pair of 256, 2048 and 16384 lights, and 1000 frames × 256
//! lights. Frames are the courtyard's lights turned a little more each frame, so every pair
//! is a realistic, mostly-matching assignment. The dense Kuhn–Munkres over the full cost
//! matrix (`pathfinding`, what tracking used before the sparse solver) runs beside it at
//! 256 and 2048 lights for the ratio; at 16384 its matrix alone would be 2 GiB.

mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use glam::DQuat;
use probecut::cut::{cut_probe, CutSettings, Light, Placement};
use probecut::temporal::track::{match_cost, match_frames, track_ids, MatchSettings};

/// The dense reference: every pair's cost quantised, forbidden pairs at a cost above any
/// assignment's total, solved by `pathfinding`'s Kuhn–Munkres.
fn match_dense(a: &[Light], b: &[Light], settings: &MatchSettings) -> Vec<usize> {
    use pathfinding::prelude::{kuhn_munkres_min, Matrix};
    let gate = settings.gate(a.len().max(b.len()));
    let costs: Vec<f64> = a
        .iter()
        .flat_map(|x| {
            b.iter()
                .map(move |y| match_cost(x, y, gate, settings.energy_weight))
        })
        .collect();
    let max = costs
        .iter()
        .copied()
        .filter(|c| c.is_finite())
        .fold(0.0, f64::max);
    let scale = 1e6 / max.max(1e-300);
    let forbidden = 1_000_000 * (a.len() as i64 + 1);
    let q: Vec<i64> = costs
        .iter()
        .map(|&c| {
            if c.is_finite() {
                (c * scale).round() as i64
            } else {
                forbidden
            }
        })
        .collect();
    let m = Matrix::from_vec(a.len(), b.len(), q).expect("square");
    kuhn_munkres_min(&m).1
}

fn turned(lights: &[Light], degrees: f64) -> Vec<Light> {
    let q = DQuat::from_rotation_y(degrees.to_radians());
    lights
        .iter()
        .map(|l| Light {
            spread: 0.0,
            direction: q * l.direction,
            ..*l
        })
        .collect()
}

fn cut(lights: usize) -> Vec<Light> {
    cut_probe(
        &common::courtyard(1024, 0),
        &CutSettings::new(lights, Placement::Centroid, probecut::cut::Split::Median)
            .expect("valid settings"),
    )
    .lights
}

fn track(c: &mut Criterion) {
    let settings = MatchSettings::default();
    let mut g = c.benchmark_group("track");
    for n in [256, 2048, 16384] {
        let base = cut(n);
        let next = turned(&base, 0.25);
        g.bench_function(format!("pair_{n}"), |b| {
            b.iter(|| match_frames(&base, &next, &settings).expect("matched"))
        });
        if n <= 2048 {
            g.bench_function(format!("pair_{n}_dense"), |b| {
                b.iter(|| match_dense(&base, &next, &settings))
            });
        }
    }
    let base = cut(256);
    let frames: Vec<Vec<Light>> = (0..1000).map(|f| turned(&base, 0.25 * f as f64)).collect();
    let refs: Vec<&[Light]> = frames.iter().map(|f| f.as_slice()).collect();
    g.sample_size(10);
    g.bench_function("sequence_1000x256", |b| {
        b.iter(|| track_ids(&refs, &settings).expect("tracked"))
    });
    g.finish();
}

criterion_group!(benches, track);
criterion_main!(benches);
