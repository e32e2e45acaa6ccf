//! Colour primaries and the luminance weights they imply.
//!
//! An RGB space is fixed by the CIE xy chromaticities of its red, green and blue primaries
//! and its white point. Its RGB→XYZ matrix M has columns S_i·(x_i/y_i, 1, (1−x_i−y_i)/y_i),
//! with the scales S chosen so that M·(1, 1, 1) is the white point at Y = 1. The Y row of M
//! is then (S_r, S_g, S_b): the luminance weights of that space.

use crate::error::{Error, Result};

/// CIE xy chromaticities of an RGB space: red, green, blue, white.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Primaries {
    pub red: [f64; 2],
    pub green: [f64; 2],
    pub blue: [f64; 2],
    pub white: [f64; 2],
}

/// D65, the white of Rec. 709, sRGB and Rec. 2020.
const D65: [f64; 2] = [0.3127, 0.3290];
/// The ACES white (about D60).
const ACES_WHITE: [f64; 2] = [0.32168, 0.33767];

/// Rec. 709 (and sRGB, which shares its primaries and white).
pub const REC709: Primaries = Primaries {
    red: [0.64, 0.33],
    green: [0.30, 0.60],
    blue: [0.15, 0.06],
    white: D65,
};

/// Rec. 2020.
pub const REC2020: Primaries = Primaries {
    red: [0.708, 0.292],
    green: [0.170, 0.797],
    blue: [0.131, 0.046],
    white: D65,
};

/// ACEScg (AP1 primaries).
pub const ACESCG: Primaries = Primaries {
    red: [0.713, 0.293],
    green: [0.165, 0.830],
    blue: [0.128, 0.044],
    white: ACES_WHITE,
};

/// ACES2065-1 (AP0 primaries).
pub const ACES2065: Primaries = Primaries {
    red: [0.7347, 0.2653],
    green: [0.0, 1.0],
    blue: [0.0001, -0.0770],
    white: ACES_WHITE,
};

impl Primaries {
    /// The named spaces of `--primaries`: rec709, srgb, rec2020, acescg, aces2065.
    #[must_use]
    pub fn named(name: &str) -> Option<Primaries> {
        match name.to_ascii_lowercase().as_str() {
            "rec709" | "srgb" => Some(REC709),
            "rec2020" => Some(REC2020),
            "acescg" => Some(ACESCG),
            "aces2065" => Some(ACES2065),
            _ => None,
        }
    }

    /// The RGB→XYZ matrix (rows X, Y, Z), or None when the chromaticities are degenerate
    /// (a y of 0, or primaries on one line).
    #[must_use]
    pub fn rgb_to_xyz(&self) -> Option<[[f64; 3]; 3]> {
        let column = |[x, y]: [f64; 2]| -> Option<[f64; 3]> {
            (y.abs() > 1e-12 && x.is_finite() && y.is_finite())
                .then(|| [x / y, 1.0, (1.0 - x - y) / y])
        };
        let (r, g, b, w) = (
            column(self.red)?,
            column(self.green)?,
            column(self.blue)?,
            column(self.white)?,
        );
        let m = [[r[0], g[0], b[0]], [r[1], g[1], b[1]], [r[2], g[2], b[2]]];
        let s = mul(&invert(&m)?, w);
        Some(std::array::from_fn(|i| {
            std::array::from_fn(|j| m[i][j] * s[j])
        }))
    }

    /// The luminance weights: the Y row of [`Primaries::rgb_to_xyz`].
    #[must_use]
    pub fn luminance_weights(&self) -> Option<[f64; 3]> {
        self.rgb_to_xyz().map(|m| m[1])
    }
}

/// The matrix taking RGB in space `from` to RGB in space `to` (same white assumed; no
/// chromatic adaptation).
#[must_use]
pub fn conversion(from: &Primaries, to: &Primaries) -> Option<[[f64; 3]; 3]> {
    let a = from.rgb_to_xyz()?;
    let b = invert(&to.rgb_to_xyz()?)?;
    Some(std::array::from_fn(|i| {
        std::array::from_fn(|j| (0..3).map(|k| b[i][k] * a[k][j]).sum())
    }))
}

/// M·v.
#[must_use]
pub fn mul(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

/// The inverse of a 3×3 matrix, None when it is singular.
#[must_use]
pub fn invert(m: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let c = |i: usize, j: usize| {
        let (r0, r1) = ((i + 1) % 3, (i + 2) % 3);
        let (c0, c1) = ((j + 1) % 3, (j + 2) % 3);
        m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0]
    };
    let det = m[0][0] * c(0, 0) + m[0][1] * c(0, 1) + m[0][2] * c(0, 2);
    if det.is_nan() || det.abs() <= 1e-300 || !det.is_finite() {
        return None;
    }
    // The inverse is the transposed cofactor matrix over the determinant.
    Some(std::array::from_fn(|i| {
        std::array::from_fn(|j| c(j, i) / det)
    }))
}

