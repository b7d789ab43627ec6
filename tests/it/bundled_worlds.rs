//! Every bundled world in `worlds/` loads and validates.

use std::path::PathBuf;

#[test]
fn every_bundled_world_loads() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("worlds");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("worlds/ exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no world files in {}", dir.display());
    let mut failures = Vec::new();
    for file in &files {
        match natmo::world::load(file) {
            Ok(_) => eprintln!("ok: {}", file.display()),
            Err(e) => {
                eprintln!("FAILED: {e}");
                failures.push(e.to_string());
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} worlds rejected:\n{}",
        failures.len(),
        files.len(),
        failures.join("\n")
    );
}
