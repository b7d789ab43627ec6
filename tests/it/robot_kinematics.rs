//! URDF loading, forward kinematics, Jacobians and dynamics of arms.

use std::path::{Path, PathBuf};

use nalgebra::{DVector, Point3};
use natmo::robot::{self, Arm, LoadOptions};

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/urdf")
        .join(rel)
}

fn opts() -> LoadOptions {
    LoadOptions {
        ignore_ros_package_path: true,
        ..Default::default()
    }
}

fn iiwa() -> Arm {
    robot::load(
        &data("drake/multibody/benchmarks/kuka_iiwa_robot/kuka_iiwa_robot.urdf"),
        &opts(),
    )
    .unwrap()
}

#[test]
fn iiwa_matches_the_motiongenesis_table() {
    let arm = iiwa();
    assert_eq!(arm.n(), 7);
    // No <limit>: lower = upper = 0 read as unbounded.
    assert!(arm.dofs.iter().all(|d| !d.bounded()));
    let g = arm.link_index("iiwa_link_7").unwrap();
    let f = arm.forward(&[0.0; 7]);
    let p = f[g].translation.vector;
    assert!(
        (p - nalgebra::Vector3::new(0.0, 0.0, 1.261)).norm() < 1e-12,
        "{p}"
    );
    assert!(
        (f[g].rotation.to_rotation_matrix().matrix() - nalgebra::Matrix3::identity()).norm()
            < 1e-12
    );

    use std::f64::consts::PI;
    let q = [
        PI / 3.0,
        PI / 6.0,
        PI / 3.0,
        PI / 6.0,
        PI / 3.0,
        PI / 6.0,
        PI / 3.0,
    ];
    let f = arm.forward(&q);
    let p = f[g].translation.vector;
    let want = [0.2970356451892219, 0.1727696964662288, 1.154681973689345];
    for i in 0..3 {
        assert!(
            (p[i] - want[i]).abs() < 1e-12,
            "p[{i}] = {} vs {}",
            p[i],
            want[i]
        );
    }
    let r = f[g].rotation.to_rotation_matrix();
    let want_r = [
        [-0.5939002959880204, 0.8043869080239565, -0.015625],
        [
            -0.8043869080239565,
            -0.5932991120359317,
            0.03094940802395521,
        ],
        [0.015625, 0.03094940802395527, 0.9993988160479114],
    ];
    for i in 0..3 {
        for j in 0..3 {
            assert!((r[(i, j)] - want_r[i][j]).abs() < 1e-12, "R[{i}][{j}]");
        }
    }
    // The spheres-collision model has the same kinematics.
    let mut o = opts();
    o.ee = Some("iiwa_link_7".into());
    let arm2 = robot::load(
        &data("drake_models/iiwa_description/urdf/iiwa14_spheres_collision.urdf"),
        &o,
    )
    .unwrap();
    let p2 = arm2.forward(&q)[arm2.ee].translation.vector;
    assert!((p2 - p).norm() < 1e-12);
}

fn fd_check_jacobian(arm: &Arm, q: &[f64]) {
    let frames = arm.forward(q);
    let off = Point3::new(0.03, -0.02, 0.05);
    let link = arm.ee;
    let point = frames[link] * off;
    let j = arm.jacobian(&frames, link, &point);
    let h = 1e-6;
    for d in 0..arm.n() {
        let mut a = q.to_vec();
        let mut b = q.to_vec();
        a[d] += h;
        b[d] -= h;
        let (fa, fb) = (arm.forward(&a)[link], arm.forward(&b)[link]);
        let dp = ((fa * off) - (fb * off)) / (2.0 * h);
        let dr = (fa.rotation * fb.rotation.inverse()).scaled_axis() / (2.0 * h);
        for r in 0..3 {
            assert!(
                (j[(r, d)] - dp[r]).abs() < 1e-7,
                "linear J[{r}][{d}] {} vs {}",
                j[(r, d)],
                dp[r]
            );
            assert!((j[(r + 3, d)] - dr[r]).abs() < 1e-7, "angular J[{r}][{d}]");
        }
    }
    // The generic (jet) point agrees with FK.
    let chain = arm.chain(link);
    let pg = arm.point_generic::<f64>(q, &chain, [off.x, off.y, off.z]);
    for r in 0..3 {
        assert!((pg[r] - point[r]).abs() < 1e-12);
    }
}

#[test]
fn jacobians_match_finite_differences() {
    let arm = iiwa();
    for s in 0..5 {
        let q: Vec<f64> = (0..7)
            .map(|i| ((i * 7 + s * 3) as f64 * 0.37).sin() * 2.0)
            .collect();
        fd_check_jacobian(&arm, &q);
    }
    let mut o = opts();
    o.ee = Some("panda_link8".into());
    let panda = robot::load(
        &data("drake_models/franka_description/urdf/panda_arm.urdf"),
        &o,
    )
    .unwrap();
    fd_check_jacobian(&panda, &[0.1, -0.7, 0.2, -2.0, 0.3, 1.5, 0.7]);
}

