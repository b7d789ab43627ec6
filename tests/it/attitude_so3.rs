//! The SO(3) toolkit and the modified trace φ_T: exp/log accuracy near 0 and π, Haar
//! sampling, quaternions; φ_T's derivatives against central differences along
//! `R·exp(s J(η))` (proptest), its critical points and Hessian indices against the closed
//! forms of `docs/theory.md` ("Satellite attitude on SO(3)"), and the "not a Morse function" errors.

use std::f64::consts::PI;

use natmo::nav::so3::{ModifiedTrace, PotentialError};
use natmo::so3::*;
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

fn unit(v: Vec3) -> Vec3 {
    v / v.norm()
}

fn rng() -> StdRng {
    StdRng::seed_from_u64(20110611)
}

#[test]
fn hat_vee_and_cross_product() {
    let w = Vec3::new(0.3, -1.2, 2.5);
    let v = Vec3::new(-0.7, 0.4, 0.9);
    assert!((hat(&w) * v - w.cross(&v)).norm() < 1e-15);
    assert_eq!(vee(&hat(&w)), w);
    assert!((hat(&w) + hat(&w).transpose()).norm() == 0.0);
}

#[test]
fn exp_is_orthogonal_and_log_inverts_it_near_zero() {
    let mut g = rng();
    for k in 0..2000 {
        let a = unit(random_in_ball(&mut g, 1.0));
        let theta = 10f64.powf(-12.0 + 11.0 * (k as f64 / 2000.0));
        let w = a * theta;
        let r = exp(&w);
        assert!(
            orthogonality_error(&r) < 2e-15,
            "exp not orthogonal at θ = {theta}"
        );
        let back = log(&r);
        assert!(
            (back - w).norm() <= 1e-13 * theta,
            "log(exp(w)) at θ = {theta}: {back:?} vs {w:?}"
        );
        assert!((angle(&r) - theta).abs() <= 1e-13 * theta);
    }
}

#[test]
fn log_stays_accurate_near_pi() {
    let mut g = rng();
    for k in 0..2000 {
        let a = unit(random_in_ball(&mut g, 1.0));
        let gap = 10f64.powf(-14.0 + 12.0 * (k as f64 / 2000.0));
        let w = a * (PI - gap);
        let r = exp(&w);
        let back = log(&r);
        assert!(
            (back - w).norm() < 1e-13,
            "θ = π − {gap}: error {}",
            (back - w).norm()
        );
        assert!((angle(&r) - (PI - gap)).abs() < 1e-14);
    }
    // Exactly π: either sign of the axis is a logarithm.
    let a = unit(Vec3::new(1.0, 2.0, 3.0));
    let r = 2.0 * a * a.transpose() - Mat3::identity();
    let l = log(&r);
    assert!((l.norm() - PI).abs() < 1e-15);
    assert!((l.normalize().dot(&a).abs() - 1.0).abs() < 1e-15);
    assert!((exp(&l) - r).norm() < 1e-14);
}

#[test]
fn log_and_angle_tolerate_trace_drift_above_three() {
    let drifted = Mat3::identity() * (1.0 + 1e-12);
    assert!(drifted.trace() > 3.0);
    assert!(angle(&drifted).is_finite() && angle(&drifted) == 0.0);
    assert!(log(&drifted).iter().all(|v| v.is_finite()));
    // nalgebra's acos-based angle would give NaN here; ours stays finite.
    let near = exp(&Vec3::new(1e-9, 0.0, 0.0)) * (1.0 + 1e-12);
    assert!((angle(&near) - 1e-9).abs() < 1e-15);
}

#[test]
fn dexp_inv_is_the_inverse_right_trivialised_differential() {
    let mut g = rng();
    for _ in 0..200 {
        let theta = random_in_ball(&mut g, 3.0);
        let v = random_in_ball(&mut g, 1.0);
        let dt = dexp_inv(&theta, &v);
        let h = 1e-6;
        let fd =
            exp(&theta).transpose() * (exp(&(theta + dt * h)) - exp(&(theta - dt * h))) / (2.0 * h);
        assert!((fd - hat(&v)).norm() < 1e-8, "{:?}", fd - hat(&v));
    }
}

