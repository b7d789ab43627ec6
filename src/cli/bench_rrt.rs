//! `natmo bench rrt`: natmo's `rrt_connect` on OMPL's 70-circle world and OMPL's own start/goal
//! queries, side by side in the same run with OMPL's RRTConnect (the C++ program
//! `benches/ompl/rrt_connect_circles.cpp`, built by `scripts/build-ompl-bench.sh`), with the
//! same bounds, range, validity predicate, repetitions and time limit. Only the planner's
//! `solve` is timed, on both sides; neither side simplifies its path unless
//! `--shortcut-rounds` asks natmo to.
//!
//! The problem, on both sides: the plane bounded by the circles' bounding box (OMPL's bounds
//! for this world); a point is valid when it is in the box and more than `eps` from every
//! circle; a segment is valid when its points all are, decided exactly (natmo: the shared
//! [`natmo::planner::Checker`]; OMPL: a closed-form segment–disk distance in a custom motion
//! validator). `eps` is the checker's `min_step`, handed to the OMPL program.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use clap::Args;
use serde_json::{Value, json};

use super::CliError;
use natmo::planner::rrt_connect::RrtConnect;
use natmo::planner::{Checker, Planner, Problem, Status, Termination};
use natmo::world::{AnyWorld, World};

/// Arguments of `natmo bench rrt`.
#[derive(Args, Debug)]
pub struct RrtBenchArgs {
    /// The OMPL program (`scripts/build-ompl-bench.sh` builds it into
    /// target/ompl/rrt_connect_circles); without it only natmo is measured.
    #[arg(long, value_name = "PATH")]
    pub ompl: Option<PathBuf>,
    /// Timed solves per query and planner.
    #[arg(long, default_value_t = 50)]
    pub reps: usize,
    /// Untimed solves per query and planner before the timed ones.
    #[arg(long, default_value_t = 3)]
    pub warmup: usize,
    /// The first N queries of the query file.
    #[arg(long, default_value_t = 10)]
    pub queries: usize,
    /// Base seed: repetition k of query i uses seed + 1000 i + k.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// RRT-Connect's range as a fraction of the box's diagonal (OMPL's default is 0.2 of the
    /// space's maximum extent, the same length).
    #[arg(long, default_value_t = 0.2)]
    pub range: f64,
    /// Shortcutting rounds on natmo's path (0: none, like OMPL's solve).
    #[arg(long, default_value_t = 0)]
    pub shortcut_rounds: usize,
    /// Time limit per solve, seconds (both planners).
    #[arg(long, visible_alias = "time", default_value_t = 5.0)]
    pub time_limit: f64,
    /// Folder with OMPL's circle_obstacles.txt and circle_queries.txt.
    #[arg(long, default_value = "benches/data/ompl")]
    pub data: PathBuf,
    /// The OMPL program's motion validator: `exact` (a closed-form segment–disk test, natmo's
    /// equivalent) or `discrete` (OMPL's default, states at a resolution of 0.002 of the
    /// extent, as in OMPL's own 2dcircles tests).
    #[arg(long, default_value = "exact", value_parser = ["exact", "discrete"])]
    pub ompl_motion: String,
    /// Print compact JSON.
    #[arg(long)]
    pub json: bool,
}

/// A disk from OMPL's circle file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disk {
    /// Centre x.
    pub x: f64,
    /// Centre y.
    pub y: f64,
    /// Radius.
    pub r: f64,
}

/// OMPL's circle file: two header lines, then `id x y r` rows.
pub fn read_disks(path: &Path) -> Result<Vec<Disk>, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::usage(format!("{}: cannot read: {e}", path.display())))?;
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate().skip(2) {
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.is_empty() {
            continue;
        }
        let nums: Option<Vec<f64>> = f.iter().skip(1).map(|s| s.parse().ok()).collect();
        match nums.as_deref() {
            Some(&[x, y, r]) if f.len() == 4 && r > 0.0 && x.is_finite() && y.is_finite() => {
                out.push(Disk { x, y, r })
            }
            _ => {
                return Err(CliError::usage(format!(
                    "{}: line {}: expected \"id x y r\" with r > 0",
                    path.display(),
                    n + 1
                )));
            }
        }
    }
    if out.is_empty() {
        return Err(CliError::usage(format!("{}: no circles", path.display())));
    }
    Ok(out)
}

