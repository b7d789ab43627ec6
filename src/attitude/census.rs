//! `natmo attitude census`: Monte-Carlo over Haar-random initial attitudes and random
//! angular velocities, the same starts for every controller, in parallel (rayon).
//!
//! The property checked (exit 1 when it fails): without noise, the paper's `modified_trace`
//! brings every start to the identity; any start that does not is listed with its initial
//! state.

use std::collections::BTreeMap;

use rand::SeedableRng;
use rand::rngs::StdRng;
use rayon::prelude::*;
use serde::Serialize;

use super::run::{RunOptions, RunReport, Start, run};
use super::satellite::Satellite;
use crate::control::{ControllerName, Reference};
use crate::so3::{quat_to_rotation, random_in_ball, random_quat, rows};

/// Census settings.
#[derive(Clone, Debug)]
pub struct CensusOptions {
    /// Number of starts.
    pub samples: usize,
    /// Seed of the starts (and of the noise).
    pub seed: u64,
    /// Attitude measurement noise bound (quaternion perturbation, see [`mod@super::run`]).
    pub noise: f64,
    /// Controllers to run.
    pub controllers: Vec<ControllerName>,
    /// Simulated time per run, s.
    pub duration: f64,
    /// Initial rates are uniform in the ball of this radius, rad/s.
    pub omega_max: f64,
    /// The reference (default: constant identity).
    pub reference: Reference,
    /// Step override, s (default from the satellite).
    pub dt: Option<f64>,
    /// Stop a noise-free run once settled.
    pub stop_when_settled: bool,
    /// A run ended at the identity when its final error angle is below this, rad.
    pub tolerance: f64,
}

impl Default for CensusOptions {
    fn default() -> Self {
        CensusOptions {
            samples: 1000,
            seed: 0,
            noise: 0.0,
            controllers: ControllerName::CONTRACT.to_vec(),
            duration: super::satellite::MIN_HORIZON_S,
            omega_max: 0.5,
            reference: Reference::default(),
            dt: None,
            stop_when_settled: true,
            tolerance: 1f64.to_radians(),
        }
    }
}

/// A run that did not end at the identity.
#[derive(Clone, Debug, Serialize)]
pub struct Failure {
    /// Index of the start.
    pub sample: usize,
    /// Initial attitude `[w, x, y, z]`.
    pub quat: [f64; 4],
    /// Initial attitude as rows.
    #[serde(rename = "R")]
    pub r: [[f64; 3]; 3],
    /// Initial body rate, rad/s.
    pub omega: [f64; 3],
    /// Where it ended.
    pub ended_at: &'static str,
    /// Final error angle, rad.
    pub final_angle_rad: f64,
}

