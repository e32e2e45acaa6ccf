//! Light arriving through a lobe around a direction n, from a frame or from lights:
//! - diffuse irradiance E(n) = ∫ L(ω) max(0, n·ω) dω;
//! - a glossy (Phong) lobe G(r) = ∫ L(ω) (k+1)/(2π) max(0, r·ω)^k dω, normalised so a
//!   constant environment L gives G = L.
//!
//! "Exact" integrates over every pixel of the frame; from lights, each light is a point:
//! Σ rgb · lobe(n·d).

use crate::light::Light;
use crate::probe::{Probe, LUMINANCE};
use crate::sphere::{self, PixelAngles};
use glam::DVec3;
use rayon::prelude::*;

/// The Phong exponent of the glossy lobe the reports use.
pub const GLOSSY_EXPONENT: i32 = 32;

/// A lobe: weight as a function of cos of the angle to its axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Lobe {
    /// max(0, c): diffuse irradiance.
    Diffuse,
    /// (k+1)/(2π) · max(0, c)^k: a normalised Phong lobe.
    Phong(i32),
}

impl Lobe {
    #[inline]
    #[must_use]
    pub fn weight(&self, c: f64) -> f64 {
        if c <= 0.0 {
            return 0.0;
        }
        match *self {
            Lobe::Diffuse => c,
            Lobe::Phong(k) => (k as f64 + 1.0) / (2.0 * std::f64::consts::PI) * c.powi(k),
        }
    }
}

/// Rows integrated together by one task of [`exact_lobe`] (a fixed size, so that the sums
/// do not depend on the thread count).
const ROWS_PER_BAND: usize = 8;

/// One row's prefix sums over columns of L·(1, sin λ, cos λ) per channel, so that the sum
/// over any run of columns of L · (a sin λ + b cos λ + c) is three differences.
struct RowPrefix {
    /// `sums[x]` holds the sums over columns [0, x): [channel][1, sin λ, cos λ].
    sums: Vec<[[f64; 3]; 3]>,
}

impl RowPrefix {
    fn fill(&mut self, row: &[[f32; 3]], angles: &PixelAngles) {
        self.sums.clear();
        let mut acc = [[0.0f64; 3]; 3];
        self.sums.push(acc);
        for (x, p) in row.iter().enumerate() {
            let (s, c) = (angles.sin_lon[x], angles.cos_lon[x]);
            for ch in 0..3 {
                let l = p[ch] as f64;
                acc[ch][0] += l;
                acc[ch][1] += l * s;
                acc[ch][2] += l * c;
            }
            self.sums.push(acc);
        }
    }

    /// Σ over columns [s, e) of L·(1, sin λ, cos λ) per channel.
    fn span(&self, s: usize, e: usize) -> [[f64; 3]; 3] {
        let (a, b) = (self.sums[s], self.sums[e]);
        [0, 1, 2].map(|ch| [0, 1, 2].map(|k| b[ch][k] - a[ch][k]))
    }
}

