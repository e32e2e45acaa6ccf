//! Per-block sums for placing lights: each B×B block's Σ L dΩ per channel and Σ Y dΩ · d,
//! built row by row as a frame arrives, so that a region's whole blocks are read, not
//! summed.

use crate::sphere::{self, PixelAngles};
use glam::DVec3;

/// The block side B of the coarse tables, in pixels.
pub const BLOCK: usize = 16;

/// The sums over a region that define its light.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct RegionSums {
    /// Σ L·dΩ per channel.
    pub(crate) rgb: [f64; 3],
    /// Σ e·d with e = Y·dΩ and d the pixel direction.
    pub(crate) weighted_direction: DVec3,
    /// Σ e.
    pub(crate) energy: f64,
}

impl RegionSums {
    /// Adds one row's kernel sums ([`accumulate_row`] with weight 1) at polar angle θ and
    /// pixel solid angle dΩ.
    #[inline]
    pub(crate) fn add_row(
        &mut self,
        [r, g, b, y, y_sin, y_cos]: [f64; 6],
        st: f64,
        ct: f64,
        d_omega: f64,
    ) {
        self.rgb[0] += r * d_omega;
        self.rgb[1] += g * d_omega;
        self.rgb[2] += b * d_omega;
        self.energy += y * d_omega;
        self.weighted_direction +=
            sphere::row_weighted_direction(st, ct, y, y_sin, y_cos) * d_omega;
    }

    /// Adds another part's sums.
    #[inline]
    pub(crate) fn add(&mut self, o: &RegionSums) {
        for ch in 0..3 {
            self.rgb[ch] += o.rgb[ch];
        }
        self.energy += o.energy;
        self.weighted_direction += o.weighted_direction;
    }
}

/// The placement's sums over every [`BLOCK`]×[`BLOCK`] block of a frame (the last block
/// column and row may be narrower), filled while the rows stream in. A region's light then
/// needs the frame's pixels only along its edges, where it cuts through blocks.
#[derive(Debug, Clone, Default)]
pub struct PlacementBlocks {
    width: usize,
    height: usize,
    /// Blocks per row of blocks.
    pub(crate) bw: usize,
    /// The sums of every block, row-major, complete for the block rows above `rows_in`.
    pub(crate) blocks: Vec<RegionSums>,
    /// The current row of blocks, as it fills.
    band: Vec<RegionSums>,
    /// The frame's pixel angles (kept while the size stays).
    angles: Option<PixelAngles>,
    rows_in: usize,
}

impl PlacementBlocks {
    /// Starts the sums of a `width × height` frame, reusing memory.
    pub fn begin(&mut self, width: usize, height: usize) {
        let fits = |a: &PixelAngles| a.sin_lon.len() == width && a.sin_theta.len() == height;
        if !self.angles.as_ref().is_some_and(fits) {
            self.angles = Some(PixelAngles::new(width, height));
        }
        self.width = width;
        self.height = height;
        self.bw = width.div_ceil(BLOCK);
        self.blocks.clear();
        self.blocks
            .resize(self.bw * height.div_ceil(BLOCK), RegionSums::default());
        self.band.clear();
        self.band.resize(self.bw, RegionSums::default());
        self.rows_in = 0;
    }

    /// Adds the next row (sanitised) with its pixels' energies e = Y·dΩ (as the energy
    /// table has them), dΩ the row's pixel solid angle. Rows beyond the height given to
    /// `begin` are ignored.
    #[inline(always)]
    pub fn push_row(&mut self, row: &[[f32; 3]], energies: &[f64], d_omega: f64) {
        let y = self.rows_in;
        let Some(angles) = self.angles.as_ref() else {
            return;
        };
        if y >= self.height || row.len() != self.width || energies.len() != self.width {
            return;
        }
        let (st, ct) = (angles.sin_theta[y], angles.cos_theta[y]);
        for ((((band, px), e), sin), cos) in self
            .band
            .iter_mut()
            .zip(row.chunks(BLOCK))
            .zip(energies.chunks(BLOCK))
            .zip(angles.sin_lon.chunks(BLOCK))
            .zip(angles.cos_lon.chunks(BLOCK))
        {
            let [r, g, b] = channel_sums(px);
            let [e, e_sin, e_cos] = energy_sums(e, sin, cos);
            band.rgb[0] += r * d_omega;
            band.rgb[1] += g * d_omega;
            band.rgb[2] += b * d_omega;
            band.energy += e;
            band.weighted_direction += sphere::row_weighted_direction(st, ct, e, e_sin, e_cos);
        }
        let y1 = y + 1;
        if y1 % BLOCK == 0 || y1 == self.height {
            let by = y / BLOCK;
            for (block, band) in self.blocks[by * self.bw..(by + 1) * self.bw]
                .iter_mut()
                .zip(&mut self.band)
            {
                *block = std::mem::take(band);
            }
        }
        self.rows_in = y1;
    }

