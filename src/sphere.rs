//! The lat-long (equirectangular) parameterisation of the sphere of directions.
//!
//! Convention (shared by every part of probecut), OpenEXR's lat-long environment map, which
//! UsdLux's DomeLight follows too:
//! u = (x + 0.5) / W rightwards, v = (y + 0.5) / H downwards;
//! longitude λ = π(1 − 2u), latitude φ = π(½ − v);
//! direction = (cos φ sin λ, sin φ, cos φ cos λ).
//! The image centre (u = 0.5) looks along +Z, u = 0.25 along +X, the top row along +Y.
//!
//! The cut works with the polar angle θ = π·v from +Y, so that cos φ = sin θ and
//! sin φ = cos θ: direction = (sin θ sin λ, cos θ, sin θ cos λ).

use glam::DVec3;
use std::f64::consts::PI;

/// Longitude λ = π(1 − 2u) of the lat-long position u.
#[inline]
#[must_use]
pub fn longitude(u: f64) -> f64 {
    PI * (1.0 - 2.0 * u)
}

/// Direction of polar angle θ (from +Y) and longitude λ, given as their sines and cosines.
#[inline]
#[must_use]
pub fn from_angles(sin_theta: f64, cos_theta: f64, sin_lon: f64, cos_lon: f64) -> DVec3 {
    DVec3::new(sin_theta * sin_lon, cos_theta, sin_theta * cos_lon)
}

/// Σ e·d over pixels of one row (polar angle θ), from the row's sums Σ e, Σ e sin λ and
/// Σ e cos λ: (sin θ Σ e sin λ, cos θ Σ e, sin θ Σ e cos λ).
#[inline]
#[must_use]
pub fn row_weighted_direction(
    sin_theta: f64,
    cos_theta: f64,
    sum: f64,
    sum_sin_lon: f64,
    sum_cos_lon: f64,
) -> DVec3 {
    DVec3::new(
        sin_theta * sum_sin_lon,
        cos_theta * sum,
        sin_theta * sum_cos_lon,
    )
}

/// Unit direction of the lat-long position (u, v), both in [0, 1]: OpenEXR's map,
/// λ = π(1 − 2u), φ = π(½ − v), d = (cos φ sin λ, sin φ, cos φ cos λ).
///
/// ```
/// use probecut::sphere::direction_from_uv;
/// use glam::DVec3;
/// let near = |a: DVec3, b: DVec3| (a - b).length() < 1e-12;
/// assert!(near(direction_from_uv(0.5, 0.5), DVec3::Z)); // the image centre is +Z
/// assert!(near(direction_from_uv(0.25, 0.5), DVec3::X)); // u = ¼ is +X
/// assert!(near(direction_from_uv(0.5, 0.0), DVec3::Y)); // the top row is +Y
/// ```
#[must_use]
pub fn direction_from_uv(u: f64, v: f64) -> DVec3 {
    let (sin_t, cos_t) = (PI * v).sin_cos();
    let (sin_l, cos_l) = longitude(u).sin_cos();
    from_angles(sin_t, cos_t, sin_l, cos_l)
}

/// Lat-long position (u, v) of a direction; the inverse of [`direction_from_uv`].
/// `d` need not be normalised. u lies in [0, 1), v in [0, 1].
#[must_use]
pub fn uv_from_direction(d: DVec3) -> [f64; 2] {
    let len = d.length();
    if len == 0.0 || !len.is_finite() {
        return [0.5, 0.5];
    }
    let cos_t = (d.y / len).clamp(-1.0, 1.0);
    let v = cos_t.acos() / PI;
    // λ = atan2(x, z), and u = (1 − λ/π) / 2.
    let lon = d.x.atan2(d.z);
    let mut u = 0.5 * (1.0 - lon / PI);
    if u >= 1.0 {
        u -= 1.0;
    }
    if u < 0.0 {
        u += 1.0;
    }
    [u, v]
}

/// Direction through the centre of pixel (x, y) of a W×H lat-long image.
#[must_use]
pub fn pixel_direction(x: usize, y: usize, width: usize, height: usize) -> DVec3 {
    direction_from_uv(
        (x as f64 + 0.5) / width as f64,
        (y as f64 + 0.5) / height as f64,
    )
}

/// Polar angle θ (radians from +Y) at the centre of row y of an image H rows tall.
#[must_use]
pub fn row_theta(y: usize, height: usize) -> f64 {
    PI * (y as f64 + 0.5) / height as f64
}

/// Solid angle (sr) of one pixel in row y: dΩ = (2π/W)(π/H)·sin θ at the row centre.
#[must_use]
pub fn pixel_solid_angle(y: usize, width: usize, height: usize) -> f64 {
    (2.0 * PI / width as f64) * (PI / height as f64) * row_theta(y, height).sin()
}

/// Angular diameter (radians) of the spherical cap whose uniformly spread energy has mean
/// resultant length `r` (the length of the mean of its unit directions): a cap of
/// half-angle α has R = (1 + cos α) / 2, so the diameter is 2·acos(2R − 1), from 0 (a
/// point, R = 1) to 2π (R = 0).
#[must_use]
pub fn cap_diameter(r: f64) -> f64 {
    2.0 * (2.0 * r - 1.0).clamp(-1.0, 1.0).acos()
}

/// Mean resultant length of a uniform cap of angular diameter `diameter` (radians): the
/// inverse of [`cap_diameter`].
#[must_use]
pub fn cap_resultant(diameter: f64) -> f64 {
    (1.0 + (0.5 * diameter).cos()) * 0.5
}

/// Solid angle (sr) of every row's pixels, top to bottom.
#[must_use]
pub fn row_solid_angles(width: usize, height: usize) -> Vec<f64> {
    (0..height)
        .map(|y| pixel_solid_angle(y, width, height))
        .collect()
}

