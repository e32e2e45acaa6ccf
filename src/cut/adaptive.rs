//! Lights only where a scene needs them.
//!
//! - [`Budget::max_error`]: per frame, the smallest N whose diffuse irradiance error meets a
//!   target. The error of a cut is its RMS over [`ERROR_NORMALS`] Fibonacci normals, relative to
//!   the mean, against exact irradiance integrated over a copy of the frame downsampled to
//!   at most `COARSE_WIDTH` blocks across that keeps its energy ([`downsample`]); diffuse
//!   irradiance is smooth, so the coarse reference costs little accuracy (a test compares it
//!   with full resolution). The lights themselves are always cut from the full frame. N is
//!   found by doubling from 1 until the target is met, then bisecting between the last
//!   count that failed and the first that passed (about 2·log₂ N cuts, not N); this assumes
//!   the error falls as N grows, which holds for these cuts up to small wiggles.
//! - [`Budget::min_share`]: a light whose energy is below that share of the frame's is merged
//!   into its nearest neighbour (by angle): the rgb is added, the direction becomes the
//!   energy-weighted mean, and the receiver keeps its region. Total energy is unchanged.

use super::place::place_lights;
use super::settings::Placement;
use crate::light::{Light, Region};
use crate::measure::irradiance::{lights_irradiance, relative_errors};
use crate::probe::Probe;
use crate::sphere;
use glam::DVec3;

/// Columns of the coarse copy the error is measured against.
pub(crate) const COARSE_WIDTH: usize = 256;
/// Fibonacci normals the error is measured on.
pub const ERROR_NORMALS: usize = 256;

/// How many lights a frame gets beyond the fixed count.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Budget {
    /// Target diffuse RMS error (a fraction: 0.01 is 1%); None = the fixed count.
    pub max_error: Option<f64>,
    /// The most lights `max_error` may use.
    pub max_lights: usize,
    /// Merge away lights holding less than this share of the frame's energy.
    pub min_share: Option<f64>,
}

impl Budget {
    /// A budget: an error bound (a fraction) met with at most `max_lights`, and a minimum
    /// share of the frame's energy per light.
    ///
    /// # Errors
    ///
    /// An error bound that is not above 0 and finite, a light count outside 1 to
    /// [`crate::cut::MAX_LIGHTS`], or a share outside [0, 1].
    pub fn new(
        max_error: Option<f64>,
        max_lights: usize,
        min_share: Option<f64>,
    ) -> crate::Result<Self> {
        if let Some(e) = max_error {
            if !(e > 0.0 && e.is_finite()) {
                return Err(crate::Error::Settings(format!(
                    "an error bound of {e}: give a target above 0"
                )));
            }
        }
        if let Some(s) = min_share {
            if !(0.0..=1.0).contains(&s) {
                return Err(crate::Error::Settings(format!(
                    "a minimum share of {s}: a share of the frame's energy is at most 100% (1.0)"
                )));
            }
        }
        Ok(Budget {
            max_error,
            max_lights: crate::cut::settings::check_count("most lights", max_lights)?,
            min_share,
        })
    }
}

/// A copy of a lat-long frame downsampled by the integer factor f that keeps its energy and
/// where it comes from: one point per f×f block (the last blocks of a row or column may be
/// smaller), carrying the block's Σ L·dΩ per channel, at the block's energy centroid on the
/// sphere (its centre when it has no energy). A sun inside one block keeps its direction,
/// so only the spread within blocks is lost, which diffuse irradiance barely sees.
#[must_use]
pub fn downsample(probe: &Probe, f: usize) -> Vec<Light> {
    let f = f.max(1);
    let (w, h) = (probe.width, probe.height);
    let mut blocks = Vec::with_capacity(w.div_ceil(f) * h.div_ceil(f));
    for by in (0..h).step_by(f) {
        for bx in (0..w).step_by(f) {
            let region = Region::new(
                bx as u32,
                by as u32,
                (bx + f).min(w) as u32,
                (by + f).min(h) as u32,
            );
            blocks.push(region);
        }
    }
    // Blocks with no energy add nothing to any irradiance: dropped.
    place_lights(probe, &blocks, Placement::Centroid, None)
        .into_iter()
        .filter(|l| l.rgb != [0.0; 3])
        .collect()
}

/// The block size that brings a frame to at most `COARSE_WIDTH` blocks across: the
/// smallest power of two that does.
#[must_use]
pub fn coarse_factor(width: usize) -> usize {
    let mut f = 1;
    while width / f > COARSE_WIDTH {
        f *= 2;
    }
    f
}

