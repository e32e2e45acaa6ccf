//! report.html: one self-contained page (no scripts, no network) with a summary table and
//! inline SVG plots of the measures per frame.

use super::Report;
use std::fmt::Write;

/// Text escaped for HTML and SVG.
pub(crate) fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn fmt(v: Option<f64>) -> String {
    match v {
        Some(v) if v.abs() >= 100.0 => format!("{v:.1}"),
        Some(v) => format!("{v:.4}"),
        None => "—".into(),
    }
}

/// A line chart of one or more series over frame numbers, as inline SVG; its y axis
/// starts at 0.
fn chart(title: &str, unit: &str, x: &[f64], series: &[(&str, Vec<f64>, &str)]) -> String {
    chart_in(title, unit, x, series, false)
}

/// [`chart`] with, when `fit`, a y axis that spans the data (angles, which go negative)
/// instead of starting at 0.
fn chart_in(
    title: &str,
    unit: &str,
    x: &[f64],
    series: &[(&str, Vec<f64>, &str)],
    fit: bool,
) -> String {
    let (w, h, left, right, top, bottom) = (720.0, 220.0, 64.0, 16.0, 28.0, 36.0);
    let finite = |v: &&f64| v.is_finite();
    let values = || series.iter().flat_map(|s| s.1.iter().filter(finite));
    let (lo, hi) = values().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
        (a.min(v), b.max(v))
    });
    let (ymin, ymax) = if !fit || !lo.is_finite() {
        let ymax = values().fold(0.0f64, |a, &b| a.max(b));
        (0.0, if ymax > 0.0 { ymax * 1.05 } else { 1.0 })
    } else {
        let pad = if hi > lo { 0.05 * (hi - lo) } else { 1.0 };
        (lo - pad, hi + pad)
    };
    let (x0, x1) = (
        x.iter().copied().fold(f64::INFINITY, f64::min),
        x.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let xspan = if x1 > x0 { x1 - x0 } else { 1.0 };
    let px = |v: f64| left + (v - x0) / xspan * (w - left - right);
    let py = |v: f64| top + (1.0 - (v - ymin) / (ymax - ymin)) * (h - top - bottom);
    let mut s = String::new();
    let _ = write!(
        s,
        r##"<figure><svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" role="img" aria-label="{t}">
<rect x="0" y="0" width="{w}" height="{h}" fill="#fff"/>
<text x="{left}" y="18" font-size="14" font-weight="bold">{t}</text>
<line x1="{left}" y1="{yb}" x2="{xr}" y2="{yb}" stroke="#444"/><line x1="{left}" y1="{top}" x2="{left}" y2="{yb}" stroke="#444"/>
<text x="{left}" y="{xl}" font-size="11">{x0}</text><text x="{xr}" y="{xl}" font-size="11" text-anchor="end">{x1}</text>
<text x="{xm}" y="{xl}" font-size="11" text-anchor="middle">frame{u}</text>
"##,
        t = esc(title),
        yb = h - bottom,
        xr = w - right,
        xl = h - bottom + 16.0,
        xm = (left + w - right) / 2.0,
        u = if unit.is_empty() {
            String::new()
        } else {
            format!(" · {}", esc(unit))
        },
    );
    // Legend entries right-aligned on the title line, closer together when there are many.
    let legend = (80.0f64).min((w - left - right - 300.0) / series.len().max(1) as f64);
    // Five y ticks with labels and light grid lines.
    for k in 0..=4 {
        let v = ymin + (ymax - ymin) * k as f64 / 4.0;
        let y = py(v);
        let label = if v == 0.0 {
            "0".to_string()
        } else if v.abs() >= 100.0 {
            format!("{v:.0}")
        } else if fit {
            format!("{v:.1}")
        } else {
            format!("{v:.3}")
        };
        let _ = writeln!(
            s,
            r##"<line x1="{left}" y1="{y:.1}" x2="{xr}" y2="{y:.1}" stroke="#eee"/><text x="{lx}" y="{ty:.1}" font-size="11" text-anchor="end">{label}</text>"##,
            xr = w - right,
            lx = left - 4.0,
            ty = y + 4.0,
        );
    }
    for (i, (name, ys, color)) in series.iter().enumerate() {
        let pts: Vec<String> = x
            .iter()
            .zip(ys)
            .filter(|(_, y)| y.is_finite())
            .map(|(&xv, &yv)| format!("{:.1},{:.1}", px(xv), py(yv)))
            .collect();
        let _ = writeln!(
            s,
            r#"<polyline fill="none" stroke="{color}" stroke-width="1.5" points="{}"/><text x="{}" y="18" font-size="12" fill="{color}">{}</text>"#,
            pts.join(" "),
            w - right - legend * (series.len() - i) as f64 + 10.0,
            esc(name)
        );
    }
    s.push_str("</svg></figure>\n");
    s
}

