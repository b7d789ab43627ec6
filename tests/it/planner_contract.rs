//! The contract every planner passes: it solves an easy problem with a valid path from the
//! start to the goal; it reports an invalid start and an invalid goal; it respects the
//! termination condition; it is deterministic under a seed. And the arena's first finding:
//! Khatib's field stalls in front of a narrow gap that the navigation function goes through.

use std::path::Path;

use natmo::certify::Tuned;
use natmo::planner::{Checker, Problem, Status, Termination, by_name, names};
use natmo::world::{AnyWorld, World};

fn world(path: &str) -> World<2> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    match natmo::world::load(&p).unwrap() {
        AnyWorld::D2(w) => w,
        AnyWorld::D3(_) => panic!("{path} is planar"),
    }
}

fn tuned(w: &World<2>) -> Tuned<2> {
    let t = crate::common::tuned(w);
    assert!(t.certified(), "{} certifies", w.name);
    t
}

/// The path starts at the start, ends at the goal (exact plans) and every segment is free.
fn assert_valid_path(p: &Problem<2>, plan: &natmo::planner::Plan<2>, who: &str) {
    let c = Checker::new(p);
    assert!(!plan.path.is_empty(), "{who}: empty path");
    assert_eq!(plan.path[0], p.start, "{who}: the path starts elsewhere");
    if plan.status == Status::Exact {
        let end = plan.path.last().unwrap();
        assert!(
            natmo::planner::dist(end, &p.goal) <= p.tolerance,
            "{who}: ends at {end:?}, goal {:?}",
            p.goal
        );
    }
    for (i, s) in plan.path.windows(2).enumerate() {
        assert!(
            c.segment_valid(&s[0], &s[1]),
            "{who}: segment {i} {s:?} is not free"
        );
    }
    let len = natmo::planner::path_length(&plan.path);
    assert!(
        (len - plan.length).abs() <= 1e-9 * len.max(1.0),
        "{who}: length"
    );
    assert!(c.path_clearance(&plan.path) > 0.0, "{who}: touches");
}

#[test]
fn every_planner_passes_the_contract() {
    let w = world("worlds/me570.toml");
    let t = tuned(&w);
    let starts = natmo::sim::random_free_starts(&w, &t.nav, t.region.lo, t.region.hi, 5, 7, 1e-2);
    for name in names::<2>() {
        let name = name.as_str();
        let planner = by_name::<2>(name, Some(&t)).unwrap();
        assert_eq!(planner.name(), name);
        assert!(
            planner
                .params()
                .iter()
                .all(|p| p.value.is_finite() && !p.doc.is_empty())
        );
        // Easy problems: the course's starts and random ones, to the destination.
        for (k, s) in [[-7.5, 1.5], [-4.5, -6.5], [6.0, -5.5]]
            .into_iter()
            .chain(starts.clone())
            .enumerate()
        {
            let p = Problem::new(&w, s, w.destination);
            let plan = planner.solve(&p, Termination::default(), k as u64);
            let who = format!("{name} from {s:?}");
            if name == "apf" && plan.status == Status::Approximate {
                // A potential field may stall; its path is still valid.
                assert_valid_path(&p, &plan, &who);
                continue;
            }
            assert_eq!(plan.status, Status::Exact, "{who}");
            assert_valid_path(&p, &plan, &who);
        }
        // Invalid endpoints: inside east_rock.
        let inside = [3.75, 0.0];
        let p = Problem::new(&w, inside, w.destination);
        assert_eq!(
            planner.solve(&p, Termination::default(), 0).status,
            Status::InvalidStart,
            "{name}"
        );
        let p = Problem::new(&w, [-7.5, 1.5], inside);
        assert_eq!(
            planner.solve(&p, Termination::default(), 0).status,
            Status::InvalidGoal,
            "{name}"
        );
        let p = Problem::new(&w, [-7.5, 1.5], [40.0, 0.0]);
        assert_eq!(
            planner.solve(&p, Termination::default(), 0).status,
            Status::InvalidGoal,
            "{name} outside"
        );
        // Determinism: the same seed, the same plan.
        let p = Problem::new(&w, [-7.5, 1.5], w.destination);
        let a = planner.solve(&p, Termination::default(), 42);
        let b = planner.solve(&p, Termination::default(), 42);
        assert_eq!(a.path, b.path, "{name}: not deterministic");
        assert_eq!(a.status, b.status);
        // Termination: with no iterations allowed, nothing plans around east_rock. navfn has
        // no search (its iterations are the integration steps of one fixed motion): exempt.
        if name != "navfn" {
            let none = Termination {
                time_s: 5.0,
                iterations: 0,
            };
            let p = Problem::new(&w, [-1.5, -0.5], w.destination);
            let plan = planner.solve(&p, none, 0);
            assert_eq!(
                plan.status,
                Status::Timeout,
                "{name} with no iterations: {plan:?}"
            );
            assert!(
                plan.iterations <= 1,
                "{name}: {} iterations",
                plan.iterations
            );
            assert!(plan.path.is_empty());
            // A time limit that has passed before the first check stops it too.
            let now = Termination {
                time_s: 0.0,
                iterations: usize::MAX,
            };
            let far = Problem::new(&w, [-7.5, 1.5], w.destination);
            let plan = planner.solve(&far, now, 0);
            assert!(
                plan.status != Status::Exact || plan.iterations <= 64,
                "{name} ran {} iterations past a zero time limit",
                plan.iterations
            );
        }
    }
}

