//! The fuzz targets: every parser and handler a stranger can reach, as functions of raw
//! bytes. `fuzz/` runs them under libFuzzer (`cargo +nightly fuzz run <target>`), and the
//! test suite (`tests/it/fuzz.rs`) drives the same functions on stable Rust with mutated
//! seeds for a bounded number of cases, so every change is fuzzed a little.
//!
//! Each target feeds its input to natmo's own entry point and checks what natmo promises
//! about any input: it returns (no panic, no hang), an error is one line that names the
//! file or key it is about, and what is accepted is usable (finite numbers, no `null`
//! where a number is due). A violated promise panics, which both drivers report as a
//! crash.
//!
//! | target | input |
//! | --- | --- |
//! | [`world_toml`] | a world file (`worlds/*.toml`) |
//! | [`satellite_toml`] | a satellite file (`robots/*.satellite.toml`) |
//! | [`arm_toml`] | an arm's settings (`robots/*.arm.toml`) |
//! | [`urdf`] | URDF text, as `natmo/load/robot/...` gets it (no file read) |
//! | [`mesh`] | a mesh file's bytes, read as STL and as OBJ |
//! | [`payload`] | a bus request: the first byte picks the key, the rest is the payload |

use std::path::Path;
use std::sync::OnceLock;

use serde_json::Value;

use crate::service::{Catalog, CatalogOptions};

/// The name world errors must carry.
const WORLD_FILE: &str = "fuzz/world.toml";

fn one_line(what: &str, msg: &str) {
    assert!(
        !msg.contains('\n') && !msg.trim().is_empty(),
        "{what}: an error message must be one non-empty line, got {msg:?}"
    );
}

/// A world file: parsed and validated (shapes fitted) by [`crate::world::parse`]; no
/// certification (which takes seconds; [`payload`]'s loads do that).
pub fn world_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match crate::world::parse(text, Path::new(WORLD_FILE)) {
        Err(e) => {
            let msg = e.to_string();
            one_line("world file", &msg);
            assert!(
                msg.starts_with(WORLD_FILE),
                "a world error must start with the file's name: {msg:?}"
            );
        }
        Ok(w) => {
            // A world that validates has its destination in free space.
            let (d, dest_free) = match &w {
                crate::world::AnyWorld::D2(w) => (2, w.clearance(&w.destination).0 > 0.0),
                crate::world::AnyWorld::D3(w) => (3, w.clearance(&w.destination).0 > 0.0),
            };
            assert!(
                dest_free,
                "a {d}-D world validated with its destination outside free space"
            );
        }
    }
}

/// A satellite file.
pub fn satellite_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match crate::attitude::satellite::parse(text, "fuzz.satellite.toml", "fuzz") {
        Err(e) => {
            let msg = e.to_string();
            one_line("satellite file", &msg);
            assert!(msg.contains("fuzz.satellite.toml"), "{msg:?}");
        }
        Ok(s) => {
            let j = s.to_json();
            assert!(
                no_null(&j),
                "a satellite parsed with a non-finite field: {j}"
            );
            assert!(s.fastest_rate().is_finite() && s.slowest_rate().is_finite());
        }
    }
}

/// An arm's `.arm.toml`.
pub fn arm_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Err(msg) = crate::robot::config::parse_config(text) {
        one_line("arm settings", &msg.to_string());
    }
}

/// URDF text with no file read on its behalf (as over the bus): parsed, checked, and if it
/// loads, its kinematics at home and at a mid-range configuration must be finite.
pub fn urdf(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let opts = crate::robot::LoadOptions {
        ignore_ros_package_path: true,
        no_files: true,
        ..Default::default()
    };
    match crate::robot::parse(text, Path::new("fuzz.urdf"), Path::new(""), &opts) {
        Err(e) => {
            let msg = e.to_string();
            one_line("URDF", &msg);
            assert!(msg.contains("fuzz.urdf"), "{msg:?}");
        }
        Ok(arm) => {
            let e = crate::service::arm::ArmEntry::new(arm, Default::default());
            let q = e.arm.home();
            let reply = crate::service::arm::robot_at(&e.arm, &q);
            let mut j = serde_json::to_value(&reply).unwrap_or(Value::Null);
            // A joint without limits has null ones by design: the rest must be numbers.
            if let Some(joints) = j.get_mut("joints").and_then(Value::as_array_mut) {
                for joint in joints.iter_mut().filter_map(Value::as_object_mut) {
                    joint.retain(|k, v| !(matches!(k.as_str(), "lower" | "upper") && v.is_null()));
                }
            }
            assert!(no_null(&j), "a URDF loaded with non-finite kinematics: {j}");
            assert!(
                e.gains.kp.is_finite() && e.gains.kd.is_finite(),
                "a URDF loaded with non-finite default gains"
            );
        }
    }
}

