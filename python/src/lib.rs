//! probecut for Python: numpy frames in, lights out. A thin layer over the library: every
//! cut, read and measure is the library's own, so results are the command line's, byte for
//! byte. Arrays become frames here, library errors become Python exceptions, and the GIL
//! is released while frames are read and cut.

use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArray};
use numpy::{PyArrayDyn, PyUntypedArrayMethods};
use probecut::cut::adaptive::Budget;
use probecut::io::frame::{read_frame as read_lat_long, ReadOptions};
use probecut::io::lights_file::{FrameRecord, LightsFile as File};
use probecut::io::output::OutputFormat;
use probecut::io::sequence::{self, FrameSet, FrameSource};
use probecut::io::usda::UsdOptions;
use probecut::pipeline::{self, CutMode, ExtractOptions, LoadedFrame};
use probecut::probe::{NonFinite, NonFinitePixels, Probe};
use probecut::temporal::track::MatchSettings;
use probecut::{CutSettings, Placement, Split};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

create_exception!(
    _probecut,
    Error,
    PyException,
    "Every error probecut raises: the library's message, naming the file, frame and cause."
);
create_exception!(
    _probecut,
    InputError,
    Error,
    "Bad input: a file or array that cannot be read or cut (missing, corrupt, the wrong \
     shape or dtype, NaN pixels, not lat-long)."
);
create_exception!(
    _probecut,
    UnsupportedError,
    InputError,
    "A file probecut does not read (not OpenEXR or Radiance .hdr, a cube map)."
);
create_exception!(
    _probecut,
    BudgetError,
    Error,
    "A limit was reached: more pixels than max_pixels, more memory than max_memory, memory \
     that could not be allocated, or frames too crowded to track within the gate."
);
create_exception!(
    _probecut,
    SettingsError,
    Error,
    "Settings that are out of range or cannot go together."
);
create_exception!(
    _probecut,
    OutputError,
    Error,
    "An output that cannot be written."
);

/// The Python exception of a library error, with the library's message.
fn raise(e: probecut::Error) -> PyErr {
    use probecut::Error as E;
    let message = e.to_string();
    match e {
        E::UnknownFormat { .. } | E::CubeMap { .. } => UnsupportedError::new_err(message),
        E::TooLarge { .. } | E::OverBudget { .. } | E::Allocation { .. } | E::Crowded { .. } => {
            BudgetError::new_err(message)
        }
        E::Settings(_) => SettingsError::new_err(message),
        E::Write { .. } | E::Output { .. } => OutputError::new_err(message),
        _ => InputError::new_err(message),
    }
}

fn settings_error(message: String) -> PyErr {
    SettingsError::new_err(message)
}

/// A library enum from its name as the lights file writes it (`"variance"`, `"centroid"`,
/// `"mirrorball"`), so that the names are the library's own.
fn named<T: serde::de::DeserializeOwned>(what: &str, name: &str, known: &str) -> PyResult<T> {
    serde_json::from_value(serde_json::Value::String(name.to_owned()))
        .map_err(|_| settings_error(format!("{what} {name:?}: give one of {known}")))
}

fn split_named(name: &str) -> PyResult<Split> {
    named("split", name, "\"variance\", \"median\"")
}

fn nonfinite_named(name: &str) -> PyResult<NonFinite> {
    match name {
        "error" => Ok(NonFinite::Error),
        "zero" => Ok(NonFinite::Zero),
        other => Err(settings_error(format!(
            "nonfinite {other:?}: give \"error\" (refuse the frame) or \"zero\" (count as black)"
        ))),
    }
}

/// Luminance weights as `--luminance-weights` takes them: finite, ≥ 0, a positive sum,
/// scaled as the library scales them ([`probecut::colour::normalised_weights`]).
fn weights(w: Option<[f64; 3]>) -> PyResult<Option<[f64; 3]>> {
    w.map(|w| {
        probecut::colour::normalised_weights(w).ok_or_else(|| {
            settings_error(format!(
                "luminance {w:?}: give three numbers ≥ 0 with a positive sum (Y = w·rgb)"
            ))
        })
    })
    .transpose()
}

/// How a frame given from Python is named in messages.
const ARRAY: &str = "<array>";

/// A frame's pixels as given from Python: a C-ordered float32 array, read in place, or
/// any other float array converted to RGB.
enum ArrayPixels<'py> {
    /// Samples in pixel order, `channels` (3 or 4) to a pixel.
    Flat {
        array: PyReadonlyArrayDyn<'py, f32>,
        channels: usize,
    },
    Converted(Vec<[f32; 3]>),
}

