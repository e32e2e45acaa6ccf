//! `probecut eval`: speed against error. Every method gets the same decoded, sanitised frame;
//! each is timed (median of repeated runs on one thread, decode excluded) and its lights are
//! compared with exact integration over every pixel.

use crate::cut::sampled::{sampled_lights, EnergyCdf};
use crate::cut::{total_rgb, CutSettings, Light, Placement, Split, Workspace};
use crate::measure::irradiance::{exact_lobe, lights_lobe, relative_errors, Lobe, GLOSSY_EXPONENT};
use crate::measure::sh9::Sh9;
use crate::probe::Probe;
use crate::sphere::fibonacci_sphere;
use serde::Serialize;
use std::hint::black_box;
use std::time::Instant;

/// A way of turning a frame into lights (or, for SH9, into coefficients).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Median cut, lights at the energy centroid.
    MedianCentroid,
    /// Median cut, lights at the region centre.
    MedianCenter,
    /// Variance minimisation, lights at the energy centroid.
    Variance,
    /// Order-2 spherical harmonics (9 coefficients; the light count does not apply).
    Sh9,
    /// N lights importance-sampled from the energy (errors are the mean over the seeds); at
    /// most one draw per pixel of the frame.
    Sampled,
    /// The variance cut refined by Lloyd iterations (`--refine K`; see
    /// [`crate::cut::refine`]), kept where they lower its error.
    VarianceRefined,
}

impl Method {
    pub const ALL: [Method; 5] = [
        Method::MedianCentroid,
        Method::MedianCenter,
        Method::Variance,
        Method::Sh9,
        Method::Sampled,
    ];

    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Method::MedianCentroid => "median-centroid",
            Method::MedianCenter => "median-center",
            Method::Variance => "variance",
            Method::Sh9 => "sh9",
            Method::Sampled => "sampled",
            Method::VarianceRefined => "variance-refined",
        }
    }

    /// The method of a name from [`name`](Self::name).
    #[must_use]
    pub fn from_name(name: &str) -> Option<Method> {
        Method::ALL
            .into_iter()
            .chain([Method::VarianceRefined])
            .find(|m| m.name() == name)
    }
}

/// What a method produced for one frame.
pub enum Output {
    Lights(Vec<Light>),
    Sh9(Sh9),
}

/// Runs a method on a sanitised frame: the work that is timed. Cutting methods build their
/// tables in `workspace` (as a sequence does, memory kept between frames); `seed` is used by
/// [`Method::Sampled`] only, `refine` (Lloyd iterations) by [`Method::VarianceRefined`]
/// only.
pub fn run(
    method: Method,
    probe: &Probe,
    lights: usize,
    (seed, refine): (u64, usize),
    workspace: &mut Workspace,
) -> Output {
    let (placement, split) = match method {
        Method::Sh9 => return Output::Sh9(Sh9::project(probe)),
        Method::Sampled => {
            // No more draws than the frame has pixels, the most any cut can have: past
            // that, draws only repeat pixels, and 4M lights on a 2×1 frame took minutes.
            let draws = lights.min(probe.width * probe.height).max(1);
            return Output::Lights(sampled_lights(probe, &EnergyCdf::new(probe), draws, seed));
        }
        Method::MedianCentroid => (Placement::Centroid, Split::Median),
        Method::MedianCenter => (Placement::Center, Split::Median),
        Method::Variance | Method::VarianceRefined => (Placement::Centroid, Split::Variance),
    };
    let settings = CutSettings {
        lights,
        placement,
        split,
    };
    let lights = workspace.cut(probe, &settings).lights;
    if method == Method::VarianceRefined {
        return Output::Lights(crate::cut::refine::refine_no_worse(probe, lights, refine));
    }
    Output::Lights(lights)
}

/// What `eval` measures.
#[derive(Debug, Clone)]
pub struct EvalSettings {
    pub methods: Vec<Method>,
    pub counts: Vec<usize>,
    /// Fibonacci normals the lobes are compared on.
    pub normals: usize,
    /// Timed runs per measurement (the median is reported).
    pub repeats: usize,
    /// Seeds the sampled baseline's errors are averaged over.
    pub seeds: u64,
    /// Lloyd iterations of [`Method::VarianceRefined`].
    pub refine: usize,
}

impl Default for EvalSettings {
    fn default() -> Self {
        EvalSettings {
            methods: Method::ALL.to_vec(),
            counts: vec![4, 16, 64, 256, 1024],
            normals: 1024,
            repeats: 7,
            seeds: 16,
            refine: 10,
        }
    }
}

