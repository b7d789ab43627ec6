//! The §2.4 tracking law: on random states and references the plant under the law gives
//! exactly the error dynamics (2); the energy `½eᵀMe + k_p φ_T(E)` decreases at the rate
//! `eᵀK₂e`; the error kinematics of `docs/theory.md` hold along simulated motions; the references'
//! rates are their derivatives; the warped potentials' differentials are right.

use natmo::control::synergistic::SynergisticFamily;
use natmo::control::{Reference, ReferenceSample, Sinusoid, TrackingLaw};
use natmo::nav::so3::ModifiedTrace;
use natmo::sim::rigid_body::{BodyState, RigidBody, rkmk4_step};
use natmo::so3::*;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

fn random_spd(g: &mut StdRng, lo: f64, hi: f64) -> Mat3 {
    let q = random_rotation(g);
    let d = Vec3::new(
        g.random_range(lo..hi),
        g.random_range(lo..hi),
        g.random_range(lo..hi),
    );
    q * Mat3::from_diagonal(&d) * q.transpose()
}

fn random_law(g: &mut StdRng) -> TrackingLaw {
    loop {
        if let Ok(potential) = ModifiedTrace::new(&random_spd(g, 0.5, 3.0)) {
            return TrackingLaw {
                inertia: random_spd(g, 0.05, 10.0),
                damping: random_spd(g, 0.1, 3.0),
                stiffness: g.random_range(0.2..20.0),
                potential,
            };
        }
    }
}

fn random_reference(g: &mut StdRng, k: usize) -> Reference {
    match k % 4 {
        0 => Reference::Constant(random_rotation(g)),
        1 => Reference::Spin {
            r0: random_rotation(g),
            omega: random_in_ball(g, 2.0),
        },
        2 => Reference::Sinusoid(Sinusoid {
            r0: random_rotation(g),
            u: random_in_ball(g, 1.0).normalize(),
            amp_u: g.random_range(0.1..2.0),
            freq_u: g.random_range(0.1..3.0),
            v: random_in_ball(g, 1.0).normalize(),
            amp_v: g.random_range(0.1..2.0),
            freq_v: g.random_range(0.1..3.0),
        }),
        _ => Reference::Sample(ReferenceSample {
            attitude: random_rotation(g),
            rate: random_in_ball(g, 2.0),
            rate_dot: random_in_ball(g, 2.0),
        }),
    }
}

#[test]
fn the_plant_under_the_law_obeys_the_closed_loop_2_exactly() {
    let mut g = StdRng::seed_from_u64(2);
    let mut worst: f64 = 0.0;
    for k in 0..5000 {
        let law = random_law(&mut g);
        let body = RigidBody::new(&law.inertia).unwrap();
        let reference = random_reference(&mut g, k);
        let t = g.random_range(0.0..20.0);
        let sample = reference.sample(t);
        let r = random_rotation(&mut g);
        let rate = random_in_ball(&mut g, 3.0);
        let fb = law.feedback(&r, &rate, &sample);
        // Plant: M ṙ = u − J(r) M r. Error kinematics (docs/theory.md): ė = ṙ + J(e)Eᵀd − Eᵀḋ.
        let rdot = body.acceleration(&rate, &fb.torque);
        let (e_mat, e) = (fb.e_mat, fb.e);
        let edot = rdot + e.cross(&(e_mat.transpose() * sample.rate))
            - e_mat.transpose() * sample.rate_dot;
        // Closed loop (2): M ė = −J(e) M e − K₂ e − k_p vee(PE − EᵀP)/c.
        let p = law.potential.p();
        let c = law.potential.normaliser();
        let rhs = -e.cross(&(law.inertia * e))
            - law.damping * e
            - vee(&(p * e_mat - e_mat.transpose() * p)) * (law.stiffness / c);
        let lhs = law.inertia * edot;
        let scale = 1.0 + rhs.norm() + fb.torque.norm();
        worst = natmo::linalg::nan_max(worst, (lhs - rhs).norm() / scale);
        assert!(
            (lhs - rhs).norm() <= 1e-12 * scale,
            "case {k}: {lhs:?} vs {rhs:?}"
        );
        // And the law's own statement of (2) agrees.
        let model = law.error_dynamics(&e_mat, &e).unwrap();
        assert!((model - edot).norm() <= 1e-11 * (1.0 + edot.norm()));
        // Energy rate: d/dt (½eᵀMe + k_p φ_T(E)) = eᵀMė + k_p dφ_T(E)·e = −eᵀK₂e.
        let rate_w = e.dot(&lhs) + law.stiffness * law.potential.differential(&e_mat).dot(&e);
        let expect = -e.dot(&(law.damping * e));
        assert!((rate_w - expect).abs() <= 1e-11 * (1.0 + expect.abs() + e.norm() * lhs.norm()));
    }
    eprintln!("closed loop (2): worst relative residual {worst:.2e}");
}

