//! The modified trace `φ_T(R) = tr(P(I − R))/c` on SO(3) (the paper's eq. 1, after
//! Chillingworth–Marsden–Wan), a navigation function when `P` is symmetric positive definite
//! with distinct eigenvalues `π₁ < π₂ < π₃`.
//!
//! Contracts (`docs/theory.md`, "Satellite attitude on SO(3)", where the printed formulas are
//! corrected):
//! - normalisation `c = 2(π₂ + π₃)`, so `φ_T(SO(3)) = [0, 1]`;
//! - differential along `R·exp(s J(η))`: `dφ_T(R)[η] = vee(P R − Rᵀ P) · η / c` — a body-frame
//!   covector (torque-like); the Riemannian gradient in the kinetic-energy metric `M` is
//!   `M⁻¹` times it;
//! - second derivative along the same curves: `ηᵀ H(R) η` with
//!   `H(R) = (tr(PR)·I − sym(PR))/c`, which at a critical point is the Hessian;
//! - critical points `I` (value 0, index 0) and `R_i = 2 e_i e_iᵀ − I` about P's eigenvectors
//!   (value `2(tr P − π_i)/c`, Hessian eigenvalues `{−(π_j + π_k), π_i − π_j, π_i − π_k}/c`),
//!   of indices 3, 2 and 1 for `i = 1, 2, 3`.
//!
//! With `P = I` (Meyer's plain trace, [`ModifiedTrace::plain`]) every half turn is critical:
//! not a Morse function, so it is only offered as a baseline.

use crate::so3::{Mat3, Vec3};

/// Why a matrix `P` cannot define the modified-trace navigation function.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PotentialError {
    /// An entry is NaN or infinite.
    #[error("entries must be finite numbers")]
    NotFinite,
    /// `P ≠ Pᵀ`.
    #[error("must be symmetric (|P − Pᵀ| = {0:.3e})")]
    NotSymmetric(f64),
    /// Some eigenvalue is not positive.
    #[error("must be positive definite (smallest eigenvalue {0:.6e})")]
    NotPositiveDefinite(f64),
    /// Two eigenvalues coincide (to a relative `1e-6`).
    #[error(
        "eigenvalues {0:?} repeat: the modified trace is not a Morse function (its critical \
         points are not isolated); give P three distinct eigenvalues"
    )]
    NotMorse([f64; 3]),
}

/// Relative tolerance below which two eigenvalues of P count as repeated.
pub const MORSE_GAP: f64 = 1e-6;

/// The eigenvalues of a symmetric `P`, ascending, with unit eigenvectors as columns.
pub fn symmetric_eigen(p: &Mat3) -> ([f64; 3], Mat3) {
    let se = nalgebra::SymmetricEigen::new(*p);
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| se.eigenvalues[a].total_cmp(&se.eigenvalues[b]));
    let vals = idx.map(|i| se.eigenvalues[i]);
    let mut vecs = Mat3::zeros();
    for (k, &i) in idx.iter().enumerate() {
        vecs.set_column(k, &se.eigenvectors.column(i));
    }
    // A right-handed frame (so the half turns about its columns are labelled consistently).
    if vecs.determinant() < 0.0 {
        let c = -vecs.column(2);
        vecs.set_column(2, &c);
    }
    (vals, vecs)
}

/// Check that `p` is symmetric positive definite; returns its eigen decomposition.
pub fn check_spd(p: &Mat3) -> Result<([f64; 3], Mat3), PotentialError> {
    if p.iter().any(|v| !v.is_finite()) {
        return Err(PotentialError::NotFinite);
    }
    let scale = p.amax().max(f64::MIN_POSITIVE);
    let asym = (p - p.transpose()).amax();
    if asym > 1e-9 * scale {
        return Err(PotentialError::NotSymmetric(asym));
    }
    let (vals, vecs) = symmetric_eigen(&(0.5 * (p + p.transpose())));
    if !(vals[0] > 1e-12 * vals[2].abs()) || !(vals[0] > 0.0) {
        return Err(PotentialError::NotPositiveDefinite(vals[0]));
    }
    Ok((vals, vecs))
}

