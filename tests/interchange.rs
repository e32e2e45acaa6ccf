//! Interchange: the lat-long convention on disk, output formats taken from their names,
//! USD that stays small, and version 1 lights files.

mod common;

use common::probecut;
use probecut::io::lights_file::{LightsFile, FORMAT};
use std::path::Path;
use std::process::Output;

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn the_extension_of_o_picks_the_format() {
    let dir = common::tempdir::TempDir::new();
    let base = [
        "extract",
        "sequences/probes/sunrise.exr",
        "-n",
        "8",
        "-q",
        "-o",
    ];
    let run = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = base.to_vec();
        args.push(path(&out));
        args.extend_from_slice(extra);
        (probecut(&args), out)
    };
    let (o, csv) = run("x.csv", &[]);
    ok(&o);
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("frame,light,track,dir_x"), "{text:.60}");
    assert_eq!(text.lines().count(), 9);
    let (o, usda) = run("x.USDA", &[]);
    ok(&o);
    assert!(std::fs::read_to_string(&usda)
        .unwrap()
        .starts_with("#usda 1.0"));
    let (o, json) = run("x.json", &[]);
    ok(&o);
    assert_eq!(LightsFile::load(&json).unwrap().format, FORMAT);
    // --format overrides the extension.
    let (o, forced) = run("forced.usda", &["--format", "json"]);
    ok(&o);
    assert!(LightsFile::load(&forced).is_ok());
    // Binary USD and unknown extensions are refused before any work, naming .usda.
    for name in ["x.usd", "x.usdc", "x.txt"] {
        let (o, out) = run(name, &[]);
        assert_eq!(o.status.code(), Some(2), "{name}");
        assert!(!out.exists(), "{name} was written");
        let e = stderr(&o);
        assert!(e.contains(".usda") && e.contains(name), "{e}");
    }
    let (o, _) = run("x.usda", &["--fps", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--fps"), "{}", stderr(&o));
}

#[test]
fn report_to_an_html_name_writes_that_page_and_its_json_beside_it() {
    let dir = common::tempdir::TempDir::new();
    let t = dir.path().join("t.json");
    ok(&probecut(&[
        "extract",
        "sequences/sun/sun.####.exr",
        "--frames",
        "1001-1004",
        "-n",
        "8",
        "--track",
        "-q",
        "-o",
        path(&t),
    ]));
    let page = dir.path().join("r.html");
    ok(&probecut(&["report", path(&t), "-o", path(&page)]));
    assert!(page.is_file(), "r.html is not a file");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains("<html"), "{html:.80}");
    assert!(dir.path().join("r.report.json").is_file());
    assert!(!dir.path().join("report.json").exists());
    // The lights file beside a page of the same stem is left alone.
    let page = dir.path().join("t.html");
    ok(&probecut(&["report", path(&t), "-o", path(&page)]));
    assert!(
        LightsFile::load(&t).is_ok(),
        "the lights file was overwritten"
    );
    assert!(!dir.path().join("r.html/report.html").exists());
    // A name without .html is still a directory.
    let d = dir.path().join("rep");
    ok(&probecut(&["report", path(&t), "-o", path(&d)]));
    assert!(d.join("report.html").is_file() && d.join("report.json").is_file());
}

/// A churny tracked export (every frame a different probe, so every track lives one frame)
/// stays well within 3× its JSON: tracks carry samples only where they have lights.
#[test]
fn usd_of_a_churny_sequence_stays_within_3x_of_its_json() {
    let dir = common::tempdir::TempDir::new();
    let (c, s) = (
        "sequences/probes/courtyard.exr",
        "sequences/probes/sunrise.exr",
    );
    let json = dir.path().join("c.json");
    let usda = dir.path().join("c.usda");
    let mut args = vec!["extract", c, s, c, s, c, s, c, s];
    args.extend_from_slice(&["-n", "64", "--track", "-q", "-o", path(&json)]);
    ok(&probecut(&args));
    ok(&probecut(&["track", path(&json), "-o", path(&usda)]));
    let size = |p: &Path| std::fs::metadata(p).unwrap().len() as f64;
    let ratio = size(&usda) / size(&json);
    assert!(ratio < 3.0, "USD is {ratio:.2}× the JSON");
    // Each track has a light in some frames only: its intensity has samples there and a
    // zero beside them, not one per frame of the file.
    let text = std::fs::read_to_string(&usda).unwrap();
    let tracks = text.matches("def DistantLight").count();
    let file = LightsFile::load(&json).unwrap();
    let lights: usize = file.frames.iter().map(|f| f.lights.len()).sum();
    assert!(tracks > 64, "{tracks} tracks: the sequence is not churny");
    let samples = text.matches(": (").count(); // colour and orient samples
    assert_eq!(
        samples,
        2 * lights,
        "{samples} vector samples for {lights} lights"
    );
}