/// A lat-long frame from an H×W×3 or H×W×4 float16/float32/float64 array (alpha is
/// dropped): its width, height and pixels. Shapes, dtypes and sizes that are not a
/// lat-long frame are refused with the library's messages.
fn array_pixels<'py>(array: &Bound<'py, PyAny>) -> PyResult<(usize, usize, ArrayPixels<'py>)> {
    let untyped = array.cast::<PyUntypedArray>().map_err(|_| {
        InputError::new_err(format!(
            "{ARRAY}: a frame is a numpy array of shape (height, width, 3 or 4), not a {}",
            array
                .get_type()
                .name()
                .map_or_else(|_| "?".into(), |n| n.to_string())
        ))
    })?;
    let shape = untyped.shape().to_vec();
    let dtype = untyped.dtype().to_string();
    let (h, w, c) = match shape[..] {
        [h, w, c] if c == 3 || c == 4 => (h, w, c),
        _ => {
            return Err(InputError::new_err(format!(
                "{ARRAY}: shape {shape:?}: a frame is (height, width, 3) RGB or (height, \
                 width, 4) RGBA"
            )))
        }
    };
    if h == 0 || w != 2 * h {
        return Err(raise(probecut::Error::NotLatLong {
            path: ARRAY.into(),
            width: w,
            height: h,
        }));
    }
    let pixels = if let Ok(a) = array.extract::<PyReadonlyArrayDyn<'py, f32>>() {
        // `as_slice` also takes Fortran order, whose memory is not in pixel order.
        if untyped.is_c_contiguous() && a.as_slice().is_ok() {
            ArrayPixels::Flat {
                array: a,
                channels: c,
            }
        } else {
            ArrayPixels::Converted(pixels(&a.as_array(), |v: f32| v))
        }
    } else if let Ok(a) = array.extract::<PyReadonlyArrayDyn<'py, f64>>() {
        ArrayPixels::Converted(pixels(&a.as_array(), |v: f64| v as f32))
    } else if let Ok(a) = array.extract::<PyReadonlyArrayDyn<'py, half::f16>>() {
        ArrayPixels::Converted(pixels(&a.as_array(), half::f16::to_f32))
    } else {
        return Err(InputError::new_err(format!(
            "{ARRAY}: dtype {dtype}: a frame is float16, float32 or float64 radiance"
        )));
    };
    Ok((w, h, pixels))
}

/// A lat-long frame from an array (see [`array_pixels`]), copied into a frame of its own
/// (the caller's array is left as it is).
fn frame_of(array: &Bound<'_, PyAny>, luminance: Option<[f64; 3]>) -> PyResult<Probe> {
    let (w, h, pixels) = array_pixels(array)?;
    let rgb = match pixels {
        ArrayPixels::Converted(rgb) => rgb,
        ArrayPixels::Flat { array, channels } => array
            .as_slice()
            .map_err(|e| InputError::new_err(format!("{ARRAY}: {e}")))?
            .chunks_exact(channels)
            .map(|p| [p[0], p[1], p[2]])
            .collect(),
    };
    let probe = Probe::new(w, h, rgb).map_err(raise)?;
    Ok(match luminance {
        Some(l) => probe.with_luminance(l),
        None => probe,
    })
}

thread_local! {
    /// Each thread's memory for the frames it cuts from arrays, kept from call to call:
    /// a 2K frame is 25 MB, and allocating it afresh costs page faults on every call.
    static PIXELS: std::cell::RefCell<Vec<[f32; 3]>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// The RGB of every pixel of an H×W×C array in row order, whatever its strides.
fn pixels<T: Copy>(a: &numpy::ndarray::ArrayViewD<'_, T>, f: impl Fn(T) -> f32) -> Vec<[f32; 3]> {
    let (h, w) = (a.shape()[0], a.shape()[1]);
    let mut out = Vec::with_capacity(h * w);
    for y in 0..h {
        for x in 0..w {
            out.push([f(a[[y, x, 0]]), f(a[[y, x, 1]]), f(a[[y, x, 2]])]);
        }
    }
    out
}

/// Reading options from Python's arguments.
fn read_options(
    mapping: Option<&str>,
    layer: Option<String>,
    yaw: f64,
    luminance: Option<[f64; 3]>,
) -> PyResult<ReadOptions> {
    if !yaw.is_finite() {
        return Err(settings_error(format!(
            "yaw {yaw}: give a finite angle in degrees"
        )));
    }
    let mapping = mapping
        .map(|m| named("mapping", m, "\"latlong\", \"angular\", \"mirrorball\""))
        .transpose()?;
    Ok(ReadOptions {
        layer,
        mapping,
        yaw_degrees: yaw,
        weights: weights(luminance)?.map_or(
            probecut::colour::Weights::FromFile,
            probecut::colour::Weights::Fixed,
        ),
        ..ReadOptions::default()
    })
}

/// Reads a light-probe file (OpenEXR or Radiance .hdr) as the lat-long frame probecut
/// cuts: an H×W×3 float32 array of radiance, H = W / 2, in OpenEXR's lat-long convention.
/// Angular maps and mirror balls (by the file's envmap attribute, or `mapping`) are
/// resampled to lat-long; `yaw` turns the probe about +Y (degrees). Pixels are as
/// decoded: negatives and NaNs are left for `cut` to deal with.
///
/// >>> frame = probecut.read_frame("sequences/probes/sunrise.exr")
/// >>> frame.shape, frame.dtype
/// ((512, 1024, 3), dtype('float32'))
#[pyfunction]
#[pyo3(signature = (path, mapping=None, layer=None, yaw=0.0))]
fn read_frame<'py>(
    py: Python<'py>,
    path: PathBuf,
    mapping: Option<&str>,
    layer: Option<String>,
    yaw: f64,
) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
    let options = read_options(mapping, layer, yaw, None)?;
    let probe = py
        .detach(|| read_lat_long(&path, &options))
        .map_err(raise)?;
    let (w, h) = (probe.width(), probe.height());
    let flat = probe.into_rgb().into_flattened();
    PyArray1::from_vec(py, flat)
        .reshape(vec![h, w, 3])
        .map(|a| a.to_dyn().clone())
}

