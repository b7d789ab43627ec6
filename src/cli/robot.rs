//! `natmo robot URDF` (kinematics, dynamics and the joint-space census of `φ̂`) and
//! `natmo arm-sim URDF` (the natural-motion law on the arm's own dynamics).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use serde_json::json;

use super::CliError;
use natmo::nav::kinematic::{self, KinCensus, KinCensusOptions, KinematicNav, Task};
use natmo::robot::config::{ArmConfig, read_config};
use natmo::robot::{Arm, LoadOptions};
use natmo::service::arm::{self as arm_service, ArmEntry, ArmRequest};
use natmo::sim::arm::{self, ArmGains, ArmSimOptions};

/// Flags shared by the arm commands.
#[derive(Args, Debug, Clone)]
pub struct ArmArgs {
    /// The URDF file (a `<stem>.arm.toml` beside it gives defaults).
    pub urdf: PathBuf,
    /// End-effector link (default: the .arm.toml's `ee`, else the leaf at the end of the
    /// longest chain of movable joints; the choice is noted on stderr).
    #[arg(long)]
    pub ee: Option<String>,
    /// Resolve `package://NAME/` to DIR (repeatable; tried before ROS_PACKAGE_PATH).
    #[arg(long, value_name = "NAME=DIR")]
    pub package_path: Vec<String>,
    /// Workspace target `x,y,z` of the Hooke potential (base frame, m).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub target: Option<String>,
    /// Print JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `natmo robot`.
#[derive(Args, Debug)]
pub struct RobotArgs {
    #[command(flatten)]
    pub arm: ArmArgs,
    /// Joint configuration `a,b,...` in the order of `joints` (default: zeros).
    #[arg(long, value_name = "A,B,...", allow_hyphen_values = true)]
    pub q: Option<String>,
    /// Run the critical-point census of φ̂ = ½‖g(q) − target‖² in joint space, joint-limit
    /// faces included (needs --target); exit 1 when it finds a spurious minimum, an
    /// unreachable target, a degenerate point or a failed Morse relation.
    #[arg(long)]
    pub census: bool,
    /// Random starts of the census.
    #[arg(long, default_value_t = 400)]
    pub census_starts: usize,
    /// Seed of the census.
    #[arg(long, default_value_t = 1)]
    pub census_seed: u64,
}

/// Arguments of `natmo arm-sim`.
#[derive(Args, Debug)]
pub struct ArmSimArgs {
    #[command(flatten)]
    pub arm: ArmArgs,
    /// Start configuration `a,b,...` (default: the .arm.toml's `home`, else mid-range).
    #[arg(long, value_name = "A,B,...", allow_hyphen_values = true)]
    pub start: Option<String>,
    /// Proportional gain (default: the .arm.toml's, else from the arm's inertia).
    #[arg(long)]
    pub kp: Option<f64>,
    /// Damping gain.
    #[arg(long)]
    pub kd: Option<f64>,
    /// Simulated time limit, s.
    #[arg(long, visible_alias = "max-time", default_value_t = 10.0)]
    pub duration: f64,
    /// `reached` means the end effector within this distance of the target, m.
    #[arg(long, default_value_t = 1e-3)]
    pub tolerance: f64,
    /// Leave the trajectory out of the JSON.
    #[arg(long)]
    pub no_trajectory: bool,
    /// Integrate the arm here and ask the torques of a running `natmo serve` at this endpoint
    /// at every step (the robot's name on the bus is the URDF's file stem).
    #[arg(long, visible_alias = "remote", value_name = "ENDPOINT")]
    pub connect: Option<String>,
    /// Rerun output: the arm posed over time, its target and end-effector path.
    #[command(flatten)]
    pub rerun: super::RerunArgs,
}

fn numbers(s: &str, flag: &str) -> Result<Vec<f64>, CliError> {
    s.split(',')
        .map(str::trim)
        .map(|p| match p.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(CliError::usage(format!(
                "{flag} {s}: \"{p}\" is not a finite number"
            ))),
        })
        .collect()
}

