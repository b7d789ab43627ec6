//! Theorem 1 the way a sceptic would check it, and the baselines' known failure modes:
//! - census on ≥ 500 Haar-random starts: the modified trace reaches the identity from every
//!   one (any that does not is reported with its initial state), regulating and tracking;
//! - the four critical points are equilibria, and leave for the identity when perturbed;
//! - unwinding of the fixed-sign quaternion PD; chattering of the memoryless switch under
//!   noise (and none for the hysteresis); the Euler-angle chart's singularity; the plain
//!   trace stuck on a half turn; the synergistic hybrid leaving φ_T's critical points.

use std::path::Path;

use natmo::attitude::census::{CensusOptions, CensusReport, census};
use natmo::attitude::compare::compare;
use natmo::attitude::run::{RunOptions, Start, run};
use natmo::attitude::{Satellite, resolve};
use natmo::control::{ControllerName, Reference, Sinusoid};
use natmo::so3::*;

fn sat(name: &str) -> Satellite {
    resolve(name, Path::new("robots")).expect("bundled satellite")
}

fn failures(r: &CensusReport, name: ControllerName) -> String {
    let c = r
        .controllers
        .iter()
        .find(|c| c.name == name.name())
        .unwrap();
    let list: Vec<String> = c
        .failures
        .iter()
        .map(|f| {
            format!(
                "start {} quat {:?} omega {:?} → {}",
                f.sample, f.quat, f.omega, f.ended_at
            )
        })
        .collect();
    format!(
        "{} of {} failed: {}",
        c.failures_total,
        c.runs,
        list.join("; ")
    )
}

fn get(r: &CensusReport, name: ControllerName) -> &natmo::attitude::census::ControllerCensus {
    r.controllers
        .iter()
        .find(|c| c.name == name.name())
        .unwrap()
}

#[test]
fn modified_trace_reaches_the_identity_from_every_start() {
    let lee = sat("lee2010");
    let o = CensusOptions {
        samples: 600,
        seed: 11,
        controllers: vec![ControllerName::ModifiedTrace, ControllerName::Hybrid],
        omega_max: 2.0,
        ..CensusOptions::default()
    };
    let r = census(&lee, &o, None);
    assert!(
        r.property_holds(),
        "lee2010: {}",
        failures(&r, ControllerName::ModifiedTrace)
    );
    assert_eq!(
        get(&r, ControllerName::Hybrid).converged,
        600,
        "{}",
        failures(&r, ControllerName::Hybrid)
    );

    // The slow MST body needs longer; same property.
    let mst = sat("mst2011");
    let o = CensusOptions {
        samples: 500,
        seed: 12,
        controllers: vec![ControllerName::ModifiedTrace],
        duration: 250.0,
        ..CensusOptions::default()
    };
    let r = census(&mst, &o, None);
    assert!(
        r.property_holds(),
        "mst2011: {}",
        failures(&r, ControllerName::ModifiedTrace)
    );
}

#[test]
fn modified_trace_tracks_a_time_varying_reference_from_every_start() {
    let lee = sat("lee2010");
    let o = CensusOptions {
        samples: 500,
        seed: 13,
        controllers: vec![ControllerName::ModifiedTrace],
        reference: Reference::Sinusoid(Sinusoid::default()),
        ..CensusOptions::default()
    };
    let r = census(&lee, &o, None);
    assert!(
        r.property_holds(),
        "tracking: {}",
        failures(&r, ControllerName::ModifiedTrace)
    );
    let spin = CensusOptions {
        reference: Reference::Spin {
            r0: exp(&Vec3::new(0.5, 0.2, -0.4)),
            omega: Vec3::new(0.3, -0.2, 0.5),
        },
        ..o
    };
    let r = census(&lee, &spin, None);
    assert!(
        r.property_holds(),
        "spin: {}",
        failures(&r, ControllerName::ModifiedTrace)
    );
}

#[test]
fn the_critical_points_are_equilibria_that_almost_every_perturbation_leaves() {
    let lee = sat("lee2010");
    let ctrl = lee.controller(ControllerName::ModifiedTrace);
    let mut opts = RunOptions::for_satellite(&lee, 40.0, 0.0);
    opts.stop_when_settled = true;
    let reference = Reference::default();
    for i in 0..3 {
        let c = lee.potential.half_turn(i);
        let exact = run(
            &lee,
            &ctrl,
            &reference,
            &Start::from_rotation(&c, &Vec3::zeros()),
            &opts,
            0,
        );
        assert_eq!(
            exact.ended_at,
            format!("critical_{}", i + 1),
            "half turn {i}"
        );
        let nudged = c * exp(&Vec3::new(1e-6, -2e-6, 1.5e-6));
        let away = run(
            &lee,
            &ctrl,
            &reference,
            &Start::from_rotation(&nudged, &Vec3::zeros()),
            &opts,
            0,
        );
        assert!(
            away.converged,
            "perturbed half turn {i} ended at {}",
            away.ended_at
        );
        // The synergistic hybrid does not even stay at the exact critical point: another member
        // of its family is lower there, so it starts on that one.
        let hybrid = lee.controller(ControllerName::Hybrid);
        let h = run(
            &lee,
            &hybrid,
            &reference,
            &Start::from_rotation(&c, &Vec3::zeros()),
            &opts,
            0,
        );
        assert!(h.converged, "hybrid from half turn {i}: {h:?}");
    }
}

