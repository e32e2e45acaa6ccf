//! Lloyd refinement: energy-weighted k-means on the sphere, started from a cut.
//!
//! One iteration gives every pixel's energy to the light nearest it by angle (its Voronoi
//! cell), then moves each light to its cell's energy centroid, c_i = Σ e·d / |Σ e·d| with
//! e = Y·dΩ, and gives it rgb_i = Σ L·dΩ over the cell. The lights still sum to ∫ L dΩ.
//! Each iteration lowers Σ e·|d − c|² (the quantity the variance split greedily reduces),
//! which moves the lights off the cut's rectangular grid to where the energy is.
//!
//! The iterations run on the frame averaged over `COARSE`×`COARSE` blocks (a coarse
//! lat-long with the frame's energy), and one final assignment runs on every pixel, so the
//! lights' energies and centroids are the frame's own. Each assignment is
//! [`crate::voronoi`]'s: the nearest light is found per block of pixels among a handful of
//! candidates, and the result does not depend on the thread count.

use crate::light::Light;
use crate::light::Region;
use crate::probe::Probe;
use crate::sphere::{self, PixelAngles};
use crate::voronoi::{assign, Blocks, Cell};
use glam::DVec3;

/// The largest downsampling factor of the frame the iterations run on.
pub(crate) const COARSE: usize = 8;

/// The fewest coarse pixels per light: below it the coarse frame cannot place the lights
/// nor measure whether refinement helped.
pub(crate) const PIXELS_PER_LIGHT: usize = 64;

/// An iteration in which no light moves farther than this (radians; 0.001°) ends the
/// refinement.
pub(crate) const TOLERANCE: f64 = 1.745e-5;

/// The frame averaged over f×f blocks into a (W/f)×(H/f) lat-long whose pixels hold each
/// block's Σ L·dΩ spread over the coarse pixel's solid angle, so that its energy is the
/// frame's; f is `COARSE`, halved until it divides both sides and leaves at least
/// `PIXELS_PER_LIGHT` pixels per light of `lights`.
fn coarse_probe(probe: &Probe, lights: usize) -> Probe {
    let (w, h) = (probe.width(), probe.height());
    let mut f = COARSE;
    while f > 1 && (w % f != 0 || h % f != 0 || (w / f) * (h / f) < PIXELS_PER_LIGHT * lights) {
        f /= 2;
    }
    if f == 1 {
        return probe.clone();
    }
    let (cw, ch) = (w / f, h / f);
    let fine = sphere::row_solid_angles(w, h);
    let coarse = sphere::row_solid_angles(cw, ch);
    let mut rgb = vec![[0.0f32; 3]; cw * ch];
    for cy in 0..ch {
        let mut sums = vec![[0.0f64; 3]; cw];
        for y in cy * f..(cy + 1) * f {
            let row = &probe.rgb()[y * w..(y + 1) * w];
            for (x, p) in row.iter().enumerate() {
                for c in 0..3 {
                    sums[x / f][c] += p[c] as f64 * fine[y];
                }
            }
        }
        for (cx, s) in sums.iter().enumerate() {
            rgb[cy * cw + cx] = s.map(|v| (v / coarse[cy]) as f32);
        }
    }
    Probe {
        width: cw,
        height: ch,
        rgb,
        luminance: probe.luminance(),
    }
}

/// The next seeds: each cell's centroid, and lights without energy moved to the far
/// points of the cells with the largest spreads (each to a different cell, largest first).
fn next_seeds(seeds: &[DVec3], cells: &[Cell]) -> Vec<DVec3> {
    let mut next: Vec<DVec3> = seeds
        .iter()
        .zip(cells)
        .map(|(s, c)| c.moment.try_normalize().unwrap_or(*s))
        .collect();
    let empty: Vec<usize> = (0..cells.len())
        .filter(|&i| cells[i].energy <= 0.0)
        .collect();
    if !empty.is_empty() {
        let mut by_spread: Vec<usize> = (0..cells.len())
            .filter(|&i| cells[i].energy > 0.0)
            .collect();
        by_spread.sort_by(|&a, &b| {
            cells[b]
                .spread()
                .total_cmp(&cells[a].spread())
                .then(a.cmp(&b))
        });
        for (&i, &j) in empty.iter().zip(&by_spread) {
            if cells[j].far.0 > 0.0 {
                next[i] = cells[j].far.1;
            }
        }
    }
    next
}