/// Load the arm with its `.arm.toml` and the command-line overrides.
pub fn load_arm(a: &ArmArgs) -> Result<(Arm, ArmConfig), CliError> {
    let (cfg, mut pkgs) = match read_config(&a.urdf).map_err(|e| CliError::usage(e.to_string()))? {
        Some((c, p)) => (c, p),
        None => (ArmConfig::default(), Vec::new()),
    };
    for s in &a.package_path {
        let (n, d) = s
            .split_once('=')
            .filter(|(n, d)| !n.is_empty() && !d.is_empty())
            .ok_or_else(|| CliError::usage(format!("--package-path {s}: expected NAME=DIR")))?;
        pkgs.insert(0, (n.to_string(), PathBuf::from(d)));
    }
    let opts = LoadOptions {
        package_paths: pkgs,
        ee: a.ee.clone().or(cfg.ee.clone()),
        ..Default::default()
    };
    let arm = natmo::robot::load(&a.urdf, &opts).map_err(|e| CliError::usage(e.to_string()))?;
    for n in &arm.notes {
        note!("note: {}: {n}", a.urdf.display());
    }
    Ok((arm, cfg))
}

fn target(a: &ArmArgs, cfg: &ArmConfig) -> Result<Option<[f64; 3]>, CliError> {
    match &a.target {
        Some(s) => {
            let v = numbers(s, "--target")?;
            if v.len() != 3 {
                return Err(CliError::usage(format!("--target {s}: expected x,y,z")));
            }
            Ok(Some([v[0], v[1], v[2]]))
        }
        None => Ok(cfg.target),
    }
}

/// The census of `φ̂` for arms of 1 to 6 joints.
pub fn run_census(nav: &KinematicNav, opts: &KinCensusOptions) -> Result<KinCensus, String> {
    Ok(match nav.arm.n() {
        1 => kinematic::census::<1>(nav, opts),
        2 => kinematic::census::<2>(nav, opts),
        3 => kinematic::census::<3>(nav, opts),
        4 => kinematic::census::<4>(nav, opts),
        5 => kinematic::census::<5>(nav, opts),
        6 => kinematic::census::<6>(nav, opts),
        n => {
            return Err(format!(
                "--census: supported for arms of 1 to 6 joints, this one has {n}"
            ));
        }
    })
}

/// `natmo robot`.
pub fn run(a: RobotArgs) -> Result<ExitCode, CliError> {
    let (arm, cfg) = load_arm(&a.arm)?;
    let q = match &a.q {
        Some(s) => numbers(s, "--q")?,
        None => vec![0.0; arm.n()],
    };
    arm.check_q(&q, "--q").map_err(CliError::usage)?;
    let mut out = serde_json::to_value(arm_service::robot_at(&arm, &q))
        .map_err(|e| CliError::usage(format!("cannot encode the reply: {e}")))?;
    let mut code = ExitCode::SUCCESS;
    let tgt = target(&a.arm, &cfg)?;
    if let Some(t) = tgt {
        let (gains, _) = gains(&arm, &cfg, None, None, None)?;
        let req = ArmRequest {
            q: q.clone(),
            target: Some(t),
            gravity: Some(true),
            ..Default::default()
        };
        let entry = ArmEntry {
            arm: arm.clone(),
            gains,
            config: cfg.clone(),
        };
        let reply = arm_service::arm(&entry, &req, None, &Default::default())
            .map_err(|e| CliError::usage(e.error))?;
        out["arm"] = serde_json::to_value(reply)
            .map_err(|e| CliError::usage(format!("cannot encode the reply: {e}")))?;
    }
    if a.census {
        let t = tgt.ok_or_else(|| {
            CliError::usage("--census: needs --target (or a target in the .arm.toml)")
        })?;
        if a.census_starts == 0 {
            return Err(CliError::usage("--census-starts: must be at least 1"));
        }
        let nav = KinematicNav::new(&arm, Task::Hooke { target: t.into() });
        let opts = KinCensusOptions {
            starts: a.census_starts,
            seed: a.census_seed,
            ..Default::default()
        };
        let c = run_census(&nav, &opts).map_err(CliError::usage)?;
        if !c.holds() {
            code = ExitCode::from(1);
        }
        out["census"] = serde_json::to_value(&c).unwrap_or_default();
        out["critical_points"] = out["census"]["critical_points"].clone();
    }
    if !arm.notes.is_empty() {
        out["notes"] = json!(arm.notes);
    }
    if a.arm.json {
        println!("{out}");
    } else {
        print_human(&arm, &out);
    }
    Ok(code)
}

