//! Whole-sequence throughput on 2 threads: decode only against the full extraction
//! (decode + cut at 64 lights), 16 ZIP frames at 2048×1024. The target: the
//! extraction runs at ≥ 85% of the decode-only throughput. Also the coherent cut (cut in
//! order, the next frames decoded meanwhile) against independent per-frame cuts of the
//! same split: the target is ≤ 1.25× their time.

mod common;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use probecut::io::frame::{read_frame, ReadOptions};
use probecut::io::sequence::FrameSource;
use probecut::pipeline;
use rayon::prelude::*;

fn sequence(c: &mut Criterion) {
    let dir = common::tempdir::TempDir::new();
    let frames: Vec<FrameSource> = common::zip_sequence(dir.path(), 2048, 16)
        .into_iter()
        .enumerate()
        .map(|(i, path)| FrameSource {
            frame: 1001 + i as i64,
            path,
        })
        .collect();
    let read = ReadOptions::default();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("pool");
    let mut g = c.benchmark_group("sequence_2048x1024_x16_2threads");
    g.throughput(Throughput::Elements(frames.len() as u64));
    g.sample_size(10);
    g.bench_function("decode_only", |b| {
        b.iter(|| {
            pool.install(|| {
                frames
                    .par_iter()
                    .map(|f| read_frame(&f.path, &read).expect("reads").width())
                    .sum::<usize>()
            })
        })
    });
    let options = common::options_64(Some(2));
    g.bench_function("extract_64", |b| {
        b.iter(|| pipeline::extract(&frames, &options, &pipeline::quietly).expect("ok"))
    });
    for split in [probecut::cut::Split::Variance, probecut::cut::Split::Median] {
        for mode in [pipeline::CutMode::PerFrame, pipeline::CutMode::Coherent] {
            let mut options = common::options_64(Some(2));
            options.cut =
                probecut::CutSettings::new(options.cut.lights(), options.cut.placement(), split)
                    .expect("valid settings");
            options.mode = mode;
            let name = format!("extract_64_{split:?}_{mode:?}").to_lowercase();
            g.bench_function(name, |b| {
                b.iter(|| pipeline::extract(&frames, &options, &pipeline::quietly).expect("ok"))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, sequence);
criterion_main!(benches);
