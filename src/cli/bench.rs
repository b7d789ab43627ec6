//! `natmo bench ...`: measurements that print JSON.
//!
//! - `natmo bench eval [WORLD...]`: nanoseconds per `φ, ∇φ` evaluation for each world
//!   (median over batches), with the tuned `k` and `λ`.
//! - `natmo bench form`: the experiment behind the `conditioned` form — a random disk
//!   world, its certified `k`, and the median `|∇φ|` of both forms over free space.
//! - `natmo bench bus`: the service over Zenoh beside a raw Zenoh echo ([`super::bench_bus`]).
//! - `natmo bench rrt`: `rrt_connect` beside OMPL's RRTConnect ([`super::bench_rrt`]).
//! - `natmo bench prove`: census tuning and interval proof side by side on the bundled worlds
//!   and random disk worlds of 10, 20 and 40 disks ([`natmo::certify::prove`]).
//! - `natmo bench stress`: the star-world stress suite ([`natmo::certify::stress`]), each
//!   world certified with compact switches, the paper's analytic ones, or both side by side.

use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, Subcommand};
use serde_json::{Value, json};

use super::{CliError, TuneArgs, load_world};
use natmo::certify::{self, Tuned};
use natmo::nav::NavigationFunction;
use natmo::world::{AnyWorld, World};

/// Arguments of `natmo bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Which measurement.
    #[command(subcommand)]
    pub what: BenchCommand,
}

/// The measurements.
#[derive(Subcommand, Debug)]
pub enum BenchCommand {
    /// Time φ and ∇φ in worlds (default: every world in worlds/).
    Eval {
        /// World files or folders of them (`*.toml`, sorted), in any mix.
        worlds: Vec<std::path::PathBuf>,
        /// Census and tuning settings.
        #[command(flatten)]
        tune: TuneArgs,
    },
    /// The service over Zenoh, side by side with a raw Zenoh echo: round trip, throughput,
    /// a 1000-request batch, memory and start-up.
    Bus(super::bench_bus::BusBenchArgs),
    /// A soak: 16 clients of mixed keys against a `natmo serve` for 10 minutes; every reply
    /// checked (no lost or mismatched reply), p99 latency and resident memory every 10 s.
    Soak(super::bench_soak::SoakArgs),
    /// rrt_connect on OMPL's 70-circle world and queries, side by side with OMPL's RRTConnect
    /// (the program scripts/build-ompl-bench.sh builds): solve times, successes, path lengths.
    Rrt(super::bench_rrt::RrtBenchArgs),
    /// The star-world stress suite: certify every world (and simulate random starts in the
    /// certified ones) with compact switches, the paper's analytic switches, or both.
    Stress(StressArgs),
    /// The proved certificate: tune each world by the census, then prove it with interval
    /// arithmetic; times of both side by side, boxes per second, and how the proof grows with
    /// the number of disks.
    Prove {
        /// World files or folders of them, in any mix (default: the bundled sphere worlds
        /// and the model worlds of the bundled star worlds).
        worlds: Vec<std::path::PathBuf>,
        /// Random disk worlds of these sizes (radius-10 disk, clearance 0.3).
        #[arg(long, value_delimiter = ',', default_value = "10,20,40")]
        disks: Vec<usize>,
        /// Random worlds per size.
        #[arg(long, default_value_t = 3)]
        seeds: u64,
        /// Census and tuning settings.
        #[command(flatten)]
        tune: TuneArgs,
    },
    /// Random disk world: certified k and the gradients of both forms.
    Form {
        /// Number of disk obstacles.
        #[arg(long, default_value_t = 14)]
        obstacles: usize,
        /// Seed of the world generator.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Census and tuning settings.
        #[command(flatten)]
        tune: TuneArgs,
    },
}