/// The luminance weights probecut's cut decides by for a file: from its chromaticities
/// (OpenEXR), else the paper's Rec. 709 weights (0.2125, 0.7154, 0.0721). Give them to
/// `cut(..., luminance=...)` with the array `read_frame` returns to cut it as the file.
#[pyfunction]
fn luminance_of(py: Python<'_>, path: PathBuf) -> PyResult<(f64, f64, f64)> {
    let options = ReadOptions::default();
    let header = py
        .detach(|| probecut::io::frame::read_header(&path, &options))
        .map_err(raise)?;
    let [r, g, b] = header.luminance();
    Ok((r, g, b))
}

/// How one cut is made, from Python's arguments.
#[allow(clippy::too_many_arguments)]
fn cut_options(
    lights: usize,
    split: &str,
    place: &str,
    refine: usize,
    max_error: Option<f64>,
    max_lights: usize,
    min_share: Option<f64>,
    nonfinite: &str,
    threads: Option<usize>,
) -> PyResult<ExtractOptions> {
    let split = split_named(split)?;
    let placement: Placement = named("place", place, "\"centroid\", \"center\"")?;
    if threads == Some(0) {
        return Err(settings_error(
            "threads 0: give at least 1, or None for one per core".into(),
        ));
    }
    Ok(ExtractOptions {
        cut: CutSettings::new(lights, placement, split).map_err(raise)?,
        refine,
        nonfinite: nonfinite_named(nonfinite)?,
        threads,
        budget: Budget::new(max_error, max_lights, min_share).map_err(raise)?,
        ..ExtractOptions::default()
    })
}

/// One frame's lights, with what the cut saw of the frame.
///
/// Per light (numpy arrays, one row per light): `direction` (N×3 unit vectors towards the
/// lights), `rgb` (N×3, Σ L·dΩ over each region), `uv` (N×2 lat-long positions),
/// `region` (N×4 pixel rectangles x0, y0, x1, y1, half-open), `spread_degrees` (N) and,
/// once tracked, `track` (N). Per frame: `frame`, `file`, `width`, `height`,
/// `total_rgb`, `negative_pixels`, `nonfinite_pixels`, `energetic_pixels`,
/// `zero_energy`, `error_estimate`, `luminance`.
#[pyclass(frozen, module = "probecut")]
struct Lights {
    record: FrameRecord,
    #[pyo3(get)]
    frame: i64,
    #[pyo3(get)]
    file: String,
    #[pyo3(get)]
    width: usize,
    #[pyo3(get)]
    height: usize,
    /// ∫ L dΩ of the frame per channel (the lights' Σ rgb).
    #[pyo3(get)]
    total_rgb: (f64, f64, f64),
    #[pyo3(get)]
    negative_pixels: u64,
    #[pyo3(get)]
    nonfinite_pixels: u64,
    #[pyo3(get)]
    energetic_pixels: u64,
    #[pyo3(get)]
    zero_energy: bool,
    /// With `max_error`: the estimated diffuse RMS error of these lights (a fraction).
    #[pyo3(get)]
    error_estimate: Option<f64>,
    /// The weights of Y = w·rgb the cut decided by.
    #[pyo3(get)]
    luminance: (f64, f64, f64),
}

