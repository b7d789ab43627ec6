//! The contract every navigation function passes: φ ∈ [0, 1]; φ = 0 only at the
//! destination; φ → 1 at the boundaries; gradient and Hessian equal central differences;
//! the census finds exactly one minimum and the Morse relation holds.

#![allow(clippy::needless_range_loop)]

use natmo::certify::certify;
use natmo::geometry::{Implicit, RadialFn};
use natmo::nav::Nav;
use natmo::nav::census::{self, CensusOptions, Region};
use natmo::nav::{Form, NavigationFunction, PurgingMap, SphereWorld, StarWorld};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

fn me570(k: f64, form: Form) -> SphereWorld<2> {
    SphereWorld {
        destination: [7.25, 0.0],
        workspace_center: [0.0, 0.0],
        workspace_radius: 10.0,
        centers: vec![[3.75, 0.0], [0.0, -5.0], [-3.75, 3.75]],
        radii: vec![3.0, 1.5, 2.5],
        k,
        form,
    }
}

fn balls3(k: f64, form: Form) -> SphereWorld<3> {
    SphereWorld {
        destination: [0.0, 0.0, -4.0],
        workspace_center: [0.0, 0.0, 0.0],
        workspace_radius: 6.0,
        centers: vec![[0.0, 0.0, 0.0], [3.0, 2.0, 1.0], [-2.5, -2.0, 2.0]],
        radii: vec![1.5, 1.0, 1.2],
        k,
        form,
    }
}

/// A star world: an ellipse and a fitted radial "rounded triangle" in a disk.
fn star(k: f64, form: Form, lambda: f64) -> StarWorld<2> {
    // r(θ) = 1.2 + 0.15 cos 3θ, written in the degree-3 monomial basis: cos 3θ = x³ − 3xy²
    // and the constant 1 = x² + y² on the circle (degree 2 part).
    let basis = RadialFn::<2>::basis(3);
    let coeffs: Vec<f64> = basis
        .iter()
        .map(|a| match (a[0], a[1]) {
            (2, 0) | (0, 2) => 1.2,
            (3, 0) => 0.15,
            (1, 2) => -0.45,
            _ => 0.0,
        })
        .collect();
    let tri = Implicit::Radial {
        center: [-3.0, 2.0],
        radial: RadialFn::new(3, coeffs),
    };
    let map = PurgingMap {
        destination: [6.0, -1.0],
        switches: natmo::nav::Switches::Analytic { lambda },
        workspace: Implicit::Ball {
            center: [0.0, 0.0],
            radius: 10.0,
        },
        workspace_rho: 10.0,
        obstacles: vec![
            Implicit::Quadric {
                center: [2.0, 0.0],
                a: [[0.25, 0.1], [0.1, 0.8]],
            },
            tri,
        ],
        rho: vec![0.0, 1.05],
    };
    // ρ of the quadric: 1/sqrt(λ_max(A)).
    let a: [[f64; 2]; 2] = [[0.25, 0.1], [0.1, 0.8]];
    let ev = natmo::linalg::symmetric_eigenvalues(a);
    let mut map = map;
    map.rho[0] = 1.0 / ev[1].sqrt();
    StarWorld::new(map, k, form)
}

fn region<const D: usize>(c: [f64; D], r: f64, m: usize) -> Region<D> {
    Region {
        lo: c.map(|v| v - r),
        hi: c.map(|v| v + r),
        scale: r,
        seeds: vec![],
        euler_characteristic: census::euler_characteristic(D, m),
    }
}