/// A mesh file's bytes, read both as STL and as OBJ (mesh-loader picks the format by the
/// file name), through the world files' mesh shape and an arm link's collision mesh.
pub fn mesh(data: &[u8]) {
    for file in [Path::new("fuzz/mesh.stl"), Path::new("fuzz/mesh.obj")] {
        // An OBJ's material library is never read here.
        let none = |_: &Path| -> std::io::Result<Vec<u8>> { Ok(Vec::new()) };
        match crate::world::build::mesh_triangles(data, file, &none) {
            Err(msg) => {
                one_line("mesh", &msg);
                assert!(msg.contains(&*file.to_string_lossy()), "{msg:?}");
            }
            Ok((v, t)) => {
                assert!(v.iter().flatten().all(|x| x.is_finite()));
                assert!(t.iter().flatten().all(|&i| (i as usize) < v.len()));
                if let Err(msg) = crate::geometry::shape3d::Solid3::mesh(&v, &t) {
                    one_line("mesh solid", &msg);
                }
            }
        }
        for mode in [
            crate::robot::collision::MeshMode::ConvexHull,
            crate::robot::collision::MeshMode::TriMesh,
        ] {
            if let Err(msg) = crate::robot::collision::mesh_shape(data, file, [1.0; 3], mode) {
                one_line("collision mesh", &msg.to_string());
            }
        }
    }
}

/// Whether no `null` (a non-finite number, as serde_json writes it) is anywhere in `v`.
pub fn no_null(v: &Value) -> bool {
    match v {
        Value::Null => false,
        Value::Array(a) => a.iter().all(no_null),
        Value::Object(o) => o.values().all(no_null),
        _ => true,
    }
}

/// The keys [`payload`] picks from (its first byte, modulo their number). Everything a
/// client can send but `natmo/arena` (whose trials take seconds by design) and the
/// sampling planners (`natmo/plan/rrt_connect/...` runs up to its time limit).
pub const KEYS: &[&str] = &[
    "natmo/info",
    "natmo/world/me570",
    "natmo/nav/me570",
    "natmo/nav/me570",
    "natmo/nav/me570",
    "natmo/nav/nowhere",
    "natmo/arm/rr",
    "natmo/arm/rr",
    "natmo/robot/rr",
    "natmo/satellite/mst2011",
    "natmo/attitude/mst2011",
    "natmo/attitude/mst2011",
    "natmo/plan/astar/me570",
    "natmo/load/world/fuzzed",
    "natmo/load/robot/fuzzed",
    "natmo/bogus/key",
];

/// The catalog [`payload`] queries: me570, the `rr` arm and the `mst2011` satellite, from
/// the bundled files, with loads allowed.
pub fn catalog() -> &'static Catalog {
    static CATALOG: OnceLock<Catalog> = OnceLock::new();
    CATALOG.get_or_init(|| {
        let c = Catalog::new(CatalogOptions {
            allow_load: true,
            ..Default::default()
        });
        let world = include_str!("../worlds/me570.toml");
        let w = crate::world::parse(world, Path::new("worlds/me570.toml"))
            .expect("the bundled me570 world parses");
        c.certify_and_serve(w, world)
            .expect("the bundled me570 world is certified");
        let urdf = include_str!("../robots/rr.urdf");
        let arm = crate::robot::parse(
            urdf,
            Path::new("robots/rr.urdf"),
            Path::new(""),
            &crate::robot::LoadOptions {
                ignore_ros_package_path: true,
                no_files: true,
                ..Default::default()
            },
        )
        .expect("the bundled rr arm parses");
        let cfg = crate::robot::config::parse_config(include_str!("../robots/rr.arm.toml"))
            .expect("the bundled rr settings parse");
        c.insert_arm("rr", crate::service::arm::ArmEntry::new(arm, cfg));
        let sat = crate::attitude::satellite::parse(
            include_str!("../robots/mst2011.satellite.toml"),
            "robots/mst2011.satellite.toml",
            "mst2011",
        )
        .expect("the bundled satellite parses");
        c.insert_satellite(sat);
        c
    })
}

/// A bus request: `data[0]` picks a key of [`KEYS`], the rest is its payload, answered by
/// [`Catalog::handle`] exactly as the service answers it.
pub fn payload(data: &[u8]) {
    let Some((&pick, body)) = data.split_first() else {
        return;
    };
    let key = KEYS[pick as usize % KEYS.len()];
    let h = catalog().handle(key, body, Some("fuzz"));
    match &h.reply {
        Err(e) => one_line(key, &e.error),
        Ok(bytes) => {
            let v: Value = serde_json::from_slice(bytes)
                .unwrap_or_else(|e| panic!("{key}: a reply that is not JSON: {e}"));
            let evaluation = ["natmo/nav/", "natmo/arm/", "natmo/attitude/"]
                .iter()
                .any(|p| key.starts_with(p));
            if evaluation {
                let items: Vec<&Value> = match v.get("batch").and_then(Value::as_array) {
                    Some(a) => a.iter().filter(|i| i.get("error").is_none()).collect(),
                    None => vec![&v],
                };
                for i in items {
                    assert!(no_null(i), "{key}: a reply with a non-finite number: {i}");
                }
            }
            if key.starts_with("natmo/load/world/") {
                // The load property: what is served is certified.
                let w = catalog()
                    .world("fuzzed")
                    .expect("a world load that succeeded serves it");
                assert!(w.certified(), "a loaded world is served uncertified");
            }
        }
    }
}