/// The columns of a row where n·d > 0, as at most two runs [s, e): with a = n_x sin θ,
/// b = n_z sin θ, c = n_y cos θ, n·d = a sin λ + b cos λ + c = R cos(λ − φ) + c, positive
/// on one arc of longitudes. The arc's ends come from the formula and are then settled
/// pixel by pixel with `positive`, so a column is in exactly when n·d > 0 there.
fn positive_runs(
    a: f64,
    b: f64,
    c: f64,
    width: usize,
    positive: impl Fn(usize) -> bool,
) -> [(usize, usize); 2] {
    let none = [(0, 0), (0, 0)];
    let r = a.hypot(b);
    if r <= 1e-12 * c.abs().max(1e-300) || c.abs() > r * (1.0 + 1e-9) {
        // The whole row is on one side of the axis's plane.
        return if c > 0.0 { [(0, width), (0, 0)] } else { none };
    }
    // λ = π(1 − 2(x + ½)/W): x(λ) = (1 − λ/π) W/2 − ½, decreasing in λ.
    let phi = a.atan2(b);
    let alpha = (-c / r).clamp(-1.0, 1.0).acos();
    let w = width as f64;
    let to_x = |lambda: f64| (1.0 - lambda / std::f64::consts::PI) * w / 2.0 - 0.5;
    let wide = width as i64;
    // Columns from `start` on, `len` of them, cyclically.
    let mut start = to_x(phi + alpha).ceil() as i64;
    let mut len = (to_x(phi - alpha).floor() as i64 - start + 1).clamp(0, wide);
    let at = |k: i64| positive(k.rem_euclid(wide) as usize);
    // Settle the ends: shrink past columns that are not positive, grow over ones that are.
    while len > 0 && !at(start) {
        start += 1;
        len -= 1;
    }
    while len > 0 && !at(start + len - 1) {
        len -= 1;
    }
    if len == 0 {
        // The arc is narrower than a column: at most the column nearest its middle.
        let mid = to_x(phi).round() as i64;
        return match (mid - 1..=mid + 1).find(|&k| at(k)) {
            Some(k) => {
                let s = k.rem_euclid(wide) as usize;
                [(s, s + 1), (0, 0)]
            }
            None => none,
        };
    }
    while len < wide && at(start - 1) {
        start -= 1;
        len += 1;
    }
    while len < wide && at(start + len) {
        len += 1;
    }
    let s = start.rem_euclid(wide) as usize;
    let e = s + len as usize;
    if e <= width {
        [(s, e), (0, 0)]
    } else {
        [(s, width), (0, e - width)]
    }
}

/// One row's pixels as f64 channel planes, so that a lobe's run over them reads
/// contiguous memory.
#[derive(Default)]
struct RowPlanes {
    rgb: [Vec<f64>; 3],
}

impl RowPlanes {
    fn fill(&mut self, row: &[[f32; 3]]) {
        for (ch, plane) in self.rgb.iter_mut().enumerate() {
            plane.clear();
            plane.extend(row.iter().map(|p| p[ch] as f64));
        }
    }
}

/// Adds Σ L · lobe(n·d) over the columns x0..x1 of a row (its channel planes `row`), a run
/// where n·d = a sin λ + b cos λ + c is positive. The reports' exponent 32 is five
/// squarings, in a loop without branches.
fn phong_run(
    sum: &mut [f64; 3],
    lobe: Lobe,
    row: &RowPlanes,
    (a, b, c): (f64, f64, f64),
    angles: &PixelAngles,
    (x0, x1): (usize, usize),
) {
    let (sin, cos) = (&angles.sin_lon[x0..x1], &angles.cos_lon[x0..x1]);
    let [r, g, bl] = [0, 1, 2].map(|ch| &row.rgb[ch][x0..x1]);
    let mut acc = [0.0f64; 3];
    if lobe == Lobe::Phong(32) {
        let lanes = phong32_lanes((a, b, c), sin, cos, [r, g, bl]);
        let k = 33.0 / (2.0 * std::f64::consts::PI);
        for ch in 0..3 {
            let l = &lanes[ch];
            acc[ch] = k * (((l[0] + l[1]) + l[2]) + l[3]);
        }
    } else {
        for i in 0..sin.len() {
            let wt = lobe.weight(a * sin[i] + b * cos[i] + c);
            acc[0] += wt * r[i];
            acc[1] += wt * g[i];
            acc[2] += wt * bl[i];
        }
    }
    for ch in 0..3 {
        sum[ch] += acc[ch];
    }
}

/// Interleaved lanes of the Phong-32 sum over a run: lane j holds Σ (n·d)³² L over the
/// run's pixels i ≡ j (mod 4), per channel.
type Lanes = [[f64; LANES]; 3];
const LANES: usize = 4;

