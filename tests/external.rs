//! Checks by independent production tools: Pixar's USD library reads the `.usda` export,
//! headless Chromium loads report.html, and Blender (Cycles) renders the lights through
//! blender/probecut_lights.py.
//!
//! These need tools from outside cargo (`pip install usd-core`; Debian's `chromium`;
//! `pip install bpy` for Python 3.11, found through `PROBECUT_BLENDER_PYTHON`).
//! `.ci/run` installs them and sets `PROBECUT_EXTERNAL_TESTS=require`, under which a missing
//! tool fails the test. Without that variable a missing tool is reported on stderr and the
//! test returns early, so that `cargo test` on a fresh machine still runs everything else.
mod common;

use common::probecut;
use std::path::Path;
use std::process::{Command, Output};

fn required() -> bool {
    std::env::var("PROBECUT_EXTERNAL_TESTS").is_ok_and(|v| v == "require")
}

/// Whether `program args` runs and succeeds; panics when it does not and tools are required.
fn have(what: &str, program: &str, args: &[&str]) -> bool {
    let ok = Command::new(program)
        .args(args)
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            !required(),
            "{what} is required (PROBECUT_EXTERNAL_TESTS=require) but missing"
        );
        eprintln!("SKIPPED: {what} is not installed (`.ci/run` installs it)");
    }
    ok
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn python(script: &str, args: &[&Path]) {
    let o = Command::new("python3")
        .arg(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("tests")
                .join(script),
        )
        .args(args)
        .output()
        .expect("python3 runs");
    ok(&o);
    eprintln!("{}", String::from_utf8_lossy(&o.stdout));
}

fn usd_check(usda: &Path, json: &Path) {
    python("usd_check.py", &[usda, json]);
}

fn have_usd() -> bool {
    have(
        "Pixar's USD (pip install usd-core)",
        "python3",
        &["-c", "import pxr.UsdLux"],
    )
}

/// The brightest DistantLight of a probe with a sun points at the sun pixel, as OpenEXR's
/// lat-long map gives its direction (computed in the script from the formula, with the
/// pixel found by OpenImageIO), within one pixel's angle; at 16 and 64 lights.
#[test]
fn usd_sun_light_points_at_the_sun_pixel_as_openexr_maps_it() {
    if !have_usd()
        || !have(
            "OpenImageIO for Python (pip install openimageio)",
            "python3",
            &["-c", "import OpenImageIO"],
        )
    {
        return;
    }
    let dir = common::tempdir::TempDir::new();
    let probe = Path::new(env!("CARGO_MANIFEST_DIR")).join("sequences/probes/sunrise.exr");
    // The median cut: its regions of equal energy put a light on the sun pixel itself
    // (the variance split's sun region also holds sky, so its light is at their centroid).
    for n in ["16", "64"] {
        let usda = dir.path().join(format!("sun{n}.usda"));
        ok(&probecut(&[
            "extract",
            probe.to_str().unwrap(),
            "-n",
            n,
            "--split",
            "median",
            "-q",
            "-o",
            usda.to_str().unwrap(),
        ]));
        python("usd_sun_check.py", &[&probe, &usda]);
    }
}

/// `--residual dome` to USD: the key lights as DistantLights and a DomeLight whose texture,
/// at every frame, resolves through USD's own resolver to that frame's residual image.
#[test]
fn usd_residual_dome_resolves_frame_by_frame() {
    if !have_usd() {
        return;
    }
    let dir = common::tempdir::TempDir::new();
    let s = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    for (out, json, extra) in [
        (
            "keys.usda",
            "keys.json",
            &["--frames", "1001-1004", "--track"][..],
        ),
        ("one.usda", "one.json", &["--frames", "1001"][..]),
    ] {
        for o in [s(out), s(json)] {
            ok(&common::extract_residual(
                "sequences/sun/sun.####.exr",
                "dome",
                &o,
                extra,
            ));
        }
        usd_check(Path::new(&s(out)), Path::new(&s(json)));
    }
}

/// `--fps` sets the layer's rates; the extension of -o picks USD.
#[test]
fn usd_fps_and_format_from_the_extension() {
    if !have_usd() {
        return;
    }
    let dir = common::tempdir::TempDir::new();
    let s = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let json = s("t.json");
    ok(&probecut(&[
        "extract",
        "sequences/sun/sun.####.exr",
        "--frames",
        "1001-1008",
        "-n",
        "16",
        "--track",
        "-q",
        "-o",
        &json,
    ]));
    ok(&probecut(&[
        "track",
        &s("t.json"),
        "--fps",
        "25",
        "-o",
        &s("t.usda"),
    ]));
    let o = Command::new("python3")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/usd_check.py"))
        .args([s("t.usda"), s("t.json"), "25".into()])
        .output()
        .expect("python3 runs");
    ok(&o);
}

