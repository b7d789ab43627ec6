//! Actuation limits: the plant's limits bind every law; the navigation-function laws under
//! limits keep what they claim (docs: `natmo::sim::limited`); the path tracker follows a
//! path within them; `[limits]` in world files and `--a-max`/`--v-max` reach the runs.

use std::path::Path;
use std::process::Command;

use natmo::certify::Tuned;
use natmo::nav::NavigationFunction;
use natmo::planner::Problem;
use natmo::planner::execute::{Tracker, track};
use natmo::sim::governor::Governor;
use natmo::sim::limited::{GradientBound, Law, Limited};
use natmo::sim::{Sample, SimOptions, random_free_starts, simulate_observed};
use natmo::world::{Actuation, AnyWorld, World};

fn load2(path: &str) -> World<2> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    match natmo::world::load(&root.join(path)).unwrap() {
        AnyWorld::D2(w) => w,
        AnyWorld::D3(_) => panic!("{path} is 3-D"),
    }
}

fn tuned(w: &World<2>) -> Tuned<2> {
    let t = crate::common::tuned(w);
    assert!(t.certified(), "{}", w.name);
    t
}

const LIMITS: Actuation = Actuation {
    acceleration: Some(1.0),
    speed: Some(1.0),
};

/// Run `law` from `n` starts for at most `t_max` s, returning each run with its samples.
fn runs(
    w: &World<2>,
    t: &Tuned<2>,
    law: Law,
    n: usize,
    t_max: f64,
) -> Vec<(natmo::sim::Run, Vec<Sample<2>>, f64)> {
    let bound = GradientBound::sample(&t.nav, t.region.lo, t.region.hi, 20_000, 0, 0.25);
    let starts = random_free_starts(w, &t.nav, t.region.lo, t.region.hi, n, 7, 1e-2);
    let clearance = |q: &[f64; 2]| w.clearance(q).0;
    starts
        .iter()
        .map(|s| {
            let phi0 = t.nav.value(s);
            let c = |q: &[f64]| w.clearance(&[q[0], q[1]]).0;
            let f = Limited::new(&t.nav, t.kp, t.kd, LIMITS, law, &bound, phi0).with_clearance(&c);
            let o = SimOptions {
                kp: t.kp,
                kd: t.kd,
                max_time_s: t_max,
                limits: LIMITS,
                record: false,
                ..Default::default()
            };
            let mut samples: Vec<Sample<2>> = Vec::new();
            let r = simulate_observed(&f, w.destination, &clearance, s, &o, &mut samples);
            (r, samples, phi0)
        })
        .collect()
}

/// `W = φ + |q̇|²/(2K_p)` with the law's own gains at each sample.
fn energies(t: &Tuned<2>, law: Law, phi0: f64, samples: &[Sample<2>]) -> Vec<f64> {
    let bound = GradientBound::sample(&t.nav, t.region.lo, t.region.hi, 20_000, 0, 0.25);
    let f = Limited::new(&t.nav, t.kp, t.kd, LIMITS, law, &bound, phi0);
    samples
        .iter()
        .map(|s| {
            let (kp, _) = f.gains(s.phi, &s.dq);
            s.phi + s.dq.iter().map(|v| v * v).sum::<f64>() / (2.0 * kp)
        })
        .collect()
}

#[test]
fn the_gain_laws_never_need_clipping_and_their_energy_never_rises() {
    for path in ["worlds/me570.toml", "worlds/star_ellipses.toml"] {
        let w = load2(path);
        let t = tuned(&w);
        for law in [Law::Apriori, Law::Energy] {
            for (r, samples, phi0) in runs(&w, &t, law, 12, 40.0) {
                assert!(!r.collided, "{path} {law:?}: {r:?}");
                assert!(r.max_u <= 1.0 + 1e-12, "{path} {law:?}: peak {}", r.max_u);
                assert!(
                    r.max_speed <= 1.0 + 1e-5,
                    "{path} {law:?}: speed {}",
                    r.max_speed
                );
                assert_eq!(r.saturated_s, 0.0, "{path} {law:?}: the plant clipped");
                // The derivation: W never rises (to the integrator's accuracy).
                let e = energies(&t, law, phi0, &samples);
                for (i, p) in e.windows(2).enumerate() {
                    assert!(
                        p[1] <= p[0] + 1e-7 * p[0].max(1e-3),
                        "{path} {law:?}: W rose from {} to {} at sample {i} of {:?}",
                        p[0],
                        p[1],
                        r.start
                    );
                }
                assert!(e[0] < 1.0);
            }
        }
    }
}

