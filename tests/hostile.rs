//! Hostile and careless input, as a user trying to break the tool would give it: every case
//! must end in a clear message and the documented exit code, never a crash, a hang, an
//! abort or a lost file.

mod common;

use common::{fixture, probecut_in as probecut};
use probecut::io::lights_file::LightsFile;
use std::path::Path;
use std::process::Output;

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn code(o: &Output) -> Option<i32> {
    o.status.code()
}

/// A valid EXR whose header has been edited to declare `w`×`h` pixels: a few hundred bytes
/// that claim to be a huge image.
fn exr_declaring(w: i32, h: i32) -> Vec<u8> {
    let mut bytes = std::fs::read(fixture("sun/sun.1001.exr")).unwrap();
    for name in [&b"dataWindow"[..], b"displayWindow"] {
        let mut key = name.to_vec();
        key.extend_from_slice(b"\0box2i\0");
        let at = bytes
            .windows(key.len())
            .position(|w| w == key.as_slice())
            .unwrap()
            + key.len()
            + 4;
        for (k, v) in [0, 0, w - 1, h - 1].iter().enumerate() {
            bytes[at + 4 * k..at + 4 * k + 4].copy_from_slice(&v.to_le_bytes());
        }
    }
    bytes
}

/// Runs probecut in `dir` under `ulimit -v kib`.
fn probecut_limited(kib: u64, args: &[&str], dir: &Path) -> Output {
    let script = format!(
        "ulimit -v {kib} && exec {} {}",
        env!("CARGO_BIN_EXE_probecut"),
        args.join(" ")
    );
    std::process::Command::new("sh")
        .arg("-c")
        .arg(&script)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn copy_sun(dir: &Path, frames: &[i64]) {
    for f in frames {
        std::fs::copy(
            fixture(&format!("sun/sun.{f}.exr")),
            dir.join(format!("p.{f}.exr")),
        )
        .unwrap();
    }
}

/// A 400-byte EXR declaring 23170×11585 (just under --max-pixels) fails alone, at once,
/// with the good frames written; and under `ulimit -v 4 GiB` so does a genuine header whose
/// frame would not fit the memory budget.
#[test]
fn a_frame_that_claims_to_be_huge_fails_alone() {
    let dir = common::tempdir::TempDir::new();
    copy_sun(dir.path(), &[1001, 1002, 1003]);
    std::fs::write(dir.path().join("p.1004.exr"), exr_declaring(23170, 11585)).unwrap();
    for coherent in [false, true] {
        let mut args = vec!["extract", "p.####.exr", "-n", "8", "-o", "out.json"];
        if coherent {
            args.push("--coherent");
        }
        let o = probecut_limited(4194304, &args, dir.path());
        let err = stderr(&o);
        assert_eq!(code(&o), Some(1), "{err}");
        assert!(err.contains("frame 1004 failed"), "{err}");
        let file = LightsFile::load(&dir.path().join("out.json")).unwrap();
        assert_eq!(file.frames.len(), 3);
        assert_eq!(file.failed[0].frame, 1004);
        assert!(
            file.failed[0].error.contains("truncated or corrupt"),
            "{err}"
        );
    }
}

/// A frame whose decoded pixels and tables exceed --max-memory fails alone, before it is
/// decoded, naming the file, its size, its need and the budget; the others are written.
#[test]
fn max_memory_refuses_a_frame_that_does_not_fit() {
    let dir = common::tempdir::TempDir::new();
    copy_sun(dir.path(), &[1001, 1002]);
    // 256×128 frames need 256·128·24 bytes = 768 KiB.
    for (budget, ok) in [("768K", true), ("700K", false)] {
        let o = probecut(
            &[
                "extract",
                "p.####.exr",
                "-n",
                "4",
                "--max-memory",
                budget,
                "-o",
                "out.json",
            ],
            dir.path(),
        );
        let err = stderr(&o);
        if ok {
            assert_eq!(code(&o), Some(0), "{err}");
        } else {
            assert_eq!(code(&o), Some(2), "{err}");
            assert!(
                err.contains("p.1001.exr") && err.contains("256×128") && err.contains("768 KiB"),
                "{err}"
            );
        }
    }
    // A budget with room for one frame at a time gives the same bytes as an unlimited one.
    let run = |extra: &[&str], out: &str| {
        let mut args = vec![
            "extract",
            "p.####.exr",
            "-n",
            "4",
            "--threads",
            "2",
            "-o",
            out,
        ];
        args.extend_from_slice(extra);
        let o = probecut(&args, dir.path());
        assert_eq!(code(&o), Some(0), "{}", stderr(&o));
        std::fs::read(dir.path().join(out)).unwrap()
    };
    for coherent in [&[][..], &["--coherent"]] {
        let tight = run(&[&["--max-memory", "1M"], coherent].concat(), "tight.json");
        assert_eq!(tight, run(coherent, "free.json"));
    }
    for bad in ["0", "-1G", "lots", "8Q"] {
        let o = probecut(
            &["extract", "p.####.exr", "--max-memory", bad, "-o", "x.json"],
            dir.path(),
        );
        assert_eq!(code(&o), Some(2), "{bad}: {}", stderr(&o));
        assert!(stderr(&o).contains("--max-memory"), "{}", stderr(&o));
    }
}

/// Wide --frames ranges cost only the files that exist: a million-frame range over three
/// files writes three frames and a count of the missing ones, with a few numbers, and one
/// line on stderr, not a million. Absurd ranges are refused.
#[test]
fn wide_ranges_are_counted_not_expanded() {
    let dir = common::tempdir::TempDir::new();
    copy_sun(dir.path(), &[1001, 1002, 1003]);
    let o = probecut(
        &[
            "extract",
            "p.####.exr",
            "--frames",
            "1-1000000",
            "-n",
            "4",
            "-o",
            "out.json",
        ],
        dir.path(),
    );
    let err = stderr(&o);
    assert_eq!(code(&o), Some(1), "{err}");
    assert!(err.lines().count() < 5, "{err}");
    assert!(
        err.contains("999997 frames (1, 2, 3, 4, 5, 6, 7, 8, 9, 10 and 999987 more) of the 1000000 named have no file"),
        "{err}"
    );
    let file = LightsFile::load(&dir.path().join("out.json")).unwrap();
    assert_eq!(file.frames.len(), 3);
    assert!(file.failed.is_empty());
    assert_eq!(file.missing.count, 999_997);
    assert!(
        std::fs::metadata(dir.path().join("out.json"))
            .unwrap()
            .len()
            < 100_000
    );
    for absurd in ["0-9223372036854775807", "1-1000000000"] {
        let o = probecut(
            &["extract", "p.####.exr", "--frames", absurd, "-o", "x.json"],
            dir.path(),
        );
        assert_eq!(code(&o), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("more than"), "{}", stderr(&o));
    }
    // A range none of whose frames exists is unusable input.
    let o = probecut(
        &["extract", "p.####.exr", "--frames", "1-100", "-o", "x.json"],
        dir.path(),
    );
    assert_eq!(code(&o), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("none of the frames"), "{}", stderr(&o));
}

/// A run in which every frame fails leaves an old output as it was and exits 2.
#[test]
fn a_run_where_every_frame_fails_writes_nothing() {
    let dir = common::tempdir::TempDir::new();
    std::fs::write(dir.path().join("p.0001.exr"), b"junk").unwrap();
    std::fs::write(dir.path().join("p.0002.exr"), b"junk").unwrap();
    std::fs::write(dir.path().join("out.json"), b"previous").unwrap();
    let o = probecut(&["extract", "p.####.exr", "-o", "out.json"], dir.path());
    assert_eq!(code(&o), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("nothing was written"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(dir.path().join("out.json")).unwrap(),
        b"previous"
    );
}

/// Tracking 16384 lights per frame needs memory for the pairs within the gate, not for
/// every pair: it runs under a 1 GiB address-space limit, which the dense 16384² cost
/// matrix (2 GiB) alone would exceed. And a gate so wide that nearly every pair is within
/// it is refused with a message, not attempted.
#[test]
fn tracking_many_lights_is_sparse() {
    let dir = common::tempdir::TempDir::new();
    copy_sun(dir.path(), &[1001, 1002, 1003]);
    let o = probecut_limited(
        1048576,
        &[
            "extract",
            "'p.####.exr'",
            "-n",
            "16384",
            "--track",
            "-o",
            "out.json",
        ],
        dir.path(),
    );
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    let file = LightsFile::load(&dir.path().join("out.json")).unwrap();
    let tracks: std::collections::BTreeSet<u64> = file
        .frames
        .iter()
        .flat_map(|f| f.lights.iter().filter_map(|l| l.track))
        .collect();
    // The sun moves a little: most lights keep their track.
    assert!(tracks.len() < 16384 * 3 / 2, "{} tracks", tracks.len());
    let o = probecut(
        &["track", "out.json", "--gate", "180", "-o", "wide.json"],
        dir.path(),
    );
    assert_eq!(code(&o), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("give a smaller --gate"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.path().join("wide.json").exists());
}