/// One line of the table: a method at a light count on one probe.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub probe: String,
    pub width: usize,
    pub height: usize,
    pub method: Method,
    /// Lights requested; 9 for SH9 (its coefficients).
    pub lights: usize,
    /// Lights produced (fewer when the frame has fewer pixels with energy).
    pub produced: usize,
    /// Median time per frame, decode excluded (ms).
    pub time_ms: f64,
    /// Median time to decode the frame (ms), the same for every row of a probe.
    pub decode_ms: f64,
    /// Diffuse irradiance: RMS and worst error over the normals, relative to the mean.
    pub diffuse_rms: f64,
    pub diffuse_worst: f64,
    /// The Phong lobe (exponent 32): the same.
    pub glossy_rms: f64,
    pub glossy_worst: f64,
    /// Largest relative error of the total Σ rgb against ∫ L dΩ over the channels.
    pub energy_error: f64,
}

/// Median of the durations of `repeats` runs of `f`, in ms, after one untimed run (which
/// takes the page faults of first-touched memory and warms the caches, as criterion's
/// warm-up does).
pub fn median_ms(repeats: usize, mut f: impl FnMut()) -> f64 {
    f();
    let mut times: Vec<f64> = (0..repeats.max(1))
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    let m = times.len() / 2;
    if times.len() % 2 == 1 {
        times[m]
    } else {
        0.5 * (times[m - 1] + times[m])
    }
}

/// Largest relative error over the channels of `got` against `want` (0 where want is 0 and
/// so is got).
fn energy_error(got: [f64; 3], want: [f64; 3]) -> f64 {
    (0..3)
        .map(|c| {
            if want[c] == 0.0 {
                if got[c] == 0.0 {
                    0.0
                } else {
                    f64::INFINITY
                }
            } else {
                (got[c] / want[c] - 1.0).abs()
            }
        })
        .fold(0.0, f64::max)
}

/// The errors of one output against the exact lobes.
struct Errors {
    diffuse: (f64, f64),
    glossy: (f64, f64),
    energy: f64,
}

/// Evaluates every method and count on one sanitised frame.
#[must_use]
pub fn evaluate(name: &str, probe: &Probe, decode_ms: f64, settings: &EvalSettings) -> Vec<Row> {
    let normals = fibonacci_sphere(settings.normals);
    let glossy = Lobe::Phong(GLOSSY_EXPONENT);
    let exact_d = exact_lobe(probe, &normals, Lobe::Diffuse);
    let exact_g = exact_lobe(probe, &normals, glossy);
    let total = probe.total_rgb();
    let errors = |out: &Output| -> Errors {
        let (d, g, t) = match out {
            Output::Lights(l) => (
                lights_lobe(l, &normals, Lobe::Diffuse),
                lights_lobe(l, &normals, glossy),
                total_rgb(l),
            ),
            Output::Sh9(sh) => (
                sh.lobe(&normals, Lobe::Diffuse),
                sh.lobe(&normals, glossy),
                sh.total_rgb(),
            ),
        };
        Errors {
            diffuse: relative_errors(&d, &exact_d),
            glossy: relative_errors(&g, &exact_g),
            energy: energy_error(t, total),
        }
    };
    let mut workspace = Workspace::default();
    let mut rows = Vec::new();
    for &method in &settings.methods {
        let counts: &[usize] = if method == Method::Sh9 {
            &[9]
        } else {
            &settings.counts
        };
        for &n in counts {
            let time_ms = median_ms(settings.repeats, || {
                black_box(run(method, probe, n, (0, settings.refine), &mut workspace));
            });
            let seeds = if method == Method::Sampled {
                settings.seeds.max(1)
            } else {
                1
            };
            let (mut sum, mut produced) = (
                Errors {
                    diffuse: (0.0, 0.0),
                    glossy: (0.0, 0.0),
                    energy: 0.0,
                },
                0,
            );
            for seed in 0..seeds {
                let out = run(method, probe, n, (seed, settings.refine), &mut workspace);
                produced = match &out {
                    Output::Lights(l) => l.len(),
                    Output::Sh9(_) => 9,
                };
                let e = errors(&out);
                sum.diffuse.0 += e.diffuse.0;
                sum.diffuse.1 += e.diffuse.1;
                sum.glossy.0 += e.glossy.0;
                sum.glossy.1 += e.glossy.1;
                sum.energy += e.energy;
            }
            let k = seeds as f64;
            rows.push(Row {
                probe: name.to_string(),
                width: probe.width,
                height: probe.height,
                method,
                lights: n,
                produced,
                time_ms,
                decode_ms,
                diffuse_rms: sum.diffuse.0 / k,
                diffuse_worst: sum.diffuse.1 / k,
                glossy_rms: sum.glossy.0 / k,
                glossy_worst: sum.glossy.1 / k,
                energy_error: sum.energy / k,
            });
        }
    }
    rows
}