/// Arguments of `natmo bench stress`.
#[derive(Args, Debug)]
pub struct StressArgs {
    /// Planar worlds (the first N of the suite's 200).
    #[arg(long, default_value_t = natmo::certify::stress::PLANAR)]
    pub planar: usize,
    /// Spatial worlds (the first N of the suite's 50).
    #[arg(long, default_value_t = natmo::certify::stress::SPATIAL)]
    pub spatial: usize,
    /// Start at this index of each list (with --planar/--spatial as the end).
    #[arg(long, default_value_t = 0)]
    pub from: usize,
    /// Which transforms: compact, normalized, analytic, a comma-separated list of them, both
    /// (compact and analytic) or all three.
    #[arg(long, default_value = "compact")]
    pub transform: String,
    /// Simulated runs from random starts in each certified world.
    #[arg(long, visible_alias = "runs", default_value_t = 50)]
    pub starts: usize,
    /// Worlds certified at a time (1 keeps each world's check time free of the others').
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// The folder with spiky_cube.obj for the spatial worlds' meshes.
    #[arg(long, default_value = "worlds/meshes")]
    pub mesh_dir: std::path::PathBuf,
    /// Also write every world as a world file into this folder (`natmo check DIR/NAME.toml`
    /// reproduces it).
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// Census and tuning settings.
    #[command(flatten)]
    pub tune: TuneArgs,
}

fn write_world(dir: Option<&std::path::Path>, name: &str, toml: String) -> Result<(), CliError> {
    if let Some(d) = dir {
        std::fs::create_dir_all(d)
            .and_then(|_| std::fs::write(d.join(format!("{name}.toml")), toml))
            .map_err(|e| CliError::usage(format!("{}: cannot write: {e}", d.display())))?;
    }
    Ok(())
}