fn print_human(arm: &Arm, out: &serde_json::Value) {
    println!(
        "robot {} ({} joints, ee link {})",
        arm.name,
        arm.n(),
        arm.links[arm.ee].name
    );
    for d in &arm.dofs {
        println!(
            "  joint {:<24} {:<10} [{}, {}]",
            d.name,
            d.kind.name(),
            d.lower,
            d.upper
        );
    }
    println!("ee at {}", out["ee_xyz"]);
    println!("gravity torques {}", out["gravity"]);
    println!("jacobian (linear rows first):");
    if let Some(rows) = out["jacobian"].as_array() {
        for r in rows {
            println!("  {r}");
        }
    }
    if out.get("arm").is_some() {
        println!("phi {}  tau {}", out["arm"]["phi"], out["arm"]["tau"]);
    }
    if let Some(c) = out.get("census") {
        println!(
            "census: {} critical points, {} inverse-kinematics minima, {} spurious minima, Morse sum {}",
            c["critical_points"]
                .as_array()
                .map(|v| v.len())
                .unwrap_or(0),
            c["ik_solutions"],
            c["spurious_minima"],
            c["morse_sum"]
        );
        println!(
            "  {} faces of the joint box examined, chi = {}",
            c["faces"], c["euler_characteristic"]
        );
        for p in c["critical_points"].as_array().into_iter().flatten() {
            println!(
                "  index {} phi {:.6} q {} singular {} spurious {}{}",
                p["index"],
                p["phi"].as_f64().unwrap_or(f64::NAN),
                p["q"],
                p["singular"],
                p["spurious"],
                match p["limits"].as_array() {
                    Some(l) if !l.is_empty() => format!(
                        " on limits {}",
                        l.iter()
                            .filter_map(|v| v.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                    _ => String::new(),
                }
            );
        }
        for v in c["violations"].as_array().into_iter().flatten() {
            println!("  violation: {}", v.as_str().unwrap_or("?"));
        }
    }
}

/// The gains of a run: the flags', else the `.arm.toml`'s, else the default. The default is
/// `natmo/arm/{robot}`'s (from the inertia at home) without a motion, and with one (`arm-sim`:
/// the start, the target and the tolerance) the gains that settle it in about
/// [`SETTLE_S`] seconds from the inertia along it ([`ArmGains::along_motion`]), returned with
/// the choice so that it can be printed.
fn gains(
    arm: &Arm,
    cfg: &ArmConfig,
    kp: Option<f64>,
    kd: Option<f64>,
    motion: Option<(&[f64], [f64; 3], f64)>,
) -> Result<(ArmGains, Option<arm::GainChoice>), CliError> {
    let (kp, kd) = (kp.or(cfg.kp), kd.or(cfg.kd));
    let (auto, choice) = match (kp.zip(kd), motion) {
        (Some((kp, kd)), _) => (ArmGains { kp, kd }, None),
        (None, Some((start, target, tol))) => {
            match ArmGains::along_motion(arm, start, target, tol, SETTLE_S) {
                Some(c) => (c.gains, Some(c)),
                None => (ArmGains::hooke_default(arm, 3.0), None),
            }
        }
        (None, None) => (ArmGains::hooke_default(arm, 3.0), None),
    };
    let g = ArmGains {
        kp: kp.unwrap_or(auto.kp),
        kd: kd.unwrap_or(auto.kd),
    };
    if !(g.kp.is_finite() && g.kp > 0.0 && g.kd.is_finite() && g.kd >= 0.0) {
        return Err(CliError::usage(
            "--kp/--kd: must be finite, kp > 0 and kd >= 0",
        ));
    }
    Ok((g, choice))
}

/// The settling time `arm-sim`'s default gains aim at, s.
pub const SETTLE_S: f64 = 3.0;

/// `natmo arm-sim`.
pub fn run_sim(a: ArmSimArgs) -> Result<ExitCode, CliError> {
    let (arm, cfg) = load_arm(&a.arm)?;
    let t = target(&a.arm, &cfg)?
        .ok_or_else(|| CliError::usage("--target: required (or a target in the .arm.toml)"))?;
    let start = match &a.start {
        Some(s) => numbers(s, "--start")?,
        None => cfg.home.clone().unwrap_or_else(|| arm.home()),
    };
    arm.check_q(&start, "--start").map_err(CliError::usage)?;
    if !(a.duration.is_finite() && a.duration > 0.0 && a.tolerance.is_finite() && a.tolerance > 0.0)
    {
        return Err(CliError::usage(
            "--duration, --tolerance: must be finite numbers > 0",
        ));
    }
    let (g, choice) = gains(&arm, &cfg, a.kp, a.kd, Some((&start, t, a.tolerance)))?;
    if let Some(c) = &choice {
        note!("note: {}: {}", a.arm.urdf.display(), c.describe());
    }
    let nav = KinematicNav::new(&arm, Task::Hooke { target: t.into() });
    let opts = ArmSimOptions {
        t_max: a.duration,
        tolerance: a.tolerance,
        ..Default::default()
    };
    let rec = a.rerun.open("arm")?;
    let mut logger = rec
        .as_ref()
        .map(|r| natmo::viz::rr::arm::ArmLogger::new(r, "", &arm, Some(t)));
    let mut none = NoLog;
    let obs: &mut dyn arm::ArmObserver = match logger.as_mut() {
        Some(l) => l,
        None => &mut none,
    };
    let mut run = match &a.connect {
        None => {
            let ctl = arm::NaturalMotionArm {
                arm: &arm,
                pot: &nav,
                gains: g,
                gravity: opts.gravity,
            };
            arm::simulate_observed(&arm, &ctl, &nav, &start, &opts, None, obs)
        }
        Some(endpoint) => {
            let name = a
                .arm
                .urdf
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let client = super::serve::client(endpoint, None, 30.0)?;
            let ctl = natmo::bus::RemoteArm {
                client: &client,
                robot: name,
                target: t,
                gravity: opts.gravity,
                // Gains of the command's own choice (along the motion) are sent: the
                // service, which sees no motion, would default to others.
                kp: a.kp.or(cfg.kp.is_none().then_some(g.kp)),
                kd: a.kd.or(cfg.kd.is_none().then_some(g.kd)),
            };
            let run = arm::simulate_observed(&arm, &ctl, &nav, &start, &opts, None, obs);
            if let Some(f) = &run.failure {
                return Err(CliError::usage(format!("--connect {endpoint}: {f}")));
            }
            run
        }
    };
    if let Some(l) = logger {
        l.finish();
    }
    super::close_recording(rec);
    if a.no_trajectory {
        run.trajectory.clear();
    }
    if a.arm.json {
        let mut out =
            json!({"robot": arm.name, "target": t, "kp": g.kp, "kd": g.kd, "runs": [run]});
        if let Some(c) = &choice {
            out["gains_note"] = json!(c.describe());
        }
        println!("{out}");
    } else {
        println!(
            "{}: reached {} in {:.3} s ({} steps), final error {:.2e} m, q {:?}",
            arm.name, run.reached, run.time_s, run.steps, run.error, run.q
        );
    }
    Ok(if run.reached {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

struct NoLog;

impl arm::ArmObserver for NoLog {
    fn observe(&mut self, _: &arm::ArmSample<'_>) {}
}
