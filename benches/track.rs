//! Tracking speed: one frame pair of 256 lights (the issue asks for well under 5 ms), and
//! 1000 frames × 256 lights (a few seconds). Frames are the courtyard's 256 lights turned a
//! little more each frame, so every pair is a realistic, mostly-matching assignment.

mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use glam::DQuat;
use probecut::cut::{cut_probe, CutSettings, Light, Placement};
use probecut::temporal::track::{match_frames, track_ids, MatchSettings};

fn turned(lights: &[Light], degrees: f64) -> Vec<Light> {
    let q = DQuat::from_rotation_y(degrees.to_radians());
    lights
        .iter()
        .map(|l| Light {
            direction: q * l.direction,
            ..*l
        })
        .collect()
}

fn track(c: &mut Criterion) {
    let base = cut_probe(
        &common::courtyard(1024, 0),
        &CutSettings {
            lights: 256,
            placement: Placement::Centroid,
            split: probecut::cut::Split::Median,
        },
    )
    .lights;
    let next = turned(&base, 0.25);
    let settings = MatchSettings::default();
    let mut g = c.benchmark_group("track");
    g.bench_function("pair_256", |b| {
        b.iter(|| match_frames(&base, &next, &settings).expect("matched"))
    });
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
