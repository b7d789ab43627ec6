//! Navigation functions through the kinematics (the paper's §3.3): `φ̂ = φ_W ∘ g`, with `g`
//! the end-effector origin in the base frame and `φ_W` a workspace potential, and a
//! critical-point census of `φ̂` in joint space.
//!
//! The joint-space gradient is `∇φ̂(q) = J_v(q)ᵀ ∇φ_W(g(q))` with `J_v` the linear rows of
//! the end-effector Jacobian; the census uses exact Hessians from jets carried through the
//! forward kinematics. No inverse kinematics anywhere: the minima of `φ̂` are found by the
//! motion (or by the census's Newton iterations) and are the inverse-kinematics solutions
//! when `φ_W` has its minimum at a reachable target.

use nalgebra::{DMatrix, DVector, Matrix6xX, Point3, Vector3};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::Serialize;

use super::NavigationFunction;
use super::tuning::Nav;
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

/// Options of the joint-space census.
#[derive(Clone, Debug)]
pub struct KinCensusOptions {
    /// Random starts in the joint box.
    pub starts: usize,
    /// Seed.
    pub seed: u64,
    /// Newton iterations per start.
    pub max_iter: usize,
}

impl Default for KinCensusOptions {
    fn default() -> Self {
        KinCensusOptions {
            starts: 400,
            seed: 1,
            max_iter: 60,
        }
    }
}

/// One critical point of `φ̂` in joint space.
#[derive(Clone, Debug, Serialize)]
pub struct KinCriticalPoint {
    /// Joint configuration (rotary coordinates of unbounded joints wrapped to `(−π, π]`).
    pub q: Vec<f64>,
    /// Morse index (negative Hessian eigenvalues).
    pub index: usize,
    /// `φ̂(q)`.
    pub phi: f64,
    /// The end-effector point `g(q)`.
    pub ee: [f64; 3],
    /// Hessian eigenvalues, ascending.
    pub eigenvalues: Vec<f64>,
    /// Whether the Hessian is numerically singular.
    pub degenerate: bool,
    /// Whether `q` is a kinematic singularity (the position Jacobian loses rank).
    pub singular: bool,
    /// A minimum where the end effector is not at the workspace minimum (a spurious minimum).
    pub spurious: bool,
}

/// The census report.
#[derive(Clone, Debug, Serialize)]
pub struct KinCensus {
    /// Critical points, minima first, then by index and `φ̂`.
    pub critical_points: Vec<KinCriticalPoint>,
    /// Starts whose Newton iteration converged to a critical point inside the joint box.
    pub converged: usize,
    /// Starts tried.
    pub starts: usize,
    /// Number of minima at the target (the inverse-kinematics solutions found).
    pub ik_solutions: usize,
    /// Number of spurious minima.
    pub spurious_minima: usize,
    /// `Σ (−1)^index`.
    pub morse_sum: i64,
}

