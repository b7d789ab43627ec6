//! Trees of stars: compound obstacles (`parts = [...]`) load with one-line errors when they
//! are wrong, their leaves' purge has the properties docs/theory.md proves (boundary onto the
//! parent's, identity off the collar, `det ≥ t^D`, analytic derivatives), and the bundled
//! office and warehouse worlds, a depth-two tree and a 3-D table certify and drive random
//! starts home without touching a true shape.

use natmo::certify::{self, TuningOptions, stress};
use natmo::nav::tree::Leaf;
use natmo::nav::{Nav, PurgingMap, Transform};
use natmo::scalar::{Jet1, Jet2};
use natmo::world::{AnyWorld, World, parse};

const HEAD2: &str = "name = \"c\"\ndim = 2\ndestination = [0.0, -8.0]\n[workspace]\nshape = \"ball\"\ncenter = [0, 0]\nradius = 10\n";

const L_SHAPE: &str = "[[obstacles]]\nname = \"desk\"\nparts = [\n  { shape = \"cuboid\", center = [-2.0, 2.0], half_extents = [1.5, 0.4] },\n  { shape = \"cuboid\", center = [-3.1, 0.7], half_extents = [0.4, 1.5] },\n]\n";

fn load2(text: &str) -> Result<World<2>, String> {
    match parse(text, std::path::Path::new("c.toml")) {
        Ok(AnyWorld::D2(w)) => Ok(w),
        Ok(_) => Err("not planar".into()),
        Err(e) => Err(e.to_string()),
    }
}

fn bundled(name: &str) -> AnyWorld {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds");
    natmo::world::load(&dir.join(name)).unwrap()
}

fn map_of(w: &World<2>, t: Transform) -> PurgingMap<2> {
    let mut w = w.clone();
    w.tuning.transform = Some(t);
    let Nav::Star(s) = certify::base(&w) else {
        panic!("a star world")
    };
    s.map
}

#[test]
fn compound_obstacles_load_with_their_parts_and_junctions() {
    let w = load2(&format!("{HEAD2}{L_SHAPE}")).unwrap();
    assert_eq!(w.obstacles.len(), 2);
    assert_eq!(w.compounds(), 1);
    assert_eq!(w.obstacles[0].name, "desk/0");
    assert_eq!(w.obstacles[1].name, "desk/1");
    assert_eq!(w.obstacles[1].parent, Some(0));
    assert!(!w.is_sphere_world());
    // The junction centre is in the overlap [-3.5, -2.7] × [1.6, 2.2] of the two boxes.
    let c = w.obstacles[1].junction.unwrap();
    assert!(
        (-3.5..-2.7).contains(&c[0]) && (1.6..2.2).contains(&c[1]),
        "{c:?}"
    );
    // Boxes of compounds get the convex rounded-box envelope.
    assert!(matches!(
        w.obstacles[0].implicit,
        natmo::geometry::Implicit::Superquadric { .. }
    ));
}

