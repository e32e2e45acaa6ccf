//! Probe mappings other than lat-long, and their resampling into the lat-long that is cut.
//!
//! Debevec's angular map (RADIANCE's `angmap.cal`) and a mirror ball photographed from +Z
//! share one form. With u = (x + ½)/S, v = (y + ½)/S on an S×S image:
//! a = 2u − 1, b = 1 − 2v, r = √(a² + b²) ≤ 1 (pixels outside the disc are ignored);
//! the angle from +Z is α = π r (angular) or α = 2 asin r (mirror ball);
//! direction = (a sin α / r, b sin α / r, cos α).
//! So +Z is at the centre, +Y up and image right is +X: the physical handedness of a
//! reflection, where a lat-long image has +X to the left of its +Z centre.
//!
//! Solid angle per unit image area (a, b): dΩ = π sin(π r) / r da db for the angular map
//! and dΩ = 4 da db for the mirror ball (a mirror ball maps equal areas of the image to equal
//! solid angles).
//!
//! Resampling splats: every input pixel whose centre is in the disc has its energy L·dΩ
//! split over sub-samples spread across the pixel (enough that each covers less than a
//! lat-long pixel; those past the rim are pulled onto it), and each sub-sample's share goes
//! to the lat-long pixel its direction falls in. The lat-long
//! radiance is the deposited energy over that pixel's solid angle, so ∫ L dΩ is the input's
//! exactly (up to rounding), and a one-pixel sun stays one bright spot.

use crate::probe::Probe;
use crate::sphere;
use glam::DVec3;
use std::f64::consts::PI;

/// How a frame's pixels map to directions.
/// (The variants' comments are the command line's help; [`crate::sphere`] has the
/// lat-long convention.)
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Mapping {
    /// OpenEXR's lat-long (equirectangular) map, width = 2 × height
    #[default]
    Latlong,
    /// Debevec's angular map: angle from +Z proportional to the distance from the centre
    Angular,
    /// A mirror ball photographed from +Z: angle from +Z = 2 asin r
    Mirrorball,
}

impl Mapping {
    /// The name used on the command line and in lights files.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Mapping::Latlong => "latlong",
            Mapping::Angular => "angular",
            Mapping::Mirrorball => "mirrorball",
        }
    }

    /// Angle α from +Z at radius r ∈ [0, 1] of the disc.
    fn alpha(self, r: f64) -> f64 {
        match self {
            Mapping::Angular => PI * r,
            Mapping::Mirrorball => 2.0 * r.min(1.0).asin(),
            Mapping::Latlong => f64::NAN,
        }
    }

    /// Solid angle per unit area of the disc's (a, b) plane at radius r.
    fn density(self, r: f64) -> f64 {
        match self {
            Mapping::Angular if r > 1e-12 => PI * (PI * r).sin() / r,
            Mapping::Angular => PI * PI,
            Mapping::Mirrorball => 4.0,
            Mapping::Latlong => f64::NAN,
        }
    }

    /// Direction of disc position (a, b), r = √(a² + b²) ≤ 1.
    #[must_use]
    pub fn disc_direction(self, a: f64, b: f64) -> DVec3 {
        let r = (a * a + b * b).sqrt();
        if r < 1e-15 {
            return DVec3::Z;
        }
        let (s, c) = self.alpha(r).sin_cos();
        DVec3::new(a * s / r, b * s / r, c)
    }

    /// [`disc_direction`](Self::disc_direction) without inverse trigonometry for the mirror
    /// ball: with α = 2 asin r, sin α = 2r√(1 − r²) and cos α = 1 − 2r².
    fn disc_direction_fast(self, a: f64, b: f64) -> DVec3 {
        match self {
            Mapping::Mirrorball => {
                let r2 = (a * a + b * b).min(1.0);
                // On the rim (−Z), a trace of (a, b) keeps the side it came from, so its
                // energy spreads over the pixels around −Z as the exact angles' rounding did.
                let q = 2.0 * (1.0 - r2).sqrt().max(1e-16);
                DVec3::new(a * q, b * q, 1.0 - 2.0 * r2)
            }
            _ => self.disc_direction(a, b),
        }
    }

    /// The `ka × kb` sub-samples (`ka` along a, `kb` along b) of pixel (x, y) of an S×S
    /// disc image: disc position (a, b) (pulled onto the rim where it lies past it) and
    /// solid angle. None for a pixel whose centre is outside the disc.
    fn subsamples(
        self,
        x: usize,
        y: usize,
        size: usize,
        (ka, kb): (usize, usize),
    ) -> Option<impl Iterator<Item = (f64, f64, f64)>> {
        let px = 2.0 / size as f64;
        let (ca, cb) = (-1.0 + (x as f64 + 0.5) * px, 1.0 - (y as f64 + 0.5) * px);
        if ca * ca + cb * cb > 1.0 {
            return None;
        }
        let (sub_a, sub_b) = (px / ka as f64, px / kb as f64);
        Some((0..ka * kb).map(move |n| {
            let (i, j) = (n % ka, n / ka);
            let a = -1.0 + x as f64 * px + (i as f64 + 0.5) * sub_a;
            let b = 1.0 - y as f64 * px - (j as f64 + 0.5) * sub_b;
            let r = (a * a + b * b).sqrt();
            let s = if r > 1.0 { 1.0 / r } else { 1.0 };
            (a * s, b * s, self.density(r.min(1.0)) * sub_a * sub_b)
        }))
    }

    /// Solid angle of pixel (x, y) of an S×S disc image (0 outside the disc), integrated
    /// over `k × k` sub-samples.
    #[must_use]
    pub fn pixel_solid_angle(self, x: usize, y: usize, size: usize, k: usize) -> f64 {
        self.subsamples(x, y, size, (k, k))
            .map_or(0.0, |s| s.map(|(_, _, o)| o).sum())
    }
}