/// Σ (n·d)³² · L over a run, in [`LANES`] interleaved lanes (pixel i in lane i mod 4), with
/// n·d = a sin λ + b cos λ + c clamped at 0 and raised to 32 by five squarings. Consecutive
/// pixels' sums do not wait on each other, so the lanes share vector registers
/// ([`simd::wide`](crate::simd::wide): four lanes to a register with AVX2, the same bits).
fn phong32_lanes(abc: (f64, f64, f64), sin: &[f64], cos: &[f64], rgb: [&[f64]; 3]) -> Lanes {
    crate::simd::wide(
        #[inline(always)]
        || phong32_lanes_body(abc, sin, cos, rgb),
    )
}

#[inline(always)]
fn phong32_lanes_body(
    (a, b, c): (f64, f64, f64),
    sin: &[f64],
    cos: &[f64],
    [r, g, bl]: [&[f64]; 3],
) -> Lanes {
    let weight = |s: f64, co: f64| {
        let d = (a * s + b * co + c).max(0.0);
        let d2 = d * d;
        let d4 = d2 * d2;
        let d8 = d4 * d4;
        let d16 = d8 * d8;
        d16 * d16
    };
    let mut lanes = [[0.0f64; LANES]; 3];
    let n = sin
        .len()
        .min(cos.len())
        .min(r.len())
        .min(g.len())
        .min(bl.len());
    let whole = n - n % LANES;
    let (s4, c4) = (
        sin[..whole].chunks_exact(LANES),
        cos[..whole].chunks_exact(LANES),
    );
    let (r4, g4, b4) = (
        r[..whole].chunks_exact(LANES),
        g[..whole].chunks_exact(LANES),
        bl[..whole].chunks_exact(LANES),
    );
    for ((((s, co), r), g), bl) in s4.zip(c4).zip(r4).zip(g4).zip(b4) {
        let mut wt = [0.0f64; LANES];
        for j in 0..LANES {
            wt[j] = weight(s[j], co[j]);
        }
        for j in 0..LANES {
            lanes[0][j] += wt[j] * r[j];
            lanes[1][j] += wt[j] * g[j];
            lanes[2][j] += wt[j] * bl[j];
        }
    }
    for (j, i) in (whole..n).enumerate() {
        let wt = weight(sin[i], cos[i]);
        lanes[0][j] += wt * r[i];
        lanes[1][j] += wt * g[i];
        lanes[2][j] += wt * bl[i];
    }
    lanes
}

/// Exact lobe integral at each axis: Σ over every pixel of L dΩ · lobe(n·d), in f64.
///
/// Row by row: a row's pixels with n·d > 0 are one arc of longitudes (at most two runs of
/// columns), found once per row and axis. For the diffuse lobe the row's sum is then
/// a·Σ L sin λ + b·Σ L cos λ + c·Σ L over the runs, from the row's prefix sums: O(W) per
/// row plus O(1) per axis. The Phong lobe is summed pixel by pixel over the runs only.
/// Bands of `ROWS_PER_BAND` rows run in parallel and are added in row order, so the
/// result is the same for any thread count.
#[must_use]
pub fn exact_lobe(probe: &Probe, axes: &[DVec3], lobe: Lobe) -> Vec<[f64; 3]> {
    let (w, h) = (probe.width, probe.height);
    let angles = PixelAngles::new(w, h);
    let d_omega = sphere::row_solid_angles(w, h);
    let band = |first: usize| -> Vec<[f64; 3]> {
        let mut acc = vec![[0.0f64; 3]; axes.len()];
        let mut prefix = RowPrefix {
            sums: Vec::with_capacity(w + 1),
        };
        let mut planes = RowPlanes::default();
        for y in first..(first + ROWS_PER_BAND).min(h) {
            let row = &probe.rgb[y * w..(y + 1) * w];
            if row.iter().all(|p| *p == [0.0; 3]) {
                continue;
            }
            let (st, ct) = (angles.sin_theta[y], angles.cos_theta[y]);
            if lobe == Lobe::Diffuse {
                prefix.fill(row, &angles);
            } else {
                planes.fill(row);
            }
            for (n, out) in axes.iter().zip(acc.iter_mut()) {
                let (a, b, c) = (n.x * st, n.z * st, n.y * ct);
                let dot = |x: usize| a * angles.sin_lon[x] + b * angles.cos_lon[x] + c;
                let runs = positive_runs(a, b, c, w, |x| dot(x) > 0.0);
                let mut sum = [0.0f64; 3];
                for (s, e) in runs.into_iter().filter(|(s, e)| s < e) {
                    if lobe == Lobe::Diffuse {
                        let p = prefix.span(s, e);
                        for ch in 0..3 {
                            sum[ch] += a * p[ch][1] + b * p[ch][2] + c * p[ch][0];
                        }
                    } else {
                        phong_run(&mut sum, lobe, &planes, (a, b, c), &angles, (s, e));
                    }
                }
                for ch in 0..3 {
                    out[ch] += sum[ch] * d_omega[y];
                }
            }
        }
        acc
    };
    let firsts: Vec<usize> = (0..h).step_by(ROWS_PER_BAND).collect();
    let bands: Vec<Vec<[f64; 3]>> = firsts.into_par_iter().map(band).collect();
    let mut total = vec![[0.0f64; 3]; axes.len()];
    for b in &bands {
        for (t, v) in total.iter_mut().zip(b) {
            for ch in 0..3 {
                t[ch] += v[ch];
            }
        }
    }
    total
}

