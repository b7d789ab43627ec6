//! `natmo attitude compare`: the published cases replayed for every controller side by side.
//!
//! - `mst2011`, `mst2011_noise`: Mayhew–Sanfelice–Teel 2011 (as reproduced in Markley &
//!   Crassidis, Example 7.7): J = 10·diag(v), v = [1, 2, 3]/‖·‖, start at rest at the half
//!   turn about v, exactly on the switching surface `q_w = 0`, k_p = k_d = 1, RK4 at
//!   dt = 0.001 s for 70 s; without noise, and with quaternion noise up to 0.2. Their δ = 0
//!   is `quaternion_switch`, their δ = 0.4 is `quaternion_hybrid`.
//! - `lee2010`: Lee–Leok–McClamroch 2010 case II, the attitude part of the upside-down
//!   recovery: `R(0) = [1 0 0; 0 −0.9995 −0.0314; 0 0.0314 −0.9995]` (≈ 178.2° about x; the
//!   printed matrix is orthogonal only to 1.4e-5, so the nearest rotation is used), at rest,
//!   `R_d = I`, J = diag(0.0820, 0.0845, 0.1377), k_R = 8.81, k_Ω = 2.54, 10 s. Published:
//!   `Ψ(0) = 1.995` (as quoted; the matrix gives 1.9995), `Ψ < 1` at 0.88 s — from the full
//!   SE(3) run, whose `R_d` moves with the position loop.

use std::path::Path;

use rayon::prelude::*;
use serde::Serialize;
use serde_json::{Value, json};

use super::run::{RunOptions, RunReport, Start, run};
use super::satellite::{SatelliteError, resolve};
use crate::control::{ControllerName, Reference};
use crate::so3::{Mat3, Vec3, project};

/// One published case.
#[derive(Clone, Debug)]
pub struct Case {
    /// Case name.
    pub name: &'static str,
    /// Satellite (name in `robots/` or bundled).
    pub satellite: &'static str,
    /// One line.
    pub description: &'static str,
    /// The start.
    pub start: Start,
    /// Simulated time, s.
    pub duration: f64,
    /// Step, s.
    pub dt: f64,
    /// Noise bound.
    pub noise: f64,
    /// The published settings and figures.
    pub published: Value,
}

/// The cases, in order.
pub fn cases() -> Vec<Case> {
    let v = Vec3::new(1.0, 2.0, 3.0).normalize();
    let mst = |name, noise, description| Case {
        name,
        satellite: "mst2011",
        description,
        start: Start {
            quat: [0.0, v.x, v.y, v.z],
            omega: [0.0; 3],
        },
        duration: 70.0,
        dt: 1e-3,
        noise,
        published: json!({
            "source": "Mayhew, Sanfelice & Teel, IEEE TAC 56(11) 2011; Markley & Crassidis Example 7.7",
            "J": "10·diag([1,2,3]/‖[1,2,3]‖)",
            "q0": "(v, 0), scalar last: 180° about v, on the switching surface",
            "kp": 1.0, "kd": 1.0, "delta": [0.0, 0.4], "noise_max": 0.2,
            "integration": "RK4, dt = 0.001 s, t_f = 70 s",
        }),
    };
    let r0 = project(&Mat3::new(
        1.0, 0.0, 0.0, 0.0, -0.9995, -0.0314, 0.0, 0.0314, -0.9995,
    ));
    vec![
        mst(
            "mst2011",
            0.0,
            "MST 2011: half turn about v at rest, no noise",
        ),
        mst(
            "mst2011_noise",
            0.2,
            "MST 2011: half turn about v at rest, quaternion noise ≤ 0.2",
        ),
        Case {
            name: "lee2010",
            satellite: "lee2010",
            description: "Lee 2010 case II: upside down (≈178° about x) at rest, R_d = I",
            start: Start::from_rotation(&r0, &Vec3::zeros()),
            duration: 10.0,
            dt: 1e-3,
            noise: 0.0,
            published: json!({
                "source": "Lee, Leok & McClamroch, CDC 2010 (arXiv:1003.2005), via public reimplementations",
                "J": [0.0820, 0.0845, 0.1377], "kR": 8.81, "kOmega": 2.54,
                "psi0": 1.995, "psi_below_1_at_s": 0.88,
                "integration": "ode45, RelTol = AbsTol = 1e-6, 10 s",
            }),
        },
    ]
}

