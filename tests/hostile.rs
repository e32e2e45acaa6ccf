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

/// A directory holding sun frames 1001 and 1002 and their tracked 8-light cut `out`.
fn tracked_pair(out: &str) -> common::tempdir::TempDir {
    let dir = common::tempdir::TempDir::new();
    tracked_in(dir.path(), &[1001, 1002], out, &[]);
    dir
}

/// Sun frames `frames` as p.####.exr in `dir`, cut into 8 tracked lights per frame (with
/// the `extra` options) into `out`.
fn tracked_in(dir: &Path, frames: &[i64], out: &str, extra: &[&str]) {
    copy_sun(dir, frames);
    let args = ["extract", "p.####.exr", "-n", "8", "--track", "-o", out];
    let o = probecut(&[&args[..], extra].concat(), dir);
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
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
        args.push(if coherent {
            "--coherent"
        } else {
            "--independent"
        });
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
    // 256×128 frames need 256·128·15 bytes (the f32 frame and its coarse tables) = 480 KiB.
    for (budget, ok) in [("480K", true), ("450K", false)] {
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
                err.contains("p.1001.exr") && err.contains("256×128") && err.contains("480 KiB"),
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
    for coherent in [&["--independent"][..], &["--coherent"]] {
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

/// Frames that wait for room under a budget wait; they never take a worker's workspace
/// from under it. A budget of one 256×128 frame (480 KiB) with two threads made the
/// waiting thread run another frame inside the first one's borrow of the per-thread
/// workspace ("RefCell already borrowed", exit 101, nothing written: 3 of 3 runs before
/// the fix). Now every run exits 0 with the bytes of an unlimited run, for plain cuts,
/// `--refine` and `--max-error`, on the 24-frame sun fixture.
#[test]
fn frames_waiting_for_memory_wait_and_give_the_unlimited_bytes() {
    let dir = common::tempdir::TempDir::new();
    copy_sun(dir.path(), &(1001..=1024).collect::<Vec<_>>());
    for extra in [&[][..], &["--refine", "2"], &["--max-error", "2%"]] {
        let run = |budget: Option<&str>, out: &str| {
            let mut args = vec!["extract", "p.####.exr", "-n", "16", "--independent"];
            args.extend_from_slice(&["--threads", "2", "-q", "-o", out]);
            args.extend_from_slice(extra);
            if let Some(b) = budget {
                args.extend_from_slice(&["--max-memory", b]);
            }
            let o = probecut(&args, dir.path());
            assert_eq!(code(&o), Some(0), "{extra:?} {budget:?}: {}", stderr(&o));
            std::fs::read(dir.path().join(out)).unwrap()
        };
        let free = run(None, "free.json");
        for k in 0..3 {
            assert_eq!(
                run(Some("480K"), &format!("tight{k}.json")),
                free,
                "{extra:?}"
            );
        }
    }
}

/// `--threads` beyond 4 × the cores is capped, with a note, before any thread starts (4096
/// threads took 26–37 s for 24 small frames, or exited 2), and the bytes are one
/// thread's.
#[test]
fn thousands_of_threads_are_capped_with_a_note() {
    let dir = common::tempdir::TempDir::new();
    copy_sun(dir.path(), &(1001..=1024).collect::<Vec<_>>());
    let run = |threads: &str, out: &str| {
        let args = [
            "extract",
            "p.####.exr",
            "-n",
            "16",
            "--threads",
            threads,
            "-q",
            "-o",
            out,
        ];
        let o = probecut(&args, dir.path());
        assert_eq!(code(&o), Some(0), "{}", stderr(&o));
        (std::fs::read(dir.path().join(out)).unwrap(), stderr(&o))
    };
    let (many, note) = run("4096", "many.json");
    assert!(note.contains("--threads 4096: using"), "{note}");
    let (one, quiet) = run("1", "one.json");
    assert_eq!(many, one);
    assert!(quiet.is_empty(), "{quiet}");
}

/// A replaced output keeps its mode (a 0600 file came back 0644), and a read-only output
/// is refused before the work, unchanged (it was replaced; issue 31 item 6).
#[cfg(unix)]
#[test]
fn replaced_outputs_keep_their_mode_and_read_only_ones_are_refused() {
    use std::os::unix::fs::PermissionsExt;
    let dir = common::tempdir::TempDir::new();
    copy_sun(dir.path(), &[1001]);
    let out = dir.path().join("out.json");
    let run = || {
        probecut(
            &["extract", "p.1001.exr", "-n", "4", "-o", "out.json"],
            dir.path(),
        )
    };
    assert_eq!(code(&run()), Some(0));
    let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o600)).unwrap();
    assert_eq!(code(&run()), Some(0));
    assert_eq!(mode(&out), 0o600);
    std::fs::write(&out, b"keep me").unwrap();
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o444)).unwrap();
    let o = run();
    assert_eq!(code(&o), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("read-only"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&out).unwrap(), b"keep me");
    assert_eq!(mode(&out), 0o444);
}

/// `--warmup K` on explicit files finds no frames before them: it says so and cuts cold,
/// where it did nothing silently (issue 31 item 17); with a pattern it warms up quietly.
#[test]
fn warmup_without_earlier_frames_says_so() {
    let dir = common::tempdir::TempDir::new();
    copy_sun(dir.path(), &[1004, 1005, 1006]);
    let files = [
        "extract",
        "p.1005.exr",
        "p.1006.exr",
        "--warmup",
        "3",
        "-q",
        "-o",
        "a.json",
    ];
    let o = probecut(&files, dir.path());
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--warmup 3: no frame before 1005"),
        "{}",
        stderr(&o)
    );
    let pattern = [
        "extract",
        "p.####.exr",
        "--frames",
        "1005-1006",
        "--warmup",
        "3",
        "-q",
    ];
    let o = probecut(&[&pattern[..], &["-o", "b.json"]].concat(), dir.path());
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).is_empty(), "{}", stderr(&o));
}

