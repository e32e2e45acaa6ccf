//! Pictures: `preview` (regions and lights over the frame) and `render` (a sphere lit by
//! the lights beside the exact answer).
mod common;

use common::probecut;
use probecut::cut::Light;
use probecut::picture::preview::{preview, PreviewSettings, LIGHT_COLOUR};
use probecut::picture::render::{panel_origin, render, sphere_normals};
use probecut::picture::track_colour;
use probecut::probe::Probe;
use std::path::Path;

fn lights(p: &Probe, n: usize) -> Vec<Light> {
    common::median_lights(p, n)
}

#[test]
fn preview_has_the_asked_size_and_discs_where_lights_point() {
    // Three hot pixels on black, far apart: one light each, at the pixel's direction.
    let (w, h) = (128usize, 64usize);
    let hot = [(10usize, 5usize), (64, 32), (120, 60)];
    let mut p = Probe::constant(w, h, [0.0; 3]);
    for &(x, y) in &hot {
        *p.at_mut(x, y) = [50.0; 3];
    }
    let l = lights(&p, 8);
    assert_eq!(l.len(), 3);
    for width in [256u32, 300, 64] {
        let (img, markers) = preview(
            &p,
            &l,
            None,
            &PreviewSettings {
                width,
                exposure: None,
                axes: false,
                cells: false,
            },
        );
        assert_eq!((img.width(), img.height()), (width, width / 2));
        for (light, m) in l.iter().zip(&markers) {
            // The hot pixel this light stands for (its region holds exactly one).
            let &(x, y) = hot
                .iter()
                .find(|&&(x, y)| {
                    let r = light.region;
                    (r.x0 as usize..r.x1 as usize).contains(&x)
                        && (r.y0 as usize..r.y1 as usize).contains(&y)
                })
                .unwrap();
            let (x, y) = (x as f64, y as f64);
            let want = (
                (x + 0.5) / w as f64 * width as f64,
                (y + 0.5) / h as f64 * (width / 2) as f64,
            );
            assert!(
                (m.x - want.0).abs() < 1e-6 && (m.y - want.1).abs() < 1e-6,
                "{m:?} {want:?}"
            );
            let px = img.get_pixel(m.x.floor() as u32, m.y.floor() as u32).0;
            assert_eq!(px, LIGHT_COLOUR, "disc colour at {m:?}");
        }
    }
}

#[test]
fn disc_area_is_the_energy_share_and_tracks_colour_them() {
    let p = common::load("probes/sunrise.exr");
    let l = lights(&p, 64);
    let ids: Vec<u64> = (0..l.len() as u64).map(|i| 1000 + i).collect();
    let settings = PreviewSettings {
        width: 1024,
        exposure: Some(1.0),
        axes: false,
        cells: false,
    };
    let (img, markers) = preview(&p, &l, Some(&ids), &settings);
    let total: f64 = l.iter().map(|l| l.energy()).sum();
    let area = 1024.0 * 512.0 * probecut::picture::preview::AREA_PER_SHARE;
    for (light, m) in l.iter().zip(&markers) {
        let want = (light.energy() / total * area / std::f64::consts::PI)
            .sqrt()
            .max(2.0);
        assert!((m.radius - want).abs() < 1e-9);
    }
    // The smallest disc is drawn last, on top: its centre has its track's colour.
    let (i, m) = markers
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.radius.total_cmp(&b.1.radius))
        .unwrap();
    assert_eq!(
        img.get_pixel(m.x as u32, m.y as u32).0,
        track_colour(ids[i])
    );
}

/// A constant environment lights a sphere evenly: every pixel of both exact panels has
/// one value (to one 8-bit step).
#[test]
fn exact_panels_of_a_constant_environment_are_uniform() {
    let p = Probe::constant(64, 32, [0.5, 0.6, 0.7]);
    let size = 48;
    let (img, _) = render(&p, &[(4, lights(&p, 4))], size);
    let pixels = sphere_normals(size);
    for row in [0, 2] {
        let (ox, oy) = panel_origin(row, 0, size);
        let values: Vec<[u8; 3]> = pixels
            .iter()
            .map(|(x, y, _)| img.get_pixel(ox + x, oy + y).0)
            .collect();
        for c in 0..3 {
            let lo = values.iter().map(|v| v[c]).min().unwrap();
            let hi = values.iter().map(|v| v[c]).max().unwrap();
            assert!(hi - lo <= 1, "row {row} channel {c}: {lo}..{hi}");
        }
    }
}