#[test]
fn rrt_connect_differs_across_seeds_and_shortcuts() {
    let w = world("worlds/ompl_circles.toml");
    let planner = by_name::<2>("rrt_connect", None).unwrap();
    let r = natmo::certify::region(&w);
    let c = natmo::planner::Checker::new(&Problem::new(&w, w.destination, w.destination));
    let mut rng_pts = Vec::new();
    let mut i = 0u64;
    while rng_pts.len() < 2 {
        let q = [
            r.lo[0] + (r.hi[0] - r.lo[0]) * ((i as f64 * 0.754_877_666).fract()),
            r.lo[1] + (r.hi[1] - r.lo[1]) * ((i as f64 * 0.569_840_29).fract()),
        ];
        if c.is_valid(&q) {
            rng_pts.push(q);
        }
        i += 1;
    }
    let p = Problem::new(&w, rng_pts[0], rng_pts[1]);
    let a = planner.solve(&p, Termination::default(), 1);
    let b = planner.solve(&p, Termination::default(), 2);
    assert_eq!(a.status, Status::Exact);
    assert_eq!(b.status, Status::Exact);
    assert_valid_path(&p, &a, "rrt_connect seed 1");
    assert_valid_path(&p, &b, "rrt_connect seed 2");
    assert_ne!(a.path, b.path, "two seeds gave the same tree");
}

#[test]
fn apf_stalls_in_front_of_the_gap_and_navfn_goes_through() {
    let w = world("tests/data/worlds/gap.toml");
    let t = tuned(&w);
    let start = [-6.0, 0.3];
    let p = Problem::new(&w, start, w.destination);
    let apf = by_name::<2>("apf", None)
        .unwrap()
        .solve(&p, Termination::default(), 0);
    assert_eq!(apf.status, Status::Approximate, "{:?}", apf.status);
    assert_valid_path(&p, &apf, "apf");
    let end = apf.path.last().unwrap();
    assert!(
        end[0] < 0.0,
        "apf stalled in front of the gap, not past it: {end:?}"
    );
    let nav = by_name::<2>("navfn", Some(&t))
        .unwrap()
        .solve(&p, Termination::default(), 0);
    assert_eq!(nav.status, Status::Exact);
    assert_valid_path(&p, &nav, "navfn");
    for name in ["rrt_connect", "astar"] {
        let plan = by_name::<2>(name, None)
            .unwrap()
            .solve(&p, Termination::default(), 0);
        assert_eq!(plan.status, Status::Exact, "{name}");
        assert_valid_path(&p, &plan, name);
    }
}

/// The reference the sphere-world closed form replaced: conservative advancement on parry's
/// distances (`World::clearance`), from both ends.
fn advancement_free(w: &World<2>, a: &[f64; 2], b: &[f64; 2], s: f64) -> bool {
    let len = natmo::planner::dist(a, b);
    let at = |t: f64| -> [f64; 2] { std::array::from_fn(|i| a[i] + (b[i] - a[i]) * t / len) };
    if w.clearance(a).0 <= s || w.clearance(b).0 <= s {
        return false;
    }
    let (mut lo, mut hi) = (0.0, len);
    while lo < hi {
        let c = w.clearance(&at(lo)).0;
        if c <= s {
            return false;
        }
        lo += c;
        if lo >= hi {
            break;
        }
        let c = w.clearance(&at(hi)).0;
        if c <= s {
            return false;
        }
        hi -= c;
    }
    true
}