/// One controller in one case.
#[derive(Clone, Debug, Serialize)]
pub struct ControllerRun {
    /// Controller name.
    pub controller: &'static str,
    /// Its measurements.
    #[serde(flatten)]
    pub report: RunReport,
}

/// One case's results.
#[derive(Clone, Debug, Serialize)]
pub struct CaseReport {
    /// Case name.
    pub name: &'static str,
    /// Satellite name.
    pub satellite: String,
    /// One line.
    pub description: &'static str,
    /// Noise bound.
    pub noise: f64,
    /// Step, s.
    pub dt_s: f64,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Lee's `Ψ = ½ tr(I − E)` at the start.
    pub psi0: f64,
    /// What the source reports.
    pub published: Value,
    /// Every controller.
    pub runs: Vec<ControllerRun>,
}

/// Replay the cases named in `only` (all when empty) for `controllers`.
pub fn compare(
    robots_dir: &Path,
    controllers: &[ControllerName],
    only: &[String],
    seed: u64,
) -> Result<Vec<CaseReport>, SatelliteError> {
    let mut out = Vec::new();
    for case in cases() {
        if !only.is_empty() && !only.iter().any(|n| n == case.name) {
            continue;
        }
        let sat = resolve(case.satellite, robots_dir)?;
        let mut opts = RunOptions::for_satellite(&sat, case.duration, case.noise);
        opts.dt = case.dt;
        opts.stop_when_settled = false;
        let reference = Reference::default();
        let runs = controllers
            .iter()
            .copied()
            .filter(|&c| sat.check_controller(c).is_ok())
            .collect::<Vec<_>>()
            .par_iter()
            .map(|&c| ControllerRun {
                controller: c.name(),
                report: run(
                    &sat,
                    &sat.controller(c),
                    &reference,
                    &case.start,
                    &opts,
                    seed,
                ),
            })
            .collect();
        let r0 = crate::so3::quat_to_rotation(&case.start.quat);
        out.push(CaseReport {
            name: case.name,
            satellite: sat.name.clone(),
            description: case.description,
            noise: case.noise,
            dt_s: case.dt,
            duration_s: case.duration,
            psi0: 0.5 * (3.0 - r0.trace()),
            published: case.published,
            runs,
        });
    }
    Ok(out)
}

fn opt(v: Option<f64>) -> String {
    v.map_or("-".into(), |t| format!("{t:.2}"))
}

/// The readable side-by-side tables.
pub fn table(cases: &[CaseReport]) -> String {
    let mut out = String::new();
    for c in cases {
        out += &format!(
            "{} — {}\n  satellite {}, dt = {} s, {} s, noise {}, Ψ(0) = {:.4}\n",
            c.name, c.description, c.satellite, c.dt_s, c.duration_s, c.noise, c.psi0
        );
        out += &format!(
            "  {:<18} {:<11} {:>8} {:>9} {:>10} {:>8} {:>9} {:>9} {:>9}\n",
            "controller",
            "ended at",
            "t(1°) s",
            "t(Ψ<1) s",
            "extra rad",
            "switch",
            "final °",
            "peak N·m",
            "∫|u| N·m·s"
        );
        for r in &c.runs {
            let m = &r.report;
            out += &format!(
                "  {:<18} {:<11} {:>8} {:>9} {:>10.3} {:>8} {:>9.3} {:>9.3} {:>9.3}\n",
                r.controller,
                m.ended_at,
                opt(m.time_to_1deg_s),
                opt(m.time_psi_below_1_s),
                m.extra_angle_rad,
                m.switches,
                m.final_angle_rad.to_degrees(),
                m.peak_torque,
                m.torque_integral
            );
        }
        out.push('\n');
    }
    out
}