/// The reference a cut's error is measured against: exact irradiance of the coarse copy.
pub struct ErrorReference {
    normals: Vec<DVec3>,
    exact: Vec<[f64; 3]>,
}

impl ErrorReference {
    /// The reference for a sanitised frame.
    #[must_use]
    pub fn new(probe: &Probe) -> Self {
        let coarse = downsample(probe, coarse_factor(probe.width));
        let normals = sphere::fibonacci_sphere(ERROR_NORMALS);
        let exact = lights_irradiance(&coarse, &normals);
        ErrorReference { normals, exact }
    }

    /// The reference of a frame already downsampled into points (see [`downsample`]).
    #[must_use]
    pub fn of_points(points: &[Light]) -> Self {
        let normals = sphere::fibonacci_sphere(ERROR_NORMALS);
        let exact = lights_irradiance(points, &normals);
        ErrorReference { normals, exact }
    }

    /// The reference of a frame integrated exactly (every pixel) at `normals`.
    #[must_use]
    pub fn on(probe: &Probe, normals: Vec<DVec3>) -> Self {
        let exact = crate::measure::irradiance::exact_irradiance(probe, &normals);
        ErrorReference { normals, exact }
    }

    /// Diffuse RMS error of the lights, relative to the mean (0 for a frame with no energy).
    #[must_use]
    pub fn error(&self, lights: &[Light]) -> f64 {
        relative_errors(&lights_irradiance(lights, &self.normals), &self.exact).0
    }
}

/// The smallest count in [1, max] whose cut meets `target` under `error_of`, with the
/// lights; the cut at `max` when none does. `cut(n)` makes the lights for n.
pub fn smallest_count(
    target: f64,
    max: usize,
    mut cut: impl FnMut(usize) -> Vec<Light>,
    error_of: impl Fn(&[Light]) -> f64,
) -> (Vec<Light>, f64) {
    let max = max.max(1);
    let (mut lo, mut n) = (0usize, 1usize);
    let (mut best, mut best_error);
    loop {
        let lights = cut(n);
        let e = error_of(&lights);
        // Fewer lights than asked means the frame has no more pixels with energy: more
        // cannot help.
        if e <= target || n >= max || lights.len() < n {
            best = lights;
            best_error = e;
            break;
        }
        lo = n;
        n = (2 * n).min(max);
    }
    // The target is met at n (or n is the cap) and failed at lo: bisect in (lo, n).
    let mut hi = n;
    while hi - lo > 1 && best_error <= target {
        let mid = lo + (hi - lo) / 2;
        let lights = cut(mid);
        let e = error_of(&lights);
        if e <= target {
            hi = mid;
            best = lights;
            best_error = e;
        } else {
            lo = mid;
        }
    }
    (best, best_error)
}

/// Merges every light holding less than `share` of the lights' total energy into its
/// nearest remaining neighbour, the weakest first (ties: the earlier light), until every
/// light holds at least that share or one light is left. Energy is Y = `luminance` · rgb.
/// Σ rgb is unchanged.
#[must_use]
pub fn merge_small(lights: Vec<Light>, share: f64, luminance: [f64; 3]) -> Vec<Light> {
    let shares = vec![share; lights.len()];
    merge_below(lights, &shares, luminance).0
}

/// [`merge_small`] with a share of its own for each light (`shares[i]` for `lights[i]`):
/// the light furthest under its share, relative to it, is merged first. Also returns which
/// of the given lights were merged away.
#[must_use]
pub fn merge_below(
    lights: Vec<Light>,
    shares: &[f64],
    luminance: [f64; 3],
) -> (Vec<Light>, Vec<bool>) {
    let keep = vec![None; lights.len()];
    let (lights, receivers) = merge_below_into(lights, shares, &keep, luminance);
    (lights, receivers.iter().map(Option::is_some).collect())
}

/// A light under its share keeps the receiver it had (see [`merge_below_into`]) while
/// that receiver's angle to it is at most this × the nearest light's: so that two lights
/// nearly as near do not take the merged energy in turn from frame to frame.
pub(crate) const RECEIVER_MARGIN: f64 = 1.25;

