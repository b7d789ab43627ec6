//! `natmo arena`'s outputs in the formats researchers already use: its OMPL benchmark logs read
//! by OMPL's own `ompl_benchmark_statistics.py` (the pinned `ompl` package) into the
//! `benchmark.db` that Planner Arena plots, checked with Python's sqlite3; and its PNG plots.
//!
//! The interpreter is `$NATMO_PYTHON`, else `.venv/bin/python` of the repository, with
//! `tests/python/requirements.txt` installed (`./scripts/test-all.sh` creates the venv).
//! Without one the test fails: it never passes silently.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;
use std::time::Duration;

use crate::common::{Run, natmo, python, run};

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn py(args: &[&str], cwd: &Path, limit: Duration) -> Run {
    let mut c = Command::new(python());
    c.args(args)
        .current_dir(cwd)
        .env("PYTHONDONTWRITEBYTECODE", "1");
    run(c, format!("python {}", args.join(" ")), limit)
}

/// What a benchmark database holds, read by Python's sqlite3 as JSON.
const QUERY: &str = r#"
import json, sqlite3, sys
c = sqlite3.connect(sys.argv[1])
q = lambda s: [list(r) for r in c.execute(s)]
cols = [r[1] for r in c.execute("PRAGMA table_info(runs)")]
world = "runs.world" if "world" in cols else "NULL"
print(json.dumps({
    "experiments": q("SELECT name, runcount, timelimit, hostname, version FROM experiments ORDER BY id"),
    "planners": q("SELECT name, settings FROM plannerConfigs ORDER BY id"),
    "status": q("SELECT value, description FROM enums WHERE name = 'status' ORDER BY value"),
    "worlds": q("SELECT value, description FROM enums WHERE name = 'world' ORDER BY value"),
    "runs": q("SELECT e.name, p.name, runs.trial, runs.time, runs.solved, runs.status, "
              "runs.solution_length, " + world + " FROM runs "
              "JOIN experiments e ON e.id = runs.experimentid "
              "JOIN plannerConfigs p ON p.id = runs.plannerid"),
}))
"#;

fn query(db: &Path) -> serde_json::Value {
    let r = py(
        &["-c", QUERY, &db.display().to_string()],
        repo(),
        Duration::from_secs(60),
    );
    assert_eq!(r.code, Some(0), "reading {}\n{r}", db.display());
    serde_json::from_str(&r.stdout).unwrap_or_else(|e| panic!("{e}: {}", r.stdout))
}

/// `ompl_benchmark_statistics.py LOGS -d DB` from the pinned package.
fn statistics(dir: &Path, logs: &[&str], db: &str) {
    let mut args = vec!["-m", "ompl.ompl_benchmark_statistics"];
    args.extend_from_slice(logs);
    args.extend_from_slice(&["-d", db]);
    let r = py(&args, dir, Duration::from_secs(120));
    assert_eq!(r.code, Some(0), "ompl_benchmark_statistics.py\n{r}");
    assert!(dir.join(db).is_file(), "no {db}\n{r}");
}

/// The PNG's width and height, from its IHDR chunk, and its pixels (RGB).
fn png_pixels(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let f = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut dec = png::Decoder::new(std::io::BufReader::new(f))
        .read_info()
        .unwrap_or_else(|e| panic!("{}: not a PNG: {e}", path.display()));
    let mut buf = vec![0; dec.output_buffer_size().expect("buffer size")];
    let info = dec.next_frame(&mut buf).expect("a frame");
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    let px = buf[..info.buffer_size()]
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width, info.height, px)
}

const PLANNERS: [&str; 3] = ["navfn", "apf", "rrt_connect"];
const TRIALS: usize = 6;

