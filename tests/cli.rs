//! The `probecut` binary end to end: exit codes, failed frames, atomic output, determinism.

mod common;

use common::{fixture, probecut_in as probecut, repo};
use probecut::io::lights_file::LightsFile;
use std::process::Output;

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn sequence_to_json_with_every_frame() {
    let dir = common::tempdir::TempDir::new();
    let out = dir.path().join("lights.json");
    let o = probecut(
        &[
            "extract",
            "sequences/sun/sun.####.exr",
            "--lights",
            "64",
            "-o",
            out.to_str().unwrap(),
        ],
        repo(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let file = LightsFile::load(&out).unwrap();
    assert_eq!(file.frames.len(), 24);
    assert_eq!(file.frames[0].frame, 1001);
    assert_eq!(file.frames[23].frame, 1024);
    assert!(file
        .frames
        .iter()
        .all(|f| f.lights.len() == 64 && f.width == 256));
    assert!(file.failed.is_empty());
}

#[test]
fn thread_count_does_not_change_a_byte() {
    let dir = common::tempdir::TempDir::new();
    let run = |threads: &str, name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec![
            "extract",
            "sequences/sun/sun.%04d.exr",
            "--lights",
            "100",
            "--threads",
            threads,
            "-q",
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = probecut(&args, repo());
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::read(out).unwrap()
    };
    // Per-frame cuts (in parallel), then the same with the variance split, the adaptive
    // count and merging.
    let one = run("1", "t1.json", &["--independent"]);
    assert_eq!(one, run("2", "t2.json", &["--independent"]));
    assert_eq!(one, run("7", "t7.json", &["--independent"]));
    let extra = [
        "--independent",
        "--split",
        "variance",
        "--max-error",
        "1%",
        "--min-share",
        "0.1%",
    ];
    let one = run("1", "v1.json", &extra);
    assert_eq!(one, run("2", "v2.json", &extra));
    assert_eq!(one, run("7", "v7.json", &extra));
    // The coherent cut (frames decoded in parallel, cut in order): the median rule with its
    // sources, the default variance rule, and it under an error bound and a share.
    for (k, extra) in [
        &["--coherent", "--split", "median"][..],
        &["--coherent", "--split", "variance", "--track"][..],
        &["--max-error", "1%", "--min-share", "0.1%"][..],
    ]
    .into_iter()
    .enumerate()
    {
        let one = run("1", &format!("c{k}_1.json"), extra);
        assert_eq!(one, run("2", &format!("c{k}_2.json"), extra));
        assert_eq!(one, run("7", &format!("c{k}_7.json"), extra));
    }
    // Frames wider than 256 rank a first frame's seams in parallel, each on its own copy
    // of a coarse frame's tables: the shipped 1024×512 probes as a sequence of three.
    for split in ["median", "variance"] {
        let wide = |threads: &str| {
            let out = dir.path().join(format!("wide_{split}_{threads}.json"));
            let o = probecut(
                &[
                    "extract",
                    "sequences/probes/courtyard.exr",
                    "sequences/probes/sunrise.exr",
                    "sequences/probes/courtyard.exr",
                    "--coherent",
                    "--split",
                    split,
                    "--threads",
                    threads,
                    "-q",
                    "-o",
                    out.to_str().unwrap(),
                ],
                repo(),
            );
            assert!(o.status.success(), "{}", stderr(&o));
            std::fs::read(out).unwrap()
        };
        let one = wide("1");
        assert_eq!(one, wide("2"), "{split}");
        assert_eq!(one, wide("5"), "{split}");
    }
}

#[test]
fn adaptive_count_is_recorded_per_frame() {
    let dir = common::tempdir::TempDir::new();
    let out = dir.path().join("a.json");
    let o = probecut(
        &[
            "extract",
            "sequences/sun/sun.####.exr",
            "--frames",
            "1001-1004",
            "--max-error",
            "2%",
            "--max-lights",
            "512",
            "--split",
            "variance",
            "-q",
            "-o",
            out.to_str().unwrap(),
        ],
        repo(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let file = LightsFile::load(&out).unwrap();
    assert_eq!(file.settings.max_error, Some(0.02));
    assert_eq!(file.settings.max_lights, Some(512));
    assert_eq!(file.settings.split, probecut::cut::Split::Variance);
    for f in &file.frames {
        let e = f.error_estimate.unwrap();
        assert!(
            e <= 0.02 && !f.lights.is_empty() && f.lights.len() < 64,
            "{e} {}",
            f.lights.len()
        );
    }
}

/// The lights file of `extract sequences/sun/sun.####.exr --coherent` with `args`.
fn coherent_sun(args: &[&str]) -> probecut::io::lights_file::LightsFile {
    let dir = common::tempdir::TempDir::new();
    let out = dir.path().join("l.json");
    let out_arg = out.display().to_string();
    let mut all = vec!["extract", "sequences/sun/sun.####.exr", "--coherent", "-q"];
    all.extend_from_slice(args);
    all.extend(["-o", out_arg.as_str()]);
    let o = probecut(&all, repo());
    assert!(o.status.success(), "{}", stderr(&o));
    probecut::io::lights_file::LightsFile::load(&out).unwrap()
}

/// A sequence is cut coherently by default; a single frame, `--independent` and `--refine`
/// cut per frame; every mode takes the variance split unless `--split` says otherwise;
/// `--coherent` overrides.
#[test]
fn a_sequence_is_cut_coherently_by_default() {
    let dir = common::tempdir::TempDir::new();
    let cases: [(&[&str], bool, &str); 8] = [
        (&["sequences/sun/sun.####.exr"], true, "variance"),
        (
            &["sequences/sun/sun.####.exr", "--frames", "1001"],
            true,
            "variance",
        ),
        // One split default: a frame alone is cut as in its shot.
        (&["sequences/sun/sun.1001.exr"], false, "variance"),
        (
            &["sequences/sun/sun.####.exr", "--independent"],
            false,
            "variance",
        ),
        (
            &["sequences/sun/sun.####.exr", "--refine", "2"],
            false,
            "variance",
        ),
        (
            &["sequences/sun/sun.1001.exr", "--split", "median"],
            false,
            "median",
        ),
        (
            &["sequences/sun/sun.####.exr", "--split", "median"],
            true,
            "median",
        ),
        (
            &["sequences/sun/sun.1001.exr", "--coherent"],
            true,
            "variance",
        ),
    ];
    for (k, (input, coherent, split)) in cases.iter().enumerate() {
        let out = dir.path().join(format!("{k}.json"));
        let out_arg = out.display().to_string();
        let mut args = vec!["extract", "-q", "-n", "16", "-o", out_arg.as_str()];
        args.extend_from_slice(input);
        let o = probecut(&args, repo());
        assert!(o.status.success(), "{input:?}: {}", stderr(&o));
        let file = probecut::io::lights_file::LightsFile::load(&out).unwrap();
        assert_eq!(file.settings.coherent, *coherent, "{input:?}");
        let recorded = serde_json::to_value(file.settings.split).unwrap();
        assert_eq!(recorded, *split, "{input:?}");
    }
}

/// `--coherent --split variance --max-error` cuts a sequence with the count the bound
/// needs, and records each frame's measured error.
#[test]
fn coherent_max_error_cuts_a_sequence() {
    let file = coherent_sun(&["--split", "variance", "--max-error", "2%"]);
    assert!(file.settings.coherent && file.settings.max_error == Some(0.02));
    for f in &file.frames {
        let e = f.error_estimate.unwrap();
        assert!(
            e <= 0.02 && f.lights.len() < 64,
            "frame {}: {e}, {}",
            f.frame,
            f.lights.len()
        );
    }
}

/// `--coherent --min-share` cuts a sequence with no light under the share, and records it.
#[test]
fn coherent_min_share_cuts_a_sequence() {
    let file = coherent_sun(&["--min-share", "2%"]);
    assert!(file.settings.coherent && file.settings.min_share == Some(0.02));
    let y = |rgb: [f64; 3]| 0.2125 * rgb[0] + 0.7154 * rgb[1] + 0.0721 * rgb[2];
    for f in &file.frames {
        let total: f64 = f.lights.iter().map(|l| y(l.rgb)).sum();
        assert!(f.lights.len() < 64, "frame {}: nothing merged", f.frame);
        for l in &f.lights {
            assert!(y(l.rgb) >= 0.02 * total * (1.0 - 1e-9), "frame {}", f.frame);
        }
    }
}

#[test]
fn budget_arguments_are_checked() {
    for bad in [
        &["--max-error", "0%"][..],
        &["--max-error", "lots"],
        &["--min-share", "-1"],
        // An error bound on the coherent cut needs the variance split; --coherent and
        // --independent exclude each other.
        &["--coherent", "--split", "median", "--max-error", "1%"],
        &["--coherent", "--independent"],
        // Counts that could only exhaust memory are refused before any work.
        &["--lights", "0"],
        &["--lights", "100000000000"],
        &["--max-error", "1%", "--max-lights", "100000000000"],
    ] {
        let mut args = vec!["extract", "sequences/sun/sun.1001.exr", "-q"];
        args.extend_from_slice(bad);
        let o = probecut(&args, repo());
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("error"), "{bad:?}: {}", stderr(&o));
    }
}

#[test]
fn picture_and_eval_sizes_are_checked() {
    for args in [
        &[
            "preview",
            "sequences/sun/sun.1001.exr",
            "--width",
            "4000000",
        ][..],
        &[
            "preview",
            "sequences/sun/sun.1001.exr",
            "--lights",
            "100000000000",
        ],
        &[
            "render",
            "sequences/sun/sun.1001.exr",
            "--lights",
            "16,100000000000",
        ],
        &["render", "sequences/sun/sun.1001.exr", "--size", "100000"],
        &[
            "eval",
            "sequences/sun/sun.1001.exr",
            "--lights",
            "100000000000",
        ],
    ] {
        let o = probecut(args, repo());
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(
            err.contains("error: --") || err.contains("invalid value") && err.contains("from 1 to"),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn eval_writes_table_csv_and_plot() {
    let dir = common::tempdir::TempDir::new();
    let out = dir.path().join("eval");
    let o = probecut(
        &[
            "eval",
            "sequences/sun/sun.1001.exr",
            "sequences/scenes/interior.exr",
            "--lights",
            "4,16",
            "--repeats",
            "3",
            "--seeds",
            "4",
            "-o",
            out.to_str().unwrap(),
        ],
        repo(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::read_to_string(out.join("eval.md")).unwrap();
    assert!(md.contains("## sun.1001.exr") && md.contains("## interior.exr"));
    for m in [
        "median-centroid",
        "median-center",
        "variance",
        "sh9",
        "sampled",
    ] {
        assert!(md.contains(&format!("| {m} |")), "{m}");
    }
    let csv = std::fs::read_to_string(out.join("eval.csv")).unwrap();
    // Header + 2 probes × (4 methods × 2 counts + SH9).
    assert_eq!(csv.lines().count(), 1 + 2 * 9);
    for line in csv.lines().skip(1) {
        let cols: Vec<&str> = line.split(',').collect();
        assert_eq!(cols.len(), 13, "{line}");
        for v in &cols[6..] {
            let v: f64 = v.parse().unwrap();
            assert!(v.is_finite() && v >= 0.0, "{line}");
        }
    }
    let svg = std::fs::read_to_string(out.join("eval.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert_eq!(svg.matches("<circle").count(), 18);
    // Unknown methods and bad inputs: exit 2, nothing written.
    let bad = dir.path().join("bad");
    let o = probecut(
        &[
            "eval",
            "sequences/sun/sun.1001.exr",
            "--methods",
            "magic",
            "-o",
            bad.to_str().unwrap(),
        ],
        repo(),
    );
    assert_eq!(o.status.code(), Some(2));
    let o = probecut(
        &[
            "eval",
            "sequences/hard/corrupt.exr",
            "-o",
            bad.to_str().unwrap(),
        ],
        repo(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!bad.exists());
}

#[test]
fn missing_and_broken_frames_are_listed_and_the_rest_written() {
    let dir = common::tempdir::TempDir::new();
    for f in [1001, 1002, 1004] {
        std::fs::copy(
            fixture(&format!("sun/sun.{f}.exr")),
            dir.path().join(format!("p.{f}.exr")),
        )
        .unwrap();
    }
    std::fs::copy(fixture("hard/corrupt.exr"), dir.path().join("p.1005.exr")).unwrap();
    let o = probecut(
        &[
            "extract",
            "p.####.exr",
            "--frames",
            "1001-1006",
            "-n",
            "8",
            "-o",
            "out.json",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    // Frames without a file are counted, not read; a file that cannot be read fails.
    assert!(
        err.contains("2 frames (1003, 1006) of the 6 named have no file"),
        "{err}"
    );
    assert!(
        err.contains("frame 1005 failed") && err.contains("cannot decode"),
        "{err}"
    );
    assert!(err.contains("1 of 6 frames failed: 1005"), "{err}");
    // The last line says what the run did.
    let last = err.lines().last().unwrap_or_default();
    assert!(
        last.starts_with("probecut: cut 3 frames (1 failed, 2 missing) into 8 lights each, coherent cut, variance split, in "),
        "{err}"
    );
    let file = LightsFile::load(&dir.path().join("out.json")).unwrap();
    assert_eq!(
        file.frames.iter().map(|f| f.frame).collect::<Vec<_>>(),
        vec![1001, 1002, 1004]
    );
    assert_eq!(file.missing.count, 2);
    assert_eq!(file.missing.first, vec![1003, 1006]);
    assert_eq!(
        file.failed.iter().map(|f| f.frame).collect::<Vec<_>>(),
        vec![1005]
    );
}

/// A frame that fails while it is decoded (its header is sound), in the middle of a
/// coherent sequence cut on 1, 2 or 3 threads (so by the cutting thread or one ahead of
/// it), is passed over: every other frame's lights are those of the same sequence without
/// that frame's file.
#[test]
fn a_frame_failing_mid_decode_is_passed_over_by_the_coherent_cut() {
    let dir = common::tempdir::TempDir::new();
    let (with, without) = (dir.path().join("with"), dir.path().join("without"));
    std::fs::create_dir_all(&with).unwrap();
    std::fs::create_dir_all(&without).unwrap();
    for f in 1001..=1008 {
        let bytes = std::fs::read(fixture(&format!("sun/sun.{f}.exr"))).unwrap();
        if f == 1004 {
            // Flip bytes inside the compressed pixel data, past the header and offsets.
            let mut broken = bytes.clone();
            let at = broken.len() * 3 / 5;
            for b in &mut broken[at..at + 64] {
                *b ^= 0x5a;
            }
            std::fs::write(with.join(format!("p.{f}.exr")), broken).unwrap();
        } else {
            std::fs::write(with.join(format!("p.{f}.exr")), &bytes).unwrap();
            std::fs::write(without.join(format!("p.{f}.exr")), &bytes).unwrap();
        }
    }
    let lights = |d: &std::path::Path, threads: &str| {
        let o = probecut(
            &[
                "extract",
                "p.####.exr",
                "--frames",
                "1001-1008",
                "-n",
                "16",
                "--threads",
                threads,
                "-o",
                "out.json",
            ],
            d,
        );
        let file = LightsFile::load(&d.join("out.json")).unwrap();
        let frames: Vec<_> = file
            .frames
            .iter()
            .map(|f| (f.frame, f.lights.clone()))
            .collect();
        (o, file.failed, frames)
    };
    let (_, _, expected) = lights(&without, "1");
    assert_eq!(expected.len(), 7);
    for threads in ["1", "2", "3"] {
        let (o, failed, frames) = lights(&with, threads);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert!(stderr(&o).contains("frame 1004 failed"), "{}", stderr(&o));
        assert!(stderr(&o).contains("cannot decode"), "{}", stderr(&o));
        assert_eq!(failed.iter().map(|f| f.frame).collect::<Vec<_>>(), [1004]);
        assert!(frames == expected, "{threads} threads");
    }
}

#[test]
fn unusable_input_exits_2_and_writes_nothing() {
    let dir = common::tempdir::TempDir::new();
    std::fs::write(dir.path().join("out.json"), b"previous").unwrap();
    for args in [
        vec!["extract", "nothing.####.exr", "-o", "out.json"],
        vec!["extract", "x.exr", "--frames", "9-1", "-o", "out.json"],
        vec!["extract", "a.##.#.exr", "-o", "out.json"],
    ] {
        let o = probecut(&args, dir.path());
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).starts_with("probecut: error:"), "{}", stderr(&o));
    }
    assert_eq!(
        std::fs::read(dir.path().join("out.json")).unwrap(),
        b"previous"
    );
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .filter(|e| e.file_name() != "out.json")
        .collect();
    assert!(
        leftovers.is_empty(),
        "no temporary files left behind: {leftovers:?}"
    );
}

#[test]
fn output_into_a_missing_directory_fails_cleanly() {
    let o = probecut(
        &[
            "extract",
            "sequences/hard/constant.exr",
            "-o",
            "/nonexistent/dir/out.json",
        ],
        repo(),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("cannot write /nonexistent/dir/out.json"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn csv_has_a_row_per_light() {
    let dir = common::tempdir::TempDir::new();
    let o = probecut(
        &[
            "extract",
            &fixture("sun").display().to_string(),
            "--frames",
            "1001-1010:3",
            "-n",
            "5",
            "--format",
            "csv",
            "-o",
            "l.csv",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(dir.path().join("l.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].starts_with("frame,light,track,dir_x"));
    assert_eq!(
        lines.len(),
        1 + 4 * 5,
        "frames 1001, 1004, 1007, 1010 × 5 lights"
    );
    assert!(lines[1].starts_with("1001,0,,"));
    assert!(lines.last().unwrap().starts_with("1010,4,,"));
}

#[test]
fn explicit_files_of_different_sizes_and_special_frames() {
    let o = probecut(
        &[
            "extract",
            "sequences/hard/black.exr",
            "sequences/codecs/half_zip.exr",
            "sequences/hard/tiny_2x1.exr",
            "sequences/hard/nan.exr",
            "-n",
            "4",
        ],
        repo(),
    );
    assert_eq!(
        o.status.code(),
        Some(1),
        "the NaN frame fails: {}",
        stderr(&o)
    );
    let file: LightsFile = serde_json::from_slice(&o.stdout).unwrap();
    let by_size: Vec<(usize, usize, usize, bool)> = file
        .frames
        .iter()
        .map(|f| (f.width, f.height, f.lights.len(), f.zero_energy))
        .collect();
    assert_eq!(
        by_size,
        vec![(64, 32, 0, true), (128, 64, 4, false), (2, 1, 2, false)]
    );
    assert_eq!(file.failed.len(), 1);
    assert!(
        file.failed[0].error.contains("NaN or infinite"),
        "{}",
        file.failed[0].error
    );
    let zero = probecut(
        &[
            "extract",
            "sequences/hard/nan.exr",
            "--nonfinite",
            "zero",
            "-n",
            "4",
        ],
        repo(),
    );
    assert!(zero.status.success());
    let file: LightsFile = serde_json::from_slice(&zero.stdout).unwrap();
    assert_eq!(file.frames[0].nonfinite_pixels, 2);
}

#[test]
fn negative_pixels_are_counted() {
    let o = probecut(
        &["extract", "sequences/hard/negative.exr", "-n", "4"],
        repo(),
    );
    assert!(o.status.success());
    let file: LightsFile = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(file.frames[0].negative_pixels, 3);
}

#[test]
fn help_teaches_by_example() {
    let o = probecut(&["extract", "--help"], repo());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("probecut extract 'shot/probe.####.exr' --lights 64 -o lights.json"),
        "{text}"
    );
}

#[test]
fn track_report_check_chain() {
    let dir = common::tempdir::TempDir::new();
    let d = dir.path();
    let seq = fixture("sun/sun.####.exr").display().to_string();
    let o = probecut(
        &[
            "extract",
            &seq,
            "--frames",
            "1001-1008",
            "-n",
            "16",
            "--track",
            "-q",
            "-o",
            "t.json",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let t = LightsFile::load(&d.join("t.json")).unwrap();
    assert!(
        t.is_tracked(),
        "extract --track gives every light a track id"
    );
    let o = probecut(
        &["report", "t.json", "--frames", &seq, "-q", "-o", "rep"],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let html = std::fs::read_to_string(d.join("rep/report.html")).unwrap();
    assert!(
        html.contains("<svg") && !html.contains("<script") && !html.contains("http://")
            || html.contains("xmlns=\"http://www.w3.org/2000/svg\"")
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("rep/report.json")).unwrap()).unwrap();
    assert!(json["summary"]["diffuse_excess_flicker"].is_number());
    assert!(json["definitions"]["jitter_deg"].is_string());
    // The same report against itself passes; a tight absolute limit fails; bad input is 2.
    let ok = probecut(
        &["check", "rep/report.json", "--baseline", "rep/report.json"],
        d,
    );
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stdout)
    );
    let worse = probecut(&["check", "rep/report.json", "--max-jitter", "0.0001"], d);
    assert_eq!(worse.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&worse.stdout).contains("regressed: jitter_deg"));
    for args in [
        vec!["check", "rep/report.json"],
        vec!["check", "missing.json", "--max-jitter", "1"],
        vec!["check", "t.json", "--max-jitter", "1"],
        vec![
            "check",
            "rep/report.json",
            "--baseline",
            "rep/report.json",
            "--tolerance",
            "lots",
        ],
    ] {
        assert_eq!(probecut(&args, d).status.code(), Some(2), "{args:?}");
    }
    // A report without source frames cannot be checked against exact-only limits.
    assert!(probecut(&["report", "t.json", "-q", "-o", "rep2"], d)
        .status
        .success());
    assert_eq!(
        probecut(&["check", "rep2/report.json", "--max-glossy-tv", "1.5"], d)
            .status
            .code(),
        Some(2)
    );
    // A worse report fails against the better one as baseline.
    let o = probecut(
        &[
            "extract",
            &seq,
            "--frames",
            "1001-1008",
            "-n",
            "16",
            "--track",
            "--gate",
            "0.5",
            "-q",
            "-o",
            "t2.json",
        ],
        d,
    );
    assert!(o.status.success());
    assert!(probecut(&["report", "t2.json", "-q", "-o", "rep3"], d)
        .status
        .success());
    assert_eq!(
        probecut(
            &[
                "check",
                "rep3/report.json",
                "--baseline",
                "rep2/report.json"
            ],
            d
        )
        .status
        .code(),
        Some(1)
    );
}

#[test]
fn merge_joins_disjoint_ranges_and_refuses_overlaps() {
    let dir = common::tempdir::TempDir::new();
    let d = dir.path();
    let seq = fixture("sun/sun.####.exr").display().to_string();
    for (range, n, out) in [
        ("1001-1004", "8", "a.json"),
        ("1005-1008", "8", "b.json"),
        ("1004-1006", "8", "c.json"),
        ("1009-1010", "9", "d.json"),
    ] {
        assert!(probecut(
            &[
                "extract",
                &seq,
                "--frames",
                range,
                "--independent",
                "-n",
                n,
                "-q",
                "-o",
                out,
            ],
            d
        )
        .status
        .success());
    }
    let whole = probecut(
        &[
            "extract",
            &seq,
            "--frames",
            "1001-1008",
            "--independent",
            "-n",
            "8",
            "-q",
            "-o",
            "whole.json",
        ],
        d,
    );
    assert!(whole.status.success());
    let o = probecut(&["merge", "b.json", "a.json", "-o", "ab.json"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    // Byte for byte: floats survive load and save exactly (serde_json's float_roundtrip).
    let (ab, whole) = (
        std::fs::read(d.join("ab.json")).unwrap(),
        std::fs::read(d.join("whole.json")).unwrap(),
    );
    assert!(
        ab == whole,
        "merging the parts gives the whole, to the byte"
    );
    let overlap = probecut(&["merge", "a.json", "c.json", "-o", "x.json"], d);
    assert_eq!(overlap.status.code(), Some(2));
    assert!(
        stderr(&overlap).contains("frame 1004 is also in"),
        "{}",
        stderr(&overlap)
    );
    let settings = probecut(&["merge", "a.json", "d.json", "-o", "x.json"], d);
    assert_eq!(settings.status.code(), Some(2));
    // The message names the setting that differs and both values, not two JSON blobs.
    assert!(
        stderr(&settings).contains("was cut with other settings than a.json: lights"),
        "{}",
        stderr(&settings)
    );
    assert!(!stderr(&settings).contains('{'), "{}", stderr(&settings));
    assert!(!d.join("x.json").exists());
}

#[test]
fn a_hand_edited_lights_file_with_impossible_lights_is_refused() {
    let dir = common::tempdir::TempDir::new();
    let good = dir.path().join("l.json");
    let o = probecut(
        &[
            "extract",
            "sequences/sun/sun.1001.exr",
            "-n",
            "4",
            "-q",
            "-o",
            good.to_str().unwrap(),
        ],
        repo(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&good).unwrap();
    let edits: [(&str, serde_json::Value, &str); 2] = [
        ("region", serde_json::json!([10, 0, 5, 3]), "region"),
        ("direction", serde_json::json!([0.0, 0.0, 0.0]), "direction"),
    ];
    for (what, value, field) in edits {
        let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
        doc["frames"][0]["lights"][1][field] = value;
        let bad = dir.path().join(format!("bad_{what}.json"));
        std::fs::write(&bad, doc.to_string()).unwrap();
        for command in ["track", "report"] {
            let o = probecut(
                &[
                    command,
                    bad.to_str().unwrap(),
                    "-o",
                    dir.path().join(format!("out_{command}")).to_str().unwrap(),
                ],
                repo(),
            );
            assert_eq!(o.status.code(), Some(2), "{what} {command}: {}", stderr(&o));
            assert!(stderr(&o).contains("frame 1001, light 1"), "{}", stderr(&o));
        }
    }
}

/// `report` counts energy hand-overs and lists them with their frames; `check
/// --max-handovers` fails a run with more. The hand-over is made by moving most of one
/// light's energy to its nearest neighbour (the same track ids) in one frame of a real cut.
#[test]
fn report_sees_an_energy_handover_and_check_fails_on_it() {
    let dir = common::tempdir::TempDir::new();
    let d = dir.path();
    let seq = fixture("sun/sun.####.exr").display().to_string();
    let o = probecut(
        &[
            "extract",
            &seq,
            "--frames",
            "1001-1006",
            "-n",
            "16",
            "--track",
            "-q",
            "-o",
            "t.json",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let clean = probecut(&["report", "t.json", "-q", "-o", "clean"], d);
    assert!(clean.status.success(), "{}", stderr(&clean));
    let mut file = LightsFile::load(&d.join("t.json")).unwrap();
    // In frame 1004: the brightest light gives 90% of its energy to its nearest light.
    let f = &mut file.frames[3];
    let energy = |r: &probecut::io::lights_file::LightRecord| r.light(1, 1).energy();
    let a = (0..f.lights.len())
        .max_by(|&i, &j| energy(&f.lights[i]).total_cmp(&energy(&f.lights[j])))
        .unwrap();
    let da = glam::DVec3::from_array(f.lights[a].direction);
    let b = (0..f.lights.len())
        .filter(|&i| i != a)
        .max_by(|&i, &j| {
            let d = |k: usize| da.dot(glam::DVec3::from_array(f.lights[k].direction));
            d(i).total_cmp(&d(j))
        })
        .unwrap();
    let moved = f.lights[a].rgb.map(|c| 0.9 * c);
    f.lights[a].rgb = [0, 1, 2].map(|c| f.lights[a].rgb[c] - moved[c]);
    f.lights[b].rgb = [0, 1, 2].map(|c| f.lights[b].rgb[c] + moved[c]);
    let mut out = Vec::new();
    file.write_json(&mut out).unwrap();
    std::fs::write(d.join("h.json"), out).unwrap();
    let o = probecut(&["report", "h.json", "-q", "-o", "rep"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("rep/report.json")).unwrap()).unwrap();
    let count = json["summary"]["handovers"].as_u64().unwrap();
    assert!(count >= 1, "{}", json["summary"]);
    let first = &json["handovers"][0];
    assert_eq!(
        (first["from"].as_i64(), first["to"].as_i64()),
        (Some(1003), Some(1004))
    );
    assert!(json["definitions"]["handovers"].is_string());
    let html = std::fs::read_to_string(d.join("rep/report.html")).unwrap();
    assert!(
        html.contains("Energy hand-overs: ") && html.contains("1003→1004"),
        "no hand-over table"
    );
    // The clean run has none, and passes the limit; the handed-over one fails it.
    let clean_json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("clean/report.json")).unwrap())
            .unwrap();
    assert_eq!(clean_json["summary"]["handovers"].as_u64(), Some(0));
    let ok = probecut(&["check", "clean/report.json", "--max-handovers", "0"], d);
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stdout)
    );
    let bad = probecut(&["check", "rep/report.json", "--max-handovers", "0"], d);
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stdout).contains("regressed: handovers"));
    // Against the clean run as a baseline, the hand-over is a regression too.
    let worse = probecut(
        &[
            "check",
            "rep/report.json",
            "--baseline",
            "clean/report.json",
        ],
        d,
    );
    assert_eq!(worse.status.code(), Some(1));
}

/// Every command takes `-q`/`--quiet` (wrappers add it to every call): with it, a run that
/// succeeds prints no notes on stderr, only what it measures (`render`'s errors).
#[test]
fn every_command_takes_quiet() {
    let dir = common::tempdir::TempDir::new();
    let d = dir.path();
    let probe = common::fixture("probes/sunrise.exr");
    let p = probe.to_str().unwrap();
    let run = |args: &[&str]| {
        let o = probecut(args, d);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        stderr(&o)
    };
    for args in [
        &["extract", p, "-n", "4", "-q", "-o", "a.json"][..],
        &["track", "a.json", "-q", "-o", "t.json"],
        &["merge", "t.json", "-q", "-o", "m.json"],
        &["smooth", "t.json", "-q", "-o", "s.json"],
        &["report", "t.json", "-q", "-o", "rep"],
        &["check", "rep/report.json", "--max-jitter", "100", "-q"],
        &["eval", p, "--lights", "4", "-q", "-o", "ev"],
        &["preview", p, "-n", "4", "-q", "-o", "p.png"],
    ] {
        let err = run(args);
        assert!(err.is_empty(), "{args:?}: {err}");
    }
    let err = run(&["render", p, "--lights", "4", "-q", "-o", "r.png"]);
    assert!(err.lines().all(|l| l.contains("diffuse RMS")), "{err}");
}

/// `report` tracks a lights file without track ids itself (the default matching, as the
/// USD export does) and says so, where it refused; `smooth` without `--frames` says what
/// it cannot do, unless `-q`.
#[test]
fn report_tracks_an_untracked_file_and_smooth_states_its_caveat() {
    let dir = common::tempdir::TempDir::new();
    let d = dir.path();
    let pattern = fixture("sun/sun.####.exr");
    let extract = [
        "extract",
        pattern.to_str().unwrap(),
        "--frames",
        "1001-1004",
        "-n",
        "8",
        "-q",
        "-o",
        "u.json",
    ];
    assert!(probecut(&extract, d).status.success());
    let o = probecut(&["report", "u.json", "-o", "rep"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("has no track ids; tracking it"),
        "{}",
        stderr(&o)
    );
    let report = probecut::report::Report::load(&d.join("rep/report.json")).unwrap();
    assert!(!report.tracks.is_empty());
    let o = probecut(&["smooth", "u.json", "-o", "s.json"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("cannot promise anything"),
        "{}",
        stderr(&o)
    );
    let o = probecut(&["smooth", "u.json", "-q", "-o", "s.json"], d);
    assert!(!stderr(&o).contains("cannot promise"), "{}", stderr(&o));
}

/// `extract` ends with one line on stderr saying what it did (frames, counts, the cut, the
/// worst error under a bound, the time); stdout holds only the data, and `-q` silences the
/// line.
#[test]
fn extract_says_what_it_did_on_stderr_only() {
    let args = [
        "extract",
        "sequences/sun/sun.####.exr",
        "--frames",
        "1001-1006",
        "--max-error",
        "2%",
        "-o",
        "-",
    ];
    let o = probecut(&args, repo());
    assert!(o.status.success(), "{}", stderr(&o));
    let data: serde_json::Value =
        serde_json::from_slice(&o.stdout).expect("stdout is the lights file alone");
    assert_eq!(data["frames"].as_array().map(Vec::len), Some(6));
    let err = stderr(&o);
    let line = err.lines().last().unwrap_or_default();
    assert!(
        line.starts_with("probecut: cut 6 frames (0 failed, 0 missing) into ")
            && line.contains(" lights ")
            && line.contains("coherent cut, variance split, worst error ")
            && line.contains("(bound 2%), in "),
        "{err}"
    );
    let worst: f64 = line
        .split("worst error ")
        .nth(1)
        .and_then(|s| s.split('%').next())
        .and_then(|v| v.parse().ok())
        .expect("a number");
    assert!(worst > 0.0 && worst <= 2.0, "{line}");
    let quiet = probecut(&[&args[..], &["-q"]].concat(), repo());
    assert!(
        quiet.status.success() && quiet.stderr.is_empty(),
        "{}",
        stderr(&quiet)
    );
    assert_eq!(quiet.stdout, o.stdout);
}

/// A USD layer says how many lights its frames have: the count asked, or under a budget
/// the counts that came out and the budget (it said "64 lights per frame requested" under
/// --max-error).
#[test]
fn usd_doc_names_the_counts_that_came_out() {
    let dir = common::tempdir::TempDir::new();
    for (args, says) in [
        (&["-n", "16"][..], "16 lights per frame requested"),
        (
            &["--max-error", "2%"][..],
            " lights per frame (--max-error 2%, at most 1024)",
        ),
        (
            &["-n", "64", "--min-share", "1%"][..],
            " lights per frame (64 cut, --min-share 1%)",
        ),
    ] {
        let out = dir.path().join("l.usda");
        let base = [
            "extract",
            "sequences/probes/sunrise.exr",
            "-q",
            "-o",
            out.to_str().unwrap(),
        ];
        let o = probecut(&[&base[..], args].concat(), repo());
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        let text = std::fs::read_to_string(&out).unwrap();
        let doc = text
            .lines()
            .find(|l| l.contains("doc ="))
            .unwrap_or_default();
        assert!(doc.contains(says), "{args:?}: {doc}");
        assert!(
            !doc.contains("64 lights per frame requested") || args == ["-n", "16"],
            "{doc}"
        );
    }
}
