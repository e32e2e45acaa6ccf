//! The frame pipeline: for every frame in parallel, read → sanitise → cut, streamed so that
//! at most one decoded frame per thread is alive; or, for the coherent cut, frames cut in
//! order while the threads decode the frames ahead (the private `ahead` module). It wires
//! stages; it computes nothing.

use crate::cut::adaptive::Budget;
use crate::cut::coherent::CoherentCut;
use crate::cut::{self, CutSettings, FrameCut, FrameTables, Split, Workspace};
use crate::error::{Error, Result};
use crate::io::frame::{read_frame, read_frame_with_header, read_header, Header, ReadOptions};
use crate::io::lights_file::{
    FailedFrame, FrameRecord, LightRecord, LightsFile, ResidualRecord, Settings, FORMAT,
};
use crate::io::memory::Gate;
use crate::io::sequence::FrameSource;
use crate::measure::flicker::ExactFrame;
use crate::probe::{NoSink, NonFinite, NonFinitePixels, PixelCounts, Probe};
use crate::temporal::smooth::SmoothSettings;
use crate::temporal::track::{track_ids, MatchSettings};
use crate::temporal::TrackedFrame;
use rayon::prelude::*;

mod ahead;

thread_local! {
    /// Each worker thread's tables, kept from frame to frame: a 2K frame's summed-area
    /// table is 16 MB, and allocating it afresh costs page faults on every frame. (rayon's
    /// `map_init` would make one per split job, which for short sequences is one per frame.)
    static WORKSPACE: std::cell::RefCell<Workspace> = std::cell::RefCell::new(Workspace::default());
}

/// Told once per frame done, from whichever worker thread did it (a progress bar, a log).
pub type Progress<'a> = &'a (dyn Fn() + Sync);

/// A [`Progress`] that tells no one.
pub fn quietly() {}

/// How the frames of a sequence are cut.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CutMode {
    /// Every frame cut on its own, in parallel.
    #[default]
    PerFrame,
    /// The temporally coherent cut ([`CoherentCut`]): each frame follows the previous
    /// frame's tree.
    Coherent,
}

/// Everything `extract` needs besides the frames.
#[derive(Debug, Clone)]
pub struct ExtractOptions {
    pub cut: CutSettings,
    pub read: ReadOptions,
    pub nonfinite: NonFinite,
    /// Worker threads; None = one per core.
    pub threads: Option<usize>,
    /// Each frame on its own, or the temporally coherent cut (frames in order; decoding
    /// still parallel).
    pub mode: CutMode,
    /// Adaptive count and merging of small lights.
    pub budget: Budget,
    /// Lloyd iterations after each per-frame cut (see [`cut::refine`]), kept where they
    /// lower the error; 0 for none.
    pub refine: usize,
    /// Frames cut before the first, in order, and not written: a coherent chunk of a
    /// farm job then starts from the tree the frames before it settle on.
    pub warmup: Vec<FrameSource>,
    /// Each frame's key lights and a residual instead of a cut ([`cut::keys`]); per frame.
    pub residual: Option<Residual>,
}

/// What `extract --residual` keeps of the frame beside its key lights.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Residual {
    /// A lat-long OpenEXR per frame, `DIR/PREFIX.FRAME.exr` (the frame number as `%04d`),
    /// named in the record relative to DIR (where the lights file goes).
    Dome {
        dir: std::path::PathBuf,
        prefix: String,
    },
    /// Its nine SH irradiance coefficients, in the record.
    Sh9,
}

impl Residual {
    /// The dome file of frame `frame`, relative to the lights file's directory.
    #[must_use]
    pub fn dome_name(prefix: &str, frame: i64) -> String {
        format!("{prefix}.{frame:04}.exr")
    }
}

impl CutMode {
    /// The mode a run takes unless told: the coherent cut for a sequence (more than one
    /// of `frames`, a frame list given, or a warm-up), per-frame cuts for a single frame and
    /// wherever each frame is cut on its own anyway (Lloyd refinement, key lights with a
    /// residual).
    #[must_use]
    pub fn default_for(
        frames: usize,
        listed: bool,
        warmup: usize,
        refine: usize,
        residual: bool,
    ) -> CutMode {
        let sequence = frames > 1 || listed || warmup > 0;
        if sequence && refine == 0 && !residual {
            CutMode::Coherent
        } else {
            CutMode::PerFrame
        }
    }
}

