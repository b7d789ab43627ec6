//! Every bundled world: certified by `natmo check`'s tuner, and the natural-motion loop
//! brings the point robot to the goal from 200 random free starts with no contact with the
//! true shapes (clearance measured at every step and half-step); at most one run per world may
//! stop short where the integrator cannot resolve the field, never by contact.

use std::path::Path;

use natmo::nav::NavigationFunction;
use natmo::sim::{SimOptions, random_free_starts, simulate};
use natmo::world::{AnyWorld, World};

fn run_world<const D: usize>(w: &World<D>) {
    let t = crate::common::tuned(w);
    assert!(
        t.certified(),
        "{}: not certified: {:?}",
        w.name,
        t.first_violation()
    );
    let starts = random_free_starts(w, &t.nav, t.region.lo, t.region.hi, 200, 42, 1e-3);
    assert_eq!(
        starts.len(),
        200,
        "{}: could not draw 200 free starts",
        w.name
    );
    let o = SimOptions {
        kp: t.kp,
        kd: t.kd,
        record: false,
        ..SimOptions::default()
    };
    let clearance = |q: &[f64; D]| w.clearance(q).0;
    use rayon::prelude::*;
    let runs: Vec<_> = starts
        .par_iter()
        .map(|s| simulate(&t.nav, &clearance, s, &o))
        .collect();
    let mut failures = Vec::new();
    let mut stopped = Vec::new();
    for r in &runs {
        // A run whose integration stopped short without contact (its step fell below the
        // smallest: a start with a large potential energy K_p·φ(q₀), which compact switches
        // give starts close to an obstacle, meeting at tens of m/s a layer where φ rises to 1
        // faster than double precision resolves; docs/theory.md, "Compact switches") is
        // counted apart, and may happen once in 200.
        if !r.reached && !r.collided && r.stopped.is_some() {
            stopped.push(format!(
                "start {:?}: {}",
                r.start,
                r.stopped.as_deref().unwrap_or("")
            ));
            continue;
        }
        if !r.reached || r.collided {
            failures.push(format!(
                "start {:?}: reached {} collided {} time {:.1} s final distance {:.2e} min clearance {:.2e}{}",
                r.start,
                r.reached,
                r.collided,
                r.time_s,
                r.final_distance,
                r.min_clearance,
                r.stopped
                    .as_ref()
                    .map(|s| format!(": {s}"))
                    .unwrap_or_default()
            ));
        }
        assert!(
            r.max_energy_ratio < 1.0,
            "{}: energy reached the boundary value",
            w.name
        );
    }
    assert!(
        stopped.len() <= 1,
        "{}: {} of 200 runs stopped short:\n{}",
        w.name,
        stopped.len(),
        stopped.join("\n")
    );
    if !stopped.is_empty() {
        eprintln!("{}: {}", w.name, stopped.join("\n"));
    }
    assert!(
        failures.is_empty(),
        "{} ({} form, k = {}): {} of 200 failed:\n{}",
        w.name,
        t.nav.form().name(),
        t.nav.k(),
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn every_bundled_world_reaches_the_goal_from_200_starts() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 5, "expected the five bundled worlds");
    for f in files {
        match natmo::world::load(&f).unwrap_or_else(|e| panic!("{e}")) {
            AnyWorld::D2(w) => run_world(&w),
            AnyWorld::D3(w) => run_world(&w),
        }
    }
}