fn stress(a: &StressArgs) -> Result<Value, CliError> {
    use natmo::certify::stress;
    use natmo::nav::Transform;
    let transforms: Vec<Transform> = match a.transform.as_str() {
        "both" => vec![Transform::Compact, Transform::Analytic],
        "all" => vec![
            Transform::Compact,
            Transform::Normalized,
            Transform::Analytic,
        ],
        list => list
            .split(',')
            .map(|t| {
                Transform::from_name(t.trim()).ok_or_else(|| {
                    CliError::usage(format!(
                        "--transform {t}: must be compact, normalized, analytic (or a comma-separated list of them), both or all"
                    ))
                })
            })
            .collect::<Result<_, _>>()?,
    };
    if a.planar > stress::PLANAR || a.spatial > stress::SPATIAL {
        return Err(CliError::usage(format!(
            "--planar at most {}, --spatial at most {}",
            stress::PLANAR,
            stress::SPATIAL
        )));
    }
    let mesh_dir = a
        .mesh_dir
        .join("spiky_cube.obj")
        .is_file()
        .then_some(a.mesh_dir.as_path());
    let o2 = a.tune.options(2)?;
    let o3 = a.tune.options(3)?;
    let total =
        (a.planar.saturating_sub(a.from) + a.spatial.saturating_sub(a.from)) * transforms.len();
    let pb = super::progress_bar(
        total,
        "stress {bar:30} {pos}/{len} worlds [{elapsed}, eta {eta}] {msg}",
    );
    let t0 = Instant::now();
    let mut planar = Vec::new();
    for i in a.from.min(a.planar)..a.planar {
        let b = stress::planar(i).map_err(|e| CliError::usage(format!("stress world {i}: {e}")))?;
        let w = b
            .build()
            .map_err(|e| CliError::usage(format!("stress world {i}: {e}")))?;
        write_world(a.out.as_deref(), &w.name, b.to_toml())?;
        planar.extend(transforms.iter().map(|&t| (w.clone(), t)));
    }
    if let (Some(out), Some(md), true) = (a.out.as_deref(), mesh_dir, a.spatial > 0) {
        // The spatial worlds name their mesh beside them.
        std::fs::create_dir_all(out)
            .and_then(|_| std::fs::copy(md.join("spiky_cube.obj"), out.join("spiky_cube.obj")))
            .map_err(|e| CliError::usage(format!("{}: cannot write: {e}", out.display())))?;
    }
    let mut spatial = Vec::new();
    for i in a.from.min(a.spatial)..a.spatial {
        let b = stress::spatial(i, mesh_dir)
            .map_err(|e| CliError::usage(format!("stress world {i}: {e}")))?;
        let w = b
            .build()
            .map_err(|e| CliError::usage(format!("stress world {i}: {e}")))?;
        write_world(a.out.as_deref(), &w.name, b.to_toml())?;
        spatial.extend(transforms.iter().map(|&t| (w.clone(), t)));
    }
    // `--jobs` worlds at a time; each world's own parallel work runs in the same pool.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.jobs.max(1))
        .build()
        .map_err(|e| CliError::usage(format!("--jobs {}: {e}", a.jobs)))?;
    let one = |name: &str, t: Transform| pb.set_message(format!("{name} ({})", t.name()));
    // A line per world as it finishes, above the bar (or on stderr when there is none, as in
    // a CI log), so that a long run shows its results before its JSON.
    let done = |r: &natmo::certify::stress::Row| {
        let line = format!(
            "{} ({}): {} in {:.2} s{}",
            r.name,
            r.transform.name(),
            if r.certified {
                format!("certified, k = {}", r.k)
            } else {
                format!("not certified: {}", r.reason)
            },
            r.check_s,
            if r.runs > 0 {
                format!(
                    ", {}/{} runs reached, {} contacts",
                    r.reached, r.runs, r.contacts
                )
            } else {
                String::new()
            }
        );
        if pb.is_hidden() {
            note!("{line}");
        } else {
            pb.println(line);
        }
        pb.inc(1);
    };
    let rows: Vec<natmo::certify::stress::Row> = pool.install(|| {
        use rayon::prelude::*;
        let mut rows: Vec<_> = planar
            .par_iter()
            .with_max_len(1)
            .map(|(w, t)| {
                one(&w.name, *t);
                let r = stress::run(w, Some(*t), &o2, a.starts);
                done(&r);
                r
            })
            .collect();
        rows.extend(
            spatial
                .par_iter()
                .with_max_len(1)
                .map(|(w, t)| {
                    one(&w.name, *t);
                    let r = stress::run(w, Some(*t), &o3, a.starts);
                    done(&r);
                    r
                })
                .collect::<Vec<_>>(),
        );
        rows
    });
    pb.finish_and_clear();
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
    };
    let mut summary = Vec::new();
    for &t in &transforms {
        for dim in [2usize, 3] {
            let r: Vec<&natmo::certify::stress::Row> = rows
                .iter()
                .filter(|r| r.transform == t && r.dim == dim)
                .collect();
            if r.is_empty() {
                continue;
            }
            let times: Vec<f64> = r.iter().map(|r| r.check_s).collect();
            let certified = r.iter().filter(|r| r.certified).count();
            let line = json!({
                "transform": t.name(),
                "dim": dim,
                "worlds": r.len(),
                "certified": certified,
                "certified_fraction": certified as f64 / r.len() as f64,
                "check_s_median": median(times.clone()),
                "check_s_max": times.iter().copied().fold(0.0, f64::max),
                "k_median": median(r.iter().map(|r| r.k).collect()),
                "lambda_median": median(r.iter().filter(|r| r.certified).filter_map(|r| r.lambda).collect()),
                "runs": r.iter().map(|r| r.runs).sum::<usize>(),
                "reached": r.iter().map(|r| r.reached).sum::<usize>(),
                "contacts": r.iter().map(|r| r.contacts).sum::<usize>(),
                "min_det_median": median(r.iter().map(|r| r.min_det).filter(|d| d.is_finite()).collect()),
            });
            note!(
                "{:>8} {dim}-D: {certified}/{} certified, check median {:.2} s (max {:.2} s), runs reached {}/{}, contacts {}",
                t.name(),
                r.len(),
                line["check_s_median"].as_f64().unwrap_or(f64::NAN),
                line["check_s_max"].as_f64().unwrap_or(f64::NAN),
                line["reached"],
                line["runs"],
                line["contacts"]
            );
            summary.push(line);
        }
    }
    Ok(json!({
        "bench": "stress",
        "wall_s": t0.elapsed().as_secs_f64(),
        "summary": summary,
        "worlds": rows,
    }))
}