#[test]
fn usd_library_reads_the_export() {
    if !have_usd() {
        return;
    }
    let dir = common::tempdir::TempDir::new();
    let s = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    // Writes `name`.json and `name`.usda with the same command, and checks one against the
    // other.
    let both = |command: &[&str], name: &str| {
        for (format, ext) in [("json", "json"), ("usda", "usda")] {
            let out = s(&format!("{name}.{ext}"));
            let mut args = command.to_vec();
            args.extend_from_slice(&["--format", format, "-o", &out]);
            ok(&probecut(&args));
        }
        usd_check(
            &dir.path().join(format!("{name}.usda")),
            &dir.path().join(format!("{name}.json")),
        );
    };
    // A tracked sequence: one DistantLight per track, time-sampled; then its smoothed
    // version; then a single untracked frame, one light per light.
    let seq = "sequences/sun/sun.####.exr";
    both(
        &[
            "extract",
            seq,
            "--frames",
            "1001-1006",
            "-n",
            "16",
            "--track",
            "-q",
        ],
        "t",
    );
    both(&["smooth", &s("t.json")], "s");
    both(
        &["extract", "sequences/probes/sunrise.exr", "-n", "32", "-q"],
        "one",
    );
}

/// Cuts `sequence` into 16 tracked lights (in `dir`/t.json), reports it against its
/// frames with the `limits` given (in `dir`/report/), and loads the page in headless
/// Chromium with the chart checks of `tests/browser_check.py`, which must pass: ten charts
/// (jitter, energy flicker, irradiance flicker, churn, light count, diffuse and glossy
/// error, and the brightest tracks' energy, azimuth and elevation). Returns the screenshot.
fn report_in_chromium(dir: &Path, sequence: &str, limits: &[&str]) -> std::path::PathBuf {
    let s = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let tracks = s("t.json");
    ok(&probecut(&[
        "extract", sequence, "-n", "16", "--track", "-q", "-o", &tracks,
    ]));
    let mut report = vec!["report", &tracks, "--frames", sequence, "-q"];
    report.extend(limits);
    let out = s("report");
    report.extend(["-o", &out]);
    ok(&probecut(&report));
    let shot = dir.join("report.png");
    let o = Command::new("python3")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/browser_check.py"))
        .arg(dir.join("report/report.html"))
        .arg(&shot)
        .args(["--expect-svg", "10", "--check-plots"])
        .output()
        .expect("python3 runs");
    eprintln!("{}", String::from_utf8_lossy(&o.stdout));
    ok(&o);
    shot
}

/// Share of a screenshot's pixels close to an sRGB colour.
fn share_near(img: &image::RgbImage, colour: [u8; 3]) -> f64 {
    let near = img
        .pixels()
        .filter(|p| (0..3).all(|c| (p.0[c] as i32 - colour[c] as i32).abs() <= 40))
        .count();
    near as f64 / (img.width() as f64 * img.height() as f64)
}

#[test]
fn report_html_loads_in_headless_chromium() {
    let have_browser = have(
        "Chromium (apt-get install chromium)",
        "chromium",
        &["--version"],
    );
    if !have_browser {
        return;
    }
    let dir = common::tempdir::TempDir::new();
    let shot = report_in_chromium(dir.path(), "sequences/sun/sun.####.exr", &[]);
    // The screenshot shows the plots: the series colours are on it.
    let img = image::open(&shot)
        .expect("the screenshot is a PNG")
        .to_rgb8();
    assert!(
        img.height() > 1500,
        "the whole page: {}×{}",
        img.width(),
        img.height()
    );
    for (name, colour) in [
        ("blue", [0x1f, 0x77, 0xb4]),
        ("orange", [0xff, 0x7f, 0x0e]),
        ("red", [0xd6, 0x27, 0x28]),
    ] {
        let share = share_near(&img, colour);
        assert!(share > 1e-4, "{name} plot lines: {share}");
    }
    // Most of the page is the white background, not an error page or a blank one.
    assert!(share_near(&img, [255, 255, 255]) > 0.5);
}

