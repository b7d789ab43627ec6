//! The contract every navigation function passes, as a reusable check: run it on your own
//! implementation of [`NavigationFunction`] (natmo's tests run it on sphere worlds, star
//! worlds under both transforms and every bundled world).
//!
//! [`check`] samples free space and verifies, each failure as one line:
//!
//! 1. `φ(q_d) = 0`, `φ ∈ [0, 1]` and `φ > 0` away from `q_d`; `value`, `gradient` and `hessian`
//!    agree on `φ`.
//! 2. The gradient equals central differences of `φ`, and the Hessian central differences of
//!    the gradient, wherever the differences themselves have converged (steps `h` and `h/4`
//!    agree): right next to a boundary third derivatives are huge and a difference is no
//!    reference.
//! 3. `φ → 1` at the boundary, at the rate its form promises: along random rays from `q_d`,
//!    with the first boundary crossing bisected to `1e-14` of the world's scale, `1 − φ` at
//!    `δ = 10⁻², …, 10⁻¹²` of the scale inside the boundary never grows towards it and ends
//!    below where it started; and where it is in the asymptotic regime (`1 − φ ≤ 0.01/k` for
//!    the paper's form, `≤ 0.01` for the conditioned one, and above `1e-9` three decades
//!    closer) it follows `δ^p` — `p = 1` for the paper's form (`1 − φ ≈ β/(kγ^k)`), `p = 1/k`
//!    for the conditioned one (`1 − φ ≈ β^{1/k}/γ`) — to within 20 %.
//!
//! The census is a separate check (`certify::certify`); the contract is what any function,
//! certified or not, must satisfy to be served.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use super::{Form, NavigationFunction};

/// How hard [`check`] looks.
#[derive(Clone, Debug)]
pub struct ContractOptions {
    /// Random free samples for the value and derivative checks.
    pub samples: usize,
    /// Rays from the destination for the boundary check.
    pub rays: usize,
    /// Seed of the sampler.
    pub seed: u64,
}

impl Default for ContractOptions {
    fn default() -> Self {
        ContractOptions {
            samples: 256,
            rays: 24,
            seed: 7,
        }
    }
}

fn central_gradient<const D: usize, N: NavigationFunction<D> + ?Sized>(
    n: &N,
    q: &[f64; D],
    h: f64,
) -> [f64; D] {
    std::array::from_fn(|i| {
        let mut a = *q;
        let mut b = *q;
        a[i] += h;
        b[i] -= h;
        (n.value(&a) - n.value(&b)) / (2.0 * h)
    })
}

use crate::linalg::norm;

/// What [`check`] could compare.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Checked {
    /// Samples whose derivatives were compared with converged differences.
    pub derivatives: usize,
    /// Rays along which the boundary rate was measured (the others only showed `φ → 1`).
    pub rates: usize,
}