/// [`merge_below`], where a light may name the direction of the receiver it had
/// (`keep[i]`, the last frame's): the live light nearest that direction takes it again
/// while its angle to the light is at most `RECEIVER_MARGIN` × the nearest live light's.
/// Returns the lights and, for each given light, the index (among the given lights) of the
/// light it was merged into, None for those kept.
#[must_use]
pub fn merge_below_into(
    lights: Vec<Light>,
    shares: &[f64],
    keep: &[Option<DVec3>],
    luminance: [f64; 3],
) -> (Vec<Light>, Vec<Option<usize>>) {
    let energy = |l: &Light| l.energy_with(luminance);
    let total: f64 = lights.iter().map(energy).sum();
    let mut receivers = vec![None; lights.len()];
    if total.is_nan() || total <= 0.0 || shares.len() != lights.len() || keep.len() != lights.len()
    {
        return (lights, receivers);
    }
    // (input index, light, its least energy)
    let mut live: Vec<(usize, Light, f64)> = lights
        .into_iter()
        .zip(shares)
        .enumerate()
        .map(|(i, (l, &s))| (i, l, if s > 0.0 { s * total } else { 0.0 }))
        .collect();
    loop {
        if live.len() < 2 {
            break;
        }
        let below = |k: usize| energy(&live[k].1) / live[k].2;
        let poorest = (0..live.len())
            .filter(|&k| live[k].2 > 0.0 && energy(&live[k].1) < live[k].2)
            .min_by(|&a, &b| below(a).total_cmp(&below(b)).then(a.cmp(&b)));
        let Some(k) = poorest else {
            break;
        };
        let (index, small, _) = live.remove(k);
        let nearest_to = |d: DVec3| {
            (0..live.len()).max_by(|&a, &b| {
                let (da, db) = (live[a].1.direction.dot(d), live[b].1.direction.dot(d));
                da.total_cmp(&db).then(b.cmp(&a))
            })
        };
        let Some(nearest) = nearest_to(small.direction) else {
            break;
        };
        let angle = |j: usize| crate::sphere::angle_between(live[j].1.direction, small.direction);
        let j = keep[index]
            .and_then(nearest_to)
            .filter(|&p| angle(p) <= RECEIVER_MARGIN * angle(nearest))
            .unwrap_or(nearest);
        receivers[index] = Some(live[j].0);
        let receiver = &mut live[j].1;
        let (ea, eb) = (energy(receiver), energy(&small));
        receiver.spread = crate::light::merged_spread(&[
            (ea, receiver.direction, receiver.spread),
            (eb, small.direction, small.spread),
        ]);
        let d = receiver.direction * ea + small.direction * eb;
        if d.length() > 1e-12 * (ea + eb) && d.is_finite() {
            receiver.direction = d.normalize();
        }
        for c in 0..3 {
            receiver.rgb[c] += small.rgb[c];
        }
    }
    (live.into_iter().map(|(_, l, _)| l).collect(), receivers)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::Region;

    fn light(degrees: f64, energy: f64) -> Light {
        let a = degrees.to_radians();
        Light {
            direction: DVec3::new(a.sin(), 0.0, a.cos()),
            rgb: [energy; 3],
            region: Region {
                x0: 0,
                y0: 0,
                x1: 1,
                y1: 1,
            },
            spread: 0.0,
        }
    }

    /// A light under its share goes to its nearest neighbour, or to the receiver it had
    /// while that one is at most RECEIVER_MARGIN × as far; energy is kept either way.
    #[test]
    fn a_merged_light_keeps_its_receiver_within_the_margin() {
        let w = [1.0, 1.0, 1.0];
        // A small light at 0°, neighbours at −10° and +11°.
        let lights = || vec![light(0.0, 0.1), light(-10.0, 10.0), light(11.0, 10.0)];
        let shares = [0.05, 0.0, 0.0];
        let to = |keep: Option<DVec3>| {
            let (out, receivers) = merge_below_into(lights(), &shares, &[keep, None, None], w);
            let total: f64 = out.iter().map(|l| l.rgb[0]).sum();
            assert!((total - 20.1).abs() < 1e-12);
            receivers[0]
        };
        assert_eq!(to(None), Some(1), "the nearest");
        assert_eq!(
            to(Some(light(11.0, 1.0).direction)),
            Some(2),
            "the last receiver"
        );
        // One at +13° is more than 1.25 × as far as the nearest: the nearest takes it.
        let far = vec![light(0.0, 0.1), light(-10.0, 10.0), light(13.0, 10.0)];
        let keep = [Some(light(13.0, 1.0).direction), None, None];
        assert_eq!(merge_below_into(far, &shares, &keep, w).1[0], Some(1));
        // Without a receiver to keep, merge_below is merge_below_into.
        let (a, gone) = merge_below(lights(), &shares, w);
        assert_eq!(gone, [true, false, false]);
        assert_eq!(a.len(), 2);
    }
}