/// A start and a goal.
pub type Query = ([f64; 2], [f64; 2]);

/// OMPL's query file: `i start: x y` then `i goal: x y`, per query.
pub fn read_queries(path: &Path) -> Result<Vec<Query>, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::usage(format!("{}: cannot read: {e}", path.display())))?;
    let rows: Vec<(usize, Vec<&str>)> = text
        .lines()
        .enumerate()
        .map(|(n, l)| (n + 1, l.split_whitespace().collect::<Vec<_>>()))
        .filter(|(_, f)| !f.is_empty())
        .collect();
    let point = |(n, f): &(usize, Vec<&str>), tag: &str| -> Result<[f64; 2], CliError> {
        match (
            f.len(),
            f.get(1),
            f.get(2).map(|s| s.parse::<f64>()),
            f.get(3).map(|s| s.parse::<f64>()),
        ) {
            (4, Some(t), Some(Ok(x)), Some(Ok(y)))
                if *t == tag && x.is_finite() && y.is_finite() =>
            {
                Ok([x, y])
            }
            _ => Err(CliError::usage(format!(
                "{}: line {n}: expected \"i {tag} x y\"",
                path.display()
            ))),
        }
    };
    let mut out = Vec::new();
    for pair in rows.chunks(2) {
        if pair.len() < 2 {
            return Err(CliError::usage(format!(
                "{}: line {}: a start without its goal",
                path.display(),
                pair[0].0
            )));
        }
        out.push((point(&pair[0], "start:")?, point(&pair[1], "goal:")?));
    }
    if out.is_empty() {
        return Err(CliError::usage(format!("{}: no queries", path.display())));
    }
    Ok(out)
}

/// The disks' bounding box (OMPL's bounds for its circle world).
pub fn bounds(disks: &[Disk]) -> ([f64; 2], [f64; 2]) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for d in disks {
        lo = [lo[0].min(d.x - d.r), lo[1].min(d.y - d.r)];
        hi = [hi[0].max(d.x + d.r), hi[1].max(d.y + d.r)];
    }
    (lo, hi)
}

/// natmo's world for OMPL's circles: the disks as ball obstacles, in a workspace disk about
/// the box's centre with twice its half-diagonal as radius, so that inside the box the
/// workspace is never the nearest boundary that matters (it is at least a half-diagonal
/// away): free space within the box is OMPL's.
pub fn world(disks: &[Disk], destination: [f64; 2], path: &Path) -> Result<World<2>, CliError> {
    let (lo, hi) = bounds(disks);
    let c = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    let half = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2)).sqrt() / 2.0;
    let mut text = format!(
        "name = \"ompl_circles_box\"\ndim = 2\ndestination = [{:?}, {:?}]\n[workspace]\nshape = \"ball\"\ncenter = [{:?}, {:?}]\nradius = {:?}\n",
        destination[0],
        destination[1],
        c[0],
        c[1],
        2.0 * half
    );
    for d in disks {
        text += &format!(
            "[[obstacles]]\nshape = \"ball\"\ncenter = [{:?}, {:?}]\nradius = {:?}\n",
            d.x, d.y, d.r
        );
    }
    match natmo::world::parse(&text, path)? {
        AnyWorld::D2(w) => Ok(w),
        AnyWorld::D3(_) => Err(CliError::usage(format!(
            "{}: not a planar world",
            path.display()
        ))),
    }
}

/// One timed solve.
#[derive(Clone, Debug)]
struct Run {
    query: usize,
    status: String,
    time_s: f64,
    length: f64,
}

/// Nearest-rank quantile of sorted values.
use natmo::stats::quantile_rank as quantile;

fn times_us(runs: &[&Run]) -> Value {
    let mut t: Vec<f64> = runs.iter().map(|r| r.time_s * 1e6).collect();
    t.sort_by(f64::total_cmp);
    let mean = t.iter().sum::<f64>() / t.len().max(1) as f64;
    json!({
        "median_us": quantile(&t, 0.5),
        "p95_us": quantile(&t, 0.95),
        "mean_us": mean,
        "min_us": t.first().copied().unwrap_or(f64::NAN),
        "max_us": t.last().copied().unwrap_or(f64::NAN),
    })
}