impl Lights {
    /// The Python view of a frame's record.
    fn of(record: FrameRecord) -> Self {
        let triple = |[a, b, c]: [f64; 3]| (a, b, c);
        Lights {
            frame: record.frame,
            file: record.file.clone(),
            width: record.width,
            height: record.height,
            total_rgb: triple(record.total_rgb),
            negative_pixels: record.negative_pixels,
            nonfinite_pixels: record.nonfinite_pixels,
            energetic_pixels: record.energetic_pixels,
            zero_energy: record.zero_energy,
            error_estimate: record.error_estimate,
            luminance: triple(record.luminance),
            record,
        }
    }
}

#[pymethods]
impl Lights {
    fn __len__(&self) -> usize {
        self.record.lights.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "<probecut.Lights: frame {}, {} lights, {}×{}>",
            self.record.frame,
            self.record.lights.len(),
            self.record.width,
            self.record.height
        )
    }

    #[getter]
    fn direction<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows(py, self.record.lights.iter().map(|l| l.direction.to_vec()))
    }

    #[getter]
    fn rgb<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows(py, self.record.lights.iter().map(|l| l.rgb.to_vec()))
    }

    #[getter]
    fn uv<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows(py, self.record.lights.iter().map(|l| l.uv.to_vec()))
    }

    #[getter]
    fn region<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i64>>> {
        rows(
            py,
            self.record.lights.iter().map(|l| {
                let r = l.region;
                [r.x0, r.y0, r.x1, r.y1].iter().map(|&v| v as i64).collect()
            }),
        )
    }

    #[getter]
    fn spread_degrees<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let (w, h) = (self.record.width, self.record.height);
        self.record
            .lights
            .iter()
            .map(|l| l.spread_degrees_in(w, h))
            .collect::<Vec<f64>>()
            .into_pyarray(py)
    }

    /// Track ids, once the lights are tracked (`probecut.track`); None before.
    #[getter]
    fn track<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<u64>>> {
        let ids: Option<Vec<u64>> = self.record.lights.iter().map(|l| l.track).collect();
        ids.filter(|ids| !ids.is_empty())
            .map(|ids| ids.into_pyarray(py))
    }

    /// This frame's record as the lights file writes it (pretty JSON).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.record)
            .map_err(|e| OutputError::new_err(format!("cannot write the lights as JSON: {e}")))
    }
}

/// An N×k numpy array from N rows of k values (k = 0 rows give a 0×k array).
fn rows<'py, T: numpy::Element + Copy>(
    py: Python<'py>,
    rows: impl Iterator<Item = Vec<T>>,
) -> PyResult<Bound<'py, PyArray2<T>>> {
    let rows: Vec<Vec<T>> = rows.collect();
    if rows.is_empty() {
        return PyArray1::<T>::from_vec(py, Vec::new()).reshape([0, 0]);
    }
    PyArray2::from_vec2(py, &rows).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The record of a frame cut from an array (frame 0 of `<array>` unless named).
fn array_record(frame: i64, loaded: &LoadedFrame, cut: &probecut::FrameCut) -> FrameRecord {
    let source = FrameSource {
        frame,
        path: ARRAY.into(),
    };
    pipeline::frame_record(&source, loaded, cut)
}

/// The error of an array refused for its NaN or infinite pixels.
fn nonfinite_error(NonFinitePixels(count): NonFinitePixels) -> PyErr {
    raise(probecut::Error::NonFinite {
        path: ARRAY.into(),
        count,
    })
}

/// Cuts one lat-long frame (an H×W×3 or H×W×4 array, W = 2H) into lights, as
/// `probecut extract` cuts a single frame: negative samples count as zero, NaN and
/// infinite ones are refused (`nonfinite="error"`) or count as zero (`"zero"`).
///
/// `split`: "variance" (the default, more accurate) or "median" (Debevec's). `refine`:
/// up to that many Lloyd iterations, kept where they lower the error. `max_error`: the
/// fewest lights whose diffuse RMS error is at most this fraction (`lights` is then
/// ignored; at most `max_lights`). `min_share`: lights holding less than this share of
/// the energy merge into their nearest neighbour. `luminance`: the weights of Y = w·rgb
/// that decide the cut (default the paper's; see `luminance_of`). The GIL is released
/// while the frame is cut.
///
/// >>> lights = probecut.cut(frame, lights=16)
/// >>> len(lights), lights.direction.shape
/// (16, (16, 3))
#[pyfunction]
#[pyo3(signature = (frame, lights=64, split="variance", refine=0, max_error=None,
    min_share=None, luminance=None, *, max_lights=1024, place="centroid",
    nonfinite="error", frame_number=0))]