/// What luminance weights must be: three finite numbers ≥ 0 with a positive sum.
const WEIGHTS_RULE: &str = "give three numbers ≥ 0 with a positive sum, e.g. 0.2126,0.7152,0.0722";

/// Weights `w` scaled by a power of two to sum within [1/√2, √2], or None when they are not
/// finite and ≥ 0 with a positive largest. Only their ratios decide anything (a gain on Y
/// decides no cut), so the scale is free; a power of two is exact, so weights that already
/// sum to about 1 are kept bit for bit, and a sum near 1 keeps Y within the range of the
/// radiance (weights of 1e200 would overflow the spread's moments and move lights).
#[must_use]
pub fn normalised_weights(w: [f64; 3]) -> Option<[f64; 3]> {
    let largest = w.iter().fold(0.0f64, |a, &v| a.max(v));
    if !(w.iter().all(|v| v.is_finite() && *v >= 0.0) && largest > 0.0) {
        return None;
    }
    // Σ w / largest is in [1, 3]: its log₂ never overflows.
    let sum: f64 = w.iter().map(|v| v / largest).sum();
    let k = (sum.log2() + largest.log2()).round() as i32;
    let scale = |v: f64| {
        // 2^−k in two steps, so that neither factor leaves f64's range.
        let (a, b) = (-k / 2, -k - (-k / 2));
        v * 2f64.powi(a) * 2f64.powi(b)
    };
    Some(w.map(scale))
}

/// Parses `--luminance-weights R,G,B`: three finite weights ≥ 0 with a positive sum,
/// scaled to sum 1 ([`normalised_weights`]).
///
/// # Errors
///
/// Text that is not three finite numbers ≥ 0 separated by commas, or whose sum is 0.
pub fn parse_weights(text: &str) -> Result<[f64; 3]> {
    let bad = || Error::Settings(format!("luminance weights {text:?}: {WEIGHTS_RULE}"));
    let parts: Vec<f64> = text
        .split(',')
        .map(|p| p.trim().parse::<f64>().map_err(|_| bad()))
        .collect::<Result<_>>()?;
    let w: [f64; 3] = parts.try_into().map_err(|_| bad())?;
    normalised_weights(w).ok_or_else(bad)
}

/// The luminance weights of primaries `p` ([`Primaries::luminance_weights`]), refused as
/// `--luminance-weights` refuses weights when degenerate or when a weight is negative
/// (a white point outside the primaries' triangle, or primaries nearly on one line).
fn weights_of(p: Primaries) -> std::result::Result<[f64; 3], String> {
    let w = p
        .luminance_weights()
        .ok_or_else(|| format!("degenerate chromaticities {p:?}"))?;
    normalised_weights(w).ok_or_else(|| {
        format!(
            "chromaticities {p:?} give luminance weights [{:.4}, {:.4}, {:.4}]: {WEIGHTS_RULE} \
             (give --primaries or --luminance-weights)",
            w[0], w[1], w[2]
        )
    })
}

/// How a frame's luminance weights are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Weights {
    /// From the file's primaries (an EXR `chromaticities` attribute), else the paper's.
    #[default]
    FromFile,
    /// The Y row of these primaries, whatever the file says.
    Primaries(Primaries),
    /// These weights.
    Fixed([f64; 3]),
}

