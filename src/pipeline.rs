//! The frame pipeline: for every frame in parallel, read → sanitise → cut, streamed so that
//! at most one decoded frame per thread is alive. It wires stages; it computes nothing.

use crate::cut::sat::SanitizingSink;
use crate::cut::{self, CutSettings, FrameCut, Workspace};
use crate::error::{Error, Result};
use crate::io::frame::{read_frame, read_frame_into, ReadOptions};
use crate::io::lights_file::{FailedFrame, FrameRecord, LightRecord, LightsFile, Settings, FORMAT};
use crate::io::sequence::FrameSource;
use crate::probe::{NonFinite, PixelCounts, Probe};
use indicatif::{ParallelProgressIterator, ProgressBar};
use rayon::prelude::*;

thread_local! {
    /// Each worker thread's tables, kept from frame to frame: a 2K frame's summed-area
    /// table is 16 MB, and allocating it afresh costs page faults on every frame. (rayon's
    /// `map_init` would make one per split job, which for short sequences is one per frame.)
    static WORKSPACE: std::cell::RefCell<Workspace> = std::cell::RefCell::new(Workspace::default());
}

/// Everything `extract` needs besides the frames.
#[derive(Debug, Clone)]
pub struct ExtractOptions {
    pub cut: CutSettings,
    pub read: ReadOptions,
    pub nonfinite: NonFinite,
    /// Worker threads; None = one per core.
    pub threads: Option<usize>,
}

/// One frame read and sanitised, with what sanitising found.
pub struct LoadedFrame {
    pub probe: Probe,
    pub counts: PixelCounts,
}

/// Reads a frame and applies the sample policy (negatives → 0; non-finite → error or 0).
pub fn load_frame(
    source: &FrameSource,
    read: &ReadOptions,
    nonfinite: NonFinite,
) -> Result<LoadedFrame> {
    let mut probe = read_frame(&source.path, read)?;
    let counts = probe
        .sanitize(nonfinite)
        .map_err(|count| Error::NonFinite {
            path: source.path.clone(),
            count,
        })?;
    Ok(LoadedFrame { probe, counts })
}

/// The record of one frame's cut.
fn frame_record(source: &FrameSource, loaded: &LoadedFrame, cut: &FrameCut) -> FrameRecord {
    FrameRecord {
        frame: source.frame,
        file: source.path.display().to_string(),
        width: loaded.probe.width,
        height: loaded.probe.height,
        // The regions tile the frame, so this is ∫ L dΩ summed region by region.
        total_rgb: cut::total_rgb(&cut.lights),
        negative_pixels: loaded.counts.negative,
        nonfinite_pixels: loaded.counts.nonfinite,
        energetic_pixels: cut.energetic_pixels,
        zero_energy: cut.energetic_pixels == 0,
        lights: cut.lights.iter().map(LightRecord::from).collect(),
    }
}

/// Reads and cuts one frame.
pub fn extract_frame(
    source: &FrameSource,
    options: &ExtractOptions,
) -> Result<FrameRecord, FailedFrame> {
    extract_frame_with(&mut Workspace::default(), source, options)
}

/// Reads and cuts one frame, reusing a workspace's memory.
pub fn extract_frame_with(
    workspace: &mut Workspace,
    source: &FrameSource,
    options: &ExtractOptions,
) -> Result<FrameRecord, FailedFrame> {
    let fail = |e: Error| FailedFrame {
        frame: source.frame,
        file: source.path.display().to_string(),
        error: e.to_string(),
    };
    // Rows are sanitised and tabled as the reader decodes them.
    let mut sink = SanitizingSink::new(workspace.table_mut());
    let probe = read_frame_into(&source.path, &options.read, &mut sink).map_err(fail)?;
    let counts = sink.finish(options.nonfinite).map_err(|count| {
        fail(Error::NonFinite {
            path: source.path.clone(),
            count,
        })
    })?;
    let cut = workspace.cut_tabled(&probe, &options.cut);
    let loaded = LoadedFrame { probe, counts };
    Ok(frame_record(source, &loaded, &cut))
}

/// Cuts every frame, in parallel on `options.threads` threads; frames that fail are listed,
/// not fatal. The result is in frame order and bit-identical for any thread count.
pub fn extract(
    frames: &[FrameSource],
    options: &ExtractOptions,
    progress: &ProgressBar,
) -> Result<LightsFile> {
    let run = || -> Vec<Result<FrameRecord, FailedFrame>> {
        frames
            .par_iter()
            .progress_with(progress.clone())
            .map(|f| WORKSPACE.with_borrow_mut(|ws| extract_frame_with(ws, f, options)))
            .collect()
    };
    let results = match options.threads {
        None => run(),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
            .map_err(|e| Error::Settings(format!("cannot start {n} threads: {e}")))?
            .install(run),
    };
    progress.finish_and_clear();
    let (mut done, mut failed) = (Vec::new(), Vec::new());
    for r in results {
        match r {
            Ok(f) => done.push(f),
            Err(f) => failed.push(f),
        }
    }
    Ok(LightsFile {
        format: FORMAT.into(),
        settings: Settings {
            lights: options.cut.lights,
            place: options.cut.placement,
            nonfinite: Settings::nonfinite_name(options.nonfinite),
            layer: options.read.layer.clone(),
        },
        frames: done,
        failed,
    })
}