impl Default for ExtractOptions {
    /// 64 lights per frame, median split, centroid placement; files read with the
    /// defaults; non-finite pixels refused; every core; per-frame cuts; no budget or
    /// warm-up (the command line's defaults).
    fn default() -> Self {
        ExtractOptions {
            cut: CutSettings {
                lights: 64,
                placement: cut::Placement::Centroid,
                split: cut::Split::Median,
            },
            read: ReadOptions::default(),
            nonfinite: NonFinite::Error,
            threads: None,
            mode: CutMode::PerFrame,
            budget: Budget::default(),
            refine: 0,
            warmup: Vec::new(),
            residual: None,
        }
    }
}

/// One frame read and sanitised, with what sanitising found.
pub struct LoadedFrame {
    pub probe: Probe,
    pub counts: PixelCounts,
}

/// Reads a frame and applies the sample policy (negatives → 0; non-finite → error or 0).
///
/// # Errors
///
/// See [`crate::io::frame::read_header`] and [`crate::io::frame::read_frame_with_header`];
/// also non-finite pixels under [`NonFinite::Error`].
pub fn load_frame(
    source: &FrameSource,
    read: &ReadOptions,
    nonfinite: NonFinite,
) -> Result<LoadedFrame> {
    load_with_header(source, read_header(&source.path, read)?, read, nonfinite)
}

/// [`load_frame`] of a frame whose header has been read.
fn load_with_header(
    source: &FrameSource,
    header: Header,
    read: &ReadOptions,
    nonfinite: NonFinite,
) -> Result<LoadedFrame> {
    let mut probe = read_frame_with_header(&source.path, header, read, &mut NoSink)?;
    let counts = probe.sanitize(nonfinite).map_err(nonfinite_error(source))?;
    Ok(LoadedFrame { probe, counts })
}

/// The error of a frame refused for its non-finite pixels.
fn nonfinite_error(source: &FrameSource) -> impl Fn(NonFinitePixels) -> Error + '_ {
    |NonFinitePixels(count)| Error::NonFinite {
        path: source.path.clone(),
        count,
    }
}

/// Reads and sanitises a frame with a known header, tabling its rows as they are decoded,
/// and builds the rest of the tables a cut with `split` reads.
fn load_tabled(
    source: &FrameSource,
    header: Header,
    read: &ReadOptions,
    nonfinite: NonFinite,
    split: Split,
) -> Result<(LoadedFrame, FrameTables)> {
    let mut tables = FrameTables::default();
    let mut sink = tables.sink(split);
    let probe = read_frame_with_header(&source.path, header, read, &mut sink)?;
    let counts = sink.finish(nonfinite).map_err(nonfinite_error(source))?;
    Ok((LoadedFrame { probe, counts }, tables))
}

/// Reads and sanitises a frame, then decodes it `repeats` times more for the median decode
/// time (ms). A frame that cannot be read fails at once.
///
/// # Errors
///
/// As [`load_frame`].
pub fn timed_load(
    source: &FrameSource,
    read: &ReadOptions,
    nonfinite: NonFinite,
    repeats: usize,
) -> Result<(LoadedFrame, f64)> {
    let loaded = load_frame(source, read, nonfinite)?;
    let ms = crate::eval::median_ms(repeats, || {
        let _ = std::hint::black_box(read_frame(&source.path, read));
    });
    Ok((loaded, ms))
}

/// The record of one frame's cut, as the lights file holds it.
#[must_use]
pub fn frame_record(source: &FrameSource, loaded: &LoadedFrame, cut: &FrameCut) -> FrameRecord {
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
        error_estimate: cut.error_estimate,
        luminance: loaded.probe.luminance,
        residual: None,
        lights: cut.lights.iter().map(LightRecord::from).collect(),
    }
}

