//! Lloyd refinement: energy-weighted k-means on the sphere, started from a cut.
//!
//! One iteration gives every pixel's energy to the light nearest it by angle (its Voronoi
//! cell), then moves each light to its cell's energy centroid, c_i = Σ e·d / |Σ e·d| with
//! e = Y·dΩ, and gives it rgb_i = Σ L·dΩ over the cell. The lights still sum to ∫ L dΩ.
//! Each iteration lowers Σ e·|d − c|² (the quantity the variance split greedily reduces),
//! which moves the lights off the cut's rectangular grid to where the energy is.
//!
//! The iterations run on the frame downsampled by [`COARSE`] (one point per block at its
//! energy centroid, carrying its Σ L·dΩ: [`super::adaptive::downsample`]), and one final
//! assignment runs on every pixel, so the lights' energies and centroids are the frame's
//! own. At full resolution the nearest light is found per block of [`BLOCK`]×[`BLOCK`]
//! pixels: with c the block's
//! centre direction, r the largest angle from c to a pixel of the block and a* the angle
//! from c to its nearest light, a pixel's nearest light is within a* + 2r of c (triangle
//! inequality), so only those lights are tested. That is a handful per block, not N per
//! pixel. Blocks are summed in a fixed order, so the result does not depend on the thread
//! count.

use super::Light;
use crate::light::Region;
use crate::probe::Probe;
use crate::sphere::{self, PixelAngles};
use glam::DVec3;
use rayon::prelude::*;

/// Side of the pixel blocks that share a candidate list.
pub const BLOCK: usize = 8;

/// The downsampling factor of the frame the iterations run on.
pub const COARSE: usize = 8;

/// An iteration in which no light moves farther than this (radians; 0.001°) ends the
/// refinement.
pub const TOLERANCE: f64 = 1.745e-5;

/// The energy sums of one Voronoi cell.
#[derive(Debug, Clone, Copy, Default)]
struct Cell {
    rgb: [f64; 3],
    /// Σ e·d.
    moment: DVec3,
    /// Σ e.
    energy: f64,
    /// The cell's pixel with the largest e·(1 − d·s), s its seed: where a light that
    /// lost its cell is re-seeded, in the cell with the largest spread.
    far: (f64, DVec3),
    /// Columns and rows of its pixels with energy (x0, y0, x1, y1), half-open.
    bounds: Option<(u32, u32, u32, u32)>,
}

impl Cell {
    fn add(&mut self, other: &Cell) {
        for c in 0..3 {
            self.rgb[c] += other.rgb[c];
        }
        self.moment += other.moment;
        self.energy += other.energy;
        if other.far.0 > self.far.0 {
            self.far = other.far;
        }
        self.bounds = match (self.bounds, other.bounds) {
            (Some(a), Some(b)) => Some((a.0.min(b.0), a.1.min(b.1), a.2.max(b.2), a.3.max(b.3))),
            (a, b) => a.or(b),
        };
    }

    /// Σ e·|d − ĉ|² = 2(Σ e − |Σ e·d|) for unit d, ĉ the centroid.
    fn spread(&self) -> f64 {
        2.0 * (self.energy - self.moment.length())
    }
}

/// The block grid of a W×H frame and each block's cone: centre direction and angular
/// radius (the largest angle to a pixel centre of the block).
struct Blocks {
    columns: usize,
    rows: usize,
    cones: Vec<(DVec3, f64)>,
}

