//! A fresh clone has nothing beside it: no tracked file may reach outside the repository for
//! data or documents. This walks the source tree (not `target/` or virtual environments) and
//! fails on any reference to the development workspace's sibling folder.

use std::path::{Path, PathBuf};

/// The sibling folder's name, assembled so that this file does not match itself.
fn needle() -> String {
    format!("{}/{}", "..", "shared")
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        let name = e.file_name();
        let name = name.to_string_lossy();
        if p.is_dir() {
            if matches!(
                name.as_ref(),
                "target" | ".git" | ".venv" | "venv" | "node_modules" | "__pycache__" | "out"
            ) {
                continue;
            }
            walk(&p, out);
        } else {
            out.push(p);
        }
    }
}

#[test]
fn no_file_refers_outside_the_repository() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    walk(root, &mut files);
    assert!(files.len() > 50, "walked only {} files", files.len());
    let needle = needle();
    let mut hits = Vec::new();
    for f in &files {
        // Binary files (meshes, images) cannot cite anything.
        let Ok(text) = std::fs::read_to_string(f) else {
            continue;
        };
        for (i, line) in text.lines().enumerate() {
            if line.contains(&needle) {
                hits.push(format!(
                    "{}:{}: {}",
                    f.strip_prefix(root).unwrap_or(f).display(),
                    i + 1,
                    line.trim()
                ));
            }
        }
    }
    assert!(
        hits.is_empty(),
        "files that refer to {needle}, which a clone does not have:\n{}",
        hits.join("\n")
    );
}
