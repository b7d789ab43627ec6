//! `natmo demo`: the bundled scenarios, in process, with a summary table.
//!
//! Until the Zenoh service exists this runs every bundled world through the same code the
//! service will use: load and fit, tune and certify, then simulate the point robot from
//! random starts.

use std::process::ExitCode;
use std::time::Instant;

use clap::Args;

use super::sim::{random_starts, run_all};
use super::{CliError, TuneArgs, load_world};
use natmo::certify;
use natmo::nav::NavigationFunction;
use natmo::sim::SimOptions;
use natmo::world::{AnyWorld, World};

/// Arguments of `natmo demo`.
#[derive(Args, Debug)]
pub struct DemoArgs {
    /// Folder of world files.
    #[arg(long, default_value = "worlds")]
    pub worlds: std::path::PathBuf,
    /// Random starts simulated per world.
    #[arg(long, default_value_t = 20)]
    pub starts: usize,
    /// Folder of robots (URDF arms with `.arm.toml` targets, satellite files).
    #[arg(long, default_value = "robots")]
    pub robots: std::path::PathBuf,
    /// Census and tuning settings.
    #[command(flatten)]
    pub tune: TuneArgs,
}

/// Every bundled arm from its home configuration to its `.arm.toml` target, on its own
/// dynamics (the same loop as `natmo arm-sim`).
fn demo_arms(dir: &std::path::Path) -> Result<bool, CliError> {
    let mut files: Vec<_> = match std::fs::read_dir(dir) {
        Ok(rd) => rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "urdf"))
            .filter(|p| p.with_extension("arm.toml").exists())
            .collect(),
        Err(_) => return Ok(true),
    };
    files.sort();
    if files.is_empty() {
        return Ok(true);
    }
    println!(
        "\narms (home configuration to the .arm.toml target, natural motion with gravity compensation):"
    );
    let mut ok = true;
    for f in files {
        let args = super::robot::ArmSimArgs {
            arm: super::robot::ArmArgs {
                urdf: f,
                ee: None,
                package_path: Vec::new(),
                target: None,
                json: false,
            },
            start: None,
            kp: None,
            kd: None,
            max_time: 10.0,
            tolerance: 1e-3,
            no_trajectory: true,
            remote: None,
        };
        ok &= super::robot::run_sim(args)? == ExitCode::SUCCESS;
    }
    Ok(ok)
}

/// A short attitude census of the lee2010 satellite for every contract controller.
fn demo_satellite(dir: &std::path::Path) -> Result<bool, CliError> {
    let sat = natmo::attitude::satellite::resolve("lee2010", dir)
        .map_err(|e| CliError::usage(e.to_string()))?;
    let o = natmo::attitude::census::CensusOptions {
        samples: 1000,
        duration: sat.census_horizon(),
        ..Default::default()
    };
    let report = natmo::attitude::census::census(&sat, &o, None);
    println!(
        "\nsatellite {} (1000 Haar-random starts, {} s):",
        sat.name, o.duration
    );
    print!("{}", natmo::attitude::census::table(&report));
    let mt = report
        .controllers
        .iter()
        .find(|c| c.name == natmo::control::baselines::ControllerName::ModifiedTrace.name());
    Ok(mt.is_none_or(|c| c.converged == c.runs))
}

struct Row {
    name: String,
    dim: usize,
    obstacles: usize,
    form: &'static str,
    k: f64,
    lambda: Option<f64>,
    certified: bool,
    critical: Vec<usize>,
    reached: usize,
    runs: usize,
    collided: usize,
    median_time: f64,
    secs: f64,
}

fn demo_world<const D: usize>(w: &World<D>, a: &DemoArgs) -> Result<Row, CliError> {
    let t0 = Instant::now();
    let opts = a.tune.options(D)?;
    eprintln!(
        "natmo demo: {} ({}-D, {} obstacles): tuning and certifying ...",
        w.name,
        D,
        w.obstacles.len()
    );
    let t = certify::tune(w, &opts, &mut |l| tracing::info!("{}: {l}", w.name));
    let starts = random_starts(w, &t, a.starts, 0, 1e-3);
    let o = SimOptions {
        kp: t.kp,
        kd: t.kd,
        record: false,
        ..SimOptions::default()
    };
    let runs = run_all(w, &t, &starts, &o);
    let mut times: Vec<f64> = runs
        .iter()
        .filter(|r| r.reached)
        .map(|r| r.time_s)
        .collect();
    times.sort_by(f64::total_cmp);
    Ok(Row {
        name: w.name.clone(),
        dim: D,
        obstacles: w.obstacles.len(),
        form: t.nav.form().name(),
        k: t.nav.k(),
        lambda: t.nav.lambda(),
        certified: t.certified,
        critical: t.census.counts(),
        reached: runs.iter().filter(|r| r.reached).count(),
        runs: runs.len(),
        collided: runs.iter().filter(|r| r.collided).count(),
        median_time: times.get(times.len() / 2).copied().unwrap_or(f64::NAN),
        secs: t0.elapsed().as_secs_f64(),
    })
}

/// Run `natmo demo`.
pub fn run(a: DemoArgs) -> Result<ExitCode, CliError> {
    let files = super::world_files(&a.worlds)?;
    if files.is_empty() {
        return Err(CliError::usage(format!(
            "{}: no world files (*.toml)",
            a.worlds.display()
        )));
    }
    let mut rows = Vec::new();
    for f in &files {
        let row = match load_world(f)? {
            AnyWorld::D2(w) => demo_world(&w, &a)?,
            AnyWorld::D3(w) => demo_world(&w, &a)?,
        };
        rows.push(row);
    }
    println!(
        "{:<16} {:>3} {:>9} {:<17} {:>5} {:>8} {:>9} {:<16} {:>9} {:>8} {:>10} {:>7}",
        "world",
        "dim",
        "obstacles",
        "form",
        "k",
        "lambda",
        "certified",
        "critical points",
        "reached",
        "collided",
        "median t s",
        "wall s"
    );
    let mut all_ok = true;
    for r in &rows {
        all_ok &= r.certified && r.reached == r.runs && r.collided == 0;
        println!(
            "{:<16} {:>3} {:>9} {:<17} {:>5} {:>8} {:>9} {:<16} {:>9} {:>8} {:>10.1} {:>7.1}",
            r.name,
            r.dim,
            r.obstacles,
            r.form,
            r.k,
            r.lambda.map(|l| format!("{l:.0e}")).unwrap_or("-".into()),
            if r.certified { "yes" } else { "NO" },
            format!("{:?}", r.critical),
            format!("{}/{}", r.reached, r.runs),
            r.collided,
            r.median_time,
            r.secs
        );
    }
    println!(
        "(critical points by Morse index: [minima, saddles..., maxima]; runs start at rest at random free points)"
    );
    all_ok &= demo_arms(&a.robots)?;
    all_ok &= demo_satellite(&a.robots)?;
    Ok(if all_ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