/// Lobe integral at each axis from point lights: Σ rgb · lobe(n·d).
#[must_use]
pub fn lights_lobe(lights: &[Light], axes: &[DVec3], lobe: Lobe) -> Vec<[f64; 3]> {
    axes.iter()
        .map(|n| {
            let mut e = [0.0f64; 3];
            for l in lights {
                let w = lobe.weight(n.dot(l.direction));
                if w > 0.0 {
                    for k in 0..3 {
                        e[k] += l.rgb[k] * w;
                    }
                }
            }
            e
        })
        .collect()
}

/// Reference diffuse irradiance at each normal (every pixel of the frame).
#[must_use]
pub fn exact_irradiance(probe: &Probe, normals: &[DVec3]) -> Vec<[f64; 3]> {
    exact_lobe(probe, normals, Lobe::Diffuse)
}

/// Diffuse irradiance at each normal from point lights.
#[must_use]
pub fn lights_irradiance(lights: &[Light], normals: &[DVec3]) -> Vec<[f64; 3]> {
    lights_lobe(lights, normals, Lobe::Diffuse)
}

/// Luminance of an RGB value.
#[must_use]
pub fn luminance3(e: &[f64; 3]) -> f64 {
    LUMINANCE[0] * e[0] + LUMINANCE[1] * e[1] + LUMINANCE[2] * e[2]
}