/// The five frame pairs with the largest diffuse excess flicker (with exact values) or
/// diffuse flicker (without), as a table.
fn worst_pairs(r: &Report) -> String {
    let key = |p: &crate::measure::flicker::PairMeasures| {
        p.diffuse_excess_flicker.unwrap_or(p.diffuse_flicker)
    };
    let mut order: Vec<usize> = (0..r.pairs.len()).collect();
    order.sort_by(|&a, &b| {
        key(&r.pairs[b])
            .total_cmp(&key(&r.pairs[a]))
            .then(a.cmp(&b))
    });
    if order.is_empty() {
        return String::new();
    }
    let by = if r.settings.exact {
        "diffuse excess flicker"
    } else {
        "diffuse flicker"
    };
    let mut s = format!(
        "<h2>Five worst frame pairs</h2><p>By {by}.</p><table><tr><th>pair</th>\
         <th>diffuse excess flicker</th><th>diffuse flicker</th><th>glossy flicker</th>\
         <th>jitter °</th><th>jitter max °</th><th>energy flicker</th><th>churn</th></tr>\n"
    );
    for &i in order.iter().take(5) {
        let p = &r.pairs[i];
        let _ = writeln!(
            s,
            r#"<tr><td>{}→{}</td><td class="n">{}</td><td class="n">{}</td><td class="n">{}</td><td class="n">{}</td><td class="n">{}</td><td class="n">{}</td><td class="n">{}</td></tr>"#,
            p.from,
            p.to,
            fmt(p.diffuse_excess_flicker),
            fmt(Some(p.diffuse_flicker)),
            fmt(Some(p.glossy_flicker)),
            fmt(Some(p.jitter_deg)),
            fmt(Some(p.jitter_max_deg)),
            fmt(Some(p.energy_flicker)),
            p.ended + p.begun
        );
    }
    s.push_str("</table>\n");
    s
}

/// The ten largest energy hand-overs (by share lost), with their frames.
fn handover_table(r: &Report) -> String {
    let Some(count) = r.summary.handovers else {
        return String::new();
    };
    let mut s = format!(
        "<h2>Energy hand-overs: {count}</h2><p>A track losing more than half of its share of \
         the frame's energy in one pair while a track within the tracking gate gains it: the \
         lights stayed while the light moved from one to the other.</p>\n"
    );
    if r.handovers.is_empty() {
        return s;
    }
    let mut order: Vec<&crate::measure::tracks::Handover> = r.handovers.iter().collect();
    order.sort_by(|a, b| {
        (b.share_before - b.share_after)
            .total_cmp(&(a.share_before - a.share_after))
            .then(a.from.cmp(&b.from))
    });
    s.push_str(
        "<table><tr><th>pair</th><th>track losing</th><th>share before → after</th>\
         <th>track gaining</th><th>share gained</th><th>apart °</th></tr>\n",
    );
    for h in order.iter().take(10) {
        let _ = writeln!(
            s,
            r#"<tr><td>{}→{}</td><td>#{}</td><td class="n">{} → {}</td><td>#{}</td><td class="n">{}</td><td class="n">{}</td></tr>"#,
            h.from,
            h.to,
            h.losing_track,
            fmt(Some(h.share_before)),
            fmt(Some(h.share_after)),
            h.gaining_track,
            fmt(Some(h.share_gained)),
            fmt(Some(h.apart_deg)),
        );
    }
    s.push_str("</table>\n");
    s
}