/// One controller's census.
#[derive(Clone, Debug, Serialize)]
pub struct ControllerCensus {
    /// Controller name.
    pub name: &'static str,
    /// Runs.
    pub runs: usize,
    /// Runs that ended at the identity.
    pub converged: usize,
    /// Runs by end state.
    pub ended_at: BTreeMap<&'static str, usize>,
    /// Median time to stay within 1° (over converged runs), s.
    pub median_time_to_1deg_s: Option<f64>,
    /// Median angle travelled beyond the geodesic, rad.
    pub median_extra_angle_rad: f64,
    /// Runs whose error rotated net through a half turn ([`RunReport::unwound`]).
    pub unwound: usize,
    /// Median number of switches.
    pub median_switches: f64,
    /// Largest number of switches in one run.
    pub max_switches: usize,
    /// Median peak torque, N·m.
    pub median_peak_torque: f64,
    /// Runs that did not end at the identity (all of them).
    pub failures_total: usize,
    /// The first 20 of those, with their initial states.
    pub failures: Vec<Failure>,
    /// Indices of the starts whose runs ended `unsettled` (all of them; see
    /// [`cover_unsettled`]).
    #[serde(skip)]
    pub unsettled_samples: Vec<usize>,
    /// Where every run ended and whether it unwound, in the order of the starts (for
    /// pictures).
    #[serde(skip)]
    pub per_run: Vec<(&'static str, bool)>,
}

/// The census of one satellite.
#[derive(Clone, Debug, Serialize)]
pub struct CensusReport {
    /// Satellite name.
    pub satellite: String,
    /// Starts.
    pub samples: usize,
    /// Seed.
    pub seed: u64,
    /// Noise bound.
    pub noise: f64,
    /// Simulated time per run, s.
    pub duration_s: f64,
    /// Time constant of the slowest mode of the modified-trace loop at the identity, s
    /// (the default horizon is ten of them, at least 20 s).
    pub slowest_time_constant_s: f64,
    /// Step, s.
    pub dt_s: f64,
    /// Initial rate bound, rad/s.
    pub omega_max: f64,
    /// `identity` means a final error angle below this, degrees.
    pub tolerance_deg: f64,
    /// Per controller.
    pub controllers: Vec<ControllerCensus>,
}

impl CensusReport {
    /// Whether the property holds: without noise, `modified_trace` (when run) reached the
    /// identity from every start.
    pub fn property_holds(&self) -> bool {
        self.noise > 0.0
            || self
                .controllers
                .iter()
                .filter(|c| c.name == ControllerName::ModifiedTrace.name())
                .all(|c| c.converged == c.runs)
    }
}

/// The starts: Haar-random attitudes (as quaternions of random sign, uniform on S³) and
/// rates uniform in the ball of radius `omega_max`, reproducible from `seed`.
pub fn starts(samples: usize, seed: u64, omega_max: f64) -> Vec<Start> {
    let mut rng = StdRng::seed_from_u64(seed);
    (0..samples)
        .map(|_| {
            let quat = random_quat(&mut rng);
            let w = random_in_ball(&mut rng, omega_max);
            Start {
                quat,
                omega: [w.x, w.y, w.z],
            }
        })
        .collect()
}

use crate::stats::median;

/// The noise seed of run `i` of controller `c`.
fn run_seed(seed: u64, i: usize, c: usize) -> u64 {
    seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ ((c as u64) << 56)
}

fn run_options(sat: &Satellite, o: &CensusOptions, duration: f64) -> RunOptions {
    let mut ro = RunOptions::for_satellite(sat, duration, o.noise);
    if let Some(dt) = o.dt {
        ro.dt = dt;
    }
    ro.stop_when_settled = o.stop_when_settled;
    ro.tolerance = o.tolerance;
    ro
}

/// A horizon that lets the runs a census left `unsettled` settle.
#[derive(Clone, Debug, Serialize)]
pub struct Cover {
    /// Runs that had ended unsettled (all controllers).
    pub runs: usize,
    /// The horizon at which every one of them ended somewhere (at the identity or at a
    /// critical point), s; `None` when [`COVER_LIMIT_S`] did not suffice.
    pub duration_s: Option<f64>,
    /// Of those runs, how many ended at the identity at that horizon.
    pub reached_identity: usize,
}

/// The longest horizon [`cover_unsettled`] tries, s.
pub const COVER_LIMIT_S: f64 = 1e5;

/// Run every start that ended `unsettled` in `report` again (same controller, start and
/// noise seed), doubling the horizon until each ends settled; `None` when none was
/// unsettled.
pub fn cover_unsettled(sat: &Satellite, o: &CensusOptions, report: &CensusReport) -> Option<Cover> {
    let jobs: Vec<(usize, usize)> = report
        .controllers
        .iter()
        .enumerate()
        .flat_map(|(c, cc)| cc.unsettled_samples.iter().map(move |&i| (c, i)))
        .collect();
    if jobs.is_empty() {
        return None;
    }
    let starts = starts(o.samples, o.seed, o.omega_max);
    let controllers: Vec<_> = o.controllers.iter().map(|&c| sat.controller(c)).collect();
    let mut duration = o.duration;
    while duration < COVER_LIMIT_S {
        duration = (2.0 * duration).min(COVER_LIMIT_S);
        let ro = run_options(sat, o, duration);
        let ends: Vec<&'static str> = jobs
            .par_iter()
            .map(|&(c, i)| {
                run(
                    sat,
                    &controllers[c],
                    &o.reference,
                    &starts[i],
                    &ro,
                    run_seed(o.seed, i, c),
                )
                .ended_at
            })
            .collect();
        let unsettled = super::run::EndState::Unsettled.name();
        if ends.iter().all(|e| *e != unsettled) {
            return Some(Cover {
                runs: jobs.len(),
                duration_s: Some(duration),
                reached_identity: ends
                    .iter()
                    .filter(|e| **e == super::run::EndState::Identity.name())
                    .count(),
            });
        }
    }
    Some(Cover {
        runs: jobs.len(),
        duration_s: None,
        reached_identity: 0,
    })
}

/// Run the census; `progress` (if any) is called once per finished run, from the worker
/// threads.
pub fn census(
    sat: &Satellite,
    o: &CensusOptions,
    progress: Option<&(dyn Fn() + Sync)>,
) -> CensusReport {
    let ro = run_options(sat, o, o.duration);
    let starts = starts(o.samples, o.seed, o.omega_max);
    let controllers: Vec<_> = o.controllers.iter().map(|&c| sat.controller(c)).collect();
    let jobs: Vec<(usize, usize)> = (0..controllers.len())
        .flat_map(|c| (0..starts.len()).map(move |i| (c, i)))
        .collect();
    let reports: Vec<RunReport> = jobs
        .par_iter()
        .map(|&(c, i)| {
            let r = run(
                sat,
                &controllers[c],
                &o.reference,
                &starts[i],
                &ro,
                run_seed(o.seed, i, c),
            );
            if let Some(p) = progress {
                p();
            }
            r
        })
        .collect();
    let per = starts.len();
    let summaries = o
        .controllers
        .iter()
        .enumerate()
        .map(|(c, name)| {
            let rs = &reports[c * per..(c + 1) * per];
            let mut ended_at = BTreeMap::new();
            for r in rs {
                *ended_at.entry(r.ended_at).or_insert(0) += 1;
            }
            let failures_all: Vec<Failure> = rs
                .iter()
                .enumerate()
                .filter(|(_, r)| !r.converged)
                .map(|(i, r)| Failure {
                    sample: i,
                    quat: starts[i].quat,
                    r: rows(&quat_to_rotation(&starts[i].quat)),
                    omega: starts[i].omega,
                    ended_at: r.ended_at,
                    final_angle_rad: r.final_angle_rad,
                })
                .collect();
            let switches: Vec<f64> = rs.iter().map(|r| r.switches as f64).collect();
            ControllerCensus {
                name: name.name(),
                runs: rs.len(),
                converged: rs.iter().filter(|r| r.converged).count(),
                ended_at,
                median_time_to_1deg_s: median(rs.iter().filter_map(|r| r.time_to_1deg_s).collect()),
                median_extra_angle_rad: median(rs.iter().map(|r| r.extra_angle_rad).collect())
                    .unwrap_or(0.0),
                unwound: rs.iter().filter(|r| r.unwound).count(),
                median_switches: median(switches).unwrap_or(0.0),
                max_switches: rs.iter().map(|r| r.switches).max().unwrap_or(0),
                median_peak_torque: median(rs.iter().map(|r| r.peak_torque).collect())
                    .unwrap_or(0.0),
                failures_total: failures_all.len(),
                unsettled_samples: failures_all
                    .iter()
                    .filter(|f| f.ended_at == super::run::EndState::Unsettled.name())
                    .map(|f| f.sample)
                    .collect(),
                failures: failures_all.into_iter().take(20).collect(),
                per_run: rs.iter().map(|r| (r.ended_at, r.unwound)).collect(),
            }
        })
        .collect();
    CensusReport {
        satellite: sat.name.clone(),
        samples: o.samples,
        seed: o.seed,
        noise: o.noise,
        duration_s: o.duration,
        slowest_time_constant_s: 1.0 / sat.slowest_rate(),
        dt_s: ro.dt,
        omega_max: o.omega_max,
        tolerance_deg: o.tolerance.to_degrees(),
        controllers: summaries,
    }
}

/// The readable table.
pub fn table(r: &CensusReport) -> String {
    let mut out = format!(
        "attitude census: satellite {}, {} starts (seed {}), |ω₀| ≤ {} rad/s, noise {}, {} s at dt = {:.4} s (slowest time constant {:.2} s), identity within {}°\n",
        r.satellite,
        r.samples,
        r.seed,
        r.omega_max,
        r.noise,
        r.duration_s,
        r.dt_s,
        r.slowest_time_constant_s,
        r.tolerance_deg
    );
    out += &format!(
        "{:<18} {:>11} {:>8} {:>9} {:>8} {:>7} {:>7} {:>9}  ended at\n",
        "controller",
        "converged",
        "t(1°) s",
        "extra rad",
        "unwound",
        "switch",
        "max sw",
        "peak N·m"
    );
    for c in &r.controllers {
        let ends: Vec<String> = c.ended_at.iter().map(|(k, v)| format!("{k} {v}")).collect();
        out += &format!(
            "{:<18} {:>11} {:>8} {:>9.3} {:>8} {:>7} {:>7} {:>9.3}  {}\n",
            c.name,
            format!("{}/{}", c.converged, c.runs),
            c.median_time_to_1deg_s
                .map_or("-".into(), |t| format!("{t:.2}")),
            c.median_extra_angle_rad,
            c.unwound,
            c.median_switches,
            c.max_switches,
            c.median_peak_torque,
            ends.join(", ")
        );
    }
    out
}
