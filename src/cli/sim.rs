//! `natmo sim WORLD`: the natural-motion closed loop of a unit point mass.

use std::process::ExitCode;

use clap::Args;
use rayon::prelude::*;
use serde_json::json;

use super::{CliError, TuneArgs, load_world, spinner};
use natmo::certify::{self, Tuned};
use natmo::nav::NavigationFunction;
use natmo::sim::{Run, SimOptions};
use natmo::world::{AnyWorld, World};

/// Arguments of `natmo sim`.
#[derive(Args, Debug)]
pub struct SimArgs {
    /// The world file.
    pub world: std::path::PathBuf,
    /// Number of random free starts, at least 1 (ignored with --start).
    #[arg(long, default_value_t = 20, value_parser = super::at_least_one, allow_negative_numbers = true)]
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
    #[arg(long, visible_alias = "max-time", default_value_t = 300.0)]
    pub duration: f64,
    /// Override the tuned proportional gain.
    #[arg(long)]
    pub kp: Option<f64>,
    /// Override the tuned damping gain.
    #[arg(long)]
    pub kd: Option<f64>,
    /// Acceleration limit of the unit mass, m/s² (overrides the world's `[limits]`).
    #[arg(long, value_name = "M_PER_S2")]
    pub a_max: Option<f64>,
    /// Speed limit, m/s (overrides the world's `[limits]`).
    #[arg(long, value_name = "M_PER_S")]
    pub v_max: Option<f64>,
    /// The law under the limits: natural (clipped by the plant), apriori, energy, speed,
    /// governor (default: speed when there are limits, natural otherwise; governor fills an
    /// unset limit with 0.1 × the workspace radius).
    #[arg(long)]
    pub law: Option<String>,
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
    /// Integrate the plant here and ask the control of a running `natmo serve` at this
    /// endpoint at every step (the world's name on the bus is its `name`).
    #[arg(long, visible_alias = "remote", value_name = "ENDPOINT")]
    pub connect: Option<String>,
    /// Census and tuning settings.
    #[command(flatten)]
    pub tune: TuneArgs,
    /// Rerun output: the world, φ and every run as it goes.
    #[command(flatten)]
    pub rerun: super::RerunArgs,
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
        duration: a.duration,
        tolerance: a.tolerance,
        no_trajectory: a.no_trajectory,
        connect: a.connect,
        rerun: a.rerun,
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
    natmo::sim::random_free_starts(w, &t.nav, t.region.lo, t.region.hi, n, seed, tol)
}

/// Simulate runs in parallel with a progress bar.
pub fn run_all<const D: usize>(
    w: &World<D>,
    t: &Tuned<D>,
    starts: &[[f64; D]],
    o: &SimOptions,
) -> Vec<Run> {
    let f = natmo::sim::NaturalMotion {
        nav: &t.nav,
        kp: o.kp,
        kd: o.kd,
    };
    run_all_with(w, &f, starts, o, None)
}

/// Where a run is logged: the recording, and the purging map of a star world.
pub type RunLog<'a, const D: usize> = (
    &'a natmo::viz::rr::RecordingStream,
    Option<&'a natmo::nav::PurgingMap<D>>,
);

/// Simulate runs under any feedback, in parallel with a progress bar; with `log`, every run
/// is logged as it goes (`runs/{i}/...`).
pub fn run_all_with<const D: usize, F: natmo::sim::PointFeedback<D>>(
    w: &World<D>,
    f: &F,
    starts: &[[f64; D]],
    o: &SimOptions,
    log: Option<RunLog<'_, D>>,
) -> Vec<Run> {
    run_all_logged(w, f, starts, o, log, "")
}

/// [`run_all_with`], logging under `root`.
pub fn run_all_logged<const D: usize, F: natmo::sim::PointFeedback<D>>(
    w: &World<D>,
    f: &F,
    starts: &[[f64; D]],
    o: &SimOptions,
    log: Option<RunLog<'_, D>>,
    root: &str,
) -> Vec<Run> {
    let clearance = |q: &[f64; D]| w.clearance(q).0;
    run_all_by(w, starts, o, log, root, &|s, obs| {
        natmo::sim::simulate_observed(f, w.destination, &clearance, s, o, obs)
    })
}

