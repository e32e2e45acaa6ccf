//! `extract --residual dome|sh9`: key lights plus what they leave of the frame.
mod common;

use common::tempdir::TempDir;
use common::{load, probecut};
use probecut::cut::keys::{irradiance_sh9, sh9_irradiance_at};
use probecut::io::frame::{read_frame, ReadOptions};
use probecut::io::lights_file::LightsFile;
use probecut::measure::irradiance::{exact_irradiance, relative_errors};
use probecut::sphere::fibonacci_sphere;

fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// On every probe of sequences/probes and more/, the residual dome read back (by probecut's
/// reader) plus the key lights is the frame: ∫ L dΩ to 1e-6 per channel, and pixel by
/// pixel the residual never exceeds the frame and equals it away from the keys. The
/// lights file's totals say the same.
#[test]
fn keys_plus_the_residual_dome_are_the_frame_on_every_probe() {
    let dir = TempDir::new();
    let mut probes: Vec<String> = vec!["probes/courtyard.exr".into(), "probes/sunrise.exr".into()];
    let more = common::fixture("probes/more");
    let mut names: Vec<String> = std::fs::read_dir(&more)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".exr"))
        .collect();
    names.sort();
    assert_eq!(names.len(), 8);
    probes.extend(names.iter().map(|n| format!("probes/more/{n}")));
    for probe in &probes {
        let frame = load(probe);
        let json = dir.path().join("keys.json");
        ok(&common::extract_residual(
            common::fixture(probe).to_str().unwrap(),
            "dome",
            json.to_str().unwrap(),
            &[],
        ));
        let file = LightsFile::load(&json).unwrap();
        assert_eq!(file.settings.residual.as_deref(), Some("dome"));
        let f = &file.frames[0];
        let record = f.residual.as_ref().expect("a residual record");
        let mut residual = read_frame(
            &dir.path().join(record.dome.as_ref().expect("a dome")),
            &ReadOptions::default(),
        )
        .unwrap();
        residual.sanitize(probecut::NonFinite::Error).unwrap();
        assert_eq!(
            (residual.width(), residual.height()),
            (frame.width(), frame.height())
        );
        let keys: [f64; 3] = f.lights.iter().fold([0.0; 3], |mut t, l| {
            (0..3).for_each(|c| t[c] += l.rgb[c]);
            t
        });
        let (total, rest) = (frame.total_rgb(), residual.total_rgb());
        for c in 0..3 {
            let sum = keys[c] + rest[c];
            assert!(
                (sum / total[c] - 1.0).abs() < 1e-6,
                "{probe} channel {c}: keys {} + residual {} against {}",
                keys[c],
                rest[c],
                total[c]
            );
            assert!((f.total_rgb[c] / total[c] - 1.0).abs() < 1e-6, "{probe}");
            assert!(
                (record.total_rgb[c] / rest[c] - 1.0).abs() < 1e-6,
                "{probe}"
            );
        }
        let mut untouched = 0usize;
        for (r, p) in residual.rgb().iter().zip(frame.rgb()) {
            for c in 0..3 {
                assert!(r[c] <= p[c], "{probe}: a residual pixel above the frame's");
            }
            untouched += usize::from(r == p);
        }
        // Keys take small sources: nearly every pixel is the frame's own.
        assert!(
            untouched as f64 > 0.99 * frame.rgb().len() as f64,
            "{probe}: {untouched} of {} pixels untouched",
            frame.rgb().len()
        );
        eprintln!(
            "{probe}: {} keys, {:.1}% of the energy",
            f.lights.len(),
            100.0 * (1.0 - rest[1] / total[1])
        );
    }
}