fn summary(runs: &[Run], queries: usize) -> Value {
    let all: Vec<&Run> = runs.iter().collect();
    let mut s = times_us(&all);
    let exact: Vec<&Run> = runs.iter().filter(|r| r.status == "exact").collect();
    let mut len: Vec<f64> = exact.iter().map(|r| r.length).collect();
    len.sort_by(f64::total_cmp);
    let mut statuses = serde_json::Map::new();
    for r in runs {
        let n = statuses.entry(r.status.clone()).or_insert(json!(0));
        *n = json!(n.as_u64().unwrap_or(0) + 1);
    }
    let per_query: Vec<Value> = (0..queries)
        .map(|q| {
            let rs: Vec<&Run> = runs.iter().filter(|r| r.query == q).collect();
            let mut v = times_us(&rs);
            v["query"] = json!(q);
            v["runs"] = json!(rs.len());
            v["exact"] = json!(rs.iter().filter(|r| r.status == "exact").count());
            v
        })
        .collect();
    s["runs"] = json!(runs.len());
    s["exact"] = json!(exact.len());
    s["statuses"] = Value::Object(statuses);
    s["path_length"] = json!({
        "median": quantile(&len, 0.5),
        "mean": len.iter().sum::<f64>() / len.len().max(1) as f64,
    });
    s["per_query"] = json!(per_query);
    s
}

fn natmo_runs(planner: &RrtConnect, p: &Problem<2>, query: usize, a: &RrtBenchArgs) -> Vec<Run> {
    let stop = Termination {
        time_s: a.time_limit,
        iterations: usize::MAX,
    };
    let base = a.seed + 1000 * query as u64;
    for j in 0..a.warmup {
        std::hint::black_box(planner.solve(p, stop, base + 500 + j as u64));
    }
    (0..a.reps)
        .map(|k| {
            let t0 = Instant::now();
            let plan = planner.solve(p, stop, base + k as u64);
            let time_s = t0.elapsed().as_secs_f64();
            Run {
                query,
                status: plan.status.name().to_string(),
                time_s,
                length: if plan.status == Status::Exact {
                    plan.length
                } else {
                    0.0
                },
            }
        })
        .collect()
}

/// Run the OMPL program on one query; its header line and its runs.
fn ompl_runs(
    bin: &Path,
    a: &RrtBenchArgs,
    query: usize,
    range: f64,
    eps: f64,
) -> Result<(Value, Vec<Run>), CliError> {
    let out = Command::new(bin)
        .arg(a.data.join("circle_obstacles.txt"))
        .arg(a.data.join("circle_queries.txt"))
        .args(["--query", &query.to_string()])
        .args(["--reps", &a.reps.to_string()])
        .args(["--warmup", &a.warmup.to_string()])
        .args(["--seed", &a.seed.to_string()])
        .args(["--range", &format!("{range:?}")])
        .args(["--eps", &format!("{eps:?}")])
        .args(["--time", &format!("{:?}", a.time_limit)])
        .args(["--motion", &a.ompl_motion])
        .output()
        .map_err(|e| CliError::usage(format!("--ompl {}: cannot run: {e}", bin.display())))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        return Err(CliError::usage(format!(
            "--ompl {}: exited with {}: {}",
            bin.display(),
            out.status,
            err.lines().next().unwrap_or("")
        )));
    }
    let bad = |what: &str| CliError::usage(format!("--ompl {}: {what}", bin.display()));
    let text = String::from_utf8_lossy(&out.stdout);
    let mut lines = text.lines();
    let header: Value = lines
        .next()
        .and_then(|l| serde_json::from_str::<Value>(l).ok())
        .and_then(|v| v.get("ompl").cloned())
        .ok_or_else(|| bad("no {\"ompl\": ...} header line"))?;
    let mut runs = Vec::new();
    for l in lines {
        let v: Value = serde_json::from_str(l).map_err(|_| bad("a line that is not JSON"))?;
        let (Some(status), Some(time_s), Some(length)) = (
            v["status"].as_str(),
            v["time_s"].as_f64(),
            v["length"].as_f64(),
        ) else {
            return Err(bad("a run without status, time_s or length"));
        };
        runs.push(Run {
            query,
            status: status.to_string(),
            time_s,
            length,
        });
    }
    if runs.len() != a.reps {
        return Err(bad(&format!("{} runs, expected {}", runs.len(), a.reps)));
    }
    Ok((header, runs))
}

