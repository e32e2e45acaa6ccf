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
    assert!(dir.path().join("r.json").is_file());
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