#[test]
fn the_sphere_world_checker_agrees_with_parry_and_advancement() {
    use rand::{RngExt, SeedableRng};
    let w = world("worlds/ompl_circles.toml");
    let mut p = Problem::new(&w, w.destination, w.destination);
    let mut c = Checker::new(&p);
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let (mut free, mut blocked, mut points_free) = (0, 0, 0);
    for margin in [0.0, 0.4] {
        c.margin = margin;
        let s = margin + c.min_step;
        for _ in 0..3000 {
            let a: [f64; 2] = std::array::from_fn(|i| rng.random_range(p.lo[i]..p.hi[i]));
            let d: [f64; 2] = std::array::from_fn(|_| rng.random_range(-12.0..12.0));
            let b = [a[0] + d[0], a[1] + d[1]];
            // Clearance: the closed form is parry's distance to the nearest ball.
            let (ca, cp) = (c.clearance(&a) + margin, w.clearance(&a).0);
            assert!(
                (ca - cp).abs() <= 1e-9,
                "clearance at {a:?}: {ca} vs parry {cp}"
            );
            let in_box = |q: &[f64; 2]| (0..2).all(|i| q[i] >= p.lo[i] && q[i] <= p.hi[i]);
            assert_eq!(c.is_valid(&a), in_box(&a) && cp > s, "is_valid at {a:?}");
            points_free += usize::from(c.is_valid(&a));
            if !(in_box(&a) && in_box(&b)) {
                continue;
            }
            let reference = advancement_free(&w, &a, &b, s);
            assert_eq!(
                c.segment_valid(&a, &b),
                reference,
                "segment {a:?} → {b:?}, margin {margin}"
            );
            if reference { free += 1 } else { blocked += 1 }
        }
    }
    // Both outcomes are exercised, many times.
    assert!(
        free > 500 && blocked > 500 && points_free > 1000,
        "{free} / {blocked} / {points_free}"
    );
    // The box bounds segments too: a free step from the destination (4 m clear) is refused
    // once the box ends halfway along it.
    let (a, b) = (w.destination, [w.destination[0] + 0.5, w.destination[1]]);
    assert!(Checker::new(&p).segment_valid(&a, &b));
    p.hi[0] = a[0] + 0.25;
    assert!(!Checker::new(&p).segment_valid(&a, &b));
}

/// Lazy and eager roadmaps on OMPL's 70-circle world between the same random queries: both
/// find valid paths, and the lazy one checks far fewer edges (the figures are printed).
#[test]
fn prm_lazy_checks_fewer_edges_than_eager() {
    use natmo::planner::prm::Prm;
    let w = world("worlds/ompl_circles.toml");
    let p0 = Problem::new(&w, w.destination, w.destination);
    let c = Checker::new(&p0);
    // Query endpoints: a fixed low-discrepancy sequence over the box, the free points only.
    let mut pts = Vec::new();
    let mut i = 1u64;
    while pts.len() < 20 {
        let q = [
            p0.lo[0] + (p0.hi[0] - p0.lo[0]) * ((i as f64 * 0.754_877_666).fract()),
            p0.lo[1] + (p0.hi[1] - p0.lo[1]) * ((i as f64 * 0.569_840_29).fract()),
        ];
        if c.is_valid(&q) {
            pts.push(q);
        }
        i += 1;
    }
    let (mut lazy_checks, mut eager_checks) = (Vec::new(), Vec::new());
    let (mut lazy_t, mut eager_t) = (Vec::new(), Vec::new());
    for (k, q) in pts.chunks(2).enumerate() {
        let p = Problem::new(&w, q[0], q[1]);
        for (prm, checks, times) in [
            (Prm::default(), &mut lazy_checks, &mut lazy_t),
            (Prm::eager(), &mut eager_checks, &mut eager_t),
        ] {
            let (plan, n) = prm.solve_counting(&p, Termination::default(), k as u64);
            assert_eq!(plan.status, Status::Exact, "lazy {} query {k}", prm.lazy);
            assert_valid_path(&p, &plan, "prm");
            checks.push(n as f64);
            times.push(plan.time_s * 1e3);
        }
    }
    let med = |v: &[f64]| natmo::arena::median_iqr(v).0;
    eprintln!(
        "prm on ompl_circles, 10 queries: lazy {:.0} edge checks, {:.3} ms median; eager {:.0} checks, {:.3} ms median",
        med(&lazy_checks),
        med(&lazy_t),
        med(&eager_checks),
        med(&eager_t)
    );
    assert!(
        med(&lazy_checks) < med(&eager_checks),
        "lazy {lazy_checks:?} eager {eager_checks:?}"
    );
}
