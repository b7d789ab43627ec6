//! Navigation functions through the kinematics (the paper's §3.3): `φ̂ = φ_W ∘ g`, with `g`
//! the end-effector origin in the base frame and `φ_W` a workspace potential, and a
//! critical-point census of `φ̂` in joint space.
//!
//! The joint-space gradient is `∇φ̂(q) = J_v(q)ᵀ ∇φ_W(g(q))` with `J_v` the linear rows of
//! the end-effector Jacobian; the census uses exact Hessians from jets carried through the
//! forward kinematics. No inverse kinematics anywhere: the minima of `φ̂` are found by the
//! motion (or by the census's Newton iterations) and are the inverse-kinematics solutions
//! when `φ_W` has its minimum at a reachable target.

mod census;

pub use census::{KinCensus, KinCensusOptions, KinCriticalPoint, census, joint_box};

use nalgebra::{DVector, Matrix6xX, Point3, Vector3};

use super::Nav;
use super::NavigationFunction;
use crate::robot::Arm;
use crate::scalar::{Jet2, Scalar};

/// The workspace potential `φ_W`.
#[derive(Clone, Debug)]
pub enum Task {
    /// Hooke's law `½‖w − target‖²` (m²), `target` in the base frame.
    Hooke {
        /// The target point, m.
        target: Vector3<f64>,
    },
    /// A planar world's navigation function of the end effector's `(x, y)`.
    World2(Nav<2>),
    /// A spatial world's navigation function of the end effector's `(x, y, z)`.
    World3(Nav<3>),
}

impl Task {
    /// `(φ_W(w), ∇φ_W(w))`.
    pub fn eval(&self, w: &Vector3<f64>) -> (f64, Vector3<f64>) {
        match self {
            Task::Hooke { target } => {
                let d = w - target;
                (0.5 * d.norm_squared(), d)
            }
            Task::World2(n) => {
                let (f, g) = n.gradient(&[w.x, w.y]);
                (f, Vector3::new(g[0], g[1], 0.0))
            }
            Task::World3(n) => {
                let (f, g) = n.gradient(&[w.x, w.y, w.z]);
                (f, Vector3::from(g))
            }
        }
    }

    /// The value, gradient and Hessian of `φ_W` at `w`.
    fn second(&self, w: [f64; 3]) -> (f64, [f64; 3], [[f64; 3]; 3]) {
        match self {
            Task::Hooke { target } => {
                let d = [w[0] - target.x, w[1] - target.y, w[2] - target.z];
                let e = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
                (0.5 * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]), d, e)
            }
            Task::World2(n) => {
                let j = n.hessian(&[w[0], w[1]]);
                let h = j.hess;
                (
                    j.re,
                    [j.grad[0], j.grad[1], 0.0],
                    [[h[0][0], h[0][1], 0.0], [h[1][0], h[1][1], 0.0], [0.0; 3]],
                )
            }
            Task::World3(n) => {
                let j = n.hessian(&w);
                (j.re, j.grad, j.hess)
            }
        }
    }

    /// Whether `w` is in the task's free space (always for Hooke).
    pub fn is_free(&self, w: &Vector3<f64>) -> bool {
        match self {
            Task::Hooke { .. } => true,
            Task::World2(n) => n.is_free(&[w.x, w.y]),
            Task::World3(n) => n.is_free(&[w.x, w.y, w.z]),
        }
    }

    /// The workspace destination, as a 3-vector (z = 0 for planar worlds).
    pub fn target(&self) -> Vector3<f64> {
        match self {
            Task::Hooke { target } => *target,
            Task::World2(n) => {
                let d = n.destination();
                Vector3::new(d[0], d[1], 0.0)
            }
            Task::World3(n) => Vector3::from(n.destination()),
        }
    }
}

/// `φ̂ = φ_W ∘ g` for an arm. See the module documentation.
#[derive(Clone, Debug)]
pub struct KinematicNav<'a> {
    /// The arm (its end-effector link is the point).
    pub arm: &'a Arm,
    /// The workspace potential.
    pub task: Task,
    chain: Vec<usize>,
}

impl<'a> KinematicNav<'a> {
    /// Build for `arm`'s end-effector link.
    pub fn new(arm: &'a Arm, task: Task) -> Self {
        let chain = arm.chain(arm.ee);
        KinematicNav { arm, task, chain }
    }

    /// `φ̂(q)`.
    pub fn value(&self, q: &[f64]) -> f64 {
        self.task.eval(&self.arm.ee_position(q)).0
    }

    /// `(φ̂(q), ∇φ̂(q), g(q))`: the value, the joint-space gradient and the end-effector
    /// point. `frames` and `jac` are scratch buffers (any contents).
    pub fn gradient_with(
        &self,
        q: &[f64],
        frames: &mut Vec<nalgebra::Isometry3<f64>>,
        jac: &mut Matrix6xX<f64>,
        grad: &mut DVector<f64>,
    ) -> (f64, Vector3<f64>) {
        self.arm.forward_into(q, frames);
        let p = Point3::from(frames[self.arm.ee].translation.vector);
        self.arm.jacobian_into(frames, self.arm.ee, &p, jac);
        let (f, gw) = self.task.eval(&p.coords);
        for d in 0..self.arm.n() {
            grad[d] = jac[(0, d)] * gw.x + jac[(1, d)] * gw.y + jac[(2, d)] * gw.z;
        }
        (f, p.coords)
    }

    /// `(φ̂(q), ∇φ̂(q), g(q))`, allocating.
    pub fn gradient(&self, q: &[f64]) -> (f64, DVector<f64>, Vector3<f64>) {
        let n = self.arm.n();
        let mut frames = Vec::with_capacity(self.arm.links.len());
        let mut jac = Matrix6xX::zeros(n);
        let mut grad = DVector::zeros(n);
        let (f, p) = self.gradient_with(q, &mut frames, &mut jac, &mut grad);
        (f, grad, p)
    }

    /// `φ̂` with its exact gradient and Hessian (`D == arm.n()`).
    pub fn jet<const D: usize>(&self, q: &[f64; D]) -> Jet2<D> {
        let x = Jet2::<D>::point(q);
        let w = self.arm.point_generic(&x, &self.chain, [0.0; 3]);
        let (f, df, d2f) = self.task.second(std::array::from_fn(|i| w[i].re()));
        Jet2::compose(&w, f, &df, &d2f)
    }
}

/// The rank of the end-effector position Jacobian (3×n) at `q`.
pub fn position_rank(arm: &Arm, q: &[f64]) -> usize {
    let (_, j) = arm.ee_jacobian(q);
    let jv = j.rows(0, 3).into_owned();
    let s = jv.svd(false, false).singular_values;
    let big = s.iter().fold(0.0f64, |a, &b| crate::linalg::nan_max(a, b));
    s.iter()
        .filter(|&&v| v > 1e-9 * crate::linalg::nan_max(big, 1e-300))
        .count()
}
