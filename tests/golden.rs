//! Golden lights files: the shipped sunrise probe at 16 and 64 lights with both splits
//! (per-frame), and the sun fixture cut coherently with both splits, compared byte for byte
//! with `tests/golden/`. A change that moves any light by one bit fails here; when the
//! change is meant, regenerate them with `PROBECUT_BLESS=1 cargo test --test golden` and
//! say in the commit why the lights moved.

mod common;

use common::{probecut_in, repo};

/// (golden file, extract's arguments).
const CASES: [(&str, &[&str]); 6] = [
    (
        "sunrise_16_median.json",
        &[
            "sequences/probes/sunrise.exr",
            "-n",
            "16",
            "--split",
            "median",
        ],
    ),
    (
        "sunrise_16_variance.json",
        &[
            "sequences/probes/sunrise.exr",
            "-n",
            "16",
            "--split",
            "variance",
        ],
    ),
    (
        "sunrise_64_median.json",
        &[
            "sequences/probes/sunrise.exr",
            "-n",
            "64",
            "--split",
            "median",
        ],
    ),
    (
        "sunrise_64_variance.json",
        &[
            "sequences/probes/sunrise.exr",
            "-n",
            "64",
            "--split",
            "variance",
        ],
    ),
    (
        "sun_coherent_median.json",
        &[
            "sequences/sun/sun.####.exr",
            "-n",
            "16",
            "--coherent",
            "--split",
            "median",
        ],
    ),
    (
        "sun_coherent_variance.json",
        &[
            "sequences/sun/sun.####.exr",
            "-n",
            "16",
            "--coherent",
            "--split",
            "variance",
        ],
    ),
];

#[test]
fn lights_files_are_the_golden_bytes() {
    let bless = std::env::var_os("PROBECUT_BLESS").is_some();
    let mut differ = Vec::new();
    for (name, args) in CASES {
        let o = probecut_in(
            &[&["extract"][..], args, &["-q", "-o", "-"]].concat(),
            repo(),
        );
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let path = repo().join("tests/golden").join(name);
        if bless {
            std::fs::write(&path, &o.stdout).expect("the golden file writes");
            continue;
        }
        let golden = std::fs::read(&path).unwrap_or_default();
        if golden != o.stdout {
            differ.push(name);
        }
    }
    assert!(
        differ.is_empty(),
        "these lights files are not their golden bytes: {differ:?} (if the change is meant, \
         PROBECUT_BLESS=1 cargo test --test golden, and say why in the commit)"
    );
}