/// A report of a turning shot whose brightest light crosses longitude ±180° (−170° to
/// −214°, unwrapped) and whose lights lie at negative longitudes and latitudes: laid out by
/// Chromium, every plotted point is inside its plot area and no chart's texts overlap; the
/// verdict box at the top names each limit given, passed or failed.
#[test]
fn report_charts_fit_a_shot_crossing_the_seam() {
    if !have(
        "Chromium (apt-get install chromium)",
        "chromium",
        &["--version"],
    ) {
        return;
    }
    use probecut::io::frame::{read_frame, ReadOptions};
    let dir = common::tempdir::TempDir::new();
    let s = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("sequences/probes/more/sunrise.exr");
    let base = read_frame(&base, &ReadOptions::default()).expect("the probe reads");
    // The brightest pixel's longitude, then turns that bring it to −170° − 4° a frame.
    let (w, h) = (base.width(), base.height());
    let brightest = (0..w * h)
        .max_by(|&a, &b| {
            let y = |i: usize| base.rgb()[i].iter().sum::<f32>();
            y(a).total_cmp(&y(b))
        })
        .unwrap();
    let d = probecut::sphere::pixel_direction(brightest % w, brightest / w, w, h);
    let lon = d.x.atan2(d.z).to_degrees();
    std::fs::create_dir(dir.path().join("shot")).unwrap();
    for f in 0..12 {
        let frame = base.turned(-170.0 - lon - 4.0 * f as f64);
        let path = dir.path().join(format!("shot/turn.{:04}.exr", 1001 + f));
        probecut::io::exr_out::write_exr(&path, &frame).expect("the frame writes");
    }
    let seq = s("shot/turn.####.exr");
    report_in_chromium(
        dir.path(),
        &seq,
        &["--max-handovers", "0", "--max-jitter", "0.001"],
    );
    // The shot is what the test says: the brightest track crosses ±180°.
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("report/report.json")).unwrap(),
    )
    .unwrap();
    let lons: Vec<f64> = json["tracks"][0]["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["longitude_deg"].as_f64().unwrap())
        .collect();
    assert!(
        lons.iter().any(|&l| l > 170.0) && lons.iter().any(|&l| l < -170.0),
        "{lons:?}"
    );
    let page = std::fs::read_to_string(dir.path().join("report/report.html")).unwrap();
    // The verdict: the hand-overs pass, a jitter of at most 0.001° does not.
    assert!(page.contains("FAIL: 1 of 2 comparisons"), "{page}");
    assert!(page.contains("<td>handovers</td>") && page.contains("FAILED"));
}

/// The Python with Blender's `bpy` module: `PROBECUT_BLENDER_PYTHON` (what `.ci/run` sets,
/// a venv with `pip install bpy`), else `python3`. None (or a panic when tools are
/// required) when it cannot import bpy.
fn blender_python() -> Option<String> {
    let python = std::env::var("PROBECUT_BLENDER_PYTHON").unwrap_or_else(|_| "python3".into());
    have(
        "Blender as a Python module (pip install bpy, for Python 3.11)",
        &python,
        &["-c", "import bpy"],
    )
    .then_some(python)
}

/// blender/probecut_lights.py in real Blender (Cycles on the CPU): the sunrise probe's 64
/// lights render a diffuse sphere within 3% of the probe as the (aligned) world, the
/// brightest sun within 0.5° of the probe's brightest pixel; a shot with lights born and
/// dying (per-frame cuts at a 1% error bound, tracked) keys every lamp's strength, colour,
/// angle and orientation to the file's on every frame, and 0 where its track is absent
/// (tests/blender_check.py). With `--residual dome`, the residual as the world plus the
/// key lights render as the probe does, within the reference's own noise plus 1%, and a
/// residual sequence plays frame by frame.
#[test]
fn blender_lights_match_the_probe_as_the_world_and_follow_the_file() {
    let Some(python) = blender_python() else {
        return;
    };
    let dir = common::tempdir::TempDir::new();
    let s = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let (still, shot) = (s("still.json"), s("shot.json"));
    let (keys, keys_shot) = (s("keys.json"), s("keys_shot.json"));
    let probe = "sequences/probes/sunrise.exr";
    ok(&probecut(&[
        "extract", probe, "-n", "64", "-q", "-o", &still,
    ]));
    ok(&common::extract_residual(probe, "dome", &keys, &[]));
    ok(&common::extract_residual(
        "sequences/sun/sun.####.exr",
        "dome",
        &keys_shot,
        &["--frames", "1001-1003", "--track"],
    ));
    ok(&probecut(&[
        "extract",
        "sequences/sun/sun.####.exr",
        "--max-error",
        "1%",
        "--independent",
        "--track",
        "-q",
        "-o",
        &shot,
    ]));
    let o = Command::new(&python)
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/blender_check.py"))
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join(probe))
        .args([&still, &shot, &keys, &keys_shot])
        .output()
        .expect("the Blender Python runs");
    ok(&o);
    eprintln!("{}", String::from_utf8_lossy(&o.stdout));
}
