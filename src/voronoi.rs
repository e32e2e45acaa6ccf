//! Voronoi cells of seeds on a lat-long frame: every pixel's energy goes to the seed
//! nearest it by angle (largest d·s, the first on ties), and each cell sums its rgb
//! Σ L·dΩ, its energy Σ e and its moment Σ e·d (e = Y·dΩ). One such assignment is a Lloyd
//! step: `--refine` iterates it ([`crate::cut::refine`]), and `smooth --frames` takes one
//! from its smoothed seeds ([`crate::temporal::smooth::reintegrate`]).
//!
//! The nearest seed is found per block of [`BLOCK`]×[`BLOCK`] pixels: with c the block's
//! centre direction, r the largest angle from c to a pixel of the block and a* the angle
//! from c to its nearest seed, a pixel's nearest seed is within a* + 2r of c (triangle
//! inequality), so only those seeds are tested. That is a handful per block, not N per
//! pixel. Block rows run in parallel and are summed in a fixed order, so the result does
//! not depend on the thread count.

use crate::probe::Probe;
use crate::sphere::{self, PixelAngles};
use glam::DVec3;
use rayon::prelude::*;

/// Side of the pixel blocks that share a candidate list.
pub const BLOCK: usize = 8;

/// The energy sums of one Voronoi cell.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Cell {
    pub(crate) rgb: [f64; 3],
    /// Σ e·d.
    pub(crate) moment: DVec3,
    /// Σ e.
    pub(crate) energy: f64,
    /// The cell's pixel with the largest e·(1 − d·s), s its seed: where a light that
    /// lost its cell is re-seeded, in the cell with the largest spread.
    pub(crate) far: (f64, DVec3),
    /// Columns and rows of its pixels with energy (x0, y0, x1, y1), half-open.
    pub(crate) bounds: Option<(u32, u32, u32, u32)>,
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
    pub(crate) fn spread(&self) -> f64 {
        2.0 * (self.energy - self.moment.length())
    }
}

/// The block grid of a W×H frame and each block's cone: centre direction and angular
/// radius (the largest angle to a pixel centre of the block).
pub(crate) struct Blocks {
    width: usize,
    height: usize,
    columns: usize,
    rows: usize,
    cones: Vec<(DVec3, f64)>,
}

/// The blocks of the last two frame sizes (a sequence's frames and their coarse copies),
/// so that a sequence's cones are made once.
static BLOCKS: std::sync::Mutex<Vec<std::sync::Arc<Blocks>>> = std::sync::Mutex::new(Vec::new());

