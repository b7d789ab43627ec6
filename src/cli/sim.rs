//! `natmo sim WORLD`: the natural-motion closed loop of a unit point mass.

use std::process::ExitCode;

use clap::Args;
use rayon::prelude::*;
use serde_json::json;

use super::{CliError, TuneArgs, load_world, spinner};
use crate::nav::NavigationFunction;
use crate::nav::tuning::{self, Tuned};
use crate::sim::{Run, SimOptions, simulate};
use crate::world::{AnyWorld, World};

/// Arguments of `natmo sim`.
#[derive(Args, Debug)]
pub struct SimArgs {
    /// The world file.
    pub world: std::path::PathBuf,
    /// Number of random free starts (ignored with --start).
    #[arg(long, default_value_t = 20)]
    pub starts: usize,
    /// Seed of the random starts.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// A given start `x,y[,z]` (repeatable).
    #[arg(long, value_name = "X,Y[,Z]", allow_hyphen_values = true)]
    pub start: Vec<String>,
    /// `reached` means within this distance of the goal.
    #[arg(long, default_value_t = 1e-3)]
    pub tolerance: f64,
    /// Give up after this much simulated time, s.
    #[arg(long, default_value_t = 300.0)]
    pub max_time: f64,
    /// Override the tuned proportional gain.
    #[arg(long)]
    pub kp: Option<f64>,
    /// Override the tuned damping gain.
    #[arg(long)]
    pub kd: Option<f64>,
    /// Print the runs as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Leave the trajectories out of the JSON.
    #[arg(long)]
    pub no_trajectory: bool,
    /// Arms (a `.urdf` in place of the world): the workspace target `x,y,z` of the end
    /// effector (default: the robot's `.arm.toml` target).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub target: Option<String>,
    /// Arms: the end-effector link.
    #[arg(long)]
    pub ee: Option<String>,
    /// Arms: resolve `package://NAME/` to `DIR` (repeatable).
    #[arg(long, value_name = "NAME=DIR")]
    pub package_path: Vec<String>,
    /// Census and tuning settings.
    #[command(flatten)]
    pub tune: TuneArgs,
}

/// `natmo sim ROBOT.urdf`: the arm's own dynamics under the natural-motion law (the same as
/// `natmo arm-sim`).
fn sim_arm(a: SimArgs) -> Result<ExitCode, CliError> {
    if a.start.len() > 1 {
        return Err(CliError::usage(
            "--start: give one joint-space start for an arm",
        ));
    }
    let args = super::robot::ArmSimArgs {
        arm: super::robot::ArmArgs {
            urdf: a.world,
            ee: a.ee,
            package_path: a.package_path,
            target: a.target,
            json: a.json,
        },
        start: a.start.into_iter().next(),
        kp: a.kp,
        kd: a.kd,
        max_time: a.max_time,
        tolerance: a.tolerance,
        no_trajectory: a.no_trajectory,
    };
    super::robot::run_sim(args)
}

fn positive(v: f64, flag: &str) -> Result<f64, CliError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(CliError::usage(format!(
            "{flag}: must be a finite number > 0, got {v}"
        )))
    }
}

/// Parse `x,y[,z]` into a point of dimension `D`.
pub fn parse_point<const D: usize>(s: &str, flag: &str) -> Result<[f64; D], CliError> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != D {
        return Err(CliError::usage(format!(
            "{flag} {s}: expected {D} comma-separated numbers, got {}",
            parts.len()
        )));
    }
    let mut out = [0.0; D];
    for (i, p) in parts.iter().enumerate() {
        let v: f64 = p
            .parse()
            .map_err(|_| CliError::usage(format!("{flag} {s}: \"{p}\" is not a number")))?;
        if !v.is_finite() {
            return Err(CliError::usage(format!(
                "{flag} {s}: \"{p}\" is not finite"
            )));
        }
        out[i] = v;
    }
    Ok(out)
}

/// Random starts in the fitted free space with positive true clearance.
pub fn random_starts<const D: usize>(
    w: &World<D>,
    t: &Tuned<D>,
    n: usize,
    seed: u64,
    tol: f64,
) -> Vec<[f64; D]> {
    crate::sim::random_free_starts(w, &t.nav, t.region.lo, t.region.hi, n, seed, tol)
}

/// Simulate runs in parallel with a progress bar.
pub fn run_all<const D: usize>(
    w: &World<D>,
    t: &Tuned<D>,
    starts: &[[f64; D]],
    o: &SimOptions,
) -> Vec<Run> {
    let pb = indicatif::ProgressBar::new(starts.len() as u64);
    pb.set_draw_target(indicatif::ProgressDrawTarget::stderr());
    pb.set_style(
        indicatif::ProgressStyle::with_template("simulating {bar:30} {pos}/{len} runs [{elapsed}]")
            .expect("template"),
    );
    let clearance = |q: &[f64; D]| w.clearance(q).0;
    let runs: Vec<Run> = starts
        .par_iter()
        .map(|s| {
            let r = simulate(&t.nav, &clearance, s, o);
            pb.inc(1);
            r
        })
        .collect();
    pb.finish_and_clear();
    runs
}