/// Per-column and per-row trigonometry of pixel centres, so that the direction of pixel
/// (x, y) is (sin θ_y · sin λ_x, cos θ_y, sin θ_y · cos λ_x) without a call to sin/cos.
#[derive(Debug, Clone)]
pub struct PixelAngles {
    /// sin λ and cos λ of each column's centre (λ the longitude).
    pub sin_lon: Vec<f64>,
    pub cos_lon: Vec<f64>,
    /// sin θ and cos θ of each row's centre.
    pub sin_theta: Vec<f64>,
    pub cos_theta: Vec<f64>,
}

impl PixelAngles {
    /// The angles of a W×H lat-long image's pixel centres.
    #[must_use]
    pub fn new(width: usize, height: usize) -> Self {
        let (sin_lon, cos_lon) = (0..width)
            .map(|x| longitude((x as f64 + 0.5) / width as f64).sin_cos())
            .unzip();
        let (sin_theta, cos_theta) = (0..height).map(|y| row_theta(y, height).sin_cos()).unzip();
        PixelAngles {
            sin_lon,
            cos_lon,
            sin_theta,
            cos_theta,
        }
    }

    /// Direction through the centre of pixel (x, y).
    #[must_use]
    pub fn direction(&self, x: usize, y: usize) -> DVec3 {
        from_angles(
            self.sin_theta[y],
            self.cos_theta[y],
            self.sin_lon[x],
            self.cos_lon[x],
        )
    }
}

/// `n` unit vectors spread evenly over the sphere (a Fibonacci lattice), deterministic.
#[must_use]
pub fn fibonacci_sphere(n: usize) -> Vec<DVec3> {
    let golden_angle = PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let y = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
            let r = (1.0 - y * y).max(0.0).sqrt();
            let (s, c) = (golden_angle * i as f64).sin_cos();
            DVec3::new(r * c, y, r * s)
        })
        .collect()
}

/// Angle in radians between two directions, accurate for small and large angles.
#[must_use]
pub fn angle_between(a: DVec3, b: DVec3) -> f64 {
    let (a, b) = (a.normalize_or_zero(), b.normalize_or_zero());
    a.cross(b).length().atan2(a.dot(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn convention_axes() {
        // OpenEXR's lat-long map: the image centre looks along +Z, u = 0.25 along +X,
        // u = 0.75 along −X, the seam (u = 0) along −Z, the top row along +Y.
        assert!((direction_from_uv(0.5, 0.5) - DVec3::Z).length() < 1e-15);
        assert!((direction_from_uv(0.25, 0.5) - DVec3::X).length() < 1e-15);
        assert!((direction_from_uv(0.75, 0.5) - DVec3::NEG_X).length() < 1e-15);
        assert!((direction_from_uv(0.0, 0.5) - DVec3::NEG_Z).length() < 1e-15);
        assert!((direction_from_uv(0.3, 0.0) - DVec3::Y).length() < 1e-15);
        assert!((direction_from_uv(0.3, 1.0) - DVec3::NEG_Y).length() < 1e-15);
    }

    #[test]
    fn matches_the_openexr_formula() {
        // λ = π(1 − 2u), φ = π(½ − v), d = (cos φ sin λ, sin φ, cos φ cos λ), written out.
        for &(u, v) in &[(0.1, 0.2), (0.37, 0.81), (0.5, 0.5), (0.93, 0.04)] {
            let (lon, lat) = (PI * (1.0 - 2.0 * u), PI * (0.5 - v));
            let want = DVec3::new(lat.cos() * lon.sin(), lat.sin(), lat.cos() * lon.cos());
            assert!((direction_from_uv(u, v) - want).length() < 1e-15, "{u},{v}");
        }
    }

    #[test]
    fn uv_round_trip() {
        for &(u, v) in &[
            (0.1, 0.2),
            (0.999, 0.5),
            (0.0001, 0.9),
            (0.5, 0.001),
            (0.75, 0.75),
        ] {
            let [u2, v2] = uv_from_direction(direction_from_uv(u, v));
            assert!(
                (u - u2).abs() < 1e-12 && (v - v2).abs() < 1e-12,
                "{u},{v} -> {u2},{v2}"
            );
        }
    }

    #[test]
    fn solid_angles_sum_to_sphere() {
        // Midpoint rule over sin θ: the sum exceeds 4π by O(1/H²); 1e-4 at H = 128.
        let total: f64 = row_solid_angles(256, 128).iter().sum::<f64>() * 256.0;
        assert!((total / (4.0 * PI) - 1.0).abs() < 1e-4, "{total}");
    }

    #[test]
    fn pixel_angles_match_direction() {
        let a = PixelAngles::new(16, 8);
        for y in 0..8 {
            for x in 0..16 {
                assert!((a.direction(x, y) - pixel_direction(x, y, 16, 8)).length() < 1e-15);
            }
        }
    }

    #[test]
    fn fibonacci_is_unit_and_balanced() {
        let n = fibonacci_sphere(1024);
        assert!(n.iter().all(|d| (d.length() - 1.0).abs() < 1e-12));
        let mean = n.iter().copied().sum::<DVec3>() / 1024.0;
        assert!(mean.length() < 1e-3, "{mean}");
    }

    #[test]
    fn angles() {
        assert!((angle_between(DVec3::X, DVec3::Y) - PI / 2.0).abs() < 1e-15);
        assert!(angle_between(DVec3::X, DVec3::X) == 0.0);
        let tiny = DVec3::new(1.0, 1e-9, 0.0);
        assert!((angle_between(DVec3::X, tiny) - 1e-9).abs() < 1e-20);
    }
}