/// One critical point of `φ_T`.
#[derive(Clone, Debug, PartialEq)]
pub struct CriticalPoint {
    /// The rotation.
    pub rotation: Mat3,
    /// `None` for the identity; otherwise the eigenvector of P it is the half turn about.
    pub axis: Option<Vec3>,
    /// `φ_T` there, in `[0, 1]`.
    pub value: f64,
    /// Morse index (number of negative Hessian eigenvalues).
    pub index: usize,
    /// Hessian eigenvalues (already divided by `c`), ascending.
    pub hessian_eigenvalues: [f64; 3],
}

/// The modified trace potential `φ_T(R) = tr(P(I − R))/c`. See the module contracts.
#[derive(Clone, Debug, PartialEq)]
pub struct ModifiedTrace {
    p: Mat3,
    trace_p: f64,
    eigenvalues: [f64; 3],
    axes: Mat3,
    c: f64,
    inv_c: f64,
    morse: bool,
}

impl ModifiedTrace {
    /// The navigation function of a symmetric positive definite `p` with distinct eigenvalues.
    pub fn new(p: &Mat3) -> Result<Self, PotentialError> {
        let (vals, vecs) = check_spd(p)?;
        let gap = (vals[1] - vals[0]).min(vals[2] - vals[1]);
        if !(gap > MORSE_GAP * vals[2]) {
            return Err(PotentialError::NotMorse(vals));
        }
        Ok(Self::build(p, vals, vecs, true))
    }

    /// Meyer's plain trace `tr(I − R)/4` (`P = I`): not a Morse function — every half turn is
    /// critical. For the baseline controllers only; [`ModifiedTrace::critical_points`] is `None`.
    pub fn plain() -> Self {
        Self::build(&Mat3::identity(), [1.0; 3], Mat3::identity(), false)
    }

    fn build(p: &Mat3, eigenvalues: [f64; 3], axes: Mat3, morse: bool) -> Self {
        let p = 0.5 * (p + p.transpose());
        ModifiedTrace {
            p,
            trace_p: p.trace(),
            eigenvalues,
            axes,
            c: 2.0 * (eigenvalues[1] + eigenvalues[2]),
            inv_c: 0.5 / (eigenvalues[1] + eigenvalues[2]),
            morse,
        }
    }

    /// `P` (symmetrised).
    pub fn p(&self) -> &Mat3 {
        &self.p
    }
    /// The eigenvalues `π₁ < π₂ < π₃` of P.
    pub fn eigenvalues(&self) -> [f64; 3] {
        self.eigenvalues
    }
    /// P's unit eigenvectors, as the columns of a rotation, in the order of the eigenvalues.
    pub fn axes(&self) -> &Mat3 {
        &self.axes
    }
    /// The normaliser `c = 2(π₂ + π₃)`.
    pub fn normaliser(&self) -> f64 {
        self.c
    }
    /// Whether this is a Morse function (false only for [`ModifiedTrace::plain`]).
    pub fn is_morse(&self) -> bool {
        self.morse
    }

    fn tr_pr(&self, r: &Mat3) -> f64 {
        // tr(P R) = Σ_ij P_ij R_ji = Σ_ij P_ij R_ij (P symmetric).
        self.p.component_mul(r).sum()
    }

    /// `φ_T(R)`, in `[0, 1]` for a rotation.
    #[inline]
    pub fn value(&self, r: &Mat3) -> f64 {
        (self.trace_p - self.tr_pr(r)) * self.inv_c
    }