/// The record of one frame's key lights and residual ([`cut::keys`]), writing the dome.
fn residual_record(
    source: &FrameSource,
    loaded: &LoadedFrame,
    lights: usize,
    residual: &Residual,
) -> Result<FrameRecord> {
    let probe = &loaded.probe;
    let keys = cut::keys::keys(probe, lights);
    let cut = FrameCut {
        lights: keys.lights,
        energetic_pixels: keys.energetic_pixels,
        error_estimate: None,
    };
    let mut record = frame_record(source, loaded, &cut);
    let rest = keys.residual.total_rgb();
    let lit = cut::total_rgb(&cut.lights);
    record.total_rgb = std::array::from_fn(|c| lit[c] + rest[c]);
    let mut out = ResidualRecord {
        dome: None,
        sh9: None,
        total_rgb: rest,
        diffuse_error: None,
    };
    match residual {
        Residual::Dome { dir, prefix } => {
            let name = Residual::dome_name(prefix, source.frame);
            crate::io::exr_out::write_exr(&dir.join(&name), &keys.residual)?;
            out.dome = Some(name);
        }
        Residual::Sh9 => {
            let sh9 = cut::keys::irradiance_sh9(&keys.residual);
            out.diffuse_error = Some(cut::keys::keys_and_sh9_error(probe, &cut.lights, &sh9));
            out.sh9 = Some(sh9);
        }
    }
    record.residual = Some(out);
    Ok(record)
}

/// Reads and cuts one frame.
///
/// # Errors
///
/// The frame's failure, as a [`FailedFrame`] naming it and its error.
pub fn extract_frame(
    source: &FrameSource,
    options: &ExtractOptions,
) -> Result<FrameRecord, FailedFrame> {
    let gate = Gate::new(options.read.max_memory);
    extract_frame_with(&mut Workspace::default(), source, options, &gate)
}

/// Reads and cuts one frame, reusing a workspace's memory, once the gate has room for it.
/// A frame that is large against the budget (a quarter of it per thread) gets tables of
/// its own, freed when it is done, so that idle threads hold no memory the gate has let go.
///
/// While it waits for room the gate runs other pending rayon work on this thread
/// ([`Gate::reserve`]): a caller on a rayon worker must not hold a borrow that such work
/// takes (the per-thread workspace). [`extract`] reserves first, then borrows.
///
/// # Errors
///
/// The frame's failure, as a [`FailedFrame`] naming it and its error.
pub fn extract_frame_with(
    workspace: &mut Workspace,
    source: &FrameSource,
    options: &ExtractOptions,
    gate: &Gate,
) -> Result<FrameRecord, FailedFrame> {
    let header =
        read_header(&source.path, &options.read).map_err(|e| FailedFrame::new(source, &e))?;
    let _held = gate.reserve(header.memory);
    extract_reserved(workspace, source, header, options)
}

/// [`extract_frame_with`] once the frame's header is read and its memory reserved.
fn extract_reserved(
    workspace: &mut Workspace,
    source: &FrameSource,
    header: Header,
    options: &ExtractOptions,
) -> Result<FrameRecord, FailedFrame> {
    let fail = |e: Error| FailedFrame::new(source, &e);
    let threads = rayon::current_num_threads().max(1) as u64;
    let large = header.memory.saturating_mul(4 * threads) > options.read.max_memory;
    let mut own = Workspace::default();
    let workspace = if large {
        *workspace = Workspace::default();
        &mut own
    } else {
        workspace
    };
    // Rows are sanitised and tabled as the reader decodes them.
    let mut sink = workspace.sink(options.cut.split);
    let probe =
        read_frame_with_header(&source.path, header, &options.read, &mut sink).map_err(fail)?;
    let counts = sink
        .finish(options.nonfinite)
        .map_err(|NonFinitePixels(count)| {
            fail(Error::NonFinite {
                path: source.path.clone(),
                count,
            })
        })?;
    if let Some(residual) = &options.residual {
        let loaded = LoadedFrame { probe, counts };
        return residual_record(source, &loaded, options.cut.lights, residual).map_err(fail);
    }
    let cut = refined(
        &probe,
        workspace.cut_budgeted(&probe, &options.cut, &options.budget),
        options.refine,
    );
    let loaded = LoadedFrame { probe, counts };
    Ok(frame_record(source, &loaded, &cut))
}

