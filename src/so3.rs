//! The rotation group SO(3): the hat/vee isomorphism, exp/log that stay accurate near 0 and
//! near π, the right-trivialised inverse differential of exp (for Lie-group integrators),
//! Haar-uniform sampling, geodesic distance, unit quaternions and Euler angles.
//!
//! Conventions (docs/interface.md): a rotation `R` maps body coordinates to world coordinates
//! (`v_world = R · v_body`); on the wire it is a 3×3 matrix given as rows. A quaternion is
//! `[w, x, y, z]` (scalar first) with `R(q) v = q v q*`. Angles are radians. `hat(w)` is the
//! paper's `J(w)`: `hat(w) · v = w × v`.
//!
//! Nothing here calls nalgebra's `angle()`/`axis()`: both go through `acos` of the trace,
//! which loses half the digits near 0 and near π and is NaN once drift lifts the trace
//! above 3. [`angle`] and [`log`] use `atan2` of the skew and trace parts instead, and read
//! the axis near π from the symmetric part.

use nalgebra::{Matrix3, Vector3};
use rand::RngExt;

/// A 3×3 matrix (stored by nalgebra column-major; constructed and printed by rows).
pub type Mat3 = Matrix3<f64>;
/// A 3-vector.
pub type Vec3 = Vector3<f64>;

/// `J(w)`, the skew matrix with `hat(w) · v = w × v`.
#[inline]
pub fn hat(w: &Vec3) -> Mat3 {
    Mat3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// `J⁻¹` of the skew part of `m`: `vee(hat(w)) = w`, and for any matrix
/// `vee(m) = vee((m − mᵀ)/2)`.
#[inline]
pub fn vee(m: &Mat3) -> Vec3 {
    Vec3::new(
        0.5 * (m[(2, 1)] - m[(1, 2)]),
        0.5 * (m[(0, 2)] - m[(2, 0)]),
        0.5 * (m[(1, 0)] - m[(0, 1)]),
    )
}

/// The exponential map: the rotation by angle `|w|` about `w/|w|` (Rodrigues), accurate to
/// a few ulps for every `w`, including `w = 0`.
#[inline]
pub fn exp(w: &Vec3) -> Mat3 {
    exp_minus_identity(w) + Mat3::identity()
}

/// `exp(w) − I`, computed without forming `I` (so a small rotation's increment keeps its
/// relative precision). Integrators update `R ← R + R·(exp(Θ) − I)`: the rounding of the
/// increment is then relative to `|Θ|`, which keeps a steady spin's round-off from adding up
/// coherently step after step.
#[inline]
pub fn exp_minus_identity(w: &Vec3) -> Mat3 {
    let t2 = w.norm_squared();
    // R = I + a·J(w) + b·J(w)², a = sin θ/θ, b = (1 − cos θ)/θ².
    let (a, b) = if t2 < 1e-2 {
        // Taylor series; the first omitted terms are below 1e-21 for θ < 0.1.
        // Horner form with the reciprocals folded at compile time (no divisions).
        const A: [f64; 5] = [1.0, -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362_880.0];
        const B: [f64; 5] = [
            0.5,
            -1.0 / 24.0,
            1.0 / 720.0,
            -1.0 / 40_320.0,
            1.0 / 3_628_800.0,
        ];
        let a = A[0] + t2 * (A[1] + t2 * (A[2] + t2 * (A[3] + t2 * A[4])));
        let b = B[0] + t2 * (B[1] + t2 * (B[2] + t2 * (B[3] + t2 * B[4])));
        (a, b)
    } else {
        let t = t2.sqrt();
        let (sh, ch) = (0.5 * t).sin_cos();
        (2.0 * sh * ch / t, 2.0 * sh * sh / t2)
    };
    // J(w)² = w wᵀ − θ² I.
    let d = -b * t2;
    let (x, y, z) = (w.x, w.y, w.z);
    Mat3::new(
        d + b * x * x,
        b * x * y - a * z,
        b * x * z + a * y,
        b * x * y + a * z,
        d + b * y * y,
        b * y * z - a * x,
        b * x * z - a * y,
        b * y * z + a * x,
        d + b * z * z,
    )
}

/// `(sin θ · axis, cos θ)` of a rotation, read from its skew part and its trace (no clamping
/// needed: both only enter `atan2`).
fn sin_cos_parts(r: &Mat3) -> (Vec3, f64) {
    (vee(r), 0.5 * (r.trace() - 1.0))
}

/// The rotation angle in `[0, π]`: the geodesic distance from `I` in the bi-invariant metric
/// with `|J(w)|² = |w|²`. Finite for any finite matrix (drift is tolerated).
#[inline]
pub fn angle(r: &Mat3) -> f64 {
    let (s, c) = sin_cos_parts(r);
    s.norm().atan2(c)
}

/// The geodesic distance `angle(aᵀ b)` between two rotations, in `[0, π]`.
#[inline]
pub fn distance(a: &Mat3, b: &Mat3) -> f64 {
    angle(&(a.transpose() * b))
}

/// The logarithm: a rotation vector `w` with `|w| ≤ π` and `exp(w) = R`. Accurate near 0
/// (the skew part, scaled by `θ/sin θ`) and near π (the axis from the symmetric part
/// `(R + Rᵀ)/2 − cos θ·I = (1 − cos θ)·a aᵀ`, its sign from the skew part). At exactly π
/// either sign is a logarithm; the one returned is deterministic.
pub fn log(r: &Mat3) -> Vec3 {
    let (s, c) = sin_cos_parts(r);
    let sn = s.norm();
    let theta = sn.atan2(c);
    if c > -0.7 {
        // θ < 134°: sin θ ≥ 0.71 or θ small, where θ/sin θ = 1 + θ²/6 + 7θ⁴/360 + …
        let f = if sn < 1e-4 {
            1.0 + theta * theta / 6.0 * (1.0 + 7.0 / 60.0 * theta * theta)
        } else {
            theta / sn
        };
        return s * f;
    }
    let b = 0.5 * (r + r.transpose()) - Mat3::identity() * c;
    let i = (0..3)
        .max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)]))
        .unwrap_or(0);
    let col: Vec3 = b.column(i).into();
    let n = col.norm();
    if !(n > 0.0) {
        return Vec3::new(theta, 0.0, 0.0);
    }
    let mut a = col / n;
    if a.dot(&s) < 0.0 {
        a = -a;
    }
    a * theta
}