#[test]
fn the_speed_law_arrives_within_the_limits_without_contact() {
    // star_boxes is left out on purpose: its star-to-sphere map has shells where ‖∇φ‖ reaches
    // 1e11 next to the fitted envelopes, and from some starts this law (measured, not
    // proved) is carried into an envelope there (docs/arena/README.md gives the figures).
    for path in [
        "worlds/me570.toml",
        "worlds/star_ellipses.toml",
        "tests/data/worlds/gap.toml",
    ] {
        let w = load2(path);
        let t = tuned(&w);
        for (r, samples, _) in runs(&w, &t, Law::Speed, 20, 300.0) {
            assert!(
                r.reached && !r.collided,
                "{path}: {:?} reached {} collided {} t {}",
                r.start,
                r.reached,
                r.collided,
                r.time_s
            );
            assert!(r.max_u <= 1.0 + 1e-12, "{path}: peak {}", r.max_u);
            assert!(r.max_speed <= 1.0 + 1e-6, "{path}: speed {}", r.max_speed);
            // φ falls along the motion (after the first instants from rest).
            // The claim is measured, not proved: φ may rise while the velocity loop turns the
            // motion onto the field; it ends at the goal.
            assert!(samples.last().unwrap().phi < samples[0].phi, "{path}");
        }
    }
}

#[test]
fn the_governor_keeps_its_invariant_and_the_limits_at_every_step() {
    // star_boxes included: the governor never leaves the ball of its reference's clearance.
    for path in [
        "worlds/me570.toml",
        "worlds/star_boxes.toml",
        "tests/data/worlds/gap.toml",
    ] {
        let w = load2(path);
        let t = tuned(&w);
        let clearance = |q: &[f64; 2]| w.clearance(q).0;
        let g = Governor::new(&t.nav, &clearance, LIMITS).unwrap();
        let starts = random_free_starts(&w, &t.nav, t.region.lo, t.region.hi, 8, 7, 1e-2);
        let o = SimOptions {
            kp: t.kp,
            kd: t.kd,
            max_time_s: 300.0,
            limits: LIMITS,
            record: false,
            ..Default::default()
        };
        let mut reached = 0;
        for s in &starts {
            let mut samples: Vec<Sample<2>> = Vec::new();
            let mut refs: Vec<(f64, [f64; 2])> = Vec::new();
            let (r, kicked, _) = g.run(s, w.destination, &o, &mut samples, &[], &mut |t, v| {
                refs.push((t, *v))
            });
            assert!(kicked.is_empty());
            assert!(
                !r.collided,
                "{path} {s:?}: contact, min clearance {}",
                r.min_clearance
            );
            assert!(r.max_u <= 1.0 + 1e-9, "{path}: peak {}", r.max_u);
            assert!(r.max_speed <= 1.0 + 1e-9, "{path}: speed {}", r.max_speed);
            assert_eq!(r.saturated_s, 0.0, "{path}: the plant clipped");
            // φ of the reference never rises, and the reference ends at the goal when the
            // robot does.
            for p in refs.windows(2) {
                assert!(
                    t.nav.value(&p[1].1) <= t.nav.value(&p[0].1),
                    "{path}: φ(v) rose"
                );
            }
            // The invariant: at every sample, V ≤ Γ of the reference held at that instant.
            let mut j = 0;
            for smp in &samples {
                while j + 1 < refs.len() && refs[j + 1].0 <= smp.t {
                    j += 1;
                }
                let v = refs[j].1;
                let (l, k) = g.level(&v);
                let e = g.energy(&smp.q, &smp.dq, &v, k);
                assert!(
                    e <= l * (1.0 + 1e-6) + 1e-12,
                    "{path} {s:?}: V = {e} above Γ = {l} at t = {}",
                    smp.t
                );
            }
            if r.reached {
                reached += 1;
                let v = refs.last().unwrap().1;
                let d =
                    ((v[0] - w.destination[0]).powi(2) + (v[1] - w.destination[1]).powi(2)).sqrt();
                assert!(
                    d < 1e-2 * t.region.scale,
                    "{path}: the reference ended {d} from the goal"
                );
            }
        }
        assert!(reached >= 7, "{path}: {reached} of 8 arrived within 300 s");
    }
}

#[test]
fn plain_saturation_is_what_the_plant_does_to_the_unlimited_law() {
    // The 70-circle world's certified gains ask for far more than 1 m/s² from rest.
    let w = load2("worlds/ompl_circles.toml");
    let t = tuned(&w);
    let rs = runs(&w, &t, Law::Natural, 10, 5.0);
    let clipped = rs.iter().filter(|(r, _, _)| r.saturated_s > 0.0).count();
    assert_eq!(
        clipped,
        rs.len(),
        "every start asks for more than the limit"
    );
    for (r, _, _) in &rs {
        assert!(r.max_u <= 1.0 + 1e-12 && r.max_speed <= 1.0 + 1e-5, "{r:?}");
    }
}