/// Run `natmo bench rrt`.
pub fn run(a: RrtBenchArgs) -> Result<std::process::ExitCode, CliError> {
    if a.reps == 0 || a.queries == 0 {
        return Err(CliError::usage("--reps and --queries must be at least 1"));
    }
    if !(a.range > 0.0 && a.range.is_finite()) {
        return Err(CliError::usage("--range must be a positive fraction"));
    }
    if !(a.time_limit > 0.0 && a.time_limit.is_finite()) {
        return Err(CliError::usage("--time-limit must be positive seconds"));
    }
    let obstacles = a.data.join("circle_obstacles.txt");
    let disks = read_disks(&obstacles)?;
    let all_queries = read_queries(&a.data.join("circle_queries.txt"))?;
    if a.queries > all_queries.len() {
        return Err(CliError::usage(format!(
            "--queries {}: the query file has {}",
            a.queries,
            all_queries.len()
        )));
    }
    let queries = &all_queries[..a.queries];
    let w = world(&disks, queries[0].1, &obstacles)?;
    let (lo, hi) = bounds(&disks);
    let problem = |(s, g): Query| {
        let mut p = Problem::new(&w, s, g);
        p.lo = lo;
        p.hi = hi;
        p
    };
    let p0 = problem(queries[0]);
    let eps = Checker::new(&p0).min_step;
    let range = a.range * p0.extent();
    let planner = RrtConnect {
        range: a.range,
        shortcut_rounds: a.shortcut_rounds,
    };

    let mut natmo = Vec::new();
    let mut ompl = Vec::new();
    let mut header = Value::Null;
    for (i, &q) in queries.iter().enumerate() {
        let p = problem(q);
        // Alternate who goes first, so that neither always runs right after the other's
        // warm-up.
        let ours = || natmo_runs(&planner, &p, i, &a);
        if i % 2 == 0 {
            natmo.extend(ours());
        }
        if let Some(bin) = &a.ompl {
            let (h, runs) = ompl_runs(bin, &a, i, range, eps)?;
            header = h;
            ompl.extend(runs);
        }
        if i % 2 == 1 {
            natmo.extend(ours());
        }
    }

    let ns = summary(&natmo, queries.len());
    let (os, ratios) = if a.ompl.is_some() {
        let os = summary(&ompl, queries.len());
        let ratio =
            |k: &str| ns[k].as_f64().unwrap_or(f64::NAN) / os[k].as_f64().unwrap_or(f64::NAN);
        let ratios = json!({
            "median": ratio("median_us"),
            "p95": ratio("p95_us"),
            "mean": ratio("mean_us"),
        });
        let mut os = os;
        os["setup"] = header;
        (os, ratios)
    } else {
        (Value::Null, Value::Null)
    };
    let out = json!({
        "bench": "rrt",
        "machine": {"cpus": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)},
        "world": {
            "source": obstacles.display().to_string(),
            "circles": disks.len(),
            "bounds": {"lo": lo, "hi": hi},
        },
        "settings": {
            "queries": queries.len(),
            "reps": a.reps,
            "warmup": a.warmup,
            "seed": a.seed,
            "range": range,
            "range_fraction": a.range,
            "eps": eps,
            "time_limit_s": a.time_limit,
            "shortcut_rounds": a.shortcut_rounds,
            "timed": "solve only",
        },
        "natmo": ns,
        "ompl": os,
        "ratio_natmo_over_ompl": ratios,
    });
    if a.json {
        println!("{}", serde_json::to_string(&out).expect("json"));
    } else {
        println!("{}", serde_json::to_string_pretty(&out).expect("json"));
    }
    Ok(std::process::ExitCode::SUCCESS)
}
