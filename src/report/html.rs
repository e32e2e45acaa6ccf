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

/// A line chart of one or more series over frame numbers, as inline SVG.
fn chart(title: &str, unit: &str, x: &[f64], series: &[(&str, Vec<f64>, &str)]) -> String {
    let (w, h, left, right, top, bottom) = (720.0, 220.0, 64.0, 16.0, 28.0, 36.0);
    let finite = |v: &&f64| v.is_finite();
    let ymax = series
        .iter()
        .flat_map(|s| s.1.iter().filter(finite))
        .fold(0.0f64, |a, &b| a.max(b));
    let ymax = if ymax > 0.0 { ymax * 1.05 } else { 1.0 };
    let (x0, x1) = (
        x.iter().copied().fold(f64::INFINITY, f64::min),
        x.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let xspan = if x1 > x0 { x1 - x0 } else { 1.0 };
    let px = |v: f64| left + (v - x0) / xspan * (w - left - right);
    let py = |v: f64| top + (1.0 - v / ymax) * (h - top - bottom);
    let mut s = String::new();
    let _ = write!(
        s,
        r##"<figure><svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" role="img" aria-label="{t}">
<rect x="0" y="0" width="{w}" height="{h}" fill="#fff"/>
<text x="{left}" y="18" font-size="14" font-weight="bold">{t}</text>
<line x1="{left}" y1="{yb}" x2="{xr}" y2="{yb}" stroke="#444"/><line x1="{left}" y1="{top}" x2="{left}" y2="{yb}" stroke="#444"/>
<text x="{lx}" y="{yt}" font-size="11" text-anchor="end">{ymax:.3}</text><text x="{lx}" y="{yb}" font-size="11" text-anchor="end">0</text>
<text x="{left}" y="{xl}" font-size="11">{x0}</text><text x="{xr}" y="{xl}" font-size="11" text-anchor="end">{x1}</text>
<text x="{xm}" y="{xl}" font-size="11" text-anchor="middle">frame{u}</text>
"##,
        t = esc(title),
        yb = h - bottom,
        xr = w - right,
        lx = left - 4.0,
        yt = top + 4.0,
        xl = h - bottom + 16.0,
        xm = (left + w - right) / 2.0,
        u = if unit.is_empty() {
            String::new()
        } else {
            format!(" · {}", esc(unit))
        },
    );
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
            w - right - 80.0 * (series.len() - i) as f64 + 10.0,
            esc(name)
        );
    }
    s.push_str("</svg></figure>\n");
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
        r.settings.lights,
        s.frames,
        s.pairs,
        r.settings.normals,
        r.settings.glossy_exponent,
        if r.settings.exact {
            " · compared with exact integration of every frame"
        } else {
            " · lights only (give --frames for the exact comparisons)"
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
    page.push_str("</table>\n<h2>Per frame</h2>\n");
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
            page += &chart(
                "Error against exact (RMS over normals / mean)",
                "",
                &xf,
                &[
                    (
                        "diffuse",
                        r.frames
                            .iter()
                            .map(|f| f.diffuse_error.unwrap_or(f64::NAN))
                            .collect(),
                        "#1f77b4",
                    ),
                    (
                        "glossy",
                        r.frames
                            .iter()
                            .map(|f| f.glossy_error.unwrap_or(f64::NAN))
                            .collect(),
                        "#d62728",
                    ),
                ],
            );
        }
    }
    page.push_str("</body></html>\n");
    page
}
