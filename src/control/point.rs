//! The laws of a unit point mass: the natural-motion law `u = −K_p ∇φ − K_d q̇` of a
//! navigation function (the one expression the simulator, the planners' executors and the
//! `natmo/nav/{world}` service share) and the interface every point-mass law implements.

use crate::nav::Potential;

/// The control of a unit point mass at one state, and `φ` there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointControl<const D: usize> {
    /// The acceleration command, m/s².
    pub u: [f64; D],
    /// The navigation function at the state.
    pub phi: f64,
}

/// Where the control of a point mass comes from: computed in process ([`NaturalMotion`]) or
/// asked of a service over the bus (`natmo::bus::RemoteNav`).
pub trait PointFeedback<const D: usize>: Sync {
    /// The control at `(q, dq)`: `Ok(None)` when `q` is outside free space (the
    /// integrator rejects the stage and shortens the step), `Err` when the controller cannot
    /// answer (the run stops with that error).
    fn feedback(&self, q: &[f64; D], dq: &[f64; D]) -> Result<Option<PointControl<D>>, String>;

    /// The control at time `t` (s since the start of the run): the same as
    /// [`PointFeedback::feedback`] for the time-invariant laws; a path tracker's reference
    /// moves with time.
    fn feedback_at(
        &self,
        _t: f64,
        q: &[f64; D],
        dq: &[f64; D],
    ) -> Result<Option<PointControl<D>>, String> {
        self.feedback(q, dq)
    }
}

/// The natural-motion law `u = −K_p ∇φ − K_d q̇` of a navigation function, in process: the
/// same expression as the `natmo/nav/{world}` service ([`natural_motion`]).
pub struct NaturalMotion<'a, N: ?Sized> {
    /// The navigation function.
    pub nav: &'a N,
    /// `K_p`.
    pub kp: f64,
    /// `K_d`.
    pub kd: f64,
}

/// On any [`Potential`] (a navigation function, or an artificial potential field): one
/// evaluation per stage.
impl<const D: usize, N: Potential<D> + ?Sized> PointFeedback<D> for NaturalMotion<'_, N> {
    fn feedback(&self, q: &[f64; D], dq: &[f64; D]) -> Result<Option<PointControl<D>>, String> {
        match self.nav.potential(q) {
            Ok((phi, g)) => Ok(Some(PointControl {
                u: natural_motion(self.kp, self.kd, &g, dq),
                phi,
            })),
            Err(_) => Ok(None),
        }
    }
}

/// The natural-motion law of a unit mass, `u = −kp·∇φ − kd·q̇`: the one expression every
/// in-process simulation and the service use, so that they agree to the last bit.
#[inline]
pub fn natural_motion<const D: usize>(
    kp: f64,
    kd: f64,
    grad: &[f64; D],
    dq: &[f64; D],
) -> [f64; D] {
    std::array::from_fn(|i| -kp * grad[i] - kd * dq[i])
}

/// Bound `u` by limits the way the plant does: first the speed bound (no acceleration along
/// `dq` once `|dq| ≥ v_max`), then `|u| ≤ a_max` by scaling. A plain saturation: the energy
/// argument does not survive it in general (the `natural` law under limits).
pub fn limit<const D: usize>(
    u: &mut [f64; D],
    dq: &[f64; D],
    a_max: Option<f64>,
    v_max: Option<f64>,
) {
    crate::world::Actuation {
        acceleration: a_max,
        speed: v_max,
    }
    .apply(u, dq);
}
