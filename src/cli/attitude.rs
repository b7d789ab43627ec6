//! `natmo attitude census`, `natmo attitude compare` and `natmo attitude run`
//! (docs/interface.md).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Subcommand, ValueEnum};

use super::CliError;
use natmo::attitude::census::{self, CensusOptions};
use natmo::attitude::{compare, resolve};
use natmo::control::{ControllerName, Reference, Sinusoid};
use natmo::so3::{Mat3, Vec3};

/// Arguments of `natmo attitude`.
#[derive(Args, Debug)]
pub struct AttitudeArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: AttitudeCommand,
}

/// The `natmo attitude` subcommands.
#[derive(Subcommand, Debug)]
pub enum AttitudeCommand {
    /// Monte-Carlo over Haar-random attitudes and random rates, for each controller.
    Census(CensusArgs),
    /// The published cases (Mayhew–Sanfelice–Teel 2011, Lee 2010) for every controller.
    Compare(CompareArgs),
    /// One run of the paper's tracking law, with its trajectory (in process, or with the
    /// torque asked of a running service: --connect).
    Run(RunArgs),
}

/// Arguments of `natmo attitude run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// A satellite name from --robots (or bundled: mst2011, lee2010) or a .satellite.toml path.
    #[arg(long, default_value = "lee2010")]
    pub satellite: String,
    /// Directory of satellite files.
    #[arg(long, default_value = "robots")]
    pub robots: PathBuf,
    /// The initial attitude `w,x,y,z` (default: a Haar-random one from --seed).
    #[arg(long, value_name = "W,X,Y,Z", allow_hyphen_values = true)]
    pub quat: Option<String>,
    /// The initial body rate `x,y,z`, rad/s (default: random in the 0.5 rad/s ball from --seed).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub omega: Option<String>,
    /// Seed of the random start (the census's first start for that seed).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Simulated time, s (default: the census horizon of the satellite).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Step, s (default: from the satellite's fastest closed-loop rate).
    #[arg(long)]
    pub dt: Option<f64>,
    /// The reference to track.
    #[arg(long, value_enum, default_value_t = ReferenceKind::Constant)]
    pub reference: ReferenceKind,
    /// Integrate here and ask the torque of a running `natmo serve` at this endpoint at every
    /// stage (the satellite's name on the bus is its `name`).
    #[arg(long, visible_alias = "remote", value_name = "ENDPOINT")]
    pub connect: Option<String>,
    /// Print the run with its trajectory as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Rerun output: the body and its reference over time, φ_T, the error, the torque.
    #[command(flatten)]
    pub rerun: super::RerunArgs,
}

/// Reference trajectories of the census.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ReferenceKind {
    /// `D = I`.
    Constant,
    /// `D(t) = exp(t J([0.3, -0.2, 0.5]))`.
    Spin,
    /// The default `Sinusoid`: roll `0.8 sin t`, then pitch `0.6 sin(t/2)`.
    Sinusoid,
}

/// Arguments of `natmo attitude census`.
#[derive(Args, Debug)]
pub struct CensusArgs {
    /// A satellite name from --robots (or bundled: mst2011, lee2010) or a .satellite.toml path.
    #[arg(long, default_value = "lee2010")]
    pub satellite: String,
    /// Directory of satellite files.
    #[arg(long, default_value = "robots")]
    pub robots: PathBuf,
    /// Number of random starts.
    #[arg(long, visible_alias = "samples", default_value_t = 1000)]
    pub starts: usize,
    /// Seed of the starts and the noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Attitude measurement noise bound (quaternion perturbation, 0 ≤ X < 1).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub noise: f64,
    /// Comma-separated controller names, or `all` (default: the contract's six).
    #[arg(long, value_delimiter = ',')]
    pub controllers: Vec<String>,
    /// Simulated time per run, s (default: twenty time constants of the satellite's slowest
    /// closed-loop mode at the identity, at least 20 s; printed in the header).
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Initial body rates are uniform in the ball of this radius, rad/s.
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    pub omega_max: f64,
    /// The reference to track.
    #[arg(long, value_enum, default_value_t = ReferenceKind::Constant)]
    pub reference: ReferenceKind,
    /// Integration step, s (default: from the satellite's fastest closed-loop rate).
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// A run ended at the identity when its final error angle is below this, degrees.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub tolerance: f64,
    /// Simulate every run for the full duration (no early stop once settled).
    #[arg(long)]
    pub full: bool,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Rerun output: every start in the axis-angle ball, coloured by where it ended.
    #[command(flatten)]
    pub rerun: super::RerunArgs,
}

