//! Rerun recordings into memory, read back: which entities each scene logs, with which
//! archetypes and how many rows, against a committed snapshot of the entity-path layout
//! (`tests/snapshots/rerun_entities.txt`; `NATMO_UPDATE_SNAPSHOTS=1` rewrites it), and the
//! dashboards' committed `.json` descriptions against what `natmo dashboards` writes; the
//! dashboards' structure: named containers, planar worlds in 2-D views, blueprint files that
//! hold the blueprint alone (the committed files themselves are read back with Rerun's reader
//! in `viz_python.rs`, and shown in the web viewer by the opt-in `NATMO_VIEWER_TEST=1` test
//! there).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use natmo::nav::kinematic::{KinematicNav, Task};
use natmo::nav::{Nav, NavigationFunction};
use natmo::service::{QueryEvent, QueryObserver};
use natmo::sim::{NaturalMotion, SimOptions, simulate_observed};
use natmo::viz::rr::arm::ArmLogger;
use natmo::viz::rr::run::RunLogger;
use natmo::viz::rr::service::ServiceLog;
use natmo::viz::rr::world::log_world;
use natmo::world::{AnyWorld, World};
use rerun::log::{Chunk, LogMsg};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Entity path → (archetypes, rows), over the recording store's chunks.
type Layout = BTreeMap<String, (BTreeSet<String>, usize)>;

fn layout(msgs: Vec<LogMsg>) -> Layout {
    let mut out: Layout = BTreeMap::new();
    for m in msgs {
        if let LogMsg::ArrowMsg(store, msg) = m {
            if store.kind() != rerun::StoreKind::Recording {
                continue;
            }
            let c = Chunk::from_arrow_msg(&msg).expect("a chunk");
            let e = out.entry(c.entity_path().to_string()).or_default();
            for d in c.component_descriptors() {
                if let Some(a) = &d.archetype {
                    e.0.insert(a.short_name().to_string());
                }
            }
            e.1 += c.num_rows();
        }
    }
    out
}

fn memory() -> (rerun::RecordingStream, rerun::sink::MemorySinkStorage) {
    rerun::RecordingStreamBuilder::new("natmo-test")
        .memory()
        .expect("a memory recording")
}

fn load(name: &str) -> AnyWorld {
    natmo::world::load(&root().join(format!("worlds/{name}.toml"))).unwrap()
}

fn rows(l: &Layout, path: &str) -> usize {
    l.get(path).map_or(0, |e| e.1)
}

fn has(l: &Layout, path: &str, archetype: &str) -> bool {
    l.get(path).is_some_and(|e| e.0.contains(archetype))
}

/// Log a world with `runs` runs from random starts, under `root`.
fn world_scene<const D: usize>(
    rec: &rerun::RecordingStream,
    w: World<D>,
    root: &str,
    runs: usize,
) -> (World<D>, natmo::certify::Tuned<D>) {
    let t = crate::common::tuned(&w);
    log_world(rec, root, &w, &t, &Default::default());
    let starts =
        natmo::sim::random_free_starts(&w, &t.nav, t.region.lo, t.region.hi, runs, 0, 1e-3);
    let o = SimOptions {
        kp: t.kp,
        kd: t.kd,
        record: false,
        ..Default::default()
    };
    let f = NaturalMotion {
        nav: &t.nav,
        kp: o.kp,
        kd: o.kd,
    };
    let map = match &t.nav {
        Nav::Star(s) => Some(&s.map),
        Nav::Sphere(_) => None,
    };
    let clearance = |q: &[f64; D]| w.clearance(q).0;
    for (i, s) in starts.iter().enumerate() {
        let mut l = RunLogger::new(rec, root, &i.to_string(), o.kp, map, t.region.scale);
        let r = simulate_observed(&f, w.destination, &clearance, s, &o, &mut l);
        assert!(r.reached);
        l.finish();
    }
    (w, t)
}