/// A version 1 lights file (directions turned 180° about +Y) is converted on load.
#[test]
fn a_version_1_file_is_converted_on_load() {
    let dir = common::tempdir::TempDir::new();
    let v2 = dir.path().join("v2.json");
    ok(&probecut(&[
        "extract",
        "sequences/probes/sunrise.exr",
        "-n",
        "8",
        "-q",
        "-o",
        path(&v2),
    ]));
    let mut value: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&v2).unwrap()).unwrap();
    value["format"] = "probecut.lights/1".into();
    for l in value["frames"][0]["lights"].as_array_mut().unwrap() {
        let d = l["direction"].as_array_mut().unwrap();
        for i in [0, 2] {
            d[i] = (-d[i].as_f64().unwrap()).into();
        }
    }
    let v1 = dir.path().join("v1.json");
    std::fs::write(&v1, serde_json::to_string(&value).unwrap()).unwrap();
    let (a, b) = (
        LightsFile::load(&v2).unwrap(),
        LightsFile::load(&v1).unwrap(),
    );
    assert_eq!(b.format, FORMAT);
    for (la, lb) in a.frames[0].lights.iter().zip(&b.frames[0].lights) {
        assert_eq!(la.direction, lb.direction);
        assert_eq!(la.uv, lb.uv);
    }
    // Another format is refused, naming the one expected.
    value["format"] = "probecut.lights/9".into();
    std::fs::write(&v1, serde_json::to_string(&value).unwrap()).unwrap();
    let e = LightsFile::load(&v1).unwrap_err().to_string();
    assert!(e.contains("probecut.lights/2"), "{e}");
}

fn frames_of(out: &Path) -> Vec<i64> {
    LightsFile::load(out)
        .unwrap()
        .frames
        .iter()
        .map(|f| f.frame)
        .collect()
}

#[test]
fn frame_lists_steps_and_every_pattern_kind() {
    let dir = common::tempdir::TempDir::new();
    let out = dir.path().join("l.json");
    let cut = |input: &str, frames: Option<&str>| {
        let mut args = vec!["extract", input, "-n", "4", "-q", "-o", path(&out)];
        if let Some(f) = frames {
            args.extend_from_slice(&["--frames", f]);
        }
        probecut(&args)
    };
    ok(&cut(
        "sequences/sun/sun.####.exr",
        Some("1001-1011x2,1020,1022-1024:2"),
    ));
    assert_eq!(
        frames_of(&out),
        vec![1001, 1003, 1005, 1007, 1009, 1011, 1020, 1022, 1024]
    );
    for pattern in [
        "sequences/sun/sun.$F4.exr",
        "sequences/sun/sun.@@@@.exr",
        "sequences/sun/sun.%04d.exr",
    ] {
        ok(&cut(pattern, Some("1001-1003")));
        assert_eq!(frames_of(&out), vec![1001, 1002, 1003], "{pattern}");
        ok(&cut(pattern, None));
        assert_eq!(frames_of(&out).len(), 24, "{pattern}");
    }
    // A:B is never silently one frame.
    let o = cut("sequences/sun/sun.####.exr", Some("1001:1048"));
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("A-B"), "{}", stderr(&o));
    assert!(!out.exists() || frames_of(&out).len() == 24);
}

#[test]
fn negative_frames_follow_printf() {
    let dir = common::tempdir::TempDir::new();
    let src = common::fixture("sun/sun.1001.exr");
    for name in ["p.-002.exr", "p.-001.exr", "p.0000.exr", "p.0001.exr"] {
        std::fs::copy(&src, dir.path().join(name)).unwrap();
    }
    let out = dir.path().join("l.json");
    let pattern = dir.path().join("p.%04d.exr");
    ok(&probecut(&[
        "extract",
        path(&pattern),
        "-n",
        "4",
        "-q",
        "-o",
        path(&out),
    ]));
    assert_eq!(frames_of(&out), vec![-2, -1, 0, 1]);
    let pattern = dir.path().join("p.####.exr");
    ok(&probecut(&[
        "extract",
        path(&pattern),
        "--frames",
        "-2--1",
        "-n",
        "4",
        "-q",
        "-o",
        path(&out),
    ]));
    assert_eq!(frames_of(&out), vec![-2, -1]);
}