/// Arguments of `natmo attitude compare`.
#[derive(Args, Debug)]
pub struct CompareArgs {
    /// Directory of satellite files (the bundled ones are used when absent).
    #[arg(long, default_value = "robots")]
    pub robots: PathBuf,
    /// Only these cases (repeatable): mst2011, mst2011_noise, lee2010.
    #[arg(long)]
    pub case: Vec<String>,
    /// Comma-separated controller names, or `all` (default: all).
    #[arg(long, value_delimiter = ',')]
    pub controllers: Vec<String>,
    /// Seed of the measurement noise.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// Print the results as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Run `natmo attitude …`.
pub fn run(a: AttitudeArgs) -> Result<ExitCode, CliError> {
    match a.command {
        AttitudeCommand::Census(c) => run_census(c),
        AttitudeCommand::Compare(c) => run_compare(c),
        AttitudeCommand::Run(c) => run_one(c),
    }
}

fn controllers(
    names: &[String],
    default: &[ControllerName],
) -> Result<Vec<ControllerName>, CliError> {
    if names.is_empty() {
        return Ok(default.to_vec());
    }
    let mut out = Vec::new();
    for n in names.iter().map(|s| s.trim()) {
        if n == "all" {
            out.extend(ControllerName::ALL);
            continue;
        }
        let c = ControllerName::parse(n).ok_or_else(|| {
            let known: Vec<&str> = ControllerName::ALL.iter().map(|c| c.name()).collect();
            CliError::usage(format!(
                "--controllers: unknown controller \"{n}\" (expected {} or all)",
                known.join(", ")
            ))
        })?;
        out.push(c);
    }
    out.sort();
    out.dedup();
    Ok(out)
}

/// Refuse (explicitly asked for) or leave out (by default, with a note) the controllers the
/// satellite cannot run.
fn usable(
    sat: &natmo::attitude::Satellite,
    controllers: &mut Vec<ControllerName>,
    defaulted: bool,
) -> Result<(), CliError> {
    for &c in controllers.iter() {
        if let Err(e) = sat.check_controller(c) {
            if !defaulted {
                return Err(CliError::usage(format!("--controllers: {e}")));
            }
            eprintln!("natmo: {e}");
        }
    }
    controllers.retain(|&c| sat.check_controller(c).is_ok());
    Ok(())
}

fn check(ok: bool, msg: impl FnOnce() -> String) -> Result<(), CliError> {
    if ok {
        Ok(())
    } else {
        Err(CliError::usage(msg()))
    }
}

fn run_census(a: CensusArgs) -> Result<ExitCode, CliError> {
    check((1..=10_000_000).contains(&a.starts), || {
        format!("--starts: must be between 1 and 10000000, got {}", a.starts)
    })?;
    check(a.noise.is_finite() && (0.0..1.0).contains(&a.noise), || {
        format!("--noise: must be a number in [0, 1), got {}", a.noise)
    })?;
    if let Some(d) = a.duration {
        check(d.is_finite() && d > 0.0 && d <= 1e5, || {
            format!("--duration: must be a number in (0, 1e5] s, got {d}")
        })?;
    }
    check(a.omega_max.is_finite() && a.omega_max >= 0.0, || {
        format!(
            "--omega-max: must be a finite number ≥ 0, got {}",
            a.omega_max
        )
    })?;
    check(
        a.tolerance.is_finite() && a.tolerance > 0.0 && a.tolerance < 180.0,
        || {
            format!(
                "--tolerance: must be a number of degrees in (0, 180), got {}",
                a.tolerance
            )
        },
    )?;
    let mut controllers = controllers(&a.controllers, &ControllerName::CONTRACT)?;
    let sat = resolve(&a.satellite, &a.robots).map_err(|e| CliError::usage(e.to_string()))?;
    usable(&sat, &mut controllers, a.controllers.is_empty())?;
    let duration = a.duration.unwrap_or_else(|| sat.census_horizon());
    if let Some(dt) = a.dt {
        check(dt.is_finite() && dt >= 1e-6 && dt <= duration, || {
            format!("--dt: must be in [1e-6, duration = {duration}] s, got {dt}")
        })?;
    }
    let dt = a
        .dt
        .unwrap_or_else(|| natmo::attitude::RunOptions::for_satellite(&sat, duration, a.noise).dt);
    let steps = duration / dt;
    check(steps <= 1e8, || {
        format!(
            "--dt: satellite \"{}\" would need {steps:.3e} steps of {dt:.3e} s per run \
             (its fastest closed-loop rate is {:.3e} 1/s); pass a larger --dt or a shorter --duration",
            sat.name,
            sat.fastest_rate()
        )
    })?;
    let reference = match a.reference {
        ReferenceKind::Constant => Reference::Constant(Mat3::identity()),
        ReferenceKind::Spin => Reference::Spin {
            r0: Mat3::identity(),
            omega: Vec3::new(0.3, -0.2, 0.5),
        },
        ReferenceKind::Sinusoid => Reference::Sinusoid(Sinusoid::default()),
    };
    let opts = CensusOptions {
        samples: a.starts,
        seed: a.seed,
        noise: a.noise,
        controllers: controllers.clone(),
        duration,
        omega_max: a.omega_max,
        reference,
        dt: a.dt,
        stop_when_settled: !a.full,
        tolerance: a.tolerance.to_radians(),
    };
    let pb = super::progress_bar(
        a.starts * controllers.len(),
        "attitude census {bar:30} {pos}/{len} runs [{elapsed}, eta {eta}]",
    );
    let report = census::census(&sat, &opts, Some(&|| pb.inc(1)));
    pb.finish_and_clear();
    if let Some(rec) = a.rerun.open("satellite")? {
        let starts = census::starts(opts.samples, opts.seed, opts.omega_max);
        for c in &report.controllers {
            let runs: Vec<([f64; 4], &str, bool)> = starts
                .iter()
                .zip(&c.per_run)
                .map(|(s, (e, u))| (s.quat, *e, *u))
                .collect();
            natmo::viz::rr::satellite::log_census(&rec, c.name, &runs);
        }
        // The census's first start under the paper's law, so the satellite views have a run.
        if let Some(first) = starts.first() {
            let run = natmo::attitude::track::track(
                &sat,
                &natmo::attitude::track::LocalAttitude { satellite: &sat },
                reference_json(a.reference).as_ref(),
                first,
                dt,
                duration,
            );
            natmo::viz::rr::satellite::log_track(&rec, "", &run, &sat.inertia);
        }
        super::close_recording(Some(rec));
    }
    if a.json {
        let text = serde_json::to_string_pretty(&report)
            .map_err(|e| CliError::usage(format!("cannot encode the report: {e}")))?;
        println!("{text}");
    } else {
        print!("{}", census::table(&report));
    }
    if let Some(cover) = census::cover_unsettled(&sat, &opts, &report) {
        match cover.duration_s {
            Some(d) => eprintln!(
                "natmo: {} runs ended unsettled after {} s; --duration {d} covers them (re-run at {d} s: all settled, {} at the identity)",
                cover.runs, report.duration_s, cover.reached_identity
            ),
            None => eprintln!(
                "natmo: {} runs ended unsettled after {} s and some are still unsettled after {} s",
                cover.runs,
                report.duration_s,
                census::COVER_LIMIT_S
            ),
        }
    }
    if report.property_holds() {
        return Ok(ExitCode::SUCCESS);
    }
    for c in &report.controllers {
        if c.name == ControllerName::ModifiedTrace.name() && c.failures_total > 0 {
            eprintln!(
                "natmo: modified_trace: {} of {} starts did not reach the identity within {} s",
                c.failures_total, c.runs, report.duration_s
            );
            for f in &c.failures {
                eprintln!(
                    "  start {}: quat {:?}, omega {:?} -> {} (final angle {:.3}°)",
                    f.sample,
                    f.quat,
                    f.omega,
                    f.ended_at,
                    f.final_angle_rad.to_degrees()
                );
            }
        }
    }
    Ok(ExitCode::from(1))
}

fn run_compare(a: CompareArgs) -> Result<ExitCode, CliError> {
    let known: Vec<&str> = compare::cases().iter().map(|c| c.name).collect();
    for c in &a.case {
        check(known.contains(&c.as_str()), || {
            format!(
                "--case: unknown case \"{c}\" (expected {})",
                known.join(", ")
            )
        })?;
    }
    let controllers = controllers(&a.controllers, &ControllerName::ALL)?;
    let cases = compare::compare(&a.robots, &controllers, &a.case, a.seed)
        .map_err(|e| CliError::usage(e.to_string()))?;
    if a.json {
        let text = serde_json::to_string_pretty(&serde_json::json!({ "cases": cases }))
            .map_err(|e| CliError::usage(format!("cannot encode the results: {e}")))?;
        println!("{text}");
    } else {
        print!("{}", compare::table(&cases));
    }
    // A report, not a check: the published horizons are kept even where a slow body has not
    // settled within them (MST 2011 at k_p = k_d = 1 after 70 s).
    Ok(ExitCode::SUCCESS)
}

fn numbers<const N: usize>(s: &str, flag: &str) -> Result<[f64; N], CliError> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            CliError::usage(format!("{flag} {s}: expected {N} comma-separated numbers"))
        })?;
    if v.len() != N || v.iter().any(|x| !x.is_finite()) {
        return Err(CliError::usage(format!(
            "{flag} {s}: expected {N} finite comma-separated numbers"
        )));
    }
    Ok(std::array::from_fn(|i| v[i]))
}