/// Direction (azimuth, elevation) and energy over time of the brightest tracks.
fn timeline(r: &Report) -> String {
    if r.tracks.is_empty() {
        return String::new();
    }
    const COLOURS: [&str; 8] = [
        "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf",
    ];
    let x: Vec<f64> = r.frames.iter().map(|f| f.frame as f64).collect();
    let mut s = format!(
        "<h2>The {} brightest tracks</h2><p>Direction and energy per frame (the lines join \
         the frames a track has a light in).</p>\n",
        r.tracks.len()
    );
    let series =
        |pick: fn(&super::TrackPoint) -> f64, unwrap: bool| -> Vec<(String, Vec<f64>, &str)> {
            r.tracks
                .iter()
                .zip(COLOURS.iter().cycle())
                .map(|(t, &c)| {
                    // Longitudes unwrapped along the track, so crossing ±180° is no jump.
                    let mut last: Option<f64> = None;
                    let at: std::collections::HashMap<i64, f64> = t
                        .points
                        .iter()
                        .map(|p| {
                            let mut v = pick(p);
                            if let (true, Some(l)) = (unwrap, last) {
                                v = l + (v - l + 180.0).rem_euclid(360.0) - 180.0;
                            }
                            last = Some(v);
                            (p.frame, v)
                        })
                        .collect();
                    let ys = r
                        .frames
                        .iter()
                        .map(|f| at.get(&f.frame).copied().unwrap_or(f64::NAN))
                        .collect();
                    (format!("#{}", t.track), ys, c)
                })
                .collect()
        };
    // (title, unit, value, whether the axis fits the data, whether to unwrap it)
    for (title, unit, pick, angle, unwrap) in [
        (
            "Energy of the brightest tracks",
            "Y of rgb",
            (|p: &super::TrackPoint| p.energy) as fn(&super::TrackPoint) -> f64,
            false,
            false,
        ),
        (
            "Azimuth (longitude, unwrapped) of the brightest tracks",
            "degrees",
            |p| p.longitude_deg,
            true,
            true,
        ),
        (
            "Elevation (latitude) of the brightest tracks",
            "degrees",
            |p| p.latitude_deg,
            true,
            false,
        ),
    ] {
        let owned = series(pick, unwrap);
        let refs: Vec<(&str, Vec<f64>, &str)> = owned
            .iter()
            .map(|(n, v, c)| (n.as_str(), v.clone(), *c))
            .collect();
        s += &chart_in(title, unit, &x, &refs, angle);
    }
    s
}

