//! The files of `probecut eval`: eval.md (a table to read), eval.csv (every number) and
//! eval.svg (diffuse error against time per frame, log–log, one line per method, one panel
//! per probe).

use crate::error::{Error, Result};
use crate::eval::{Method, Row};
use std::fmt::Write;
use std::path::Path;

fn pct(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v < 1e-4 {
        format!("{:.1e}%", v * 100.0)
    } else {
        format!("{:.3}%", v * 100.0)
    }
}

fn count(r: &Row) -> String {
    match r.method {
        Method::Sh9 => "9 coeff.".into(),
        _ if r.produced != r.lights => format!("{} ({} made)", r.lights, r.produced),
        _ => r.lights.to_string(),
    }
}

/// The probes in order of first appearance, with their rows.
fn by_probe(rows: &[Row]) -> Vec<(&str, Vec<&Row>)> {
    let mut out: Vec<(&str, Vec<&Row>)> = Vec::new();
    for r in rows {
        match out.iter_mut().find(|(p, _)| *p == r.probe) {
            Some((_, v)) => v.push(r),
            None => out.push((&r.probe, vec![r])),
        }
    }
    out
}

/// eval.md: per probe, a table of method, count, time and errors.
#[must_use]
pub fn markdown(rows: &[Row]) -> String {
    let mut s = String::from(
        "# probecut eval\n\nTime: median per frame on one thread, decode excluded (shown apart). \
Errors against exact integration over every pixel: RMS and worst over the normals, relative \
to the mean; glossy is a normalised Phong lobe of exponent 32; energy is the largest \
per-channel error of the total. The sampled rows are the mean over the seeds.\n",
    );
    for (probe, rows) in by_probe(rows) {
        let r0 = rows[0];
        let _ = write!(
            s,
            "\n## {probe} ({}×{}, decode {:.2} ms)\n\n\
| method | lights | time (ms) | diffuse RMS | diffuse worst | glossy RMS | glossy worst | energy |\n\
|---|---:|---:|---:|---:|---:|---:|---:|\n",
            r0.width, r0.height, r0.decode_ms
        );
        for r in rows {
            let _ = writeln!(
                s,
                "| {} | {} | {:.3} | {} | {} | {} | {} | {} |",
                r.method.name(),
                count(r),
                r.time_ms,
                pct(r.diffuse_rms),
                pct(r.diffuse_worst),
                pct(r.glossy_rms),
                pct(r.glossy_worst),
                if r.energy_error < 1e-9 {
                    "< 1e-9".to_string()
                } else {
                    format!("{:.1e}", r.energy_error)
                }
            );
        }
    }
    s.push_str(&against_median(rows));
    s
}

/// Each method's errors and time over the median cut's (`median-centroid`) at the same
/// count, as the geometric mean over the probes: below 1 is better.
fn against_median(rows: &[Row]) -> String {
    let base = |r: &Row| {
        rows.iter().find(|b| {
            b.method == Method::MedianCentroid && b.probe == r.probe && b.lights == r.lights
        })
    };
    let mut keys: Vec<(Method, usize)> = Vec::new();
    for r in rows {
        if r.method != Method::MedianCentroid
            && r.method != Method::Sh9
            && base(r).is_some()
            && !keys.contains(&(r.method, r.lights))
        {
            keys.push((r.method, r.lights));
        }
    }
    if keys.is_empty() {
        return String::new();
    }
    let mut s = String::from(
        "\n## Against the median cut\n\nGeometric mean over the probes of each method's value \
over the median cut's (median-centroid) at the same count; below 1 is better.\n\n\
| method | lights | diffuse RMS | glossy RMS | time |\n|---|---:|---:|---:|---:|\n",
    );
    for (method, lights) in keys {
        let pairs: Vec<(&Row, &Row)> = rows
            .iter()
            .filter(|r| r.method == method && r.lights == lights)
            .filter_map(|r| base(r).map(|b| (r, b)))
            .collect();
        let geo = |f: &dyn Fn(&Row) -> f64| {
            let logs: Vec<f64> = pairs
                .iter()
                .map(|(r, b)| (f(r) / f(b)).ln())
                .filter(|v| v.is_finite())
                .collect();
            if logs.is_empty() {
                f64::NAN
            } else {
                (logs.iter().sum::<f64>() / logs.len() as f64).exp()
            }
        };
        let _ = writeln!(
            s,
            "| {} | {lights} | {:.2} | {:.2} | {:.1}× |",
            method.name(),
            geo(&|r| r.diffuse_rms),
            geo(&|r| r.glossy_rms),
            geo(&|r| r.time_ms),
        );
    }
    s
}