/// RMS and worst relative error of `approx` against `exact` (per axis, on luminance),
/// both relative to the mean exact luminance.
pub fn relative_errors(approx: &[[f64; 3]], exact: &[[f64; 3]]) -> (f64, f64) {
    let mean = exact.iter().map(luminance3).sum::<f64>() / exact.len().max(1) as f64;
    if mean == 0.0 {
        return (0.0, 0.0);
    }
    let (mut sq, mut worst) = (0.0f64, 0.0f64);
    for (a, e) in approx.iter().zip(exact) {
        let d = (luminance3(a) - luminance3(e)).abs() / mean;
        sq += d * d;
        worst = worst.max(d);
    }
    ((sq / exact.len() as f64).sqrt(), worst)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Σ over every pixel of L dΩ · lobe(n·d), one pixel at a time.
    fn brute_force(p: &Probe, axes: &[DVec3], lobe: Lobe) -> Vec<[f64; 3]> {
        let angles = PixelAngles::new(p.width, p.height);
        let d_omega = sphere::row_solid_angles(p.width, p.height);
        axes.iter()
            .map(|n| {
                let mut e = [0.0f64; 3];
                for y in 0..p.height {
                    for x in 0..p.width {
                        let wt = lobe.weight(n.dot(angles.direction(x, y)));
                        for c in 0..3 {
                            e[c] += wt * p.at(x, y)[c] as f64 * d_omega[y];
                        }
                    }
                }
                e
            })
            .collect()
    }

    /// The Phong-32 kernel gives the same bits whichever build of it the CPU runs (AVX2 or
    /// the portable one), for runs shorter than, equal to and longer than its lanes, so a
    /// report does not depend on the machine it ran on.
    #[test]
    fn phong_kernel_builds_agree_to_the_bit() {
        let n = 1031;
        let mut lcg = crate::testing::Lcg(99);
        let mut next = || lcg.next_f64();
        let lon: Vec<f64> = (0..n).map(|_| std::f64::consts::TAU * next()).collect();
        let (sin, cos): (Vec<f64>, Vec<f64>) = lon.iter().map(|l| l.sin_cos()).unzip();
        let rgb: [Vec<f64>; 3] = [(); 3].map(|_| (0..n).map(|_| 1e4 * next()).collect());
        let abc = (0.6, -0.3, 0.2);
        for len in [0, 1, 3, 4, 5, 8, 63, 1031] {
            let planes = [&rgb[0][..len], &rgb[1][..len], &rgb[2][..len]];
            let dispatched = phong32_lanes(abc, &sin[..len], &cos[..len], planes);
            let portable = phong32_lanes_body(abc, &sin[..len], &cos[..len], planes);
            assert_eq!(
                dispatched.map(|l| l.map(f64::to_bits)),
                portable.map(|l| l.map(f64::to_bits)),
                "run of {len}"
            );
            if len >= 63 {
                assert!(dispatched[0].iter().all(|v| *v > 0.0), "run of {len}");
            }
        }
    }

    /// The row-wise integration equals the pixel-by-pixel sum to rounding, for axes in
    /// every direction (the poles, the seam, the horizon, tangent to a row) and frame
    /// sizes odd and even, with a bright sun and noise.
    #[test]
    fn row_integration_equals_the_pixel_sum() {
        let mut axes = crate::sphere::fibonacci_sphere(97);
        axes.extend([
            DVec3::X,
            DVec3::Y,
            DVec3::Z,
            -DVec3::X,
            -DVec3::Y,
            -DVec3::Z,
        ]);
        axes.push(DVec3::new(1.0, 1e-13, 0.0).normalize());
        axes.push(crate::sphere::direction_from_uv(0.0, 0.5));
        axes.push(crate::sphere::direction_from_uv(0.999, 0.01));
        for (w, h) in [(64usize, 32usize), (50, 25), (7, 3), (512, 256)] {
            let mut lcg = crate::testing::Lcg(12345);
            let mut rgb = Vec::with_capacity(w * h);
            for _ in 0..w * h {
                let v = lcg.next_f32();
                rgb.push([v, 0.5 * v + 0.1, 1.0 - v]);
            }
            rgb[(h / 3) * w + w / 5] = [5e4, 4e4, 3e4];
            let p = Probe::new(w, h, rgb).unwrap();
            for lobe in [Lobe::Diffuse, Lobe::Phong(32)] {
                let (fast, slow) = (exact_lobe(&p, &axes, lobe), brute_force(&p, &axes, lobe));
                let scale = slow.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
                for (i, (f, s)) in fast.iter().zip(&slow).enumerate() {
                    for c in 0..3 {
                        assert!(
                            (f[c] - s[c]).abs() <= 1e-12 * scale,
                            "{w}×{h} {lobe:?} axis {i} {:?}: {} against {}",
                            axes[i],
                            f[c],
                            s[c]
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn constant_environment_lobes() {
        // Diffuse: π·L; normalised Phong: L. Midpoint quadrature on 256×128 is good to
        // about 1e-3 for k = 32 (the lobe spans a few pixels' worth of curvature).
        let p = Probe::constant(256, 128, [1.0; 3]);
        let axes = crate::sphere::fibonacci_sphere(16);
        for e in exact_lobe(&p, &axes, Lobe::Diffuse) {
            assert!((e[1] / std::f64::consts::PI - 1.0).abs() < 1e-3, "{e:?}");
        }
        for g in exact_lobe(&p, &axes, Lobe::Phong(32)) {
            assert!((g[1] - 1.0).abs() < 5e-3, "{g:?}");
        }
    }
}
