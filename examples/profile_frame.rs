//! Extracts one 2048×1024 ZIP frame (made from the shipped courtyard probe) 30 times the
//! way the pipeline does, for a profiler:
//! `cargo build --release --example profile_frame && perf record target/release/examples/profile_frame`
#[path = "../benches/common/mod.rs"]
mod common;

use probecut::cut::Workspace;
use probecut::io::sequence::FrameSource;
use probecut::pipeline::extract_frame_with;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = common::tempdir::TempDir::new();
    let path = dir.path().join("court_2048.exr");
    common::write_zip(&path, &common::courtyard(2048, 0));
    let options = common::options_64(None);
    let source = FrameSource { frame: 1, path };
    let mut ws = Workspace::default();
    let gate = probecut::io::memory::Gate::new(options.read.max_memory);
    let mut n = 0;
    for _ in 0..30 {
        n += extract_frame_with(&mut ws, &source, &options, &gate)
            .map_err(|f| f.error)?
            .lights
            .len();
    }
    println!("{n}");
    Ok(())
}
