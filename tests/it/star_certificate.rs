//! Star worlds as real maps have them: the stress suite certifies with compact switches and
//! its certified worlds drive random starts home without touching a true shape; the check of
//! the star-to-sphere map evaluates the map itself at the boundaries; the tuned `k` does not
//! hang on the census's size.

use natmo::certify::{self, TuningOptions, check_diffeo, check_diffeo_with, stress};
use natmo::nav::{Nav, PurgingMap, Switches, Transform};
use natmo::world::AnyWorld;

fn bundled(name: &str) -> AnyWorld {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds");
    natmo::world::load(&dir.join(name)).unwrap()
}

fn star_map(name: &str) -> (PurgingMap<2>, natmo::nav::census::Region<2>) {
    let AnyWorld::D2(w) = bundled(name) else {
        panic!("{name} is planar")
    };
    let mut w = w;
    w.tuning.transform = Some(Transform::Compact);
    let Nav::Star(s) = certify::base(&w) else {
        panic!("{name} is a star world")
    };
    (s.map, certify::region(&w))
}

/// Points on boundaries, with the boundary's index.
type OnBoundary = Vec<(usize, [f64; 2])>;

/// Random free points of a map's fitted free space and points on its boundaries.
fn samples(map: &PurgingMap<2>, n: usize) -> (Vec<[f64; 2]>, OnBoundary) {
    let mut free = Vec::new();
    let mut k = 0u64;
    while free.len() < n {
        k += 1;
        // A deterministic low-discrepancy walk over the box [-10, 10]².
        let x = ((k as f64 * 0.754_877_666) % 1.0) * 20.0 - 10.0;
        let y = ((k as f64 * 0.569_840_29) % 1.0) * 20.0 - 10.0;
        if map.blocking(&[x, y]).is_none() {
            free.push([x, y]);
        }
    }
    let mut boundary = Vec::new();
    for j in 0..map.boundaries() {
        let (imp, _) = map.boundary(j);
        let c = imp.center();
        for t in 0..64 {
            let a = t as f64 * std::f64::consts::TAU / 64.0;
            let u = [a.cos(), a.sin()];
            let r = imp.radius(&u);
            boundary.push((j, [c[0] + r * u[0], c[1] + r * u[1]]));
        }
    }
    (free, boundary)
}

#[test]
fn the_boundary_check_evaluates_h_and_fails_a_broken_switch() {
    let (map, _) = star_map("star_boxes.toml");
    assert!(matches!(map.switches, Switches::Compact { .. }));
    let (free, boundary) = samples(&map, 2000);
    let good = check_diffeo(&map, &free, &boundary);
    assert!(good.passed(), "{good:?}");
    assert!(good.boundary_error < 1e-9, "{good:?}");
    let bound = good.det_bound.expect("compact switches have a bound");
    assert!(good.min_det >= bound * (1.0 - 1e-9), "{good:?}");
    // The same map with every switch scaled by 0.9: h(q) = q + 0.9 (h(q) − q). Free space
    // still maps without folds, but boundary points no longer land on the model spheres.
    let broken = |q: &[f64; 2]| {
        let (h, dh) = map.jacobian(q)?;
        let hb: [f64; 2] = std::array::from_fn(|i| q[i] + 0.9 * (h[i] - q[i]));
        let db: [[f64; 2]; 2] = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let id = if i == j { 1.0 } else { 0.0 };
                id + 0.9 * (dh[i][j] - id)
            })
        });
        Some((hb, db))
    };
    let bad = check_diffeo_with(&map, &broken, &free, &boundary);
    assert!(!bad.passed(), "{bad:?}");
    assert!(bad.boundary_error > 1e-3, "{bad:?}");
    assert!(bad.reason().contains("boundary error"), "{}", bad.reason());
    // The paper's analytic switches at λ = 1e40: the shell next to each boundary is thinner
    // than the check's offset, and the check says so (it used to report ~1e-15 here).
    let steep = map.with_lambda(1e40);
    let c = check_diffeo(&steep, &free, &boundary);
    assert!(!c.passed() && c.boundary_error > 1e-6, "{c:?}");
}

#[test]
fn compact_collars_are_disjoint_and_avoid_the_destination() {
    for name in ["star_boxes.toml", "star_ellipses.toml"] {
        let (map, _) = star_map(name);
        let Switches::Compact { eps } = &map.switches else {
            panic!("compact by default")
        };
        for (j, e) in eps.iter().enumerate() {
            assert!(
                map.beta(j, &map.destination) >= 2.0 * e,
                "{name} collar {j}"
            );
            if j > 0 {
                assert!(*e > 1e-3, "{name}: collar {j} squeezed to {e}");
            }
        }
        // No point of one collar is inside another's (dense rays, every layer).
        for j in 1..map.boundaries() {
            let (imp, _) = map.boundary(j);
            let c = imp.center();
            for t in 0..2000 {
                let a = t as f64 * std::f64::consts::TAU / 2000.0;
                let u = [a.cos(), a.sin()];
                for l in 0..=10 {
                    let s = (1.0 + eps[j] * l as f64 / 10.0).sqrt() * imp.radius(&u);
                    let p = [c[0] + s * u[0], c[1] + s * u[1]];
                    for (i, e) in eps.iter().enumerate() {
                        if i != j {
                            assert!(
                                map.beta(i, &p) > *e,
                                "{name}: collars {j} and {i} meet at {p:?}"
                            );
                        }
                    }
                }
            }
        }
    }
}