/// Cuts every frame, in parallel on `options.threads` threads; frames that fail are listed,
/// not fatal. The result is in frame order and bit-identical for any thread count.
///
/// # Errors
///
/// Settings that cannot go together (`--coherent` with an adaptive count), or threads that
/// cannot be started. Frames that fail are not errors: they are listed in the result's
/// `failed`.
pub fn extract(
    frames: &[FrameSource],
    options: &ExtractOptions,
    progress: Progress,
) -> Result<LightsFile> {
    let coherent = coherent_cut(options)?;
    let gate = Gate::new(options.read.max_memory);
    let run = move || -> Vec<Result<FrameRecord, FailedFrame>> {
        if let Some(coherent) = coherent {
            return extract_coherent(frames, options, coherent, progress);
        }
        frames
            .par_iter()
            .map(|f| {
                // Room first: while it waits, the gate runs other frames on this thread,
                // and they borrow this thread's workspace.
                let header =
                    read_header(&f.path, &options.read).map_err(|e| FailedFrame::new(f, &e))?;
                let memory = header.memory;
                let held = gate.reserve(memory);
                let first =
                    WORKSPACE.with_borrow_mut(|ws| extract_reserved(ws, f, header, options));
                match first {
                    // Memory ran out beside other frames (an address-space limit the budget
                    // cannot see all of): once they are done, try again alone.
                    Err(failed) if failed.allocation => {
                        drop(held);
                        let Some(_alone) = gate.reserve_alone(memory) else {
                            return Err(failed);
                        };
                        let header = read_header(&f.path, &options.read)
                            .map_err(|e| FailedFrame::new(f, &e))?;
                        WORKSPACE.with_borrow_mut(|ws| {
                            // The workspace's tables go first: they are what ran out.
                            *ws = Workspace::default();
                            extract_reserved(ws, f, header, options)
                        })
                    }
                    other => other,
                }
            })
            .inspect(|_| progress())
            .collect()
    };
    let results = in_pool(options.threads, run)?;
    let (mut done, mut failed) = (Vec::new(), Vec::new());
    for r in results {
        match r {
            Ok(f) => done.push(f),
            Err(f) => failed.push(f),
        }
    }
    Ok(LightsFile {
        format: FORMAT.into(),
        tracking: None,
        smoothing: None,
        settings: Settings {
            lights: options.cut.lights,
            place: options.cut.placement,
            nonfinite: Settings::nonfinite_name(options.nonfinite),
            layer: options.read.layer.clone(),
            mapping: options.read.mapping,
            yaw_degrees: options.read.yaw_degrees,
            coherent: options.mode == CutMode::Coherent,
            split: options.cut.split,
            max_error: options.budget.max_error,
            max_lights: options.budget.max_error.map(|_| options.budget.max_lights),
            min_share: options.budget.min_share,
            warmup: (!options.warmup.is_empty()).then_some(options.warmup.len()),
            refine: (options.refine > 0).then_some(options.refine),
            residual: options.residual.as_ref().map(|r| match r {
                Residual::Dome { .. } => "dome".into(),
                Residual::Sh9 => "sh9".into(),
            }),
        },
        frames: done,
        failed,
        missing: Default::default(),
    })
}

