//! Actuation limits: the plant's limits bind every law; the navigation-function laws under
//! limits keep what they claim (docs: `natmo::control::limited`); the path tracker follows a
//! path within them; `[limits]` in world files and `--a-max`/`--v-max` reach the runs.

use std::path::Path;
use std::process::Command;
use std::sync::Mutex;

use natmo::certify::Tuned;
use natmo::control::limited::{Binding, GradientBound, Law, Limited, NO_BOUND};
use natmo::nav::NavigationFunction;
use natmo::planner::Problem;
use natmo::planner::execute::{Tracker, track};
use natmo::sim::governor::Governor;
use natmo::sim::{
    PointControl, PointFeedback, Sample, SimOptions, random_free_starts, simulate_observed,
};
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

fn load3(path: &Path) -> World<3> {
    match natmo::world::load(path).unwrap() {
        AnyWorld::D3(w) => w,
        AnyWorld::D2(_) => panic!("{} is 2-D", path.display()),
    }
}

/// A law that records the largest `|u|` it ever commanded (every integrator stage), as a
/// ratio to `a_max`, and how many stages it answered.
struct Watched<'a, F> {
    law: &'a F,
    a_max: f64,
    peak: Mutex<(f64, usize)>,
}

impl<const D: usize, F: PointFeedback<D>> PointFeedback<D> for Watched<'_, F> {
    fn feedback(&self, q: &[f64; D], dq: &[f64; D]) -> Result<Option<PointControl<D>>, String> {
        let c = self.law.feedback(q, dq)?;
        if let Some(c) = &c {
            let n = c.u.iter().map(|x| x * x).sum::<f64>().sqrt() / self.a_max;
            let mut p = self.peak.lock().unwrap();
            p.0 = max_nan(p.0, n);
            p.1 += 1;
        }
        Ok(c)
    }
}

