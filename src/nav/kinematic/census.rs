//! The critical-point census of `φ̂ = φ_W ∘ g` over the joint space, joint limits included.
//!
//! The joint space is a product of circles (unbounded rotary joints, periodic), intervals
//! (bounded joints) and lines (unbounded prismatic joints): a manifold with corners. Its
//! strata are the *faces* of the joint box: pick a subset of the bounded joints and pin each
//! at its lower or upper limit; the others move freely. On every face the census looks for
//! the critical points of `φ̂` restricted to the face, by Newton's method on the restricted
//! gradient from random starts inside the face. A point on a face counts when `−∇φ̂` points
//! strictly out of the box through every pinned limit: the limits hold the arm there, and
//! that is where the sublevel sets of `φ̂` change topology. Its index is that of the
//! restricted Hessian. With the interior points (the empty face) these are all the critical
//! points of `φ̂` on the joint space, and Morse theory on manifolds with corners gives
//! `Σ (−1)^index = χ`: 0 when some joint is continuous (a circle factor), 1 otherwise (a
//! contractible box). See `docs/theory.md` ("Arms through their kinematics").
//!
//! A minimum with `φ̂ > 0` is spurious: the end effector rests away from the minimum of `φ_W`.
//! When no minimum with `φ̂ = 0` lies within the limits, the target is unreachable within
//! them and the best minimum on a face is reported as the closest the arm can get.

use nalgebra::{DMatrix, DVector};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::Serialize;

use super::{KinematicNav, position_rank};
use crate::linalg::{nan_max, nan_min};
use crate::robot::Arm;

/// Options of the joint-space census.
#[derive(Clone, Debug)]
pub struct KinCensusOptions {
    /// Random starts in the interior of the joint box. A face of codimension `c` gets
    /// `max(4, starts / 4^c)` starts; a corner is examined directly.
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
    /// Morse index: negative eigenvalues of the Hessian restricted to the point's face.
    pub index: usize,
    /// `φ̂(q)`.
    pub phi: f64,
    /// The end-effector point `g(q)`.
    pub ee: [f64; 3],
    /// Eigenvalues of the restricted Hessian, ascending (empty at a corner).
    pub eigenvalues: Vec<f64>,
    /// Whether the restricted Hessian is numerically singular, or `∇φ̂` vanishes across a
    /// pinned limit (a degenerate point on the boundary).
    pub degenerate: bool,
    /// Whether `q` is a kinematic singularity (the position Jacobian loses rank).
    pub singular: bool,
    /// A minimum where the end effector is not at the workspace minimum (a spurious minimum).
    pub spurious: bool,
    /// The joint limits the point rests on, as `"<joint>=lower"` or `"<joint>=upper"`;
    /// empty inside the joint box.
    pub limits: Vec<String>,
}

/// The census report.
#[derive(Clone, Debug, Serialize)]
pub struct KinCensus {
    /// Critical points, minima first, then by index and `φ̂`.
    pub critical_points: Vec<KinCriticalPoint>,
    /// Starts whose Newton iteration converged to a critical point inside its face.
    pub converged: usize,
    /// Starts tried (interior and faces).
    pub starts: usize,
    /// Faces of the joint box examined (the interior included).
    pub faces: usize,
    /// Number of minima at the target (the inverse-kinematics solutions found).
    pub ik_solutions: usize,
    /// Number of spurious minima.
    pub spurious_minima: usize,
    /// `Σ (−1)^index`.
    pub morse_sum: i64,
    /// The Euler characteristic of the joint space: 0 with a continuous joint, else 1.
    pub euler_characteristic: i64,
    /// Whether a minimum with `φ̂ = 0` lies within the joint limits.
    pub reachable_within_limits: bool,
    /// When the target is unreachable within the limits: the lowest minimum found (on a
    /// face), the closest the arm gets.
    pub boundary_minimum: Option<KinCriticalPoint>,
    /// What fails, one line each; empty when the census finds only inverse-kinematics
    /// minima, no degenerate point, and the Morse relation holds.
    pub violations: Vec<String>,
}