#[test]
fn fixed_sign_quaternion_pd_unwinds() {
    let lee = sat("lee2010");
    let o = CensusOptions {
        samples: 500,
        seed: 14,
        omega_max: 0.0,
        controllers: vec![
            ControllerName::ModifiedTrace,
            ControllerName::QuaternionFixed,
        ],
        ..CensusOptions::default()
    };
    let r = census(&lee, &o, None);
    let (mt, qf) = (
        get(&r, ControllerName::ModifiedTrace),
        get(&r, ControllerName::QuaternionFixed),
    );
    // Half of the Haar quaternions have q_w < 0; the fixed sign drives those the long way.
    assert!(
        qf.unwound > 175 && qf.unwound < 325,
        "quaternion_fixed unwound {}",
        qf.unwound
    );
    assert_eq!(mt.unwound, 0, "modified_trace unwound {}", mt.unwound);
    // A 30° error lifted to q_w < 0 travels 330°.
    let start = Start {
        quat: {
            let q = rotation_to_quat(&exp(&Vec3::new(0.0, 30f64.to_radians(), 0.0)));
            q.map(|v| -v)
        },
        omega: [0.0; 3],
    };
    let opts = RunOptions::for_satellite(&lee, 20.0, 0.0);
    let fixed = run(
        &lee,
        &lee.controller(ControllerName::QuaternionFixed),
        &Reference::default(),
        &start,
        &opts,
        0,
    );
    let paper = run(
        &lee,
        &lee.controller(ControllerName::ModifiedTrace),
        &Reference::default(),
        &start,
        &opts,
        0,
    );
    assert!(
        fixed.unwound && fixed.travelled_angle_rad > 330f64.to_radians() - 0.05,
        "{fixed:?}"
    );
    assert!(
        !paper.unwound && paper.travelled_angle_rad < 30f64.to_radians() + 0.05,
        "{paper:?}"
    );
}

#[test]
fn memoryless_switch_chatters_under_noise_and_hysteresis_does_not() {
    // Mayhew–Sanfelice–Teel 2011: start on the switching surface, noise up to 0.2.
    let cases = compare(
        Path::new("robots"),
        &[
            ControllerName::QuaternionSwitch,
            ControllerName::QuaternionHybrid,
            ControllerName::Trace,
        ],
        &["mst2011_noise".into(), "mst2011".into()],
        7,
    )
    .unwrap();
    let noisy = cases.iter().find(|c| c.name == "mst2011_noise").unwrap();
    let switch = noisy
        .runs
        .iter()
        .find(|r| r.controller == "quaternion_switch")
        .unwrap();
    let hybrid = noisy
        .runs
        .iter()
        .find(|r| r.controller == "quaternion_hybrid")
        .unwrap();
    assert!(
        switch.report.switches > 100,
        "memoryless switch: {} switches",
        switch.report.switches
    );
    assert!(
        hybrid.report.switches <= 2,
        "hysteresis: {} switches",
        hybrid.report.switches
    );
    // Chattering holds the body near the half turn: it leaves it later.
    let t = |r: &natmo::attitude::compare::ControllerRun| r.report.time_psi_below_1_s.unwrap();
    assert!(
        t(switch) > t(hybrid) + 1.0,
        "switch {} s vs hysteresis {} s",
        t(switch),
        t(hybrid)
    );
    // Without noise the plain trace never leaves the half turn: it is one of its critical points.
    let clean = cases.iter().find(|c| c.name == "mst2011").unwrap();
    let trace = clean.runs.iter().find(|r| r.controller == "trace").unwrap();
    assert_eq!(trace.report.ended_at, "half_turn");
    assert_eq!(trace.report.peak_torque, 0.0);
}

#[test]
fn euler_angle_pd_is_singular_at_gimbal_lock() {
    let lee = sat("lee2010");
    let euler = lee.controller(ControllerName::Euler);
    let paper = lee.controller(ControllerName::ModifiedTrace);
    let reference = Reference::default().sample(0.0);
    let mem = euler.init(&Mat3::identity(), &[1.0, 0.0, 0.0, 0.0]);
    // Two attitudes 2e-4 rad apart across pitch = 90°: the chart flips roll and yaw by π, and
    // the Euler torque jumps by O(k_p).
    let lock = exp(&Vec3::new(0.0, std::f64::consts::FRAC_PI_2, 0.0));
    let a = lock * exp(&Vec3::new(0.0, 1e-4, 0.0));
    let b = lock * exp(&Vec3::new(0.0, -1e-4, 0.0));
    assert!(distance(&a, &b) < 2.1e-4);
    let w = Vec3::zeros();
    let jump =
        (euler.torque(&mem, &a, &w, &reference) - euler.torque(&mem, &b, &w, &reference)).norm();
    let smooth =
        (paper.torque(&mem, &a, &w, &reference) - paper.torque(&mem, &b, &w, &reference)).norm();
    assert!(jump > 0.5 * lee.stiffness, "Euler torque jump {jump}");
    assert!(
        smooth < 1e-3 * lee.stiffness,
        "modified trace torque change {smooth}"
    );
    // At the lock, 1° of measurement noise makes the Euler chart (and torque) jump back and
    // forth until the body has moved away; the smooth laws never jump.
    let start = Start::from_rotation(&lock, &Vec3::zeros());
    let mut opts = RunOptions::for_satellite(&lee, 5.0, 1e-2);
    opts.dt = 1e-3;
    let mut jumps = 0;
    for seed in 0..20 {
        let r = run(&lee, &euler, &Reference::default(), &start, &opts, seed);
        jumps += r.switches;
        let p = run(&lee, &paper, &Reference::default(), &start, &opts, seed);
        assert_eq!(p.switches, 0);
        assert!(r.converged && p.converged);
    }
    eprintln!("Euler chart jumps from the lock over 20 noisy runs: {jumps}");
    assert!(jumps >= 20, "Euler chart jumps: {jumps}");
}
