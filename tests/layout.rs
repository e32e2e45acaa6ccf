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

/// A path from `start` back to itself through `deps` (depth first), if there is one.
fn cycle_through<K: Ord + Clone>(deps: &BTreeMap<K, BTreeSet<K>>, start: &K) -> Option<Vec<K>> {
    fn walk<K: Ord + Clone>(
        deps: &BTreeMap<K, BTreeSet<K>>,
        from: &K,
        start: &K,
        seen: &mut BTreeSet<K>,
        path: &mut Vec<K>,
    ) -> bool {
        for next in deps.get(from).into_iter().flatten() {
            path.push(next.clone());
            if next == start {
                return true;
            }
            if seen.insert(next.clone()) && walk(deps, next, start, seen, path) {
                return true;
            }
            path.pop();
        }
        false
    }
    let mut path = vec![start.clone()];
    walk(deps, start, start, &mut BTreeSet::new(), &mut path).then_some(path)
}

#[test]
fn top_level_modules_have_no_cycles() {
    let deps = dependencies();
    assert!(deps.len() > 10, "{deps:?}");
    for m in deps.keys() {
        if let Some(path) = cycle_through(&deps, m) {
            panic!("a cycle: {}", path.join(" → "));
        }
    }
    // The math modules stay below the stages that use them.
    for math in ["sphere", "light", "probe"] {
        for stage in ["io", "pipeline", "report", "picture"] {
            assert!(!deps[math].contains(stage), "{math} uses {stage}");
        }
    }
}

/// Each library file (its module path, e.g. `cut::coherent::tree`) and its text before its
/// tests, comment and attribute lines left out.
fn library_files() -> BTreeMap<Vec<String>, String> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    fn walk(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|e| e == "rs") {
                out.push(p);
            }
        }
    }
    let mut paths = Vec::new();
    walk(&src, &mut paths);
    let mut files = BTreeMap::new();
    for p in paths {
        let rel = p.strip_prefix(&src).unwrap().with_extension("");
        let mut module: Vec<String> = rel
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect();
        if module == ["main"] {
            continue;
        }
        if matches!(module.last().map(String::as_str), Some("mod" | "lib")) {
            module.pop();
        }
        let text = std::fs::read_to_string(&p).unwrap();
        let code = text.split("#[cfg(test)]").next().unwrap_or("");
        let code: Vec<&str> = code
            .lines()
            .filter(|l| !l.trim_start().starts_with("//") && !l.trim_start().starts_with("#["))
            .collect();
        files.insert(module, code.join("\n"));
    }
    files
}

/// The paths `base::a::b…` in `code` (base `crate`, `super`, `self` or a child module's
/// name), as their segments after the base.
fn paths_from<'a>(code: &'a str, base: &str) -> Vec<Vec<&'a str>> {
    let ident = |c: char| c.is_ascii_alphanumeric() || c == '_';
    let needle = format!("{base}::");
    let mut out = Vec::new();
    for (i, _) in code.match_indices(&needle) {
        if code[..i]
            .chars()
            .next_back()
            .is_some_and(|c| ident(c) || c == ':')
        {
            continue;
        }
        let rest = &code[i + needle.len()..];
        // A group, `base::{a, b::c}`, names each of its items.
        let items: Vec<&str> = match rest.strip_prefix('{') {
            Some(group) => {
                let close = group.find('}').unwrap_or(group.len());
                group[..close].split(',').map(str::trim).collect()
            }
            None => vec![rest],
        };
        for item in items {
            let mut segs = Vec::new();
            let mut r = item;
            loop {
                let end = r.find(|c: char| !ident(c)).unwrap_or(r.len());
                if end == 0 {
                    break;
                }
                segs.push(&r[..end]);
                match r[end..].strip_prefix("::") {
                    Some(next) => r = next,
                    None => break,
                }
            }
            out.push(segs);
        }
    }
    out
}

