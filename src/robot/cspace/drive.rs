//! Driving the arm on its own dynamics with the tuned C-space navigation function.

use super::CSpaceWorld;
use crate::robot::Arm;

/// The tuned navigation function as a joint potential for [`crate::sim::arm::simulate`]:
/// NaN outside the fitted free space (the integrator then shortens its step), error in rad.
pub struct NavPotential<'a> {
    /// The tuned function.
    pub nav: &'a crate::nav::tuning::Nav<2>,
}

impl crate::sim::arm::JointPotential for NavPotential<'_> {
    fn potential(&self, q: &[f64]) -> (f64, nalgebra::DVector<f64>) {
        use crate::nav::NavigationFunction;
        let q2 = [q[0], q[1]];
        if !self.nav.is_free(&q2) {
            return (f64::NAN, nalgebra::DVector::from_element(2, f64::NAN));
        }
        let (f, g) = self.nav.gradient(&q2);
        (f, nalgebra::DVector::from_column_slice(&g))
    }
    fn error(&self, q: &[f64]) -> f64 {
        use crate::nav::NavigationFunction;
        let d = self.nav.destination();
        (q[0] - d[0]).hypot(q[1] - d[1])
    }
}

/// Arm gains from the tuner's unit-mass gains: both scaled by the largest eigenvalue of the
/// mass matrix at the goal.
pub fn arm_gains(arm: &Arm, tuned: &crate::nav::tuning::Tuned<2>) -> crate::sim::arm::ArmGains {
    use crate::nav::NavigationFunction;
    let goal = tuned.nav.destination();
    let m = arm
        .mass_matrix(&goal)
        .symmetric_eigen()
        .eigenvalues
        .max()
        .max(1e-6);
    crate::sim::arm::ArmGains {
        kp: tuned.kp * m,
        kd: tuned.kd * m,
    }
}

/// Drive the arm from rest at `start` on its own rigid-body dynamics (no gravity: the
/// chart is the joint plane) under `τ = −K_p ∇φ − K_d q̇`, checking the parry clearance on
/// the true link shapes at every accepted step (`collided` when it is ≤ 0).
pub fn drive(
    cs: &CSpaceWorld,
    tuned: &crate::nav::tuning::Tuned<2>,
    start: [f64; 2],
    opts: &crate::sim::arm::ArmSimOptions,
) -> crate::sim::arm::ArmRun {
    let pot = NavPotential { nav: &tuned.nav };
    let gains = arm_gains(&cs.scene.arm, tuned);
    let check = |q: &[f64]| {
        let d = cs.scene.clearance(q);
        if d <= 0.0 { -1.0 } else { d }
    };
    crate::sim::arm::simulate(&cs.scene.arm, &pot, gains, &start, opts, Some(&check))
}