/// The lat-long height used for an S×S disc image: H = S/2 (at least 1), so the lat-long's
/// pixel angle π/H matches the angular map's 2π/S at its centre.
#[must_use]
pub fn latlong_height(size: usize) -> usize {
    (size / 2).max(1)
}

/// Sub-samples of disc pixel (x, y) along a and along b: enough that neighbouring
/// sub-samples, along either axis, are less than half a lat-long pixel apart where the pixel
/// lands (narrow lat-long pixels near the poles ask for more), from 2 up to 32 each. The
/// axes are counted apart: a pixel near the rim is long in one direction and narrow in the
/// other, and a square count sized by its diagonal sampled it up to 16× more than needed.
fn subsample_count(
    mapping: Mapping,
    x: usize,
    y: usize,
    size: usize,
    lat_h: usize,
) -> (usize, usize) {
    let px = 2.0 / size as f64;
    let (a0, b0) = (-1.0 + x as f64 * px, 1.0 - y as f64 * px);
    let corners = [(a0, b0), (a0 + px, b0), (a0, b0 - px), (a0 + px, b0 - px)].map(|(a, b)| {
        let r = (a * a + b * b).sqrt();
        // Corners past the rim are pulled onto it: the sub-samples there are dropped.
        let s = if r > 1.0 { 1.0 / r } else { 1.0 };
        mapping.disc_direction(a * s, b * s)
    });
    let angle = |i: usize, j: usize| sphere::angle_between(corners[i], corners[j]);
    // Along a: the top and bottom edges; along b: the left and right ones.
    let (along_a, along_b) = (angle(0, 1).max(angle(2, 3)), angle(0, 2).max(angle(1, 3)));
    let centre = (corners[0] + corners[3]).normalize_or_zero();
    // A lat-long pixel is π/H tall and (2π/W)·cos φ = (π/H)·cos φ wide.
    let cos_lat = (1.0 - centre.y * centre.y)
        .max(0.0)
        .sqrt()
        .max(1.0 / lat_h as f64);
    let cell = PI / lat_h as f64 * cos_lat;
    let count = |extent: f64| ((2.0 * extent / cell).ceil() as usize).clamp(2, 32);
    (count(along_a), count(along_b))
}

/// The lat-long pixel a direction falls in, without inverse cosines.
struct Cells {
    width: usize,
    /// sin φ at the top edge of rows 1 … H − 1, decreasing.
    edges: Vec<f64>,
}