#[test]
fn the_tracker_follows_a_corner_within_the_limits() {
    let w = load2("tests/data/worlds/gap.toml");
    // Around the south post: out west, down, east below it, up to the goal.
    let path = [[-6.0, 0.0], [-6.0, -6.5], [6.0, -6.5], [6.0, 0.0]];
    let p = Problem::new(&w, path[0], path[3]).with_limits(Actuation {
        acceleration: Some(0.5),
        speed: Some(0.8),
    });
    let tr = Tracker::new(&path, p.limits);
    // The reference starts and ends at rest, at the path's ends, within 80 % of v_max.
    let (r0, v0, _) = tr.reference(0.0);
    let (r1, v1, _) = tr.reference(tr.duration + 1.0);
    assert_eq!((r0, v0), (path[0], [0.0; 2]));
    assert_eq!((r1, v1), (path[3], [0.0; 2]));
    for i in 0..1000 {
        let (_, v, _) = tr.reference(tr.duration * i as f64 / 1000.0);
        assert!(v[0].hypot(v[1]) <= 0.8 * 0.8 + 1e-12);
    }
    let e = track(&p, &path);
    assert!(
        e.reached && !e.contact,
        "reached {} contact {}",
        e.reached,
        e.contact
    );
    assert!(
        e.max_u <= 0.5 + 1e-12 && e.max_speed <= 0.8 + 1e-5,
        "{}, {}",
        e.max_u,
        e.max_speed
    );
    // Corners cost time: slower than the length at full speed, not absurdly so.
    let len = 6.5 + 12.0 + 6.5;
    assert!(
        e.time_s > len / 0.8 && e.time_s < 3.0 * len / 0.8,
        "{}",
        e.time_s
    );
    assert!((e.length - len).abs() < 0.05 * len, "{}", e.length);
}

#[test]
fn world_limits_and_flags_reach_natmo_sim() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("natmo-limits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = std::fs::read_to_string(root.join("worlds/me570.toml")).unwrap();
    let good = dir.join("limited.toml");
    std::fs::write(
        &good,
        format!("{base}\n[limits]\nacceleration = 0.5\nspeed = 0.7\n"),
    )
    .unwrap();
    let sim = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_natmo"))
            .arg("sim")
            .args(args)
            .env("NATMO_CACHE_DIR", root.join("target/test-cache"))
            .current_dir(root)
            .output()
            .unwrap()
    };
    let o = sim(&[
        good.to_str().unwrap(),
        "--starts",
        "4",
        "--json",
        "--no-trajectory",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["law"], "speed");
    assert_eq!(v["limits"]["acceleration"], 0.5);
    assert_eq!(v["summary"]["reached"], 4);
    for r in v["runs"].as_array().unwrap() {
        let u = r["max_u"].as_f64().unwrap();
        assert!(u > 0.0 && u <= 0.5 + 1e-12, "{r}");
        assert!(r["max_speed"].as_f64().unwrap() <= 0.7 + 1e-5, "{r}");
    }
    // A flag overrides the file.
    let o = sim(&[
        good.to_str().unwrap(),
        "--starts",
        "2",
        "--json",
        "--no-trajectory",
        "--a-max",
        "0.3",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["limits"]["acceleration"], 0.3);
    assert!(v["summary"]["max_u"].as_f64().unwrap() <= 0.3 + 1e-12);
    // Another law: the energy-scheduled one is slow (exit 1 when a run is still on its way
    // after --max-time), but within the limits and never clipped.
    let o = sim(&[
        good.to_str().unwrap(),
        "--starts",
        "2",
        "--json",
        "--no-trajectory",
        "--law",
        "energy",
        "--max-time",
        "20",
    ]);
    assert!(
        matches!(o.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["law"], "energy");
    assert!(v["summary"]["max_u"].as_f64().unwrap() <= 0.5 + 1e-12);
    assert_eq!(v["summary"]["saturated_runs"], 0);
    // Bad limits: one line naming the file and field, exit 2.
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, format!("{base}\n[limits]\nacceleration = -1.0\n")).unwrap();
    let o = sim(&[bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("bad.toml") && err.contains("limits: acceleration"),
        "{err}"
    );
    let typo = dir.join("typo.toml");
    std::fs::write(&typo, format!("{base}\n[limits]\naccel = 1.0\n")).unwrap();
    let o = sim(&[typo.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("accel"));
    let o = sim(&[good.to_str().unwrap(), "--law", "bang"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--law"));
    let _ = std::fs::remove_dir_all(&dir);
}