/// eval.csv: one line per row, full precision.
#[must_use]
pub fn csv(rows: &[Row]) -> String {
    let mut s = String::from(
        "probe,width,height,method,lights,produced,time_ms,decode_ms,diffuse_rms,diffuse_worst,glossy_rms,glossy_worst,energy_error\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{}",
            csv_field(&r.probe),
            r.width,
            r.height,
            r.method.name(),
            r.lights,
            r.produced,
            r.time_ms,
            r.decode_ms,
            r.diffuse_rms,
            r.diffuse_worst,
            r.glossy_rms,
            r.glossy_worst,
            r.energy_error
        );
    }
    s
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

const COLOURS: [(Method, &str); 5] = [
    (Method::MedianCentroid, "#1f77b4"),
    (Method::MedianCenter, "#9ecae1"),
    (Method::Variance, "#d62728"),
    (Method::Sh9, "#2ca02c"),
    (Method::Sampled, "#7f7f7f"),
];

/// eval.svg: per probe, diffuse RMS error (%) against time per frame (ms), both log scale.
#[must_use]
pub fn svg(rows: &[Row]) -> String {
    let probes = by_probe(rows);
    let (pw, ph, left, right, top, bottom) = (560.0, 300.0, 64.0, 150.0, 30.0, 40.0);
    let height = ph * probes.len().max(1) as f64;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{height}" viewBox="0 0 {w} {height}" font-family="sans-serif">
<rect width="{w}" height="{height}" fill="#fff"/>"##,
        w = pw + right
    );
    // Values ≤ 0 cannot be drawn on a log axis: they are held at the axis floor.
    let floor = 1e-6;
    let log = |v: f64| v.max(floor).log10();
    for (i, (probe, rows)) in probes.iter().enumerate() {
        let oy = i as f64 * ph;
        let xs: Vec<f64> = rows.iter().map(|r| log(r.time_ms)).collect();
        let ys: Vec<f64> = rows.iter().map(|r| log(r.diffuse_rms * 100.0)).collect();
        let span = |v: &[f64]| {
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min).floor();
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max).ceil();
            if hi > lo {
                (lo, hi)
            } else {
                (lo, lo + 1.0)
            }
        };
        let ((x0, x1), (y0, y1)) = (span(&xs), span(&ys));
        let px = |v: f64| left + (v - x0) / (x1 - x0) * (pw - left - 16.0);
        let py = |v: f64| oy + top + (1.0 - (v - y0) / (y1 - y0)) * (ph - top - bottom);
        let _ = writeln!(
            s,
            r##"<text x="{left}" y="{t}" font-size="14" font-weight="bold">{p}: diffuse RMS error against time per frame</text>
<rect x="{left}" y="{ry}" width="{rw}" height="{rh}" fill="none" stroke="#444"/>"##,
            t = oy + 18.0,
            p = super::html::esc(probe),
            ry = oy + top,
            rw = pw - left - 16.0,
            rh = ph - top - bottom
        );
        for d in x0 as i32..=x1 as i32 {
            let x = px(d as f64);
            let _ = writeln!(
                s,
                r##"<line x1="{x}" y1="{a}" x2="{x}" y2="{b}" stroke="#ddd"/><text x="{x}" y="{l}" font-size="11" text-anchor="middle">{v} ms</text>"##,
                a = oy + top,
                b = oy + ph - bottom,
                l = oy + ph - bottom + 14.0,
                v = 10f64.powi(d)
            );
        }
        for d in y0 as i32..=y1 as i32 {
            let y = py(d as f64);
            let _ = writeln!(
                s,
                r##"<line x1="{left}" y1="{y}" x2="{r}" y2="{y}" stroke="#ddd"/><text x="{l}" y="{ty}" font-size="11" text-anchor="end">{v}%</text>"##,
                r = pw - 16.0,
                l = left - 4.0,
                ty = y + 4.0,
                v = 10f64.powi(d)
            );
        }
        for (k, (method, colour)) in COLOURS.iter().enumerate() {
            let pts: Vec<(f64, f64, &Row)> = rows
                .iter()
                .filter(|r| r.method == *method)
                .map(|r| (px(log(r.time_ms)), py(log(r.diffuse_rms * 100.0)), *r))
                .collect();
            if pts.is_empty() {
                continue;
            }
            let path: Vec<String> = pts
                .iter()
                .map(|(x, y, _)| format!("{x:.1},{y:.1}"))
                .collect();
            let _ = writeln!(
                s,
                r##"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="2"/>"##,
                path.join(" ")
            );
            for (x, y, r) in &pts {
                let _ = writeln!(
                    s,
                    r##"<circle cx="{x:.1}" cy="{y:.1}" r="3.5" fill="{colour}"><title>{} {}: {:.3} ms, {}</title></circle>"##,
                    r.method.name(),
                    count(r),
                    r.time_ms,
                    pct(r.diffuse_rms)
                );
            }
            let ly = oy + top + 16.0 * k as f64 + 8.0;
            let _ = writeln!(
                s,
                r##"<line x1="{a}" y1="{ly}" x2="{b}" y2="{ly}" stroke="{colour}" stroke-width="3"/><text x="{t}" y="{ty}" font-size="12">{n}</text>"##,
                a = pw,
                b = pw + 20.0,
                t = pw + 26.0,
                ty = ly + 4.0,
                n = method.name()
            );
        }
    }
    s.push_str("</svg>\n");
    s
}