/// The `k` the tuner picks does not hang on the census's size: 3 000, 30 000 and 100 000
/// starts give the same `k` on every bundled world and on the hidden pocket without its given
/// `k` (which once tuned to 33, 2 or 10 by the size). The proof decides every `k` the census
/// does not refute with a located point, so the census's size only changes how fast.
#[test]
fn the_tuned_k_does_not_depend_on_the_census_size() {
    fn k_for<const D: usize>(w: &natmo::world::World<D>, starts: usize) -> f64 {
        let mut o = TuningOptions::default();
        o.census.starts = starts;
        certify::search_k(w, &o, &mut |_| {}).0
    }
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<_> = std::fs::read_dir(root.join("worlds"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert_eq!(files.len(), 7);
    let pocket = root.join("tests/data/worlds/hidden_pocket.toml");
    let text = std::fs::read_to_string(&pocket).unwrap();
    assert!(text.contains("\nk = 2\n"));
    let untuned = natmo::world::parse(&text.replace("\nk = 2\n", "\n"), &pocket).unwrap();
    let worlds: Vec<(String, AnyWorld)> = files
        .iter()
        .map(|f| (f.display().to_string(), natmo::world::load(f).unwrap()))
        .chain(std::iter::once((
            "hidden_pocket (tuned)".to_string(),
            untuned,
        )))
        .collect();
    for (name, w) in worlds {
        let ks: Vec<f64> = [3000, 30_000, 100_000]
            .into_iter()
            .map(|n| match &w {
                AnyWorld::D2(w) => k_for(w, n),
                AnyWorld::D3(w) => k_for(w, n),
            })
            .collect();
        eprintln!("{name}: k = {ks:?} for 3 000, 30 000, 100 000 starts");
        assert!(
            ks.iter().all(|k| *k == ks[0]),
            "{name}: k = {ks:?} for 3 000, 30 000 and 100 000 census starts"
        );
    }
}

/// Every tenth world of the suite (`NATMO_STRESS=full` for all 250; `natmo bench stress` runs
/// them all), each certified and, when certified, 50 random starts simulated with the tuned
/// gains.
#[test]
fn the_stress_suite_certifies_and_its_runs_reach_without_contact() {
    let full = std::env::var("NATMO_STRESS").is_ok_and(|v| v == "full");
    let step = if full { 1 } else { 10 };
    let meshes = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds/meshes");
    let mut rows = Vec::new();
    let o2 = TuningOptions::default();
    let mut o3 = TuningOptions::default();
    o3.census.starts = 6000;
    for i in (0..stress::PLANAR).step_by(step) {
        let w = stress::planar(i).unwrap().build().unwrap();
        rows.push(stress::run(&w, Some(Transform::Compact), &o2, 50));
    }
    for i in (0..stress::SPATIAL).step_by(step) {
        let w = stress::spatial(i, Some(&meshes)).unwrap().build().unwrap();
        rows.push(stress::run(&w, Some(Transform::Compact), &o3, 50));
    }
    let certified = rows.iter().filter(|r| r.certified).count();
    let mut report = Vec::new();
    for r in &rows {
        if !r.certified {
            assert!(
                !r.reason.is_empty(),
                "{}: uncertified without a reason",
                r.name
            );
            report.push(format!("{}: not certified: {}", r.name, r.reason));
        } else if r.reached != r.runs || r.contacts > 0 || r.runs < 50 {
            report.push(format!(
                "{} (k = {}): {}/{} runs reached, {} contacts",
                r.name, r.k, r.reached, r.runs, r.contacts
            ));
        }
    }
    eprintln!("{}", report.join("\n"));
    assert!(
        certified as f64 >= 0.99 * rows.len() as f64,
        "{certified}/{} certified:\n{}",
        rows.len(),
        report.join("\n")
    );
    // No run of a certified function touches a true shape. A few runs in worlds tuned to a
    // small k with many obstacles do not arrive within the 300 s of simulated time (the
    // function is very flat there: docs/theory.md, "Compact switches"); they are reported
    // above and must stay rare.
    let runs: usize = rows.iter().map(|r| r.runs).sum();
    let reached: usize = rows.iter().map(|r| r.reached).sum();
    let contacts: usize = rows.iter().map(|r| r.contacts).sum();
    assert_eq!(contacts, 0, "{}", report.join("\n"));
    assert!(
        reached as f64 >= 0.98 * runs as f64,
        "{reached}/{runs} runs reached:\n{}",
        report.join("\n")
    );
}

/// `transform = "normalized"` (the paper's switches on `β/(1+β)`): the same bundled world
/// certifies at a `λ` decades below the one the paper's `β` needs, and `natmo check` names
/// the transform.
#[test]
fn normalized_switches_certify_at_a_small_lambda_and_are_named() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("natmo-normalized-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(root.join("worlds/star_ellipses.toml")).unwrap();
    assert!(!text.contains("[tuning]"), "the bundled file has no tuning");
    let check = |name: &str, extra: &str| -> serde_json::Value {
        let f = dir.join(format!("{name}.toml"));
        std::fs::write(&f, format!("{text}\n{extra}")).unwrap();
        crate::common::natmo(["check", f.to_str().unwrap(), "--json"]).json()
    };
    let normalized = check("normalized", "[tuning]\ntransform = \"normalized\"\n");
    let paper = check("paper", "[tuning]\ntransform = \"analytic\"\n");
    let default = check("default", "");
    assert_eq!(default["transform"], "compact");
    assert!(default["lambda"].is_null());
    assert_eq!(normalized["transform"], "normalized");
    assert_eq!(paper["transform"], "analytic");
    let (ln, lp) = (
        normalized["lambda"].as_f64().unwrap(),
        paper["lambda"].as_f64().unwrap(),
    );
    assert!(ln <= 1e6, "normalized lambda {ln:e}");
    assert!(lp >= 1e3 * ln, "paper's lambda {lp:e}, normalized {ln:e}");
    std::fs::remove_dir_all(&dir).ok();
}