fn wrap(x: f64) -> f64 {
    let t = (x + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    if t <= -std::f64::consts::PI {
        t + std::f64::consts::TAU
    } else {
        t
    }
}

/// The sampling box of the census: the joint limits, `[−π, π]` for unbounded rotary joints
/// (periodic) and `[−1, 1]` m for unbounded prismatic joints.
pub fn joint_box(arm: &Arm) -> (Vec<f64>, Vec<f64>, Vec<bool>) {
    let mut lo = Vec::new();
    let mut hi = Vec::new();
    let mut periodic = Vec::new();
    for d in &arm.dofs {
        if d.bounded() {
            lo.push(d.lower);
            hi.push(d.upper);
            periodic.push(false);
        } else if d.kind.is_rotary() {
            lo.push(-std::f64::consts::PI);
            hi.push(std::f64::consts::PI);
            periodic.push(true);
        } else {
            lo.push(-1.0);
            hi.push(1.0);
            periodic.push(false);
        }
    }
    (lo, hi, periodic)
}

/// Multi-start Newton census of `φ̂` over the joint box (`D == arm.n()`). Critical points
/// outside a bounded joint's limits are dropped (the boundary of the joint box itself is
/// not examined). Minima are spurious when `φ̂` exceeds `φ_W`'s minimum (0) by `1e-9`.
pub fn census<const D: usize>(nav: &KinematicNav, opts: &KinCensusOptions) -> KinCensus {
    use rayon::prelude::*;
    let arm = nav.arm;
    assert_eq!(
        arm.n(),
        D,
        "census dimension must equal the number of joints"
    );
    let (lo, hi, periodic) = joint_box(arm);
    let norm_wrap = |q: &mut [f64; D]| {
        for i in 0..D {
            if periodic[i] {
                q[i] = wrap(q[i]);
            }
        }
    };
    let results: Vec<Option<[f64; D]>> = (0..opts.starts)
        .into_par_iter()
        .map(|s| {
            let mut rng =
                StdRng::seed_from_u64(opts.seed.wrapping_mul(0x9E37_79B9).wrapping_add(s as u64));
            let mut q: [f64; D] = std::array::from_fn(|i| rng.random_range(lo[i]..hi[i]));
            for _ in 0..opts.max_iter {
                let j = nav.jet(&q);
                let g = DVector::from_column_slice(&j.grad);
                let gn = g.norm();
                if gn < 1e-13 {
                    break;
                }
                let h = DMatrix::from_fn(D, D, |a, b| j.hess[a][b]);
                let step = h.clone().lu().solve(&(-&g)).unwrap_or_else(|| -&g);
                // Backtrack on ‖∇φ̂‖².
                let mut t = 1.0;
                let mut moved = false;
                for _ in 0..30 {
                    let trial: [f64; D] = std::array::from_fn(|i| q[i] + t * step[i]);
                    let gt = nav.jet(&trial).grad;
                    if gt.iter().map(|v| v * v).sum::<f64>().sqrt() < gn * (1.0 - 1e-4 * t) {
                        q = trial;
                        moved = true;
                        break;
                    }
                    t *= 0.5;
                }
                if !moved {
                    break;
                }
            }
            norm_wrap(&mut q);
            let g = nav.jet(&q).grad;
            let ok = g.iter().map(|v| v * v).sum::<f64>().sqrt() < 1e-9;
            let inside =
                (0..D).all(|i| periodic[i] || (q[i] >= lo[i] - 1e-12 && q[i] <= hi[i] + 1e-12));
            (ok && inside).then_some(q)
        })
        .collect();
    let mut pts: Vec<[f64; D]> = Vec::new();
    let dist = |a: &[f64; D], b: &[f64; D]| {
        (0..D)
            .map(|i| {
                let d = if periodic[i] {
                    wrap(a[i] - b[i])
                } else {
                    a[i] - b[i]
                };
                d * d
            })
            .sum::<f64>()
            .sqrt()
    };
    let converged = results.iter().flatten().count();
    for q in results.into_iter().flatten() {
        if !pts.iter().any(|p| dist(p, &q) < 1e-6) {
            pts.push(q);
        }
    }
    let generic_rank = position_rank(
        arm,
        &arm.home().iter().map(|v| v + 0.123).collect::<Vec<_>>(),
    );
    let mut cps: Vec<KinCriticalPoint> = pts
        .iter()
        .map(|q| {
            let j = nav.jet(q);
            let h = DMatrix::from_fn(D, D, |a, b| j.hess[a][b]);
            let mut eig: Vec<f64> = h.symmetric_eigen().eigenvalues.iter().copied().collect();
            eig.sort_by(f64::total_cmp);
            let big = eig.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            let small = eig.iter().fold(f64::INFINITY, |a, b| a.min(b.abs()));
            let index = eig.iter().filter(|&&e| e < 0.0).count();
            let ee = arm.ee_position(q);
            let degenerate = small <= 1e-9 * big.max(1e-300);
            KinCriticalPoint {
                q: q.to_vec(),
                index,
                phi: j.re,
                ee: [ee.x, ee.y, ee.z],
                eigenvalues: eig,
                degenerate,
                singular: position_rank(arm, q) < generic_rank,
                spurious: index == 0 && j.re > 1e-9,
            }
        })
        .collect();
    cps.sort_by(|a, b| a.index.cmp(&b.index).then(a.phi.total_cmp(&b.phi)));
    let ik_solutions = cps.iter().filter(|c| c.index == 0 && !c.spurious).count();
    let spurious_minima = cps.iter().filter(|c| c.spurious).count();
    let morse_sum = cps
        .iter()
        .map(|c| if c.index % 2 == 0 { 1 } else { -1 })
        .sum();
    KinCensus {
        critical_points: cps,
        converged,
        starts: opts.starts,
        ik_solutions,
        spurious_minima,
        morse_sum,
    }
}

/// The rank of the end-effector position Jacobian (3×n) at `q`.
pub fn position_rank(arm: &Arm, q: &[f64]) -> usize {
    let (_, j) = arm.ee_jacobian(q);
    let jv = j.rows(0, 3).into_owned();
    let s = jv.svd(false, false).singular_values;
    let big = s.iter().fold(0.0f64, |a, &b| a.max(b));
    s.iter().filter(|&&v| v > 1e-9 * big.max(1e-300)).count()
}