/// The files [`save`] writes into `dir`.
#[must_use]
pub fn files(dir: &Path) -> [std::path::PathBuf; 3] {
    ["eval.md", "eval.csv", "eval.svg"].map(|n| dir.join(n))
}

/// Creates `dir` for [`save`] (and its parents) if needed.
///
/// # Errors
///
/// It cannot be created (a read-only file system; a file, a dangling symlink or a loop of
/// symlinks in its place).
pub fn make_dir(dir: &Path) -> Result<()> {
    if let Ok(meta) = std::fs::symlink_metadata(dir) {
        let why = if meta.file_type().is_symlink() && !dir.is_dir() {
            Some(format!(
                "is a symlink (to {}) that does not lead to a directory",
                std::fs::read_link(dir).map_or_else(|_| "?".into(), |t| t.display().to_string())
            ))
        } else if !dir.is_dir() {
            Some(
                "is a file, not a directory: give a directory for eval.md, eval.csv and eval.svg"
                    .into(),
            )
        } else {
            None
        };
        if let Some(message) = why {
            return Err(Error::Input {
                path: dir.to_path_buf(),
                message,
            });
        }
    }
    std::fs::create_dir_all(dir).map_err(|source| Error::Write {
        path: dir.to_path_buf(),
        source,
    })
}

/// Writes eval.md, eval.csv and eval.svg into `dir` (created if needed), each atomically.
///
/// # Errors
///
/// A file that cannot be written.
pub fn save(rows: &[Row], dir: &Path) -> Result<()> {
    make_dir(dir)?;
    for (path, text) in files(dir)
        .iter()
        .zip([markdown(rows), csv(rows), svg(rows)])
    {
        crate::io::write_atomic(path, |out| out.write_all(text.as_bytes()))?;
    }
    Ok(())
}
