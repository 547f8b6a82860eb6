//! The module layers of docs/design.md hold: the top-level modules of src/ import each other
//! without a cycle, and the lower layers never reach up (control knows no scene, run or inspect;
//! reference knows no scene; the multibody core knows nothing above it).
//!
//! An import is any `crate::<module>` path in code (comments and doc comments are skipped), or a
//! `super::` chain that climbs to the crate root and down into another module.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Top-level module → the top-level modules its code names.
fn imports() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut files = Vec::new();
    collect(&src, &mut files);
    for file in files {
        let rel = file.strip_prefix(&src).unwrap();
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let module = first.trim_end_matches(".rs").to_string();
        if module == "lib" || module == "bin" {
            continue;
        }
        let text = std::fs::read_to_string(&file).unwrap();
        // The `super::` chain that climbs from this file to the crate root: `super::` in src/x.rs
        // or src/x/mod.rs, `super::super::` in src/x/y.rs, and so on.
        let depth = rel.components().count() - usize::from(rel.ends_with("mod.rs"));
        let to_root = "super::".repeat(depth);
        let deps = graph.entry(module.clone()).or_default();
        for line in text.lines() {
            let code = line.trim_start();
            if code.starts_with("//") {
                continue;
            }
            let code = code.split("//").next().unwrap_or("");
            for root in ["crate::", to_root.as_str()] {
                let mut rest = code;
                while let Some(at) = rest.find(root) {
                    let before = &rest[..at];
                    rest = &rest[at + root.len()..];
                    // A longer chain of `super::` is not this file's way to the root.
                    if root.starts_with("super") && before.ends_with("super::") {
                        continue;
                    }
                    let name: String = rest
                        .chars()
                        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                        .collect();
                    if !name.is_empty() && name != module && name != "super" {
                        deps.insert(name);
                    }
                }
            }
        }
    }
    graph
}

fn collect(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            collect(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// A cycle through `start`, if there is one (depth-first search).
fn cycle_from(
    graph: &BTreeMap<String, BTreeSet<String>>,
    start: &str,
    node: &str,
    path: &mut Vec<String>,
    seen: &mut BTreeSet<String>,
) -> Option<Vec<String>> {
    for next in graph.get(node).into_iter().flatten() {
        if next == start {
            let mut cycle = path.clone();
            cycle.push(start.to_string());
            return Some(cycle);
        }
        if seen.insert(next.clone()) {
            path.push(next.clone());
            if let Some(c) = cycle_from(graph, start, next, path, seen) {
                return Some(c);
            }
            path.pop();
        }
    }
    None
}

#[test]
fn top_level_modules_import_each_other_without_cycles() {
    let graph = imports();
    assert!(graph.len() > 10, "only {} modules found", graph.len());
    let mut cycles = Vec::new();
    for start in graph.keys() {
        let mut path = vec![start.clone()];
        if let Some(c) = cycle_from(&graph, start, start, &mut path, &mut BTreeSet::new()) {
            cycles.push(c.join(" → "));
        }
    }
    assert!(cycles.is_empty(), "import cycles:\n{}", cycles.join("\n"));
}

#[test]
fn lower_layers_do_not_reach_up() {
    let graph = imports();
    let forbidden: [(&str, &[&str]); 11] = [
        (
            "control",
            &["scene", "run", "inspect", "assemble", "batch", "report"],
        ),
        ("reference", &["scene", "run", "assemble", "control"]),
        (
            "multibody",
            &["kinematics", "dynamics", "task", "robot", "analytic"],
        ),
        ("kinematics", &["dynamics", "task", "analytic", "control"]),
        ("plant", &["scene", "run", "assemble", "control"]),
        ("stability", &["report", "cli"]),
        // The linearised loop sits above assemble, run, lti and dynamics, below the commands
        // and the stability maps.
        (
            "linearize",
            &[
                "cli",
                "report",
                "stability",
                "sweep",
                "batch",
                "compare",
                "inspect",
            ],
        ),
        ("run", &["linearize"]),
        ("assemble", &["linearize"]),
        ("lti", &["linearize"]),
        ("dynamics", &["linearize"]),
    ];
    let mut wrong = Vec::new();
    for (module, above) in forbidden {
        let deps = graph.get(module).cloned().unwrap_or_default();
        for up in above {
            if deps.contains(*up) {
                wrong.push(format!("{module} imports {up}"));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}