/// `max` that keeps a NaN (a NaN command must fail the check, not vanish from it).
fn max_nan(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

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

#[test]
fn the_apriori_law_never_needs_clipping_where_its_sampled_bound_holds_and_w_never_rises() {
    for path in ["worlds/me570.toml", "worlds/star_ellipses.toml"] {
        let w = load2(path);
        let t = tuned(&w);
        let bound = GradientBound::sample(&t.nav, t.region.lo, t.region.hi, 20_000, 0, 0.25);
        for (r, samples, phi0) in runs(&w, &t, Law::Apriori, 12, 40.0) {
            assert!(!r.collided, "{path}: {r:?}");
            assert!(r.max_u <= 1.0 + 1e-12, "{path}: peak {}", r.max_u);
            assert!(r.max_speed <= 1.0 + 1e-5, "{path}: speed {}", r.max_speed);
            // The sampled bound held along these runs: the plant never clipped.
            assert_eq!(r.saturated_s, 0.0, "{path}: the plant clipped");
            // Constant gains: W = φ + |q̇|²/(2k) never rises (to the integrator's accuracy).
            let f = Limited::new(&t.nav, t.kp, t.kd, LIMITS, Law::Apriori, &bound, phi0);
            let (k, _) = f.gains(phi0, 0.0, &[0.0, 0.0]);
            let e: Vec<f64> = samples
                .iter()
                .map(|s| s.phi + (s.dq[0] * s.dq[0] + s.dq[1] * s.dq[1]) / (2.0 * k))
                .collect();
            for (i, p) in e.windows(2).enumerate() {
                assert!(
                    p[1] <= p[0] + 1e-7 * p[0].max(1e-3),
                    "{path}: W rose from {} to {} at sample {i} of {:?}",
                    p[0],
                    p[1],
                    r.start
                );
            }
            assert!(e[0] < 1.0);
        }
    }
}

/// What runs of the energy law measured: the largest commanded `|u|/a_max` (every stage),
/// steps, steps where the law claims `Ẇ ≤ 0` at both ends, and the largest rise of `W`
/// (relative to `W`) on claimed steps and on the others.
#[derive(Debug, Default)]
struct EnergyCheck {
    peak: f64,
    stages: usize,
    steps: usize,
    claimed: usize,
    rise_claimed: f64,
    rise_unclaimed: f64,
    runs: usize,
    reached: usize,
}

/// Run the energy law on `w` from `n` random starts with a tight integrator, checking the
/// limits at every step and `W` where the law claims it.
fn energy_check<const D: usize>(
    name: &str,
    w: &World<D>,
    t: &Tuned<D>,
    n: usize,
    t_max: f64,
) -> EnergyCheck {
    let starts = random_free_starts(w, &t.nav, t.region.lo, t.region.hi, n, 11, 1e-2);
    assert!(!starts.is_empty(), "{name}: no start");
    let clearance = |q: &[f64; D]| w.clearance(q).0;
    let mut out = EnergyCheck::default();
    for s in &starts {
        let f = Limited::new(&t.nav, t.kp, t.kd, LIMITS, Law::Energy, &NO_BOUND, 0.0);
        let watched = Watched {
            law: &f,
            a_max: 1.0,
            peak: Mutex::new((0.0, 0)),
        };
        let o = SimOptions {
            kp: t.kp,
            kd: t.kd,
            max_time_s: t_max,
            limits: LIMITS,
            record: false,
            rtol: 1e-10,
            atol: 1e-12,
            ..Default::default()
        };
        let mut samples: Vec<Sample<D>> = Vec::new();
        let r = simulate_observed(&watched, w.destination, &clearance, s, &o, &mut samples);
        let (peak, stages) = *watched.peak.lock().unwrap();
        assert!(r.failure.is_none(), "{name} {s:?}: {:?}", r.failure);
        assert!(
            peak <= 1.0 + 1e-12,
            "{name} {s:?}: the law commanded |u| = {peak} a_max"
        );
        assert_eq!(r.saturated_s, 0.0, "{name} {s:?}: the plant clipped");
        assert!(r.max_speed < 1.0, "{name} {s:?}: speed {}", r.max_speed);
        assert!(!r.collided, "{name} {s:?}: contact, {}", r.min_clearance);
        out.peak = max_nan(out.peak, peak);
        out.stages += stages;
        out.runs += 1;
        out.reached += r.reached as usize;
        let rates: Vec<_> = samples
            .iter()
            .map(|x| f.energy_rate(&x.q, &x.dq).expect("inside the domain"))
            .collect();
        assert!(rates[0].w < 1.0, "{name}: W₀ = {}", rates[0].w);
        for p in rates.windows(2) {
            let rise = (p[1].w - p[0].w) / p[0].w.max(1e-12);
            out.steps += 1;
            if p[0].claimed && p[1].claimed {
                out.claimed += 1;
                out.rise_claimed = max_nan(out.rise_claimed, rise);
            } else {
                out.rise_unclaimed = max_nan(out.rise_unclaimed, rise);
            }
        }
    }
    eprintln!("{name}: {out:?}");
    out
}

#[test]
fn the_energy_law_holds_its_limits_at_every_step_and_w_where_it_claims_it() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("natmo-energy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // star_ellipses under compact switches too (the default for star worlds to be): a copy of
    // the file with that one line.
    let text = std::fs::read_to_string(root.join("worlds/star_ellipses.toml")).unwrap();
    assert!(!text.contains("[tuning]"));
    let compact = dir.join("star_ellipses_compact.toml");
    std::fs::write(
        &compact,
        format!("{text}\n[tuning]\ntransform = \"compact\"\n"),
    )
    .unwrap();
    // And under normalised switches, where the old (G-scheduled) energy law once failed
    // (docs/theory.md, "Against the analytic switches").
    let normalized = dir.join("star_ellipses_normalized.toml");
    std::fs::write(
        &normalized,
        format!("{text}\n[tuning]\ntransform = \"normalized\"\n"),
    )
    .unwrap();
    let mut checks = Vec::new();
    for path in [
        root.join("worlds/me570.toml"),
        root.join("worlds/star_ellipses.toml"),
        compact.clone(),
        normalized.clone(),
        root.join("worlds/star_boxes.toml"),
        root.join("worlds/ompl_circles.toml"),
        root.join("worlds/office.toml"),
        root.join("worlds/warehouse.toml"),
    ] {
        let w = match natmo::world::load(&path).unwrap() {
            AnyWorld::D2(w) => w,
            AnyWorld::D3(_) => unreachable!(),
        };
        let t = tuned(&w);
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        checks.push(energy_check(&name, &w, &t, 6, 30.0));
    }
    let w = load3(&root.join("worlds/spatial.toml"));
    let t = crate::common::tuned(&w);
    assert!(t.certified());
    checks.push(energy_check("spatial", &w, &t, 4, 30.0));
    // Where the law claims Ẇ ≤ 0 at both ends of a step, W does not rise beyond round-off
    // (the integrator at rtol 1e-10); and the claim covers most steps, so this is a test of
    // something. Where it does not claim it, W may rise (printed: star_boxes, office and
    // warehouse have steps where the gradient steepens faster than the condition allows).
    for c in &checks {
        assert!(c.rise_claimed <= 1e-12, "{c:?}");
        assert!(c.claimed * 10 >= c.steps * 9, "{c:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_energy_laws_rates_match_finite_differences_along_the_flow() {
    use rand::{RngExt, SeedableRng};
    for path in ["worlds/me570.toml", "worlds/star_ellipses.toml"] {
        let w = load2(path);
        let t = tuned(&w);
        let starts = random_free_starts(&w, &t.nav, t.region.lo, t.region.hi, 300, 5, 1e-2);
        let mut rng = rand::rngs::StdRng::seed_from_u64(9);
        let mut compared = [0usize; 3];
        // The bundled limits (mostly the speed bound binds), and a weak actuator (mostly the
        // acceleration bound).
        let weak = Actuation {
            acceleration: Some(0.02),
            speed: Some(5.0),
        };
        for limits in [LIMITS, weak] {
            let vmax = limits.speed.unwrap();
            let f = Limited::new(&t.nav, t.kp, t.kd, limits, Law::Energy, &NO_BOUND, 0.0);
            // One RK4 step of the exact closed loop (no plant limits: the law keeps them).
            let step = |q: [f64; 2], dq: [f64; 2], h: f64| -> ([f64; 2], [f64; 2]) {
                let acc = |q: &[f64; 2], dq: &[f64; 2]| f.feedback(q, dq).unwrap().unwrap().u;
                let add = |a: [f64; 2], b: [f64; 2], c: f64| [a[0] + c * b[0], a[1] + c * b[1]];
                let k1 = (dq, acc(&q, &dq));
                let (q2, v2) = (add(q, k1.0, h / 2.0), add(dq, k1.1, h / 2.0));
                let k2 = (v2, acc(&q2, &v2));
                let (q3, v3) = (add(q, k2.0, h / 2.0), add(dq, k2.1, h / 2.0));
                let k3 = (v3, acc(&q3, &v3));
                let (q4, v4) = (add(q, k3.0, h), add(dq, k3.1, h));
                let k4 = (v4, acc(&q4, &v4));
                let mix = |a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]| {
                    [
                        (a[0] + 2.0 * b[0] + 2.0 * c[0] + d[0]) / 6.0,
                        (a[1] + 2.0 * b[1] + 2.0 * c[1] + d[1]) / 6.0,
                    ]
                };
                (
                    add(q, mix(k1.0, k2.0, k3.0, k4.0), h),
                    add(dq, mix(k1.1, k2.1, k3.1, k4.1), h),
                )
            };
            for q in &starts {
                let ang: f64 = rng.random_range(0.0..std::f64::consts::TAU);
                let sp: f64 = 0.95 * vmax * rng.random_range(0.0f64..1.0).powi(3);
                let dq = [sp * ang.cos(), sp * ang.sin()];
                let Some(r0) = f.energy_rate(q, &dq) else {
                    continue;
                };
                // A step short against the time the velocity takes to turn (|q̇|/|u|), where
                // |q̇| is far from smooth.
                let un = f.feedback(q, &dq).unwrap().unwrap().u;
                let un = un[0].hypot(un[1]);
                // And against the time scales of s and W.
                let h = 1e-5f64
                    .min(1e-3 * sp / un.max(1e-300))
                    .min(1e-3 * r0.s / r0.s_dot.abs().max(1e-300))
                    .min(1e-3 * r0.w / r0.w_dot.abs().max(1e-300));
                if h.is_nan() || h <= 1e-9 {
                    continue;
                }
                let (qp, vp) = step(*q, dq, h);
                let (qm, vm) = step(*q, dq, -h);
                let (Some(rp), Some(rm)) = (f.energy_rate(&qp, &vp), f.energy_rate(&qm, &vm))
                else {
                    continue;
                };
                // Away from the kinks of the minimum (the same bound on both sides).
                if rp.binding != r0.binding || rm.binding != r0.binding {
                    continue;
                }
                let ds = (rp.s - rm.s) / (2.0 * h);
                let dw = (rp.w - rm.w) / (2.0 * h);
                // Truncation (relative) and the rounding of the difference quotient (φ through
                // a star world's map is good to some 10⁻¹⁴, relative).
                let tol = |x: f64, scale: f64, of: f64| {
                    1e-5 * x.abs().max(scale) + 128.0 * f64::EPSILON * of / h
                };
                assert!(
                    (ds - r0.s_dot).abs() <= tol(r0.s_dot, r0.s, r0.s),
                    "{path} {q:?} {dq:?} {:?}: ṡ {} against {ds}",
                    r0.binding,
                    r0.s_dot
                );
                assert!(
                    (dw - r0.w_dot).abs() <= tol(r0.w_dot, 1e-3 * r0.w, r0.w),
                    "{path} {q:?} {dq:?} {:?}: Ẇ {} against {dw} (W {}, h {h})",
                    r0.binding,
                    r0.w_dot,
                    r0.w
                );
                // The claim is the sign of Ẇ (where |q̇| > 0).
                if r0.w_dot.abs() > 1e-9 * r0.w {
                    assert_eq!(r0.claimed, r0.w_dot <= 0.0, "{path} {q:?} {dq:?}: {r0:?}");
                }
                compared[match r0.binding {
                    Binding::None => 0,
                    Binding::Acceleration => 1,
                    Binding::Speed => 2,
                }] += 1;
            }
        }
        eprintln!("{path}: compared (none, acceleration, speed) = {compared:?}");
        assert!(
            compared[1] >= 50 && compared[2] >= 50,
            "{path}: {compared:?}"
        );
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
