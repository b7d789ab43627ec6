//! Arm kinematics and dynamics on the 7-joint KUKA iiwa (`tests/data/urdf`).

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DVector, Matrix6xX, Point3};
use natmo::nav::kinematic::{KinematicNav, Task};
use natmo::robot::{self, LoadOptions};

fn bench(c: &mut Criterion) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/urdf/drake/multibody/benchmarks/kuka_iiwa_robot/kuka_iiwa_robot.urdf");
    let arm = robot::load(&p, &LoadOptions::default()).unwrap();
    let q = [0.4, -0.3, 1.1, -1.2, 0.5, 0.8, -0.6];
    let mut frames = Vec::with_capacity(arm.links.len());
    let mut jac = Matrix6xX::zeros(7);
    c.bench_function("iiwa fk + ee jacobian", |b| {
        b.iter(|| {
            arm.forward_into(black_box(&q), &mut frames);
            let pt = Point3::from(frames[arm.ee].translation.vector);
            arm.jacobian_into(&frames, arm.ee, &pt, &mut jac);
            black_box(jac[(0, 0)])
        })
    });
    c.bench_function("iiwa mass matrix", |b| {
        b.iter(|| black_box(arm.mass_matrix(black_box(&q))))
    });
    c.bench_function("iiwa gravity torques (rnea)", |b| {
        b.iter(|| black_box(arm.gravity(black_box(&q))))
    });
    let nav = KinematicNav::new(
        &arm,
        Task::Hooke {
            target: nalgebra::Vector3::new(0.3, 0.2, 0.9),
        },
    );
    let mut grad = DVector::zeros(7);
    c.bench_function("iiwa phi-hat + gradient", |b| {
        b.iter(|| {
            black_box(
                nav.gradient_with(black_box(&q), &mut frames, &mut jac, &mut grad)
                    .0,
            )
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