/// The library's files and, for each, the other files it names: a path resolves to the
/// longest module prefix that is a file (`super::frac::FracRegion` → `frac`; an item of a
/// parent, `super::Light`, → the parent's mod.rs); a mod.rs also names its children by
/// their bare names.
fn file_dependencies() -> BTreeMap<Vec<String>, BTreeSet<Vec<String>>> {
    let files = library_files();
    let resolve = |mut path: Vec<String>, segs: &[&str]| -> Option<Vec<String>> {
        let mut segs = segs;
        while let Some(rest) = segs.strip_prefix(&["super"]) {
            path.pop();
            segs = rest;
        }
        for s in segs {
            let mut next = path.clone();
            next.push(s.to_string());
            if !files.contains_key(&next) {
                break;
            }
            path = next;
        }
        files.contains_key(&path).then_some(path)
    };
    let mut deps = BTreeMap::new();
    for (module, code) in &files {
        let parent: Vec<String> = module[..module.len().saturating_sub(1)].to_vec();
        let mut uses = BTreeSet::new();
        let mut bases: Vec<(String, Vec<String>)> = vec![
            ("crate".into(), Vec::new()),
            ("super".into(), parent.clone()),
            ("self".into(), module.clone()),
        ];
        // A module root names its children bare (`mod tree;` then `tree::Taken`).
        for line in code.lines() {
            let l = line.trim_start();
            let l = l
                .strip_prefix("pub(crate) ")
                .or(l.strip_prefix("pub "))
                .unwrap_or(l);
            if let Some(child) = l.strip_prefix("mod ").and_then(|c| c.strip_suffix(';')) {
                let mut m = module.clone();
                m.push(child.to_string());
                bases.push((child.to_string(), m));
            }
        }
        for (base, at) in &bases {
            for segs in paths_from(code, base) {
                let target = if base == "crate" || base == "super" || base == "self" {
                    resolve(at.clone(), &segs)
                } else {
                    resolve(at.clone(), &segs).or_else(|| Some(at.clone()))
                };
                if let Some(t) = target.filter(|t| t != module) {
                    uses.insert(t);
                }
            }
        }
        deps.insert(module.clone(), uses);
    }
    deps
}

/// No two files of the library name each other, directly or through others (a module's
/// mod.rs holds its declarations and re-exports, and the items its files share live in
/// the file below them), and src/cut/ imports by name, not by glob.
#[test]
fn files_have_no_cycles_and_cut_has_no_globs() {
    let deps = file_dependencies();
    assert!(
        deps.len() > 40
            && deps.contains_key(&vec!["cut".to_string(), "coherent".into(), "tree".into()]),
        "{:?}",
        deps.keys().collect::<Vec<_>>()
    );
    let name = |m: &Vec<String>| m.join("::");
    for m in deps.keys() {
        if let Some(path) = cycle_through(&deps, m) {
            let names: Vec<String> = path.iter().map(name).collect();
            panic!("files in a cycle: {}", names.join(" → "));
        }
    }
    for (module, code) in library_files() {
        if module.first().map(String::as_str) == Some("cut") {
            assert!(!code.contains("::*;"), "{} imports by glob", name(&module));
        }
    }
}

/// The file-level check finds a cycle where there is one (so that it can fail).
#[test]
fn a_cycle_between_two_files_is_found() {
    let code_a = "use super::b::Thing;\n";
    let code_b = "pub struct Thing;\nfn f() -> super::a::Other { todo!() }\n";
    assert_eq!(paths_from(code_a, "super"), vec![vec!["b", "Thing"]]);
    assert_eq!(paths_from(code_b, "super"), vec![vec!["a", "Other"]]);
    // A group names each item; a path inside a longer name is not one: `my_super::x`.
    assert_eq!(
        paths_from("use super::{a, b::C};", "super"),
        vec![vec!["a"], vec!["b", "C"]]
    );
    assert!(paths_from("my_super::x", "super").is_empty());
    let graph = |edges: &[(&'static str, &'static str)]| {
        let mut g: BTreeMap<&str, BTreeSet<&str>> = BTreeMap::new();
        for &(a, b) in edges {
            g.entry(a).or_default().insert(b);
            g.entry(b).or_default();
        }
        g
    };
    assert_eq!(
        cycle_through(&graph(&[("a", "b"), ("b", "c"), ("c", "a")]), &"a"),
        Some(vec!["a", "b", "c", "a"])
    );
    assert_eq!(cycle_through(&graph(&[("a", "b"), ("b", "c")]), &"a"), None);
}