const PRISMATIC_MIMIC: &str = r#"<robot name="pm">
  <link name="base"/>
  <link name="a"><inertial><origin xyz="0.1 0 0.2"/><mass value="2"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.15"/></inertial></link>
  <link name="b"><inertial><origin xyz="0 0.1 0"/><mass value="1"/><inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <link name="c"><inertial><origin xyz="0.2 0 0"/><mass value="0.5"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <link name="d"><inertial><origin xyz="0 0 0.1"/><mass value="0.3"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="j2" type="prismatic"><parent link="a"/><child link="b"/><origin xyz="0.3 0 0.1" rpy="0.3 0.2 0.1"/><axis xyz="1 0 0"/><limit lower="-0.5" upper="0.5" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0 0.2 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 1 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="j4" type="revolute"><parent link="c"/><child link="d"/><origin xyz="0.2 0 0"/><axis xyz="0 0 1"/><mimic joint="j3" multiplier="-0.5" offset="0.1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
</robot>"#;

fn pm() -> Arm {
    robot::parse(
        PRISMATIC_MIMIC,
        Path::new("pm.urdf"),
        Path::new("."),
        &opts(),
    )
    .unwrap()
}

#[test]
fn mimic_and_prismatic_joints() {
    let arm = pm();
    assert_eq!(arm.n(), 3, "j4 mimics j3");
    assert_eq!(arm.links[arm.ee].name, "d");
    fd_check_jacobian(&arm, &[0.3, 0.2, -0.4]);
    // Mimic: θ4 = −0.5 q3 + 0.1.
    let d = arm.link_index("d").unwrap();
    assert_eq!(
        arm.links[d].drive,
        robot::Drive::Mimic {
            dof: 2,
            multiplier: -0.5,
            offset: 0.1
        }
    );
}

fn arms_for_dynamics() -> Vec<(Arm, Vec<f64>)> {
    let mut o = opts();
    o.ee = Some("panda_link8".into());
    let panda = robot::load(
        &data("drake_models/franka_description/urdf/panda_arm.urdf"),
        &o,
    )
    .unwrap();
    vec![
        (iiwa(), vec![0.4, -0.3, 1.1, -1.2, 0.5, 0.8, -0.6]),
        (panda, vec![0.1, -0.7, 0.2, -2.0, 0.3, 1.5, 0.7]),
        (pm(), vec![0.3, 0.2, -0.4]),
        (
            robot::load(
                &data("drake/multibody/benchmarks/acrobot/double_pendulum.urdf"),
                &opts(),
            )
            .unwrap(),
            vec![0.7, -1.3],
        ),
    ]
}

#[test]
fn mass_matrix_is_spd_and_gives_the_kinetic_energy() {
    for (arm, q) in arms_for_dynamics() {
        let m = arm.mass_matrix(&q);
        let n = arm.n();
        assert!((&m - m.transpose()).norm() < 1e-12 * m.norm());
        let eig = m.clone().symmetric_eigen().eigenvalues;
        assert!(eig.min() > 0.0, "{}: eigenvalues {eig}", arm.name);
        let qd: Vec<f64> = (0..n).map(|i| (i as f64 * 1.3 + 0.2).cos()).collect();
        let v = DVector::from_column_slice(&qd);
        let t = 0.5 * (v.transpose() * &m * &v)[(0, 0)];
        let t2 = arm.kinetic_energy(&q, &qd);
        assert!(
            (t - t2).abs() < 1e-12 * t.abs().max(1.0),
            "{}: {t} vs {t2}",
            arm.name
        );
        // RNEA with q̈ = e_i and no velocity or gravity gives column i of M.
        for i in 0..n {
            let mut e = vec![0.0; n];
            e[i] = 1.0;
            let col = arm.inverse_dynamics(&q, &vec![0.0; n], &e, [0.0; 3]);
            assert!((col - m.column(i)).norm() < 1e-10 * m.norm());
        }
    }
}

#[test]
fn gravity_is_the_gradient_of_the_potential_and_bias_matches_the_lagrangian() {
    for (arm, q) in arms_for_dynamics() {
        let n = arm.n();
        let g = arm.gravity(&q);
        let h = 1e-6;
        let qd: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7 + 0.4).sin()).collect();
        let c = arm.bias(&q, &qd);
        for i in 0..n {
            let mut a = q.clone();
            let mut b = q.clone();
            a[i] += h;
            b[i] -= h;
            let dv = (arm.potential_energy(&a) - arm.potential_energy(&b)) / (2.0 * h);
            assert!(
                (g[i] - dv).abs() < 1e-6 * (1.0 + dv.abs()),
                "{}: g[{i}] {} vs dV {dv}",
                arm.name,
                g[i]
            );
        }
        // Lagrange: c = Ṁ q̇ − ∂T/∂q, from finite differences of M along q̇.
        let v = DVector::from_column_slice(&qd);
        let mut mdot = nalgebra::DMatrix::zeros(n, n);
        let mut dtdq = DVector::zeros(n);
        for i in 0..n {
            let mut a = q.clone();
            let mut b = q.clone();
            a[i] += h;
            b[i] -= h;
            let dm = (arm.mass_matrix(&a) - arm.mass_matrix(&b)) / (2.0 * h);
            mdot += &dm * qd[i];
            dtdq[i] = 0.5 * (v.transpose() * &dm * &v)[(0, 0)];
        }
        let want = mdot * &v - dtdq;
        assert!(
            (&c - &want).norm() < 1e-5 * (1.0 + want.norm()),
            "{}: bias {c} vs {want}",
            arm.name
        );
    }
}
