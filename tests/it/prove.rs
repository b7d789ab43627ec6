//! The proved certificate (by default in `natmo check`, `natmo::certify::prove`): interval
//! branch and bound on the bundled sphere worlds, a hidden spurious minimum and a fold,
//! compact star worlds proved whole, star worlds whose map the proof does not cover proved
//! through their model world and left `sampled`, and a 3-D sphere world.

use std::path::Path;

use natmo::certify::CheckReport;
use natmo::certify::prove::{Certificate, ProofOptions, prove};
use natmo::nav::NavigationFunction;
use natmo::world::{AnyWorld, World};
use serde_json::Value;

use crate::common;

fn check(world: &Path, extra: &[&str]) -> (Option<i32>, Value) {
    let out = common::natmo(["check"])
        .arg(world)
        .arg("--json")
        .args(extra)
        .run();
    (out.code, out.stdout_json())
}

fn counts(points: &Value, dim: usize) -> Vec<usize> {
    let mut c = vec![0; dim + 1];
    for p in points.as_array().unwrap() {
        c[p["index"].as_u64().unwrap() as usize] += 1;
    }
    c
}

fn planar(path: &Path) -> World<2> {
    match natmo::world::load(path).unwrap() {
        AnyWorld::D2(w) => w,
        AnyWorld::D3(_) => panic!("{}: planar expected", path.display()),
    }
}

/// Every bundled sphere world is proved at its tuned `k`: no open box, the proof's critical
/// points are the census's (same count per index), and the Morse sum is `χ`.
#[test]
fn bundled_sphere_worlds_are_proved_through_the_command_line() {
    for name in ["me570", "ompl_circles"] {
        let f = common::root().join(format!("worlds/{name}.toml"));
        let (code, r) = check(&f, &["--prove"]);
        assert_eq!(code, Some(0), "{name}: {:?}", r["violations"]);
        assert_eq!(r["certified"], true, "{name}");
        assert_eq!(
            r["certificate"], "proved",
            "{name}: {:?}",
            r["proof"]["violations"]
        );
        let p = &r["proof"];
        assert_eq!(p["subject"], "sphere_world");
        assert_eq!(p["open_count"], 0, "{name}");
        assert_eq!(
            counts(&p["critical_points"], 2),
            counts(&r["critical_points"], 2),
            "{name}: proof and census disagree"
        );
        assert_eq!(p["morse_sum"], p["euler_characteristic"], "{name}");
        eprintln!(
            "{name}: k = {}, proof {} boxes in {:.2} s, critical points {:?}",
            r["k"],
            p["boxes"],
            p["elapsed_s"].as_f64().unwrap(),
            counts(&p["critical_points"], 2)
        );
    }
}

/// `tests/data/worlds/hidden_pocket.toml` at its given `k = 2`: a second minimum inside the
/// pocket of three disks and a fourth saddle. By default the proof finds both and refutes the
/// function (exit code 1, `certified: false`); the census alone (`--sampled`) finds them too,
/// from its seeds in the pocket of three neighbouring obstacles. The minimum is real: `φ`'s
/// gradient vanishes in the enclosure and its Hessian there is positive definite.
#[test]
fn a_hidden_pocket_minimum_is_caught_by_the_proof_and_by_the_census() {
    let f = common::root().join("tests/data/worlds/hidden_pocket.toml");
    let (code, sampled) = check(&f, &["--sampled"]);
    assert_eq!(code, Some(1), "{:?}", sampled["violations"]);
    assert_eq!(sampled["certified"], false);
    assert_eq!(sampled["certificate"], "sampled");
    assert!(sampled["proof"].is_null());
    assert_eq!(counts(&sampled["critical_points"], 2), vec![2, 4, 0]);
    assert!(
        sampled["violations"][0]
            .as_str()
            .unwrap()
            .starts_with("spurious minimum at"),
        "{:?}",
        sampled["violations"]
    );

    let (code, proved) = check(&f, &[]);
    assert_eq!(code, Some(1), "the proof must refute the function");
    assert_eq!(proved["certified"], false);
    assert_eq!(proved["certificate"], "sampled");
    let p = &proved["proof"];
    assert_eq!(p["open_count"], 0);
    assert_eq!(counts(&p["critical_points"], 2), vec![2, 4, 0]);
    let first = proved["violations"][0].as_str().unwrap();
    assert!(
        first.starts_with("proof: 1 minimum(s) besides the destination"),
        "{first}"
    );

    let minimum = p["critical_points"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["index"] == 0 && c["destination"] == false)
        .unwrap();
    let lo: Vec<f64> = serde_json::from_value(minimum["lo"].clone()).unwrap();
    let hi: Vec<f64> = serde_json::from_value(minimum["hi"].clone()).unwrap();
    let w = planar(&f);
    let centres: Vec<[f64; 2]> = w.obstacles.iter().map(|o| o.implicit.center()).collect();
    let q = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    // Inside the triangle of the three centres: the pocket.
    let side =
        |a: [f64; 2], b: [f64; 2]| (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]);
    let s = [
        side(centres[0], centres[1]),
        side(centres[1], centres[2]),
        side(centres[2], centres[0]),
    ];
    assert!(
        s.iter().all(|v| *v > 0.0) || s.iter().all(|v| *v < 0.0),
        "{q:?} not in the pocket"
    );
    // An independent look with plain numbers: L's gradient is tiny there and its Hessian
    // positive definite.
    let nav = natmo::certify::rebuild(&w, 2.0, None, natmo::nav::Form::KoditschekRimon);
    let j = nav.census_function(&q);
    let g = j.grad;
    let eig = natmo::linalg::symmetric_eigenvalues(j.hess);
    assert!(eig.iter().all(|e| *e > 0.0), "{eig:?}");
    assert!(
        natmo::linalg::norm(&g) < 1e-3 * eig[0].abs().max(1.0),
        "{g:?}"
    );
}

