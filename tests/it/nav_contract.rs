//! The contract every navigation function passes: φ ∈ [0, 1]; φ = 0 only at the
//! destination; φ → 1 at the boundaries; gradient and Hessian equal central differences;
//! the census finds exactly one minimum and the Morse relation holds.

#![allow(clippy::needless_range_loop)]

use natmo::certify::certify;
use natmo::geometry::{Implicit, RadialFn};
use natmo::nav::Nav;
use natmo::nav::census::{self, CensusOptions, Region};
use natmo::nav::contract::{self, ContractOptions};
use natmo::nav::{Form, NavigationFunction, PurgingMap, SphereWorld, StarWorld, Switches};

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
        switches: natmo::nav::Switches::Analytic {
            lambda,
            normalized: false,
        },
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
        ids: vec![0, 1],
        leaves: vec![],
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

/// The library's contract suite (`natmo::nav::contract`), then the census.
fn check_contract<const D: usize, N: NavigationFunction<D>>(n: &N, reg: &Region<D>, name: &str) {
    let c = contract::check(n, reg.lo, reg.hi, reg.scale, &ContractOptions::default())
        .unwrap_or_else(|f| panic!("{name}: {} failures:\n{}", f.len(), f.join("\n")));
    assert!(c.derivatives > 100, "{name}: only {c:?} compared");
}

fn check_contract_and_census<const D: usize>(n: &Nav<D>, reg: &Region<D>, name: &str) {
    check_contract(n, reg, name);
    let c = certify(n, reg, &CensusOptions::default());
    assert!(c.certified(), "{name}: {:?}", c.violation_texts());
    assert_eq!(c.critical_points.iter().filter(|p| p.index == 0).count(), 1);
}

#[test]
fn sphere_world_2d_contract() {
    for form in [Form::KoditschekRimon, Form::Conditioned] {
        let w = Nav::Sphere(me570(6.0, form));
        check_contract_and_census(&w, &region([0.0, 0.0], 10.0, 3), &format!("me570 {form:?}"));
    }
}

#[test]
fn sphere_world_3d_contract() {
    for form in [Form::KoditschekRimon, Form::Conditioned] {
        let w = Nav::Sphere(balls3(6.0, form));
        check_contract_and_census(&w, &region([0.0; 3], 6.0, 3), &format!("balls3 {form:?}"));
    }
}

#[test]
fn star_world_contract() {
    for form in [Form::KoditschekRimon, Form::Conditioned] {
        let w = Nav::Star(star(6.0, form, 1e4));
        check_contract_and_census(&w, &region([0.0, 0.0], 10.0, 2), &format!("star {form:?}"));
        // The same world through compact switches.
        let s = star(6.0, form, 1.0);
        let eps = s.map.fit_collars();
        let w = Nav::Star(StarWorld::new(
            s.map.with_switches(Switches::Compact { eps }),
            6.0,
            form,
        ));
        check_contract_and_census(
            &w,
            &region([0.0, 0.0], 10.0, 2),
            &format!("star compact {form:?}"),
        );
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

/// The contract on the functions natmo actually serves: every bundled world tuned, including
/// fitted radial envelopes (trigonometric in 2-D, spherical harmonics in 3-D) under the paper's
/// analytic switches (the default), the star worlds also under compact switches (two of them
/// under normalised ones), both forms each.
#[test]
fn bundled_worlds_contract() {
    use natmo::certify::region;
    use natmo::nav::Transform;
    use natmo::world::{AnyWorld, World};
    fn run<const D: usize>(w: &World<D>, name: &str) {
        let mut transforms = vec![None];
        if !w.is_sphere_world() {
            transforms.push(Some(Transform::Compact));
        }
        // The normalised switches differ from the paper's only in their values: two worlds.
        // (Not the office: there φ ∘ h under them is not monotone within the ladder's 1 % of
        // the scale from the room's wall — docs/theory.md, "Normalised analytic switches".)
        if name == "star_ellipses.toml" || name == "star_boxes.toml" {
            transforms.push(Some(Transform::Normalized));
        }
        for t in transforms {
            let mut w = w.clone();
            w.tuning.transform = t;
            let tuned = crate::common::tuned(&w);
            assert!(
                tuned.certified(),
                "{name} {t:?}: {}",
                tuned.first_violation()
            );
            for form in [Form::KoditschekRimon, Form::Conditioned] {
                let n = tuned.nav.retuned(tuned.nav.k(), form);
                check_contract(&n, &region(&w), &format!("{name} {t:?} {form:?}"));
            }
        }
    }
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert_eq!(files.len(), 7, "{files:?}");
    for f in files {
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        match natmo::world::load(&f).unwrap() {
            AnyWorld::D2(w) => run(&w, &name),
            AnyWorld::D3(w) => run(&w, &name),
        }
    }
}
