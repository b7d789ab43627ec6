//! `natmo cspace URDF --obstacles FILE --goal A,B[,C]`: build the C-space star world of a
//! two- or three-joint arm among workspace obstacles, tune and certify its navigation function, and
//! drive the arm's own dynamics to the goal from random starts, checking every accepted step
//! with parry on the true link shapes.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::Args;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use serde_json::json;

use super::{CliError, TuneArgs};
use natmo::certify::tune;
use natmo::cspace::Scene as ArmScene;
use natmo::cspace::{self, CSpaceOptions};
use natmo::nav::NavigationFunction;
use natmo::robot::{LoadOptions, load};
use natmo::sim::arm::ArmSimOptions;

/// Arguments of `natmo cspace`.
#[derive(Args, Debug)]
pub struct CSpaceArgs {
    /// The URDF file of a two- or three-joint arm with collision geometry.
    pub urdf: PathBuf,
    /// Workspace obstacles (TOML, `[[obstacles]]` tables as in world files, or the older
    /// `[[obstacle]]`; see docs/arms.md).
    #[arg(long)]
    pub obstacles: PathBuf,
    /// Goal configuration `a,b` (`a,b,c` for three joints), rad.
    #[arg(long, value_name = "A,B[,C]", allow_hyphen_values = true)]
    pub goal: String,
    /// One start configuration `a,b` (`a,b,c`) instead of random starts.
    #[arg(long, value_name = "A,B[,C]", allow_hyphen_values = true)]
    pub start: Option<String>,
    /// Random starts in the fitted free space.
    #[arg(long, default_value_t = 100)]
    pub starts: usize,
    /// Seed of the random starts.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Lattice nodes per joint (default 200 for two joints, 64 for three).
    #[arg(long)]
    pub grid: Option<usize>,
    /// Joint-space margin around the sampled collisions, rad (default: two lattice
    /// spacings).
    #[arg(long)]
    pub margin: Option<f64>,
    /// Simulated time limit per run, s.
    #[arg(long, visible_alias = "max-time", default_value_t = 300.0)]
    pub duration: f64,
    /// Print JSON on stdout.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub tune: TuneArgs,
    /// Rerun output: the C-space world (φ, the star C-obstacles, critical points) beside the
    /// arm driven from the first start.
    #[command(flatten)]
    pub rerun: super::RerunArgs,
}

/// Logs the arm in its workspace and the same run as a point of the C-space world.
struct CSpaceLog<'a, const D: usize> {
    arm: natmo::viz::rr::arm::ArmLogger<'a>,
    rec: &'a natmo::viz::rr::RecordingStream,
    every_s: f64,
    last: f64,
    path: Vec<[f32; 3]>,
}

impl<const D: usize> natmo::sim::arm::ArmObserver for CSpaceLog<'_, D> {
    fn observe(&mut self, s: &natmo::sim::arm::ArmSample<'_>) {
        self.arm.observe(s);
        let q: [f64; D] = std::array::from_fn(|i| s.q[i]);
        let p = natmo::viz::rr::p3(&q);
        self.path.push(p);
        if s.t - self.last >= self.every_s {
            self.last = s.t;
            let _ = self.rec.log(
                "cspace/runs/0/robot",
                &natmo::viz::rr::points(D == 2, [p]).with_radius(0.04),
            );
        }
    }
}

fn coords<const D: usize>(s: &str, flag: &str) -> Result<[f64; D], CliError> {
    let names = ["a", "b", "c"][..D].join(",");
    let count = ["", "", "two", "three"][D];
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| CliError::usage(format!("{flag} {s}: expected {count} numbers {names}")))?;
    if v.len() != D || v.iter().any(|x| !x.is_finite()) {
        return Err(CliError::usage(format!(
            "{flag} {s}: expected {count} finite numbers {names}"
        )));
    }
    Ok(std::array::from_fn(|i| v[i]))
}

/// `natmo cspace`. Exit 0 when every run reaches the goal without contact, 1 otherwise, 2
/// for bad input, including C-obstacles that cannot be separated into disjoint stars.
pub fn run(a: CSpaceArgs) -> Result<ExitCode, CliError> {
    if a.grid.is_some_and(|g| g < 8) || a.margin.is_some_and(|m| !(m.is_finite() && m >= 0.0)) {
        return Err(CliError::usage(
            "--grid must be at least 8 and --margin a finite number >= 0",
        ));
    }
    if !(a.duration.is_finite() && a.duration > 0.0) {
        return Err(CliError::usage("--duration: must be a finite number > 0"));
    }
    let arm = load(&a.urdf, &LoadOptions::default()).map_err(|e| CliError::usage(e.to_string()))?;
    let three = arm.n() == 3;
    let goal2 = if three {
        None
    } else {
        Some(coords::<2>(&a.goal, "--goal")?)
    };
    let goal3 = if three {
        Some(coords::<3>(&a.goal, "--goal")?)
    } else {
        None
    };
    let obstacles = cspace::load_obstacles(&a.obstacles).map_err(CliError::usage)?;
    let scene = ArmScene::new(arm, obstacles)
        .map_err(|e| CliError::usage(format!("{}: {e}", a.urdf.display())))?;
    let mut opts = CSpaceOptions {
        margin: a.margin,
        ..CSpaceOptions::default()
    };
    if let Some(g) = a.grid {
        opts.grid = g;
        opts.grid3 = g;
    }
    let t = Instant::now();
    let usage = |e: cspace::CSpaceError| CliError::usage(e.to_string());
    if let Some(goal) = goal3 {
        let cs = cspace::build3(scene, goal, &opts).map_err(usage)?;
        return finish(&a, &cs, goal, t.elapsed().as_secs_f64());
    }
    let goal = goal2.expect("two joints");
    let cs = cspace::build(scene, goal, &opts).map_err(usage)?;
    finish(&a, &cs, goal, t.elapsed().as_secs_f64())
}

