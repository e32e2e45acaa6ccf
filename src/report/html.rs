//! report.html: one self-contained page (no scripts, no network) with a summary table and
//! inline SVG plots of the measures per frame.

use super::document::{Report, TrackPoint};
use std::fmt::Write;

/// Text escaped for HTML and SVG.
pub(crate) fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

use super::document::significant as sig;

fn fmt(v: Option<f64>) -> String {
    v.map_or_else(|| "—".into(), sig)
}

/// How a chart's y axis spans its values.
#[derive(Clone, Copy)]
struct YAxis {
    /// From 0 (a measure that is never negative), else the data's own range.
    from_zero: bool,
    /// Ticks on whole numbers only (counts).
    integer: bool,
}

const FROM_ZERO: YAxis = YAxis {
    from_zero: true,
    integer: false,
};
const FIT: YAxis = YAxis {
    from_zero: false,
    integer: false,
};

/// Ticks for values in [lo, hi]: the smallest step of 1, 2 or 5 × 10^k (at least 1 when
/// `integer`) that spans them in at most `count` + 1 intervals, from a multiple of the step
/// at or below lo to one at or above hi. Returns the ticks (first and last are the axis'
/// ends) and the step.
fn nice_ticks(lo: f64, hi: f64, count: usize, integer: bool) -> (Vec<f64>, f64) {
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, lo + 0.5)
    };
    let intervals = |step: f64| ((hi / step).ceil() - (lo / step).floor()) as usize;
    let exponent = ((hi - lo) / count.max(1) as f64).log10().floor() as i32 - 1;
    // m × 10^e, divided when e < 0 so that 5 × 10^-5 is the double nearest 5e-5.
    let power = |m: f64, e: i32| {
        if e < 0 {
            m / 10f64.powi(-e)
        } else {
            m * 10f64.powi(e)
        }
    };
    let mut step = (0..12)
        .map(|k| power([1.0, 2.0, 5.0][k % 3], exponent + k as i32 / 3))
        .map(|s| if integer { s.round().max(1.0) } else { s })
        .find(|&s| intervals(s) <= count + 1)
        .unwrap_or(hi - lo);
    if !(step > 0.0 && step.is_finite()) {
        step = 1.0;
    }
    let (first, last) = ((lo / step).floor(), (hi / step).ceil());
    let ticks = (0..=(last - first) as i64)
        .map(|k| (first + k as f64) * step)
        .collect();
    (ticks, step)
}

/// A tick's label: with as many decimals as the step needs, in scientific notation when
/// the step is below 0.001 or the ticks reach 100000.
fn tick_label(v: f64, step: f64, largest: f64) -> String {
    if v.abs() < step * 1e-6 {
        return "0".into();
    }
    if step < 1e-3 || largest >= 1e5 {
        let exponent = v.abs().log10().floor();
        let decimals = (exponent - step.log10().floor()).max(0.0) as usize;
        let t = format!("{v:.decimals$e}");
        return t;
    }
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    format!("{v:.decimals$}")
}

