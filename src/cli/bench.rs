//! `natmo bench ...`: measurements that print JSON.
//!
//! - `natmo bench eval [WORLD...]`: nanoseconds per `φ, ∇φ` evaluation for each world
//!   (median over batches), with the tuned `k` and `λ`.
//! - `natmo bench form`: the experiment behind the `conditioned` form — a random disk
//!   world, its certified `k`, and the median `|∇φ|` of both forms over free space.
//! - `natmo bench bus`: the service over Zenoh beside a raw Zenoh echo ([`super::bench_bus`]).
//! - `natmo bench rrt`: `rrt_connect` beside OMPL's RRTConnect ([`super::bench_rrt`]).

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
        /// World files.
        worlds: Vec<std::path::PathBuf>,
        /// Census and tuning settings.
        #[command(flatten)]
        tune: TuneArgs,
    },
    /// The service over Zenoh, side by side with a raw Zenoh echo: round trip, throughput,
    /// a 1000-request batch, memory and start-up.
    Bus(super::bench_bus::BusBenchArgs),
    /// rrt_connect on OMPL's 70-circle world and queries, side by side with OMPL's RRTConnect
    /// (the program scripts/build-ompl-bench.sh builds): solve times, successes, path lengths.
    Rrt(super::bench_rrt::RrtBenchArgs),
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
        BenchCommand::Rrt(b) => return super::bench_rrt::run(b),
        BenchCommand::Eval { worlds, tune } => {
            let files = if worlds.is_empty() {
                super::world_files(std::path::Path::new("worlds"))?
            } else {
                worlds
            };
            let mut rows = Vec::new();
            for f in files {
                rows.push(match load_world(&f)? {
                    AnyWorld::D2(w) => eval_world(&w, &tune)?,
                    AnyWorld::D3(w) => eval_world(&w, &tune)?,
                });
            }
            json!({"bench": "eval", "worlds": rows})
        }
        BenchCommand::Form {
            obstacles,
            seed,
            tune,
        } => form_experiment(obstacles, seed, &tune)?,
    };
    println!("{}", serde_json::to_string_pretty(&out).expect("json"));
    Ok(ExitCode::SUCCESS)
}

fn form_experiment(n: usize, seed: u64, tune: &TuneArgs) -> Result<Value, CliError> {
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
    let w = match natmo::world::parse(&text, std::path::Path::new("random.toml"))? {
        AnyWorld::D2(w) => w,
        AnyWorld::D3(_) => unreachable!("a 2-D world"),
    };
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