fn time_eval<const D: usize>(t: &Tuned<D>, w: &World<D>) -> Value {
    let pts = natmo::sim::random_free_starts(w, &t.nav, t.region.lo, t.region.hi, 256, 3, 0.0);
    let mut batches = Vec::new();
    let mut sink = 0.0;
    for _ in 0..31 {
        let t0 = Instant::now();
        let n = 20_000;
        for i in 0..n {
            let (p, g) = t.nav.gradient(&pts[i % pts.len()]);
            sink += p + g[0];
        }
        batches.push(t0.elapsed().as_secs_f64() * 1e9 / n as f64);
    }
    std::hint::black_box(sink);
    batches.sort_by(f64::total_cmp);
    json!({
        "world": w.name,
        "dim": D,
        "obstacles": w.obstacles.len(),
        "kind": if w.is_sphere_world() { "sphere_world" } else { "star_world" },
        "form": t.nav.form().name(),
        "k": t.nav.k(),
        "lambda": t.nav.lambda(),
        "phi_and_grad_ns": {"median": batches[15], "min": batches[0], "max": batches[30]},
    })
}

fn eval_world<const D: usize>(w: &World<D>, tune: &TuneArgs) -> Result<Value, CliError> {
    let t = certify::tune(w, &tune.options(D)?, &mut |_| {});
    Ok(time_eval(&t, w))
}

/// Run `natmo bench`.
pub fn run(a: BenchArgs) -> Result<ExitCode, CliError> {
    let out = match a.what {
        BenchCommand::Bus(b) => return super::bench_bus::run(b),
        BenchCommand::Soak(b) => return super::bench_soak::run(b),
        BenchCommand::Rrt(b) => return super::bench_rrt::run(b),
        BenchCommand::Eval { worlds, tune } => {
            let rows = world_rows(worlds, |w| eval_world(w, &tune), |w| eval_world(w, &tune))?;
            json!({"bench": "eval", "worlds": rows})
        }
        BenchCommand::Stress(s) => stress(&s)?,
        BenchCommand::Prove {
            worlds,
            disks,
            seeds,
            tune,
        } => prove_bench(worlds, &disks, seeds, &tune)?,
        BenchCommand::Form {
            obstacles,
            seed,
            tune,
        } => form_experiment(obstacles, seed, &tune)?,
    };
    println!("{}", serde_json::to_string_pretty(&out).expect("json"));
    Ok(ExitCode::SUCCESS)
}

/// One row per world file (the given ones, else every world in `worlds/`), planar worlds
/// through `row2`, spatial ones through `row3`.
fn world_rows(
    worlds: Vec<std::path::PathBuf>,
    row2: impl Fn(&World<2>) -> Result<Value, CliError>,
    row3: impl Fn(&World<3>) -> Result<Value, CliError>,
) -> Result<Vec<Value>, CliError> {
    let files = if worlds.is_empty() {
        super::world_files(std::path::Path::new("worlds"))?
    } else {
        super::world_paths(&worlds, "WORLDS")?
    };
    let mut rows = Vec::new();
    for f in files {
        rows.push(match load_world(&f)? {
            AnyWorld::D2(w) => row2(&w)?,
            AnyWorld::D3(w) => row3(&w)?,
        });
    }
    Ok(rows)
}

/// One world of `natmo bench prove`: the census's tuning and the proof, timed.
fn prove_row<const D: usize>(w: &World<D>, tune: &TuneArgs) -> Result<Value, CliError> {
    let t0 = Instant::now();
    let t = certify::tune(w, &tune.options(D)?.sampled(), &mut |_| {});
    let tune_s = t0.elapsed().as_secs_f64();
    let p = natmo::certify::prove::prove(
        &t.nav,
        &natmo::certify::prove::ProofOptions::default(),
        &|_, _| {},
    );
    note!(
        "{}: {} obstacles, k = {}, census tuning {:.2} s, proof {:.2} s ({} boxes, {:.0}/s): {}",
        w.name,
        w.obstacles.len(),
        t.nav.k(),
        tune_s,
        p.elapsed_s,
        p.boxes,
        p.boxes_per_s,
        if p.proved() {
            "proved".to_string()
        } else if p.violations.is_empty() {
            format!("{} proved", p.subject)
        } else {
            p.violations.join("; ")
        }
    );
    Ok(json!({
        "world": w.name,
        "dim": D,
        "obstacles": w.obstacles.len(),
        "census_certified": t.certified(),
        "k": t.nav.k(),
        "census_tuning_s": tune_s,
        "subject": p.subject,
        "proved": p.proved(),
        "violations": p.violations,
        "proof_s": p.elapsed_s,
        "boxes": p.boxes,
        "boxes_per_s": p.boxes_per_s,
        "max_depth": p.max_depth,
        "critical_points_by_index": p.counts(),
        "closed_by": p.closed_by,
    }))
}