    /// The differential `vee(PR − RᵀP)/c`: `d/ds φ_T(R·exp(s J(η)))|₀ = differential · η`.
    #[inline]
    pub fn differential(&self, r: &Mat3) -> Vec3 {
        // PR − RᵀP = PR − (PR)ᵀ, and vee(A − Aᵀ) = 2·vee(A): only the off-diagonal entries
        // of PR are needed, each a row of P times a column of R.
        let pr = |i: usize, j: usize| self.p.row(i).transpose().dot(&r.column(j));
        Vec3::new(
            pr(2, 1) - pr(1, 2),
            pr(0, 2) - pr(2, 0),
            pr(1, 0) - pr(0, 1),
        ) * self.inv_c
    }

    /// `(φ_T(R), dφ_T(R))` sharing the product `PR`.
    #[inline]
    pub fn value_and_differential(&self, r: &Mat3) -> (f64, Vec3) {
        (self.value(r), self.differential(r))
    }

    /// `H(R) = (tr(PR)·I − sym(PR))/c`: `d²/ds² φ_T(R·exp(s J(η)))|₀ = ηᵀ H η`. At a
    /// critical point this is the Hessian; elsewhere the symmetric second derivative along
    /// one-parameter subgroups.
    pub fn hessian(&self, r: &Mat3) -> Mat3 {
        let pr = self.p * r;
        (Mat3::identity() * pr.trace() - 0.5 * (pr + pr.transpose())) / self.c
    }

    /// The rotation of the half turn about P's `i`-th eigenvector (`i` in 0..3, eigenvalues
    /// ascending): `2 e_i e_iᵀ − I`.
    pub fn half_turn(&self, i: usize) -> Mat3 {
        let a: Vec3 = self.axes.column(i).into();
        2.0 * a * a.transpose() - Mat3::identity()
    }

    /// The four critical points: `I` first, then the half turns about the eigenvectors of
    /// `π₁, π₂, π₃` (indices 3, 2, 1), from the closed forms. `None` when not Morse.
    pub fn critical_points(&self) -> Option<[CriticalPoint; 4]> {
        if !self.morse {
            return None;
        }
        let [p1, p2, p3] = self.eigenvalues;
        let c = self.c;
        let sorted = |mut h: [f64; 3]| {
            h.sort_by(f64::total_cmp);
            h.map(|v| v / c)
        };
        let identity = CriticalPoint {
            rotation: Mat3::identity(),
            axis: None,
            value: 0.0,
            index: 0,
            hessian_eigenvalues: sorted([p2 + p3, p1 + p3, p1 + p2]),
        };
        let pi = self.eigenvalues;
        let half = |i: usize| {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            let h = sorted([-(pi[j] + pi[k]), pi[i] - pi[j], pi[i] - pi[k]]);
            CriticalPoint {
                rotation: self.half_turn(i),
                axis: Some(self.axes.column(i).into()),
                value: 2.0 * (self.trace_p - pi[i]) / c,
                index: h.iter().filter(|v| **v < 0.0).count(),
                hessian_eigenvalues: h,
            }
        };
        Some([identity, half(0), half(1), half(2)])
    }

    /// The largest `|dφ_T|` can be anywhere: at most `√2·‖P‖_F / c`.
    pub fn differential_bound(&self) -> f64 {
        std::f64::consts::SQRT_2 * self.p.norm() / self.c
    }

    /// The smallest value `φ_T` takes on rotations by angle `θ ∈ [0, π]`:
    /// `(1 − cos θ)(π₁ + π₂)/c`. So `φ_T(E) < floor_at_angle(θ)` implies `angle(E) < θ`.
    pub fn floor_at_angle(&self, theta: f64) -> f64 {
        0.5 * (1.0 - theta.cos()) * self.lowest_saddle_value()
    }

    /// The lowest value of a critical point other than `I` (`2(π₁ + π₂)/c`): a state of
    /// energy `½eᵀMe + k_p φ_T < k_p` times this can only go to the identity.
    pub fn lowest_saddle_value(&self) -> f64 {
        if self.morse {
            2.0 * (self.eigenvalues[0] + self.eigenvalues[1]) / self.c
        } else {
            // Plain trace: the half turns are all critical, value 1.
            1.0
        }
    }
}