#[test]
fn quaternions_round_trip_and_compose() {
    let mut g = rng();
    for _ in 0..2000 {
        let q = random_quat(&mut g);
        let r = quat_to_rotation(&q);
        let err = orthogonality_error(&r);
        assert!(
            err < 5e-15 && (r.determinant() - 1.0).abs() < 1e-14,
            "{err}"
        );
        let back = rotation_to_quat(&r);
        let s = if q[0] < 0.0 { -1.0 } else { 1.0 };
        for i in 0..4 {
            assert!((back[i] - s * q[i]).abs() < 1e-14);
        }
        let p = random_quat(&mut g);
        let composed = quat_to_rotation(&quat_mul(&p, &q));
        assert!((composed - quat_to_rotation(&p) * r).norm() < 1e-14);
        assert!((exp(&log(&r)) - r).norm() < 1e-13);
    }
    assert!(quat_checked(&[1.0, 2e-3, 0.0, 0.0], 1e-6).is_err());
    assert!(quat_checked(&[1.0, 1e-4, 0.0, 0.0], 1e-6).is_ok());
    assert!(quat_checked(&[f64::NAN, 0.0, 0.0, 0.0], 1e-6).is_err());
}

#[test]
fn haar_sampling_has_the_right_angle_law_and_mean() {
    // Haar measure on SO(3): P(angle ≤ x) = (x − sin x)/π, and E[R] = 0.
    let mut g = rng();
    let n = 40_000;
    let mut angles = Vec::with_capacity(n);
    let mut mean = Mat3::zeros();
    for _ in 0..n {
        let r = random_rotation(&mut g);
        angles.push(angle(&r));
        mean += r / n as f64;
    }
    angles.sort_by(f64::total_cmp);
    let ks = angles
        .iter()
        .enumerate()
        .map(|(i, &x)| ((x - x.sin()) / PI - (i as f64 + 0.5) / n as f64).abs())
        .fold(0.0, natmo::linalg::nan_max);
    assert!(ks < 0.01, "Kolmogorov–Smirnov distance {ks}");
    assert!(mean.amax() < 0.02, "mean of Haar rotations {mean}");
}

#[test]
fn geodesic_distance_is_a_bi_invariant_metric() {
    let mut g = rng();
    for _ in 0..500 {
        let (a, b, c) = (
            random_rotation(&mut g),
            random_rotation(&mut g),
            random_rotation(&mut g),
        );
        let d = distance(&a, &b);
        assert!((d - distance(&b, &a)).abs() < 1e-14);
        assert!(d <= distance(&a, &c) + distance(&c, &b) + 1e-13);
        assert!((distance(&(c * a), &(c * b)) - d).abs() < 1e-13);
        assert!((distance(&(a * c), &(b * c)) - d).abs() < 1e-13);
        assert!((d - log(&(a.transpose() * b)).norm()).abs() < 1e-13);
    }
}

#[test]
fn euler_angles_round_trip_away_from_gimbal_lock() {
    let mut g = rng();
    for _ in 0..500 {
        let a = Vec3::new(
            g.random_range(-3.0..3.0),
            g.random_range(-1.4..1.4),
            g.random_range(-3.0..3.0),
        );
        assert!((euler_zyx(&from_euler_zyx(&a)) - a).norm() < 1e-12);
    }
}

#[test]
fn rotation_rows_are_checked() {
    let r = rows(&exp(&Vec3::new(0.3, 0.2, -0.1)));
    assert!(rotation_from_rows(&r, 1e-6).is_ok());
    let mut off = r;
    off[1][1] += 1e-5;
    assert!(
        rotation_from_rows(&off, 1e-6)
            .unwrap_err()
            .to_string()
            .contains("not a rotation")
    );
    let mut slight = r;
    slight[1][1] += 1e-8;
    let p = rotation_from_rows(&slight, 1e-6).unwrap();
    assert!(orthogonality_error(&p) < 1e-15);
    let reflection = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    assert!(
        rotation_from_rows(&reflection, 1e-6)
            .unwrap_err()
            .to_string()
            .contains("reflection")
    );
    let mut nan = r;
    nan[0][2] = f64::NAN;
    assert!(
        rotation_from_rows(&nan, 1e-6)
            .unwrap_err()
            .to_string()
            .contains("finite")
    );
}