impl Blocks {
    fn new(angles: &PixelAngles, width: usize, height: usize) -> Self {
        let (columns, rows) = (width.div_ceil(BLOCK), height.div_ceil(BLOCK));
        let mut cones = Vec::with_capacity(columns * rows);
        for by in 0..rows {
            for bx in 0..columns {
                let (xs, ys) = block_span(bx, by, width, height);
                let centre = sphere::direction_from_uv(
                    (xs.start + xs.end) as f64 * 0.5 / width as f64,
                    (ys.start + ys.end) as f64 * 0.5 / height as f64,
                );
                // The farthest pixel centre from the block's centre is on its border, at a
                // corner or (an arc of latitude bulging towards the pole) mid-edge.
                let (x0, x1, y0, y1) = (xs.start, xs.end - 1, ys.start, ys.end - 1);
                let (xm, ym) = ((x0 + x1) / 2, (y0 + y1) / 2);
                let radius = [x0, xm, xm + (x1 - x0) % 2, x1]
                    .iter()
                    .flat_map(|&x| [y0, ym, ym + (y1 - y0) % 2, y1].map(move |y| (x, y)))
                    .map(|(x, y)| sphere::angle_between(centre, angles.direction(x, y)))
                    .fold(0.0, f64::max);
                // A little more, so that neither rounding nor a bulging edge leaves out the nearest light.
                cones.push((centre, radius * 1.01 + 1e-9));
            }
        }
        Blocks {
            columns,
            rows,
            cones,
        }
    }
}

fn block_span(
    bx: usize,
    by: usize,
    width: usize,
    height: usize,
) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
    (
        bx * BLOCK..((bx + 1) * BLOCK).min(width),
        by * BLOCK..((by + 1) * BLOCK).min(height),
    )
}

/// The lights a pixel of a block with cone (c, r) may be nearest to: every seed within
/// a* + 2r of c, a* the angle from c to its nearest seed; in seed order.
fn candidates(cone: (DVec3, f64), seeds: &[DVec3], out: &mut Vec<usize>) {
    out.clear();
    let angles: Vec<f64> = seeds
        .iter()
        .map(|s| sphere::angle_between(cone.0, *s))
        .collect();
    let nearest = angles.iter().cloned().fold(f64::INFINITY, f64::min);
    let reach = nearest + 2.0 * cone.1;
    out.extend((0..seeds.len()).filter(|&i| angles[i] <= reach));
}