/// An unattainable `--max-error` says so (issue 31 item 16): with one light at most, the
/// sunrise probe cannot get within 0.5%, and stderr names the frames, the worst error and
/// the fix; the lights file holds each frame's estimate. A bound that is met says nothing.
#[test]
fn an_unattainable_error_bound_says_so() {
    let dir = common::tempdir::TempDir::new();
    let probe = fixture("probes/sunrise.exr");
    let p = probe.to_str().unwrap();
    let tight = [
        "extract",
        p,
        "--max-error",
        "0.5%",
        "--max-lights",
        "1",
        "-q",
        "-o",
        "a.json",
    ];
    let o = probecut(&tight, dir.path());
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("1 of 1 frames miss --max-error 0.500%"),
        "{err}"
    );
    let file = LightsFile::load(&dir.path().join("a.json")).unwrap();
    assert!(file.frames[0].error_estimate.unwrap() > 0.005);
    let met = ["extract", p, "--max-error", "2%", "-q", "-o", "b.json"];
    let o = probecut(&met, dir.path());
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).is_empty(), "{}", stderr(&o));
}

/// Files named one by one with a `--frames` range: the range's frames without a file are
/// missing (exit 1, counted in the file), as with a pattern; before, 1003–1005 of
/// `p.1001.exr p.1002.exr --frames 1001-1005` went uncounted with exit 0 (issue 31 item 12).
#[test]
fn explicit_files_with_a_range_count_the_missing_frames() {
    let dir = common::tempdir::TempDir::new();
    copy_sun(dir.path(), &[1001, 1002]);
    let args = [
        "extract",
        "p.1001.exr",
        "p.1002.exr",
        "--frames",
        "1001-1005",
        "-q",
    ];
    let o = probecut(&[&args[..], &["-o", "a.json"]].concat(), dir.path());
    assert_eq!(code(&o), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("3 frames (1003, 1004, 1005)"),
        "{}",
        stderr(&o)
    );
    let file = LightsFile::load(&dir.path().join("a.json")).unwrap();
    assert_eq!(file.frames.len(), 2);
    assert_eq!(file.missing.count, 3);
}