/// The right-trivialised inverse differential of exp: `v ↦ J_r(Θ)⁻¹ v`, so that
/// `d/dt exp(Θ) = exp(Θ)·J(v)` when `Θ̇ = dexp_inv(Θ, v)`. Used by RKMK integrators:
/// `J_r⁻¹(Θ) = I + ½J(Θ) + β J(Θ)²`, `β = (1 − (θ/2) cot(θ/2))/θ²` (`1/12` at `θ = 0`).
/// Valid for `|Θ| < 2π`.
#[inline]
pub fn dexp_inv(theta: &Vec3, v: &Vec3) -> Vec3 {
    let t2 = theta.norm_squared();
    let beta = if t2 < 1e-2 {
        const C: [f64; 3] = [1.0 / 12.0, 1.0 / 720.0, 1.0 / 30_240.0];
        C[0] + t2 * (C[1] + t2 * C[2])
    } else {
        let t = t2.sqrt();
        let h = 0.5 * t;
        (1.0 - h / h.tan()) / t2
    };
    let tv = theta.cross(v);
    v + 0.5 * tv + beta * theta.cross(&tv)
}

/// `‖RᵀR − I‖` (Frobenius): how far a matrix is from orthogonal.
pub fn orthogonality_error(r: &Mat3) -> f64 {
    (r.transpose() * r - Mat3::identity()).norm()
}

