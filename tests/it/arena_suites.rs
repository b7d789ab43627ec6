//! The world builder, the seeded generator and the arena's `generated` and `traps` suites:
//! the builder refuses what the loader refuses, with the same one-line message; generated
//! worlds are deterministic and parse back from the files they write; navfn solves every
//! trial of every generated and trap world without contact; apf stalls on the traps and the
//! report says so.

use std::path::Path;

use natmo::world::builder::{WorldBuilder, shape};
use natmo::world::generate::{STAR_KINDS, SphereParams, StarParams, sphere_world, star_world};
use natmo::world::{AnyWorld, parse};

use crate::common::Run;

fn base(name: &str) -> WorldBuilder<2> {
    WorldBuilder::<2>::new(name)
        .workspace(shape::ball(&[0.0, 0.0], 10.0))
        .obstacle("rock", shape::ball(&[3.0, 0.0], 1.0))
        .destination([-5.0, 0.0])
}

/// The builder's error, the loader's error on the builder's own file, and the expected part.
fn refused(b: WorldBuilder<2>, want: &str) {
    let built = b.build().map(|_| ()).unwrap_err();
    let path = b.error_path();
    let loaded = parse(&b.to_toml(), &path).map(|_| ()).unwrap_err();
    assert_eq!(
        built,
        loaded.to_string(),
        "the builder and the loader disagree"
    );
    assert_eq!(built.lines().count(), 1, "{built}");
    assert!(built.contains(want), "{built} (wanted {want:?})");
}

#[test]
fn the_builder_refuses_what_the_loader_refuses_with_its_messages() {
    // A valid world builds, and its file loads to the same world.
    let ok = base("ok")
        .obstacle("slab", shape::cuboid2(&[-2.0, 4.0], &[1.5, 0.4], 0.3))
        .obstacle("egg", shape::ellipse(&[0.0, -5.0], &[1.2, 0.6], 1.0))
        .obstacle(
            "tri",
            shape::polygon(&[[5.0, 5.0], [7.0, 5.0], [6.0, 6.5]], None),
        )
        .obstacle("pill", shape::capsule2(&[-6.0, -4.0], 0.8, 0.4, 0.2));
    let w = ok.build().unwrap();
    let AnyWorld::D2(back) = parse(&ok.to_toml(), &ok.error_path()).unwrap() else {
        panic!("planar")
    };
    assert_eq!(w.name, back.name);
    assert_eq!(w.destination, back.destination);
    assert_eq!(w.obstacles.len(), 5);
    for (a, b) in w.obstacles.iter().zip(&back.obstacles) {
        assert_eq!((&a.name, &a.shape), (&b.name, &b.shape));
        assert_eq!(a.rho, b.rho, "{}", a.name);
        assert_eq!(a.spec, b.spec, "{}", a.name);
    }

    refused(
        base("overlap").obstacle("twin", shape::ball(&[3.5, 0.0], 1.0)),
        "obstacle \"rock\": overlaps obstacle \"twin\"",
    );
    refused(
        base("outside").obstacle("far", shape::ball(&[9.5, 0.0], 1.0)),
        "obstacle \"far\": leaves the workspace",
    );
    refused(
        base("dest").destination([3.0, 0.5]),
        "destination: [3, 0.5] is inside obstacle \"rock\"",
    );
    refused(
        base("dest_out").destination([12.0, 0.0]),
        "destination: [12, 0] is outside the workspace",
    );
    refused(
        base("flat").obstacle("flat", shape::cuboid2(&[-3.0, 3.0], &[1.0, 0.0], 0.0)),
        "obstacle \"flat\":",
    );
    refused(
        base("line").obstacle(
            "line",
            shape::polygon(&[[5.0, 5.0], [6.0, 5.0], [7.0, 5.0]], None),
        ),
        "obstacle \"line\":",
    );
    refused(
        base("zero").obstacle("dot", shape::ball(&[-3.0, 3.0], 0.0)),
        "obstacle \"dot\": radius",
    );
    refused(
        base("dup").obstacle("rock", shape::ball(&[-3.0, 3.0], 1.0)),
        "obstacle \"rock\": another obstacle has the same name",
    );
    refused(
        base("three_d").obstacle(
            "egg",
            shape::ellipsoid(&[0.0, 0.0, 0.0], &[1.0; 3], [0.0; 3]),
        ),
        "shape \"ellipsoid\" is only for 3-D worlds",
    );
    // Missing parts are named like the loader names them.
    let e = WorldBuilder::<2>::new("empty").build().unwrap_err();
    assert_eq!(e, "empty.toml: missing table `[workspace]`");
}