impl KinCensus {
    /// Whether `φ̂` passed: its only minima are at the target, none is degenerate, and
    /// `Σ (−1)^index = χ`.
    pub fn holds(&self) -> bool {
        self.violations.is_empty()
    }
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
/// (periodic) and `[−1, 1]` m for unbounded prismatic joints (sampled there, not a limit).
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

/// A face of the joint box: `pins[i]` is `Some(false)` for joint `i` at its lower limit,
/// `Some(true)` at its upper limit, `None` for a free joint.
type Face = Vec<Option<bool>>;

/// Every face of the box spanned by the bounded joints (`3^b` of them), interior first.
fn faces(bounded: &[bool]) -> Vec<Face> {
    let mut out: Vec<Face> = vec![vec![None; bounded.len()]];
    for (i, &b) in bounded.iter().enumerate() {
        if !b {
            continue;
        }
        let n = out.len();
        for k in 0..n {
            for upper in [false, true] {
                let mut f = out[k].clone();
                f[i] = Some(upper);
                out.push(f);
            }
        }
    }
    out.sort_by_key(|f| f.iter().filter(|p| p.is_some()).count());
    out
}

/// Upper bound on the faces examined (`3^6`: six bounded joints).
pub const MAX_FACES: usize = 729;

/// Multi-start Newton census of `φ̂` over the joint space, its joint-limit faces included
/// (`D == arm.n()`; see the module docs). Minima are spurious when `φ̂` exceeds `φ_W`'s
/// minimum (0) by `1e-9`.
pub fn census<const D: usize>(nav: &KinematicNav, opts: &KinCensusOptions) -> KinCensus {
    use rayon::prelude::*;
    let arm = nav.arm;
    assert_eq!(
        arm.n(),
        D,
        "census dimension must equal the number of joints"
    );
    let (lo, hi, periodic) = joint_box(arm);
    let bounded: Vec<bool> = arm.dofs.iter().map(|d| d.bounded()).collect();
    let mut all_faces = faces(&bounded);
    all_faces.truncate(MAX_FACES);

    // (face, start seed) jobs; a corner needs one.
    let mut jobs: Vec<(usize, u64)> = Vec::new();
    for (fi, f) in all_faces.iter().enumerate() {
        let codim = f.iter().filter(|p| p.is_some()).count();
        let n = if codim == D {
            1
        } else if codim == 0 {
            opts.starts
        } else {
            (opts.starts >> (2 * codim).min(60)).max(4)
        };
        for s in 0..n {
            jobs.push((fi, s as u64));
        }
    }
    let starts = jobs.len();
    let pin = |q: &mut [f64; D], f: &Face| {
        for i in 0..D {
            if let Some(up) = f[i] {
                q[i] = if up { hi[i] } else { lo[i] };
            } else if periodic[i] {
                q[i] = wrap(q[i]);
            }
        }
    };
    let results: Vec<Option<(usize, [f64; D])>> = jobs
        .par_iter()
        .map(|&(fi, s)| {
            let face = &all_faces[fi];
            let free: Vec<usize> = (0..D).filter(|&i| face[i].is_none()).collect();
            let mut rng = StdRng::seed_from_u64(
                opts.seed
                    .wrapping_mul(0x9E37_79B9)
                    .wrapping_add(s)
                    .wrapping_add((fi as u64) << 40),
            );
            let mut q: [f64; D] = std::array::from_fn(|i| rng.random_range(lo[i]..hi[i]));
            pin(&mut q, face);
            let residual = |q: &[f64; D]| -> (f64, DVector<f64>) {
                let g = nav.jet(q).grad;
                let gf = DVector::from_iterator(free.len(), free.iter().map(|&i| g[i]));
                (gf.norm(), gf)
            };
            for _ in 0..opts.max_iter {
                if free.is_empty() {
                    break;
                }
                let j = nav.jet(&q);
                let g = DVector::from_iterator(free.len(), free.iter().map(|&i| j.grad[i]));
                let gn = g.norm();
                if gn < 1e-13 {
                    break;
                }
                let h = DMatrix::from_fn(free.len(), free.len(), |a, b| j.hess[free[a]][free[b]]);
                let step = h.lu().solve(&(-&g)).unwrap_or_else(|| -&g);
                // Backtrack on the restricted ‖∇φ̂‖².
                let mut t = 1.0;
                let mut moved = false;
                for _ in 0..30 {
                    let mut trial = q;
                    for (k, &i) in free.iter().enumerate() {
                        trial[i] += t * step[k];
                    }
                    if residual(&trial).0 < gn * (1.0 - 1e-4 * t) {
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
            pin(&mut q, face);
            let ok = free.is_empty() || residual(&q).0 < 1e-9;
            // Free joints strictly inside their limits (a point on the face's edge belongs to
            // the smaller face, where it is found).
            let inside = free.iter().all(|&i| {
                periodic[i] || !bounded[i] || (q[i] > lo[i] + 1e-9 && q[i] < hi[i] - 1e-9)
            });
            let within =
                (0..D).all(|i| periodic[i] || !bounded[i] || (q[i] >= lo[i] && q[i] <= hi[i]));
            (ok && inside && within).then_some((fi, q))
        })
        .collect();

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
    let mut pts: Vec<(usize, [f64; D])> = Vec::new();
    for (fi, q) in results.into_iter().flatten() {
        if !pts.iter().any(|(f, p)| *f == fi && dist(p, &q) < 1e-6) {
            pts.push((fi, q));
        }
    }
    let generic_rank = position_rank(
        arm,
        &arm.home().iter().map(|v| v + 0.123).collect::<Vec<_>>(),
    );
    let mut cps: Vec<KinCriticalPoint> = pts
        .iter()
        .filter_map(|(fi, q)| {
            let face = &all_faces[*fi];
            let free: Vec<usize> = (0..D).filter(|&i| face[i].is_none()).collect();
            let j = nav.jet(q);
            // On a face, −∇φ̂ must point out through every pinned limit: ∂φ̂/∂q_i > 0 at a
            // lower limit, < 0 at an upper one. Zero is a degenerate boundary point.
            let gscale = nan_max(
                j.grad.iter().fold(0.0f64, |a, b| nan_max(a, b.abs())),
                1e-300,
            );
            let mut boundary_degenerate = false;
            for i in 0..D {
                if let Some(up) = face[i] {
                    let gi = if up { -j.grad[i] } else { j.grad[i] };
                    // A NaN derivative is degenerate too, never a pass.
                    if gi.is_nan() || gscale.is_nan() || gi.abs() <= 1e-9 * gscale.max(1e-9) {
                        boundary_degenerate = true;
                    } else if gi < 0.0 {
                        return None;
                    }
                }
            }
            let h = DMatrix::from_fn(free.len(), free.len(), |a, b| j.hess[free[a]][free[b]]);
            let mut eig: Vec<f64> = if free.is_empty() {
                Vec::new()
            } else {
                h.symmetric_eigen().eigenvalues.iter().copied().collect()
            };
            eig.sort_by(f64::total_cmp);
            let big = eig.iter().fold(0.0f64, |a, b| nan_max(a, b.abs()));
            let small = eig.iter().fold(f64::INFINITY, |a, b| nan_min(a, b.abs()));
            let index = eig.iter().filter(|&&e| e < 0.0).count();
            let ee = arm.ee_position(q);
            // Written so that a NaN eigenvalue makes the point degenerate.
            let regular = small > 1e-9 * nan_max(big, 1e-300);
            let degenerate = boundary_degenerate || (!eig.is_empty() && !regular);
            let limits = (0..D)
                .filter_map(|i| {
                    face[i].map(|up| {
                        format!(
                            "{}={}",
                            arm.dofs[i].name,
                            if up { "upper" } else { "lower" }
                        )
                    })
                })
                .collect();
            Some(KinCriticalPoint {
                q: q.to_vec(),
                index,
                phi: j.re,
                ee: [ee.x, ee.y, ee.z],
                eigenvalues: eig,
                degenerate,
                singular: position_rank(arm, q) < generic_rank,
                spurious: index == 0 && j.re > 1e-9,
                limits,
            })
        })
        .collect();
    cps.sort_by(|a, b| a.index.cmp(&b.index).then(a.phi.total_cmp(&b.phi)));
    let ik_solutions = cps.iter().filter(|c| c.index == 0 && !c.spurious).count();
    let spurious_minima = cps.iter().filter(|c| c.spurious).count();
    let morse_sum: i64 = cps
        .iter()
        .map(|c| if c.index % 2 == 0 { 1 } else { -1 })
        .sum();
    let euler_characteristic = if periodic.iter().any(|&p| p) { 0 } else { 1 };
    let reachable_within_limits = ik_solutions > 0;
    let boundary_minimum = if reachable_within_limits {
        None
    } else {
        cps.iter().find(|c| c.index == 0).cloned()
    };
    let mut violations = Vec::new();
    if let Some(b) = &boundary_minimum {
        violations.push(format!(
            "target unreachable within the joint limits: the closest minimum found rests on {} with the end effector {:.4} m from the target",
            if b.limits.is_empty() {
                "no limit".to_string()
            } else {
                b.limits.join(", ")
            },
            (nalgebra::Vector3::from(b.ee) - nav.task.target()).norm()
        ));
    } else if ik_solutions == 0 {
        violations.push("no minimum found".into());
    }
    if reachable_within_limits && spurious_minima > 0 {
        violations.push(format!(
            "{spurious_minima} spurious minima (the end effector rests away from the target)"
        ));
    }
    let degenerate = cps.iter().filter(|c| c.degenerate).count();
    if degenerate > 0 {
        violations.push(format!("{degenerate} degenerate critical points"));
    }
    if morse_sum != euler_characteristic {
        violations.push(format!(
            "Morse relation fails: sum of (-1)^index over {} critical points is {morse_sum}, \
             the joint space has chi = {euler_characteristic} (critical points missed: more \
             --census-starts may find them)",
            cps.len()
        ));
    }
    KinCensus {
        critical_points: cps,
        converged,
        starts,
        faces: all_faces.len(),
        ik_solutions,
        spurious_minima,
        morse_sum,
        euler_characteristic,
        reachable_within_limits,
        boundary_minimum,
        violations,
    }
}