/// Check the contract on `n` over the box `lo..hi` (a length scale `scale`, typically the
/// workspace radius). `Ok` with what was compared, or every failure found, one line each.
pub fn check<const D: usize, N: NavigationFunction<D> + ?Sized>(
    n: &N,
    lo: [f64; D],
    hi: [f64; D],
    scale: f64,
    opts: &ContractOptions,
) -> Result<Checked, Vec<String>> {
    let mut fails = Vec::new();
    let dest = n.destination();
    if n.value(&dest) != 0.0 {
        fails.push(format!("phi(destination) = {}", n.value(&dest)));
    }
    let mut rng = StdRng::seed_from_u64(opts.seed);
    let mut compared = 0;
    let mut drawn = 0;
    let mut tries = 0;
    while drawn < opts.samples && tries < opts.samples * 400 {
        tries += 1;
        let q: [f64; D] = std::array::from_fn(|i| rng.random_range(lo[i]..hi[i]));
        if !n.is_free(&q) {
            continue;
        }
        drawn += 1;
        let (phi, g) = n.gradient(&q);
        if !(0.0..=1.0).contains(&phi) {
            fails.push(format!("phi = {phi} at {q:?}"));
            continue;
        }
        let dist = norm(&std::array::from_fn::<f64, D, _>(|i| q[i] - dest[i]));
        if dist > 1e-9 * scale && !(phi > 0.0) {
            fails.push(format!("phi = 0 away from the destination at {q:?}"));
        }
        if (phi - n.value(&q)).abs() > 1e-14 {
            fails.push(format!(
                "gradient's phi {phi} != value {} at {q:?}",
                n.value(&q)
            ));
        }
        let h = 1e-5 * scale;
        let fd = central_gradient(n, &q, h);
        let fd4 = central_gradient(n, &q, h / 4.0);
        let gn = norm(&g);
        if !(0..D).all(|i| (fd[i] - fd4[i]).abs() <= 1e-7 * gn + 1e-10) {
            continue;
        }
        compared += 1;
        for i in 0..D {
            if (g[i] - fd4[i]).abs() > 1e-6 * gn + 1e-9 {
                fails.push(format!(
                    "d/dq{i}: analytic {} vs central {} at {q:?}",
                    g[i], fd4[i]
                ));
            }
        }
        let j = n.hessian(&q);
        if (j.re - phi).abs() > 1e-12
            || (0..D).any(|i| (j.grad[i] - g[i]).abs() > 1e-9 * gn + 1e-12)
        {
            fails.push(format!("hessian's value or gradient disagrees at {q:?}"));
        }
        let hn = j.hess.iter().flatten().map(|v| v * v).sum::<f64>().sqrt();
        // Central differences of the gradient at steps h and h/4; compared only where they
        // have converged (a collar's steep step can leave h too coarse).
        let column = |c: usize, step: f64| -> [f64; D] {
            let mut a = q;
            let mut b = q;
            a[c] += step;
            b[c] -= step;
            let (ga, gb) = (n.gradient(&a).1, n.gradient(&b).1);
            std::array::from_fn(|r| (ga[r] - gb[r]) / (2.0 * step))
        };
        for c in 0..D {
            let (f1, f4) = (column(c, h), column(c, h / 4.0));
            if !(0..D).all(|r| (f1[r] - f4[r]).abs() <= 1e-6 * hn + 1e-9) {
                continue;
            }
            for r in 0..D {
                let fd = f4[r];
                if (j.hess[r][c] - fd).abs() > 1e-5 * hn + 1e-8 {
                    fails.push(format!(
                        "H[{r}][{c}]: analytic {} vs central {fd} at {q:?}",
                        j.hess[r][c]
                    ));
                }
            }
        }
    }
    if drawn < opts.samples {
        fails.push(format!(
            "only {drawn} free samples of {} in {tries} draws",
            opts.samples
        ));
    }
    // φ → 1 at the boundary, at its form's rate.
    let p = match n.form() {
        Form::KoditschekRimon => 1.0,
        Form::Conditioned => 1.0 / n.k(),
    };
    // The asymptotic regime: x = γ^k/β ≫ 1, i.e. 1 − φ ≪ 1/k (paper's form, 1 − φ ≈ 1/(kx))
    // or ≪ 1 (conditioned, 1 − φ ≈ 1/y); above round-off.
    let upper = match n.form() {
        Form::KoditschekRimon => 1e-2 / n.k(),
        Form::Conditioned => 1e-2,
    };
    let mut rates = 0;
    for ray in 0..opts.rays {
        let mut dir: [f64; D] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let dn = norm(&dir);
        if dn < 1e-3 {
            continue;
        }
        dir = dir.map(|v| v / dn);
        let at = |t: f64| -> [f64; D] { std::array::from_fn(|i| dest[i] + t * dir[i]) };
        let (mut a, mut b) = (0.0, 4.0 * scale);
        for _ in 0..200 {
            let mid = 0.5 * (a + b);
            let free_path = (1..=64).all(|s| n.is_free(&at(mid * s as f64 / 64.0)));
            if free_path && n.is_free(&at(mid)) {
                a = mid;
            } else {
                b = mid;
            }
            if b - a < 1e-14 * scale {
                break;
            }
        }
        // A ray that grazes a boundary between the path's samples ends the bisection at a
        // free point: no boundary there to approach.
        if n.is_free(&at(b)) {
            continue;
        }
        // 1 − φ at δ = 10^{-2}, …, 10^{-12} of the scale inside the boundary.
        let ladder: Vec<(f64, f64)> = (2..=12)
            .map(|e| 10f64.powi(-e) * scale)
            .filter(|d| *d < 0.5 * a)
            .map(|d| (d, 1.0 - n.value(&at(a - d))))
            .collect();
        for w in ladder.windows(2) {
            if !(w[1].1 <= w[0].1 + 1e-15) {
                fails.push(format!(
                    "ray {ray}: 1 - phi grows towards the boundary at {:?}: {:.3e} at {:.0e}, \
                     {:.3e} at {:.0e}",
                    at(a),
                    w[0].1,
                    w[0].0,
                    w[1].1,
                    w[1].0
                ));
                break;
            }
        }
        if let Some(last) = ladder.last()
            && !(last.1 < ladder[0].1 || last.1 < 1e-9)
        {
            fails.push(format!(
                "ray {ray}: phi does not approach 1 at the boundary at {:?} (1 - phi = {:.3e} at \
                 {:.0e} inside)",
                at(a),
                last.1,
                last.0
            ));
        }
        for (i, &(d1, v1)) in ladder.iter().enumerate() {
            let Some(&(d2, v2)) = ladder.get(i + 3) else {
                break;
            };
            if v1 <= upper && v2 >= 1e-9 {
                rates += 1;
                let measured = (v2 / v1).ln() / (d2 / d1).ln();
                if (measured - p).abs() > 0.2 * p {
                    fails.push(format!(
                        "ray {ray}: 1 - phi = {v1:.3e} at {d1:.0e} and {v2:.3e} at {d2:.0e} \
                         inside the boundary at {:?}: exponent {measured:.4}, expected {p:.4} \
                         ({:?} form, k = {})",
                        at(a),
                        n.form(),
                        n.k()
                    ));
                }
                break;
            }
        }
    }
    if fails.is_empty() {
        Ok(Checked {
            derivatives: compared,
            rates,
        })
    } else {
        Err(fails)
    }
}