#[allow(clippy::too_many_arguments)]
fn cut(
    py: Python<'_>,
    frame: &Bound<'_, PyAny>,
    lights: usize,
    split: &str,
    refine: usize,
    max_error: Option<f64>,
    min_share: Option<f64>,
    luminance: Option<[f64; 3]>,
    max_lights: usize,
    place: &str,
    nonfinite: &str,
    frame_number: i64,
) -> PyResult<Lights> {
    let options = cut_options(
        lights, split, place, refine, max_error, max_lights, min_share, nonfinite, None,
    )?;
    let luminance = weights(luminance)?.unwrap_or(probecut::probe::LUMINANCE);
    let (w, h, mut pixels) = array_pixels(frame)?;
    // A converted frame is already the frame's memory; a float32 array's rows are copied
    // in, then sanitised and tabled while in cache.
    let (converted, flat) = match &mut pixels {
        ArrayPixels::Converted(rgb) => (Some(std::mem::take(rgb)), None),
        ArrayPixels::Flat { array, channels } => (
            None,
            Some((
                array
                    .as_slice()
                    .map_err(|e| InputError::new_err(format!("{ARRAY}: {e}")))?,
                *channels,
            )),
        ),
    };
    let fill = |y: usize, row: &mut [[f32; 3]]| match flat {
        Some((samples, 3)) => row
            .as_flattened_mut()
            .copy_from_slice(&samples[3 * w * y..3 * w * (y + 1)]),
        Some((samples, c)) => {
            for (p, s) in row.iter_mut().zip(samples[c * w * y..].chunks_exact(c)) {
                *p = [s[0], s[1], s[2]];
            }
        }
        None => {}
    };
    let name = std::path::Path::new(ARRAY);
    let (loaded, cut) = py
        .detach(|| {
            let memory = converted.unwrap_or_else(|| PIXELS.with_borrow_mut(std::mem::take));
            pipeline::cut_rows(name, w, h, luminance, memory, fill, &options)
        })
        .map_err(raise)?;
    let record = array_record(frame_number, &loaded, &cut);
    PIXELS.with_borrow_mut(|memory| *memory = loaded.probe.into_rgb());
    Ok(Lights::of(record))
}

/// The temporally coherent cut of a sequence, fed its frames in order: each frame is cut
/// with the previous frame's tree, so lights move and change continuously with the
/// lighting. The same state machine as `probecut extract`'s default for a sequence, with
/// the same results.
///
/// One per shot: a cut shared by two threads takes their frames one at a time, in
/// whichever order they come.
///
/// >>> coherent = probecut.CoherentCut(lights=64)
/// >>> tracks = [coherent.cut(f) for f in frames]
#[pyclass(frozen, module = "probecut")]
struct CoherentCut {
    state: std::sync::Mutex<Coherent>,
    nonfinite: NonFinite,
}

/// The coherent cut's history, and how many frames it has cut.
struct Coherent {
    cut: probecut::CoherentCut,
    frames: i64,
}

#[pymethods]
impl CoherentCut {
    #[new]
    #[pyo3(signature = (lights=64, split="variance", max_error=None, min_share=None, *,
        max_lights=1024, nonfinite="error"))]
    fn new(
        lights: usize,
        split: &str,
        max_error: Option<f64>,
        min_share: Option<f64>,
        max_lights: usize,
        nonfinite: &str,
    ) -> PyResult<Self> {
        let mut options = cut_options(
            lights, split, "centroid", 0, max_error, max_lights, min_share, nonfinite, None,
        )?;
        options.mode = CutMode::Coherent;
        let cut = pipeline::coherent_cut(&options)
            .map_err(raise)?
            .ok_or_else(|| settings_error("the coherent cut could not be made".into()))?;
        Ok(CoherentCut {
            state: std::sync::Mutex::new(Coherent { cut, frames: 0 }),
            nonfinite: options.nonfinite,
        })
    }

    /// Cuts the next frame of the shot (an array as `probecut.cut` takes) and keeps its
    /// tree for the next. `frame_number` defaults to the count of frames cut so far.
    #[pyo3(signature = (frame, luminance=None, frame_number=None))]
    fn cut(
        &self,
        py: Python<'_>,
        frame: &Bound<'_, PyAny>,
        luminance: Option<[f64; 3]>,
        frame_number: Option<i64>,
    ) -> PyResult<Lights> {
        let mut probe = frame_of(frame, weights(luminance)?)?;
        let counts = probe.sanitize(self.nonfinite).map_err(nonfinite_error)?;
        let (cut, number, probe) = py.detach(move || {
            let mut state = self
                .state
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            let cut = state.cut.cut(&probe);
            let number = frame_number.unwrap_or(state.frames);
            state.frames += 1;
            (cut, number, probe)
        });
        Ok(Lights::of(array_record(
            number,
            &LoadedFrame { probe, counts },
            &cut,
        )))
    }

    fn __repr__(&self) -> String {
        let state = self
            .state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        format!(
            "<probecut.CoherentCut: {:?} split, {} frames cut>",
            state.cut.split(),
            state.frames
        )
        .to_lowercase()
    }
}