#[test]
fn arena_ompl_logs_make_a_planner_arena_database() {
    let py_bin = python();
    let deps = py(
        &["-c", "import sqlite3, ompl.ompl_benchmark_statistics"],
        repo(),
        Duration::from_secs(60),
    );
    assert_eq!(
        deps.code,
        Some(0),
        "{} cannot import ompl (pinned in tests/python/requirements.txt): install it with \
         `{} -m pip install -r tests/python/requirements.txt`\n{deps}",
        py_bin.display(),
        py_bin.display()
    );

    let out = std::env::temp_dir().join(format!("natmo-arena-ompl-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    natmo([
        "arena",
        "--worlds",
        "worlds/me570.toml",
        "tests/data/worlds/gap.toml",
    ])
    .args(["--planners", &PLANNERS.join(",")])
    .args(["--trials", &TRIALS.to_string(), "--seed", "5", "--out"])
    .arg(&out)
    .cached()
    .limit(Duration::from_secs(600))
    .run()
    .expect(0);

    // results.csv: the reference for what the databases must hold.
    let csv = std::fs::read_to_string(out.join("results.csv")).expect("results.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).expect(n);
    // (world, planner, trial) → (time_s, solved, status)
    let mut expect: BTreeMap<(String, String, i64), (f64, bool, String)> = BTreeMap::new();
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        expect.insert(
            (
                f[col("world")].to_string(),
                f[col("planner")].to_string(),
                f[col("trial")].parse().unwrap(),
            ),
            (
                f[col("time_s")].parse().unwrap(),
                f[col("solved")] == "true",
                f[col("status")].to_string(),
            ),
        );
    }
    assert_eq!(expect.len(), 2 * PLANNERS.len() * TRIALS);
    let ompl_status = |s: &str| match s {
        "invalid_start" => 1,
        "invalid_goal" => 2,
        "timeout" => 4,
        "approximate" => 5,
        "exact" => 6,
        "infeasible" => 9,
        other => panic!("status {other}"),
    };

    // Every run in a database matches its row of results.csv: time (to the CSV's 7 digits),
    // solved, status; returns the run count per (experiment, planner).
    let check_runs = |db: &serde_json::Value, world_of: &dyn Fn(&serde_json::Value) -> String| {
        let mut counts: BTreeMap<(String, String), usize> = BTreeMap::new();
        let mut seen = 0;
        for r in db["runs"].as_array().expect("runs") {
            let exp = r[0].as_str().unwrap().to_string();
            let planner = r[1].as_str().unwrap().to_string();
            let trial = r[2].as_i64().expect("trial");
            let key = (world_of(r), planner.clone(), trial);
            let (t, solved, status) = expect
                .get(&key)
                .unwrap_or_else(|| panic!("{key:?} is not a row of results.csv"));
            let time = r[3].as_f64().expect("time");
            assert!(
                (time - t).abs() <= 1e-6 * t.abs() + 1e-12,
                "{key:?}: time {time} in the database, {t} in results.csv"
            );
            assert_eq!(r[4].as_i64(), Some(i64::from(*solved)), "{key:?} solved");
            assert_eq!(r[5].as_i64(), Some(ompl_status(status)), "{key:?} status");
            // A run without a path has no solution length (NULL), like OMPL's.
            if status == "exact" {
                assert!(r[6].as_f64().is_some_and(|l| l > 0.0), "{key:?} length");
            }
            *counts.entry((exp, planner)).or_default() += 1;
            seen += 1;
        }
        assert_eq!(seen, expect.len(), "every row once");
        counts
    };
    let check_common = |db: &serde_json::Value| {
        let names: Vec<&str> = db["planners"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p[0].as_str().unwrap())
            .collect();
        assert_eq!(
            names, PLANNERS,
            "one planner configuration per natmo planner"
        );
        let status: Vec<(i64, &str)> = db["status"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| (s[0].as_i64().unwrap(), s[1].as_str().unwrap()))
            .collect();
        assert!(status.contains(&(6, "Exact solution")), "{status:?}");
        assert!(status.contains(&(5, "Approximate solution")), "{status:?}");
    };

    // (1) One experiment per world: ompl/me570.log and ompl/gap.log.
    statistics(&out, &["ompl/me570.log", "ompl/gap.log"], "per_world.db");
    let db = query(&out.join("per_world.db"));
    check_common(&db);
    let exps: Vec<(&str, i64)> = db["experiments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| (e[0].as_str().unwrap(), e[1].as_i64().unwrap()))
        .collect();
    assert_eq!(exps, [("me570", TRIALS as i64), ("gap", TRIALS as i64)]);
    for e in db["experiments"].as_array().unwrap() {
        assert_eq!(e[2].as_f64(), Some(5.0), "time limit");
        assert!(e[4].as_str().unwrap().starts_with("natmo "), "version");
    }
    let counts = check_runs(&db, &|r| r[0].as_str().unwrap().to_string());
    for w in ["me570", "gap"] {
        for p in PLANNERS {
            assert_eq!(
                counts.get(&(w.to_string(), p.to_string())),
                Some(&TRIALS),
                "runs of {p} in {w}: {counts:?}"
            );
        }
    }

    // (2) The whole arena as one experiment: ompl.log, the world an enum run property.
    statistics(&out, &["ompl.log"], "benchmark.db");
    let db = query(&out.join("benchmark.db"));
    check_common(&db);
    assert_eq!(db["experiments"].as_array().unwrap().len(), 1);
    assert_eq!(db["experiments"][0][0], "natmo_arena");
    assert_eq!(db["experiments"][0][1].as_i64(), Some(2 * TRIALS as i64));
    let worlds: Vec<String> = db["worlds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w[1].as_str().unwrap().to_string())
        .collect();
    assert_eq!(worlds, ["me570", "gap"]);
    let counts = check_runs(&db, &|r| {
        worlds[r[7].as_i64().expect("world") as usize].clone()
    });
    for p in PLANNERS {
        assert_eq!(
            counts.get(&("natmo_arena".to_string(), p.to_string())),
            Some(&(2 * TRIALS)),
            "{counts:?}"
        );
    }

    // The plots: real PNGs, linked from the report, with each planner's colour drawn.
    let report = std::fs::read_to_string(out.join("report.md")).expect("report.md");
    let colours: [[u8; 3]; 3] = [[31, 119, 180], [255, 127, 14], [44, 160, 44]];
    for name in ["success.png", "time.png", "map-me570.png", "map-gap.png"] {
        assert!(
            report.contains(&format!("]({name})")),
            "report.md does not show {name}"
        );
        let (w, h, px) = png_pixels(&out.join(name));
        assert!(w >= 400 && h >= 300, "{name}: {w}×{h}");
        for c in colours {
            assert!(px.contains(&c), "{name}: no pixel of colour {c:?}");
        }
        let dark = px.iter().filter(|p| p.iter().all(|&v| v < 80)).count();
        assert!(dark > 500, "{name}: {dark} dark pixels: no axes or text?");
    }
    // A map shows the obstacles (filled grey) and the free space (white).
    let (_, _, px) = png_pixels(&out.join("map-gap.png"));
    let grey = px.iter().filter(|p| **p == [170, 170, 170]).count();
    let white = px.iter().filter(|p| **p == [255, 255, 255]).count();
    assert!(
        grey > 10_000 && white > 100_000,
        "grey {grey}, white {white}"
    );
    let _ = std::fs::remove_dir_all(&out);
}