#[test]
fn generated_worlds_are_deterministic_and_parse_back() {
    let sp = SphereParams {
        obstacles: 8,
        ..SphereParams::default()
    };
    let st = StarParams {
        obstacles: 6,
        ..StarParams::default()
    };
    for seed in [1u64, 2, 3] {
        let a = sphere_world("s", &sp, seed).unwrap();
        assert_eq!(a.to_toml(), sphere_world("s", &sp, seed).unwrap().to_toml());
        assert_ne!(
            a.to_toml(),
            sphere_world("s", &sp, seed + 10).unwrap().to_toml()
        );
        let b = star_world("t", &st, seed).unwrap();
        assert_eq!(b.to_toml(), star_world("t", &st, seed).unwrap().to_toml());
        for g in [&a, &b] {
            let w = g.build().unwrap();
            let AnyWorld::D2(back) = parse(&g.to_toml(), &g.error_path()).unwrap() else {
                panic!("planar")
            };
            assert_eq!(w.destination, back.destination);
            assert_eq!(w.obstacles.len(), back.obstacles.len());
            for (x, y) in w.obstacles.iter().zip(&back.obstacles) {
                assert_eq!(x.spec, y.spec);
                assert_eq!(x.rho, y.rho);
            }
            // The clearance is kept on the true shapes: between obstacles, to the boundary
            // and around the destination.
            let clearance = if std::ptr::eq(g, &a) {
                sp.clearance
            } else {
                st.clearance
            };
            assert!(w.clearance(&w.destination).0 >= clearance - 1e-3);
        }
        assert!(a.build().unwrap().is_sphere_world());
        let names: Vec<&str> = b.obstacles().iter().map(|(n, _)| n.as_str()).collect();
        for k in STAR_KINDS {
            assert!(names.iter().any(|n| n.starts_with(k)), "{k} in {names:?}");
        }
    }
    // Parameters that cannot be met are refused in one line.
    let e = sphere_world(
        "full",
        &SphereParams {
            obstacles: 200,
            ..SphereParams::default()
        },
        0,
    )
    .unwrap_err();
    assert!(e.contains("do not fit"), "{e}");
    assert!(
        star_world(
            "bad",
            &StarParams {
                aspect_max: 0.5,
                ..StarParams::default()
            },
            0
        )
        .is_err()
    );
}

/// `natmo ARGS` with the tests' certificate cache.
fn natmo(args: &[&str]) -> Run {
    crate::common::natmo(args).cached().run()
}

/// Rows of results.csv as (world, planner, status, contact).
fn rows(out: &Path) -> Vec<(String, String, String, String)> {
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[col("world")].to_string(),
                f[col("planner")].to_string(),
                f[col("status")].to_string(),
                f[col("contact")].to_string(),
            )
        })
        .collect()
}