/// A lights file: the lights of every frame of a run, how they were made, and the
/// frames that failed or were missing. `to_json()` is the file `probecut extract -o
/// lights.json` writes, byte for byte.
#[pyclass(frozen, module = "probecut")]
struct LightsFile {
    file: File,
}

/// A Python object from JSON (dicts, lists, floats, ints, strings, None).
fn py_of(py: Python<'_>, v: &serde_json::Value) -> PyResult<Py<PyAny>> {
    use serde_json::Value as V;
    Ok(match v {
        V::Null => py.None(),
        V::Bool(b) => b.into_pyobject(py)?.to_owned().into_any().unbind(),
        V::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_pyobject(py)?.into_any().unbind(),
            (None, Some(u)) => u.into_pyobject(py)?.into_any().unbind(),
            _ => n
                .as_f64()
                .unwrap_or(f64::NAN)
                .into_pyobject(py)?
                .into_any()
                .unbind(),
        },
        V::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        V::Array(a) => {
            let list = PyList::empty(py);
            for x in a {
                list.append(py_of(py, x)?)?;
            }
            list.into_any().unbind()
        }
        V::Object(o) => {
            let dict = PyDict::new(py);
            for (k, x) in o {
                dict.set_item(k, py_of(py, x)?)?;
            }
            dict.into_any().unbind()
        }
    })
}

fn to_py(py: Python<'_>, value: &impl serde::Serialize) -> PyResult<Py<PyAny>> {
    let v = serde_json::to_value(value)
        .map_err(|e| OutputError::new_err(format!("cannot convert to Python: {e}")))?;
    py_of(py, &v)
}

fn written(
    what: &str,
    write: impl FnOnce(&mut Vec<u8>) -> std::io::Result<()>,
) -> PyResult<String> {
    let mut out = Vec::new();
    write(&mut out).map_err(|e| OutputError::new_err(format!("cannot write {what}: {e}")))?;
    String::from_utf8(out).map_err(|e| OutputError::new_err(format!("cannot write {what}: {e}")))
}

#[pymethods]
impl LightsFile {
    fn __len__(&self) -> usize {
        self.file.frames.len()
    }

    fn __repr__(&self) -> String {
        let (least, most) = self.file.light_counts();
        format!(
            "<probecut.LightsFile: {} frames ({} failed), {least}–{most} lights a frame{}>",
            self.file.frames.len(),
            self.file.failed.len(),
            if self.file.is_tracked() {
                ", tracked"
            } else {
                ""
            }
        )
    }

    /// Every frame's lights, in frame order.
    #[getter]
    fn frames(&self) -> Vec<Lights> {
        self.file
            .frames
            .iter()
            .map(|f| Lights::of(f.clone()))
            .collect()
    }

    /// Frames that could not be cut: dicts of `frame`, `file` and `error`.
    #[getter]
    fn failed(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py(py, &self.file.failed)
    }

    /// Frames a frame list named that have no file: a dict of `count` and the `first` few.
    #[getter]
    fn missing(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py(py, &self.file.missing)
    }

    /// How the lights were made (the file's `settings`), as a dict.
    #[getter]
    fn settings(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py(py, &self.file.settings)
    }

    /// Whether every light has a track id.
    #[getter]
    fn tracked(&self) -> bool {
        self.file.is_tracked()
    }

    /// The file as `probecut extract -o lights.json` writes it.
    fn to_json(&self) -> PyResult<String> {
        written("the lights file as JSON", |out| self.file.write_json(out))
    }

    /// One CSV row per light, as `-o lights.csv` writes.
    fn to_csv(&self) -> PyResult<String> {
        written("the lights file as CSV", |out| self.file.write_csv(out))
    }

    /// A USD text layer, as `-o lights.usda` writes: one UsdLux DistantLight per track
    /// (a file of several frames must be tracked: see `probecut.track`).
    #[pyo3(signature = (fps=24.0))]
    fn to_usda(&self, fps: f64) -> PyResult<String> {
        if !(fps > 0.0 && fps.is_finite()) {
            return Err(settings_error(format!("fps {fps}: give a rate above 0")));
        }
        written("the lights as USD", |out| {
            probecut::io::usda::write_usda(&self.file, &UsdOptions { fps }, out)
        })
    }

    /// Writes the file atomically, in the format its extension names (.json, .csv,
    /// .usda).
    #[pyo3(signature = (path, fps=24.0))]
    fn save(&self, py: Python<'_>, path: PathBuf, fps: f64) -> PyResult<()> {
        let format = OutputFormat::from_extension(&path, UsdOptions { fps })
            .map_err(raise)?
            .unwrap_or(OutputFormat::Json);
        py.detach(|| self.file.save(Some(&path), format))
            .map_err(raise)
    }
}