/// Negative values reach each option's own check (clap advised "use '-- -2'", which
/// failed too; issue 31 item 21), written either way (`--fps -24`, `--fps=-24`).
#[test]
fn negative_values_get_the_options_own_message() {
    let dir = common::tempdir::TempDir::new();
    copy_sun(dir.path(), &[1001]);
    let cases: [(&[&str], &str); 7] = [
        (
            &["--fps", "-24", "-o", "x.usda"],
            "--fps -24: give a positive",
        ),
        (&["--fps=-24", "-o", "x.usda"], "--fps -24: give a positive"),
        (&["--refine", "-1"], "from 0 to 1000"),
        (&["--warmup", "-3"], "from 0 to 1000000"),
        (
            &["--max-error", "-1%"],
            "--max-error \"-1%\": give a percentage",
        ),
        (
            &["--min-share", "-1%"],
            "--min-share \"-1%\": give a percentage",
        ),
        (&["--luminance-weights", "-1,2,1"], "give three numbers ≥ 0"),
    ];
    for (extra, want) in cases {
        let o = probecut(
            &[&["extract", "p.1001.exr", "-q"][..], extra].concat(),
            dir.path(),
        );
        let err = stderr(&o);
        assert_eq!(code(&o), Some(2), "{extra:?}: {err}");
        assert!(err.contains(want), "{extra:?}: {err}");
        assert!(!err.contains("use '-- "), "{extra:?}: {err}");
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
    // Repeated frames count once (this was refused as 12M frames), and a list of 4000
    // spans is walked span by span (it took 190 s): 9.6M frames named, three with files.
    let spans: Vec<String> = (0..4000)
        .map(|i| format!("{}-{}", 2400 * i, 2400 * i + 2399))
        .collect();
    for (list, named) in [
        ("1-6000000,1-6000000".to_string(), "6000000"),
        (spans.join(","), "9600000"),
    ] {
        let o = probecut_bounded(
            &[
                "extract",
                "p.####.exr",
                "--frames",
                &list,
                "-n",
                "4",
                "-q",
                "-o",
                "x.json",
            ],
            dir.path(),
        );
        assert_eq!(code(&o), Some(1), "{}", stderr(&o));
        assert!(
            stderr(&o).contains(&format!("of the {named} named have no file")),
            "{}",
            stderr(&o)
        );
        assert_eq!(
            LightsFile::load(&dir.path().join("x.json"))
                .unwrap()
                .frames
                .len(),
            3
        );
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

/// A FIFO named like a frame, in directory mode and given by name, fails that frame at
/// once (it is never opened, so nothing blocks); a dangling link is named as one.
#[test]
fn fifos_and_dangling_links_are_refused_without_blocking() {
    let dir = common::tempdir::TempDir::new();
    copy_sun(dir.path(), &[1001]);
    let fifo = dir.path().join("p.1002.exr");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    for input in [".", "p.1002.exr"] {
        let o = probecut(&["extract", input, "-n", "4", "-o", "out.json"], dir.path());
        let err = stderr(&o);
        assert!(
            err.contains("is a FIFO (named pipe), not a regular file"),
            "{err}"
        );
        assert!(matches!(code(&o), Some(1) | Some(2)), "{err}");
    }
    std::os::unix::fs::symlink("nowhere.exr", dir.path().join("dangling.exr")).unwrap();
    let o = probecut(&["extract", "dangling.exr", "-o", "out.json"], dir.path());
    assert!(
        stderr(&o).contains("dangling symbolic link (to nowhere.exr"),
        "{}",
        stderr(&o)
    );
}

/// An output that cannot be written is refused before any frame is read.
#[test]
fn an_unwritable_output_is_refused_before_the_work() {
    let dir = common::tempdir::TempDir::new();
    std::fs::write(dir.path().join("p.1001.exr"), b"junk").unwrap();
    let o = probecut(
        &["extract", "p.####.exr", "-o", "missing/dir/out.json"],
        dir.path(),
    );
    let err = stderr(&o);
    assert_eq!(code(&o), Some(2), "{err}");
    assert!(err.contains("cannot write missing/dir/out.json"), "{err}");
    // The junk frame was never read: its error does not appear.
    assert!(!err.contains("unrecognised first bytes"), "{err}");
    std::fs::create_dir(dir.path().join("adir")).unwrap();
    let o = probecut(&["extract", "p.####.exr", "-o", "adir"], dir.path());
    let err = stderr(&o);
    assert_eq!(code(&o), Some(2), "{err}");
    assert!(err.contains("adir: is a directory"), "{err}");
    assert!(!err.contains("unrecognised first bytes"), "{err}");
}

/// A lights file whose values lie is refused, naming the file, the frame and the light:
/// a direction that is not a unit vector, a region outside its frame (the ~60 s preview
/// hang), a track id twice in one frame; and frames of another size than the file's.
#[test]
fn lights_files_that_lie_are_refused() {
    let dir = tracked_pair("good.json");
    let text = std::fs::read_to_string(dir.path().join("good.json")).unwrap();
    let edits: [(&str, serde_json::Value, &str); 4] = [
        (
            "direction",
            serde_json::json!([0.0, 0.0, 2.0]),
            "not a unit vector",
        ),
        (
            "region",
            serde_json::json!([0, 0, 4294967295u64, 4294967295u64]),
            "reaches outside the 256×128 frame",
        ),
        (
            "region",
            serde_json::json!([300, 0, 301, 1]),
            "reaches outside",
        ),
        ("track", serde_json::json!(0), "is also another light's"),
    ];
    for (field, value, want) in edits {
        let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
        let lights = &mut doc["frames"][0]["lights"];
        if field == "track" {
            let first = lights[0]["track"].clone();
            lights[1]["track"] = first;
        } else {
            lights[1][field] = value;
        }
        std::fs::write(dir.path().join("bad.json"), doc.to_string()).unwrap();
        for args in [
            &["track", "bad.json", "-o", "t.json"][..],
            &["report", "bad.json", "-o", "r.html"],
            &[
                "preview",
                "p.1001.exr",
                "--tracks",
                "bad.json",
                "-o",
                "p.png",
            ],
        ] {
            let o = probecut(args, dir.path());
            let err = stderr(&o);
            assert_eq!(code(&o), Some(2), "{args:?} {field}: {err}");
            assert!(
                err.contains("bad.json")
                    && err.contains("frame 1001, light 1")
                    && err.contains(want),
                "{args:?} {field}: {err}"
            );
        }
    }
    // Source frames of another size than the file's frames.
    std::fs::create_dir(dir.path().join("other")).unwrap();
    for f in [1001, 1002] {
        std::fs::copy(
            fixture("probes/courtyard.exr"),
            dir.path().join(format!("other/p.{f}.exr")),
        )
        .unwrap();
    }
    for (command, out) in [("report", "r.html"), ("smooth", "s.json")] {
        let o = probecut(
            &[
                command,
                "good.json",
                "--frames",
                "other/p.####.exr",
                "-o",
                out,
            ],
            dir.path(),
        );
        let err = stderr(&o);
        assert_eq!(code(&o), Some(2), "{command}: {err}");
        assert!(
            err.contains("is 1024×512") && err.contains("was cut from 256×128"),
            "{command}: {err}"
        );
    }
}

/// `check` limits must be numbers ≥ 0; `track` given a report names the mix-up; count,
/// thread, radius and share options say what they take, negative values included.
#[test]
fn option_values_are_checked_with_plain_messages() {
    let dir = tracked_pair("t.json");
    let o = probecut(&["report", "t.json", "-o", "report.html"], dir.path());
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    let cases: [(&[&str], &str); 9] = [
        (
            &["check", "report.json", "--max-jitter", "nan"],
            "finite number ≥ 0",
        ),
        (
            &["check", "report.json", "--max-churn", "-1"],
            "finite number ≥ 0",
        ),
        (
            &["track", "report.json", "-o", "x.json"],
            "a probecut report; a lights file",
        ),
        (&["extract", "p.1001.exr", "--lights", "-1"], "from 1 to"),
        (
            &["extract", "p.1001.exr", "--threads", "0"],
            "from 1 to 4096",
        ),
        (
            &["extract", "p.1001.exr", "--min-share", "2"],
            "at most 100%",
        ),
        (
            &["smooth", "t.json", "--radius", "18446744073709551615"],
            "from 0 to 100000",
        ),
        (
            &["track", "t.json", "--gate", "-5"],
            "above 0 and at most 180",
        ),
        (&["extract", "p.%065536d.exr"], "the most is 32"),
    ];
    for (args, want) in cases {
        let o = probecut(args, dir.path());
        let err = stderr(&o);
        assert_eq!(code(&o), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!err.contains("use '-- "), "{args:?}: {err}");
    }
}

/// A temporary file a killed run left beside an output is removed by the next run that
/// writes into its directory; one of a running process is left alone. A temporary of
/// another machine or PID namespace (another tag), whose writer this run cannot ask, is
/// removed only once an hour old: before, a run in another container deleted the
/// temporaries of writers still running (issue 31 item 4), which then failed after all
/// their work. Untagged names (earlier versions) are foreign.
#[test]
fn stale_temporaries_are_removed_and_foreign_ones_only_when_old() {
    let dir = common::tempdir::TempDir::new();
    copy_sun(dir.path(), &[1001]);
    let tag = probecut::io::run_tag();
    let other = if tag == "0123456789abcdef" {
        "fedcba9876543210"
    } else {
        "0123456789abcdef"
    };
    let name = |tag: &str, pid: u32| {
        dir.path()
            .join(format!(".out.json.probecut-{tag}-{pid}-0.tmp"))
    };
    // No process has pid 2^22 + 1 (above Linux's pid_max by default).
    let dead = 4_194_305;
    let stale = name(&tag, dead);
    let live = name(&tag, std::process::id());
    let foreign = name(other, dead);
    let foreign_old = name(other, dead + 1);
    let untagged = dir.path().join(format!(".out.json.probecut-{dead}-0.tmp"));
    let untagged_old = dir
        .path()
        .join(format!(".out.json.probecut-{}-0.tmp", dead + 1));
    let two_hours_ago = std::time::SystemTime::now() - std::time::Duration::from_secs(7200);
    for p in [
        &stale,
        &live,
        &foreign,
        &foreign_old,
        &untagged,
        &untagged_old,
    ] {
        std::fs::write(p, b"partial").unwrap();
    }
    for p in [&foreign_old, &untagged_old] {
        std::fs::File::options()
            .write(true)
            .open(p)
            .unwrap()
            .set_modified(two_hours_ago)
            .unwrap();
    }
    let o = probecut(
        &["extract", "p.1001.exr", "-n", "4", "-o", "out.json"],
        dir.path(),
    );
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    assert!(!stale.exists(), "a dead run's own temporary stays");
    assert!(live.exists(), "a running process's temporary was removed");
    assert!(
        foreign.exists(),
        "another namespace's fresh temporary was removed"
    );
    assert!(untagged.exists(), "a fresh untagged temporary was removed");
    assert!(
        !foreign_old.exists() && !untagged_old.exists(),
        "old foreign temporaries stay"
    );
}

/// `--layer` with a name no part has lists the parts by name, as text.
#[test]
fn a_missing_layer_lists_the_parts_by_name() {
    use exr::prelude::*;
    let dir = common::tempdir::TempDir::new();
    let path = dir.path().join("parts.exr");
    let part = |name: &str| {
        Layer::new(
            (4, 2),
            LayerAttributes::named(name),
            Encoding::FAST_LOSSLESS,
            SpecificChannels::rgb(|_: Vec2<usize>| (1.0f32, 1.0f32, 1.0f32)),
        )
    };
    Image::from_layers(
        ImageAttributes::new(IntegerBounds::from_dimensions((4, 2))),
        vec![part("beauty"), part("depth")],
    )
    .write()
    .to_file(&path)
    .unwrap();
    let o = probecut(
        &["extract", "parts.exr", "--layer", "normals", "-o", "x.json"],
        dir.path(),
    );
    let err = stderr(&o);
    assert!(
        err.contains("part \"beauty\": B,G,R; part \"depth\": B,G,R"),
        "{err}"
    );
    assert!(!err.contains("Text("), "{err}");
    let o = probecut(
        &["extract", "parts.exr", "--layer", "depth", "-o", "x.json"],
        dir.path(),
    );
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
}

/// Runs probecut in `dir` and waits at most 30 s: a run that takes longer is a hang.
fn probecut_bounded(args: &[&str], dir: &Path) -> Output {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_probecut"))
        .args(args)
        .current_dir(dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    while child.try_wait().unwrap().is_none() {
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            panic!("probecut {args:?} ran past 30 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.wait_with_output().unwrap()
}

/// A run on hostile input ends with a documented exit code and a message, never a panic
/// or a signal.
/// Marsaglia's xorshift64 from `seed`: the fuzz runs' numbers, the same on every machine.
fn xorshift(mut state: u64) -> impl FnMut() -> u64 {
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    }
}

fn assert_clean(o: &Output, what: &str) {
    let err = stderr(o);
    assert!(
        matches!(code(o), Some(0..=2)),
        "{what}: exit {:?}: {err}",
        o.status
    );
    assert!(!err.contains("panicked"), "{what}: {err}");
    if code(o) != Some(0) {
        assert!(
            err.contains("probecut") || err.contains("error:"),
            "{what}: {err}"
        );
    }
}

/// Seeded fuzzing of the whole tool: 240 mutated frames (EXR of four codecs and .hdr:
/// bytes flipped, runs overwritten, files cut short) through `extract`, and 120 mutated
/// lights files (bytes flipped, numbers replaced by extreme values) through `track`,
/// `report` and `preview --tracks`. Every run ends cleanly, in bounded time.
#[test]
fn seeded_fuzz_of_frames_and_lights_files_ends_cleanly() {
    let dir = common::tempdir::TempDir::new();
    let mut next = xorshift(0xD1B54A32D192ED03);
    let sources: Vec<(Vec<u8>, &str)> = [
        ("sun/sun.1001.exr", "exr"),
        ("codecs/half_piz.exr", "exr"),
        ("codecs/half_dwab.exr", "exr"),
        ("codecs/half_zip.exr", "exr"),
        ("codecs/radiance.hdr", "hdr"),
    ]
    .iter()
    .map(|(rel, ext)| (std::fs::read(fixture(rel)).unwrap(), *ext))
    .collect();
    for i in 0..240 {
        let (src, ext) = &sources[i % sources.len()];
        let mut bytes = src.clone();
        match next() % 3 {
            0 => {
                for _ in 0..1 + next() % 8 {
                    let at = next() as usize % bytes.len();
                    bytes[at] = next() as u8;
                }
            }
            1 => {
                let at = next() as usize % bytes.len();
                let run = (1 + next() as usize % 16).min(bytes.len() - at);
                let value = [0u8, 0xff, 0x7f, 0x80][next() as usize % 4];
                bytes[at..at + run].fill(value);
            }
            _ => bytes.truncate(next() as usize % bytes.len()),
        }
        let name = format!("f{i}.{ext}");
        std::fs::write(dir.path().join(&name), &bytes).unwrap();
        let o = probecut_bounded(
            &["extract", &name, "-n", "8", "-q", "-o", "out.json"],
            dir.path(),
        );
        assert_clean(&o, &name);
    }

    copy_sun(dir.path(), &[1001, 1002]);
    let o = probecut(
        &[
            "extract",
            "p.####.exr",
            "-n",
            "8",
            "--track",
            "-o",
            "good.json",
        ],
        dir.path(),
    );
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    let good = std::fs::read_to_string(dir.path().join("good.json")).unwrap();
    let numbers: Vec<(usize, usize)> = {
        let b = good.as_bytes();
        let mut spans = Vec::new();
        let mut k = 0;
        while k < b.len() {
            if b[k].is_ascii_digit() && (k == 0 || !b[k - 1].is_ascii_alphanumeric()) {
                let start = if k > 0 && b[k - 1] == b'-' { k - 1 } else { k };
                let mut end = k;
                while end < b.len() && (b[end].is_ascii_digit() || b".eE+-".contains(&b[end])) {
                    end += 1;
                }
                spans.push((start, end));
                k = end;
            } else {
                k += 1;
            }
        }
        spans
    };
    let extremes = [
        "1e308",
        "-1e308",
        "0",
        "-0.0",
        "4294967295",
        "18446744073709551615",
        "-1",
        "1e-320",
        "0.5",
        "3",
    ];
    for i in 0..120 {
        let text = if i % 2 == 0 {
            let mut t = good.clone();
            for _ in 0..1 + next() % 3 {
                let (s, e) = numbers[next() as usize % numbers.len()];
                let with = extremes[next() as usize % extremes.len()];
                // Same-length edits keep the other spans valid.
                let padded = format!("{with:<width$}", width = e - s);
                if padded.len() == e - s {
                    t.replace_range(s..e, &padded);
                }
            }
            t
        } else {
            let mut b = good.clone().into_bytes();
            for _ in 0..1 + next() % 4 {
                let at = next() as usize % b.len();
                b[at] = b" 0123456789.-e,[]{}\"x"[next() as usize % 21];
            }
            String::from_utf8_lossy(&b).into_owned()
        };
        let name = format!("l{i}.json");
        std::fs::write(dir.path().join(&name), text).unwrap();
        for args in [
            &["track", &name, "-o", "t.json"][..],
            &["report", &name, "-o", "r.html"],
            &["preview", "p.1001.exr", "--tracks", &name, "-o", "p.png"],
        ] {
            let o = probecut_bounded(args, dir.path());
            assert_clean(&o, &format!("{args:?}"));
        }
    }
}

/// A frame one chunk missed (its file came later) and another cut is not missing from the
/// merge, which exits 0; a frame no chunk has is listed on stderr with exit 1 (issue 31
/// item 13: it stayed under `missing`, exit 1, with nothing printed).
#[test]
fn merge_counts_only_frames_no_chunk_has() {
    let dir = common::tempdir::TempDir::new();
    copy_sun(dir.path(), &[1001, 1002, 1004]);
    let cut = |frames: &str, out: &str| {
        let args = [
            "extract",
            "p.####.exr",
            "--frames",
            frames,
            "--independent",
            "-n",
            "4",
            "-q",
            "-o",
            out,
        ];
        probecut(&args, dir.path())
    };
    assert_eq!(code(&cut("1001-1003", "a.json")), Some(1));
    copy_sun(dir.path(), &[1003]);
    assert_eq!(code(&cut("1003-1005", "b.json")), Some(1));
    let o = probecut(&["merge", "a.json", "b.json", "-o", "all.json"], dir.path());
    assert_eq!(code(&o), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("1 frame (1005) of the 5 named have no file"),
        "{}",
        stderr(&o)
    );
    let all = LightsFile::load(&dir.path().join("all.json")).unwrap();
    assert_eq!(all.frames.len(), 4);
    assert_eq!(
        (all.missing.count, all.missing.first.clone()),
        (1, vec![1005])
    );
    assert_eq!(code(&cut("1005", "c.json")), Some(2), "no file at all");
}

/// Luminance weights decide only by their ratios: 1e200 each gives the lights 1,1,1 gives
/// (they moved up to 46°: Y overflowed the spread's moments; issue 31 item 14).
#[test]
fn extreme_luminance_weights_decide_as_their_ratios_do() {
    let dir = common::tempdir::TempDir::new();
    copy_sun(dir.path(), &[1001]);
    let lights = |w: &str, out: &str| {
        let args = [
            "extract",
            "p.1001.exr",
            "-n",
            "16",
            "--luminance-weights",
            w,
            "-q",
            "-o",
            out,
        ];
        let o = probecut(&args, dir.path());
        assert_eq!(code(&o), Some(0), "{w}: {}", stderr(&o));
        LightsFile::load(&dir.path().join(out)).unwrap().frames[0]
            .lights
            .clone()
    };
    // The same regions and rgb; directions to rounding (weights of equal ratios are not
    // the same doubles).
    let by_region = |mut l: Vec<probecut::io::lights_file::LightRecord>| {
        l.sort_by_key(|l| (l.region.x0, l.region.y0));
        l
    };
    let one = by_region(lights("1,1,1", "a.json"));
    for w in [
        "1e200,1e200,1e200",
        "1e300,1e300,1e300",
        "3e-310,3e-310,3e-310",
    ] {
        let other = by_region(lights(w, "b.json"));
        assert_eq!(other.len(), one.len(), "{w}");
        for (a, b) in one.iter().zip(&other) {
            assert_eq!((a.region, a.rgb), (b.region, b.rgb), "{w}");
            let d: f64 = (0..3)
                .map(|i| (a.direction[i] - b.direction[i]).powi(2))
                .sum();
            assert!(d.sqrt() < 1e-9, "{w}: {a:?} {b:?}");
        }
    }
}

/// `eval --lights 4194304` (the largest count) on a 2×1 frame ends: the sampled baseline
/// draws at most one light per pixel (it ran past 60 s; issue 31 item 9).
#[test]
fn eval_at_the_largest_count_on_a_tiny_frame_ends() {
    let dir = common::tempdir::TempDir::new();
    std::fs::copy(fixture("hard/tiny_2x1.exr"), dir.path().join("t.exr")).unwrap();
    let o = probecut_bounded(
        &["eval", "t.exr", "--lights", "4194304", "-q", "-o", "ev"],
        dir.path(),
    );
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.path().join("ev/eval.csv")).unwrap();
    let sampled = csv
        .lines()
        .find(|l| l.contains(",sampled,"))
        .expect("a sampled row");
    assert!(sampled.contains(",sampled,4194304,2,"), "{sampled}");
}

/// An input that names an existing file is that file, whatever placeholders its name seems
/// to hold ('probe #1.exr' was read as a pattern and refused; issue 31 item 18).
#[test]
fn existing_files_with_placeholder_characters_are_read() {
    let dir = common::tempdir::TempDir::new();
    let names = ["probe #1.exr", "sun 50%.exr", "a$F4.exr", "b@@.exr"];
    for n in names {
        std::fs::copy(fixture("sun/sun.1001.exr"), dir.path().join(n)).unwrap();
    }
    for n in names {
        let o = probecut(&["extract", n, "-n", "4", "-q", "-o", "o.json"], dir.path());
        assert_eq!(code(&o), Some(0), "{n}: {}", stderr(&o));
        let file = LightsFile::load(&dir.path().join("o.json")).unwrap();
        assert!(
            file.frames[0].file.ends_with(n),
            "{n}: {}",
            file.frames[0].file
        );
    }
    let o = probecut(
        &[
            "extract", names[0], names[1], "-n", "4", "-q", "-o", "o.json",
        ],
        dir.path(),
    );
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    // A pattern that names no file is still a pattern.
    let o = probecut(&["extract", "p.####.exr", "-q", "-o", "o.json"], dir.path());
    assert_eq!(code(&o), Some(2));
    assert!(stderr(&o).contains("matches no file"), "{}", stderr(&o));
}

/// `report --frames` and `smooth --frames` read the frames as the lights file records
/// (yaw, luminance weights, mapping, layer): without the flags they give what they give
/// with them, and a flag that contradicts the record is refused (report gave a diffuse
/// error of 1.34 instead of 0.0117 after `extract --yaw 90`; issue 31 item 10).
#[test]
fn report_and_smooth_read_frames_as_the_lights_file_records() {
    let dir = common::tempdir::TempDir::new();
    let recorded = ["--yaw", "90", "--luminance-weights", "0.3,0.6,0.1"];
    tracked_in(dir.path(), &[1001, 1002, 1003], "t.json", &recorded);
    let report = |extra: &[&str], out: &str| {
        let args = [
            &[
                "report",
                "t.json",
                "--frames",
                "p.####.exr",
                "-q",
                "-o",
                out,
            ][..],
            extra,
        ]
        .concat();
        probecut(&args, dir.path())
    };
    assert_eq!(code(&report(&[], "bare")), Some(0));
    assert_eq!(code(&report(&recorded, "flagged")), Some(0));
    let summary = |d: &str| -> serde_json::Value {
        let text = std::fs::read_to_string(dir.path().join(d).join("report.json")).unwrap();
        serde_json::from_str::<serde_json::Value>(&text).unwrap()["summary"].clone()
    };
    assert_eq!(summary("bare"), summary("flagged"));
    let error = summary("bare")["diffuse_error"].as_f64().unwrap();
    assert!(
        error < 0.1,
        "the frames were read as they were cut: {error}"
    );
    for (flag, value) in [
        ("--yaw", "0"),
        ("--luminance-weights", "1,1,1"),
        ("--mapping", "angular"),
    ] {
        let o = report(&[flag, value], "bad");
        assert_eq!(code(&o), Some(2), "{flag}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("was cut with") && stderr(&o).contains(flag),
            "{}",
            stderr(&o)
        );
        let args = [
            "smooth",
            "t.json",
            "--frames",
            "p.####.exr",
            flag,
            value,
            "-q",
            "-o",
            "s.json",
        ];
        let o = probecut(&args, dir.path());
        assert_eq!(code(&o), Some(2), "smooth {flag}: {}", stderr(&o));
    }
    let o = probecut(
        &[
            "smooth",
            "t.json",
            "--frames",
            "p.####.exr",
            "-q",
            "-o",
            "s.json",
        ],
        dir.path(),
    );
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    let smoothed = LightsFile::load(&dir.path().join("s.json")).unwrap();
    let cut = LightsFile::load(&dir.path().join("t.json")).unwrap();
    // Smoothing moves lights a little, never by the 90° the yaw would.
    for (a, b) in cut.frames.iter().zip(&smoothed.frames) {
        let brightest = |f: &probecut::io::lights_file::FrameRecord| {
            f.lights
                .iter()
                .max_by(|x, y| x.rgb[1].total_cmp(&y.rgb[1]))
                .unwrap()
                .direction
        };
        let (da, db) = (brightest(a), brightest(b));
        let cos: f64 = (0..3).map(|i| da[i] * db[i]).sum();
        assert!(cos > 0.9, "{da:?} {db:?}");
    }
}

/// A directory's frames are grouped by printf's widths: p.0001–p.0004 with a stray p.5 are
/// two sequences, refused with both named (only frame 5 was cut, exit 0; issue 31 item
/// 11); frames −2 to 2 as %04d writes them (p.-002 … p.0002) are one sequence (refused as
/// two; item 19); unpadded p.1, p.2, p.10 are one.
#[test]
fn a_directory_is_grouped_by_printf_widths() {
    let dir = common::tempdir::TempDir::new();
    let make = |sub: &str, names: &[String]| {
        std::fs::create_dir(dir.path().join(sub)).unwrap();
        for n in names {
            std::fs::copy(fixture("sun/sun.1001.exr"), dir.path().join(sub).join(n)).unwrap();
        }
    };
    let names = |frames: &[i64], width: usize| -> Vec<String> {
        frames
            .iter()
            .map(|f| format!("p.{f:0width$}.exr"))
            .collect()
    };
    let frames_of = |sub: &str| {
        let o = probecut(
            &["extract", sub, "-n", "4", "-q", "-o", "o.json"],
            dir.path(),
        );
        assert_eq!(code(&o), Some(0), "{sub}: {}", stderr(&o));
        let file = LightsFile::load(&dir.path().join("o.json")).unwrap();
        file.frames.iter().map(|f| f.frame).collect::<Vec<_>>()
    };
    let mut stray = names(&[1, 2, 3, 4], 4);
    stray.push("p.5.exr".into());
    make("stray", &stray);
    let o = probecut(&["extract", "stray", "-q", "-o", "o.json"], dir.path());
    assert_eq!(code(&o), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("several sequences") && stderr(&o).contains("p.####.exr"),
        "{}",
        stderr(&o)
    );
    make("signed", &names(&[-2, -1, 0, 1, 2], 4));
    assert_eq!(frames_of("signed"), [-2, -1, 0, 1, 2]);
    make("plain", &names(&[1, 2, 10], 1));
    assert_eq!(frames_of("plain"), [1, 2, 10]);
    // A dash after a letter separates, it is no sign.
    make(
        "dashed",
        &["shot-0001.exr".to_string(), "shot-0002.exr".to_string()],
    );
    assert_eq!(frames_of("dashed"), [1, 2]);
}

/// `eval -o` checks its directory before the work, as extract checks its output: a
/// dangling symlink, a loop of symlinks, a file or an uncreatable directory is refused
/// first, so the message is about the output even when the frame would fail to decode
/// (they failed only after the work; issue 31 item 20).
#[cfg(unix)]
#[test]
fn eval_checks_its_output_directory_before_the_work() {
    let dir = common::tempdir::TempDir::new();
    std::fs::copy(fixture("hard/corrupt.exr"), dir.path().join("bad.exr")).unwrap();
    std::os::unix::fs::symlink("/nonexistent/x", dir.path().join("dangling")).unwrap();
    std::os::unix::fs::symlink("loop2", dir.path().join("loop1")).unwrap();
    std::os::unix::fs::symlink("loop1", dir.path().join("loop2")).unwrap();
    std::fs::write(dir.path().join("afile"), b"x").unwrap();
    for (out, says) in [
        ("dangling", "does not lead to a directory"),
        ("loop1", "does not lead to a directory"),
        ("afile", "is a file, not a directory"),
        ("/proc/probecut-eval", "cannot write"),
    ] {
        let o = probecut(
            &["eval", "bad.exr", "--lights", "4", "-q", "-o", out],
            dir.path(),
        );
        assert_eq!(code(&o), Some(2), "{out}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{out}: {}", stderr(&o));
        assert!(!stderr(&o).contains("decode"), "{out}: {}", stderr(&o));
    }
}

/// The messages the hostile round found poor say what is wrong (issue 31, "Messages").
#[test]
fn poor_messages_say_what_is_wrong() {
    let dir = common::tempdir::TempDir::new();
    copy_sun(dir.path(), &[1001]);
    std::fs::write(dir.path().join("empty.exr"), b"").unwrap();
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/render.png"),
        dir.path().join("picture.png"),
    )
    .unwrap();
    probecut::io::exr_out::write_exr(
        &dir.path().join("square.exr"),
        &probecut::probe::Probe::constant(16, 16, [1.0; 3]),
    )
    .unwrap();
    let cases: [(&[&str], &str); 9] = [
        (
            &["extract", "square.exr"],
            "give --mapping angular or --mapping mirrorball",
        ),
        (
            &["extract", "p.1001.exr", "--max-memory", "garbage"],
            "is not a size: write a number with an optional unit",
        ),
        (
            &[
                "extract",
                "p.1001.exr",
                "--max-memory",
                "99999999999999999999999G",
            ],
            "more memory than a 64-bit machine can address",
        ),
        (
            &["extract", "p.1001.exr", "--max-memory", "1"],
            "the memory budget of 1 byte;",
        ),
        (&["extract", "empty.exr"], "empty.exr: is empty (0 bytes)"),
        (
            &["extract", "picture.png"],
            "is a PNG image, not an HDR probe",
        ),
        (
            &["extract", "p.####.%04d.exr"],
            "two kinds of frame placeholder",
        ),
        (
            &["report", "t.json", "-o", "/dev/full"],
            "exists and is not a directory",
        ),
        (
            &["report", "t.json", "-o", "p.1001.exr"],
            "exists and is not a directory",
        ),
    ];
    let o = probecut(
        &[
            "extract",
            "p.1001.exr",
            "-n",
            "4",
            "--track",
            "-q",
            "-o",
            "t.json",
        ],
        dir.path(),
    );
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    for (args, says) in cases {
        // extract gets an output; report's cases name their own.
        let output: &[&str] = if args[0] == "extract" {
            &["-o", "x.json"]
        } else {
            &[]
        };
        let o = probecut(&[args, &["-q"], output].concat(), dir.path());
        assert_eq!(code(&o), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
        assert!(
            !stderr(&o).contains("frame 0 failed"),
            "{args:?}: {}",
            stderr(&o)
        );
    }
    // `report -o -` writes the JSON to stdout and makes no directory named "-".
    let o = probecut(&["report", "t.json", "-q", "-o", "-"], dir.path());
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
    assert_eq!(json["format"], "probecut.report/1");
    assert!(!dir.path().join("-").exists());
}

/// Four 4096×2048 frames on 4 threads under `ulimit -v 600000` (and 350000, 250000): the default budget admits
/// frames whose pixels then cannot be allocated beside the others (glibc's arenas and the
/// threads' stacks take address space the budget cannot see). Such a frame waits until it
/// can run alone and is cut then: exit 0, the bytes of an unlimited run (it failed with
/// "cannot allocate 96 MiB", exit 1; issue 31 item 2).
#[test]
fn frames_that_cannot_allocate_beside_others_run_alone() {
    let dir = common::tempdir::TempDir::new();
    let mut probe = probecut::probe::Probe::constant(4096, 2048, [1.0; 3]);
    for (i, p) in probe.rgb_mut().iter_mut().enumerate() {
        *p = [1.0 + (i % 13) as f32, 1.0 + (i % 7) as f32, 2.0];
    }
    let first = dir.path().join("b.1001.exr");
    probecut::io::exr_out::write_exr(&first, &probe).unwrap();
    for f in 1002..=1004 {
        std::fs::copy(&first, dir.path().join(format!("b.{f}.exr"))).unwrap();
    }
    let args = |out: &'static str| {
        [
            "extract",
            "b.####.exr",
            "--independent",
            "--threads",
            "4",
            "-n",
            "16",
            "-q",
            "-o",
            out,
        ]
    };
    let o = probecut(&args("free.json"), dir.path());
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    let read = |n: &str| std::fs::read(dir.path().join(n)).unwrap();
    // At 350000 and 250000 the four threads' malloc arenas (64 MiB of address space each)
    // left no room for one 96 MiB frame even alone, until the command line kept one arena
    // under a limit (`memory::fit_allocator_to_limits`).
    for (kib, out) in [
        (600_000, "limited.json"),
        (350_000, "tight.json"),
        (250_000, "tighter.json"),
    ] {
        let o = probecut_limited(kib, &args(out), dir.path());
        assert_eq!(code(&o), Some(0), "ulimit -v {kib}: {}", stderr(&o));
        assert!(read(out) == read("free.json"), "ulimit -v {kib}");
    }
}

/// Seeded fuzz of memory budgets and thread counts on the 24-frame sun sequence, per frame
/// and coherent: each run gives the bytes of an unlimited run, or refuses cleanly (a budget
/// too small for a frame fails it alone, with its message).
#[test]
fn seeded_fuzz_of_budgets_and_threads_gives_the_unlimited_bytes_or_refuses() {
    let dir = common::tempdir::TempDir::new();
    copy_sun(dir.path(), &(1001..=1024).collect::<Vec<_>>());
    let mut next = xorshift(0x9E37_79B9_7F4A_7C15);
    for mode in ["--independent", "--coherent"] {
        let base = ["extract", "p.####.exr", mode, "-n", "16", "-q", "-o"];
        let o = probecut(&[&base[..], &["free.json"]].concat(), dir.path());
        assert_eq!(code(&o), Some(0), "{}", stderr(&o));
        let free = std::fs::read(dir.path().join("free.json")).unwrap();
        for _ in 0..8 {
            // 1 KiB to 64 MiB, log-uniform; 1 to 9 threads.
            let budget = format!("{}K", 1u64 << (next() % 17));
            let threads = (1 + next() % 9).to_string();
            let args = [
                &base[..],
                &["fuzz.json", "--max-memory", &budget, "--threads", &threads],
            ]
            .concat();
            let o = probecut_bounded(&args, dir.path());
            let what = format!("{mode} --max-memory {budget} --threads {threads}");
            assert_clean(&o, &what);
            if code(&o) == Some(0) {
                let got = std::fs::read(dir.path().join("fuzz.json")).unwrap();
                assert!(got == free, "{what}: other bytes than the unlimited run");
            } else {
                assert!(
                    stderr(&o).contains("memory budget"),
                    "{what}: {}",
                    stderr(&o)
                );
            }
            let _ = std::fs::remove_file(dir.path().join("fuzz.json"));
        }
    }
}

/// A run in another PID namespace (another container, another farm node) never deletes a
/// fresh temporary of a writer here: its name carries this namespace's tag, which the other
/// run does not share, so the other run cannot judge it by its PID (it did, with
/// `kill(pid, 0)`, and deleted live writers' temporaries; issue 31 item 4). Needs
/// `unshare --pid --fork` (root, or user namespaces); said on stderr and skipped without.
#[cfg(target_os = "linux")]
#[test]
fn a_run_in_another_pid_namespace_keeps_this_ones_temporaries() {
    let unshare = std::process::Command::new("unshare")
        .args(["--pid", "--fork", "true"])
        .output();
    if !unshare.is_ok_and(|o| o.status.success()) {
        eprintln!("skipped: `unshare --pid --fork` is not available here");
        return;
    }
    let dir = common::tempdir::TempDir::new();
    copy_sun(dir.path(), &[1001]);
    // A writer of this namespace, alive here (this test); in the other namespace no
    // process has its PID, or another one does.
    let live = dir.path().join(format!(
        ".out.json.probecut-{}-{}-0.tmp",
        probecut::io::run_tag(),
        std::process::id()
    ));
    std::fs::write(&live, b"partial").unwrap();
    let o = std::process::Command::new("unshare")
        .args(["--pid", "--fork", env!("CARGO_BIN_EXE_probecut")])
        .args(["extract", "p.1001.exr", "-n", "4", "-q", "-o", "out.json"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    assert!(
        live.exists(),
        "the other namespace's run deleted a live temporary"
    );
    // Two writers from the two namespaces into one directory, at once: both outputs whole.
    let here = std::process::Command::new(env!("CARGO_BIN_EXE_probecut"))
        .args(["extract", "p.1001.exr", "-n", "64", "-q", "-o", "a.json"])
        .current_dir(dir.path())
        .spawn()
        .unwrap();
    let there = std::process::Command::new("unshare")
        .args(["--pid", "--fork", env!("CARGO_BIN_EXE_probecut")])
        .args(["extract", "p.1001.exr", "-n", "64", "-q", "-o", "b.json"])
        .current_dir(dir.path())
        .spawn()
        .unwrap();
    for (child, out) in [(here, "a.json"), (there, "b.json")] {
        let o = child.wait_with_output().unwrap();
        assert_eq!(code(&o), Some(0), "{out}");
        assert_eq!(
            LightsFile::load(&dir.path().join(out)).unwrap().frames[0]
                .lights
                .len(),
            64
        );
    }
}
