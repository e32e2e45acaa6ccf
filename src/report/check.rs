//! The comparison behind `probecut check`: a report's summary against a baseline's, and
//! against absolute limits. Pure: summaries in, findings out.

use crate::measure::flicker::Summary;

/// One summary measure compared with a baseline's or with a limit.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Finding {
    pub measure: String,
    /// The baseline's value, or the limit.
    pub baseline: f64,
    pub now: f64,
    /// What the measure is held to, for the message ("+5% of baseline" or "limit 1.0").
    pub bound: String,
    /// Whether the measure is within its bound.
    pub passed: bool,
}

/// The measures `check` compares, and how "worse" reads for each: for the total-variation
/// ratios, the distance from 1 (both excess variation and over-smoothing are worse); for
/// everything else, larger is worse.
#[must_use]
pub fn measures(s: &Summary) -> Vec<(&'static str, Option<f64>, bool)> {
    vec![
        ("jitter_deg", Some(s.jitter_deg), false),
        ("jitter_p95_deg", Some(s.jitter_p95_deg), false),
        ("jitter_max_deg", Some(s.jitter_max_deg), false),
        ("energy_flicker", Some(s.energy_flicker), false),
        ("churn", Some(s.churn), false),
        ("diffuse_flicker", Some(s.diffuse_flicker), false),
        ("glossy_flicker", Some(s.glossy_flicker), false),
        ("diffuse_tv_ratio", s.diffuse_tv_ratio, true),
        ("glossy_tv_ratio", s.glossy_tv_ratio, true),
        ("diffuse_excess_flicker", s.diffuse_excess_flicker, false),
        ("glossy_excess_flicker", s.glossy_excess_flicker, false),
        ("diffuse_error_flicker", s.diffuse_error_flicker, false),
        ("diffuse_error", s.diffuse_error, false),
        ("glossy_error", s.glossy_error, false),
        ("handovers", s.handovers.map(|h| h as f64), false),
        ("share_step", s.share_step, false),
    ]
}

/// The distance from 1 a total-variation ratio may always reach against a baseline: a
/// relative tolerance on a distance near zero (1.00006 → 0.99974) would trip on noise.
pub const TV_FLOOR: f64 = 0.01;

/// Every measure of `now` compared with `baseline`: it fails when worse by more than
/// `tolerance` (a fraction: 0.05 = 5%); a TV ratio's distance from 1 passes up to
/// [`TV_FLOOR`] whatever the baseline's. A measure only one of them has is not compared. A
/// tiny absolute slack (1e-9) keeps a zero baseline from failing on rounding.
#[must_use]
pub fn against_baseline(baseline: &Summary, now: &Summary, tolerance: f64) -> Vec<Finding> {
    let mut out = Vec::new();
    for ((name, b, ratio), (_, n, _)) in measures(baseline).into_iter().zip(measures(now)) {
        let (Some(b), Some(n)) = (b, n) else { continue };
        let (bb, nn) = if ratio {
            ((b - 1.0).abs(), (n - 1.0).abs())
        } else {
            (b, n)
        };
        out.push(Finding {
            measure: name.into(),
            baseline: b,
            now: n,
            bound: if ratio {
                format!(
                    "distance from 1 at most +{}% of baseline's, or {TV_FLOOR}",
                    tolerance * 100.0
                )
            } else {
                format!("at most +{}% of baseline", tolerance * 100.0)
            },
            passed: nn <= bb * (1.0 + tolerance) + 1e-9 || (ratio && nn <= TV_FLOOR),
        });
    }
    out
}

/// Every limited measure compared with its absolute limit (`limits` pairs a measure name
/// with its largest allowed value). Err(name) for a limit on a measure the report does not
/// have (the exact comparisons need the source frames).
///
/// # Errors
///
/// Err(name) of a limit that names no measure of the report.
pub fn against_limits(
    now: &Summary,
    limits: &[(&'static str, f64)],
) -> Result<Vec<Finding>, &'static str> {
    let all = measures(now);
    let mut out = Vec::new();
    for &(name, limit) in limits {
        let value = all
            .iter()
            .find(|m| m.0 == name)
            .and_then(|m| m.1)
            .ok_or(name)?;
        out.push(Finding {
            measure: name.into(),
            baseline: limit,
            now: value,
            bound: format!("limit {limit}"),
            passed: value <= limit,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(tv: f64, jitter: f64) -> Summary {
        Summary {
            frames: 2,
            pairs: 1,
            jitter_deg: jitter,
            jitter_p95_deg: jitter,
            jitter_max_deg: jitter,
            energy_flicker: 0.0,
            churn: 0.0,
            diffuse_flicker: 0.0,
            glossy_flicker: 0.0,
            diffuse_tv_ratio: Some(tv),
            glossy_tv_ratio: None,
            diffuse_excess_flicker: None,
            glossy_excess_flicker: None,
            diffuse_error_flicker: None,
            diffuse_error: None,
            glossy_error: None,
            handovers: None,
            share_step: None,
        }
    }

    fn failed(baseline: &Summary, now: &Summary) -> Vec<String> {
        against_baseline(baseline, now, 0.05)
            .into_iter()
            .filter(|f| !f.passed)
            .map(|f| f.measure)
            .collect()
    }

    /// A TV ratio's distance from 1 near zero is noise up to the floor: 1.00006 → 0.99974
    /// passes (it grew ×4.3), 1.00006 → 1.05 fails; other measures keep the tolerance.
    #[test]
    fn tv_ratios_near_one_have_an_absolute_floor() {
        let base = summary(1.000_06, 1.0);
        assert!(failed(&base, &summary(0.999_74, 1.0)).is_empty());
        assert!(failed(&base, &summary(1.0 + 0.99 * TV_FLOOR, 1.0)).is_empty());
        assert_eq!(failed(&base, &summary(1.05, 1.0)), ["diffuse_tv_ratio"]);
        assert_eq!(
            failed(&base, &summary(1.0, 1.06)).len(),
            3,
            "the three jitters"
        );
        let all = against_baseline(&base, &summary(1.0, 1.0), 0.05);
        assert_eq!(all.len(), 8, "every measure both have is compared: {all:?}");
    }
}