#[test]
fn every_scene_logs_its_entities_and_the_layout_matches_the_snapshot() {
    let (rec, storage) = memory();
    // A sphere world and a star world under roots, as in the demo; a 3-D world.
    let (AnyWorld::D2(w1), AnyWorld::D2(w2), AnyWorld::D3(w3)) =
        (load("me570"), load("star_ellipses"), load("spatial"))
    else {
        panic!("the bundled worlds' dimensions")
    };
    let (me570, tm) = world_scene(&rec, w1, "me570/", 3);
    let (stars, ts) = world_scene(&rec, w2, "star_ellipses/", 2);
    let (_spatial, t3) = world_scene(&rec, w3, "spatial/", 1);
    // An arm.
    let arm = natmo::robot::load(&root().join("robots/rr.urdf"), &Default::default()).unwrap();
    let target = [0.9, 0.7, 0.0];
    let nav = KinematicNav::new(
        &arm,
        Task::Hooke {
            target: target.into(),
        },
    );
    let mut al = ArmLogger::new(&rec, "rr/", &arm, Some(target));
    let gains = natmo::sim::arm::ArmGains { kp: 20.0, kd: 6.0 };
    let ctl = natmo::sim::arm::NaturalMotionArm {
        arm: &arm,
        pot: &nav,
        gains,
        gravity: true,
    };
    let run = natmo::sim::arm::simulate_observed(
        &arm,
        &ctl,
        &nav,
        &[-2.0, 0.5],
        &Default::default(),
        None,
        &mut al,
    );
    assert!(run.reached);
    al.finish();
    // A satellite run and a census.
    let sat = natmo::attitude::resolve("lee2010", &root().join("robots")).unwrap();
    let start = natmo::attitude::census::starts(1, 0, 0.5)[0];
    let track = natmo::attitude::track::track(
        &sat,
        &natmo::attitude::track::LocalAttitude { satellite: &sat },
        None,
        &start,
        0.02,
        3.0,
    );
    natmo::viz::rr::satellite::log_track(&rec, "lee2010/", &track, &sat.inertia);
    let runs: Vec<([f64; 4], &str, bool)> = natmo::attitude::census::starts(50, 0, 0.5)
        .iter()
        .map(|s| (s.quat, "identity", false))
        .collect();
    natmo::viz::rr::satellite::log_census(&rec, "modified_trace", &runs);
    // The service: a named client's queries.
    let log = ServiceLog::start(rec.clone());
    for i in 0..40 {
        log.observe(QueryEvent {
            key: "natmo/nav/me570".into(),
            client: Some("robot-a".into()),
            payload: format!(r#"{{"q": [{}, 1.0]}}"#, -7.0 + 0.01 * i as f64).into_bytes(),
            failed: false,
            latency_us: 150.0 + i as f64,
        });
    }
    log.shutdown();
    rec.flush_blocking().unwrap();
    let l = layout(storage.take());

    // Worlds: every boundary as true shape and envelope, the destination, every critical
    // point, φ as image and height field, the gradient field, the certificate. A planar
    // world in 2-D archetypes (its dashboard's views are top-down 2-D ones), its subtrees
    // turned north up; a 3-D world in 3-D ones, z up.
    for o in &me570.obstacles {
        let p = format!("/me570/world/obstacles/{}", o.name);
        assert!(has(&l, &format!("{p}/true"), "LineStrips2D"), "{p}");
        assert!(has(&l, &format!("{p}/envelope"), "LineStrips2D"), "{p}");
    }
    assert!(has(&l, "/me570/world/workspace/true", "LineStrips2D"));
    assert!(has(&l, "/me570/world/destination", "Points2D"));
    assert!(has(&l, "/me570/world/critical_points", "Points2D"));
    assert!(has(&l, "/me570/world/gradient", "Arrows2D"));
    for p in ["/me570/world", "/me570/runs", "/star_ellipses/model"] {
        assert!(has(&l, p, "Transform3D"), "{p}: north up");
    }
    assert!(has(&l, "/spatial/world", "ViewCoordinates"));
    assert!(
        !l.keys()
            .any(|k| k.starts_with("/me570/world/") && l[k].0.iter().any(|a| a.ends_with("3D"))),
        "a planar world logs no 3-D archetype"
    );
    assert!(has(&l, "/me570/phi3d/height", "Mesh3D"));
    assert!(has(&l, "/me570/images/phi", "Image"));
    assert!(has(&l, "/me570/world/report", "TextDocument"));
    assert_eq!(tm.census.critical_points.len(), 4);
    // Runs: a point over time, a path, five series each.
    for i in 0..3 {
        assert!(rows(&l, &format!("/me570/runs/{i}/robot")) > 20, "run {i}");
        assert!(has(&l, &format!("/me570/runs/{i}/path"), "LineStrips2D"));
        assert!(has(&l, &format!("/me570/runs/{i}/robot"), "Points2D"));
        for q in [
            "phi/run",
            "energy/run",
            "energy/kp",
            "speed/run",
            "clearance/run",
        ] {
            assert!(rows(&l, &format!("/me570/plots/{q}{i}")) > 20, "{q}{i}");
        }
    }
    // A star world: its model sphere world and the runs through h_λ.
    assert!(matches!(ts.nav, Nav::Star(_)));
    for i in 0..stars.obstacles.len() {
        assert!(has(
            &l,
            &format!("/star_ellipses/model/balls/ball-{i}"),
            "LineStrips2D"
        ));
    }
    assert!(has(&l, "/star_ellipses/model/critical_points", "Points2D"));
    for i in 0..2 {
        assert!(rows(&l, &format!("/star_ellipses/model/runs/{i}/robot")) > 20);
        assert!(has(
            &l,
            &format!("/star_ellipses/model/runs/{i}/path"),
            "LineStrips2D"
        ));
    }
    // 3-D: obstacles as meshes, φ on 16 slices.
    assert!(
        has(&l, "/spatial/world/obstacles/block/true", "Mesh3D"),
        "{:?}",
        l.keys()
            .filter(|k| k.starts_with("/spatial/world/obstacles"))
            .collect::<Vec<_>>()
    );
    assert_eq!(rows(&l, "/spatial/world/phi/slice"), 16);
    assert!(has(&l, "/spatial/runs/0/path", "LineStrips3D"));
    assert!(has(&l, "/spatial/model/balls/ball-0", "LineStrips3D"));
    assert_eq!(t3.nav.destination().len(), 3);
    // The arm: every link's geometry, its pose over time, the target and path, the series.
    for link in ["link1", "link2"] {
        assert!(
            has(
                &l,
                &format!("/rr/arm/links/{link}/geometry/0"),
                "Capsules3D"
            ),
            "{link}"
        );
        assert!(rows(&l, &format!("/rr/arm/links/{link}")) > 20, "{link}");
    }
    assert!(has(&l, "/rr/arm/target", "Points3D"));
    assert!(has(&l, "/rr/arm/ee_path", "LineStrips3D"));
    for j in ["shoulder", "elbow"] {
        assert!(rows(&l, &format!("/rr/plots/arm/q/{j}")) > 20);
        assert!(rows(&l, &format!("/rr/plots/arm/tau/{j}")) > 20);
    }
    // The satellite: body and reference posed per step, four kinds of series.
    assert_eq!(
        rows(&l, "/lee2010/satellite/body"),
        150 + 1,
        "one pose per step, plus the box"
    );
    assert!(has(&l, "/lee2010/satellite/body", "Boxes3D"));
    assert!(has(&l, "/lee2010/satellite/body/axes", "Arrows3D"));
    for k in ["phi", "error_deg", "torque/x", "drift"] {
        assert!(
            rows(&l, &format!("/lee2010/plots/satellite/{k}")) >= 150,
            "{k}"
        );
    }
    assert!(has(&l, "/census/modified_trace/starts", "Points3D"));
    // The service: the client's trajectory, rate and latency.
    assert!(has(&l, "/clients/robot-a/me570/robot", "Points3D"));
    assert!(has(&l, "/clients/robot-a/me570/path", "LineStrips3D"));
    assert!(rows(&l, "/service/rate/nav") >= 1);
    assert!(rows(&l, "/service/latency_us/p50") >= 1);

    // The layout as a snapshot: entity paths and archetypes (row counts vary with timing).
    let text: String = l
        .iter()
        .map(|(p, (a, _))| {
            format!(
                "{p}: {}\n",
                a.iter().cloned().collect::<Vec<_>>().join(", ")
            )
        })
        .collect();
    let snap = root().join("tests/snapshots/rerun_entities.txt");
    if std::env::var_os("NATMO_UPDATE_SNAPSHOTS").is_some() {
        std::fs::create_dir_all(snap.parent().unwrap()).unwrap();
        std::fs::write(&snap, &text).unwrap();
    }
    let want = std::fs::read_to_string(&snap).unwrap_or_else(|_| {
        panic!(
            "{} is missing (NATMO_UPDATE_SNAPSHOTS=1 writes it)",
            snap.display()
        )
    });
    assert_eq!(
        text, want,
        "the entity layout changed; review, then NATMO_UPDATE_SNAPSHOTS=1"
    );
}

#[test]
fn the_committed_dashboards_are_what_natmo_dashboards_writes() {
    let dir = std::env::temp_dir().join(format!("natmo-dashboards-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    crate::common::natmo(["dashboards", "--out"])
        .arg(&dir)
        .run()
        .expect(0);
    for kind in natmo::viz::rr::dashboards::KINDS {
        let got = std::fs::read_to_string(dir.join(format!("{kind}.json"))).unwrap();
        let committed = std::fs::read_to_string(root().join(format!("dashboards/{kind}.json")))
            .unwrap_or_else(|_| panic!("dashboards/{kind}.json is not committed"));
        assert_eq!(
            got, committed,
            "dashboards/{kind}.json: run natmo dashboards --out dashboards"
        );
        let rbl = std::fs::metadata(root().join(format!("dashboards/{kind}.rbl"))).unwrap();
        assert!(rbl.len() > 200, "dashboards/{kind}.rbl");
        assert!(dir.join(format!("{kind}.rbl")).exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every dashboard, the arena's too: its containers and views have readable names, no two
/// containers of one dashboard the same name; a planar world's views (world, model, C-space)
/// are top-down 2-D views, a 3-D world's 3-D ones.
#[test]
fn every_dashboard_names_its_containers_and_shows_planar_worlds_in_2d() {
    use natmo::viz::rr::dashboards::{self, KINDS, Layout, ViewClass, kind_dim, spatial};
    let mut all: Vec<_> = KINDS
        .iter()
        .map(|k| dashboards::dashboard(k).unwrap())
        .collect();
    all.push(natmo::viz::rr::arena::dashboard(
        &[("me570".into(), 2), ("spatial".into(), 3)],
        &["navfn".into(), "rrt_connect".into()],
    ));
    for d in &all {
        let mut containers = BTreeSet::new();
        for n in d.layout.nodes() {
            // Words (a view may be titled "φ", a demo tab "rr"), not a blank or an id.
            let name = n.name();
            let readable = name.trim() == name
                && name.chars().any(char::is_alphabetic)
                && !name.chars().all(|c| c.is_ascii_hexdigit() || c == '-');
            assert!(readable, "{}: a node named {name:?}", d.kind);
            if !matches!(n, Layout::View { .. }) {
                assert!(
                    containers.insert(n.name().to_string()),
                    "{}: two containers named {:?}",
                    d.kind,
                    n.name()
                );
            }
        }
        assert!(!containers.is_empty(), "{}: no container", d.kind);
    }
    // The views of a world's own scene: its world and runs, its model, its C-space.
    let scene_views = |l: &Layout| -> Vec<(ViewClass, String)> {
        l.nodes()
            .into_iter()
            .filter_map(|n| match n {
                Layout::View {
                    class,
                    name,
                    origin,
                    contents,
                } if contents
                    .iter()
                    .any(|c| c.ends_with("world/**") || c.ends_with("model/**"))
                    || origin.ends_with("/model") =>
                {
                    Some((*class, name.clone()))
                }
                _ => None,
            })
            .collect()
    };
    let check = |what: &str, l: &Layout, dim: usize, star: bool| {
        let v = scene_views(l);
        assert_eq!(v.len(), if star { 2 } else { 1 }, "{what}: {v:?}");
        for (class, name) in v {
            assert_eq!(
                class,
                spatial(dim),
                "{what}: view {name:?} of a {dim}-D world"
            );
        }
    };
    for kind in KINDS {
        if let Some(dim) = kind_dim(kind) {
            let d = dashboards::dashboard(kind).unwrap();
            check(kind, &d.layout, dim, kind.starts_with("star_world"));
        }
    }
    let demo = dashboards::dashboard("demo").unwrap();
    for (world, dim, star) in [
        ("me570", 2, false),
        ("star_boxes", 2, true),
        ("office", 2, true),
        ("spatial", 3, true),
    ] {
        let tab = demo
            .layout
            .items()
            .iter()
            .find(|t| t.name() == world)
            .unwrap_or_else(|| panic!("demo: no tab {world}"));
        check(&format!("demo {world}"), tab, dim, star);
    }
    // The arena's worlds.
    let arena = all.last().unwrap();
    let classes: Vec<ViewClass> = arena
        .layout
        .nodes()
        .into_iter()
        .filter_map(|n| match n {
            Layout::View { class, .. } if *class != ViewClass::Text => Some(*class),
            _ => None,
        })
        .collect();
    assert_eq!(classes, [ViewClass::Spatial2d, ViewClass::Spatial3d]);
}

/// What `natmo dashboards` writes into a `.rbl`: the blueprint store's messages alone (its
/// store info first, its activation last, no recording and no scene data), one named
/// container per container of the layout and one view per view.
#[test]
fn the_blueprint_files_hold_the_blueprint_alone_with_every_container_named() {
    use natmo::viz::rr::dashboards::{self, KINDS, Layout};
    let blueprint_paths = [
        "/container/",
        "/view/",
        "/viewport",
        "/time_panel",
        "/blueprint_panel",
        "/selection_panel",
    ];
    for kind in KINDS {
        let d = dashboards::dashboard(kind).unwrap();
        let msgs = dashboards::blueprint_messages(&d).unwrap();
        assert!(
            matches!(msgs.first(), Some(LogMsg::SetStoreInfo(_))),
            "{kind}: the store info first"
        );
        assert!(
            matches!(msgs.last(), Some(LogMsg::BlueprintActivationCommand(_))),
            "{kind}: the activation last"
        );
        let infos = msgs
            .iter()
            .filter(|m| matches!(m, LogMsg::SetStoreInfo(_)))
            .count();
        assert_eq!(infos, 1, "{kind}: one store, announced once");
        let (mut containers, mut named, mut views) = (0, 0, 0);
        for m in &msgs {
            assert_eq!(
                m.store_id().kind(),
                rerun::StoreKind::Blueprint,
                "{kind}: a message of another store"
            );
            assert_eq!(
                m.store_id().application_id().to_string(),
                format!("natmo-{kind}")
            );
            let LogMsg::ArrowMsg(_, msg) = m else {
                continue;
            };
            let c = Chunk::from_arrow_msg(msg).expect("a chunk");
            let path = c.entity_path().to_string();
            assert!(
                blueprint_paths.iter().any(|p| path.starts_with(p)),
                "{kind}: {path} is not a blueprint entity"
            );
            let comps: Vec<String> = c
                .component_descriptors()
                .map(|d| d.component.to_string())
                .collect();
            let with = |s: &str| comps.iter().any(|c| c.ends_with(s));
            if path.starts_with("/container/") {
                containers += 1;
                named += usize::from(with(":display_name"));
            }
            if path.starts_with("/view/") && with(":class_identifier") {
                views += 1;
            }
        }
        let nodes = d.layout.nodes();
        let want_views = nodes
            .iter()
            .filter(|n| matches!(n, Layout::View { .. }))
            .count();
        let want_containers = nodes.len() - want_views;
        assert_eq!(containers, want_containers, "{kind}: containers");
        assert_eq!(named, want_containers, "{kind}: named containers");
        assert_eq!(views, want_views, "{kind}: views");
    }
}