/// The nearest rotation to a nearly orthogonal matrix with positive determinant (the
/// orthogonal polar factor), by Newton–Schulz iterations `X ← X(3I − XᵀX)/2`. Only meant
/// for matrices within about 0.1 of SO(3); check [`orthogonality_error`] first.
pub fn project(r: &Mat3) -> Mat3 {
    let mut x = *r;
    for _ in 0..8 {
        let g = x.transpose() * x;
        if (g - Mat3::identity()).norm() < 1e-15 {
            break;
        }
        x = x * (Mat3::identity() * 3.0 - g) * 0.5;
    }
    x
}

/// Why rows or a quaternion are not a rotation ([`rotation_from_rows`], [`quat_checked`]).
/// The message is a short reason for the caller to prefix with the field name.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum RotationError {
    /// An entry is NaN or infinite.
    #[error("entries must be finite numbers")]
    NotFinite,
    /// `‖RᵀR − I‖` exceeds the tolerance.
    #[error("not a rotation: ‖RᵀR − I‖ = {error:.3e} exceeds {tol:.0e}")]
    NotOrthogonal {
        /// `‖RᵀR − I‖`.
        error: f64,
        /// The tolerance it exceeds.
        tol: f64,
    },
    /// `det R ≤ 0`.
    #[error("not a rotation: determinant is negative (a reflection)")]
    Reflection,
    /// The quaternion's norm is not 1 within the tolerance.
    #[error("not a unit quaternion: norm {norm:.9} differs from 1 by more than {tol:.0e}")]
    NotUnit {
        /// The quaternion's norm.
        norm: f64,
        /// The tolerance.
        tol: f64,
    },
}

/// A rotation from its rows, checked: every entry finite, `‖RᵀR − I‖ ≤ tol`, `det R > 0`.
/// Returns the nearest exact rotation ([`project`]). The error is a short reason for the
/// caller to prefix with the field name.
pub fn rotation_from_rows(rows: &[[f64; 3]; 3], tol: f64) -> Result<Mat3, RotationError> {
    if rows.iter().flatten().any(|v| !v.is_finite()) {
        return Err(RotationError::NotFinite);
    }
    let r = Mat3::from_fn(|i, j| rows[i][j]);
    let err = orthogonality_error(&r);
    if !(err <= tol) {
        return Err(RotationError::NotOrthogonal { error: err, tol });
    }
    if r.determinant() <= 0.0 {
        return Err(RotationError::Reflection);
    }
    Ok(project(&r))
}

/// The rows of a matrix, for the wire.
pub fn rows(m: &Mat3) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

/// The rotation of a unit quaternion `[w, x, y, z]` (not checked; see [`quat_checked`]).
#[inline]
pub fn quat_to_rotation(q: &[f64; 4]) -> Mat3 {
    let [w, x, y, z] = *q;
    Mat3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    )
}

/// A quaternion checked to be finite and of norm 1 within `tol`, returned normalised.
pub fn quat_checked(q: &[f64; 4], tol: f64) -> Result<[f64; 4], RotationError> {
    if q.iter().any(|v| !v.is_finite()) {
        return Err(RotationError::NotFinite);
    }
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if !((n - 1.0).abs() <= tol) {
        return Err(RotationError::NotUnit { norm: n, tol });
    }
    Ok(q.map(|v| v / n))
}