/// Cuts frames held in memory (from any source: a renderer, a video decoder, a network
/// stream), as [`extract`] cuts files: each frame sanitised under `options.nonfinite`, then
/// cut by `options.mode` with `options.cut` and `options.budget`, on `options.threads`
/// threads. Per-frame cuts take frames from the iterator as threads come free (at most a
/// few frames ahead); the coherent cut takes them in order. Results are in the
/// iterator's order and bit-identical for any thread count. (`options.read` and
/// `options.warmup` are about files; a warm-up here is just the first frames of the
/// iterator, whose cuts the caller drops.)
///
/// ```
/// use probecut::pipeline::{cut_frames, quietly, CutMode, ExtractOptions};
/// use probecut::{CutSettings, Placement, Probe, Split};
/// let sky = |sun: usize| {
///     let mut rgb = vec![[1.0f32; 3]; 64 * 32];
///     rgb[10 * 64 + sun] = [5000.0; 3];
///     Probe::new(64, 32, rgb)
/// };
/// let frames = (20..24).map(sky).collect::<Result<Vec<_>, _>>()?;
/// let options = ExtractOptions {
///     cut: CutSettings::new(16, Placement::Centroid, Split::Variance)?,
///     mode: CutMode::Coherent,
///     ..ExtractOptions::default()
/// };
/// let cuts = cut_frames(frames, &options, &quietly)?;
/// assert_eq!(cuts.len(), 4);
/// assert!(cuts.iter().all(|c| c.as_ref().is_ok_and(|c| c.lights.len() == 16)));
/// # Ok::<(), probecut::Error>(())
/// ```
///
/// # Errors
///
/// As [`extract`]: settings that cannot go together, or threads that cannot be started.
/// A frame refused for its non-finite pixels is that frame's `Err`, not fatal.
pub fn cut_frames<I>(
    frames: I,
    options: &ExtractOptions,
    progress: Progress,
) -> Result<Vec<Result<FrameCut, NonFinitePixels>>>
where
    I: IntoIterator<Item = Probe>,
    I::IntoIter: Send,
{
    let coherent = coherent_cut(options)?;
    let frames = frames.into_iter();
    let run = move || -> Vec<Result<FrameCut, NonFinitePixels>> {
        match coherent {
            Some(mut coherent) => frames
                .map(|mut p| {
                    p.sanitize(options.nonfinite)?;
                    Ok(coherent.cut(&p))
                })
                .inspect(|_| progress())
                .collect(),
            None => {
                let mut cuts: Vec<(usize, Result<FrameCut, NonFinitePixels>)> = frames
                    .enumerate()
                    .par_bridge()
                    .map(|(i, mut p)| {
                        let cut = cut_frame(&mut p, options);
                        progress();
                        (i, cut.map(|(_, cut)| cut))
                    })
                    .collect();
                cuts.sort_by_key(|c| c.0);
                cuts.into_iter().map(|c| c.1).collect()
            }
        }
    };
    in_pool(options.threads, run)
}

/// Sanitises a frame held in memory under `options.nonfinite` and cuts it on its own, as a
/// per-frame [`extract`] cuts a file (`options.cut`, `options.budget`, then
/// `options.refine` Lloyd iterations where they lower the error), on this thread, reusing
/// its tables from the last frame it cut.
///
/// # Errors
///
/// Non-finite pixels under [`NonFinite::Error`].
pub fn cut_frame(
    probe: &mut Probe,
    options: &ExtractOptions,
) -> Result<(PixelCounts, FrameCut), NonFinitePixels> {
    cut_filled(probe, |_, _| {}, options)
}

/// [`cut_frame`] of a frame whose rows `fill` writes first, one at a time, each then
/// sanitised and tabled while it is in cache.
fn cut_filled(
    probe: &mut Probe,
    mut fill: impl FnMut(usize, &mut [[f32; 3]]),
    options: &ExtractOptions,
) -> Result<(PixelCounts, FrameCut), NonFinitePixels> {
    let (width, luminance) = (probe.width, probe.luminance);
    let (counts, cut) = WORKSPACE.with_borrow_mut(|ws| {
        let mut sink = ws.sink(options.cut.split);
        crate::probe::RowSink::begin(&mut sink, width, probe.height, luminance);
        for (y, row) in probe.rgb.chunks_exact_mut(width).enumerate() {
            fill(y, row);
            crate::probe::RowSink::row(&mut sink, row);
        }
        let counts = sink.finish(options.nonfinite)?;
        Ok((
            counts,
            ws.cut_budgeted(probe, &options.cut, &options.budget),
        ))
    })?;
    Ok((counts, refined(probe, cut, options.refine)))
}