/// One Lloyd assignment of points (direction, rgb, energy) to their nearest seeds, as
/// [`assign`] does for pixels.
fn assign_points(points: &[(DVec3, [f64; 3], f64)], seeds: &[DVec3]) -> Vec<Cell> {
    let chunk = |part: &[(DVec3, [f64; 3], f64)]| -> Vec<Cell> {
        let mut cells = vec![Cell::default(); seeds.len()];
        for &(d, rgb, e) in part {
            let mut best = (f64::NEG_INFINITY, 0);
            for (i, s) in seeds.iter().enumerate() {
                let c = d.dot(*s);
                if c > best.0 {
                    best = (c, i);
                }
            }
            let cell = &mut cells[best.1];
            for c in 0..3 {
                cell.rgb[c] += rgb[c];
            }
            cell.moment += d * e;
            cell.energy += e;
            let far = e * (1.0 - best.0);
            if far > cell.far.0 {
                cell.far = (far, d);
            }
        }
        cells
    };
    let parts: Vec<Vec<Cell>> = points.par_chunks(1024).map(chunk).collect();
    let mut cells = vec![Cell::default(); seeds.len()];
    for part in &parts {
        for (acc, c) in cells.iter_mut().zip(part) {
            acc.add(c);
        }
    }
    cells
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

/// One Lloyd assignment: each pixel with energy goes to its nearest seed (largest d·s, the
/// first on ties), and each seed's cell sums are returned.
fn assign(probe: &Probe, angles: &PixelAngles, blocks: &Blocks, seeds: &[DVec3]) -> Vec<Cell> {
    let (w, h) = (probe.width(), probe.height());
    let d_omega = sphere::row_solid_angles(w, h);
    let band = |by: usize| -> Vec<Cell> {
        let mut cells = vec![Cell::default(); seeds.len()];
        let mut near = Vec::new();
        for bx in 0..blocks.columns {
            let (xs, ys) = block_span(bx, by, w, h);
            candidates(blocks.cones[by * blocks.columns + bx], seeds, &mut near);
            for y in ys {
                for x in xs.clone() {
                    let p = probe.at(x, y);
                    let e = probe.y(p) * d_omega[y];
                    if p == [0.0; 3] {
                        continue;
                    }
                    let d = angles.direction(x, y);
                    let mut best = (f64::NEG_INFINITY, near[0]);
                    for &i in &near {
                        let c = d.dot(seeds[i]);
                        if c > best.0 {
                            best = (c, i);
                        }
                    }
                    let cell = &mut cells[best.1];
                    for c in 0..3 {
                        cell.rgb[c] += p[c] as f64 * d_omega[y];
                    }
                    cell.moment += d * e;
                    cell.energy += e;
                    let far = e * (1.0 - best.0);
                    if far > cell.far.0 {
                        cell.far = (far, d);
                    }
                    if e > 0.0 {
                        let (x, y) = (x as u32, y as u32);
                        cell.bounds = Some(match cell.bounds {
                            Some(b) => (b.0.min(x), b.1.min(y), b.2.max(x + 1), b.3.max(y + 1)),
                            None => (x, y, x + 1, y + 1),
                        });
                    }
                }
            }
        }
        cells
    };
    let bands: Vec<Vec<Cell>> = (0..blocks.rows).into_par_iter().map(band).collect();
    let mut cells = vec![Cell::default(); seeds.len()];
    for b in &bands {
        for (acc, c) in cells.iter_mut().zip(b) {
            acc.add(c);
        }
    }
    cells
}

/// [`refine`], kept only where it lowers the diffuse error against `reference` (the
/// error [`super::adaptive`] measures): refinement never makes its start worse.
#[must_use]
pub fn refine_no_worse(
    probe: &Probe,
    lights: &[Light],
    iterations: usize,
    reference: &super::adaptive::ErrorReference,
) -> Vec<Light> {
    let refined = refine(probe, lights, iterations);
    if refined.len() == lights.len() && reference.error(&refined) <= reference.error(lights) {
        refined
    } else {
        lights.to_vec()
    }
}

/// `lights` refined by up to `iterations` Lloyd iterations on a sanitised probe (see the
/// module). Every light keeps a cell: a light whose cell holds no energy is moved, before
/// the next iteration, to the far pixel of the cell with the largest spread (each such
/// light to a different cell, largest first). The refinement stops early when no light
/// moves more than [`TOLERANCE`]. A light's `region` becomes the bounding box of its cell's
/// pixels with energy (a cell is not a rectangle; a cell across the seam spans the width).
/// Lights whose cell is still empty at the end (a frame with fewer pixels with energy than
/// lights) are dropped. The result sums to ∫ L dΩ.
#[must_use]
pub fn refine(probe: &Probe, lights: &[Light], iterations: usize) -> Vec<Light> {
    if iterations == 0 || lights.is_empty() {
        return lights.to_vec();
    }
    let (w, h) = (probe.width(), probe.height());
    let angles = PixelAngles::new(w, h);
    let blocks = Blocks::new(&angles, w, h);
    let points: Vec<(DVec3, [f64; 3], f64)> = super::adaptive::downsample(probe, COARSE)
        .into_iter()
        .map(|l| {
            let w = probe.luminance();
            let e = (w[0] * l.rgb[0] + w[1] * l.rgb[1] + w[2] * l.rgb[2]).max(0.0);
            (l.direction, l.rgb, e)
        })
        .collect();
    let mut seeds: Vec<DVec3> = lights.iter().map(|l| l.direction).collect();
    // Iterations on the coarse points, the last one's seeds from every pixel.
    for _ in 1..iterations {
        let cells = assign_points(&points, &seeds);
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
            Light {
                direction: c.moment.try_normalize().unwrap_or(*s),
                rgb: c.rgb,
                region: Region::new(x0, y0, x1, y1),
            }
        })
        .collect()
}
