//! A satellite in Rerun: its body and the reference as boxes with axes, φ_T, the error angle,
//! the torque and the drift `‖RᵀR − I‖` as time series; and a census as points in the
//! axis-angle ball.
//!
//! Paths under a root, as for worlds:
//!
//! | path | archetype | timeline |
//! | --- | --- | --- |
//! | `satellite/body`, `satellite/reference` | `Transform3D` + `Boxes3D` + `Arrows3D` (its axes) | `sim_time`, `step` |
//! | `plots/satellite/phi`, `error_deg`, `torque/{x,y,z}`, `drift` | `Scalars` | `sim_time`, `step` |
//! | `census/{controller}/starts` | `Points3D` | static: each start's axis-angle vector `θ·a` (in the ball of radius π), coloured by where it ended; an unwound run is drawn larger |

use super::{RecordingStream, log, log_static};
use crate::attitude::track::Track;
use crate::so3::{Mat3, log as so3_log, quat_to_rotation, rotation_to_quat};

fn quat(r: &Mat3) -> rerun::Quaternion {
    let [w, x, y, z] = rotation_to_quat(r);
    rerun::Quaternion::from_wxyz([w as f32, x as f32, y as f32, z as f32])
}

fn body(rec: &RecordingStream, path: &str, half: [f32; 3], color: rerun::Color) {
    log_static(
        rec,
        path,
        &rerun::Boxes3D::from_half_sizes([half]).with_colors([color]),
    );
    log_static(
        rec,
        &format!("{path}/axes"),
        &rerun::Arrows3D::from_vectors([
            [1.5f32 * half[0], 0.0, 0.0],
            [0.0, 1.5 * half[1], 0.0],
            [0.0, 0.0, 1.5 * half[2]],
        ])
        .with_colors([
            rerun::Color::from_rgb(220, 40, 40),
            rerun::Color::from_rgb(40, 180, 40),
            rerun::Color::from_rgb(40, 80, 230),
        ]),
    );
}

/// Log one run (`natmo attitude run`) under `root` (as for worlds).
pub fn log_track(rec: &RecordingStream, root: &str, track: &Track, inertia: &Mat3) {
    log_static(
        rec,
        &format!("{root}satellite"),
        &rerun::ViewCoordinates::RIGHT_HAND_Z_UP(),
    );
    // A box of the body's inertia ellipsoid proportions.
    let e = inertia.symmetric_eigen().eigenvalues;
    let (a, b, c) = (e[0].max(1e-9), e[1].max(1e-9), e[2].max(1e-9));
    let s = |x: f64, y: f64, z: f64| ((y + z - x).max(1e-9)).sqrt();
    let m = s(a, b, c).max(s(b, c, a)).max(s(c, a, b));
    let half = [
        (0.5 * s(a, b, c) / m) as f32,
        (0.5 * s(b, c, a) / m) as f32,
        (0.5 * s(c, a, b) / m) as f32,
    ];
    body(
        rec,
        &format!("{root}satellite/body"),
        half,
        rerun::Color::from_rgb(200, 160, 90),
    );
    body(
        rec,
        &format!("{root}satellite/reference"),
        half.map(|h| h * 1.05),
        rerun::Color::from_unmultiplied_rgba(60, 110, 200, 90),
    );
    for (k, n) in [
        ("phi", "φ_T(E)"),
        ("error_deg", "error angle (°)"),
        ("torque/x", "torque x (N·m)"),
        ("torque/y", "torque y (N·m)"),
        ("torque/z", "torque z (N·m)"),
        ("drift", "‖R^T R − I‖"),
    ] {
        log_static(
            rec,
            &format!("{root}plots/satellite/{k}"),
            &rerun::SeriesLines::new().with_names([n]),
        );
    }
    let mut r_prev = quat_to_rotation(&track.start.quat);
    for (i, smp) in track.samples.iter().enumerate() {
        // The sample's torque, φ and error belong to the start of its step.
        let t0 = smp.t - track.dt;
        rec.set_duration_secs("sim_time", t0.max(0.0));
        rec.set_time_sequence("step", i as i64);
        let e = Mat3::from_fn(|a, b| smp.e_mat[a][b]);
        let d = r_prev * e.transpose();
        let tr = |r: &Mat3| rerun::Transform3D::from_rotation(quat(r));
        log(rec, &format!("{root}satellite/body"), &tr(&r_prev));
        log(rec, &format!("{root}satellite/reference"), &tr(&d));
        let plot = |k: &str, v: f64| {
            log(
                rec,
                &format!("{root}plots/satellite/{k}"),
                &rerun::Scalars::single(v),
            )
        };
        plot("phi", smp.phi);
        plot("error_deg", smp.error_angle.to_degrees());
        for (k, v) in ["x", "y", "z"].iter().zip(smp.torque) {
            plot(&format!("torque/{k}"), v);
        }
        plot(
            "drift",
            (r_prev.transpose() * r_prev - Mat3::identity()).norm(),
        );
        r_prev = Mat3::from_fn(|a, b| smp.r[a][b]);
    }
}

/// The end states of a census, as colours.
pub fn end_color(ended_at: &str) -> rerun::Color {
    match ended_at {
        "identity" => rerun::Color::from_rgb(40, 170, 80),
        "unsettled" => rerun::Color::from_rgb(150, 150, 150),
        "half_turn" => rerun::Color::from_rgb(140, 60, 200),
        _ => rerun::Color::from_rgb(210, 40, 40),
    }
}

/// Log a census's starts in the axis-angle ball: `(start quaternion, ended_at, unwound)` per
/// run of `controller`.
pub fn log_census(rec: &RecordingStream, controller: &str, runs: &[([f64; 4], &str, bool)]) {
    log_static(rec, "census", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP());
    let pts: Vec<[f32; 3]> = runs
        .iter()
        .map(|(q, _, _)| {
            let v = so3_log(&quat_to_rotation(q));
            [v.x as f32, v.y as f32, v.z as f32]
        })
        .collect();
    log_static(
        rec,
        &format!("census/{controller}/starts"),
        &rerun::Points3D::new(pts)
            .with_colors(runs.iter().map(|(_, e, _)| end_color(e)))
            .with_radii(
                runs.iter()
                    .map(|(_, _, u)| if *u { 0.06f32 } else { 0.025 }),
            )
            .with_labels(runs.iter().map(|(_, e, u)| {
                if *u {
                    format!("{e}, unwound")
                } else {
                    e.to_string()
                }
            })),
    );
    // The ball of radius π (rotations by at most a half turn).
    let circle = |f: &dyn Fn(f64) -> [f32; 3]| -> Vec<[f32; 3]> {
        (0..=96)
            .map(|k| f(std::f64::consts::TAU * k as f64 / 96.0))
            .collect()
    };
    let pi = std::f64::consts::PI;
    log_static(
        rec,
        "census/ball",
        &rerun::LineStrips3D::new([
            circle(&|a| [(pi * a.cos()) as f32, (pi * a.sin()) as f32, 0.0]),
            circle(&|a| [(pi * a.cos()) as f32, 0.0, (pi * a.sin()) as f32]),
            circle(&|a| [0.0, (pi * a.cos()) as f32, (pi * a.sin()) as f32]),
        ])
        .with_colors([rerun::Color::from_rgb(120, 120, 120)]),
    );
}