#[test]
fn a_mistyped_pattern_says_where_it_looked_and_what_is_there() {
    let o = probecut(&["extract", "sequences/sun/sum.####.exr", "-q"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("sequences/sun") && e.contains("sun.####.exr (24 files)"),
        "{e}"
    );
    let o = probecut(&["extract", "sequences/nowhere/sun.####.exr", "-q"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("does not exist"), "{}", stderr(&o));
}

use probecut::colour::{self, Weights};
use probecut::cut::Light;
use probecut::io::frame::{read_frame, ReadOptions};
use probecut::mapping::Mapping;
use probecut::measure::irradiance::{exact_irradiance, lights_irradiance, relative_errors};
use probecut::probe::{NonFinite, Probe};
use probecut::sphere::fibonacci_sphere;

fn read_as(rel: &str, options: ReadOptions) -> Probe {
    let mut p = read_frame(&common::fixture(rel), &options)
        .unwrap_or_else(|e| panic!("fixture {rel}: {e}"));
    p.sanitize(NonFinite::Error).unwrap();
    p
}

fn lights_of(p: &Probe, n: usize) -> Vec<Light> {
    common::median_lights(p, n)
}

/// The pixels of a disc image under its own mapping, written out from the formulas:
/// (direction, L·dΩ) for pixel centres inside the disc, with dΩ = π sin(πr)/r (angular)
/// or 4 (mirror ball) per unit area of the (a, b) plane, each pixel (2/S)² of it.
/// Negative samples count as zero.
fn disc_pixels(p: &Probe, mapping: Mapping) -> Vec<(glam::DVec3, [f64; 3])> {
    let s = p.width() as f64;
    let mut out = Vec::new();
    for y in 0..p.height() {
        for x in 0..p.width() {
            let a = 2.0 * (x as f64 + 0.5) / s - 1.0;
            let b = 1.0 - 2.0 * (y as f64 + 0.5) / s;
            let r = (a * a + b * b).sqrt();
            if r > 1.0 {
                continue;
            }
            let density = match mapping {
                Mapping::Angular => std::f64::consts::PI * (std::f64::consts::PI * r).sin() / r,
                _ => 4.0,
            };
            let alpha = match mapping {
                Mapping::Angular => std::f64::consts::PI * r,
                _ => 2.0 * r.asin(),
            };
            let d = glam::DVec3::new(a * alpha.sin() / r, b * alpha.sin() / r, alpha.cos());
            let o = density * (2.0 / s) * (2.0 / s);
            out.push((d, p.at(x, y).map(|c| c.max(0.0) as f64 * o)));
        }
    }
    out
}

/// ∫ L dΩ of a disc image under its own mapping.
fn disc_energy(pixels: &[(glam::DVec3, [f64; 3])]) -> [f64; 3] {
    let mut total = [0.0; 3];
    for (_, e) in pixels {
        for c in 0..3 {
            total[c] += e[c];
        }
    }
    total
}

/// Exact diffuse irradiance of a disc image's pixels at each normal.
fn disc_irradiance(pixels: &[(glam::DVec3, [f64; 3])], normals: &[glam::DVec3]) -> Vec<[f64; 3]> {
    normals
        .iter()
        .map(|n| {
            let mut e = [0.0; 3];
            for (d, l) in pixels {
                let c = n.dot(*d);
                if c > 0.0 {
                    for k in 0..3 {
                        e[k] += l[k] * c;
                    }
                }
            }
            e
        })
        .collect()
}

/// Angular maps and mirror balls made from the shipped lat-long probes (by the formulas,
/// in `make_fixtures.py`, with OpenImageIO): the lights keep the disc's energy within
/// 0.5%, and their diffuse error against the disc's own exact irradiance (integrated over
/// its pixels with its own solid angles) is within 1.5× of the error of lights cut from
/// the lat-long original against the original's.
#[test]
fn angular_and_mirror_ball_probes_keep_their_energy_and_accuracy() {
    let normals = fibonacci_sphere(256);
    for name in ["courtyard", "sunrise"] {
        let original = common::load(&format!("probes/{name}.exr"));
        let exact = exact_irradiance(&original, &normals);
        let base = relative_errors(
            &lights_irradiance(&lights_of(&original, 64), &normals),
            &exact,
        )
        .0;
        for mapping in [Mapping::Angular, Mapping::Mirrorball] {
            let rel = format!("interchange/{}_{name}.exr", mapping.name());
            let raw = read_frame(
                &common::fixture(&rel),
                &ReadOptions {
                    mapping: Some(Mapping::Latlong),
                    ..ReadOptions::default()
                },
            );
            // Read as it is (square): refused as lat-long, with the size named.
            let e = raw.unwrap_err().to_string();
            assert!(e.contains("512×512"), "{e}");
            let pixels = disc_pixels(&read_square(&rel), mapping);
            let want = disc_energy(&pixels);
            let disc_exact = disc_irradiance(&pixels, &normals);
            let p = read_as(
                &rel,
                ReadOptions {
                    mapping: Some(mapping),
                    ..ReadOptions::default()
                },
            );
            assert_eq!((p.width(), p.height()), (512, 256), "{rel}");
            let lights = lights_of(&p, 64);
            let got = probecut::cut::total_rgb(&lights);
            let off = common::rel3(got, want);
            let approx = lights_irradiance(&lights, &normals);
            let err = relative_errors(&approx, &disc_exact).0;
            let against_original = relative_errors(&approx, &exact).0;
            eprintln!(
                "{rel}: energy off by {off:.2e}; diffuse RMS {:.3}% against the original's \
                 {:.3}% ({:.2}×); {:.3}% against the original lat-long's exact",
                err * 100.0,
                base * 100.0,
                err / base,
                against_original * 100.0
            );
            assert!(off < 0.005, "{rel}: energy off by {off}");
            assert!(err <= 1.5 * base, "{rel}: {err} against {base}");
        }
    }
}

/// A square fixture's pixels as decoded, without the lat-long shape check.
fn read_square(rel: &str) -> Probe {
    use exr::prelude::*;
    let image = read_first_rgba_layer_from_file(
        common::fixture(rel),
        |res, _| vec![[0.0f32; 3]; res.width() * res.height()],
        |px: &mut Vec<[f32; 3]>, pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            let w = (px.len() as f64).sqrt() as usize;
            px[pos.y() * w + pos.x()] = [r, g, b];
        },
    )
    .unwrap();
    let rgb = image.layer_data.channel_data.pixels;
    let s = image.layer_data.size;
    Probe::new(s.width(), s.height(), rgb).unwrap()
}

/// One scene stored in Rec. 709 and in ACEScg (through the 3×3 matrix, each file with its
/// chromaticities attribute): the same regions, and the same lights after conversion.
#[test]
fn primaries_from_chromaticities_give_the_same_cut_in_any_space() {
    let a = read_as("interchange/rec709.exr", ReadOptions::default());
    let b = read_as("interchange/acescg.exr", ReadOptions::default());
    let acescg = colour::ACESCG.luminance_weights().unwrap();
    for (w, want) in [
        (a.luminance(), colour::REC709),
        (b.luminance(), colour::ACESCG),
    ] {
        let want = want.luminance_weights().unwrap();
        assert!(common::rel3(w, want) < 1e-6, "{w:?} vs {want:?}");
    }
    let to709 = colour::conversion(&colour::ACESCG, &colour::REC709).unwrap();
    for n in [16, 64] {
        let (la, lb) = (lights_of(&a, n), lights_of(&b, n));
        assert_eq!(la.len(), lb.len());
        for (x, y) in la.iter().zip(&lb) {
            assert_eq!(x.region, y.region, "{n} lights: regions differ");
            let back = colour::mul(&to709, y.rgb);
            assert!(common::rel3(back, x.rgb) < 1e-4, "{back:?} vs {:?}", x.rgb);
            assert!((x.direction - y.direction).length() < 1e-4);
        }
    }
    // With the paper's weights forced, ACEScg data is weighed as if it were Rec. 709, and
    // the regions differ: the attribute is what makes them agree.
    let forced = read_as(
        "interchange/acescg.exr",
        ReadOptions {
            weights: Weights::Fixed(probecut::probe::LUMINANCE),
            ..ReadOptions::default()
        },
    );
    let differ = lights_of(&forced, 64)
        .iter()
        .zip(&lights_of(&a, 64))
        .filter(|(x, y)| x.region != y.region)
        .count();
    assert!(differ > 0, "forcing the wrong weights changed nothing");
    // --primaries overrides the attribute; the weights are recorded per frame.
    let dir = common::tempdir::TempDir::new();
    let out = dir.path().join("l.json");
    ok(&probecut(&[
        "extract",
        "sequences/interchange/acescg.exr",
        "--primaries",
        "rec2020",
        "-n",
        "8",
        "-q",
        "-o",
        path(&out),
    ]));
    let rec2020 = colour::REC2020.luminance_weights().unwrap();
    assert_eq!(LightsFile::load(&out).unwrap().frames[0].luminance, rec2020);
    ok(&probecut(&[
        "extract",
        "sequences/interchange/acescg.exr",
        "-n",
        "8",
        "-q",
        "-o",
        path(&out),
    ]));
    let got = LightsFile::load(&out).unwrap().frames[0].luminance;
    assert!(common::rel3(got, acescg) < 1e-6);
    ok(&probecut(&[
        "extract",
        "sequences/interchange/acescg.exr",
        "--luminance-weights",
        "0.25,0.5,0.25",
        "-n",
        "8",
        "-q",
        "-o",
        path(&out),
    ]));
    assert_eq!(
        LightsFile::load(&out).unwrap().frames[0].luminance,
        [0.25, 0.5, 0.25]
    );
    let o = probecut(&[
        "extract",
        "sequences/interchange/acescg.exr",
        "--luminance-weights",
        "1,2",
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--luminance-weights"), "{}", stderr(&o));
}

/// Headers probecut cannot read as they say are refused, each with its reason: a cube
/// map, a data window inside the display window, --layer on a .hdr, a missing layer.
#[test]
fn headers_that_cannot_be_cut_as_they_say_are_refused_with_their_reason() {
    let dir = common::tempdir::TempDir::new();
    let out = dir.path().join("l.json");
    for (input, extra, says) in [
        ("sequences/interchange/cube.exr", vec![], "cube map"),
        (
            "sequences/interchange/data_window.exr",
            vec![],
            "data window (2, 2)–(61, 29) is not its display window (0, 0)–(63, 31)",
        ),
        (
            "sequences/codecs/radiance.hdr",
            vec!["--layer", "diffuse"],
            "no layers",
        ),
        (
            "sequences/codecs/layers.exr",
            vec!["--layer", "specular"],
            "diffuse.R",
        ),
    ] {
        let mut args = vec!["extract", input, "-q", "-o", path(&out)];
        args.extend(extra);
        let o = probecut(&args);
        assert!(!o.status.success(), "{input}");
        assert!(stderr(&o).contains(says), "{input}: {}", stderr(&o));
    }
    // A cube map given --mapping latlong is read as the user says (it is 2:1 here).
    ok(&probecut(&[
        "extract",
        "sequences/interchange/cube.exr",
        "--mapping",
        "latlong",
        "-q",
        "-o",
        path(&out),
    ]));
}

/// --yaw turns the input about +Y: a lat-long turned by a quarter turn puts the sun light
/// 90° further round, towards +X from +Z.
#[test]
fn yaw_turns_the_lights_about_y() {
    let a = read_as("probes/sunrise.exr", ReadOptions::default());
    let b = read_as(
        "probes/sunrise.exr",
        ReadOptions {
            yaw_degrees: 90.0,
            ..ReadOptions::default()
        },
    );
    let brightest = |p: &Probe| {
        lights_of(p, 16)
            .into_iter()
            .max_by(|x, y| x.energy().total_cmp(&y.energy()))
            .unwrap()
            .direction
    };
    let (da, db) = (brightest(&a), brightest(&b));
    let turned = glam::DVec3::new(da.z, da.y, -da.x); // R_y(90°): x' = z, z' = −x
    assert!(
        probecut::sphere::angle_between(turned, db) < 0.01,
        "{da} turned is {turned}, got {db}"
    );
    for c in 0..3 {
        let (ta, tb) = (a.total_rgb()[c], b.total_rgb()[c]);
        assert!((ta / tb - 1.0).abs() < 1e-6);
    }
}

/// `preview` shows the lat-long that was cut (an angular map's is 2:1, from its own
/// resampling), and `--axes` marks the convention's axes.
#[test]
fn preview_shows_the_cut_lat_long_with_its_axes() {
    let dir = common::tempdir::TempDir::new();
    let (plain, marked) = (dir.path().join("p.png"), dir.path().join("a.png"));
    for (out, extra) in [(&plain, None), (&marked, Some("--axes"))] {
        let mut args = vec![
            "preview",
            "sequences/interchange/angular_sunrise.exr",
            "--mapping",
            "angular",
            "-n",
            "16",
            "-o",
            path(out),
        ];
        args.extend(extra);
        ok(&probecut(&args));
    }
    let (a, b) = (
        image::open(&plain).unwrap().to_rgb8(),
        image::open(&marked).unwrap().to_rgb8(),
    );
    assert_eq!((a.width(), a.height()), (512, 256));
    // The +X line (u = ¼) is drawn, dashed, only with --axes.
    let x = a.width() / 4;
    let lighter = (0..a.height())
        .filter(|&y| {
            let (p, q) = (a.get_pixel(x, y).0, b.get_pixel(x, y).0);
            q.iter().zip(&p).all(|(q, p)| q >= p) && q != p
        })
        .count();
    assert!(lighter > a.height() as usize / 4, "{lighter} marked rows");
}

/// An output that is an input (the same path, through a symlink, or a hard link) is
/// refused before anything is written, and the input is left as it was.
#[test]
fn an_output_that_is_an_input_is_refused() {
    let dir = common::tempdir::TempDir::new();
    let frame = dir.path().join("sun.1001.exr");
    std::fs::copy(common::fixture("sun/sun.1001.exr"), &frame).unwrap();
    let bytes = std::fs::read(&frame).unwrap();
    let link = dir.path().join("link.exr");
    std::os::unix::fs::symlink(&frame, &link).unwrap();
    let hard = dir.path().join("hard.exr");
    std::fs::hard_link(&frame, &hard).unwrap();
    let pattern = dir.path().join("sun.####.exr");
    for out in [&frame, &link, &hard] {
        for args in [
            vec![
                "extract",
                path(&pattern),
                "-n",
                "4",
                "-q",
                "-o",
                path(out),
                "--format",
                "json",
            ],
            vec!["preview", path(&frame), "-n", "4", "-o", path(out)],
            vec![
                "render",
                path(&frame),
                "-n",
                "4",
                "--size",
                "16",
                "-o",
                path(out),
            ],
        ] {
            let o = probecut(&args);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
            assert!(stderr(&o).contains("replace the input"), "{}", stderr(&o));
            assert_eq!(
                std::fs::read(&frame).unwrap(),
                bytes,
                "{args:?} changed the input"
            );
        }
    }
    // A lights file given to track, smooth, merge or report as its own output.
    let t = dir.path().join("t.json");
    ok(&probecut(&[
        "extract",
        path(&pattern),
        "-n",
        "4",
        "--track",
        "-q",
        "-o",
        path(&t),
    ]));
    let before = std::fs::read(&t).unwrap();
    let report_json = dir.path().join("report.json");
    std::fs::copy(&t, &report_json).unwrap();
    for args in [
        vec!["track", path(&t), "-o", path(&t)],
        vec!["smooth", path(&t), "-o", path(&t)],
        vec!["merge", path(&t), "-o", path(&t)],
        vec!["report", path(&report_json), "-o", path(dir.path())],
    ] {
        let o = probecut(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert_eq!(std::fs::read(&t).unwrap(), before);
    }
}

/// Outputs that are not regular files are written as they are: `-o -` is stdout,
/// `/dev/null` and a FIFO are written directly and stay what they were, and a symlink's
/// target is replaced while the link stays.
#[test]
fn devices_fifos_stdout_and_symlinks_are_written_not_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let dir = common::tempdir::TempDir::new();
    let cut = |out: &str| {
        probecut(&[
            "extract",
            "sequences/probes/sunrise.exr",
            "-n",
            "4",
            "-q",
            "-o",
            out,
        ])
    };
    let o = cut("-");
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("probecut.lights/2"));
    // /dev/null stays the device it is (some machines have had a regular file there).
    let null_was_device =
        std::fs::metadata("/dev/null").is_ok_and(|m| m.file_type().is_char_device());
    ok(&cut("/dev/null"));
    let null_is_device =
        std::fs::metadata("/dev/null").is_ok_and(|m| m.file_type().is_char_device());
    assert_eq!(null_is_device, null_was_device);
    let fifo = dir.path().join("pipe");
    let status = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(status.success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    ok(&cut(path(&fifo)));
    assert!(reader.join().unwrap().contains("probecut.lights/2"));
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());
    let target = dir.path().join("target.json");
    std::fs::write(&target, "old").unwrap();
    let link = dir.path().join("link.json");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    ok(&cut(path(&link)));
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(LightsFile::load(&target).is_ok());
}
