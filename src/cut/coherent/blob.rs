//! A compact source's own lights: its pixels (each at the part the source holds of it) cut
//! into k parts of equal energy at sub-pixel positions, so that the parts move
//! continuously with the source.

use super::frac::FracRegion;
use crate::light::Light;
use crate::probe::Probe;
use crate::sphere;
use glam::DVec3;
/// The k lights of a source whose pixels are `pixels` (index y·W + x, weight): a balanced
/// median cut of the source's pixels, along X and Y in turn from X, each split at the
/// sub-pixel position that gives its first part ⌊k/2⌋/k of the part's energy (exact: the
/// pixels are constant, so the source's summed area is bilinear between pixel corners).
/// Each part's light is Σ coverage · weight · L · dΩ at its energy centroid; parts without
/// energy give no light.
#[must_use]
pub fn source_lights(
    probe: &Probe,
    d_omega: &[f64],
    pixels: &[(usize, f64)],
    k: usize,
) -> Vec<Light> {
    let Some(b) = bounds(probe, pixels) else {
        return Vec::new();
    };
    // One light, or a source so sparse in its box (a chain of suns across the frame) that
    // a window of it would be large: one light from the pixels themselves.
    if k <= 1 || !fits_window(b, pixels.len()) {
        return single(probe, d_omega, pixels, b).into_iter().collect();
    }
    let window = Window::of(probe, d_omega, pixels, b);
    let mut parts = Vec::new();
    let whole = FracRegion {
        x0: 0.0,
        y0: 0.0,
        x1: window.w as f64,
        y1: window.h as f64,
    };
    window.cut(whole, k, 0, &mut parts);
    parts
        .into_iter()
        .filter_map(|r| window.light(probe, d_omega, r))
        .collect()
}

/// A source's bounding box, pixel by pixel: the part of each pixel it holds and its energy
/// (weight · Y · dΩ), with the energy's summed area.
struct Window {
    /// The window's first column (unrolled: x0 + i may pass W) and row, and its size.
    x0: usize,
    y0: usize,
    w: usize,
    h: usize,
    /// (weight, energy) of each window pixel, row-major; 0 outside the source.
    px: Vec<(f64, f64)>,
    /// Summed area of the energy, (h + 1) × (w + 1).
    sat: Vec<f64>,
}

/// A source is cut in a window of its box only while the box holds at most this many
/// pixels per pixel of the source (and 4096 more).
const SPARSE: usize = 64;

/// Whether a box `(x0, w, y0, h)` of a source of `pixels` pixels is small enough for a
/// window ([`SPARSE`]).
fn fits_window((_, w, _, h): (usize, usize, usize, usize), pixels: usize) -> bool {
    w * h <= SPARSE * pixels + 4096
}

/// Whether the source of `pixels` can be cut into more than one light: its box fits a
/// window.
pub(super) fn windowed(probe: &Probe, pixels: &[(usize, f64)]) -> bool {
    bounds(probe, pixels).is_some_and(|b| fits_window(b, pixels.len()))
}

/// The box of `pixels`: (first column, width, first row, height), its columns the shortest
/// run round the sphere that holds every pixel (it starts after the widest gap between
/// them; the first column is unrolled, so first + width may pass W).
fn bounds(probe: &Probe, pixels: &[(usize, f64)]) -> Option<(usize, usize, usize, usize)> {
    let width = probe.width;
    let mut xs: Vec<usize> = pixels.iter().map(|&(i, _)| i % width).collect();
    xs.sort_unstable();
    xs.dedup();
    let (first, last) = (*xs.first()?, *xs.last()?);
    let (mut gap, mut x0) = (width - last + first, first);
    for pair in xs.windows(2) {
        if pair[1] - pair[0] > gap {
            (gap, x0) = (pair[1] - pair[0], pair[1]);
        }
    }
    let y0 = pixels.iter().map(|&(i, _)| i / width).min()?;
    let h = pixels.iter().map(|&(i, _)| i / width).max()? + 1 - y0;
    Some((x0, width - gap + 1, y0, h))
}

/// The one light of a source: Σ weight · L · dΩ over its pixels at their energy centroid,
/// its region the box `(x0, w, y0, h)`. None without energy.
fn single(
    probe: &Probe,
    d_omega: &[f64],
    pixels: &[(usize, f64)],
    (x0, w, y0, h): (usize, usize, usize, usize),
) -> Option<Light> {
    let (width, height) = (probe.width, probe.height);
    let (mut rgb, mut dir, mut energy) = ([0.0f64; 3], DVec3::ZERO, 0.0);
    for &(i, weight) in pixels {
        let (x, y) = (i % width, i / width);
        let a = probe.rgb[i];
        for (ch, v) in rgb.iter_mut().enumerate() {
            *v += weight * a[ch] as f64 * d_omega[y];
        }
        let e = weight * probe.y(a) * d_omega[y];
        dir += sphere::pixel_direction(x, y, width, height) * e;
        energy += e;
    }
    let len = dir.length();
    if !(energy > 0.0 && len > 0.0 && len.is_finite()) {
        return None;
    }
    // Reported in frame columns: a box past the frame's right edge has x1 > W.
    Some(Light {
        direction: dir / len,
        rgb,
        spread: crate::light::lobe(len, energy, dir / len, width, height),
        region: crate::light::Region::new(x0 as u32, y0 as u32, (x0 + w) as u32, (y0 + h) as u32),
    })
}