fn central_gradient<const D: usize, N: NavigationFunction<D>>(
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

fn check_contract<const D: usize>(n: &Nav<D>, reg: &Region<D>, name: &str) {
    let dest = n.destination();
    assert_eq!(n.value(&dest), 0.0, "{name}: phi(destination)");
    let mut runner = TestRunner::new(Config {
        cases: 256,
        failure_persistence: None,
        max_global_rejects: 4096,
        ..Config::default()
    });
    let lo = reg.lo;
    let hi = reg.hi;
    let unit = proptest::array::uniform::<_, D>(0.0f64..1.0);
    runner
        .run(&unit, |t| {
            let q: [f64; D] = std::array::from_fn(|i| lo[i] + t[i] * (hi[i] - lo[i]));
            prop_assume!(n.is_free(&q));
            let (phi, g) = n.gradient(&q);
            prop_assert!((0.0..=1.0).contains(&phi), "{name}: phi = {phi} at {q:?}");
            let dist: f64 = (0..D).map(|i| (q[i] - dest[i]).powi(2)).sum::<f64>().sqrt();
            if dist > 1e-9 {
                prop_assert!(
                    phi > 0.0,
                    "{name}: phi = 0 away from the destination at {q:?}"
                );
            }
            prop_assert!((phi - n.value(&q)).abs() < 1e-14);
            // Gradient against central differences, where the differences themselves have
            // converged (steps h and h/4 agree): right next to a boundary the third
            // derivatives are huge and a central difference is no reference.
            let h = 1e-5 * reg.scale;
            let fd = central_gradient(n, &q, h);
            let fd4 = central_gradient(n, &q, h / 4.0);
            let gn: f64 = g.iter().map(|v| v * v).sum::<f64>().sqrt();
            let converged = (0..D).all(|i| (fd[i] - fd4[i]).abs() <= 1e-7 * gn + 1e-10);
            prop_assume!(converged);
            for i in 0..D {
                prop_assert!(
                    (g[i] - fd4[i]).abs() <= 1e-6 * gn + 1e-9,
                    "{name}: d/dq{i} analytic {} vs central {} at {q:?}",
                    g[i],
                    fd4[i]
                );
            }
            // Hessian against central differences of the gradient.
            let j = n.hessian(&q);
            prop_assert!((j.re - phi).abs() < 1e-12);
            for i in 0..D {
                prop_assert!((j.grad[i] - g[i]).abs() <= 1e-9 * gn + 1e-12);
            }
            let hn: f64 = j.hess.iter().flatten().map(|v| v * v).sum::<f64>().sqrt();
            for c in 0..D {
                let mut a = q;
                let mut b = q;
                a[c] += h;
                b[c] -= h;
                let (ga, gb) = (n.gradient(&a).1, n.gradient(&b).1);
                for r in 0..D {
                    let fd = (ga[r] - gb[r]) / (2.0 * h);
                    prop_assert!(
                        (j.hess[r][c] - fd).abs() <= 1e-5 * hn + 1e-8,
                        "{name}: H[{r}][{c}] analytic {} vs central {fd} at {q:?}",
                        j.hess[r][c]
                    );
                }
            }
            Ok(())
        })
        .unwrap();
    // φ → 1 at the boundary: along rays from the destination, bisect to the first boundary
    // crossed (to 1e-13 of the world's scale). The paper's form approaches 1 like 1 − O(β),
    // the conditioned one like 1 − O(β^{1/k}): compare 1 − φ there with 1 − φ a thousand
    // times farther from the boundary.
    let (abs_tol, ratio) = match n.form() {
        Form::KoditschekRimon => (1e-3, 0.05),
        Form::Conditioned => (1.0, 1e-3f64.powf(1.0 / n.k()) * 2.0),
    };
    for ray in 0..24 {
        let a = ray as f64 * 0.2618;
        let dir: [f64; D] = std::array::from_fn(|i| match i {
            0 => a.cos(),
            1 => a.sin(),
            _ => 0.3,
        });
        let at = |t: f64| -> [f64; D] { std::array::from_fn(|i| dest[i] + t * dir[i]) };
        let (mut lo, mut hi) = (0.0, 2.0 * reg.scale);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            let free_path = (1..=64).all(|s| n.is_free(&at(mid * s as f64 / 64.0)));
            if free_path && n.is_free(&at(mid)) {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo < 1e-13 * reg.scale {
                break;
            }
        }
        let near = 1.0 - n.value(&at(lo));
        let far = 1.0 - n.value(&at(lo - 1e-10 * reg.scale));
        assert!(
            (0.0..abs_tol).contains(&near) && near <= ratio * far,
            "{name}: 1 - phi = {near} next to the boundary at {:?}, {far} farther in",
            at(lo)
        );
    }
    // The census.
    let c = certify(n, reg, &CensusOptions::default());
    assert!(c.certified(), "{name}: {:?}", c.violation_texts());
    assert_eq!(c.critical_points.iter().filter(|p| p.index == 0).count(), 1);
}

#[test]
fn sphere_world_2d_contract() {
    for form in [Form::KoditschekRimon, Form::Conditioned] {
        let w = Nav::Sphere(me570(6.0, form));
        check_contract(&w, &region([0.0, 0.0], 10.0, 3), &format!("me570 {form:?}"));
    }
}

#[test]
fn sphere_world_3d_contract() {
    for form in [Form::KoditschekRimon, Form::Conditioned] {
        let w = Nav::Sphere(balls3(6.0, form));
        check_contract(&w, &region([0.0; 3], 6.0, 3), &format!("balls3 {form:?}"));
    }
}

#[test]
fn star_world_contract() {
    for form in [Form::KoditschekRimon, Form::Conditioned] {
        let w = Nav::Star(star(6.0, form, 1e4));
        check_contract(&w, &region([0.0, 0.0], 10.0, 2), &format!("star {form:?}"));
    }
}

#[test]
fn census_finds_the_saddles_of_me570() {
    let w = me570(6.0, Form::Conditioned);
    let c = census::run(&w, &region([0.0, 0.0], 10.0, 3), &CensusOptions::default());
    assert!(c.certified(), "{:?}", c.violation_texts());
    assert_eq!(c.counts(), vec![1, 3, 0]);
    // A too-small k leaves a spurious minimum behind the big obstacle.
    let w = me570(1.0, Form::Conditioned);
    let c = census::run(&w, &region([0.0, 0.0], 10.0, 3), &CensusOptions::default());
    assert!(!c.certified());
}

/// The contract on the functions natmo actually serves: tuned bundled worlds, including fitted
/// radial envelopes (trigonometric in 2-D, spherical harmonics in 3-D) under h_λ.
#[test]
fn bundled_worlds_contract() {
    use natmo::certify::{TuningOptions, region, tune};
    use natmo::world::AnyWorld;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds");
    for name in ["star_boxes.toml", "me570.toml", "spatial.toml"] {
        match natmo::world::load(&dir.join(name)).unwrap() {
            AnyWorld::D2(w) => {
                let t = tune(&w, &TuningOptions::default(), &mut |_| {});
                check_contract(&t.nav, &region(&w), name);
            }
            AnyWorld::D3(w) => {
                let t = tune(&w, &TuningOptions::default(), &mut |_| {});
                check_contract(&t.nav, &region(&w), name);
            }
        }
    }
}
