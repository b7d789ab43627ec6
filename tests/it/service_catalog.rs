//! The catalog a service serves: broken and uncertifiable files are reported in one line and
//! skipped while the rest serve; certificates come back from the disk cache unchanged; a
//! cache entry that no longer matches its world is not trusted.

use std::path::{Path, PathBuf};

use natmo::certify::cache::{CertCache, Source};
use natmo::service::{Catalog, CatalogOptions, ErrorKind};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("natmo-catalog-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn catalog(cache: &Path) -> Catalog {
    Catalog::new(CatalogOptions {
        cache: CertCache::new(Some(cache.to_path_buf())),
        ..Default::default()
    })
}

#[test]
fn broken_and_uncertifiable_files_are_skipped_with_one_line_and_the_rest_serve() {
    let worlds = scratch("worlds");
    let robots = scratch("robots");
    let cache = scratch("cache");
    std::fs::copy(root().join("worlds/me570.toml"), worlds.join("me570.toml")).unwrap();
    std::fs::write(worlds.join("garbage.toml"), "this is = = not toml").unwrap();
    std::fs::write(
        worlds.join("negative.toml"),
        "dim = 2\ndestination = [0, 0]\n[workspace]\nshape = \"ball\"\ncenter = [0, 0]\nradius = -1\n",
    )
    .unwrap();
    // A valid world whose fixed k leaves a spurious minimum: not certified, not served.
    let me = std::fs::read_to_string(root().join("worlds/me570.toml")).unwrap();
    std::fs::write(
        worlds.join("k1.toml"),
        me.replace("name = \"me570\"", "name = \"k1\"") + "\n[tuning]\nk = 1\n",
    )
    .unwrap();
    std::fs::copy(root().join("robots/rr.urdf"), robots.join("rr.urdf")).unwrap();
    std::fs::write(robots.join("broken.urdf"), "<robot name=\"x\"><link").unwrap();
    // A rigid body without a joint once made the service panic at start-up.
    std::fs::copy(
        root().join("fuzz/regressions/urdf/no-movable-joint.urdf"),
        robots.join("body.urdf"),
    )
    .unwrap();
    std::fs::write(robots.join("bad.satellite.toml"), "inertia = 3").unwrap();
    std::fs::copy(
        root().join("robots/mst2011.satellite.toml"),
        robots.join("mst2011.satellite.toml"),
    )
    .unwrap();

    let c = catalog(&cache);
    let r = c.load_folders(&worlds, &robots, &|_| {});
    let served: Vec<&str> = r.worlds.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(served, ["me570"]);
    assert_eq!(r.robots, ["rr"]);
    assert_eq!(r.satellites, ["mst2011"]);
    assert_eq!(r.skipped.len(), 6, "{:#?}", r.skipped);
    for s in &r.skipped {
        assert!(!s.contains('\n'), "{s}");
    }
    let has = |needle: &str| r.skipped.iter().any(|s| s.contains(needle));
    assert!(has("garbage.toml"));
    assert!(has("negative.toml") && has("radius"));
    assert!(has("k1.toml") && has("not certified"));
    assert!(has("broken.urdf"));
    assert!(has("body.urdf") && has("no movable joint"));
    assert!(has("bad.satellite.toml"));
    // natmo/info lists what is served and what was skipped.
    let info = c.info(None);
    assert_eq!(info.worlds, ["me570"]);
    assert_eq!(info.skipped.len(), 6);
    // Skipped names are not served.
    let h = c.handle("natmo/nav/k1", br#"{"q": [-7, 1]}"#, None);
    assert_eq!(h.reply.unwrap_err().kind, ErrorKind::NotFound);
    for d in [worlds, robots, cache] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn certificates_come_back_from_the_cache_unchanged_and_stale_ones_are_refused() {
    let worlds = scratch("cworlds");
    let robots = scratch("crobots");
    let cache = scratch("ccache");
    for w in ["me570", "star_ellipses"] {
        std::fs::copy(
            root().join(format!("worlds/{w}.toml")),
            worlds.join(format!("{w}.toml")),
        )
        .unwrap();
    }
    let first = catalog(&cache);
    let r1 = first.load_folders(&worlds, &robots, &|_| {});
    assert!(
        r1.worlds.iter().all(|(_, s)| *s == Source::Tuned),
        "{:?}",
        r1.worlds
    );
    let second = catalog(&cache);
    let t0 = std::time::Instant::now();
    let r2 = second.load_folders(&worlds, &robots, &|_| {});
    let warm = t0.elapsed();
    assert!(
        r2.worlds.iter().all(|(_, s)| *s == Source::Cache),
        "{:?}",
        r2.worlds
    );
    for (name, _) in &r2.worlds {
        let (a, b) = (first.world(name).unwrap(), second.world(name).unwrap());
        let (mut ra, mut rb) = (a.report().clone(), b.report().clone());
        ra.elapsed_s = 0.0;
        rb.elapsed_s = 0.0;
        assert_eq!(ra, rb, "{name}: the cached certificate is the tuned one");
        // And the function served is the same, to the bit (at a saddle, surely free).
        let q = &ra
            .critical_points
            .iter()
            .find(|p| !p.destination)
            .unwrap()
            .q;
        let body = serde_json::to_vec(&serde_json::json!({"q": q, "dq": [0.2, -0.1]})).unwrap();
        assert_eq!(
            first
                .handle(&format!("natmo/nav/{name}"), &body, None)
                .reply
                .unwrap(),
            second
                .handle(&format!("natmo/nav/{name}"), &body, None)
                .reply
                .unwrap()
        );
    }
    eprintln!("warm load of two worlds: {warm:?}");

    // Tamper with an entry: the rebuilt function no longer matches it, so it is tuned again.
    let mut tampered = 0;
    for e in std::fs::read_dir(&cache).unwrap().flatten() {
        let p = e.path();
        let text = std::fs::read_to_string(&p).unwrap();
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        if v["world"] == "me570" {
            let k = v["k"].as_f64().unwrap();
            v["k"] = serde_json::json!(k + 1.0);
            std::fs::write(&p, serde_json::to_string(&v).unwrap()).unwrap();
            tampered += 1;
        }
    }
    assert_eq!(tampered, 1, "one entry records the world me570");
    let third = catalog(&cache);
    let r3 = third.load_folders(&worlds, &robots, &|_| {});
    let src = |n: &str| r3.worlds.iter().find(|(w, _)| w == n).unwrap().1;
    assert_eq!(src("me570"), Source::Tuned, "a stale entry is not trusted");
    assert_eq!(src("star_ellipses"), Source::Cache);
    assert_eq!(
        third.world("me570").unwrap().report().k,
        first.world("me570").unwrap().report().k
    );
    for d in [worlds, robots, cache] {
        let _ = std::fs::remove_dir_all(d);
    }
}
