//! Driving the arm on its own dynamics with the tuned C-space navigation function.

use super::{CSpaceWorld, Scene};
use crate::robot::Arm;

/// The tuned navigation function as a joint potential for [`crate::sim::arm::simulate`]:
/// NaN outside the fitted free space (the integrator then shortens its step), error in rad.
pub struct NavPotential<'a, const D: usize = 2> {
    /// The tuned function.
    pub nav: &'a crate::nav::Nav<D>,
}

impl<const D: usize> crate::sim::arm::JointPotential for NavPotential<'_, D> {
    fn potential(&self, q: &[f64]) -> (f64, nalgebra::DVector<f64>) {
        use crate::nav::NavigationFunction;
        let qd: [f64; D] = std::array::from_fn(|i| q[i]);
        if !self.nav.is_free(&qd) {
            return (f64::NAN, nalgebra::DVector::from_element(D, f64::NAN));
        }
        let (f, g) = self.nav.gradient(&qd);
        (f, nalgebra::DVector::from_column_slice(&g))
    }
    fn error(&self, q: &[f64]) -> f64 {
        use crate::nav::NavigationFunction;
        let d = self.nav.destination();
        (0..D).map(|i| (q[i] - d[i]).powi(2)).sum::<f64>().sqrt()
    }
}

/// Arm gains from the tuner's unit-mass gains: both scaled by the largest eigenvalue of the
/// mass matrix at the goal.
pub fn arm_gains<const D: usize>(
    arm: &Arm,
    tuned: &crate::certify::Tuned<D>,
) -> crate::sim::arm::ArmGains {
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
    tuned: &crate::certify::Tuned<2>,
    start: [f64; 2],
    opts: &crate::sim::arm::ArmSimOptions,
) -> crate::sim::arm::ArmRun {
    drive_scene(&cs.scene, tuned, start, opts)
}

/// [`drive`] for any number of joints: the arm of `scene` under the tuned function of its
/// joint space.
pub fn drive_scene<const D: usize>(
    scene: &Scene,
    tuned: &crate::certify::Tuned<D>,
    start: [f64; D],
    opts: &crate::sim::arm::ArmSimOptions,
) -> crate::sim::arm::ArmRun {
    drive_scene_observed(scene, tuned, start, opts, &mut NoObserver)
}

struct NoObserver;

impl crate::sim::arm::ArmObserver for NoObserver {
    fn observe(&mut self, _: &crate::sim::arm::ArmSample<'_>) {}
}

/// [`drive_scene`], calling `obs` with the start and every accepted step.
pub fn drive_scene_observed<const D: usize>(
    scene: &Scene,
    tuned: &crate::certify::Tuned<D>,
    start: [f64; D],
    opts: &crate::sim::arm::ArmSimOptions,
    obs: &mut dyn crate::sim::arm::ArmObserver,
) -> crate::sim::arm::ArmRun {
    let pot = NavPotential { nav: &tuned.nav };
    let gains = arm_gains(&scene.arm, tuned);
    let check = |q: &[f64]| {
        let d = scene.clearance(q);
        if d <= 0.0 { -1.0 } else { d }
    };
    let ctl = crate::sim::arm::NaturalMotionArm {
        arm: &scene.arm,
        pot: &pot,
        gains,
        gravity: opts.gravity,
    };
    crate::sim::arm::simulate_observed(&scene.arm, &ctl, &pot, &start, opts, Some(&check), obs)
}
