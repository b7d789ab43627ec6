//! Small dense linear algebra on `[[f64; D]; D]` arrays, generic over `D` (nalgebra's
//! decompositions need dimension bounds that const-generic code cannot name).

/// Solve `A x = b` by Gaussian elimination with partial pivoting; `None` when `A` is
/// singular to working precision.
pub fn solve<const D: usize>(mut a: [[f64; D]; D], mut b: [f64; D]) -> Option<[f64; D]> {
    let scale = a
        .iter()
        .flat_map(|r| r.iter())
        .fold(0.0f64, |m, x| nan_max(m, x.abs()));
    if !(scale.is_finite() && scale > 0.0) {
        return None;
    }
    for col in 0..D {
        let mut piv = col;
        for r in col + 1..D {
            if a[r][col].abs() > a[piv][col].abs() {
                piv = r;
            }
        }
        if a[piv][col].abs() <= 1e-14 * scale {
            return None;
        }
        a.swap(piv, col);
        b.swap(piv, col);
        for r in col + 1..D {
            let f = a[r][col] / a[col][col];
            for c in col..D {
                a[r][c] -= f * a[col][c];
            }
            b[r] -= f * b[col];
        }
    }
    let mut x = [0.0; D];
    for i in (0..D).rev() {
        let mut s = b[i];
        for j in i + 1..D {
            s -= a[i][j] * x[j];
        }
        x[i] = s / a[i][i];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Eigenvalues of a symmetric matrix, ascending, by cyclic Jacobi rotations (accurate to a
/// few ulps of the largest eigenvalue). Only the upper triangle is read.
pub fn symmetric_eigenvalues<const D: usize>(mut a: [[f64; D]; D]) -> [f64; D] {
    for i in 0..D {
        for j in 0..i {
            a[i][j] = a[j][i];
        }
    }
    for _sweep in 0..64 {
        let mut off = 0.0;
        let mut diag = 0.0;
        for i in 0..D {
            diag += a[i][i] * a[i][i];
            for j in i + 1..D {
                off += a[i][j] * a[i][j];
            }
        }
        if off <= 1e-32 * diag || off == 0.0 {
            break;
        }
        for p in 0..D {
            for q in p + 1..D {
                if a[p][q] == 0.0 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..D {
                    let akp = a[k][p];
                    let akq = a[k][q];
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..D {
                    let apk = a[p][k];
                    let aqk = a[q][k];
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
            }
        }
    }
    let mut ev: [f64; D] = std::array::from_fn(|i| a[i][i]);
    ev.sort_by(f64::total_cmp);
    ev
}

/// `A x`.
pub fn mat_vec<const D: usize>(a: &[[f64; D]; D], x: &[f64; D]) -> [f64; D] {
    std::array::from_fn(|i| (0..D).map(|j| a[i][j] * x[j]).sum())
}

/// Euclidean norm.
pub fn norm<const D: usize>(x: &[f64; D]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// The Euclidean distance `‖a − b‖`.
pub fn dist<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    (0..D).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
}

/// The larger of `a` and `b`, and NaN if either is NaN. [`f64::max`] returns the other
/// argument when one is NaN, so a fold of errors or distances with it hides a NaN (a NaN
/// error folds to 0 and passes any tolerance); every check that decides something (a test,
/// a certificate, a tolerance) folds with this instead, so that a NaN makes it fail.
pub fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// The smaller of `a` and `b`, and NaN if either is NaN (see [`nan_max`]).
pub fn nan_min(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.min(b)
    }
}

/// The determinant of a small square matrix (rows), by Gaussian elimination with partial
/// pivoting.
pub fn determinant<const D: usize>(mut a: [[f64; D]; D]) -> f64 {
    let mut det = 1.0;
    for col in 0..D {
        let mut piv = col;
        for r in col + 1..D {
            if a[r][col].abs() > a[piv][col].abs() {
                piv = r;
            }
        }
        if a[piv][col] == 0.0 {
            return 0.0;
        }
        if piv != col {
            a.swap(piv, col);
            det = -det;
        }
        det *= a[col][col];
        for r in col + 1..D {
            let f = a[r][col] / a[col][col];
            for c in col..D {
                a[r][c] -= f * a[col][c];
            }
        }
    }
    det
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_max_and_nan_min_propagate_nan() {
        let nan = f64::NAN;
        for (a, b) in [(nan, 1.0), (1.0, nan), (nan, nan), (nan, f64::INFINITY)] {
            assert!(nan_max(a, b).is_nan(), "nan_max({a}, {b})");
            assert!(nan_min(a, b).is_nan(), "nan_min({a}, {b})");
        }
        assert_eq!(nan_max(-2.0, 3.0), 3.0);
        assert_eq!(nan_min(-2.0, 3.0), -2.0);
        assert_eq!(nan_max(f64::NEG_INFINITY, -1.0), -1.0);
        // A fold of errors: f64::max hides the NaN, nan_max keeps it.
        let errors = [1e-14, nan, 2e-14];
        assert_eq!(errors.iter().copied().fold(0.0, f64::max), 2e-14);
        assert!(errors.iter().copied().fold(0.0, nan_max).is_nan());
        assert!(errors.iter().copied().fold(f64::INFINITY, nan_min).is_nan());
    }

    #[test]
    fn solves_and_diagonalises() {
        let a = [[4.0, 1.0, 0.5], [1.0, 3.0, -1.0], [0.5, -1.0, 2.0]];
        let x = solve(a, [1.0, 2.0, 3.0]).unwrap();
        let b = mat_vec(&a, &x);
        for (bi, ei) in b.iter().zip([1.0, 2.0, 3.0]) {
            assert!((bi - ei).abs() < 1e-13);
        }
        let ev = symmetric_eigenvalues(a);
        let tr: f64 = ev.iter().sum();
        assert!((tr - 9.0).abs() < 1e-12);
        let det = ev.iter().product::<f64>();
        assert!((det - determinant(a)).abs() < 1e-11);
        assert!(ev[0] <= ev[1] && ev[1] <= ev[2]);
        assert!(solve([[1.0, 2.0], [2.0, 4.0]], [1.0, 1.0]).is_none());
        assert_eq!(
            symmetric_eigenvalues([[2.0, 0.0], [0.0, -1.0]]),
            [-1.0, 2.0]
        );
    }

    #[test]
    fn determinant_of_known_matrices() {
        assert!((determinant([[2.0, 1.0], [1.0, 3.0]]) - 5.0).abs() < 1e-15);
        assert!(
            (determinant([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 2.0]]) + 2.0).abs() < 1e-15
        );
    }
}
