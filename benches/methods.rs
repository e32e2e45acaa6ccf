//! Per-frame cost of each method `probecut eval` compares, on a decoded, sanitised frame
//! (the courtyard probe at 1024×512 and 2048×1024), N = 16, 64, 256: exactly the work
//! `eval` times ([`probecut::eval::run`]), so its time column can be checked against these.

mod common;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use probecut::cut::Workspace;
use probecut::eval::{run, Method};
use probecut::probe::NonFinite;
use std::hint::black_box;
use std::time::Duration;

fn methods(c: &mut Criterion) {
    for width in [1024usize, 2048] {
        let size = format!("{width}x{}", width / 2);
        let mut probe = common::courtyard(width, 0);
        probe.sanitize(NonFinite::Error).expect("finite");
        let mut g = c.benchmark_group(format!("method_{size}"));
        g.sample_size(20).measurement_time(Duration::from_secs(3));
        let mut workspace = Workspace::default();
        for method in Method::ALL.into_iter().chain([Method::VarianceRefined]) {
            let counts: &[usize] = if method == Method::Sh9 {
                &[9]
            } else {
                &[16, 64, 256]
            };
            for &n in counts {
                g.bench_with_input(BenchmarkId::new(method.name(), n), &n, |b, &n| {
                    b.iter(|| run(method, black_box(&probe), n, (0, 10), &mut workspace))
                });
            }
        }
        g.finish();
    }
}

criterion_group!(benches, methods);
criterion_main!(benches);