/// Reads a lights file (JSON) written by `probecut extract`, `track`, `smooth` or `merge`.
#[pyfunction]
fn load(py: Python<'_>, path: PathBuf) -> PyResult<LightsFile> {
    let file = py.detach(|| File::load(&path)).map_err(raise)?;
    Ok(LightsFile { file })
}

/// The frames a pattern ("probe.####.exr", "probe.%04d.exr"), a directory, or a list of
/// files names, within an optional frame list ("1001-1048x2,1100").
fn inputs_of(inputs: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    if let Ok(one) = inputs.extract::<PathBuf>() {
        return Ok(vec![one.to_string_lossy().into_owned()]);
    }
    let many: Vec<PathBuf> = inputs.extract().map_err(|_| {
        InputError::new_err("give a pattern, a directory, a file, or a list of files".to_string())
    })?;
    Ok(many
        .into_iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect())
}

/// Cuts every frame of a sequence on the library's thread pool (`threads`, default one
/// per core), as `probecut extract` does, and returns the lights file. A sequence (more
/// than one frame, a `frames` list, or a `warmup`) is cut coherently unless
/// `coherent=False`; a single frame on its own. Frames that fail are listed in
/// `.failed`, not raised; a run where no frame could be cut raises.
///
/// >>> shot = probecut.extract("sequences/sun/sun.####.exr", lights=64)
/// >>> shot.to_json() == open("lights.json").read()   # the CLI's file
#[pyfunction]
#[pyo3(signature = (inputs, frames=None, *, lights=64, split="variance", place="centroid",
    refine=0, max_error=None, max_lights=1024, min_share=None, coherent=None, warmup=0,
    mapping=None, layer=None, yaw=0.0, luminance=None, nonfinite="error",
    max_pixels=1u64 << 28, max_memory=None, threads=None, track=false))]
#[allow(clippy::too_many_arguments)]
fn extract(
    py: Python<'_>,
    inputs: &Bound<'_, PyAny>,
    frames: Option<&str>,
    lights: usize,
    split: &str,
    place: &str,
    refine: usize,
    max_error: Option<f64>,
    max_lights: usize,
    min_share: Option<f64>,
    coherent: Option<bool>,
    warmup: usize,
    mapping: Option<&str>,
    layer: Option<String>,
    yaw: f64,
    luminance: Option<[f64; 3]>,
    nonfinite: &str,
    max_pixels: u64,
    max_memory: Option<u64>,
    threads: Option<usize>,
    track: bool,
) -> PyResult<LightsFile> {
    let inputs = inputs_of(inputs)?;
    let mut options = cut_options(
        lights, split, place, refine, max_error, max_lights, min_share, nonfinite, threads,
    )?;
    let read = read_options(mapping, layer, yaw, luminance)?;
    options.read = ReadOptions {
        max_pixels,
        max_memory: max_memory.unwrap_or(read.max_memory),
        ..read
    };
    let mut notes = Vec::new();
    let file = py.detach(|| -> probecut::Result<File> {
        let range = frames.map(FrameSet::parse).transpose()?;
        let resolved = sequence::resolve(&inputs, range.as_ref())?;
        let sources = resolved.frames;
        if range.is_none() {
            let gaps = sequence::gaps(&sources);
            if !gaps.is_empty() {
                notes.push(format!(
                    "the sequence has gaps: {gaps} (give frames= to count them as missing)"
                ));
            }
        }
        if let Some(first) = sources.first() {
            options.warmup = sequence::warmup_frames(&inputs, first.frame, warmup);
            if warmup > 0 && options.warmup.is_empty() {
                notes.push(format!(
                    "warmup={warmup}: no frame before {} among the inputs (give a pattern or \
                     a directory, not files); cutting cold",
                    first.frame
                ));
            }
        }
        options.mode = match coherent {
            Some(true) => CutMode::Coherent,
            Some(false) => CutMode::PerFrame,
            None => CutMode::default_for(
                sources.len(),
                range.is_some(),
                warmup,
                options.refine,
                false,
            ),
        };
        if warmup > 0 && options.mode == CutMode::PerFrame {
            notes.push("warmup has no effect on per-frame cuts (they carry no state)".into());
        }
        let mut file = pipeline::extract(&sources, &options, &pipeline::quietly)?;
        file.missing = resolved.missing;
        if let Some(bound) = max_error {
            let missed = file.over_error(bound).len();
            if missed > 0 {
                notes.push(format!(
                    "{missed} of {} frames miss max_error={bound} (at most {max_lights} \
                     lights); each frame's error_estimate holds its figure",
                    file.frames.len()
                ));
            }
        }
        if track && !file.frames.is_empty() {
            pipeline::track(&mut file, &MatchSettings::default())?;
        }
        Ok(file)
    });
    let file = file.map_err(raise)?;
    if file.frames.is_empty() {
        return Err(nothing_cut(&file));
    }
    warn(py, &notes)?;
    Ok(LightsFile { file })
}

