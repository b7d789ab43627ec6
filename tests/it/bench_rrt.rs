//! `natmo bench rrt` without the OMPL program (which CI does not build): a short run prints
//! one well-formed JSON document with plausible figures, on exactly the bundled world's disks;
//! bad input is a one-line error and exit 2.

use std::path::Path;

use crate::common::natmo;

#[test]
fn bench_rrt_prints_plausible_json_without_ompl() {
    let out = natmo(["bench", "rrt", "--reps", "4", "--queries", "3"])
        .args(["--warmup", "1", "--json"])
        .run();
    let v = out.json();
    assert_eq!(out.stdout.trim().lines().count(), 1, "--json is one line");
    assert_eq!(v["bench"], "rrt");
    assert_eq!(v["world"]["circles"], 70);
    // OMPL's bounds for its circle world: the disks' bounding box.
    let lo: Vec<f64> = serde_json::from_value(v["world"]["bounds"]["lo"].clone()).unwrap();
    let hi: Vec<f64> = serde_json::from_value(v["world"]["bounds"]["hi"].clone()).unwrap();
    assert_eq!(hi, vec![66.0, 62.0]);
    assert!(
        (lo[0] - 2.0).abs() < 1e-12 && (lo[1] + 4.6).abs() < 1e-12,
        "{lo:?}"
    );
    let s = &v["settings"];
    assert_eq!(s["reps"], 4);
    assert_eq!(s["queries"], 3);
    assert_eq!(s["shortcut_rounds"], 0);
    let diag = (64.0f64.powi(2) + 66.6f64.powi(2)).sqrt();
    assert!((s["range"].as_f64().unwrap() - 0.2 * diag).abs() < 1e-9);
    let n = &v["natmo"];
    assert_eq!(n["runs"], 12);
    assert_eq!(n["exact"], 12, "every query is solved: {n}");
    let (med, p95, mean) = (
        n["median_us"].as_f64().unwrap(),
        n["p95_us"].as_f64().unwrap(),
        n["mean_us"].as_f64().unwrap(),
    );
    assert!(med > 0.0 && med <= p95 && p95 <= n["max_us"].as_f64().unwrap());
    assert!(n["min_us"].as_f64().unwrap() <= med && mean > 0.0);
    // A path joins start and goal: at least their distance (query 1: 11.0 m apart), and no
    // more than a wander through the whole box several times over.
    let len = n["path_length"]["median"].as_f64().unwrap();
    assert!(len > 11.0 && len < 10.0 * diag, "{len}");
    let per = n["per_query"].as_array().unwrap();
    assert_eq!(per.len(), 3);
    for (i, q) in per.iter().enumerate() {
        assert_eq!(q["query"], i);
        assert_eq!(q["runs"], 4);
    }
    assert!(v["ompl"].is_null() && v["ratio_natmo_over_ompl"].is_null());
}

#[test]
fn the_bench_plans_on_the_bundled_worlds_disks() {
    // benches/data/ompl/circle_obstacles.txt and worlds/ompl_circles.toml are the same 70 disks.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text =
        std::fs::read_to_string(root.join("benches/data/ompl/circle_obstacles.txt")).unwrap();
    let disks: Vec<[f64; 3]> = text
        .lines()
        .skip(2)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let f: Vec<f64> = l
                .split_whitespace()
                .skip(1)
                .map(|x| x.parse().unwrap())
                .collect();
            [f[0], f[1], f[2]]
        })
        .collect();
    let w = match natmo::world::load(&root.join("worlds/ompl_circles.toml")).unwrap() {
        natmo::world::AnyWorld::D2(w) => w,
        natmo::world::AnyWorld::D3(_) => panic!("planar"),
    };
    assert_eq!(disks.len(), 70);
    assert_eq!(w.obstacles.len(), disks.len());
    for (o, d) in w.obstacles.iter().zip(&disks) {
        match o.implicit {
            natmo::geometry::Implicit::Ball { center, radius } => {
                assert_eq!([center[0], center[1], radius], *d, "{}", o.name)
            }
            _ => panic!("{} is a ball", o.name),
        }
    }
}

#[test]
fn bench_rrt_bad_input_is_one_line_and_exit_2() {
    for (args, needle) in [
        (vec!["--data", "no/such/folder"], "circle_obstacles.txt"),
        (vec!["--queries", "999"], "--queries 999"),
        (vec!["--reps", "0"], "--reps"),
        (vec!["--ompl", "no/such/program"], "--ompl"),
    ] {
        let err = natmo(["bench", "rrt"]).args(&args).error(2);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}