/// The unit quaternion `[w, x, y, z]` of a rotation, with `w ≥ 0` (Shepperd's method: read
/// from the largest of the four squared components, so accurate everywhere).
#[inline]
pub fn rotation_to_quat(r: &Mat3) -> [f64; 4] {
    let tr = r.trace();
    let (r00, r11, r22) = (r[(0, 0)], r[(1, 1)], r[(2, 2)]);
    // 4·(largest squared component), and that component's row of the outer product 4 q qᵀ.
    let q = if tr >= r00.max(r11).max(r22) {
        let s = 2.0 * (1.0 + tr).max(0.0).sqrt();
        let k = 1.0 / s;
        [
            0.25 * s,
            (r[(2, 1)] - r[(1, 2)]) * k,
            (r[(0, 2)] - r[(2, 0)]) * k,
            (r[(1, 0)] - r[(0, 1)]) * k,
        ]
    } else if r00 >= r11 && r00 >= r22 {
        let s = 2.0 * (1.0 + r00 - r11 - r22).max(0.0).sqrt();
        let k = 1.0 / s;
        [
            (r[(2, 1)] - r[(1, 2)]) * k,
            0.25 * s,
            (r[(0, 1)] + r[(1, 0)]) * k,
            (r[(0, 2)] + r[(2, 0)]) * k,
        ]
    } else if r11 >= r22 {
        let s = 2.0 * (1.0 - r00 + r11 - r22).max(0.0).sqrt();
        let k = 1.0 / s;
        [
            (r[(0, 2)] - r[(2, 0)]) * k,
            (r[(0, 1)] + r[(1, 0)]) * k,
            0.25 * s,
            (r[(1, 2)] + r[(2, 1)]) * k,
        ]
    } else {
        let s = 2.0 * (1.0 - r00 - r11 + r22).max(0.0).sqrt();
        let k = 1.0 / s;
        [
            (r[(1, 0)] - r[(0, 1)]) * k,
            (r[(0, 2)] + r[(2, 0)]) * k,
            (r[(1, 2)] + r[(2, 1)]) * k,
            0.25 * s,
        ]
    };
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    let k = if q[0] < 0.0 { -1.0 / n } else { 1.0 / n };
    q.map(|v| k * v)
}

/// The Hamilton product `a ⊗ b` (`R(a ⊗ b) = R(a) R(b)`).
pub fn quat_mul(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    let [aw, ax, ay, az] = *a;
    let [bw, bx, by, bz] = *b;
    [
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ]
}

/// A Haar-uniform random rotation, as a unit quaternion of either sign (uniform on S³,
/// Shoemake's subgroup algorithm). Use [`quat_to_rotation`] for the matrix.
pub fn random_quat<G: RngExt + ?Sized>(rng: &mut G) -> [f64; 4] {
    let u1: f64 = rng.random();
    let u2: f64 = rng.random();
    let u3: f64 = rng.random();
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    let tau = std::f64::consts::TAU;
    let (s2, c2) = (tau * u2).sin_cos();
    let (s3, c3) = (tau * u3).sin_cos();
    let q = [b * c3, a * s2, a * c2, b * s3];
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    q.map(|v| v / n)
}

/// A Haar-uniform random rotation.
pub fn random_rotation<G: RngExt + ?Sized>(rng: &mut G) -> Mat3 {
    quat_to_rotation(&random_quat(rng))
}

/// A vector uniform in the ball of radius `radius`.
pub fn random_in_ball<G: RngExt + ?Sized>(rng: &mut G, radius: f64) -> Vec3 {
    loop {
        let v = Vec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        if v.norm_squared() <= 1.0 {
            return v * radius;
        }
    }
}

/// Z-Y-X (yaw, pitch, roll) Euler angles `[roll, pitch, yaw]` of `R = Rz(yaw)·Ry(pitch)·Rx(roll)`:
/// roll and yaw in `(−π, π]`, pitch in `[−π/2, π/2]`. The chart is singular at pitch `±π/2`
/// (gimbal lock), where roll and yaw are not determined and jump.
#[inline]
pub fn euler_zyx(r: &Mat3) -> Vec3 {
    let pitch = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
    let roll = r[(2, 1)].atan2(r[(2, 2)]);
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    Vec3::new(roll, pitch, yaw)
}

/// The rotation of Z-Y-X Euler angles `[roll, pitch, yaw]`.
pub fn from_euler_zyx(a: &Vec3) -> Mat3 {
    exp(&Vec3::new(0.0, 0.0, a.z)) * exp(&Vec3::new(0.0, a.y, 0.0)) * exp(&Vec3::new(a.x, 0.0, 0.0))
}