#[test]
fn more_lights_give_a_smaller_render_error() {
    let p = common::load("sun/sun.1001.exr");
    let sets: Vec<(usize, Vec<Light>)> =
        [16, 64, 256].iter().map(|&n| (n, lights(&p, n))).collect();
    let size = 64;
    let (img, errors) = render(&p, &sets, size);
    assert_eq!(img.width(), panel_origin(0, 4, size).0);
    assert_eq!(img.height(), panel_origin(4, 0, size).1);
    assert!(errors[2].diffuse_rms < errors[0].diffuse_rms, "{errors:?}");
    assert!(errors[2].glossy_rms < errors[0].glossy_rms, "{errors:?}");
    assert!(errors
        .iter()
        .all(|e| e.diffuse_rms.is_finite() && e.glossy_rms.is_finite()));
}

fn png_size(path: &Path) -> (u32, u32) {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (img.width(), img.height())
}

#[test]
fn commands_write_one_png_per_frame() {
    let dir = common::tempdir::TempDir::new();
    let one = dir.path().join("p.png");
    let o = probecut(&[
        "preview",
        "sequences/sun/sun.1001.exr",
        "-o",
        one.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(png_size(&one), (512, 256));
    let many = dir.path().join("previews");
    let o = probecut(&[
        "preview",
        "sequences/sun/sun.####.exr",
        "--frames",
        "1001-1003",
        "--width",
        "256",
        "--exposure",
        "-2",
        "-o",
        many.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in 1001..=1003 {
        assert_eq!(png_size(&many.join(format!("preview.{f}.png"))), (256, 128));
    }
    // Several frames into one .png: refused, nothing written.
    let bad = dir.path().join("bad.png");
    let o = probecut(&[
        "preview",
        "sequences/sun/sun.####.exr",
        "-o",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!bad.exists());
    let r = dir.path().join("r.png");
    let o = probecut(&[
        "render",
        "sequences/sun/sun.1001.exr",
        "--lights",
        "4,16",
        "--size",
        "32",
        "-o",
        r.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        png_size(&r),
        (panel_origin(0, 3, 32).0, panel_origin(4, 0, 32).1)
    );
    let o = probecut(&[
        "render",
        "sequences/hard/corrupt.exr",
        "-o",
        r.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
}

/// A preview of refined lights draws their Voronoi cells (boundary lines where the nearest
/// light changes), a different picture from the rectangles of the same lights.
#[test]
fn preview_of_refined_lights_draws_their_cells() {
    let p = common::load("probes/sunrise.exr");
    let l = probecut::cut::refine::refine(&p, &lights(&p, 16), 5);
    let settings = |cells| PreviewSettings {
        width: 512,
        exposure: Some(1e-9),
        axes: false,
        cells,
    };
    let (cells, _) = preview(&p, &l, None, &settings(true));
    let (rects, _) = preview(&p, &l, None, &settings(false));
    assert_ne!(cells, rects);
    // With the frame exposed to black, boundary pixels are the only yellow ones.
    let yellow = |img: &image::RgbImage, x: u32, y: u32| {
        let px = img.get_pixel(x, y).0;
        px[0] > 100 && px[1] > 80 && px[2] < 10 && px != [0, 0, 0]
    };
    let boundary = (0..256).flat_map(|y| (0..512).map(move |x| (x, y)));
    let count = boundary.filter(|&(x, y)| yellow(&cells, x, y)).count();
    assert!(count > 512, "{count} boundary pixels");
}

/// `render --tracks` renders exactly the lights a file holds for each frame (a coherent
/// cut's here), in one column beside the exact sphere: the picture is the one the library
/// renders from those lights, and a frame the file lacks is refused.
/// Writes the tracked lights of the sun fixture's frames 1001–1002 (16 per frame) to `out`.
fn sun_tracks(out: &str) {
    let o = probecut(&[
        "extract",
        "sequences/sun/sun.####.exr",
        "--frames",
        "1001-1002",
        "-n",
        "16",
        "--track",
        "-q",
        "-o",
        out,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn render_shows_the_lights_of_a_lights_file() {
    let dir = common::tempdir::TempDir::new();
    let tracks = dir.path().join("t.json");
    let tracks_arg = tracks.to_str().unwrap();
    sun_tracks(tracks_arg);
    let out = dir.path().join("renders");
    let o = probecut(&[
        "render",
        "sequences/sun/sun.####.exr",
        "--frames",
        "1001-1002",
        "--tracks",
        tracks_arg,
        "--size",
        "32",
        "-q",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let file = probecut::io::lights_file::LightsFile::load(&tracks).unwrap();
    for record in &file.frames {
        let path = out.join(format!("render.{}.png", record.frame));
        // The exact column and one column of the file's lights.
        assert_eq!(
            png_size(&path),
            (panel_origin(0, 2, 32).0, panel_origin(4, 0, 32).1)
        );
        let mut probe = probecut::io::frame::read_frame(
            Path::new(&record.file),
            &probecut::io::frame::ReadOptions::default(),
        )
        .unwrap();
        probe.sanitize(probecut::probe::NonFinite::Error).unwrap();
        let lights: Vec<Light> = record
            .lights
            .iter()
            .map(|l| l.light(record.width, record.height))
            .collect();
        let (img, _) = render(&probe, &[(lights.len(), lights)], 32);
        let want = dir.path().join("want.png");
        probecut::picture::save_png(&img, &want).unwrap();
        assert!(std::fs::read(&path).unwrap() == std::fs::read(&want).unwrap());
    }
    let o = probecut(&[
        "render",
        "sequences/sun/sun.1005.exr",
        "--tracks",
        tracks_arg,
        "-q",
        "-o",
        dir.path().join("x.png").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is not in"));
}

/// `render --tracks` and `preview --tracks` take any format probecut writes: the CSV view
/// renders to the JSON file's bytes (the same lights), the USD layer to its lights within
/// the layer's f32 precision, a one-frame file serves any frame, and a binary USD or a
/// file that is not probecut's is refused by name (exit 2).
#[test]
fn render_and_preview_read_the_csv_view_and_the_usd_layer() {
    let dir = common::tempdir::TempDir::new();
    let s = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let seq = "sequences/sun/sun.####.exr";
    let ok = |o: std::process::Output| {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    sun_tracks(&s("t.json"));
    for ext in ["csv", "usda"] {
        ok(probecut(&[
            "track",
            &s("t.json"),
            "-q",
            "-o",
            &s(&format!("t.{ext}")),
        ]));
    }
    let render = |tracks: &str, out: &str| {
        ok(probecut(&[
            "render",
            seq,
            "--frames",
            "1001-1002",
            "--tracks",
            tracks,
            "--size",
            "32",
            "-o",
            out,
        ]))
    };
    let json = render(&s("t.json"), &s("json/"));
    let csv = render(&s("t.csv"), &s("csv/"));
    let usda = render(&s("t.usda"), &s("usda/"));
    for frame in [1001, 1002] {
        let png = |d: &str| std::fs::read(dir.path().join(d).join(format!("render.{frame}.png")));
        assert!(png("json").unwrap() == png("csv").unwrap(), "frame {frame}");
        assert!(png("usda").is_ok());
    }
    // The errors each render prints (3 significant digits) agree for all three.
    let errors = |log: &str| -> Vec<String> {
        log.lines()
            .filter(|l| l.contains("RMS"))
            .map(String::from)
            .collect()
    };
    assert_eq!(errors(&json), errors(&csv));
    assert_eq!(errors(&json), errors(&usda));
    assert_eq!(errors(&json).len(), 2);
    // A one-frame layer serves a frame of any number.
    ok(probecut(&[
        "extract",
        "sequences/sun/sun.1003.exr",
        "-n",
        "8",
        "-q",
        "-o",
        &s("one.usda"),
    ]));
    ok(probecut(&[
        "preview",
        "sequences/sun/sun.1005.exr",
        "--tracks",
        &s("one.usda"),
        "-q",
        "-o",
        &s("p.png"),
    ]));
    assert!(std::fs::metadata(s("p.png")).unwrap().len() > 0);
    // Refused, by name.
    std::fs::write(s("t.usdc"), b"PXR-USDC").unwrap();
    std::fs::write(s("bad.csv"), b"frame,light\n1,2\n").unwrap();
    for (file, says) in [("t.usdc", "binary .usdc"), ("bad.csv", "line 1")] {
        let o = probecut(&[
            "render",
            seq,
            "--frames",
            "1001",
            "--tracks",
            &s(file),
            "-o",
            &s("x.png"),
        ]);
        assert_eq!(o.status.code(), Some(2));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(file) && err.contains(says), "{err}");
    }
}
