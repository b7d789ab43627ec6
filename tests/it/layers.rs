//! The layers of `docs/architecture.md` hold: every `crate::` path in a module of the library
//! names a module of its own layer or a lower one, and the modules of one layer do not import
//! each other in a cycle. The table is read from `docs/architecture.md` itself (its rows
//! `| L | `a`, `b` | ... |` under "## Layers"), so the drawing and the test cannot drift.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use crate::common;

/// Layer number of each top-level module, from the table in `docs/architecture.md`.
fn layers() -> BTreeMap<String, usize> {
    let text = std::fs::read_to_string(common::root().join("docs/architecture.md")).unwrap();
    let section = text
        .split("\n## Layers")
        .nth(1)
        .expect("docs/architecture.md has a \"## Layers\" section");
    let section = section.split("\n## ").next().unwrap();
    let mut out = BTreeMap::new();
    for line in section.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() < 3 {
            continue;
        }
        let Ok(layer) = cells[1].parse::<usize>() else {
            continue;
        };
        for m in cells[2].split(',') {
            let m = m.trim().trim_matches('`');
            assert!(!m.is_empty(), "empty module name in: {line}");
            assert!(
                out.insert(m.to_string(), layer).is_none(),
                "{m} is in two layers"
            );
        }
    }
    assert!(out.len() > 5, "no layer table found under ## Layers");
    out
}

/// Drop comments (line and block) and string literals, so that paths in docs and messages
/// do not count as imports.
fn code_only(src: &str) -> String {
    let b = src.as_bytes();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
            i += 2;
            while i + 1 < b.len() && !(b[i] == b'*' && b[i + 1] == b'/') {
                i += 1;
            }
            i += 2;
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                if b[i] == b'\\' {
                    i += 1;
                }
                i += 1;
            }
            i += 1;
        } else if b[i] == b'\'' && b.get(i + 2) == Some(&b'\'') {
            // A char literal such as '"' (lifetimes have no closing quote two bytes on).
            i += 3;
        } else {
            out.push(b[i] as char);
            i += 1;
        }
    }
    out
}

/// `(module, file, imported module)` for every `crate::x` in the library's code.
fn imports(src: &Path) -> Vec<(String, String, String)> {
    let mut out = Vec::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            if p.extension().is_none_or(|x| x != "rs") {
                continue;
            }
            let rel = p
                .strip_prefix(src)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            let top = rel.split('/').next().unwrap().trim_end_matches(".rs");
            // The binary's command line is above every layer; lib.rs only declares modules.
            if matches!(top, "lib" | "main" | "cli") {
                continue;
            }
            let code = code_only(&std::fs::read_to_string(&p).unwrap());
            for (at, _) in code.match_indices("crate::") {
                let name: String = code[at + 7..]
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                if !name.is_empty() && name != top {
                    out.push((top.to_string(), rel.clone(), name));
                }
            }
        }
    }
    out
}

#[test]
fn every_module_imports_only_its_own_layer_or_lower_ones_without_cycles() {
    let layers = layers();
    let src = common::root().join("src");
    let mut modules: BTreeSet<String> = BTreeSet::new();
    for e in std::fs::read_dir(&src).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_stem().unwrap().to_string_lossy().to_string();
        if !matches!(name.as_str(), "lib" | "main" | "cli") {
            modules.insert(name);
        }
    }
    let unplaced: Vec<_> = modules
        .iter()
        .filter(|m| !layers.contains_key(*m))
        .collect();
    assert!(
        unplaced.is_empty(),
        "modules missing from the layer table of docs/architecture.md: {unplaced:?}"
    );
    let stale: Vec<_> = layers.keys().filter(|m| !modules.contains(*m)).collect();
    assert!(
        stale.is_empty(),
        "layer table names modules that do not exist: {stale:?}"
    );
    let mut upward = Vec::new();
    let mut same: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (from, file, to) in imports(&src) {
        let (Some(&lf), Some(&lt)) = (layers.get(&from), layers.get(&to)) else {
            continue;
        };
        if lt > lf {
            upward.push(format!(
                "src/{file}: {from} (layer {lf}) imports {to} (layer {lt})"
            ));
        } else if lt == lf {
            same.entry(from).or_default().insert(to);
        }
    }
    upward.sort();
    upward.dedup();
    assert!(
        upward.is_empty(),
        "imports of a higher layer:\n{}",
        upward.join("\n")
    );
    // No cycle among the modules of one layer (depth-first search for a back edge).
    fn visit(
        m: &str,
        g: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        path: &mut Vec<String>,
    ) {
        match state.get(m) {
            Some(2) => return,
            Some(1) => panic!("import cycle within a layer: {} -> {m}", path.join(" -> ")),
            _ => {}
        }
        state.insert(m.to_string(), 1);
        path.push(m.to_string());
        for n in g.get(m).into_iter().flatten() {
            visit(n, g, state, path);
        }
        path.pop();
        state.insert(m.to_string(), 2);
    }
    let mut state = BTreeMap::new();
    for m in same.keys() {
        visit(m, &same, &mut state, &mut Vec::new());
    }
}

/// The check reads what it is meant to: it finds a known import between layers, and paths in
/// strings and comments do not count (so it cannot pass by reading nothing).
#[test]
fn the_layer_check_sees_the_imports() {
    let found = imports(&common::root().join("src"));
    assert!(
        found.iter().any(|(f, _, t)| f == "certify" && t == "nav"),
        "certify's use of nav was not found"
    );
    assert!(code_only("let a = \"crate::x\"; // crate::y\n crate::z").contains("crate::z"));
    assert!(!code_only("let a = \"crate::x\"; // crate::y\n").contains("crate::"));
}