impl Blocks {
    /// The blocks of a W×H frame, made once per size.
    pub(crate) fn cached(
        angles: &PixelAngles,
        width: usize,
        height: usize,
    ) -> std::sync::Arc<Blocks> {
        let mut cache = BLOCKS
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(b) = cache
            .iter()
            .find(|b| (b.width, b.height) == (width, height))
        {
            return b.clone();
        }
        let b = std::sync::Arc::new(Blocks::new(angles, width, height));
        if cache.len() == 2 {
            cache.remove(0);
        }
        cache.push(b.clone());
        b
    }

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
            width,
            height,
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
fn candidates(cone: (DVec3, f64), seeds: &[DVec3], out: &mut Vec<usize>, dots: &mut Vec<f64>) {
    out.clear();
    dots.clear();
    dots.extend(seeds.iter().map(|s| cone.0.dot(*s)));
    let nearest = dots
        .iter()
        .cloned()
        .fold(f64::NEG_INFINITY, f64::max)
        .clamp(-1.0, 1.0);
    let reach = nearest.acos() + 2.0 * cone.1;
    if reach >= std::f64::consts::PI {
        out.extend(0..seeds.len());
        return;
    }
    // A little below cos(reach), so that rounding never leaves out the nearest light.
    let threshold = reach.cos() - 1e-12;
    out.extend((0..seeds.len()).filter(|&i| dots[i] >= threshold));
}

/// One Lloyd assignment: each pixel with energy goes to its nearest seed (largest d·s, the
/// first on ties), and each seed's cell sums are returned.
pub(crate) fn assign(
    probe: &Probe,
    angles: &PixelAngles,
    blocks: &Blocks,
    seeds: &[DVec3],
) -> Vec<Cell> {
    let (w, h) = (probe.width(), probe.height());
    let d_omega = sphere::row_solid_angles(w, h);
    let band = |by: usize| -> Vec<Cell> {
        let mut cells = vec![Cell::default(); seeds.len()];
        let (mut near, mut dots) = (Vec::new(), Vec::new());
        for bx in 0..blocks.columns {
            let (xs, ys) = block_span(bx, by, w, h);
            candidates(
                blocks.cones[by * blocks.columns + bx],
                seeds,
                &mut near,
                &mut dots,
            );
            for y in ys {
                for x in xs.clone() {
                    let p = probe.at(x, y);
                    if p == [0.0; 3] {
                        continue;
                    }
                    let e = probe.y(p) * d_omega[y];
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

/// What [`voronoi_cells`] gives of one cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellSums {
    /// Σ L·dΩ per channel.
    pub rgb: [f64; 3],
    /// The direction of its energy centroid (None without energy).
    pub centroid: Option<DVec3>,
    /// |Σ e·d|, e = Y·dΩ.
    pub resultant: f64,
    /// Σ e.
    pub energy: f64,
}

/// One Lloyd step from `seeds` on every pixel of a sanitised probe: each pixel goes to
/// its nearest seed (largest d·s, the first on ties), and seed i gets its cell's
/// rgb_i = Σ L·dΩ, the direction of its energy centroid (None for a cell without
/// energy) and the sums its lobe comes from. What `smooth --frames` gives its smoothed directions
/// ([`crate::temporal::smooth::reintegrate`]).
#[must_use]
pub fn voronoi_cells(probe: &Probe, seeds: &[DVec3]) -> Vec<CellSums> {
    if seeds.is_empty() {
        return Vec::new();
    }
    let (w, h) = (probe.width(), probe.height());
    let angles = PixelAngles::new(w, h);
    let blocks = Blocks::cached(&angles, w, h);
    assign(probe, &angles, &blocks, seeds)
        .into_iter()
        .map(|c| CellSums {
            rgb: c.rgb,
            centroid: c.moment.try_normalize(),
            resultant: c.moment.length(),
            energy: c.energy,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One Lloyd step's cells match a brute-force pass (every pixel against every seed) to
    /// rounding: the same pixels in each cell, so the same rgb and centroid.
    #[test]
    fn voronoi_cells_match_every_pixel_against_every_seed() {
        let mut rng = crate::testing::Lcg(7);
        for (w, h, n) in [(64usize, 32usize, 7usize), (96, 48, 300)] {
            let mut probe = Probe::constant(w, h, [0.0; 3]);
            for p in probe.rgb.iter_mut() {
                // A quarter of the pixels black, the rest random colours.
                if rng.next_f32() > 0.25 {
                    *p = [rng.next_f32(), rng.next_f32(), 4.0 * rng.next_f32()];
                }
            }
            let seeds: Vec<DVec3> = sphere::fibonacci_sphere(n)
                .into_iter()
                .map(|d| (d + DVec3::new(0.03, -0.02, 0.01)).normalize())
                .collect();
            let angles = PixelAngles::new(w, h);
            let d_omega = sphere::row_solid_angles(w, h);
            let mut rgb = vec![[0.0f64; 3]; n];
            let mut moment = vec![DVec3::ZERO; n];
            for y in 0..h {
                for x in 0..w {
                    let p = probe.at(x, y);
                    let d = angles.direction(x, y);
                    let mut best = (f64::NEG_INFINITY, 0);
                    for (i, s) in seeds.iter().enumerate() {
                        if d.dot(*s) > best.0 {
                            best = (d.dot(*s), i);
                        }
                    }
                    for c in 0..3 {
                        rgb[best.1][c] += p[c] as f64 * d_omega[y];
                    }
                    moment[best.1] += d * probe.y(p) * d_omega[y];
                }
            }
            let cells = voronoi_cells(&probe, &seeds);
            assert_eq!(cells.len(), n);
            for (i, cell) in cells.iter().enumerate() {
                for c in 0..3 {
                    assert!((cell.rgb[c] - rgb[i][c]).abs() <= 1e-12 * rgb[i][c].max(1e-300));
                }
                let r = moment[i].length();
                assert!((cell.resultant - r).abs() <= 1e-12 * r.max(1e-300));
                match (cell.centroid, moment[i].try_normalize()) {
                    (Some(a), Some(b)) => assert!(a.dot(b) > 1.0 - 1e-12, "{w}×{h}, seed {i}"),
                    (None, None) => {}
                    other => panic!("{w}×{h}, seed {i}: {other:?}"),
                }
            }
        }
        assert!(voronoi_cells(&Probe::constant(8, 4, [1.0; 3]), &[]).is_empty());
    }

    /// The nearest light among a block's candidates is the nearest of all lights, for
    /// every pixel, at the poles and the seam too.
    #[test]
    fn block_candidates_always_hold_the_nearest_light() {
        for (w, h, n) in [(64usize, 32usize, 7usize), (256, 128, 64), (40, 20, 300)] {
            let angles = PixelAngles::new(w, h);
            let blocks = Blocks::new(&angles, w, h);
            let seeds: Vec<DVec3> = sphere::fibonacci_sphere(n)
                .into_iter()
                .map(|d| (d + DVec3::new(0.01, 0.02, -0.03)).normalize())
                .collect();
            let (mut near, mut dots) = (Vec::new(), Vec::new());
            let first_max = |ids: &mut dyn Iterator<Item = usize>, d: DVec3| {
                let mut best = (f64::NEG_INFINITY, usize::MAX);
                for i in ids {
                    let c = d.dot(seeds[i]);
                    if c > best.0 {
                        best = (c, i);
                    }
                }
                best.1
            };
            for by in 0..blocks.rows {
                for bx in 0..blocks.columns {
                    candidates(
                        blocks.cones[by * blocks.columns + bx],
                        &seeds,
                        &mut near,
                        &mut dots,
                    );
                    let (xs, ys) = block_span(bx, by, w, h);
                    for y in ys {
                        for x in xs.clone() {
                            let d = angles.direction(x, y);
                            assert_eq!(
                                first_max(&mut near.iter().copied(), d),
                                first_max(&mut (0..n), d),
                                "{w}×{h}, {n} lights, pixel ({x}, {y})"
                            );
                        }
                    }
                }
            }
        }
    }
}