#[test]
fn bad_compounds_are_one_line_errors_naming_the_part() {
    let cases: Vec<(String, Vec<&str>)> = vec![
        (
            "[[obstacles]]\nname = \"d\"\nshape = \"ball\"\ncenter = [0, 0]\nradius = 1\nparts = []\n".into(),
            vec!["obstacle \"d\"", "unknown key `shape` beside `parts`"],
        ),
        (
            "[[obstacles]]\nname = \"d\"\nparts = []\n".into(),
            vec!["obstacle \"d\"", "`parts` is empty"],
        ),
        (
            "[[obstacles]]\nname = \"d\"\nparts = 3\n".into(),
            vec!["obstacle \"d\"", "`parts` must be an array"],
        ),
        (
            "[[obstacles]]\nname = \"d\"\nparts = [{ shape = \"ball\", center = [0, 0], radius = 1, parent = 0 }]\n".into(),
            vec!["obstacle \"d/0\"", "part 0 is the root"],
        ),
        (
            "[[obstacles]]\nname = \"d\"\nparts = [{ shape = \"ball\", center = [0, 0], radius = 1 }, { shape = \"ball\", center = [1, 0], radius = 1, parent = 1 }]\n".into(),
            vec!["obstacle \"d/1\"", "`parent` must be the index of an earlier part (0 to 0)"],
        ),
        (
            "[[obstacles]]\nname = \"d\"\nparts = [{ shape = \"ball\", center = [0, 0], radius = 1, name = \"x\" }]\n".into(),
            vec!["obstacle \"d/0\"", "unknown key `name`"],
        ),
        (
            // apart: the leaf does not touch its parent
            "[[obstacles]]\nname = \"d\"\nparts = [{ shape = \"cuboid\", center = [0, 0], half_extents = [1, 0.3] }, { shape = \"cuboid\", center = [3, 0], half_extents = [0.3, 1] }]\n".into(),
            vec!["obstacle \"d/1\"", "does not overlap its parent part \"d/0\""],
        ),
        (
            // two leaves of one root overlapping each other
            "[[obstacles]]\nname = \"d\"\nparts = [{ shape = \"cuboid\", center = [0, 0], half_extents = [2, 0.3] }, { shape = \"cuboid\", center = [0, 1], half_extents = [0.3, 1] }, { shape = \"cuboid\", center = [0.8, 0.3], half_extents = [0.8, 0.2] }]\n".into(),
            vec!["obstacle \"d/2\"", "overlaps obstacle \"d/1\"", "parent = 1"],
        ),
        (
            // another obstacle inside the filled corner region is caught as an overlap
            format!(
                "{L_SHAPE}[[obstacles]]\nname = \"rock\"\nshape = \"ball\"\ncenter = [-2.6, 1.4]\nradius = 0.1\n"
            ),
            vec!["rock"],
        ),
    ];
    for (obstacles, keys) in cases {
        let text = format!("{HEAD2}{obstacles}");
        let e = match load2(&text) {
            Ok(_) => panic!("accepted:\n{text}"),
            Err(e) => e,
        };
        assert!(!e.contains('\n'), "{e}");
        assert!(e.starts_with("c.toml: "), "{e}");
        for k in keys {
            assert!(e.contains(k), "`{k}` missing in: {e}");
        }
    }
}

/// Points of leaf `l`'s active collar: `layers` values of `β̃/ε` on rays where it acts.
fn collar_points(l: &Leaf<2>, rays: usize, layers: &[f64]) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    for k in 0..rays {
        let a = (k as f64 + 0.37) * std::f64::consts::TAU / rays as f64;
        let u = [a.cos(), a.sin()];
        let Some(p) = l.boundary_point(&u) else {
            continue;
        };
        for f in layers {
            let s = (1.0 + f * l.eps).sqrt();
            out.push([
                l.center[0] + (p[0] - l.center[0]) * s,
                l.center[1] + (p[1] - l.center[1]) * s,
            ]);
        }
    }
    out
}

#[test]
fn a_leaf_purge_maps_its_boundary_onto_the_parent_with_the_proved_determinant() {
    let AnyWorld::D2(w) = bundled("office.toml") else {
        panic!("planar")
    };
    let map = map_of(&w, Transform::Compact);
    assert_eq!(map.leaves.len(), 5, "three L-desks and a U counter");
    let mut checked = 0;
    for l in &map.leaves {
        assert!(l.eps > 0.05, "collar of {}: {}", l.id, l.eps);
        // The effective boundary lands on the parent's envelope.
        for k in 0..720 {
            let a = k as f64 * std::f64::consts::TAU / 720.0;
            let Some(p) = l.boundary_point(&[a.cos(), a.sin()]) else {
                continue;
            };
            let q = l
                .apply(&l.beside(&p, 1e-12))
                .expect("free beside the boundary");
            assert!(l.parent.beta(&q).abs() < 1e-9, "{p:?} -> {q:?}");
        }
        for q in collar_points(l, 360, &[1e-6, 0.01, 0.1, 0.3, 0.5, 0.7, 0.9, 0.999]) {
            // Free of the purged world, det ≥ t^D, analytic derivatives.
            let h = l.apply(&Jet2::point(&q)).expect("collar points are free");
            let hv = [h[0].re, h[1].re];
            assert!(l.parent.beta(&hv) > 0.0, "{q:?} mapped into the parent");
            let det = h[0].grad[0] * h[1].grad[1] - h[0].grad[1] * h[1].grad[0];
            assert!(det >= l.det_bound(&q) * (1.0 - 1e-9), "{q:?}: det {det}");
            assert!(l.det_bound(&q) > 0.0 && l.det_bound(&q) <= 1.0);
            let e = 1e-6;
            for i in 0..2 {
                let mut qp = q;
                let mut qm = q;
                qp[i] += e;
                qm[i] -= e;
                let (Some(a), Some(b)) = (l.apply(&Jet1::point(&qp)), l.apply(&Jet1::point(&qm)))
                else {
                    continue;
                };
                for c in 0..2 {
                    let fd = (a[c].re - b[c].re) / (2.0 * e);
                    assert!(
                        (fd - h[c].grad[i]).abs() < 1e-5 * (1.0 + fd.abs()),
                        "d h_{c}/d q_{i} at {q:?}: {fd} vs {}",
                        h[c].grad[i]
                    );
                    for j in 0..2 {
                        let fd2 = (a[c].grad[j] - b[c].grad[j]) / (2.0 * e);
                        assert!(
                            (fd2 - h[c].hess[i][j]).abs() < 1e-3 * (1.0 + fd2.abs()),
                            "d² h_{c}/d q_{i} d q_{j} at {q:?}: {fd2} vs {}",
                            h[c].hess[i][j]
                        );
                    }
                }
                checked += 1;
            }
        }
        // Off the collar the purge is the identity.
        for q in collar_points(l, 90, &[1.0001, 1.5]) {
            assert_eq!(l.apply(&q), Some(q));
        }
    }
    assert!(checked > 1000, "{checked}");
}