/// Simulate plant + law and compare finite differences of `e(t)` and of the energy with the
/// formulas: this checks the error kinematics themselves, not just the algebra.
#[test]
fn error_kinematics_and_energy_rate_hold_along_simulated_motions() {
    let mut g = StdRng::seed_from_u64(3);
    for k in 0..300 {
        let law = random_law(&mut g);
        let body = RigidBody::new(&law.inertia).unwrap();
        let reference = random_reference(&mut g, k % 3); // time-varying ones
        let s0 = BodyState {
            attitude: random_rotation(&mut g),
            rate: random_in_ball(&mut g, 2.0),
        };
        let t0 = g.random_range(0.0..5.0);
        let h = 1e-5;
        let torque = |t: f64, s: &BodyState| {
            law.feedback(&s.attitude, &s.rate, &reference.sample(t))
                .torque
        };
        let plus = rkmk4_step(&body, &s0, t0, h, torque);
        let minus = rkmk4_step(&body, &s0, t0, -h, torque);
        let at = |t: f64, s: &BodyState| {
            let fb = law.feedback(&s.attitude, &s.rate, &reference.sample(t));
            (fb.e_mat, fb.e, law.energy(&fb.e_mat, &fb.e))
        };
        let (e0m, e0, _) = at(t0, &s0);
        let (epm, ep, wp) = at(t0 + h, &plus);
        let (emm, em, wm) = at(t0 - h, &minus);
        // Ė = E J(e).
        let edot_mat = (epm - emm) / (2.0 * h);
        let err = (edot_mat - e0m * hat(&e0)).norm();
        assert!(err < 1e-6 * (1.0 + e0.norm()), "case {k}: Ė residual {err}");
        // ė from (2).
        let fd = (ep - em) / (2.0 * h);
        let model = law.error_dynamics(&e0m, &e0).unwrap();
        assert!(
            (fd - model).norm() < 1e-5 * (1.0 + model.norm()),
            "case {k}: {fd:?} vs {model:?}"
        );
        // Energy decreases at the rate eᵀK₂e.
        let wdot = (wp - wm) / (2.0 * h);
        let expect = -e0.dot(&(law.damping * e0));
        assert!(
            (wdot - expect).abs() < 1e-5 * (1.0 + expect.abs()),
            "case {k}: {wdot} vs {expect}"
        );
    }
}

#[test]
fn energy_never_increases_over_a_long_tracking_run() {
    let mut g = StdRng::seed_from_u64(4);
    let law = random_law(&mut g);
    let body = RigidBody::new(&law.inertia).unwrap();
    let reference = Reference::Sinusoid(Sinusoid::default());
    let mut s = BodyState {
        attitude: random_rotation(&mut g),
        rate: random_in_ball(&mut g, 2.0),
    };
    let energy = |t: f64, s: &BodyState| {
        let fb = law.feedback(&s.attitude, &s.rate, &reference.sample(t));
        law.energy(&fb.e_mat, &fb.e)
    };
    let dt = 1e-3;
    let mut w = energy(0.0, &s);
    for i in 0..20_000 {
        let t = i as f64 * dt;
        s = rkmk4_step(&body, &s, t, dt, |tt, st| {
            law.feedback(&st.attitude, &st.rate, &reference.sample(tt))
                .torque
        });
        let next = energy(t + dt, &s);
        assert!(next <= w + 1e-12, "energy rose at t = {t}: {w} → {next}");
        w = next;
    }
}

#[test]
fn reference_rates_are_the_derivatives_of_the_reference() {
    let mut g = StdRng::seed_from_u64(5);
    for k in 0..300 {
        let reference = random_reference(&mut g, k % 3);
        let t = g.random_range(-10.0..10.0);
        let h = 1e-5;
        let (a, p, m) = (
            reference.sample(t),
            reference.sample(t + h),
            reference.sample(t - h),
        );
        // Ḋ = D J(d).
        let ddot = (p.attitude - m.attitude) / (2.0 * h);
        assert!((a.attitude.transpose() * ddot - hat(&a.rate)).norm() < 1e-8);
        let dd = (p.rate - m.rate) / (2.0 * h);
        assert!((dd - a.rate_dot).norm() < 1e-7 * (1.0 + dd.norm()));
        assert!(orthogonality_error(&a.attitude) < 1e-14);
    }
}

#[test]
fn warped_potentials_have_the_right_differentials_and_critical_points() {
    let mut g = StdRng::seed_from_u64(6);
    let p = ModifiedTrace::new(&Mat3::from_diagonal(&Vec3::new(1.0, 2.0, 3.0))).unwrap();
    let fam = SynergisticFamily::new(&p, 1.5).unwrap();
    assert!(fam.gap() > 0.02, "synergy gap {}", fam.gap());
    for _ in 0..500 {
        let r = random_rotation(&mut g);
        let eta = random_in_ball(&mut g, 1.0);
        for q in 0..4 {
            let h = 1e-6;
            let fd = (fam.value(q, &(r * exp(&(eta * h)))) - fam.value(q, &(r * exp(&(-eta * h)))))
                / (2.0 * h);
            let (v, d) = fam.value_and_differential(q, &r);
            assert!((v - fam.value(q, &r)).abs() < 1e-15);
            assert!(
                (fd - d.dot(&eta)).abs() < 1e-8,
                "member {q}: {fd} vs {}",
                d.dot(&eta)
            );
        }
    }
    let cps = p.critical_points().unwrap();
    for q in 0..4 {
        // The identity is every member's minimum; the other critical points move, keep their
        // values, and some other member is lower there by at least the gap.
        assert_eq!(fam.value(q, &Mat3::identity()), 0.0);
        for (l, r) in fam.critical_points(q).iter().enumerate() {
            let (v, d) = fam.value_and_differential(q, r);
            assert!(
                d.norm() < 1e-12,
                "member {q}, point {l}: |dV| = {}",
                d.norm()
            );
            assert!((v - cps[l + 1].value).abs() < 1e-12);
            let vmin = fam
                .values(r)
                .iter()
                .copied()
                .fold(f64::INFINITY, natmo::linalg::nan_min);
            assert!(v - vmin >= fam.gap() - 1e-15);
        }
    }
    // Warps beyond the diffeomorphism limit are refused, and so is the plain trace.
    assert!(SynergisticFamily::new(&p, 5.0).is_err());
    assert!(SynergisticFamily::new(&ModifiedTrace::plain(), 1.0).is_err());
}