    /// The bytes the sums hold.
    #[must_use]
    pub fn bytes(&self) -> usize {
        (self.blocks.capacity() + self.band.capacity()) * std::mem::size_of::<RegionSums>()
            + self.angles.as_ref().map_or(0, |a| {
                (a.sin_lon.capacity()
                    + a.cos_lon.capacity()
                    + a.sin_theta.capacity()
                    + a.cos_theta.capacity())
                    * 8
            })
    }

    /// Whether these are the complete sums of a `width × height` frame.
    pub(crate) fn complete_for(&self, width: usize, height: usize) -> bool {
        self.width == width && self.height == height && self.rows_in == height && height > 0
    }

    /// The whole blocks inside [x0, x1) × [y0, y1), as pixel ranges on block edges (or the
    /// frame's edge); empty ranges where none fit.
    pub(crate) fn interior(
        &self,
        (x0, x1): (usize, usize),
        (y0, y1): (usize, usize),
    ) -> ((usize, usize), (usize, usize)) {
        let span = |lo: usize, hi: usize, size: usize| {
            let a = lo.next_multiple_of(BLOCK);
            let b = if hi == size { hi } else { hi / BLOCK * BLOCK };
            if a < b {
                (a, b)
            } else {
                (hi, hi)
            }
        };
        (span(x0, x1, self.width), span(y0, y1, self.height))
    }
}

/// Σ R, Σ G, Σ B over pixels, in f64: the samples in twelve lanes (four pixels' worth,
/// lane k holding every sample ≡ k mod 12), which the compiler vectorises; the lanes of a
/// channel are added in a fixed order.
#[inline(always)]
fn channel_sums(px: &[[f32; 3]]) -> [f64; 3] {
    const LANES: usize = 12;
    let whole = px.len() / 4 * 4;
    let mut l = [0.0f64; LANES];
    for q in px[..whole].as_flattened().chunks_exact(LANES) {
        for k in 0..LANES {
            l[k] += q[k] as f64;
        }
    }
    let mut rest = [0.0f64; 3];
    for p in &px[whole..] {
        for c in 0..3 {
            rest[c] += p[c] as f64;
        }
    }
    [0, 1, 2].map(|c| ((l[c] + l[c + 3]) + (l[c + 6] + l[c + 9])) + rest[c])
}

/// Σ e, Σ e sin λ and Σ e cos λ over pixels, in four lanes (pixel i in lane i mod 4)
/// added in a fixed order.
#[inline(always)]
fn energy_sums(e: &[f64], sin: &[f64], cos: &[f64]) -> [f64; 3] {
    const LANES: usize = 4;
    let n = e.len().min(sin.len()).min(cos.len());
    let whole = n / LANES * LANES;
    let mut l = [[0.0f64; LANES]; 3];
    for ((e, s), c) in e[..whole]
        .chunks_exact(LANES)
        .zip(sin[..whole].chunks_exact(LANES))
        .zip(cos[..whole].chunks_exact(LANES))
    {
        for j in 0..LANES {
            l[0][j] += e[j];
            l[1][j] += e[j] * s[j];
            l[2][j] += e[j] * c[j];
        }
    }
    for (j, i) in (whole..n).enumerate() {
        l[0][j] += e[i];
        l[1][j] += e[i] * sin[i];
        l[2][j] += e[i] * cos[i];
    }
    l.map(|l| (l[0] + l[1]) + (l[2] + l[3]))
}