/// Office and warehouse certify with each compound one hole (Morse sum = χ over compounds, not
/// parts); their runs from 200 random starts are in `sim_bundled`.
#[test]
fn bundled_compound_worlds_certify_with_one_hole_per_compound() {
    for name in ["office.toml", "warehouse.toml"] {
        let AnyWorld::D2(w) = bundled(name) else {
            panic!("planar")
        };
        let t = crate::common::tuned(&w);
        assert!(t.certified(), "{name}: {}", t.first_violation());
        assert!(
            w.compounds() < w.obstacles.len(),
            "{name} has compound obstacles"
        );
        let chi = natmo::nav::census::euler_characteristic(2, w.compounds());
        assert_eq!(t.census.euler_characteristic, chi, "{name}");
        assert_eq!(t.census.morse_sum, chi, "{name}");
    }
}

#[test]
fn a_depth_two_tree_and_a_spatial_table_certify_under_both_transforms() {
    let zigzag = format!(
        "{HEAD2}[[obstacles]]\nname = \"wall\"\nparts = [\n  {{ shape = \"cuboid\", center = [-2.0, 2.0], half_extents = [2.0, 0.3] }},\n  {{ shape = \"cuboid\", center = [0.0, 0.5], half_extents = [0.3, 1.8] }},\n  {{ shape = \"cuboid\", center = [2.0, -1.0], half_extents = [2.0, 0.3], parent = 1 }},\n]\n"
    );
    let w = load2(&zigzag).unwrap();
    assert_eq!(w.depth_of(2), 2);
    for t in [Transform::Analytic, Transform::Compact] {
        let row = stress::run(&w, Some(t), &TuningOptions::default(), 30);
        assert!(row.certified, "zigzag {t:?}: {}", row.reason);
        assert_eq!((row.contacts, row.reached), (0, 30), "zigzag {t:?}");
    }
    // The leaves are purged deepest first.
    let map = map_of(&w, Transform::Compact);
    assert_eq!(
        map.leaves.iter().map(|l| l.depth).collect::<Vec<_>>(),
        vec![2, 1]
    );

    let table = "name = \"table\"\ndim = 3\ndestination = [0.0, 0.0, -2.0]\n[workspace]\nshape = \"ball\"\ncenter = [0, 0, 0]\nradius = 4\n[[obstacles]]\nname = \"table\"\nparts = [\n  { shape = \"cuboid\", center = [0.0, 0.0, 0.8], half_extents = [1.0, 0.6, 0.08] },\n  { shape = \"cuboid\", center = [0.85, 0.45, 0.1], half_extents = [0.08, 0.08, 0.7] },\n  { shape = \"cuboid\", center = [-0.85, 0.45, 0.1], half_extents = [0.08, 0.08, 0.7] },\n  { shape = \"cuboid\", center = [0.85, -0.45, 0.1], half_extents = [0.08, 0.08, 0.7] },\n  { shape = \"cuboid\", center = [-0.85, -0.45, 0.1], half_extents = [0.08, 0.08, 0.7] },\n]\n";
    let AnyWorld::D3(w3) = parse(table, std::path::Path::new("table.toml")).unwrap() else {
        panic!("spatial")
    };
    assert_eq!(w3.compounds(), 1);
    let row = stress::run(&w3, None, &TuningOptions::default(), 20);
    assert!(row.certified, "table: {}", row.reason);
    assert_eq!((row.contacts, row.reached), (0, 20), "table");
}