/// [`cut_frame`] of a frame copied in from another's memory (an array from Python; `name`
/// stands for it in messages): `fill`
/// writes row y (top row first) into a row of `width` pixels, and each row is sanitised
/// and tabled while it is still in cache, so the frame costs one pass over its pixels, as
/// a file's rows do when they are decoded. `pixels` is the frame's memory (resized to
/// `width` × `height`): each row holds what `fill` leaves in it, so memory reused from an
/// earlier frame is filled, and pixels already in place take a `fill` that writes nothing;
/// the frame, with it, is in the result. The cut is the one [`cut_frame`] gives the same
/// pixels.
///
/// # Errors
///
/// A side of 0 (as [`Probe::new`]), or non-finite pixels under [`NonFinite::Error`].
pub fn cut_rows(
    name: &std::path::Path,
    width: usize,
    height: usize,
    luminance: [f64; 3],
    mut pixels: Vec<[f32; 3]>,
    fill: impl FnMut(usize, &mut [[f32; 3]]),
    options: &ExtractOptions,
) -> Result<(LoadedFrame, FrameCut)> {
    let area = width.checked_mul(height).unwrap_or(0);
    pixels.resize(area, [0.0; 3]);
    let mut probe = Probe::new(width, height, pixels)?.with_luminance(luminance);
    let (counts, cut) =
        cut_filled(&mut probe, fill, options).map_err(|NonFinitePixels(count)| {
            Error::NonFinite {
                path: name.to_path_buf(),
                count,
            }
        })?;
    Ok((LoadedFrame { probe, counts }, cut))
}

/// Checks that the options' mode and budget go together, and gives the coherent cut they
/// ask for (of a fixed count or under an error bound, with or without a minimum share);
/// None for per-frame cuts. Fed sanitised frames in order, it cuts them as [`extract`]
/// does.
///
/// # Errors
///
/// Settings that cannot go together (see [`extract`]).
pub fn coherent_cut(options: &ExtractOptions) -> Result<Option<CoherentCut>> {
    check_mode(options)?;
    if options.mode != CutMode::Coherent {
        return Ok(None);
    }
    let cut = match options.budget.max_error {
        Some(max_error) => CoherentCut::adaptive(cut::coherent::CountBudget {
            max_error,
            max_lights: options.budget.max_lights,
        }),
        None => CoherentCut::new(options.cut.lights, options.cut.split)?,
    };
    match options.budget.min_share {
        Some(share) => cut.with_min_share(share).map(Some),
        None => Ok(Some(cut)),
    }
}

/// The most worker threads a run starts: 4 × the cores this process may use
/// (`available_parallelism`, which counts a container's CPU quota). More only add memory
/// and start-up time (4096 threads took 26–37 s for 24 small frames, or failed to start),
/// and the output is the same for any count.
#[must_use]
pub fn most_threads() -> usize {
    4 * std::thread::available_parallelism().map_or(1, usize::from)
}

/// Runs `work` on `threads` threads, 1 to [`most_threads`] (None: rayon's global pool,
/// one per core).
fn in_pool<T: Send>(threads: Option<usize>, work: impl FnOnce() -> T + Send) -> Result<T> {
    match threads {
        None => Ok(work()),
        Some(n) => Ok(rayon::ThreadPoolBuilder::new()
            .num_threads(n.clamp(1, most_threads()))
            .build()
            .map_err(|e| Error::Settings(format!("cannot start {n} threads: {e}")))?
            .install(work)),
    }
}

/// A per-frame cut refined by `k` Lloyd iterations where that lowers its error.
fn refined(probe: &Probe, mut cut: FrameCut, k: usize) -> FrameCut {
    cut.lights = cut::refine::refine_no_worse(probe, std::mem::take(&mut cut.lights), k);
    cut
}