impl Window {
    fn of(
        probe: &Probe,
        d_omega: &[f64],
        pixels: &[(usize, f64)],
        (x0, w, y0, h): (usize, usize, usize, usize),
    ) -> Window {
        let width = probe.width;
        let mut px = vec![(0.0, 0.0); w * h];
        for &(i, weight) in pixels {
            let (x, y) = (i % width, i / width);
            let lx = (x + width - x0) % width;
            px[(y - y0) * w + lx] = (weight, weight * probe.y(probe.rgb[i]) * d_omega[y]);
        }
        let mut sat = vec![0.0; (h + 1) * (w + 1)];
        for y in 0..h {
            let mut row = 0.0;
            for x in 0..w {
                row += px[y * w + x].1;
                sat[(y + 1) * (w + 1) + x + 1] = sat[y * (w + 1) + x + 1] + row;
            }
        }
        Window {
            x0,
            y0,
            w,
            h,
            px,
            sat,
        }
    }

    /// The summed area at a fractional corner (x, y): bilinear between pixel corners.
    fn area(&self, x: f64, y: f64) -> f64 {
        let x = x.clamp(0.0, self.w as f64);
        let y = y.clamp(0.0, self.h as f64);
        let i = (x.floor() as usize).min(self.w - 1);
        let j = (y.floor() as usize).min(self.h - 1);
        let (fx, fy) = (x - i as f64, y - j as f64);
        let s = |a: usize, b: usize| self.sat[b * (self.w + 1) + a];
        let top = s(i, j) * (1.0 - fx) + s(i + 1, j) * fx;
        let bottom = s(i, j + 1) * (1.0 - fx) + s(i + 1, j + 1) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    fn energy(&self, r: FracRegion) -> f64 {
        self.area(r.x1, r.y1) - self.area(r.x0, r.y1) - self.area(r.x1, r.y0)
            + self.area(r.x0, r.y0)
    }

    /// Cuts `r` into `k` parts (see [`source_lights`]), along X at even depths.
    fn cut(&self, r: FracRegion, k: usize, depth: usize, out: &mut Vec<FracRegion>) {
        let total = self.energy(r);
        if k <= 1 || total.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            out.push(r);
            return;
        }
        let first = k / 2;
        let target = total * first as f64 / k as f64;
        let along_x = depth % 2 == 0;
        let halves = |p: f64| {
            if along_x {
                (FracRegion { x1: p, ..r }, FracRegion { x0: p, ..r })
            } else {
                (FracRegion { y1: p, ..r }, FracRegion { y0: p, ..r })
            }
        };
        // The first part's energy grows monotonically with the position: bisection, to
        // the last bit.
        let (mut lo, mut hi) = if along_x { (r.x0, r.x1) } else { (r.y0, r.y1) };
        loop {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if self.energy(halves(mid).0) < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let (a, b) = halves(0.5 * (lo + hi));
        self.cut(a, first, depth + 1, out);
        self.cut(b, k - first, depth + 1, out);
    }

    /// The light of part `r` of the window, in frame coordinates; None without energy.
    fn light(&self, probe: &Probe, d_omega: &[f64], r: FracRegion) -> Option<Light> {
        let (width, height) = (probe.width, probe.height);
        let cover = super::frac::coverage;
        let (mut rgb, mut dir, mut energy) = ([0.0f64; 3], DVec3::ZERO, 0.0);
        for ly in r.y0.floor() as usize..(r.y1.ceil() as usize).min(self.h) {
            let cy = cover(ly, r.y0, r.y1);
            for lx in r.x0.floor() as usize..(r.x1.ceil() as usize).min(self.w) {
                let c = cy * cover(lx, r.x0, r.x1);
                let (weight, e) = self.px[ly * self.w + lx];
                if c <= 0.0 || weight <= 0.0 {
                    continue;
                }
                let (x, y) = ((self.x0 + lx) % width, self.y0 + ly);
                let a = probe.rgb[y * width + x];
                for (ch, v) in rgb.iter_mut().enumerate() {
                    *v += c * weight * a[ch] as f64 * d_omega[y];
                }
                dir += sphere::pixel_direction(x, y, width, height) * (c * e);
                energy += c * e;
            }
        }
        let len = dir.length();
        if !(energy > 0.0 && len > 0.0 && len.is_finite()) {
            return None;
        }
        // Reported in frame columns: a part past the frame's right edge has x1 > W.
        let x0 = self.x0 as f64 + r.x0.floor();
        let shift = if x0 >= width as f64 {
            width as f64
        } else {
            0.0
        };
        Some(Light {
            direction: dir / len,
            rgb,
            spread: crate::light::lobe(len, energy, dir / len, width, height),
            region: crate::light::Region::new(
                (x0 - shift) as u32,
                (self.y0 as f64 + r.y0.floor()) as u32,
                (self.x0 as f64 + r.x1.ceil() - shift) as u32,
                (self.y0 as f64 + r.y1.ceil()) as u32,
            ),
        })
    }
}