/// The whole page.
pub fn render(r: &Report) -> String {
    let s = &r.summary;
    let mut page = String::new();
    let _ = write!(
        page,
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>probecut stability report</title>
<style>body{{font-family:system-ui,sans-serif;margin:24px;max-width:780px;color:#222}}
table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:3px 8px;text-align:left}}
td.n{{text-align:right;font-variant-numeric:tabular-nums}}figure{{margin:12px 0}}</style></head>
<body><h1>probecut stability report</h1>
<p>Tracks: <code>{}</code> · {} lights requested · {} frames · {} frame pairs · {} normals · glossy Phong exponent {}{}</p>
<h2>Summary</h2><table><tr><th>measure</th><th>value</th><th>definition</th></tr>
"#,
        esc(&r.settings.tracks),
        format!(
            "{} cut, {:?} split{}, {}",
            r.settings.cut,
            r.settings.split,
            r.settings
                .warmup
                .map_or(String::new(), |k| format!(", {k} warm-up frames")),
            r.settings.lights
        )
        .to_lowercase(),
        s.frames,
        s.pairs,
        r.settings.normals,
        r.settings.glossy_exponent,
        if r.settings.exact {
            " · compared with exact integration of every frame"
        } else {
            " · lights only (made without the frames, so no exact comparisons)"
        },
    );
    for (name, value, _) in super::check::measures(s) {
        let def = r.definitions.get(name).map(String::as_str).unwrap_or("");
        let _ = writeln!(
            page,
            r#"<tr><td>{name}</td><td class="n">{}</td><td>{}</td></tr>"#,
            fmt(value),
            esc(def)
        );
    }
    page.push_str("</table>\n");
    page += &worst_pairs(r);
    page += &handover_table(r);
    page.push_str("<h2>Per frame</h2>\n");
    let xp: Vec<f64> = r.pairs.iter().map(|p| p.to as f64).collect();
    if !xp.is_empty() {
        page += &chart(
            "Jitter (energy-weighted mean, p95)",
            "degrees",
            &xp,
            &[
                (
                    "mean",
                    r.pairs.iter().map(|p| p.jitter_deg).collect(),
                    "#1f77b4",
                ),
                (
                    "p95",
                    r.pairs.iter().map(|p| p.jitter_p95_deg).collect(),
                    "#ff7f0e",
                ),
            ],
        );
        page += &chart(
            "Energy flicker",
            "|Δ ln E|",
            &xp,
            &[(
                "energy",
                r.pairs.iter().map(|p| p.energy_flicker).collect(),
                "#2ca02c",
            )],
        );
        page += &chart(
            "Irradiance flicker from the lights",
            "relative change",
            &xp,
            &[
                (
                    "diffuse",
                    r.pairs.iter().map(|p| p.diffuse_flicker).collect(),
                    "#1f77b4",
                ),
                (
                    "glossy",
                    r.pairs.iter().map(|p| p.glossy_flicker).collect(),
                    "#d62728",
                ),
            ],
        );
        page += &chart(
            "Churn (tracks ended + begun)",
            "",
            &xp,
            &[(
                "churn",
                r.pairs.iter().map(|p| (p.ended + p.begun) as f64).collect(),
                "#9467bd",
            )],
        );
    }
    let xf: Vec<f64> = r.frames.iter().map(|f| f.frame as f64).collect();
    if !xf.is_empty() {
        page += &chart(
            "Light count",
            "",
            &xf,
            &[(
                "lights",
                r.frames.iter().map(|f| f.lights as f64).collect(),
                "#8c564b",
            )],
        );
        if r.settings.exact {
            // Separate axes: glossy error is typically 10–50× the diffuse.
            for (title, values, colour) in [
                (
                    "Diffuse error against exact (RMS over normals / mean)",
                    r.frames.iter().map(|f| f.diffuse_error).collect::<Vec<_>>(),
                    "#1f77b4",
                ),
                (
                    "Glossy error against exact (RMS over normals / mean)",
                    r.frames.iter().map(|f| f.glossy_error).collect(),
                    "#d62728",
                ),
            ] {
                let values = values.into_iter().map(|v| v.unwrap_or(f64::NAN)).collect();
                page += &chart(title, "", &xf, &[("error", values, colour)]);
            }
        }
    }
    page += &timeline(r);
    page.push_str("</body></html>\n");
    page
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every point of an angle chart whose values go negative and past −180° (as an
    /// unwrapped longitude does) lies inside the plot area: its y axis fits the data.
    #[test]
    fn angle_charts_fit_their_data() {
        let x: Vec<f64> = (0..10).map(f64::from).collect();
        let lon: Vec<f64> = (0..10).map(|f| -170.0 - 3.0 * f as f64).collect();
        let svg = chart_in("Azimuth", "degrees", &x, &[("#1", lon, "#000")], true);
        let points = svg
            .split("points=\"")
            .nth(1)
            .and_then(|s| s.split('"').next())
            .unwrap_or_default();
        let ys: Vec<f64> = points
            .split(' ')
            .filter_map(|p| p.split(',').nth(1)?.parse().ok())
            .collect();
        assert_eq!(ys.len(), 10, "{svg}");
        assert!(
            ys.iter().all(|&y| (28.0..=220.0 - 36.0).contains(&y)),
            "{ys:?}"
        );
        // Counts keep their axis from 0.
        let svg = chart("Count", "", &x, &[("n", vec![5.0; 10], "#000")]);
        assert!(svg.contains(">0</text>"), "{svg}");
    }
}