/// The same world just below the fold where the pocket's minimum and its saddle merge
/// (`k ≈ 9.2039`): neither the census alone nor the proof certifies it (the census once lost
/// the pair and certified it). Just above the fold both certify, or the census at worst leaves
/// an unresolved candidate where the pair vanished (it errs on the side of refusing).
#[test]
fn hidden_pocket_just_below_its_fold_is_not_certified() {
    let dir = std::env::temp_dir().join(format!("natmo-fold-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(common::root().join("tests/data/worlds/hidden_pocket.toml"))
        .unwrap();
    assert!(text.contains("\nk = 2\n"));
    for k in ["9.1", "9.2", "9.2038"] {
        let f = dir.join(format!("pocket_{k}.toml"));
        std::fs::write(&f, text.replace("\nk = 2\n", &format!("\nk = {k}\n"))).unwrap();
        for extra in [&["--sampled"][..], &[][..]] {
            let (code, r) = check(&f, extra);
            assert_eq!(code, Some(1), "k = {k} {extra:?}: {:?}", r["violations"]);
            assert_eq!(r["certified"], false, "k = {k} {extra:?}");
        }
    }
    let f = dir.join("pocket_9.3.toml");
    std::fs::write(&f, text.replace("\nk = 2\n", "\nk = 9.3\n")).unwrap();
    let (code, r) = check(&f, &[]);
    assert_eq!(code, Some(0), "k = 9.3: {:?}", r["violations"]);
    assert_eq!(r["certificate"], "proved");
    std::fs::remove_dir_all(&dir).ok();
}

/// A star world with the paper's analytic switches (asked for in the file): the proof covers
/// its model sphere world (complete, the model census's counts) and names the map as
/// unproved, so the certificate stays `sampled` and the world certified. A compound world
/// (office, compact switches by default) names the leaf purges the same way.
#[test]
fn star_worlds_whose_map_is_not_provable_prove_their_model_world_and_stay_sampled() {
    let analytic = {
        let f = common::root().join("worlds/star_ellipses.toml");
        let text = std::fs::read_to_string(&f).unwrap();
        let text = format!("{text}\n[tuning]\ntransform = \"analytic\"\n");
        let AnyWorld::D2(w) = natmo::world::parse(&text, &f).unwrap() else {
            panic!("planar")
        };
        w
    };
    let office = planar(&common::root().join("worlds/office.toml"));
    for (w, unproved) in [(analytic, "transform analytic"), (office, "leaf purges")] {
        let name = w.name.clone();
        let t = common::tuned(&w);
        assert!(t.certified(), "{name}: {}", t.first_violation());
        let p = t.proof.clone().expect("proved by default");
        assert_eq!(p.subject, "model_sphere_world");
        assert!(p.violations.is_empty(), "{name}: {:?}", p.violations);
        assert_eq!(p.unproved.len(), 1);
        assert!(p.unproved[0].contains(unproved), "{name}: {:?}", p.unproved);
        assert!(!p.proved() && !p.refuted());
        assert_eq!(
            p.counts(),
            t.model_census.as_ref().unwrap().counts(),
            "{name}"
        );
        let r = CheckReport::new(&w, &t, 0.0);
        assert!(r.certified);
        assert_eq!(r.certificate, Certificate::Sampled);
        // Proving again from scratch says the same.
        let again = prove(&t.nav, &ProofOptions::default(), &|_, _| {});
        assert_eq!((again.proved(), again.refuted()), (false, false), "{name}");
        assert_eq!(again.unproved, p.unproved, "{name}");
    }
}

/// `natmo check` of a file with no `[tuning]` line: exit 0, compact switches (the default),
/// a proved certificate. Returns the report.
fn proved_by_default(f: &Path, name: &str) -> Value {
    assert!(!std::fs::read_to_string(f).unwrap().contains("[tuning]"));
    let (code, r) = check(f, &[]);
    assert_eq!(code, Some(0), "{name}: {:?}", r["violations"]);
    assert_eq!(r["transform"], "compact", "{name}");
    assert_eq!(
        r["certificate"], "proved",
        "{name}: {:?}",
        r["proof"]["unproved"]
    );
    r
}

/// With compact switches (the default) a star world is proved whole: the model world's
/// function, and the star-to-sphere map a diffeomorphism (ray slopes along every direction of
/// every switched boundary, disjoint collars, the destination outside them). The proved lower
/// bound of `det Dh` lies below every sampled determinant.
#[test]
fn compact_star_worlds_are_proved_whole() {
    for name in ["star_ellipses", "star_boxes"] {
        let r = proved_by_default(&common::root().join(format!("worlds/{name}.toml")), name);
        let p = &r["proof"];
        assert_eq!(p["subject"], "star_world");
        assert_eq!(p["map"]["violations"].as_array().unwrap().len(), 0);
        let bound = p["map"]["det_bound"].as_f64().unwrap();
        let sampled = r["diffeomorphism"]["min_det"].as_f64().unwrap();
        assert!(
            bound > 0.0 && bound <= sampled,
            "{name}: proved {bound}, sampled {sampled}"
        );
        eprintln!(
            "{name} (compact): map proof {:.2} s ({} direction boxes, {} collar boxes), det Dh >= {bound:.3e}",
            p["map"]["elapsed_s"].as_f64().unwrap(),
            p["map"]["direction_boxes"],
            p["map"]["collar_boxes"]
        );
    }
}

/// The hard planar star worlds of `scripts/gen_hard_worlds.py` (ten mixed shapes 0.5 apart;
/// six thin 6:1 ellipses) are proved by default, with no `[tuning]` line in the file. With
/// the analytic switches asked for, the thin ellipses are not certified: that was the old
/// default, and the reason the default changed.
#[test]
fn hard_star_worlds_are_proved_by_default() {
    for name in ["hard_mixed", "six_ellipses"] {
        let f = common::root().join(format!("tests/data/worlds/{name}.toml"));
        let r = proved_by_default(&f, name);
        assert_eq!(r["proof"]["subject"], "star_world", "{name}");
    }
    let f = common::root().join("tests/data/worlds/six_ellipses.toml");
    let text = std::fs::read_to_string(&f).unwrap();
    let dir = common::cluster::Scratch::new("six_ellipses_analytic");
    let g = dir.path().join("six_ellipses.toml");
    std::fs::write(&g, format!("{text}\n[tuning]\ntransform = \"analytic\"\n")).unwrap();
    let (code, r) = check(&g, &[]);
    assert_eq!(code, Some(1), "analytic six_ellipses: {r}");
    assert_eq!(r["certified"], false);
    assert_eq!(r["transform"], "analytic");
}

/// A 3-D sphere world (four balls in a ball) tuned by the census and proved: every critical
/// point's index is read from the 3 × 3 interval Hessian.
#[test]
fn a_spatial_sphere_world_is_proved() {
    let text = r#"
name = "four_balls"
dim = 3
destination = [4.0, 0.5, -0.5]
[workspace]
shape = "ball"
center = [0.0, 0.0, 0.0]
radius = 8.0
[[obstacles]]
name = "a"
shape = "ball"
center = [1.0, 0.0, 0.0]
radius = 1.2
[[obstacles]]
name = "b"
shape = "ball"
center = [-3.0, 2.5, 1.0]
radius = 1.5
[[obstacles]]
name = "c"
shape = "ball"
center = [-1.0, -4.0, -2.0]
radius = 1.0
[[obstacles]]
name = "d"
shape = "ball"
center = [2.0, 3.0, 3.5]
radius = 0.8
"#;
    let AnyWorld::D3(w) = natmo::world::parse(text, Path::new("four_balls.toml")).unwrap() else {
        panic!("3-D expected")
    };
    let t = common::tuned(&w);
    assert!(t.certified(), "{}", t.first_violation());
    let p = prove(&t.nav, &ProofOptions::default(), &|_, _| {});
    assert!(p.proved(), "{:?}", p.violations);
    assert_eq!(p.counts(), t.census.counts());
    assert_eq!(p.morse_sum, p.euler_characteristic);
    eprintln!(
        "four_balls: k = {}, {} boxes in {:.2} s",
        t.nav.k(),
        p.boxes,
        p.elapsed_s
    );
}

/// Below the tuned `k` the proof and the census agree on the spurious minima of me570 (the
/// census, seeded behind every obstacle, finds them there): two at `k = 2`, one at `k = 3`.
#[test]
fn below_the_tuned_k_the_proof_counts_the_spurious_minima_the_census_finds() {
    let w = planar(&common::root().join("worlds/me570.toml"));
    let region = natmo::certify::region(&w);
    for (k, minima) in [(2.0, 3), (3.0, 2)] {
        let nav = natmo::certify::rebuild(&w, k, None, natmo::nav::Form::KoditschekRimon);
        let p = prove(&nav, &ProofOptions::default(), &|_, _| {});
        assert!(
            p.refuted() && p.open_count == 0,
            "k = {k}: {:?}",
            p.violations
        );
        assert_eq!(p.counts()[0], minima, "k = {k}");
        let c = natmo::certify::certify(&nav, &region, &Default::default());
        assert_eq!(c.counts(), p.counts(), "k = {k}");
    }
}

/// `natmo serve --require-proof` (the catalog's `ProofPolicy::Require`) over a real Zenoh
/// session: a proved sphere world and a compact star world are served with
/// `certificate: "proved"` on `natmo/world/{w}`; a compound world (its leaf purges checked on
/// samples only) and the hidden pocket (refuted: not certified) are skipped with one line each; loading the pocket over the bus is
/// refused with the proof's reason and changes nothing.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_service_that_requires_proofs_serves_only_proved_worlds() {
    use natmo::certify::cache::CertCache;
    use natmo::certify::prove::ProofPolicy;
    use natmo::service::{Catalog, CatalogOptions};
    let dir = std::env::temp_dir().join(format!("natmo-require-proof-{}", std::process::id()));
    let worlds = dir.join("worlds");
    std::fs::create_dir_all(&worlds).unwrap();
    for f in [
        "worlds/me570.toml",
        "worlds/star_ellipses.toml",
        "worlds/office.toml",
        "tests/data/worlds/hidden_pocket.toml",
    ] {
        let src = common::root().join(f);
        std::fs::copy(&src, worlds.join(src.file_name().unwrap())).unwrap();
    }
    let catalog = common::blocking(300, move || {
        let c = Catalog::new(CatalogOptions {
            allow_load: true,
            cache: CertCache::new(Some(common::cache_dir())),
            proof: ProofPolicy::Require,
            ..Default::default()
        });
        let r = c.load_folders(&worlds, &worlds.join("no-robots"), &|_| {});
        (c, r)
    })
    .await;
    let (catalog, report) = catalog;
    let names: Vec<String> = report.worlds.iter().map(|w| w.0.clone()).collect();
    let mut names = names;
    names.sort();
    assert_eq!(
        names,
        vec!["me570".to_string(), "star_ellipses".to_string()],
        "{:?}",
        report.skipped
    );
    let skipped = report.skipped.join("\n");
    assert!(
        skipped.contains("office") && skipped.contains("--require-proof: not proved"),
        "{skipped}"
    );
    assert!(
        skipped.contains("hidden_pocket") && skipped.contains("proof: 1 minimum(s) besides"),
        "{skipped}"
    );

    let (server, endpoint) = common::serve(std::sync::Arc::new(catalog)).await;
    let client = common::client(&endpoint).await;
    let pocket =
        std::fs::read(common::root().join("tests/data/worlds/hidden_pocket.toml")).unwrap();
    let (me570, refused, missing) = common::blocking(120, move || {
        let w = client.world("me570").unwrap();
        let refused = client.request("natmo/load/world/pocket", &pocket);
        let missing = client.world("pocket");
        (w, refused, missing)
    })
    .await;
    assert_eq!(
        me570.certificate,
        natmo::certify::prove::Certificate::Proved
    );
    assert!(me570.proof.as_ref().is_some_and(|p| p.proved()));
    let err = refused.expect_err("the pocket must be refused").to_string();
    assert!(
        err.contains("not certified, nothing changed: proof: 1 minimum(s)"),
        "{err}"
    );
    assert!(missing.is_err(), "nothing changed");
    common::within(30, server.close()).await.unwrap();
    std::fs::remove_dir_all(&dir).ok();
}