fn prove_bench(
    worlds: Vec<std::path::PathBuf>,
    disks: &[usize],
    seeds: u64,
    tune: &TuneArgs,
) -> Result<Value, CliError> {
    let mut rows = world_rows(worlds, |w| prove_row(w, tune), |w| prove_row(w, tune))?;
    let mut growth = Vec::new();
    for &n in disks {
        let mut times = Vec::new();
        let mut boxes = Vec::new();
        for seed in 1..=seeds {
            let w = random_disk_world(n, seed)?;
            let r = prove_row(&w, tune)?;
            times.push(r["proof_s"].as_f64().unwrap_or(f64::NAN));
            boxes.push(r["boxes"].as_f64().unwrap_or(f64::NAN));
            rows.push(r);
        }
        times.sort_by(f64::total_cmp);
        boxes.sort_by(f64::total_cmp);
        growth.push(json!({
            "disks": n,
            "worlds": times.len(),
            "median_proof_s": times.get(times.len() / 2),
            "median_boxes": boxes.get(boxes.len() / 2),
        }));
    }
    Ok(json!({"bench": "prove", "worlds": rows, "growth": growth}))
}

/// A random planar disk world (radius-10 workspace, clearance 0.3), through the loader.
fn random_disk_world(n: usize, seed: u64) -> Result<World<2>, CliError> {
    let radius = 10.0;
    let sw =
        natmo::nav::sphere_world::random_disk_world(n, radius, 0.3, seed).ok_or_else(|| {
            CliError::usage(format!("--obstacles {n}: could not place that many disks"))
        })?;
    let mut text = format!(
        "name = \"random_{n}_{seed}\"\ndim = 2\ndestination = [{}, {}]\n[workspace]\nshape = \"ball\"\ncenter = [0.0, 0.0]\nradius = {radius}\n",
        sw.destination[0], sw.destination[1]
    );
    for (c, r) in sw.centers.iter().zip(&sw.radii) {
        text += &format!(
            "[[obstacles]]\nshape = \"ball\"\ncenter = [{}, {}]\nradius = {r}\n",
            c[0], c[1]
        );
    }
    match natmo::world::parse(&text, std::path::Path::new("random.toml"))? {
        AnyWorld::D2(w) => Ok(w),
        AnyWorld::D3(_) => unreachable!("a 2-D world"),
    }
}

fn form_experiment(n: usize, seed: u64, tune: &TuneArgs) -> Result<Value, CliError> {
    let w = random_disk_world(n, seed)?;
    let t = certify::tune(&w, &tune.options(2)?, &mut |_| {});
    let pts = natmo::sim::random_free_starts(&w, &t.nav, t.region.lo, t.region.hi, 4000, seed, 0.0);
    let median = |f: natmo::nav::Form| {
        let nav = t.nav.retuned(t.nav.k(), f);
        let mut g: Vec<f64> = pts
            .iter()
            .map(|q| {
                let (_, g) = nav.gradient(q);
                (g[0] * g[0] + g[1] * g[1]).sqrt()
            })
            .collect();
        g.sort_by(f64::total_cmp);
        g[g.len() / 2]
    };
    Ok(json!({
        "bench": "form",
        "obstacles": n,
        "seed": seed,
        "certified": t.certified(),
        "k": t.nav.k(),
        "samples": pts.len(),
        "median_grad": {
            "koditschek_rimon": median(natmo::nav::Form::KoditschekRimon),
            "conditioned": median(natmo::nav::Form::Conditioned),
        },
        "served_form": t.nav.form().name(),
        "kp": t.kp,
        "kd": t.kd,
    }))
}
