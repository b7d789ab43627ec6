//! Ellipses and ellipsoids, analytically: the exact Euclidean signed distance (closest point
//! by the monotone root of the Lagrange equation, found by bisection), ray casts, and the
//! matrix `A` of `β = (q − c)ᵀ A (q − c) − 1`.

use super::la;

/// The ellipsoid `{c + R·y : Σ (y_i / e_i)² ≤ 1}` in `D` dimensions.
#[derive(Clone, Debug, PartialEq)]
pub struct Ellipsoid<const D: usize> {
    /// Centre `c` (world frame).
    pub center: [f64; D],
    /// Rotation `R` (rows); its columns are the axes.
    pub rot: [[f64; D]; D],
    /// Semi-axes `e_i > 0`.
    pub semi_axes: [f64; D],
}

impl<const D: usize> Ellipsoid<D> {
    /// World → local coordinates `y = Rᵀ (q − c)`.
    pub fn to_local(&self, q: &[f64; D]) -> [f64; D] {
        la::mat_t_vec(&self.rot, &la::sub(q, &self.center))
    }

    /// Local → world coordinates.
    pub fn to_world(&self, y: &[f64; D]) -> [f64; D] {
        la::add(&self.center, &la::mat_vec(&self.rot, y))
    }

    /// The smallest axis-aligned box containing the ellipsoid.
    pub fn aabb(&self) -> ([f64; D], [f64; D]) {
        let ext: [f64; D] = std::array::from_fn(|i| {
            (0..D)
                .map(|k| (self.rot[i][k] * self.semi_axes[k]).powi(2))
                .sum::<f64>()
                .sqrt()
        });
        (la::sub(&self.center, &ext), la::add(&self.center, &ext))
    }

    /// `A = R diag(1/e²) Rᵀ`.
    pub fn matrix(&self) -> [[f64; D]; D] {
        std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                (0..D)
                    .map(|k| {
                        self.rot[i][k] * self.rot[j][k] / (self.semi_axes[k] * self.semi_axes[k])
                    })
                    .sum()
            })
        })
    }

    /// The exact signed Euclidean distance to the boundary (negative inside).
    ///
    /// Each local coordinate is replaced by `max(|y_i|, ε)` with `ε = 1e-12·max e` first; the
    /// distance is 1-Lipschitz, so this changes it by at most `√D·ε` and removes every
    /// degenerate case of the closest-point equations.
    pub fn signed_distance(&self, q: &[f64; D]) -> f64 {
        let e = self.semi_axes;
        let emax = e.iter().cloned().fold(0.0, f64::max);
        let eps = 1e-12 * emax;
        let y: [f64; D] = self.to_local(q).map(|v| v.abs().max(eps));
        let level: f64 = (0..D).map(|i| (y[i] / e[i]).powi(2)).sum::<f64>() - 1.0;
        // smallest axis
        let m = (0..D).fold(0, |m, i| if e[i] < e[m] { i } else { m });
        // F(t) = Σ (e_i y_i / (t + e_i²))² − 1, strictly decreasing on (−e_m², ∞).
        let f = |t: f64| -> f64 {
            (0..D)
                .map(|i| (e[i] * y[i] / (t + e[i] * e[i])).powi(2))
                .sum::<f64>()
                - 1.0
        };
        let ynorm = la::norm(&y);
        // F(lo) ≥ 0 ≥ F(hi), lo ≤ hi.
        let mut lo = -e[m] * e[m] + e[m] * y[m];
        let mut hi = (emax * ynorm).max(lo);
        // Bisect to full precision.
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if f(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let t = 0.5 * (lo + hi);
        let mut x: [f64; D] = std::array::from_fn(|i| e[i] * e[i] * y[i] / (t + e[i] * e[i]));
        // The smallest axis' coordinate is ill-conditioned near t = −e_m²: take it from the
        // constraint instead.
        let rest: f64 = (0..D)
            .filter(|&i| i != m)
            .map(|i| (x[i] / e[i]).powi(2))
            .sum();
        x[m] = e[m] * (1.0 - rest).max(0.0).sqrt();
        let d = la::dist(&x, &y);
        if level < 0.0 { -d } else { d }
    }

    /// The parameters `t > 1e-12·max e` at which the ray `origin + t·dir` meets the boundary,
    /// in increasing order (none, one when tangent or starting inside, or two).
    pub fn ray_params(&self, origin: &[f64; D], dir: &[f64; D]) -> Vec<f64> {
        let o = self.to_local(origin);
        let d = la::mat_t_vec(&self.rot, dir);
        let os: [f64; D] = std::array::from_fn(|i| o[i] / self.semi_axes[i]);
        let ds: [f64; D] = std::array::from_fn(|i| d[i] / self.semi_axes[i]);
        let a = la::dot(&ds, &ds);
        let b = la::dot(&os, &ds);
        let c = la::dot(&os, &os) - 1.0;
        let disc = b * b - a * c;
        if disc < 0.0 || a <= 0.0 {
            return vec![];
        }
        let s = disc.sqrt();
        // numerically stable roots
        let qv = -(b + b.signum() * s);
        let (mut t1, mut t2) = if qv != 0.0 {
            (qv / a, c / qv)
        } else {
            (0.0, 0.0)
        };
        if t1 > t2 {
            std::mem::swap(&mut t1, &mut t2);
        }
        let tiny = 1e-12 * self.semi_axes.iter().cloned().fold(0.0, f64::max);
        [t1, t2].into_iter().filter(|&t| t > tiny).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_matches_brute_force() {
        let e = Ellipsoid {
            center: [0.5, -1.0],
            rot: la::rot2(0.4),
            semi_axes: [3.0, 1.0],
        };
        let pts: Vec<[f64; 2]> = (0..20000)
            .map(|k| {
                let t = k as f64 / 20000.0 * std::f64::consts::TAU;
                e.to_world(&[3.0 * t.cos(), t.sin()])
            })
            .collect();
        for q in [
            [0.5, -1.0],
            [4.0, 2.0],
            [0.6, -0.5],
            [-3.0, -2.0],
            [0.5, -1.9],
        ] {
            let brute = pts
                .iter()
                .map(|p| la::dist(p, &q))
                .fold(f64::INFINITY, crate::linalg::nan_min);
            let d = e.signed_distance(&q);
            assert!((d.abs() - brute).abs() < 1e-6, "{q:?}: {d} vs {brute}");
        }
        // centre of a sphere-like ellipsoid: distance = −smallest semi-axis
        let s = Ellipsoid {
            center: [0.0; 3],
            rot: la::identity(),
            semi_axes: [2.0, 2.0, 1.0],
        };
        assert!((s.signed_distance(&[0.0; 3]) + 1.0).abs() < 1e-9);
        assert!((s.signed_distance(&[0.0, 0.0, 3.0]) - 2.0).abs() < 1e-9);
    }

    #[test]
    fn rays_hit_the_boundary() {
        let e = Ellipsoid {
            center: [0.0, 0.0, 0.0],
            rot: la::rpy_matrix(0.1, 0.2, 0.3),
            semi_axes: [1.0, 2.0, 3.0],
        };
        let t = e.ray_params(&[0.0; 3], &[1.0, 0.0, 0.0]);
        assert_eq!(t.len(), 1);
        assert!(e.signed_distance(&[t[0], 0.0, 0.0]).abs() < 1e-9);
        let t = e.ray_params(&[-10.0, 0.0, 0.0], &[1.0, 0.0, 0.0]);
        assert_eq!(t.len(), 2);
    }
}