/// `--residual sh9`: the recorded diffuse error of keys + SH9 is what an independent
/// evaluation of the recorded coefficients gives, and on the probe with a sun it is below
/// SH9 of the whole frame (which cannot hold a sun), as `eval` measures it.
#[test]
fn keys_plus_sh9_beat_sh9_alone_where_there_is_a_sun() {
    let dir = TempDir::new();
    let json = dir.path().join("sh.json");
    ok(&common::extract_residual(
        common::fixture("probes/sunrise.exr").to_str().unwrap(),
        "sh9",
        json.to_str().unwrap(),
        &[],
    ));
    let file = LightsFile::load(&json).unwrap();
    let f = &file.frames[0];
    let record = f.residual.as_ref().unwrap();
    let sh = record.sh9.expect("nine coefficients");
    assert!(record.dome.is_none());
    let frame = load("probes/sunrise.exr");
    let normals = fibonacci_sphere(256);
    let exact = exact_irradiance(&frame, &normals);
    let approx: Vec<[f64; 3]> = normals
        .iter()
        .map(|&n| {
            let mut e = sh9_irradiance_at(&sh, n);
            for l in &f.lights {
                let d = glam::DVec3::from_array(l.direction);
                (0..3).for_each(|c| e[c] += l.rgb[c] * n.dot(d).max(0.0));
            }
            e
        })
        .collect();
    let error = relative_errors(&approx, &exact).0;
    let recorded = record.diffuse_error.unwrap();
    assert!(
        (error - recorded).abs() < 1e-9,
        "{error} against {recorded}"
    );
    let whole = irradiance_sh9(&frame);
    let alone: Vec<[f64; 3]> = normals
        .iter()
        .map(|&n| sh9_irradiance_at(&whole, n))
        .collect();
    let sh9_alone = relative_errors(&alone, &exact).0;
    eprintln!(
        "sunrise: {} keys + SH9 {:.3}%, SH9 alone {:.3}%",
        f.lights.len(),
        100.0 * error,
        100.0 * sh9_alone
    );
    assert!(error < sh9_alone, "{error} against SH9 alone {sh9_alone}");
}

/// What --residual refuses, with the reason: a dome without -o (nowhere to put the
/// images), and the modes it does not go with.
#[test]
fn residual_refusals_say_why() {
    let probe = common::fixture("probes/sunrise.exr");
    let p = probe.to_str().unwrap();
    let o = probecut(&["extract", p, "--residual", "dome"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("needs -o FILE"));
    let dir = TempDir::new();
    let out = dir.path().join("x.json");
    for extra in [
        &["--coherent"][..],
        &["--refine", "3"],
        &["--max-error", "1%"],
        &["--min-share", "1%"],
    ] {
        let mut args = vec![
            "extract",
            p,
            "--residual",
            "sh9",
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = probecut(&args);
        assert_eq!(o.status.code(), Some(2), "{extra:?}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("--residual takes"),
            "{extra:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(!out.exists());
    }
}

/// Farm chunks cut into `parts/` with `--residual dome`, merged into the directory above,
/// then tracked into another directory: every frame's dome still names its image, from
/// where each file is written (the names are rebased, not copied).
#[test]
fn merged_and_tracked_files_still_find_their_domes() {
    let dir = TempDir::new();
    let d = dir.path();
    std::fs::create_dir_all(d.join("parts")).unwrap();
    std::fs::create_dir_all(d.join("out")).unwrap();
    let pattern = common::fixture("sun/sun.####.exr");
    let pattern = pattern.to_str().unwrap();
    for (frames, out) in [("1001-1002", "parts/a.json"), ("1003-1004", "parts/b.json")] {
        let out = d.join(out);
        ok(&common::extract_residual(
            pattern,
            "dome",
            out.to_str().unwrap(),
            &["--frames", frames],
        ));
    }
    let s = |p: &str| d.join(p).to_str().unwrap().to_string();
    ok(&probecut(&[
        "merge",
        &s("parts/a.json"),
        &s("parts/b.json"),
        "-o",
        &s("shot.json"),
    ]));
    ok(&probecut(&[
        "track",
        &s("shot.json"),
        "-o",
        &s("out/tracks.json"),
    ]));
    for (file, base) in [
        ("shot.json", d.to_path_buf()),
        ("out/tracks.json", d.join("out")),
    ] {
        let f = LightsFile::load(&d.join(file)).unwrap();
        assert_eq!(f.frames.len(), 4);
        for fr in &f.frames {
            let dome = fr.residual.as_ref().and_then(|r| r.dome.as_ref()).unwrap();
            assert!(
                base.join(dome).is_file(),
                "{file}: frame {}: {dome}",
                fr.frame
            );
        }
    }
}
