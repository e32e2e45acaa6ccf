//! Bench inputs: ZIP-compressed half-float frames made from the shipped courtyard probe
//! (the DWAB original decoded once, upsampled by pixel repetition for 2048×1024), written
//! with the exr crate into a temporary directory.
#![allow(dead_code)]

#[path = "../../tests/common/tempdir.rs"]
pub mod tempdir;

use exr::prelude::*;
use probecut::cut::{CutSettings, Placement};
use probecut::io::frame::{read_frame, ReadOptions};
use probecut::pipeline::ExtractOptions;
use probecut::probe::NonFinite;
use probecut::probe::Probe;
use std::path::{Path, PathBuf};

/// The courtyard probe at `width × width/2`, rotated by `shift` columns.
pub fn courtyard(width: usize, shift: usize) -> Probe {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("sequences/probes/courtyard.exr");
    let base = read_frame(&src, &ReadOptions::default()).expect("the shipped probe reads");
    let height = width / 2;
    let mut p = Probe::constant(width, height, [0.0; 3]);
    for y in 0..height {
        for x in 0..width {
            let sx = ((x + shift) % width) * base.width() / width;
            let sy = y * base.height() / height;
            *p.at_mut(x, y) = base.at(sx, sy);
        }
    }
    p
}

/// Writes a probe as a ZIP (16-line) scanline EXR of half floats.
pub fn write_zip(path: &Path, p: &Probe) {
    let layer = Layer::new(
        (p.width(), p.height()),
        LayerAttributes::named("rgb"),
        Encoding {
            compression: Compression::ZIP16,
            blocks: Blocks::ScanLines,
            line_order: LineOrder::Increasing,
        },
        SpecificChannels::rgb(|pos: Vec2<usize>| {
            let [r, g, b] = p.at(pos.x(), pos.y());
            (f16::from_f32(r), f16::from_f32(g), f16::from_f32(b))
        }),
    );
    Image::from_layer(layer)
        .write()
        .to_file(path)
        .expect("bench frame written");
}

/// `count` ZIP frames of the courtyard at `width`, each turned a further 4 columns.
pub fn zip_sequence(dir: &Path, width: usize, count: usize) -> Vec<PathBuf> {
    (0..count)
        .map(|i| {
            let path = dir.join(format!("court_{width}.{:04}.exr", 1001 + i));
            write_zip(&path, &courtyard(width, 4 * i));
            path
        })
        .collect()
}

/// The extraction the benches time: 64 centroid lights, default reading.
pub fn options_64(threads: Option<usize>) -> ExtractOptions {
    ExtractOptions {
        cut: CutSettings::new(64, Placement::Centroid, probecut::cut::Split::Median)
            .expect("valid settings"),
        read: ReadOptions::default(),
        nonfinite: NonFinite::Error,
        threads,
        mode: Default::default(),
        budget: Default::default(),
        refine: 0,
        warmup: Vec::new(),
        residual: None,
    }
}
