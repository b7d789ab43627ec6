//! The rigid-body integrator: RKMK4 keeps ‖RᵀR − I‖ ≤ 1e-12 over 10⁶ steps (torque-free
//! tumbling and the closed loop), naive Euler does not; RKMK4 converges at order 4 and
//! conserves the torque-free invariants.

use natmo::control::{Reference, TrackingLaw};
use natmo::nav::so3::ModifiedTrace;
use natmo::sim::rigid_body::{BodyState, RigidBody, euler_step, rkmk4_step};
use natmo::so3::*;

fn body() -> RigidBody {
    RigidBody::new(&Mat3::from_diagonal(&Vec3::new(1.0, 2.0, 3.0))).unwrap()
}

fn tumbling() -> BodyState {
    // Near the intermediate axis: the tumbling (Dzhanibekov) motion, a hard test.
    BodyState {
        attitude: exp(&Vec3::new(0.3, -0.2, 0.1)),
        rate: Vec3::new(0.05, 2.0, 0.03),
    }
}

fn free(_: f64, _: &BodyState) -> Vec3 {
    Vec3::zeros()
}

#[test]
fn rkmk4_drift_stays_below_1e_12_over_a_million_steps() {
    let b = body();
    let mut s = tumbling();
    let mut worst: f64 = 0.0;
    for i in 0..1_000_000 {
        s = rkmk4_step(&b, &s, i as f64 * 1e-3, 1e-3, free);
        if i % 1000 == 0 {
            worst = natmo::linalg::nan_max(worst, orthogonality_error(&s.attitude));
        }
    }
    worst = natmo::linalg::nan_max(worst, orthogonality_error(&s.attitude));
    eprintln!("RKMK4, 10^6 torque-free steps: max ‖RᵀR − I‖ = {worst:.3e}");
    assert!(worst <= 1e-12, "drift {worst:e}");
    assert!((s.attitude.determinant() - 1.0).abs() < 1e-12);
}

#[test]
fn closed_loop_drift_stays_below_1e_12_over_a_million_steps() {
    let m = Mat3::from_diagonal(&Vec3::new(2.0, 5.0, 8.0));
    let law = TrackingLaw {
        inertia: m,
        damping: Mat3::identity() * 0.5,
        stiffness: 3.0,
        potential: ModifiedTrace::new(&Mat3::from_diagonal(&Vec3::new(1.0, 2.0, 3.0))).unwrap(),
    };
    let b = RigidBody::new(&m).unwrap();
    let reference = Reference::Spin {
        r0: Mat3::identity(),
        omega: Vec3::new(0.4, -0.3, 0.8),
    };
    let mut s = tumbling();
    let mut worst: f64 = 0.0;
    for i in 0..1_000_000 {
        s = rkmk4_step(&b, &s, i as f64 * 1e-3, 1e-3, |t, st| {
            law.feedback(&st.attitude, &st.rate, &reference.sample(t))
                .torque
        });
        if i % 1000 == 0 {
            worst = natmo::linalg::nan_max(worst, orthogonality_error(&s.attitude));
        }
    }
    eprintln!("RKMK4, 10^6 closed-loop steps: max ‖RᵀR − I‖ = {worst:.3e}");
    assert!(worst <= 1e-12, "drift {worst:e}");
    // And it tracks the spinning reference.
    let d = reference.sample(1000.0).attitude;
    assert!(distance(&d, &s.attitude) < 1e-6);
}

#[test]
fn naive_euler_leaves_so3() {
    let b = body();
    let (mut lie, mut naive) = (tumbling(), tumbling());
    for i in 0..10_000 {
        let t = i as f64 * 1e-3;
        lie = rkmk4_step(&b, &lie, t, 1e-3, free);
        naive = euler_step(&b, &naive, t, 1e-3, free);
    }
    let (dl, dn) = (
        orthogonality_error(&lie.attitude),
        orthogonality_error(&naive.attitude),
    );
    eprintln!("10^4 steps of 1 ms: RKMK4 drift {dl:.3e}, naive Euler drift {dn:.3e}");
    assert!(dn > 1e-3 && dl < 1e-13);
}

#[test]
fn rkmk4_is_fourth_order() {
    let b = body();
    let reference = |dt: f64| {
        let mut s = tumbling();
        let n = (2.0 / dt).round() as usize;
        for i in 0..n {
            s = rkmk4_step(&b, &s, i as f64 * dt, dt, free);
        }
        s
    };
    let exact = reference(1e-4);
    let err = |dt: f64| {
        let s = reference(dt);
        distance(&s.attitude, &exact.attitude) + (s.rate - exact.rate).norm()
    };
    let (e1, e2) = (err(0.04), err(0.02));
    let order = (e1 / e2).log2();
    eprintln!("RKMK4 errors {e1:.3e}, {e2:.3e}: observed order {order:.2}");
    assert!(order > 3.7 && order < 4.5, "order {order}");
}

#[test]
fn torque_free_invariants_are_conserved() {
    let b = body();
    let mut s = tumbling();
    let (k0, l0) = (b.kinetic_energy(&s), b.momentum_world(&s));
    for i in 0..100_000 {
        s = rkmk4_step(&b, &s, i as f64 * 1e-3, 1e-3, free);
    }
    let (k, l) = (b.kinetic_energy(&s), b.momentum_world(&s));
    assert!((k - k0).abs() < 1e-9 * k0, "energy {k0} → {k}");
    assert!(
        (l - l0).norm() < 1e-9 * l0.norm(),
        "momentum {l0:?} → {l:?}"
    );
}
