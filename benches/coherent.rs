//! Per-frame cost of the coherent cut against the per-frame cut, 64 lights, on the shipped
//! 1024×512 probes, decoded and sanitised: the courtyard (no pixel is a source) and sunrise
//! (its sun's pixels are sources, so the rest of the frame is tabled a second time). Each
//! coherent iteration follows the tree of the frame before (the same frame: the steady
//! state of a still shot) and, as the pipeline does, rebuilds the energy table first.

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
            let settings = CutSettings {
                lights: 64,
                placement: Placement::Centroid,
                split,
            };
            let mut ws = Workspace::default();
            g.bench_function(BenchmarkId::new("per-frame", &label), |b| {
                b.iter(|| ws.cut(black_box(&probe), &settings))
            });
            // An unchanged frame gives the same tree, so every iteration follows one tree.
            let mut coherent = CoherentCut::new(64, split);
            coherent.cut(&probe);
            g.bench_function(BenchmarkId::new("coherent", &label), |b| {
                b.iter(|| coherent.cut(black_box(&probe)))
            });
        }
        g.finish();
    }
}

criterion_group!(benches, coherent);
criterion_main!(benches);
