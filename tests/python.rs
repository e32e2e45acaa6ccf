//! The Python package (python/): its pytest suite, run against this build's command line.
//!
//! Needs a Python where the package is installed, with pytest (`.ci/run` builds the wheel
//! with maturin and installs it into a fresh venv, then sets `PROBECUT_PYTHON`). Without
//! it the test says so on stderr and returns, unless `PROBECUT_EXTERNAL_TESTS=require`
//! (set by `.ci/run`), where a missing package fails it. `PROBECUT_BLENDER_PYTHON`, when
//! set, is passed on: the suite then also runs the package inside Blender's Python.
use std::path::Path;
use std::process::Command;

#[test]
fn the_python_package_gives_the_command_lines_results() {
    let required = std::env::var("PROBECUT_EXTERNAL_TESTS").is_ok_and(|v| v == "require");
    let python = std::env::var("PROBECUT_PYTHON").unwrap_or_else(|_| "python3".into());
    let installed = Command::new(&python)
        .args(["-c", "import probecut, pytest"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !installed {
        assert!(
            !required,
            "the probecut Python package and pytest are required (PROBECUT_EXTERNAL_TESTS=\
             require) but {python} cannot import them; `.ci/run` builds and installs them"
        );
        eprintln!("SKIPPED: {python} has no probecut package (`.ci/run` builds and installs it)");
        return;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let o = Command::new(&python)
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .arg(root.join("python/tests"))
        .env("PROBECUT_BIN", env!("CARGO_BIN_EXE_probecut"))
        .current_dir(root)
        .output()
        .expect("python runs");
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!out.contains(" skipped") || !required, "{out}");
    eprintln!("{out}");
}