fn sim_world<const D: usize>(
    w: &World<D>,
    a: &SimArgs,
) -> Result<(serde_json::Value, bool), CliError> {
    let tolerance = positive(a.tolerance, "--tolerance")?;
    let max_time = positive(a.max_time, "--max-time")?;
    let given: Vec<[f64; D]> = a
        .start
        .iter()
        .map(|s| parse_point::<D>(s, "--start"))
        .collect::<Result<_, _>>()?;
    let opts = a.tune.options(D)?;
    let pb = spinner(&format!("tuning {}", w.name));
    let t = tuning::tune(w, &opts, &mut |l| pb.set_message(l.to_string()));
    pb.finish_and_clear();
    if !t.certified {
        tracing::warn!(
            "{}: the navigation function is not certified: {}",
            w.name,
            t.census.violations.first().cloned().unwrap_or_default()
        );
    }
    for s in &given {
        if let Some(b) = t.nav.blocking(s) {
            let what = match b {
                None => "outside the workspace".to_string(),
                Some(i) => format!(
                    "inside obstacle \"{}\" (fitted envelope)",
                    w.obstacles[i].name
                ),
            };
            return Err(CliError::usage(format!(
                "--start {}: not in free space of {}: {what}",
                crate::nav::census::fmt_point(s),
                w.path.display()
            )));
        }
    }
    let starts = if given.is_empty() {
        random_starts(w, &t, a.starts, a.seed, tolerance)
    } else {
        given
    };
    let o = SimOptions {
        kp: a
            .kp
            .map(|v| positive(v, "--kp"))
            .transpose()?
            .unwrap_or(t.kp),
        kd: a
            .kd
            .map(|v| positive(v, "--kd"))
            .transpose()?
            .unwrap_or(t.kd),
        tolerance,
        max_time_s: max_time,
        record: a.json && !a.no_trajectory,
        ..SimOptions::default()
    };
    let runs = run_all(w, &t, &starts, &o);
    let reached = runs.iter().filter(|r| r.reached).count();
    let collided = runs.iter().filter(|r| r.collided).count();
    let mut times: Vec<f64> = runs
        .iter()
        .filter(|r| r.reached)
        .map(|r| r.time_s)
        .collect();
    times.sort_by(f64::total_cmp);
    let median_time = times.get(times.len() / 2).copied();
    let min_clear = runs
        .iter()
        .map(|r| r.min_clearance)
        .fold(f64::INFINITY, f64::min);
    let ok = reached == runs.len() && collided == 0;
    Ok((
        json!({
            "world": w.name,
            "form": t.nav.form().name(),
            "k": t.nav.k(),
            "lambda": t.nav.lambda(),
            "kp": o.kp,
            "kd": o.kd,
            "certified": t.certified,
            "summary": {
                "runs": runs.len(),
                "reached": reached,
                "collided": collided,
                "median_time_s": median_time,
                "max_time_s": times.last(),
                "min_clearance": min_clear,
            },
            "runs": runs,
        }),
        ok,
    ))
}

/// Run `natmo sim`.
pub fn run(a: SimArgs) -> Result<ExitCode, CliError> {
    if a.world
        .extension()
        .is_some_and(|x| x.eq_ignore_ascii_case("urdf"))
    {
        return sim_arm(a);
    }
    let world = load_world(&a.world)?;
    let (report, ok) = match world {
        AnyWorld::D2(w) => sim_world(&w, &a)?,
        AnyWorld::D3(w) => sim_world(&w, &a)?,
    };
    if a.json {
        println!("{}", serde_json::to_string(&report).expect("json"));
    } else {
        let s = &report["summary"];
        println!(
            "world {}: {} runs, {} reached the goal, {} collided; median time {} s (max {} s); min clearance {:.4}; form {}, k = {}, kp = {:.4}, kd = {:.4}",
            report["world"].as_str().unwrap_or("?"),
            s["runs"],
            s["reached"],
            s["collided"],
            s["median_time_s"]
                .as_f64()
                .map(|v| format!("{v:.1}"))
                .unwrap_or("-".into()),
            s["max_time_s"]
                .as_f64()
                .map(|v| format!("{v:.1}"))
                .unwrap_or("-".into()),
            s["min_clearance"].as_f64().unwrap_or(f64::NAN),
            report["form"].as_str().unwrap_or("?"),
            report["k"],
            report["kp"].as_f64().unwrap_or(f64::NAN),
            report["kd"].as_f64().unwrap_or(f64::NAN),
        );
    }
    Ok(if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
