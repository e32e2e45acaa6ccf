//! The layout the code promises: no cycles between the library's top-level modules, so
//! each stage can be read (and changed) knowing only the stages below it.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The top-level modules each top-level module of src/ names through `crate::…`
/// (comments left out).
fn dependencies() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let lib = std::fs::read_to_string(src.join("lib.rs")).unwrap();
    let modules: BTreeSet<String> = lib
        .lines()
        .filter_map(|l| l.trim().strip_prefix("pub mod "))
        .map(|m| m.trim_end_matches(';').to_string())
        .collect();
    fn files(p: &Path, out: &mut Vec<std::path::PathBuf>) {
        if p.is_dir() {
            for e in std::fs::read_dir(p).unwrap().flatten() {
                files(&e.path(), out);
            }
        } else if p.is_file() && p.extension().is_some_and(|e| e == "rs") {
            out.push(p.to_path_buf());
        }
    }
    let mut deps = BTreeMap::new();
    for m in &modules {
        let mut paths = Vec::new();
        files(&src.join(m), &mut paths);
        files(&src.join(format!("{m}.rs")), &mut paths);
        let mut uses = BTreeSet::new();
        for p in paths {
            for line in std::fs::read_to_string(p).unwrap().lines() {
                if line.trim_start().starts_with("//") {
                    continue;
                }
                for (i, _) in line.match_indices("crate::") {
                    let name: String = line[i + 7..]
                        .chars()
                        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                        .collect();
                    if modules.contains(&name) && &name != m {
                        uses.insert(name);
                    }
                }
            }
        }
        deps.insert(m.clone(), uses);
    }
    deps
}

#[test]
fn top_level_modules_have_no_cycles() {
    let deps = dependencies();
    assert!(deps.len() > 10, "{deps:?}");
    // Depth-first search for a path back to where it started.
    fn back_to(
        deps: &BTreeMap<String, BTreeSet<String>>,
        from: &str,
        target: &str,
        path: &mut Vec<String>,
    ) -> bool {
        for next in &deps[from] {
            if next == target {
                path.push(next.clone());
                return true;
            }
            if path.contains(next) {
                continue;
            }
            path.push(next.clone());
            if back_to(deps, next, target, path) {
                return true;
            }
            path.pop();
        }
        false
    }
    for m in deps.keys() {
        let mut path = vec![m.clone()];
        assert!(
            !back_to(&deps, m, m, &mut path),
            "a cycle: {}",
            path.join(" → ")
        );
    }
    // The math modules stay below the stages that use them.
    for math in ["sphere", "light", "probe"] {
        for stage in ["io", "pipeline", "report", "picture"] {
            assert!(!deps[math].contains(stage), "{math} uses {stage}");
        }
    }
}