/// [`refine`], kept only where it lowers the diffuse error at [`super::adaptive`]'s
/// normals against exact irradiance of the coarse frame the iterations run on: refinement
/// never makes its start worse. `lights` come back unchanged when `iterations` is 0 or
/// refinement does not help.
#[must_use]
pub fn refine_no_worse(probe: &Probe, lights: Vec<Light>, iterations: usize) -> Vec<Light> {
    if iterations == 0 || lights.is_empty() {
        return lights;
    }
    let coarse = coarse_probe(probe, lights.len());
    let refined = refine_with(probe, &coarse, &lights, iterations);
    // Every coarse pixel with energy as a point (a 1×1 block of the coarse frame).
    let reference =
        super::adaptive::ErrorReference::of_points(&super::adaptive::downsample(&coarse, 1));
    if refined.len() == lights.len() && reference.error(&refined) <= reference.error(&lights) {
        refined
    } else {
        lights
    }
}

/// `lights` refined by up to `iterations` Lloyd iterations on a sanitised probe (see the
/// module). Every light keeps a cell: a light whose cell holds no energy is moved, before
/// the next iteration, to the far pixel of the cell with the largest spread (each such
/// light to a different cell, largest first). The refinement stops early when no light
/// moves more than `TOLERANCE`. A light's `region` becomes the bounding box of its cell's
/// pixels with energy (a cell is not a rectangle; a cell across the seam spans the width).
/// Lights whose cell is still empty at the end (a frame with fewer pixels with energy than
/// lights) are dropped. The result sums to ∫ L dΩ.
#[must_use]
pub fn refine(probe: &Probe, lights: &[Light], iterations: usize) -> Vec<Light> {
    if iterations == 0 || lights.is_empty() {
        return lights.to_vec();
    }
    refine_with(
        probe,
        &coarse_probe(probe, lights.len()),
        lights,
        iterations,
    )
}

/// [`refine`], given the frame's [`coarse_probe`].
fn refine_with(probe: &Probe, coarse: &Probe, lights: &[Light], iterations: usize) -> Vec<Light> {
    let (w, h) = (probe.width(), probe.height());
    let angles = PixelAngles::new(w, h);
    let blocks = Blocks::cached(&angles, w, h);
    let coarse_angles = PixelAngles::new(coarse.width(), coarse.height());
    let coarse_blocks = Blocks::cached(&coarse_angles, coarse.width(), coarse.height());
    let mut seeds: Vec<DVec3> = lights.iter().map(|l| l.direction).collect();
    // Iterations on the coarse points, the last one's seeds from every pixel.
    for _ in 1..iterations {
        let cells = assign(coarse, &coarse_angles, &coarse_blocks, &seeds);
        let next = next_seeds(&seeds, &cells);
        let moved = seeds
            .iter()
            .zip(&next)
            .map(|(a, b)| sphere::angle_between(*a, *b))
            .fold(0.0, f64::max);
        seeds = next;
        if moved <= TOLERANCE {
            break;
        }
    }
    let mut cells = assign(probe, &angles, &blocks, &seeds);
    if cells.iter().any(|c| c.energy <= 0.0) {
        // A light the full frame leaves without energy moves once more.
        seeds = next_seeds(&seeds, &cells);
        cells = assign(probe, &angles, &blocks, &seeds);
    }
    seeds
        .iter()
        .zip(&cells)
        .filter(|(_, c)| c.energy > 0.0)
        .map(|(s, c)| {
            let (x0, y0, x1, y1) = c.bounds.unwrap_or((0, 0, w as u32, h as u32));
            let direction = c.moment.try_normalize().unwrap_or(*s);
            Light {
                direction,
                spread: crate::light::lobe(c.moment.length(), c.energy, direction, w, h),
                rgb: c.rgb,
                region: Region::new(x0, y0, x1, y1),
            }
        })
        .collect()
}