/// Says each note as a Python `UserWarning` (what the command line says on stderr).
fn warn(py: Python<'_>, notes: &[String]) -> PyResult<()> {
    let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
    for note in notes {
        let text = std::ffi::CString::new(note.replace('\0', " "))
            .map_err(|e| OutputError::new_err(e.to_string()))?;
        PyErr::warn(py, &category, &text, 2)?;
    }
    Ok(())
}

/// The error of a run where no frame could be cut: the first failure's, raised as a
/// budget error when a limit refused it.
fn nothing_cut(file: &File) -> PyErr {
    use probecut::Remedy;
    let Some(first) = file.failed.first() else {
        return InputError::new_err("no frame could be cut: the inputs name no frame");
    };
    let message = format!(
        "no frame could be cut ({} failed); the first: {}",
        file.failed.len(),
        first.error
    );
    let limit = matches!(
        first.remedy,
        Some(Remedy::PixelLimit | Remedy::MemoryBudget)
    );
    if limit || first.allocation {
        BudgetError::new_err(message)
    } else {
        InputError::new_err(message)
    }
}

/// Gives every light of a lights file a track id (the optimal matching of consecutive
/// frames' lights, as `probecut track`): a light may move at most `gate` degrees between
/// frames (None: the lights' mean spacing); `energy_weight` weighs the change of energy
/// against the move.
#[pyfunction]
#[pyo3(signature = (lights_file, gate=None, energy_weight=0.25))]
fn track(
    py: Python<'_>,
    lights_file: &LightsFile,
    gate: Option<f64>,
    energy_weight: f64,
) -> PyResult<LightsFile> {
    let settings = MatchSettings::new(gate, energy_weight).map_err(raise)?;
    let mut file = lights_file.file.clone();
    py.detach(|| pipeline::track(&mut file, &settings))
        .map_err(raise)?;
    Ok(LightsFile { file })
}

/// The stability report of a lights file as a dict (what `probecut report` writes to
/// report.json): jitter, flicker and churn per frame pair, their summary, the brightest
/// tracks over time and the energy hand-overs. With `frames` (the source frames: a
/// pattern, directory or files) the lights are also measured against exact integration of
/// each frame, read as the file records they were cut. An untracked file is tracked with
/// the default matching.
#[pyfunction]
#[pyo3(signature = (lights_file, frames=None, *, nonfinite="error", name="<lights>"))]
fn report(
    py: Python<'_>,
    lights_file: &LightsFile,
    frames: Option<&Bound<'_, PyAny>>,
    nonfinite: &str,
    name: &str,
) -> PyResult<Py<PyAny>> {
    let nonfinite = nonfinite_named(nonfinite)?;
    let sources = frames.map(inputs_of).transpose()?;
    let mut file = lights_file.file.clone();
    let report = py.detach(move || -> probecut::Result<probecut::report::Report> {
        if !file.is_tracked() {
            pipeline::track(&mut file, &MatchSettings::default())?;
        }
        let exact = match sources {
            None => None,
            Some(inputs) => {
                let found = sequence::resolve(&inputs, None)?.frames;
                let read = file.read_options(ReadOptions::default());
                Some(pipeline::exact_frames(
                    &file,
                    &found,
                    &read,
                    nonfinite,
                    &pipeline::quietly,
                )?)
            }
        };
        let tracked = file.tracked_frames();
        let measures = probecut::measure::flicker::measure(&tracked, exact.as_deref());
        Ok(probecut::report::Report::new(
            name,
            &file.settings,
            exact.is_some(),
            measures,
            probecut::report::timelines(&tracked),
        ))
    });
    to_py(py, &report.map_err(raise)?)
}

/// The native module; `probecut/__init__.py` re-exports it.
#[pymodule]
fn _probecut(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("UnsupportedError", py.get_type::<UnsupportedError>())?;
    m.add("BudgetError", py.get_type::<BudgetError>())?;
    m.add("SettingsError", py.get_type::<SettingsError>())?;
    m.add("OutputError", py.get_type::<OutputError>())?;
    m.add_class::<Lights>()?;
    m.add_class::<LightsFile>()?;
    m.add_class::<CoherentCut>()?;
    m.add_function(wrap_pyfunction!(read_frame, m)?)?;
    m.add_function(wrap_pyfunction!(luminance_of, m)?)?;
    m.add_function(wrap_pyfunction!(cut, m)?)?;
    m.add_function(wrap_pyfunction!(extract, m)?)?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(track, m)?)?;
    m.add_function(wrap_pyfunction!(report, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