impl Cells {
    fn new(width: usize, height: usize) -> Self {
        let edges = (1..height)
            .map(|j| (PI * (0.5 - j as f64 / height as f64)).sin())
            .collect();
        Cells { width, edges }
    }

    /// The row of a direction whose y is `sin_lat`: the rows whose top edge is at or above
    /// it, as floor(v·H) places it (v = acos(y)/π), but keeping a y of 1e-16 off the
    /// equator, which acos rounds away.
    fn row(&self, sin_lat: f64) -> usize {
        self.edges
            .partition_point(|&e| e >= sin_lat)
            .min(self.edges.len())
    }

    /// The column of a direction (x, ·, z): u = (1 − atan2(x, z)/π)/2.
    fn column(&self, x: f64, z: f64) -> usize {
        let u = 0.5 * (1.0 - x.atan2(z) / PI);
        let u = if u >= 1.0 { u - 1.0 } else { u };
        ((u * self.width as f64) as usize).min(self.width - 1)
    }
}

/// Resamples a square disc image (`mapping` angular or mirror ball) into a lat-long frame
/// of height [`latlong_height`], its directions turned by `yaw` degrees about +Y. Energy is
/// conserved: Σ L·dΩ of the result equals Σ over the disc of L·dΩ of the input.
///
/// Rows y and S − 1 − y are mirror images (b → −b, so direction y → −y, lat-long row
/// r → H − 1 − r, longitude unchanged whatever the yaw): each pair's sub-samples are placed
/// once and splat both rows' radiance. A sub-sample's row is found in a table of the rows'
/// edges (sin of their latitudes) and its column from one atan2.
#[must_use]
pub fn disc_to_latlong(input: &Probe, mapping: Mapping, yaw_degrees: f64) -> Probe {
    let size = input.width;
    let h = latlong_height(size);
    let w = 2 * h;
    let mut energy = vec![[0.0f64; 3]; w * h];
    let (sin_yaw, cos_yaw) = yaw_degrees.to_radians().sin_cos();
    let rows = input.height.min(size);
    let cells = Cells::new(w, h);
    let zero = [0.0f32; 3];
    for y in 0..size.div_ceil(2) {
        let mirror = size - 1 - y;
        for x in 0..size {
            let top = if y < rows { input.at(x, y) } else { zero };
            let bottom = if mirror != y && mirror < rows {
                input.at(x, mirror)
            } else {
                zero
            };
            if top == zero && bottom == zero {
                continue;
            }
            let k = subsample_count(mapping, x, y, size, h);
            let Some(samples) = mapping.subsamples(x, y, size, k) else {
                continue;
            };
            for (a, b, o) in samples {
                let d = mapping.disc_direction_fast(a, b);
                let (dx, dz) = (
                    d.x * cos_yaw + d.z * sin_yaw,
                    -d.x * sin_yaw + d.z * cos_yaw,
                );
                let (cx, cy) = (cells.column(dx, dz), cells.row(d.y));
                if top != zero {
                    let cell = &mut energy[cy * w + cx];
                    for c in 0..3 {
                        cell[c] += top[c] as f64 * o;
                    }
                }
                if bottom != zero {
                    let cell = &mut energy[(h - 1 - cy) * w + cx];
                    for c in 0..3 {
                        cell[c] += bottom[c] as f64 * o;
                    }
                }
            }
        }
    }
    let d_omega = sphere::row_solid_angles(w, h);
    let rgb = energy
        .iter()
        .enumerate()
        .map(|(i, e)| e.map(|c| (c / d_omega[i / w]) as f32))
        .collect();
    Probe {
        width: w,
        height: h,
        rgb,
        luminance: input.luminance,
    }
}

