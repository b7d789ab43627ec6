//! φ and ∇φ evaluation speed: sphere worlds of 10, 70 (OMPL's circles), 100 and 1000
//! obstacles, and star worlds through the purging map.
//!
//! `cargo bench --bench nav`

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use natmo::certify::base;
use natmo::nav::Nav;
use natmo::nav::sphere_world::random_disk_world;
use natmo::nav::{Form, NavigationFunction};
use std::hint::black_box;

fn free_points<const D: usize, N: NavigationFunction<D>>(
    n: &N,
    lo: [f64; D],
    hi: [f64; D],
) -> Vec<[f64; D]> {
    let mut out = Vec::new();
    let mut s = 0x9e3779b97f4a7c15u64;
    while out.len() < 256 {
        let q: [f64; D] = std::array::from_fn(|i| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            lo[i] + (hi[i] - lo[i]) * ((s >> 11) as f64 / (1u64 << 53) as f64)
        });
        if n.is_free(&q) {
            out.push(q);
        }
    }
    out
}

fn bench_eval<const D: usize, N: NavigationFunction<D>>(
    c: &mut Criterion,
    group: &str,
    id: &str,
    n: &N,
    pts: &[[f64; D]],
) {
    let mut g = c.benchmark_group(group);
    let mut i = 0;
    g.bench_function(BenchmarkId::new("phi_and_grad", id), |b| {
        b.iter(|| {
            i = (i + 1) % pts.len();
            black_box(n.gradient(black_box(&pts[i])))
        })
    });
    g.finish();
}

fn sphere_worlds(c: &mut Criterion) {
    for (n, r) in [(10, 10.0), (100, 30.0), (1000, 100.0)] {
        let w = random_disk_world(n, r, 0.05 * r / (n as f64).sqrt(), 7)
            .expect("random world")
            .with_tuning(20.0, Form::Conditioned);
        let pts = free_points(&w, [-r; 2], [r; 2]);
        bench_eval(c, "sphere_world_2d", &format!("{n}_obstacles"), &w, &pts);
    }
}

fn bundled(c: &mut Criterion) {
    for (file, k) in [
        ("worlds/ompl_circles.toml", 20.0),
        ("worlds/star_boxes.toml", 6.0),
        ("worlds/star_ellipses.toml", 6.0),
    ] {
        let Ok(natmo::world::AnyWorld::D2(w)) = natmo::world::load(std::path::Path::new(file))
        else {
            eprintln!("skipping {file}: not loadable");
            continue;
        };
        let nav = match base(&w) {
            Nav::Sphere(s) => Nav::Sphere(s.with_tuning(k, Form::Conditioned)),
            Nav::Star(s) => {
                let map = s.map.with_lambda(1e6);
                Nav::Star(natmo::nav::StarWorld::new(map, k, Form::Conditioned))
            }
        };
        let r = w.workspace.rho;
        let c0 = w.workspace.implicit.center();
        let pts = free_points(&nav, [c0[0] - r, c0[1] - r], [c0[0] + r, c0[1] + r]);
        bench_eval(
            c,
            "bundled_2d",
            &format!("{}_{}_obstacles", w.name, w.obstacles.len()),
            &nav,
            &pts,
        );
    }
}

fn bundled_3d(c: &mut Criterion) {
    let Ok(natmo::world::AnyWorld::D3(w)) =
        natmo::world::load(std::path::Path::new("worlds/spatial.toml"))
    else {
        eprintln!("skipping worlds/spatial.toml: not loadable");
        return;
    };
    let nav = match base(&w) {
        Nav::Star(s) => Nav::Star(natmo::nav::StarWorld::new(
            s.map.with_lambda(1e8),
            3.0,
            Form::KoditschekRimon,
        )),
        n => n,
    };
    let r = w.workspace.rho;
    let pts = free_points(&nav, [-r; 3], [r; 3]);
    bench_eval(
        c,
        "bundled_3d",
        &format!("{}_{}_obstacles", w.name, w.obstacles.len()),
        &nav,
        &pts,
    );
    let mut g = c.benchmark_group("bundled_3d");
    let mut i = 0;
    g.bench_function("census_function_jet2", |b| {
        b.iter(|| {
            i = (i + 1) % pts.len();
            black_box(nav.census_function(black_box(&pts[i])))
        })
    });
    g.finish();
}

/// A 2-D star world with ten obstacles (rotated boxes, ellipses, polygons) on a ring.
fn star10_toml() -> String {
    let mut t = String::from(
        "name = \"star10\"\ndim = 2\ndestination = [0.0, 0.0]\n[workspace]\nshape = \"ball\"\ncenter = [0.0, 0.0]\nradius = 12.0\n",
    );
    for i in 0..10 {
        let a = i as f64 * std::f64::consts::TAU / 10.0;
        let (x, y) = (7.0 * a.cos(), 7.0 * a.sin());
        t += &match i % 3 {
            0 => format!(
                "[[obstacles]]\nshape = \"cuboid\"\ncenter = [{x}, {y}]\nhalf_extents = [1.0, 0.5]\nangle = {a}\n"
            ),
            1 => format!(
                "[[obstacles]]\nshape = \"ellipse\"\ncenter = [{x}, {y}]\nsemi_axes = [1.1, 0.6]\nangle = {}\n",
                a + 0.5
            ),
            _ => format!(
                "[[obstacles]]\nshape = \"polygon\"\nvertices = [[{}, {}], [{}, {}], [{}, {}], [{}, {}]]\n",
                x - 0.8,
                y - 0.6,
                x + 0.9,
                y - 0.5,
                x + 0.4,
                y + 0.8,
                x - 0.7,
                y + 0.5
            ),
        };
    }
    t
}

fn star10(c: &mut Criterion) {
    let w = match natmo::world::parse(&star10_toml(), std::path::Path::new("star10.toml")) {
        Ok(natmo::world::AnyWorld::D2(w)) => w,
        Ok(_) => unreachable!(),
        Err(e) => panic!("{e}"),
    };
    let nav = match base(&w) {
        Nav::Star(s) => Nav::Star(natmo::nav::StarWorld::new(
            s.map.with_lambda(1e10),
            6.0,
            Form::Conditioned,
        )),
        n => n,
    };
    let pts = free_points(&nav, [-12.0; 2], [12.0; 2]);
    bench_eval(c, "star_world_2d", "10_obstacles", &nav, &pts);
}

criterion_group!(benches, sphere_worlds, bundled, bundled_3d, star10);
criterion_main!(benches);