/// The request's `reference` object of a reference kind (`None`: the identity).
fn reference_json(k: ReferenceKind) -> Option<serde_json::Value> {
    match k {
        ReferenceKind::Constant => None,
        ReferenceKind::Spin => Some(serde_json::json!({
            "kind": "spin", "omega": [0.3, -0.2, 0.5]
        })),
        ReferenceKind::Sinusoid => {
            let s = Sinusoid::default();
            Some(serde_json::json!({
                "kind": "sinusoid",
                "u": [s.u.x, s.u.y, s.u.z], "amp_u": s.amp_u, "freq_u": s.freq_u,
                "v": [s.v.x, s.v.y, s.v.z], "amp_v": s.amp_v, "freq_v": s.freq_v,
            }))
        }
    }
}

fn run_one(a: RunArgs) -> Result<ExitCode, CliError> {
    use natmo::attitude::track::{LocalAttitude, track};
    let sat = resolve(&a.satellite, &a.robots).map_err(|e| CliError::usage(e.to_string()))?;
    let duration = a.duration.unwrap_or_else(|| sat.census_horizon());
    check(
        duration.is_finite() && duration > 0.0 && duration <= 1e5,
        || format!("--duration: must be a number in (0, 1e5] s, got {duration}"),
    )?;
    let dt =
        a.dt.unwrap_or_else(|| natmo::attitude::RunOptions::for_satellite(&sat, duration, 0.0).dt);
    check(
        dt.is_finite() && dt >= 1e-6 && dt <= duration && duration / dt <= 1e7,
        || format!("--dt: must be in [1e-6, duration] s with at most 1e7 steps, got {dt}"),
    )?;
    let random = census::starts(1, a.seed, 0.5)[0];
    let quat = match &a.quat {
        Some(s) => {
            let q = numbers::<4>(s, "--quat")?;
            natmo::so3::quat_checked(&q, 1e-6)
                .map_err(|e| CliError::usage(format!("--quat {s}: {e}")))?
        }
        None => random.quat,
    };
    let omega = match &a.omega {
        Some(s) => numbers::<3>(s, "--omega")?,
        None => random.omega,
    };
    let start = natmo::attitude::Start { quat, omega };
    let reference = reference_json(a.reference);
    let run = match &a.connect {
        None => track(
            &sat,
            &LocalAttitude { satellite: &sat },
            reference.as_ref(),
            &start,
            dt,
            duration,
        ),
        Some(endpoint) => {
            let client = super::serve::client(endpoint, None, 30.0)?;
            let fb = natmo::bus::RemoteAttitude {
                client: &client,
                satellite: sat.name.clone(),
            };
            let run = track(&sat, &fb, reference.as_ref(), &start, dt, duration);
            if let Some(f) = &run.failure {
                return Err(CliError::usage(format!("--connect {endpoint}: {f}")));
            }
            run
        }
    };
    if let Some(rec) = a.rerun.open("satellite")? {
        natmo::viz::rr::satellite::log_track(&rec, "", &run, &sat.inertia);
        super::close_recording(Some(rec));
    }
    let last = run.samples.last();
    let final_angle = last.map_or(f64::NAN, |s| s.error_angle);
    if a.json {
        let text = serde_json::to_string(&run)
            .map_err(|e| CliError::usage(format!("cannot encode the run: {e}")))?;
        println!("{text}");
    } else {
        println!(
            "satellite {}: {} steps of {:.4} s, error angle {:.3}° at the start of the last step, |omega| {:.2e} rad/s at the end",
            run.satellite,
            run.samples.len(),
            run.dt,
            final_angle.to_degrees(),
            last.map_or(f64::NAN, |s| (s.omega[0].powi(2)
                + s.omega[1].powi(2)
                + s.omega[2].powi(2))
            .sqrt())
        );
    }
    Ok(if final_angle < 1f64.to_radians() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
