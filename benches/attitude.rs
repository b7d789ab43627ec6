//! Attitude speed: one feedback evaluation (the §2.4 law with φ_T), one RKMK4 step of the
//! closed loop, one census run, and a small census.
//!
//! `cargo bench --bench attitude`

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use natmo::attitude::census::{CensusOptions, census};
use natmo::attitude::run::{RunOptions, run};
use natmo::attitude::{Start, resolve};
use natmo::control::{ControllerName, Reference, Sinusoid, TrackingLaw};
use natmo::sim::rigid_body::{BodyState, rkmk4_step};
use natmo::so3::{Vec3, random_rotation};
use rand::SeedableRng;
use rand::rngs::StdRng;

fn benches(c: &mut Criterion) {
    let sat = resolve("mst2011", Path::new("robots")).expect("bundled satellite");
    let law = TrackingLaw {
        inertia: sat.inertia,
        damping: sat.damping,
        stiffness: sat.stiffness,
        potential: sat.potential.clone(),
    };
    let mut rng = StdRng::seed_from_u64(3);
    let states: Vec<_> = (0..256)
        .map(|i| {
            (
                random_rotation(&mut rng),
                Vec3::new(0.1, -0.2, 0.3) * (i as f64 / 256.0),
            )
        })
        .collect();
    let sinus = Reference::Sinusoid(Sinusoid::default());
    let samples: Vec<_> = (0..256).map(|i| sinus.sample(0.1 * i as f64)).collect();

    let mut g = c.benchmark_group("attitude");
    let mut i = 0;
    g.bench_function("feedback_modified_trace", |b| {
        b.iter(|| {
            i = (i + 1) % states.len();
            let (r, w) = &states[i];
            black_box(law.feedback(black_box(r), black_box(w), black_box(&samples[i])))
        })
    });
    for name in ControllerName::ALL {
        let ctrl = sat.controller(name);
        let mem = ctrl.init(&states[0].0, &[1.0, 0.0, 0.0, 0.0]);
        g.bench_function(format!("torque_{}", name.name()), |b| {
            b.iter(|| {
                i = (i + 1) % states.len();
                let (r, w) = &states[i];
                black_box(ctrl.torque(&mem, black_box(r), black_box(w), black_box(&samples[i])))
            })
        });
    }
    let ctrl = sat.controller(ControllerName::ModifiedTrace);
    let mem = ctrl.init(&states[0].0, &[1.0, 0.0, 0.0, 0.0]);
    let reference = Reference::default();
    g.bench_function("rkmk4_step_closed_loop", |b| {
        b.iter(|| {
            i = (i + 1) % states.len();
            let (r, w) = &states[i];
            let s = BodyState {
                attitude: *r,
                rate: *w,
            };
            black_box(rkmk4_step(&sat.body, &s, 0.0, 0.01, |t, st| {
                ctrl.torque(&mem, &st.attitude, &st.rate, &reference.sample(t))
            }))
        })
    });
    let lee = resolve("lee2010", Path::new("robots")).expect("bundled satellite");
    let opts = RunOptions::for_satellite(&lee, 20.0, 0.0);
    let start = Start::from_rotation(&states[5].0, &Vec3::new(0.2, 0.1, -0.3));
    let lee_ctrl = lee.controller(ControllerName::ModifiedTrace);
    g.bench_function("run_lee2010_modified_trace_20s", |b| {
        b.iter(|| black_box(run(&lee, &lee_ctrl, &reference, &start, &opts, 1)))
    });
    g.sample_size(10);
    let o = CensusOptions {
        samples: 200,
        ..CensusOptions::default()
    };
    g.bench_function("census_lee2010_200x6", |b| {
        b.iter(|| black_box(census(&lee, &o, None)))
    });
    g.finish();
}

criterion_group!(attitude, benches);
criterion_main!(attitude);
