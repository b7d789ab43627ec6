//! The arena: statistics, the metrics of a plan, and `natmo arena` as a user runs it
//! (report.md and results.csv with one row per planner and trial; navfn solves every trial
//! with zero contacts on certified worlds; apf's stall in front of the gap is in the report).

use std::path::Path;

use crate::common::natmo;

use natmo::arena::{median_iqr, smoothness, wilson};

#[test]
fn wilson_interval_and_quartiles() {
    // Wilson's interval of 0/20 and 20/20: (0, 0.161) and (0.839, 1).
    let (lo, hi) = wilson(0, 20);
    assert_eq!(lo, 0.0);
    assert!((hi - 0.1611).abs() < 1e-3, "{hi}");
    let (lo, hi) = wilson(20, 20);
    assert!((lo - 0.8389).abs() < 1e-3, "{lo}");
    assert!((hi - 1.0).abs() < 1e-12, "{hi}");
    // 7/10: (0.397, 0.892).
    let (lo, hi) = wilson(7, 10);
    assert!(
        (lo - 0.3968).abs() < 1e-3 && (hi - 0.8922).abs() < 1e-3,
        "{lo} {hi}"
    );
    let (m, a, b) = median_iqr(&[4.0, 1.0, 3.0, 2.0, f64::NAN]);
    assert_eq!((m, a, b), (2.5, 1.75, 3.25));
    assert!(median_iqr(&[]).0.is_nan());
}

#[test]
fn smoothness_is_zero_on_a_line_and_grows_with_the_turn() {
    assert_eq!(smoothness(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]), 0.0);
    // A right angle with unit segments: (2 (π/2) / 2)² = (π/2)².
    let s = smoothness(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]);
    assert!(
        (s - (std::f64::consts::FRAC_PI_2).powi(2)).abs() < 1e-12,
        "{s}"
    );
    let sharp = smoothness(&[[0.0, 0.0], [1.0, 0.0], [0.0, 0.1]]);
    assert!(sharp > s);
}

#[test]
fn natmo_arena_writes_its_report_and_rows() {
    let out = std::env::temp_dir().join(format!("natmo-arena-{}", std::process::id()));
    // Two worlds, 12 trials, seed 3, into `dir`.
    let arena = |dir: &Path| {
        natmo([
            "arena",
            "--worlds",
            "worlds/me570.toml",
            "tests/data/worlds/gap.toml",
        ])
        .args([
            "--trials", "12", "--seed", "3", "--a-max", "0.8", "--v-max", "0.9",
        ])
        // Rows are compared between runs: no trial may stop on a loaded machine's clock.
        .args(["--time-limit", "60"])
        .arg("--out")
        .arg(dir)
        .cached()
        .run()
        .expect(0)
    };
    arena(&out);
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(
        rows.len(),
        2 * 12 * natmo::planner::names::<2>().len(),
        "two worlds × 12 trials × every planner"
    );
    for r in &rows {
        assert_eq!(r.len(), header.len());
        if r[col("planner")] == "navfn" {
            assert_eq!(r[col("status")], "exact", "{r:?}");
            assert_eq!(r[col("contact")], "false", "{r:?}");
            assert!(r[col("min_clearance")].parse::<f64>().unwrap() > 0.0);
            // Its own executor, the law, on the same plant: arrives, never touches.
            assert_eq!(r[col("exec_reached")], "true", "{r:?}");
            assert_eq!(r[col("exec_contact")], "false", "{r:?}");
            assert!(r[col("exec_min_clearance")].parse::<f64>().unwrap() > 0.0);
        }
        // Every execution obeys the limits given on the command line.
        let u: f64 = r[col("max_u")].parse().unwrap();
        assert!(
            u.is_nan() || u <= 0.8 + 1e-9,
            "peak |u| {u} above --a-max 0.8: {r:?}"
        );
        if r[col("solved")] == "true" {
            assert_eq!(r[col("exec_reached")], "true", "{r:?}");
            assert!(r[col("exec_time_s")].parse::<f64>().unwrap() > 0.0);
            assert!(r[col("effort")].parse::<f64>().unwrap() > 0.0);
        }
        if r[col("solved")] == "true" {
            assert!(r[col("end_gap")].parse::<f64>().unwrap() <= 1e-2);
        }
    }
    // In the gap world the field stalls at least once; the report's gap table says so.
    let stalled = rows
        .iter()
        .filter(|r| r[col("world")] == "gap" && r[col("planner")] == "apf")
        .filter(|r| r[col("status")] == "approximate")
        .count();
    assert!(stalled > 0, "apf never stalled in front of the gap");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("### gap") && report.contains("| `navfn` | 12/12 |"),
        "{report}"
    );
    // The same seed, the same rows (planning times aside).
    arena(&out.join("again"));
    let csv2 = std::fs::read_to_string(out.join("again/results.csv")).unwrap();
    let strip = |s: &str| -> Vec<String> {
        s.lines()
            .map(|l| {
                let mut f: Vec<&str> = l.split(',').collect();
                f[col("time_s")] = "";
                f[col("first_command_s")] = "";
                f.join(",")
            })
            .collect()
    };
    assert_eq!(strip(&csv), strip(&csv2));
    // Bad flags: one line, exit 2.
    let err = natmo([
        "arena",
        "--worlds",
        "worlds/me570.toml",
        "--planners",
        "prm2",
    ])
    .error(2);
    assert!(err.contains("prm2"), "{err}");
    let _ = std::fs::remove_dir_all(&out);
}
