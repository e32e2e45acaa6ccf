//! Per-frame cost of each stage at 1024×512 and 2048×1024: decode (ZIP half), the energy
//! image with its summed-area tables, the cut (regions and lights) for N = 16, 64, 256,
//! everything after decoding, the whole frame, `smooth --frames`'s re-integration into 64
//! and 256 seeds, and the reports' exact reference (every pixel against the 64 report
//! normals, diffuse and Phong-32 lobes); and the resampling of a 1024² mirror ball into
//! the 1024×512 lat-long that is cut, beside the decode of that lat-long.

mod common;

use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion};
use probecut::cut::{self, sat::EnergyTable, Placement};
use probecut::io::frame::{read_frame, ReadOptions};
use probecut::io::sequence::FrameSource;
use probecut::pipeline;
use probecut::probe::NonFinite;
use std::hint::black_box;

fn stages(c: &mut Criterion) {
    let dir = common::tempdir::TempDir::new();
    for width in [1024usize, 2048] {
        let size = format!("{width}x{}", width / 2);
        let path = dir.path().join(format!("court_{width}.exr"));
        common::write_zip(&path, &common::courtyard(width, 0));
        let read = ReadOptions::default();
        let mut probe = read_frame(&path, &read).expect("bench frame reads");
        probe.sanitize(NonFinite::Error).expect("finite");

        let mut g = c.benchmark_group("decode_zip");
        g.bench_function(&size, |b| {
            b.iter(|| read_frame(black_box(&path), &read).expect("reads"))
        });
        g.finish();

        let mut g = c.benchmark_group("energy_table");
        g.bench_function(&size, |b| b.iter(|| EnergyTable::new(black_box(&probe))));
        let mut reused = EnergyTable::new(&probe);
        g.bench_function(format!("{size}/reused"), |b| {
            b.iter(|| reused.rebuild(black_box(&probe)))
        });
        g.finish();

        let tables = EnergyTable::new(&probe);
        let table = tables.over(&probe);
        let mut g = c.benchmark_group("cut");
        for n in [16usize, 64, 256] {
            g.bench_with_input(BenchmarkId::new(&size, n), &n, |b, &n| {
                b.iter(|| {
                    let regions = cut::median::median_cut(black_box(&table), n);
                    cut::place::place_lights(
                        &probe,
                        &regions,
                        Placement::Centroid,
                        Some(table.placement()),
                    )
                })
            });
        }
        g.finish();

        let options = common::options_64(None);
        let decoded = read_frame(&path, &read).expect("reads");
        let mut g = c.benchmark_group("after_decode_64");
        // Everything the pipeline does to a decoded frame held in memory: sanitise, tables
        // (one pass), cut, lights, with the tables' memory reused per thread
        // (`pipeline::cut_frame`). The clone of the decoded frame is set-up, not timed.
        g.bench_function(&size, |b| {
            b.iter_batched(
                || decoded.clone(),
                |mut p| {
                    let r = probecut::pipeline::cut_frame(&mut p, &options).expect("finite");
                    (p, r) // the frame is dropped after the timing, as decode_zip's is not
                },
                BatchSize::LargeInput,
            )
        });
        g.finish();

        let source = FrameSource {
            frame: 1,
            path: path.clone(),
        };
        // The whole frame as the pipeline runs it: rows sanitised and tabled while the
        // decoder hands them over, then the cut and the record; workspace reused.
        let mut g = c.benchmark_group("frame_64");
        let mut ws = cut::Workspace::default();
        let gate = probecut::io::memory::Gate::new(options.read.max_memory);
        g.bench_function(&size, |b| {
            b.iter(|| {
                pipeline::extract_frame_with(&mut ws, black_box(&source), &options, &gate)
                    .expect("ok")
            })
        });
        g.finish();

        // `smooth --frames`'s per-frame work: every pixel to its nearest seed, each cell's
        // energy and centroid (the seeds: the frame's own per-frame cut).
        let mut g = c.benchmark_group("reintegrate");
        for n in [64usize, 256] {
            let settings =
                cut::CutSettings::new(n, Placement::Centroid, probecut::cut::Split::Median)
                    .expect("valid settings");
            let lights = cut::cut_probe(&probe, &settings).lights;
            let seeds: Vec<_> = lights.iter().map(|l| l.direction).collect();
            g.bench_with_input(BenchmarkId::new(&size, n), &n, |b, _| {
                b.iter(|| {
                    probecut::temporal::smooth::reintegrate(black_box(&probe), &lights, &seeds)
                })
            });
        }
        g.finish();

        let normals = probecut::sphere::fibonacci_sphere(64);
        let mut g = c.benchmark_group("exact_64_normals");
        for (name, lobe) in [
            ("diffuse", probecut::measure::irradiance::Lobe::Diffuse),
            ("phong32", probecut::measure::irradiance::Lobe::Phong(32)),
        ] {
            g.bench_function(format!("{size}/{name}"), |b| {
                b.iter(|| {
                    probecut::measure::irradiance::exact_lobe(black_box(&probe), &normals, lobe)
                })
            });
        }
        g.finish();
    }
}

/// A 1024² mirror ball (every pixel lit) resampled into its 1024×512 lat-long.
fn mirror_ball(c: &mut Criterion) {
    let size = 1024;
    let mut ball = probecut::probe::Probe::constant(size, size, [1.0; 3]);
    for (i, p) in ball.rgb_mut().iter_mut().enumerate() {
        *p = [1.0 + (i % 7) as f32, 2.0, 1.0 + (i % 5) as f32];
    }
    let mut g = c.benchmark_group("mirrorball_resample");
    g.sample_size(10);
    g.bench_function("1024x1024", |b| {
        b.iter(|| {
            probecut::mapping::disc_to_latlong(
                black_box(&ball),
                probecut::mapping::Mapping::Mirrorball,
                0.0,
            )
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = stages, mirror_ball
}
criterion_main!(benches);