// ---- the modified trace -------------------------------------------------------------------

fn spd(eig: [f64; 3], frame: &Mat3) -> Mat3 {
    frame * Mat3::from_diagonal(&Vec3::from(eig)) * frame.transpose()
}

fn rotation_from(q: [f64; 4]) -> Mat3 {
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    quat_to_rotation(&q.map(|v| v / n))
}

prop_compose! {
    fn potential()(a in 0.2f64..3.0, g1 in 0.05f64..2.0, g2 in 0.05f64..2.0,
                   q in prop::array::uniform4(-1.0f64..1.0)) -> ModifiedTrace {
        let frame = if q.iter().map(|v| v * v).sum::<f64>() > 1e-3 { rotation_from(q) } else { Mat3::identity() };
        ModifiedTrace::new(&spd([a, a + g1, a + g1 + g2], &frame)).expect("distinct eigenvalues")
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn derivatives_match_central_differences(
        p in potential(),
        q in prop::array::uniform4(-1.0f64..1.0),
        eta in prop::array::uniform3(-1.0f64..1.0),
    ) {
        prop_assume!(q.iter().map(|v| v * v).sum::<f64>() > 1e-3);
        let r = rotation_from(q);
        let eta = Vec3::from(eta);
        let along = |s: f64| p.value(&(r * exp(&(eta * s))));
        let h = 1e-5;
        let fd1 = (along(h) - along(-h)) / (2.0 * h);
        let (phi, d) = p.value_and_differential(&r);
        prop_assert!((phi - p.value(&r)).abs() < 1e-15);
        prop_assert!((0.0..=1.0 + 1e-12).contains(&phi));
        prop_assert!((fd1 - d.dot(&eta)).abs() < 1e-8, "first: fd {} vs {}", fd1, d.dot(&eta));
        let h2 = 1e-4;
        let fd2 = (along(h2) - 2.0 * along(0.0) + along(-h2)) / (h2 * h2);
        let an2 = eta.dot(&(p.hessian(&r) * eta));
        prop_assert!((fd2 - an2).abs() < 1e-5, "second: fd {} vs {}", fd2, an2);
        prop_assert!((p.hessian(&r) - p.hessian(&r).transpose()).amax() == 0.0);
    }

    #[test]
    fn critical_points_match_the_closed_forms(p in potential()) {
        let [p1, p2, p3] = p.eigenvalues();
        let c = p.normaliser();
        prop_assert!((c - 2.0 * (p2 + p3)).abs() < 1e-12 * c);
        let cps = p.critical_points().expect("Morse");
        let indices: Vec<usize> = cps.iter().map(|cp| cp.index).collect();
        prop_assert_eq!(indices, vec![0, 3, 2, 1]);
        let pi = [p1, p2, p3];
        let tr = p1 + p2 + p3;
        for (i, cp) in cps.iter().enumerate() {
            // Critical: the differential vanishes.
            prop_assert!(p.differential(&cp.rotation).norm() < 1e-14);
            prop_assert!((p.value(&cp.rotation) - cp.value).abs() < 1e-14);
            let expect_value = if i == 0 { 0.0 } else { 2.0 * (tr - pi[i - 1]) / c };
            prop_assert!((cp.value - expect_value).abs() < 1e-14);
            // The Hessian of the closed form against the one evaluated there.
            let (h_eval, _) = natmo::nav::so3::symmetric_eigen(&p.hessian(&cp.rotation));
            for (he, hc) in h_eval.iter().zip(&cp.hessian_eigenvalues) {
                prop_assert!((he - hc).abs() < 1e-12);
            }
            let mut closed = if i == 0 {
                [p2 + p3, p1 + p3, p1 + p2]
            } else {
                let (a, j, k) = (i - 1, i % 3, (i + 1) % 3);
                [-(pi[j] + pi[k]), pi[a] - pi[j], pi[a] - pi[k]]
            };
            closed.sort_by(f64::total_cmp);
            for (cl, hc) in closed.iter().zip(&cp.hessian_eigenvalues) {
                prop_assert!((cl / c - hc).abs() < 1e-12);
            }
        }
        // The maximum value 1 is at the half turn about the π₁ axis.
        prop_assert!((cps[1].value - 1.0).abs() < 1e-14);
    }
}

#[test]
fn phi_is_in_the_unit_interval_and_vanishes_only_at_the_identity() {
    let p = ModifiedTrace::new(&Mat3::from_diagonal(&Vec3::new(1.0, 2.0, 3.0))).unwrap();
    let mut g = rng();
    for _ in 0..20_000 {
        let r = random_rotation(&mut g);
        let v = p.value(&r);
        assert!((0.0..=1.0).contains(&v));
        // φ_T(R) ≥ floor_at_angle(angle(R)).
        assert!(v >= p.floor_at_angle(angle(&r)) - 1e-15);
        if v < 1e-6 {
            assert!(angle(&r) < 1e-2);
        }
    }
}

#[test]
fn gradient_flow_ends_at_the_identity_and_ascent_at_the_index_3_point() {
    // Theorem 1's kinematic part: −grad φ_T takes almost every start to I; +grad to R₁.
    let p = ModifiedTrace::new(&Mat3::from_diagonal(&Vec3::new(1.0, 2.0, 3.0))).unwrap();
    let cps = p.critical_points().unwrap();
    let mut g = rng();
    for _ in 0..200 {
        let r0 = random_rotation(&mut g);
        let (mut down, mut up) = (r0, r0);
        for _ in 0..4000 {
            down *= exp(&(-p.differential(&down) * 0.5));
            up *= exp(&(p.differential(&up) * 0.5));
        }
        assert!(
            angle(&down) < 1e-6,
            "descent ended at angle {}",
            angle(&down)
        );
        assert!(distance(&up, &cps[1].rotation) < 1e-6);
    }
}

#[test]
fn repeated_eigenvalues_are_not_a_morse_function() {
    for p in [
        Mat3::identity(),
        Mat3::from_diagonal(&Vec3::new(1.0, 1.0, 2.0)),
        Mat3::from_diagonal(&Vec3::new(1.0, 3.0, 3.0)),
    ] {
        let e = ModifiedTrace::new(&p).unwrap_err();
        assert!(matches!(e, PotentialError::NotMorse(_)));
        assert!(e.to_string().contains("not a Morse function"), "{e}");
    }
    let mut asym = Mat3::from_diagonal(&Vec3::new(1.0, 2.0, 3.0));
    asym[(0, 1)] = 0.5;
    assert!(matches!(
        ModifiedTrace::new(&asym),
        Err(PotentialError::NotSymmetric(_))
    ));
    let indefinite = Mat3::from_diagonal(&Vec3::new(-1.0, 2.0, 3.0));
    assert!(matches!(
        ModifiedTrace::new(&indefinite),
        Err(PotentialError::NotPositiveDefinite(_))
    ));
    let mut nan = Mat3::identity();
    nan[(2, 2)] = f64::NAN;
    assert_eq!(ModifiedTrace::new(&nan), Err(PotentialError::NotFinite));
}

#[test]
fn the_plain_trace_is_critical_on_every_half_turn() {
    let t = ModifiedTrace::plain();
    assert!(!t.is_morse() && t.critical_points().is_none());
    let mut g = rng();
    for _ in 0..100 {
        let a = unit(random_in_ball(&mut g, 1.0));
        let half = 2.0 * a * a.transpose() - Mat3::identity();
        assert!(t.differential(&half).norm() < 1e-15);
        assert!((t.value(&half) - 1.0).abs() < 1e-15);
    }
}