/// A line chart of one or more series over frame numbers, as inline SVG, with ticks on
/// both axes and the legend on a line of its own under the title. The plot area is the
/// `rect` of class `plot`; every point of every series (`polyline` of class `series`) lies
/// inside it.
fn chart(
    title: &str,
    unit: &str,
    x: &[f64],
    series: &[(&str, Vec<f64>, &str)],
    axis: YAxis,
) -> String {
    let (w, left, right, bottom) = (720.0, 64.0, 16.0, 40.0);
    // Legend entries left to right under the title, wrapping; about 7 px a character.
    let mut legend = Vec::new();
    let (mut lx, mut row) = (left, 0usize);
    for (name, _, colour) in series {
        let width = 28.0 + 7.0 * name.chars().count() as f64;
        if lx + width > w - right && lx > left {
            lx = left;
            row += 1;
        }
        legend.push((lx, row, *name, *colour));
        lx += width;
    }
    let rows = if series.len() > 1 { row + 1 } else { 0 };
    let top = 46.0 + 16.0 * rows as f64;
    let h = top + 160.0 + bottom;
    let values = || {
        series
            .iter()
            .flat_map(|s| s.1.iter().copied().filter(|v| v.is_finite()))
    };
    let (lo, hi) = values().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let (lo, hi) = match (lo.is_finite(), axis.from_zero) {
        (false, _) => (0.0, 1.0),
        (true, true) => (lo.min(0.0), hi.max(0.0)),
        (true, false) => (lo, hi),
    };
    let (yticks, ystep) = nice_ticks(lo, hi, 4, axis.integer);
    let (ymin, ymax) = (yticks[0], yticks[yticks.len() - 1]);
    let (x0, x1) = (
        x.iter().copied().fold(f64::INFINITY, f64::min),
        x.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let (x0, x1) = if x0.is_finite() { (x0, x1) } else { (0.0, 1.0) };
    let xspan = if x1 > x0 { x1 - x0 } else { 1.0 };
    let (pw, ph) = (w - left - right, h - top - bottom);
    let px = |v: f64| left + (v - x0) / xspan * pw;
    let py = |v: f64| top + (1.0 - (v - ymin) / (ymax - ymin)) * ph;
    let mut s = String::new();
    let _ = write!(
        s,
        r##"<figure><svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" role="img" aria-label="{t}">
<rect x="0" y="0" width="{w}" height="{h}" fill="#fff"/>
<text x="{left}" y="18" font-size="14" font-weight="bold">{t}{u}</text>
"##,
        t = esc(title),
        u = if unit.is_empty() {
            String::new()
        } else {
            format!(
                " <tspan font-weight=\"normal\" font-size=\"12\">({})</tspan>",
                esc(unit)
            )
        },
    );
    if rows > 0 {
        for (lx, row, name, colour) in &legend {
            let y = 40.0 + 16.0 * *row as f64;
            let _ = writeln!(
                s,
                r#"<line x1="{lx}" y1="{ly}" x2="{lx2}" y2="{ly}" stroke="{colour}" stroke-width="2"/><text x="{tx}" y="{y}" font-size="12">{}</text>"#,
                esc(name),
                ly = y - 4.0,
                lx2 = lx + 16.0,
                tx = lx + 20.0,
            );
        }
    }
    let largest = yticks.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    for &v in &yticks {
        let y = py(v);
        let _ = writeln!(
            s,
            r##"<line x1="{left}" y1="{y:.1}" x2="{xr}" y2="{y:.1}" stroke="#eee"/><text x="{lx}" y="{ty:.1}" font-size="11" text-anchor="end">{}</text>"##,
            tick_label(v, ystep, largest),
            xr = w - right,
            lx = left - 4.0,
            ty = y + 4.0,
        );
    }
    // Frame ticks inside the data's range, about eight of them.
    let (xticks, _) = nice_ticks(x0, x1, 8, true);
    for v in xticks.into_iter().filter(|&v| v >= x0 && v <= x1) {
        let _ = writeln!(
            s,
            r##"<line x1="{x:.1}" y1="{yb}" x2="{x:.1}" y2="{yt}" stroke="#444"/><text x="{x:.1}" y="{yl}" font-size="11" text-anchor="middle">{v}</text>"##,
            x = px(v),
            yb = h - bottom,
            yt = h - bottom + 4.0,
            yl = h - bottom + 16.0,
        );
    }
    let _ = writeln!(
        s,
        r##"<rect class="plot" x="{left}" y="{top}" width="{pw}" height="{ph}" fill="none" stroke="#444"/><text x="{xm}" y="{yl}" font-size="11" text-anchor="middle">frame</text>"##,
        xm = left + pw / 2.0,
        yl = h - 6.0,
    );
    for (name, ys, colour) in series {
        let pts: Vec<String> = x
            .iter()
            .zip(ys)
            .filter(|(_, y)| y.is_finite())
            .map(|(&xv, &yv)| format!("{:.1},{:.1}", px(xv), py(yv)))
            .collect();
        let _ = writeln!(
            s,
            r#"<polyline class="series" data-name="{}" fill="none" stroke="{colour}" stroke-width="1.5" points="{}"/>"#,
            esc(name),
            pts.join(" "),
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
    let series = |pick: fn(&TrackPoint) -> f64, unwrap: bool| -> Vec<(String, Vec<f64>, &str)> {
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
    // (title, unit, value, its axis, whether to unwrap it)
    for (title, unit, pick, axis, unwrap) in [
        (
            "Energy of the brightest tracks",
            "Y of rgb",
            (|p: &TrackPoint| p.energy) as fn(&TrackPoint) -> f64,
            FROM_ZERO,
            false,
        ),
        (
            "Azimuth (longitude, unwrapped) of the brightest tracks",
            "degrees",
            |p| p.longitude_deg,
            FIT,
            true,
        ),
        (
            "Elevation (latitude) of the brightest tracks",
            "degrees",
            |p| p.latitude_deg,
            FIT,
            false,
        ),
    ] {
        let owned = series(pick, unwrap);
        let refs: Vec<(&str, Vec<f64>, &str)> = owned
            .iter()
            .map(|(n, v, c)| (n.as_str(), v.clone(), *c))
            .collect();
        s += &chart(title, unit, &x, &refs, axis);
    }
    s
}

/// The verdict at the top of the page: every comparison with the baseline and the limits
/// the report was made with, passed or failed, or what to give for one.
fn verdict(r: &Report) -> String {
    let Some(found) = &r.verdict else {
        return format!(
            "<div class=\"verdict none\"><strong>No verdict:</strong> no limits were given. \
             Make the report with <code>--baseline base.json</code> or <code>--max-…</code> \
             limits (as <code>probecut check</code> takes them) for one. Energy hand-overs: {}.</div>\n",
            r.summary.handovers.map_or("not measured".into(), |h| h.to_string())
        );
    };
    let failed = found.iter().filter(|f| !f.passed).count();
    let (class, head) = if failed == 0 {
        (
            "pass",
            format!("PASS: all {} comparisons within their bounds", found.len()),
        )
    } else {
        (
            "fail",
            format!(
                "FAIL: {failed} of {} comparisons out of bounds",
                found.len()
            ),
        )
    };
    let mut s = format!(
        "<div class=\"verdict {class}\"><strong>{head}</strong><table><tr><th>measure</th>\
         <th>now</th><th>baseline or limit</th><th>bound</th><th>result</th></tr>\n"
    );
    let mut order: Vec<&super::check::Finding> = found.iter().collect();
    order.sort_by_key(|f| f.passed);
    for f in order {
        let _ = writeln!(
            s,
            r#"<tr class="{}"><td>{}</td><td class="n">{}</td><td class="n">{}</td><td>{}</td><td>{}</td></tr>"#,
            if f.passed { "pass" } else { "fail" },
            esc(&f.measure),
            sig(f.now),
            sig(f.baseline),
            esc(&f.bound),
            if f.passed { "passed" } else { "FAILED" },
        );
    }
    s.push_str("</table></div>\n");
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
td.n{{text-align:right;font-variant-numeric:tabular-nums}}figure{{margin:12px 0}}
.verdict{{border:2px solid #888;padding:8px 12px;margin:12px 0;background:#f6f6f6}}
.verdict.pass{{border-color:#2a7d2a;background:#eef8ee}}.verdict.fail{{border-color:#b22;background:#fbeeee}}
tr.fail td{{color:#b22;font-weight:bold}}</style></head>
<body><h1>probecut stability report</h1>
<p>Tracks: <code>{}</code> · {} lights requested · {} frames · {} frame pairs · {} diffuse normals · {} glossy axes, Phong exponent {}{}</p>
{}<h2>Summary</h2><table><tr><th>measure</th><th>value</th><th>definition</th></tr>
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
        r.settings.glossy_axes,
        r.settings.glossy_exponent,
        if r.settings.exact {
            " · compared with exact integration of every frame"
        } else {
            " · lights only (made without the frames, so no exact comparisons)"
        },
        verdict(r),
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
            FROM_ZERO,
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
            FROM_ZERO,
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
            FROM_ZERO,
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
            YAxis {
                from_zero: true,
                integer: true,
            },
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
            YAxis {
                from_zero: false,
                integer: true,
            },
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
                page += &chart(title, "", &xf, &[("error", values, colour)], FROM_ZERO);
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

    /// The polyline points of an SVG chart, and its plot area (x, y, width, height).
    fn points_and_plot(svg: &str) -> (Vec<(f64, f64)>, [f64; 4]) {
        let attr = |tag: &str, name: &str| -> f64 {
            tag.split(&format!(" {name}=\""))
                .nth(1)
                .and_then(|s| s.split('"').next())
                .and_then(|v| v.parse().ok())
                .unwrap_or(f64::NAN)
        };
        let plot = svg.split("<rect class=\"plot\"").nth(1).unwrap_or_default();
        let plot = ["x", "y", "width", "height"].map(|n| attr(plot, n));
        let points = svg
            .split("points=\"")
            .skip(1)
            .filter_map(|s| s.split('"').next())
            .flat_map(|p| p.split(' '))
            .filter_map(|p| {
                let (x, y) = p.split_once(',')?;
                Some((x.parse().ok()?, y.parse().ok()?))
            })
            .collect();
        (points, plot)
    }

    /// Every point of an angle chart whose values go negative and past −180° (as an
    /// unwrapped longitude does) lies inside the plot area: its y axis fits the data.
    #[test]
    fn angle_charts_fit_their_data() {
        let x: Vec<f64> = (0..10).map(f64::from).collect();
        let lon: Vec<f64> = (0..10).map(|f| -170.0 - 3.0 * f as f64).collect();
        let lat: Vec<f64> = (0..10).map(|f| 12.0 - 4.0 * f as f64).collect();
        let svg = chart(
            "Azimuth",
            "degrees",
            &x,
            &[("#1", lon, "#000"), ("#2", lat, "#111")],
            FIT,
        );
        let (points, [px, py, pw, ph]) = points_and_plot(&svg);
        assert_eq!(points.len(), 20, "{svg}");
        for (x, y) in points {
            assert!(
                (px..=px + pw).contains(&x) && (py..=py + ph).contains(&y),
                "{x},{y} {svg}"
            );
        }
        // Nice ticks, no 16.8s: −200, −150, …, 50 (ticks at multiples of 50).
        assert!(
            svg.contains(">-200</text>") && svg.contains(">50</text>"),
            "{svg}"
        );
        // The frame axis has ticks between its ends.
        assert!(svg.contains(">4</text>"), "{svg}");
        // Counts keep their axis from 0, with whole-number ticks.
        let counts = YAxis {
            from_zero: true,
            integer: true,
        };
        let svg = chart("Count", "", &x, &[("n", vec![67.0; 10], "#000")], counts);
        assert!(
            svg.contains(">0</text>") && svg.contains(">80</text>"),
            "{svg}"
        );
        assert!(!svg.contains(".8</text>"), "{svg}");
    }

    #[test]
    fn ticks_are_round_steps_and_cover_the_data() {
        let (t, step) = nice_ticks(16.0, 67.2, 4, true);
        assert_eq!(step, 20.0);
        assert_eq!(t, vec![0.0, 20.0, 40.0, 60.0, 80.0]);
        let (t, step) = nice_ticks(47.0, 50.0, 4, true);
        assert_eq!((t[0], *t.last().unwrap(), step), (47.0, 50.0, 1.0));
        let (t, step) = nice_ticks(0.0, 2.3e-4, 4, false);
        assert_eq!(step, 5e-5);
        assert!(t[0] <= 0.0 && *t.last().unwrap() >= 2.3e-4);
        assert_eq!(tick_label(2e-4, 1e-4, 3e-4), "2e-4");
        assert_eq!(tick_label(1.5, 0.5, 2.0), "1.5");
        assert_eq!(tick_label(-150.0, 50.0, 200.0), "-150");
    }

    #[test]
    fn numbers_read_in_three_significant_digits() {
        assert_eq!(sig(0.000_234_56), "2.35e-4");
        assert_eq!(sig(0.000_1), "1e-4");
        assert_eq!(sig(0.012_345), "0.0123");
        assert_eq!(sig(12.345), "12.3");
        assert_eq!(sig(1234.5), "1234");
        assert_eq!(sig(3.0), "3");
        assert_eq!(sig(-0.5), "-0.500");
    }
}