/// ∫ L dΩ per channel of a disc image under its own mapping: Σ over pixels of L × the
/// pixel's solid angle (integrated over `k × k` sub-samples).
#[must_use]
pub fn disc_total_rgb(input: &Probe, mapping: Mapping, k: usize) -> [f64; 3] {
    let mut total = [0.0f64; 3];
    for y in 0..input.height {
        for x in 0..input.width {
            let l = input.at(x, y);
            if l == [0.0; 3] {
                continue;
            }
            let o = mapping.pixel_solid_angle(x, y, input.width, k);
            for c in 0..3 {
                total[c] += l[c] as f64 * o;
            }
        }
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disc_axes() {
        for m in [Mapping::Angular, Mapping::Mirrorball] {
            assert!((m.disc_direction(0.0, 0.0) - DVec3::Z).length() < 1e-15);
            // Image right is +X, up is +Y.
            let right = m.disc_direction(0.7, 0.0);
            assert!(right.x > 0.0 && right.y.abs() < 1e-15, "{right}");
            assert!(m.disc_direction(0.0, 0.5).y > 0.0);
            // The rim is −Z.
            assert!((m.disc_direction(1.0, 0.0) - DVec3::NEG_Z).length() < 1e-7);
        }
        // Angular: r = ½ is 90° from +Z; the mirror ball reaches 90° at r = sin 45°.
        assert!((Mapping::Angular.disc_direction(0.5, 0.0) - DVec3::X).length() < 1e-15);
        let r = std::f64::consts::FRAC_1_SQRT_2;
        assert!((Mapping::Mirrorball.disc_direction(0.0, r) - DVec3::Y).length() < 1e-15);
    }

    #[test]
    fn disc_solid_angles_sum_to_the_sphere() {
        for m in [Mapping::Angular, Mapping::Mirrorball] {
            // Pixels count by their centres, so the disc's area is π only up to its rim.
            let size = 256;
            let total: f64 = (0..size)
                .flat_map(|y| (0..size).map(move |x| (x, y)))
                .map(|(x, y)| m.pixel_solid_angle(x, y, size, 4))
                .sum();
            assert!((total / (4.0 * PI) - 1.0).abs() < 1e-3, "{m:?}: {total}");
        }
    }

    #[test]
    fn resampling_conserves_energy_and_places_a_sun() {
        for m in [Mapping::Angular, Mapping::Mirrorball] {
            let size = 96;
            let mut p = Probe::constant(size, size, [0.5, 1.0, 2.0]);
            // A hot pixel up and to the right of the centre.
            let (sx, sy) = (60, 30);
            *p.at_mut(sx, sy) = [5000.0; 3];
            let ll = disc_to_latlong(&p, m, 0.0);
            assert_eq!((ll.width, ll.height), (96, 48));
            let (a, b) = (ll.total_rgb(), disc_total_rgb(&p, m, 8));
            for c in 0..3 {
                assert!((a[c] / b[c] - 1.0).abs() < 2e-3, "{m:?}: {a:?} vs {b:?}");
            }
            // The brightest lat-long pixel is the sun's direction.
            let (mut best, mut at) = (0.0, 0);
            for (i, q) in ll.rgb.iter().enumerate() {
                if q[0] > best {
                    (best, at) = (q[0], i);
                }
            }
            let got = sphere::pixel_direction(at % ll.width, at / ll.width, ll.width, ll.height);
            let u = (sx as f64 + 0.5) / size as f64;
            let v = (sy as f64 + 0.5) / size as f64;
            let want = m.disc_direction(2.0 * u - 1.0, 1.0 - 2.0 * v);
            assert!(
                sphere::angle_between(got, want) < 2.0 * PI / ll.height as f64,
                "{m:?}: {got} vs {want}"
            );
            // Yaw turns it about +Y.
            let turned = disc_to_latlong(&p, m, 90.0);
            let a = turned.total_rgb();
            assert!((a[0] / b[0] - 1.0).abs() < 2e-3);
        }
    }

    /// The splat as first written, every pixel on its own: what the mirrored
    /// [`disc_to_latlong`] must reproduce. Directions and cells as the fast path computes
    /// them (each checked on its own below).
    fn plain_splat(input: &Probe, mapping: Mapping, yaw_degrees: f64) -> Vec<[f64; 3]> {
        let size = input.width;
        let h = latlong_height(size);
        let w = 2 * h;
        let mut energy = vec![[0.0f64; 3]; w * h];
        let cells = Cells::new(w, h);
        let (sin_yaw, cos_yaw) = yaw_degrees.to_radians().sin_cos();
        for y in 0..size {
            for x in 0..size {
                let l = input.at(x, y);
                let k = subsample_count(mapping, x, y, size, h);
                let Some(samples) = mapping.subsamples(x, y, size, k) else {
                    continue;
                };
                for (a, b, o) in samples {
                    let d = mapping.disc_direction_fast(a, b);
                    let d = DVec3::new(
                        d.x * cos_yaw + d.z * sin_yaw,
                        d.y,
                        -d.x * sin_yaw + d.z * cos_yaw,
                    );
                    let (cx, cy) = (cells.column(d.x, d.z), cells.row(d.y));
                    for c in 0..3 {
                        energy[cy * w + cx][c] += l[c] as f64 * o;
                    }
                }
            }
        }
        energy
    }

    /// The mirror ball's algebraic direction is the angles' one, inside the rim.
    #[test]
    fn the_algebraic_mirror_ball_direction_is_the_angles_one() {
        for i in 0..200 {
            let t = i as f64 * 0.137;
            let r = 0.99 * (i as f64 / 199.0);
            let (a, b) = (r * t.cos(), r * t.sin());
            let (fast, exact) = (
                Mapping::Mirrorball.disc_direction_fast(a, b),
                Mapping::Mirrorball.disc_direction(a, b),
            );
            assert!(
                (fast - exact).length() < 1e-12,
                "{a} {b}: {fast} vs {exact}"
            );
        }
    }

    /// The row table places directions as floor(acos(y)/π·H) does, away from the edges.
    #[test]
    fn the_row_table_is_floor_of_v() {
        let (w, h) = (64, 32);
        let cells = Cells::new(w, h);
        for i in 0..5000 {
            let y = -1.0 + 2.0 * (i as f64 + 0.37) / 5000.0;
            let v = y.acos() / PI * h as f64;
            if (v - v.round()).abs() > 1e-9 {
                assert_eq!(cells.row(y), (v as usize).min(h - 1), "{y}");
            }
        }
        assert_eq!((cells.row(1.0), cells.row(-1.0)), (0, h - 1));
    }

    /// Mirrored rows give the plain splat's energy per lat-long pixel, up to sub-samples
    /// that rounding puts across a pixel edge (measured: 4.5e-4 of the energy moved, at
    /// most 6% of a pixel's in one place); mirroring wrongly would move half of it.
    #[test]
    fn the_fast_splat_is_the_plain_splat() {
        for (m, yaw) in [
            (Mapping::Mirrorball, 0.0),
            (Mapping::Mirrorball, 37.0),
            (Mapping::Angular, 90.0),
        ] {
            let size = 65;
            let mut p = Probe::constant(size, size, [0.0; 3]);
            for y in 0..size {
                for x in 0..size {
                    let v = 1.0 + ((x * 7 + y * 13) % 11) as f32;
                    *p.at_mut(x, y) = [v, 0.5 * v, 2.0];
                }
            }
            let fast = disc_to_latlong(&p, m, yaw);
            let plain = plain_splat(&p, m, yaw);
            let (w, h) = (fast.width, fast.height);
            let d_omega = sphere::row_solid_angles(w, h);
            let energy = |i: usize| fast.rgb[i][0] as f64 * d_omega[i / w];
            // A sub-sample that rounding puts across an edge moves its energy to the
            // neighbouring pixel: at most a few sub-samples' worth, never a pixel's.
            let total: f64 = plain.iter().map(|e| e[0]).sum();
            let moved: f64 = (0..w * h).map(|i| (energy(i) - plain[i][0]).abs()).sum();
            let pixel = 12.0 * 4.0 * (2.0 / size as f64).powi(2);
            let worst = (0..w * h)
                .map(|i| (energy(i) - plain[i][0]).abs())
                .fold(0.0, f64::max);
            assert!(
                moved <= 2e-3 * total,
                "{m:?} {yaw}: {moved} of {total} moved"
            );
            assert!(
                worst <= 0.5 * pixel,
                "{m:?} {yaw}: {worst} vs a pixel's {pixel}"
            );
        }
    }
}