/// Refuses modes and budgets that cannot go together.
fn check_mode(options: &ExtractOptions) -> Result<()> {
    if options.residual.is_some()
        && (options.mode == CutMode::Coherent
            || options.refine > 0
            || options.budget.max_error.is_some()
            || options.budget.min_share.is_some())
    {
        return Err(Error::Settings(
            "--residual takes each frame's compact sources as key lights and leaves the rest              to the residual: it goes with -n (the share a key must reach), not with a              coherent cut, --refine, --max-error or --min-share"
                .into(),
        ));
    }
    if options.mode == CutMode::Coherent && options.refine > 0 {
        return Err(Error::Settings(
            "Lloyd refinement is for per-frame cuts: refined coherent cuts would move each \
             frame's lights on their own"
                .into(),
        ));
    }
    if options.mode == CutMode::Coherent
        && options.budget.max_error.is_some()
        && options.cut.split != cut::Split::Variance
    {
        return Err(Error::Settings(
            "an error bound on the coherent cut needs the variance split: its kept tree gains \
             and loses lights one split or merge at a time, where the median rule's balanced \
             tree would be cut afresh"
                .into(),
        ));
    }
    Ok(())
}

/// The coherent cut of a sequence: frames are cut in frame order on this thread, each
/// following the previous frame's tree (see [`crate::cut::coherent`]), while the pool's
/// other threads decode and table the frames ahead: up to two per thread, within the memory
/// budget together (a frame alone may take all of it). A failed frame is skipped; the next
/// one follows the last frame that was cut.
fn extract_coherent(
    frames: &[FrameSource],
    options: &ExtractOptions,
    mut coherent: CoherentCut,
    progress: Progress,
) -> Vec<Result<FrameRecord, FailedFrame>> {
    let window = 2 * rayon::current_num_threads().max(1) + 1;
    let warm = options.warmup.len();
    let all: Vec<&FrameSource> = options.warmup.iter().chain(frames).collect();
    let split = coherent.split();
    let mut out = Vec::with_capacity(frames.len());
    ahead::in_order(
        all.len(),
        window,
        options.read.max_memory,
        |i| {
            let header = read_header(&all[i].path, &options.read);
            let bytes = header.as_ref().map_or(0, |h| h.memory);
            (header, bytes)
        },
        |i, header: Result<Header>| {
            header.and_then(|h| load_tabled(all[i], h, &options.read, options.nonfinite, split))
        },
        |i, loaded| {
            let record = match loaded {
                Err(e) => Err(FailedFrame::new(all[i], &e)),
                Ok((loaded, tables)) => {
                    let cut = coherent.cut_prepared(&loaded.probe, tables);
                    Ok(frame_record(all[i], &loaded, &cut))
                }
            };
            // A warm-up frame only moves the tree on; one that fails is passed over.
            if i >= warm {
                out.push(record);
                progress();
            }
        },
    );
    out
}

/// Gives every light of a lights file a track id (see [`crate::temporal::track`]).
///
/// # Errors
///
/// A pair of frames with more than `crate::temporal::assign::MAX_PAIRS` pairs of lights
/// within the gate.
pub fn track(file: &mut LightsFile, settings: &MatchSettings) -> Result<()> {
    let frames = file.tracked_frames();
    let lights: Vec<&[crate::cut::Light]> = frames.iter().map(|f| f.lights.as_slice()).collect();
    let (ids, _) = track_ids(&lights, settings)
        .map_err(|e| e.error(frames[e.pair].frame, frames[e.pair + 1].frame))?;
    let tracked: Vec<TrackedFrame> = frames
        .into_iter()
        .zip(ids)
        .map(|(f, tracks)| TrackedFrame { tracks, ..f })
        .collect();
    file.set_tracked_frames(&tracked);
    file.tracking = Some(*settings);
    Ok(())
}

/// Smooths a tracked lights file along its tracks (see [`crate::temporal::smooth`]).
pub fn smooth(file: &mut LightsFile, settings: &SmoothSettings) {
    let frames = file.tracked_frames();
    let totals: Vec<[f64; 3]> = file.frames.iter().map(|f| f.total_rgb).collect();
    let smoothed = crate::temporal::smooth::smooth(&frames, &totals, settings);
    file.set_tracked_frames(&smoothed);
    file.smoothing = Some(*settings);
}

