//! How much of a diffuse error is the measure's own noise: each of the ten probes turned
//! by k/8 of a turn (k = 0..8, whole columns, so the frame is the same pixels), cut by the
//! coherent variance cut (which turns with the frame: the same lights, turned) and by the
//! per-frame variance cut (whose seam stays at the frame's edge), and the error of each
//! measured on 64, 256, 1024 and 4096 Fibonacci normals against exact integration:
//!
//! `cargo run --release --example measure_noise`
//!
//! The coherent cut's range over the turns is the measure's noise (its lights are the same
//! lights); the per-frame cut's mean over the turns is its error averaged over seams.
mod common;

use common::PROBES;
use probecut::cut::coherent::CoherentCut;
use probecut::cut::{CutSettings, Light, Placement, Split, Workspace};
use probecut::io::frame::read_frame;
use probecut::measure::irradiance::{exact_lobe, lights_lobe, relative_errors, Lobe};
use probecut::probe::{NonFinite, Probe};

/// Turns.
const TURNS: usize = 8;

/// The probe turned by k columns: column x goes to x + k.
fn turned(p: &Probe, k: usize) -> Probe {
    let (w, h) = (p.width(), p.height());
    let mut q = p.clone();
    for y in 0..h {
        for x in 0..w {
            *q.at_mut((x + k) % w, y) = p.at(x, y);
        }
    }
    q
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("| probe | normals | coherent: mean (range over {TURNS} turns) | per-frame: mean | coherent ÷ per-frame, unturned |");
    println!("|---|---|---|---|---|");
    for probe in PROBES {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(format!("sequences/probes/{probe}.exr"));
        let mut base = read_frame(&path, &Default::default())?;
        base.sanitize(NonFinite::Error)
            .map_err(|n| format!("{n} non-finite pixels"))?;
        let w = base.width();
        let frames: Vec<Probe> = (0..TURNS).map(|k| turned(&base, k * w / TURNS)).collect();
        let settings = CutSettings::new(64, Placement::Centroid, Split::Variance)?;
        let mut ws = Workspace::default();
        let per_frame: Vec<Vec<Light>> =
            frames.iter().map(|p| ws.cut(p, &settings).lights).collect();
        let coherent: Vec<Vec<Light>> = frames
            .iter()
            .map(|p| Ok(CoherentCut::new(64, Split::Variance)?.cut(p).lights))
            .collect::<Result<_, probecut::Error>>()?;
        for n in [64usize, 256, 1024, 4096] {
            let normals = probecut::sphere::fibonacci_sphere(n);
            let (mut pf, mut co) = (Vec::new(), Vec::new());
            for (k, f) in frames.iter().enumerate() {
                let exact = exact_lobe(f, &normals, Lobe::Diffuse);
                let error = |l: &[Light]| {
                    relative_errors(&lights_lobe(l, &normals, Lobe::Diffuse), &exact).0 * 100.0
                };
                pf.push(error(&per_frame[k]));
                co.push(error(&coherent[k]));
            }
            let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
            let (lo, hi) = co
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
            println!(
                "| {probe} | {n} | {:.3}% ({lo:.3}–{hi:.3}) | {:.3}% | {:.2} |",
                mean(&co),
                mean(&pf),
                co[0] / pf[0]
            );
        }
    }
    Ok(())
}