fn finish<const D: usize>(
    a: &CSpaceArgs,
    cs: &cspace::CSpaceWorld<D>,
    goal: [f64; D],
    fit_s: f64,
) -> Result<ExitCode, CliError> {
    let lines: Vec<String> = cs
        .info
        .iter()
        .map(|i| {
            let centre: Vec<String> = i.center.iter().map(|c| format!("{c:.3}")).collect();
            format!(
                "  {}: centre ({}), r {:.3}..{:.3}, degree {}, {} nodes, star-shaped rays {:.1}%",
                i.name,
                centre.join(", "),
                i.radius_range[0],
                i.radius_range[1],
                i.degree,
                i.nodes,
                100.0 * i.star_rays
            )
        })
        .collect();
    let t = Instant::now();
    let tuned = tune(&cs.world, &a.tune.options(D)?, &mut |_| {});
    let tune_s = t.elapsed().as_secs_f64();
    let starts: Vec<[f64; D]> = match &a.start {
        Some(s) => {
            let q = coords::<D>(s, "--start")?;
            if !tuned.nav.is_free(&q) {
                return Err(CliError::usage(format!(
                    "--start {s}: not in the fitted free space"
                )));
            }
            vec![q]
        }
        None => {
            let ws = &cs.world.workspace.implicit;
            let (c, r) = (ws.center(), cs.world.workspace.rho);
            let mut rng = StdRng::seed_from_u64(a.seed);
            let mut out = Vec::new();
            let mut tries = 0;
            while out.len() < a.starts && tries < 1000 * a.starts.max(1) {
                tries += 1;
                let q: [f64; D] = std::array::from_fn(|i| c[i] + rng.random_range(-r..r));
                if tuned.nav.is_free(&q) {
                    out.push(q);
                }
            }
            out
        }
    };
    let sim = ArmSimOptions {
        t_max: a.duration,
        tolerance: 1e-3,
        gravity: false,
        sample_dt: 1.0,
        ..ArmSimOptions::default()
    };
    let t = Instant::now();
    let runs: Vec<_> = starts
        .par_iter()
        .map(|s| cspace::drive_scene(&cs.scene, &tuned, *s, &sim))
        .collect();
    let sim_s = t.elapsed().as_secs_f64();
    if let Some(start) = starts.first()
        && let Some(rec) = a.rerun.open(if D == 2 { "cspace" } else { "cspace_3d" })?
    {
        natmo::viz::rr::world::log_world(&rec, "cspace/", &cs.world, &tuned, &Default::default());
        if D == 2 {
            natmo::viz::rr::north_up(&rec, "cspace/runs");
        }
        let target = None;
        let mut l = CSpaceLog::<D> {
            arm: natmo::viz::rr::arm::ArmLogger::new(&rec, "", &cs.scene.arm, target),
            rec: &rec,
            every_s: 0.05,
            last: f64::NEG_INFINITY,
            path: Vec::new(),
        };
        let fine = ArmSimOptions {
            sample_dt: 0.05,
            ..sim.clone()
        };
        cspace::drive_scene_observed(&cs.scene, &tuned, *start, &fine, &mut l);
        let _ = rec.log_static(
            "cspace/runs/0/path",
            &natmo::viz::rr::strips(D == 2, [l.path.clone()]),
        );
        l.arm.finish();
        super::close_recording(Some(rec));
    }
    let reached = runs.iter().filter(|r| r.reached).count();
    let collided = runs.iter().filter(|r| r.collided).count();
    let min_clear = runs
        .iter()
        .map(|r| r.min_clearance)
        .fold(f64::INFINITY, natmo::linalg::nan_min);
    let slowest = runs
        .iter()
        .map(|r| r.time_s)
        .fold(0.0, natmo::linalg::nan_max);
    let gains = cspace::arm_gains(&cs.scene.arm, &tuned);
    let ok = tuned.certified() && collided == 0 && reached == runs.len();
    if a.json {
        println!(
            "{}",
            json!({
                "robot": cs.scene.arm.name, "goal": goal.to_vec(),
                "workspace": cs.world.workspace.spec,
                "c_obstacles": cs.info,
                "spacing": cs.spacing, "lipschitz": cs.lipschitz, "margin": cs.margin,
                "parry_queries": cs.queries, "fit_s": fit_s, "tune_s": tune_s, "sim_s": sim_s,
                "certified": tuned.certified(), "k": tuned.nav.k(), "lambda": tuned.nav.lambda(),
                "form": tuned.nav.form(), "kp": gains.kp, "kd": gains.kd,
                "runs": runs.len(), "reached": reached, "collided": collided,
                "min_clearance": min_clear, "slowest_s": slowest,
            })
        );
    } else {
        println!(
            "{}: {} C-obstacle(s) from {} parry queries in {fit_s:.2} s (h {:.4} rad, L {:.3} m/rad, margin {:.4} rad)",
            cs.scene.arm.name,
            lines.len(),
            cs.queries,
            cs.spacing,
            cs.lipschitz,
            cs.margin
        );
        for l in &lines {
            println!("{l}");
        }
        println!(
            "tuned in {tune_s:.2} s: certified {}, k {}, lambda {:?}, kp {:.3}, kd {:.3}",
            tuned.certified(),
            tuned.nav.k(),
            tuned.nav.lambda(),
            gains.kp,
            gains.kd
        );
        println!(
            "runs: {reached}/{} reached, {collided} collided, min clearance {min_clear:.4} m, slowest {slowest:.1} s ({sim_s:.2} s wall)",
            runs.len()
        );
    }
    Ok(if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
