//! Times the per-frame cut of one frame held in memory, as the Python package's
//! `probecut.cut` runs it (`pipeline::cut_frame`: sanitise, cut, refine), for
//! benches/python_cut.py, which times the Python call on the same pixels in the same run:
//!
//!     cargo run --release --example cut_timing -- FILE LIGHTS SPLIT REPEATS
//!
//! Prints one line per repeat, two times in milliseconds: the cut of a frame the program
//! owns (`cut_frame`; the frame is read once and copied before each cut, untimed, since
//! the cut sanitises it in place), and the cut of pixels held elsewhere and copied in row
//! by row (`cut_rows`, the Python package's way).
use probecut::io::frame::{read_frame, ReadOptions};
use probecut::pipeline::{cut_frame, cut_rows, ExtractOptions};
use probecut::{CutSettings, Placement, Split};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [file, lights, split, repeats] = args.as_slice() else {
        return Err("usage: cut_timing FILE LIGHTS SPLIT REPEATS".into());
    };
    let split = match split.as_str() {
        "median" => Split::Median,
        _ => Split::Variance,
    };
    let options = ExtractOptions {
        cut: CutSettings::new(lights.parse()?, Placement::Centroid, split)?,
        ..ExtractOptions::default()
    };
    let frame = read_frame(file.as_ref(), &ReadOptions::default())?;
    let (w, h) = (frame.width(), frame.height());
    let mut memory = Vec::new();
    for _ in 0..repeats.parse::<usize>()? {
        // A frame the program owns, cut in place.
        let mut probe = frame.clone();
        let start = std::time::Instant::now();
        let cut = cut_frame(&mut probe, &options).map_err(|e| format!("{e:?}"))?;
        let owned = start.elapsed().as_secs_f64() * 1e3;
        std::hint::black_box(cut);
        // Pixels held elsewhere, copied in row by row (what the Python package does).
        let start = std::time::Instant::now();
        let rgb = frame.rgb();
        let (loaded, cut) = cut_rows(
            "frame".as_ref(),
            w,
            h,
            frame.luminance(),
            std::mem::take(&mut memory),
            |y, row| row.copy_from_slice(&rgb[w * y..w * (y + 1)]),
            &options,
        )?;
        let copied = start.elapsed().as_secs_f64() * 1e3;
        std::hint::black_box(cut);
        memory = loaded.probe.into_rgb();
        println!("{owned:.3} {copied:.3}");
    }
    Ok(())
}
