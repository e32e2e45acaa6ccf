//! Per-frame cost of the coherent cut against the per-frame cut, 64 lights, on the shipped
//! 1024×512 probes, decoded and sanitised: the courtyard (no source) and sunrise (its sun
//! is a source of the median rule). And, for the median rule's sources at their most
//! numerous, 1000 one-pixel suns on a sky bright enough to be in their halos, cut into
//! 1024 lights. Each coherent iteration follows the tree of the frame before (the same
//! frame: the steady state of a still shot) and, as the pipeline does, rebuilds the energy
//! table first; `coherent-first` is a first frame, which chooses its seam.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use probecut::cut::coherent::CoherentCut;
use probecut::cut::{CutSettings, Placement, Split, Workspace};
use probecut::io::frame::read_frame;
use probecut::probe::NonFinite;
use std::hint::black_box;
use std::time::Duration;

fn coherent(c: &mut Criterion) {
    for name in ["courtyard", "sunrise"] {
        let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(format!("sequences/probes/{name}.exr"));
        let mut probe = read_frame(&src, &Default::default()).expect("the shipped probe reads");
        probe.sanitize(NonFinite::Error).expect("finite");
        let mut g = c.benchmark_group(format!("coherent_64_{name}"));
        g.sample_size(30).measurement_time(Duration::from_secs(3));
        for split in [Split::Median, Split::Variance] {
            let label = format!("{split:?}").to_lowercase();
            let settings =
                CutSettings::new(64, Placement::Centroid, split).expect("valid settings");
            let mut ws = Workspace::default();
            g.bench_function(BenchmarkId::new("per-frame", &label), |b| {
                b.iter(|| ws.cut(black_box(&probe), &settings))
            });
            // An unchanged frame gives the same tree, so every iteration follows one tree.
            let mut coherent = CoherentCut::new(64, split).expect("valid count");
            coherent.cut(&probe);
            g.bench_function(BenchmarkId::new("coherent", &label), |b| {
                b.iter(|| coherent.cut(black_box(&probe)))
            });
            // A first frame (a shot's, or a farm chunk's): its cuts from every candidate
            // seam, each judged by its diffuse error.
            g.bench_function(BenchmarkId::new("coherent-first", &label), |b| {
                b.iter(|| {
                    CoherentCut::new(64, split)
                        .expect("valid count")
                        .cut(black_box(&probe))
                })
            });
        }
        g.finish();
    }
    // 1000 one-pixel suns at pseudo-random places (a fixed LCG) on a sky of 20: each sun
    // holds about a light's share, and the sky round it is in its halo.
    let (w, h) = (1024usize, 512usize);
    let mut probe = probecut::probe::Probe::constant(w, h, [20.0; 3]);
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    for _ in 0..1000 {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let (x, y) = (
            (seed >> 33) as usize % w,
            8 + (seed >> 13) as usize % (h - 16),
        );
        *probe.at_mut(x, y) = [12000.0; 3];
    }
    let mut g = c.benchmark_group("coherent_1024_many_suns");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    let settings =
        CutSettings::new(1024, Placement::Centroid, Split::Median).expect("valid settings");
    let mut ws = Workspace::default();
    g.bench_function(BenchmarkId::new("per-frame", "median"), |b| {
        b.iter(|| ws.cut(black_box(&probe), &settings))
    });
    let mut coherent = CoherentCut::new(1024, Split::Median).expect("valid count");
    coherent.cut(&probe);
    g.bench_function(BenchmarkId::new("coherent", "median"), |b| {
        b.iter(|| coherent.cut(black_box(&probe)))
    });
    g.finish();
}

criterion_group!(benches, coherent);
criterion_main!(benches);