#[test]
fn navfn_solves_every_suite_world_and_apf_stalls_on_the_traps() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::temp_dir().join(format!("natmo-suites-{}", std::process::id()));
    let trials = "10";

    // generated: every world certifies (the report's worlds table says so), navfn solves
    // every trial without contact, and the written world files re-run with natmo check.
    let gen_out = out.join("generated");
    let o = natmo(&[
        "arena",
        "--suite",
        "generated",
        "--planners",
        "navfn,apf,prm",
        "--trials",
        trials,
        "--out",
        gen_out.to_str().unwrap(),
    ]);
    o.expect(0);
    let suite = natmo::arena::suites::generated().unwrap();
    let report = std::fs::read_to_string(gen_out.join("report.md")).unwrap();
    let r = rows(&gen_out);
    for (b, _) in &suite {
        let name = b.name();
        assert!(
            report.contains(&format!("| {name} | `")) && report.contains("| yes |"),
            "{name} not in the worlds table: {report}"
        );
        let file = gen_out.join("worlds").join(format!("{name}.toml"));
        assert_eq!(
            std::fs::read_to_string(&file)
                .unwrap()
                .lines()
                .filter(|l| !l.starts_with('#'))
                .collect::<Vec<_>>()
                .join("\n")
                + "\n",
            b.to_toml()
        );
        natmo(&["check", file.to_str().unwrap()]).expect(0);
        let nav: Vec<_> = r.iter().filter(|x| x.0 == name && x.1 == "navfn").collect();
        assert_eq!(nav.len(), 10, "{name}");
        for x in nav {
            assert_eq!((x.2.as_str(), x.3.as_str()), ("exact", "false"), "{x:?}");
        }
        assert_eq!(r.iter().filter(|x| x.0 == name && x.1 == "prm").count(), 10);
    }
    assert!(!report.contains("no: skipped"), "{report}");

    // traps: every world certifies, navfn solves all, apf stalls somewhere, and the report's
    // stall sentence names the world.
    let trap_out = out.join("traps");
    let o = natmo(&[
        "arena",
        "--suite",
        "traps",
        "--planners",
        "navfn,apf",
        "--trials",
        trials,
        "--out",
        trap_out.to_str().unwrap(),
    ]);
    o.expect(0);
    let report = std::fs::read_to_string(trap_out.join("report.md")).unwrap();
    let r = rows(&trap_out);
    let traps: Vec<String> = std::fs::read_dir(root.join("suites/traps"))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| {
            natmo(&["check", p.to_str().unwrap()]).expect(0);
            natmo::world::load(&p).unwrap().name().to_string()
        })
        .collect();
    assert_eq!(traps.len(), 3);
    let mut stalled_somewhere = false;
    for t in &traps {
        let nav: Vec<_> = r.iter().filter(|x| &x.0 == t && x.1 == "navfn").collect();
        assert_eq!(nav.len(), 10, "{t}");
        for x in nav {
            assert_eq!((x.2.as_str(), x.3.as_str()), ("exact", "false"), "{x:?}");
        }
        let stalls = r
            .iter()
            .filter(|x| &x.0 == t && x.1 == "apf" && x.2 == "approximate")
            .count();
        if stalls > 0 {
            stalled_somewhere = true;
            let sentence = format!("In `{t}`, `apf` stalled in {stalls} of 10 trials");
            assert!(report.contains(&sentence), "{sentence} not in {report}");
        }
    }
    assert!(stalled_somewhere, "apf never stalled on a trap world");
    assert!(report.contains("### Stalls"), "{report}");

    // An unknown suite: one line, exit 2.
    let err = natmo(&["arena", "--suite", "nope"]).error(2);
    assert!(err.contains("nope") && err.contains("traps"), "{err}");
    let _ = std::fs::remove_dir_all(&out);
}

/// The named columns of results.csv, one vector per row.
fn columns(out: &Path, names: &[&str]) -> Vec<Vec<String>> {
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let idx: Vec<usize> = names
        .iter()
        .map(|n| header.iter().position(|h| h == n).unwrap())
        .collect();
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            idx.iter().map(|&i| f[i].to_string()).collect()
        })
        .collect()
}

#[test]
fn the_arms_suite_runs_every_planner_in_joint_space() {
    let out = std::env::temp_dir().join(format!("natmo-arms-{}", std::process::id()));
    let planners = ["navfn", "apf", "rrt_connect", "astar", "prm"];
    let o = natmo(&[
        "arena",
        "--suite",
        "arms",
        "--trials",
        "3",
        "--time-limit",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    o.expect(0);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    // Both arm worlds certified and ran, named after their arms.
    for (w, urdf) in [
        ("rr-cspace", "robots/rr.urdf"),
        ("planar3-cspace", "robots/planar3.urdf"),
    ] {
        let line = format!("| {w} | `{urdf}` | yes |");
        assert!(report.contains(&line), "{line} not in {report}");
    }
    assert!(report.contains("2 world(s)"), "{report}");
    let rows = columns(
        &out,
        &[
            "world",
            "planner",
            "status",
            "contact",
            "solved",
            "exec_contact",
        ],
    );
    let mut worlds: Vec<&str> = rows.iter().map(|r| r[0].as_str()).collect();
    worlds.dedup();
    assert_eq!(worlds, ["rr-cspace", "planar3-cspace"]);
    for w in ["rr-cspace", "planar3-cspace"] {
        for p in planners {
            let n = rows.iter().filter(|r| r[0] == w && r[1] == p).count();
            assert_eq!(n, 3, "{w} {p}");
        }
        // navfn: every trial exact, its path and its execution free of contact with the
        // C-obstacles' true shapes (the arm's parry distance).
        for r in rows.iter().filter(|r| r[0] == w && r[1] == "navfn") {
            assert_eq!(
                (r[2].as_str(), r[3].as_str(), r[4].as_str(), r[5].as_str()),
                ("exact", "false", "true", "false"),
                "{r:?}"
            );
        }
    }
    // The 3-D world's OMPL log says so.
    let log = std::fs::read_to_string(out.join("ompl/planar3-cspace.log")).unwrap();
    assert!(log.contains("dimension INTEGER = 3"), "{log}");
    let _ = std::fs::remove_dir_all(&out);
}