impl Weights {
    /// The weights for a frame whose file declares `declared` primaries (if any); a file
    /// that declares none gets the paper's.
    ///
    /// # Errors
    ///
    /// Degenerate chromaticities (declared or given), or ones that give a negative weight,
    /// with nothing that overrides them; fixed weights that are not finite and ≥ 0.
    pub fn resolve(&self, declared: Option<Primaries>) -> std::result::Result<[f64; 3], String> {
        match *self {
            Weights::Fixed(w) => normalised_weights(w)
                .ok_or_else(|| format!("luminance weights {w:?}: {WEIGHTS_RULE}")),
            Weights::Primaries(p) => weights_of(p),
            Weights::FromFile => match declared {
                Some(p) => weights_of(p),
                None => Ok(crate::probe::LUMINANCE),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
        a.iter().zip(&b).all(|(x, y)| (x - y).abs() < tol)
    }

    #[test]
    fn published_luminance_weights() {
        // Rec. 709 / sRGB: ITU-R BT.709's Y row.
        let w = REC709.luminance_weights().unwrap();
        assert!(close(w, [0.212_639, 0.715_169, 0.072_192], 1e-5), "{w:?}");
        // Rec. 2020: ITU-R BT.2020's 0.2627, 0.6780, 0.0593.
        let w = REC2020.luminance_weights().unwrap();
        assert!(close(w, [0.2627, 0.6780, 0.0593], 1e-4), "{w:?}");
        // ACEScg: the Y row of AP1 to XYZ in the ACES documents.
        let w = ACESCG.luminance_weights().unwrap();
        assert!(close(w, [0.272_229, 0.674_082, 0.053_690], 1e-5), "{w:?}");
        // ACES2065-1: the Y row of AP0 to XYZ.
        let w = ACES2065.luminance_weights().unwrap();
        assert!(
            close(w, [0.343_966_45, 0.728_166_1, -0.072_132_55], 1e-7),
            "{w:?}"
        );
        for p in [REC709, REC2020, ACESCG, ACES2065] {
            let s: f64 = p.luminance_weights().unwrap().iter().sum();
            assert!((s - 1.0).abs() < 1e-12, "white has Y = 1: {s}");
        }
    }

    #[test]
    fn conversions_and_inverses() {
        let m = conversion(&ACESCG, &REC709).unwrap();
        let back = conversion(&REC709, &ACESCG).unwrap();
        for v in [[1.0, 0.0, 0.0], [0.2, 0.5, 0.9]] {
            let round = mul(&back, mul(&m, v));
            assert!(close(round, v, 1e-12), "{round:?}");
        }
        // Luminance is preserved by the conversion.
        let v = [0.3, 0.6, 0.1];
        let (wa, wr) = (
            ACESCG.luminance_weights().unwrap(),
            REC709.luminance_weights().unwrap(),
        );
        let y = |w: [f64; 3], v: [f64; 3]| w[0] * v[0] + w[1] * v[1] + w[2] * v[2];
        assert!((y(wa, v) - y(wr, mul(&m, v))).abs() < 1e-12);
        assert!(invert(&[[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 0.0, 1.0]]).is_none());
        let flat = Primaries {
            red: [0.3, 0.0],
            ..REC709
        };
        assert!(flat.luminance_weights().is_none());
    }

    #[test]
    fn weights_parse_and_resolve() {
        assert_eq!(parse_weights("0.2,0.7, 0.1").unwrap(), [0.2, 0.7, 0.1]);
        for bad in ["", "1,2", "1,2,3,4", "a,b,c", "-1,1,1", "0,0,0", "nan,1,1"] {
            assert!(parse_weights(bad).is_err(), "{bad}");
        }
        assert_eq!(
            Weights::FromFile.resolve(None).unwrap(),
            crate::probe::LUMINANCE
        );
        assert_eq!(
            Weights::FromFile.resolve(Some(ACESCG)).unwrap(),
            ACESCG.luminance_weights().unwrap()
        );
        assert_eq!(
            Weights::Primaries(REC2020).resolve(Some(ACESCG)).unwrap(),
            REC2020.luminance_weights().unwrap()
        );
        assert_eq!(
            Weights::Fixed([1.0, 0.0, 0.0])
                .resolve(Some(ACESCG))
                .unwrap(),
            [1.0, 0.0, 0.0]
        );
    }

    /// Extreme weights are scaled by a power of two (ratios kept exactly), weights that sum
    /// to about 1 are kept bit for bit, and chromaticities that imply a negative weight are
    /// refused with the rule `--luminance-weights` states.
    #[test]
    fn weights_are_scaled_exactly_and_negative_ones_refused() {
        assert_eq!(
            normalised_weights(crate::probe::LUMINANCE),
            Some(crate::probe::LUMINANCE)
        );
        for big in [1e200, 1e300, f64::MAX] {
            let w = normalised_weights([big, big, big]).unwrap();
            let sum: f64 = w.iter().sum();
            assert!(
                (0.7..1.42).contains(&sum) && w[0] == w[1] && w[1] == w[2],
                "{w:?}"
            );
        }
        let w = normalised_weights([3e-310, 0.0, 1e-310]).unwrap();
        assert!(w[1] == 0.0 && (w[0] / w[2] - 3.0).abs() < 1e-9, "{w:?}");
        assert_eq!(normalised_weights([f64::INFINITY, 1.0, 1.0]), None);
        assert_eq!(normalised_weights([0.0; 3]), None);
        let outside = Primaries {
            white: [0.05, 0.9],
            ..REC709
        };
        let e = Weights::Primaries(outside).resolve(None).unwrap_err();
        assert!(
            e.contains("give three numbers ≥ 0") && e.contains("-0.29"),
            "{e}"
        );
        let e = Weights::FromFile.resolve(Some(outside)).unwrap_err();
        assert!(e.contains("--luminance-weights"), "{e}");
    }
}