/// Runs `each` on every frame of `file` with its source frame (found in `sources` by frame
/// number), in parallel, in the file's order. Err names the first frame that cannot be had.
fn with_sources<T: Send>(
    file: &LightsFile,
    sources: &[FrameSource],
    read: &ReadOptions,
    nonfinite: NonFinite,
    progress: Progress,
    each: impl Fn(usize, &LoadedFrame) -> T + Sync,
) -> Result<Vec<T>> {
    let by_frame: std::collections::HashMap<i64, &FrameSource> =
        sources.iter().map(|s| (s.frame, s)).collect();
    let wanted: Vec<(usize, i64, Option<&FrameSource>)> = file
        .frames
        .iter()
        .enumerate()
        .map(|(k, f)| (k, f.frame, by_frame.get(&f.frame).copied()))
        .collect();
    let gate = Gate::new(read.max_memory);
    let results: Vec<Result<T>> = wanted
        .par_iter()
        .map(|&(k, frame, src)| {
            let src = src.ok_or_else(|| {
                Error::Sequence(format!(
                    "frame {frame} of the lights file is not among the source frames"
                ))
            })?;
            let header = read_header(&src.path, read)
                .map_err(|e| Error::Sequence(format!("frame {frame}: {e}")))?;
            let _held = gate.reserve(header.memory);
            let loaded = load_with_header(src, header, read, nonfinite)
                .map_err(|e| Error::Sequence(format!("frame {frame}: {e}")))?;
            file.frames[k].check_source(&src.path, &loaded.probe)?;
            let done = each(k, &loaded);
            progress();
            Ok(done)
        })
        .collect();
    results.into_iter().collect()
}

/// The exact lobe values of every frame of `file`, integrating the source frames found in
/// `sources` by frame number, in parallel. Err names the first frame that cannot be had.
///
/// # Errors
///
/// A frame of the file that is not among `sources`, cannot be read, or is of another size
/// than the file's record of it.
pub fn exact_frames(
    file: &LightsFile,
    sources: &[FrameSource],
    read: &ReadOptions,
    nonfinite: NonFinite,
    progress: Progress,
) -> Result<Vec<ExactFrame>> {
    with_sources(file, sources, read, nonfinite, progress, |_, loaded| {
        ExactFrame::of(&loaded.probe)
    })
}

/// Smooths a tracked file's directions along its tracks matched afresh within a wider
/// gate ([`crate::temporal::smooth::seed_directions`]), then gives each frame's lights
/// that frame's own energy nearest each direction ([`crate::temporal::smooth::reintegrate`]),
/// reading the source frames, and tracks the smoothed lights under the file's matching;
/// returns the frames' exact values for the measures. The file is changed only when every
/// frame could be read.
///
/// # Errors
///
/// As [`exact_frames`]; the file is then unchanged.
pub fn smooth_with_frames(
    file: &mut LightsFile,
    settings: &SmoothSettings,
    sources: &[FrameSource],
    read: &ReadOptions,
    nonfinite: NonFinite,
    progress: Progress,
) -> Result<Vec<ExactFrame>> {
    let frames = file.tracked_frames();
    let matching = file.tracking.unwrap_or_default();
    let directions = crate::temporal::smooth::seed_directions(&frames, settings, &matching)
        .map_err(|e| e.error(frames[e.pair].frame, frames[e.pair + 1].frame))?;
    let done = with_sources(file, sources, read, nonfinite, progress, |k, loaded| {
        let lights =
            crate::temporal::smooth::reintegrate(&loaded.probe, &frames[k].lights, &directions[k]);
        (lights, ExactFrame::of(&loaded.probe))
    })?;
    let (lights, exact): (Vec<_>, Vec<_>) = done.into_iter().unzip();
    let smoothed = crate::temporal::smooth::tracked_afresh(&frames, lights, &matching)
        .map_err(|e| e.error(frames[e.pair].frame, frames[e.pair + 1].frame))?;
    file.set_tracked_frames(&smoothed);
    file.tracking = Some(matching);
    file.smoothing = Some(*settings);
    Ok(exact)
}