/// One run per start by `run` (from a start, reporting to an observer), in parallel, with a
/// progress bar, each logged to Rerun under `root` when `log` is given.
fn run_all_by<const D: usize>(
    w: &World<D>,
    starts: &[[f64; D]],
    o: &SimOptions,
    log: Option<RunLog<'_, D>>,
    root: &str,
    run: &(dyn Fn(&[f64; D], &mut dyn natmo::sim::point_mass::Observer<D>) -> Run + Sync),
) -> Vec<Run> {
    let pb = super::progress_bar(
        starts.len(),
        "simulating {bar:30} {pos}/{len} runs [{elapsed}]",
    );
    let size = natmo::certify::region(w).scale;
    let runs: Vec<Run> = starts
        .par_iter()
        .enumerate()
        .map(|(i, s)| {
            let r = match log {
                Some((rec, map)) => {
                    let mut l = natmo::viz::rr::run::RunLogger::new(
                        rec,
                        root,
                        &i.to_string(),
                        o.kp,
                        map,
                        size,
                    );
                    let r = run(s, &mut l);
                    l.finish();
                    r
                }
                None => run(s, &mut natmo::sim::point_mass::NoObserver),
            };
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
    let max_time = positive(a.duration, "--duration")?;
    let given: Vec<[f64; D]> = a
        .start
        .iter()
        .map(|s| parse_point::<D>(s, "--start"))
        .collect::<Result<_, _>>()?;
    let kp = a.kp.map(|v| positive(v, "--kp")).transpose()?;
    let kd = a.kd.map(|v| positive(v, "--kd")).transpose()?;
    let not_free = |s: &[f64; D], what: String| {
        CliError::usage(format!(
            "--start {}: not in free space of {}: {what}",
            natmo::nav::census::fmt_point(s),
            w.path.display()
        ))
    };
    let flags = natmo::world::Actuation {
        acceleration: a.a_max.map(|v| positive(v, "--a-max")).transpose()?,
        speed: a.v_max.map(|v| positive(v, "--v-max")).transpose()?,
    };
    let limits = w.limits.or(flags);
    let law = match &a.law {
        Some(l) => natmo::control::limited::Law::parse(l)
            .map_err(|e| CliError::usage(format!("--law: {e}")))?,
        None if limits.is_limited() => natmo::control::limited::Law::default(),
        None => natmo::control::limited::Law::Natural,
    };
    let mut o = SimOptions {
        tolerance,
        max_time_s: max_time,
        record: a.json && !a.no_trajectory,
        limits,
        ..SimOptions::default()
    };
    let kind = natmo::viz::rr::dashboards::world_kind(!w.is_sphere_world(), D);
    let rec = a.rerun.open(kind)?;
    let (runs, meta) = if let Some(endpoint) = &a.connect {
        // The plant here, the control from the service.
        let client = super::serve::client(endpoint, None, 30.0)?;
        let report = client.world(&w.name).map_err(|e| {
            CliError::usage(format!("--connect {endpoint}: world \"{}\": {e}", w.name))
        })?;
        if report.dim != D || report.destination != w.destination.to_vec() {
            return Err(CliError::usage(format!(
                "--connect {endpoint}: world \"{}\" on the service ({}-D, destination {:?}) is not the one in {} ({D}-D, destination {:?})",
                w.name,
                report.dim,
                report.destination,
                w.path.display(),
                w.destination
            )));
        }
        o.kp = kp.unwrap_or(report.kp);
        o.kd = kd.unwrap_or(report.kd);
        let fb = natmo::bus::RemoteNav {
            client: &client,
            world: w.name.clone(),
            kp,
            kd,
        };
        let mut free = |q: &[f64; D]| -> Result<bool, natmo::control::ControlError> {
            let c = natmo::sim::PointFeedback::<D>::feedback(&fb, q, &[0.0; D])?;
            Ok(c.is_some())
        };
        for s in &given {
            if !free(s).map_err(CliError::usage)? {
                return Err(not_free(s, "the service refuses it".into()));
            }
        }
        let starts = if given.is_empty() {
            let region = natmo::certify::region(w);
            natmo::sim::random_starts_where(
                w, region.lo, region.hi, a.starts, a.seed, tolerance, &mut free,
            )
            .map_err(|e| CliError::usage(format!("--connect {endpoint}: {e}")))?
        } else {
            given
        };
        if let Some(r) = &rec {
            natmo::viz::rr::world::log_shapes(r, "", w, &Default::default());
        }
        let runs = run_all_with(w, &fb, &starts, &o, rec.as_ref().map(|r| (r, None)));
        if let Some(f) = runs.iter().find_map(|r| r.failure.clone()) {
            return Err(CliError::usage(format!("--connect {endpoint}: {f}")));
        }
        let meta = (
            report.form.name(),
            report.k,
            report.lambda,
            report.certified,
        );
        (runs, meta)
    } else {
        let opts = a.tune.options(D)?;
        let pb = spinner(&format!("tuning {}", w.name));
        let t = certify::tune(w, &opts, &mut |l| pb.set_message(l.to_string()));
        pb.finish_and_clear();
        if !t.certified() {
            tracing::warn!(
                "{}: the navigation function is not certified: {}",
                w.name,
                t.first_violation()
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
                return Err(not_free(s, what));
            }
        }
        let starts = if given.is_empty() {
            random_starts(w, &t, a.starts, a.seed, tolerance)
        } else {
            given
        };
        o.kp = kp.unwrap_or(t.kp);
        o.kd = kd.unwrap_or(t.kd);
        if let Some(r) = &rec {
            natmo::viz::rr::world::log_world(r, "", w, &t, &Default::default());
        }
        let map = match &t.nav {
            natmo::nav::Nav::Star(s) => Some(&s.map),
            natmo::nav::Nav::Sphere(_) => None,
        };
        let runs = if law == natmo::control::limited::Law::Natural {
            let f = natmo::sim::NaturalMotion {
                nav: &t.nav,
                kp: o.kp,
                kd: o.kd,
            };
            run_all_with(w, &f, &starts, &o, rec.as_ref().map(|r| (r, map)))
        } else if law.is_stateful() {
            // The governor needs both limits: unset ones get the arena's defaults.
            o.limits = natmo::planner::execute::resolve(limits, w.workspace.rho);
            let clearance = |q: &[f64; D]| w.clearance(q).0;
            let g = natmo::sim::governor::Governor::new(&t.nav, &clearance, o.limits)
                .ok_or_else(|| CliError::usage("--law governor: needs positive limits"))?;
            run_all_by(
                w,
                &starts,
                &o,
                rec.as_ref().map(|r| (r, map)),
                "",
                &|s, obs| g.run(s, w.destination, &o, obs, &[], &mut |_, _| {}).0,
            )
        } else {
            let r = &t.region;
            let world_clearance = |q: &[f64]| {
                let a: [f64; D] = std::array::from_fn(|i| q[i]);
                w.clearance(&a).0
            };
            // Only the a-priori law uses the sampled G(c).
            let bound = if law == natmo::control::limited::Law::Apriori {
                natmo::control::limited::GradientBound::sample(&t.nav, r.lo, r.hi, 20_000, 0, 0.25)
            } else {
                natmo::control::limited::NO_BOUND.clone()
            };
            // One law per start: the a-priori law fits its gains to the start's φ.
            starts
                .iter()
                .map(|s| {
                    let f = natmo::control::limited::Limited::new(
                        &t.nav,
                        o.kp,
                        o.kd,
                        limits,
                        law,
                        &bound,
                        t.nav.value(s),
                    )
                    .with_clearance(&world_clearance);
                    run_all_with(
                        w,
                        &f,
                        std::slice::from_ref(s),
                        &o,
                        rec.as_ref().map(|r| (r, map)),
                    )
                    .remove(0)
                })
                .collect()
        };
        (
            runs,
            (
                t.nav.form().name(),
                t.nav.k(),
                t.nav.lambda(),
                t.certified(),
            ),
        )
    };
    super::close_recording(rec);
    if runs.is_empty() {
        // A summary of no run would print a minimum clearance of nothing.
        return Err(CliError::usage(format!(
            "--starts {}: no random start in the free space of {} was found",
            a.starts,
            w.path.display()
        )));
    }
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
        .fold(f64::INFINITY, natmo::linalg::nan_min);
    let ok = reached == runs.len() && collided == 0;
    Ok((
        json!({
            "world": w.name,
            "form": meta.0,
            "k": meta.1,
            "lambda": meta.2,
            "kp": o.kp,
            "kd": o.kd,
            "certified": meta.3,
            // The endpoint of --connect (the key predates the flag's name).
            "remote": a.connect,
            "limits": limits,
            "law": law.name(),
            "summary": {
                "runs": runs.len(),
                "reached": reached,
                "collided": collided,
                "median_time_s": median_time,
                "max_time_s": times.last(),
                "min_clearance": min_clear,
                "max_u": runs.iter().map(|r| r.max_u).fold(0.0, natmo::linalg::nan_max),
                "saturated_runs": runs.iter().filter(|r| r.saturated_s > 0.0).count(),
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
