//! Summed-area tables over a lat-long frame.
//!
//! `S(x, y) = Σ_{x' < x, y' < y} e(x', y')`, stored (W+1)×(H+1) with a zero first row and
//! column, so the sum over the half-open region [x0, x1) × [y0, y1) is
//! `S(x1, y1) − S(x0, y1) − S(x1, y0) + S(x0, y0)`: four reads, any region size.

use super::Region;
use crate::probe::{luminance, Probe};
use crate::sphere;

/// A summed-area table of one quantity per pixel, accumulated in f64.
#[derive(Debug, Clone)]
pub struct SummedArea {
    width: usize,
    height: usize,
    table: Vec<f64>,
}

impl SummedArea {
    /// The table of `value(x, y)` over a `width × height` grid.
    pub fn new(width: usize, height: usize, mut value: impl FnMut(usize, usize) -> f64) -> Self {
        let stride = width + 1;
        let mut table = vec![0.0f64; stride * (height + 1)];
        for y in 0..height {
            let mut row = 0.0f64;
            for x in 0..width {
                row += value(x, y);
                table[(y + 1) * stride + x + 1] = table[y * stride + x + 1] + row;
            }
        }
        SummedArea {
            width,
            height,
            table,
        }
    }

    /// Σ of the quantity over the half-open region.
    #[inline]
    pub fn sum(&self, r: Region) -> f64 {
        let s = self.width + 1;
        let t = &self.table;
        let (x0, y0, x1, y1) = (r.x0 as usize, r.y0 as usize, r.x1 as usize, r.y1 as usize);
        (t[y1 * s + x1] - t[y1 * s + x0]) - (t[y0 * s + x1] - t[y0 * s + x0])
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
    }
}

/// The tables the cut consults: the energy e = Y·dΩ of every pixel (f64), and the exact
/// count of pixels whose energy is positive (u32), which decides whether a region can be
/// split without leaving a side with no light in it.
#[derive(Debug, Clone)]
pub struct EnergyTable {
    width: usize,
    height: usize,
    energy: Vec<f64>,
    count: Vec<u32>,
}

impl EnergyTable {
    /// Builds both tables in one pass over a sanitised probe (no negative or non-finite
    /// samples). Energy per pixel is e = Y·dΩ with dΩ = (2π/W)(π/H)·sin θ.
    pub fn new(probe: &Probe) -> Self {
        let (w, h) = (probe.width, probe.height);
        let stride = w + 1;
        let d_omega = sphere::row_solid_angles(w, h);
        let mut energy = vec![0.0f64; stride * (h + 1)];
        let mut count = vec![0u32; stride * (h + 1)];
        for (y, row) in probe.rgb.chunks_exact(w.max(1)).take(h).enumerate() {
            let mut row_energy = 0.0f64;
            let mut row_count = 0u32;
            let (above, here) = energy.split_at_mut((y + 1) * stride);
            let above = &above[y * stride..];
            let (count_above, count_here) = count.split_at_mut((y + 1) * stride);
            let count_above = &count_above[y * stride..];
            for (x, &p) in row.iter().enumerate() {
                let e = luminance(p) * d_omega[y];
                row_energy += e;
                row_count += u32::from(e > 0.0);
                here[x + 1] = above[x + 1] + row_energy;
                count_here[x + 1] = count_above[x + 1] + row_count;
            }
        }
        EnergyTable {
            width: w,
            height: h,
            energy,
            count,
        }
    }

    /// Σ e over the region (radiance-weighted solid angle, luminance units × sr).
    #[inline]
    pub fn energy(&self, r: Region) -> f64 {
        let s = self.width + 1;
        let t = &self.energy;
        let (x0, y0, x1, y1) = (r.x0 as usize, r.y0 as usize, r.x1 as usize, r.y1 as usize);
        (t[y1 * s + x1] - t[y1 * s + x0]) - (t[y0 * s + x1] - t[y0 * s + x0])
    }

    /// Number of pixels in the region with positive energy (exact).
    #[inline]
    pub fn count(&self, r: Region) -> u32 {
        let s = self.width + 1;
        let t = &self.count;
        let (x0, y0, x1, y1) = (r.x0 as usize, r.y0 as usize, r.x1 as usize, r.y1 as usize);
        // Wrapping arithmetic: the inclusion–exclusion result is exact and non-negative.
        t[y1 * s + x1]
            .wrapping_sub(t[y1 * s + x0])
            .wrapping_sub(t[y0 * s + x1])
            .wrapping_add(t[y0 * s + x0])
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
    }

    /// The whole frame as a region.
    pub fn full(&self) -> Region {
        Region::new(0, 0, self.width as u32, self.height as u32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn region_sums_match_direct_sums() {
        let (w, h) = (37, 19);
        let v = |x: usize, y: usize| ((x * 7 + y * 13) % 11) as f64 + 0.25;
        let sat = SummedArea::new(w, h, v);
        for r in [
            Region::new(0, 0, 37, 19),
            Region::new(3, 4, 4, 5),
            Region::new(10, 0, 30, 19),
            Region::new(5, 5, 5, 9),
        ] {
            let mut direct = 0.0;
            for y in r.y0..r.y1 {
                for x in r.x0..r.x1 {
                    direct += v(x as usize, y as usize);
                }
            }
            assert_eq!(sat.sum(r), direct, "{r:?}");
        }
    }

    #[test]
    fn counts_are_exact() {
        let mut p = Probe::constant(8, 4, [0.0; 3]);
        *p.at_mut(1, 1) = [1.0, 1.0, 1.0];
        *p.at_mut(6, 3) = [0.0, 0.0, 1e-30];
        let t = EnergyTable::new(&p);
        assert_eq!(t.count(t.full()), 2);
        assert_eq!(t.count(Region::new(0, 0, 4, 4)), 1);
        assert_eq!(t.count(Region::new(2, 0, 6, 4)), 0);
        assert!(t.energy(Region::new(6, 3, 7, 4)) > 0.0);
    }
}
