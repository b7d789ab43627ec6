//! An arm in Rerun: its links' geometry posed by forward kinematics over time, the target,
//! the end-effector path, and joint angles and torques as time series — an
//! [`ArmObserver`] of the arm simulation.
//!
//! Paths under a root, as for worlds:
//!
//! | path | archetype | timeline |
//! | --- | --- | --- |
//! | `arm/links/{link}` | `Transform3D`; `TransformAxes3D` | `sim_time`, `step`: the link's pose in the base frame; static: its frame's axes |
//! | `arm/links/{link}/geometry/{k}` | `Boxes3D`, `Cylinders3D`, `Capsules3D`, `Ellipsoids3D`, `Mesh3D` | static, in the link frame (visual geometry, else collision) |
//! | `arm/target` | `Points3D` | static |
//! | `arm/reach` | `LineStrips3D` | static: a circle on the floor, of radius the sum of the joint offsets |
//! | `arm/ee` | `Points3D` | `sim_time`, `step` |
//! | `arm/ee_path` | `LineStrips3D` | static, at the end |
//! | `plots/arm/q/{joint}`, `plots/arm/tau/{joint}` | `Scalars` | `sim_time`, `step` |

use std::path::Path;

use nalgebra::Isometry3;

use super::world::entity_name;
use super::{RecordingStream, log, log_static};
use crate::robot::{Arm, CollisionGeom, Geometry};
use crate::sim::arm::{ArmObserver, ArmSample};

fn transform(iso: &Isometry3<f64>) -> rerun::Transform3D {
    let t = iso.translation.vector;
    let q = iso.rotation.quaternion();
    rerun::Transform3D::from_translation_rotation(
        [t.x as f32, t.y as f32, t.z as f32],
        rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]),
    )
}

fn mesh(path: &Path, scale: [f64; 3]) -> Option<rerun::Mesh3D> {
    let bytes = std::fs::read(path).ok()?;
    let scene =
        std::panic::catch_unwind(|| mesh_loader::Loader::default().load_from_slice(&bytes, path))
            .ok()?
            .ok()?;
    let mut v = Vec::new();
    let mut tris = Vec::new();
    for m in &scene.meshes {
        let base = v.len() as u32;
        v.extend(m.vertices.iter().map(|p| {
            [
                p[0] * scale[0] as f32,
                p[1] * scale[1] as f32,
                p[2] * scale[2] as f32,
            ]
        }));
        tris.extend(
            m.faces
                .iter()
                .map(|f| [f[0] + base, f[1] + base, f[2] + base]),
        );
    }
    Some(rerun::Mesh3D::new(v).with_triangle_indices(tris))
}

fn log_geometry(rec: &RecordingStream, path: &str, g: &CollisionGeom) {
    let color = rerun::Color::from_unmultiplied_rgba(200, 160, 90, 255);
    log_static(rec, path, &transform(&g.link_from_geom));
    match &g.geometry {
        Geometry::Cuboid { half_extents: h } => log_static(
            rec,
            path,
            &rerun::Boxes3D::from_half_sizes([[h.x as f32, h.y as f32, h.z as f32]])
                .with_colors([color])
                .with_fill_mode(rerun::components::FillMode::Solid),
        ),
        Geometry::Sphere { radius } => log_static(
            rec,
            path,
            &rerun::Ellipsoids3D::from_radii([*radius as f32])
                .with_colors([color])
                .with_fill_mode(rerun::components::FillMode::Solid),
        ),
        Geometry::Cylinder { radius, length } => log_static(
            rec,
            path,
            &rerun::Cylinders3D::from_lengths_and_radii([*length as f32], [*radius as f32])
                .with_colors([color])
                .with_fill_mode(rerun::components::FillMode::Solid),
        ),
        Geometry::Capsule { radius, length } => log_static(
            rec,
            path,
            &rerun::Capsules3D::from_lengths_and_radii([*length as f32], [*radius as f32])
                .with_translations([[0.0, 0.0, -0.5 * *length as f32]])
                .with_colors([color]),
        ),
        Geometry::Mesh { path: file, scale } => {
            if let Some(m) = mesh(file, [scale.x, scale.y, scale.z]) {
                let albedo = rerun::datatypes::Rgba32::from_unmultiplied_rgba(200, 160, 90, 255);
                log_static(rec, path, &m.with_albedo_factor(albedo));
            }
        }
    }
}

/// Logs an arm's motion (see the module docs).
pub struct ArmLogger<'a> {
    rec: &'a RecordingStream,
    arm: &'a Arm,
    root: String,
    /// Smallest interval between logged samples, s of simulated time.
    pub every_s: f64,
    last: f64,
    ee_path: Vec<[f32; 3]>,
}

impl<'a> ArmLogger<'a> {
    /// Log the arm's geometry (static) and the target under `root` (`""`, or `"rr/"` in a
    /// recording of several arms); then observe its runs.
    pub fn new(
        rec: &'a RecordingStream,
        root: &str,
        arm: &'a Arm,
        target: Option<[f64; 3]>,
    ) -> Self {
        log_static(
            rec,
            &format!("{root}arm"),
            &rerun::ViewCoordinates::RIGHT_HAND_Z_UP(),
        );
        for l in &arm.links {
            let geom = if l.visual.is_empty() {
                &l.collision
            } else {
                &l.visual
            };
            for (k, g) in geom.iter().enumerate() {
                log_geometry(
                    rec,
                    &format!("{root}arm/links/{}/geometry/{k}", entity_name(&l.name)),
                    g,
                );
            }
        }
        // A faint circle on the floor of radius the chain's reach (the sum of the joint offsets
        // from the base): a scale for the eye, and the viewer frames the whole workspace.
        let reach = arm
            .links
            .iter()
            .enumerate()
            .map(|(i, _)| {
                let (mut r, mut k) = (0.0, Some(i));
                while let Some(j) = k {
                    r += arm.links[j].parent_from_joint.translation.vector.norm();
                    k = arm.links[j].parent;
                }
                r
            })
            .fold(0.0f64, f64::max)
            .max(0.1) as f32;
        let circle: Vec<[f32; 3]> = (0..=96)
            .map(|k| {
                let a = k as f32 * std::f32::consts::TAU / 96.0;
                [reach * a.cos(), reach * a.sin(), 0.0]
            })
            .collect();
        log_static(
            rec,
            &format!("{root}arm/reach"),
            &rerun::LineStrips3D::new([circle])
                .with_colors([rerun::Color::from_unmultiplied_rgba(120, 120, 120, 140)])
                .with_radii([rerun::Radius::new_ui_points(1.0)]),
        );
        // Link frames: short axes at every link's origin (x red, y green, z blue).
        for l in &arm.links {
            log_static(
                rec,
                &format!("{root}arm/links/{}", entity_name(&l.name)),
                &rerun::TransformAxes3D::new(0.06 * reach),
            );
        }
        if let Some(t) = target {
            log_static(
                rec,
                &format!("{root}arm/target"),
                &rerun::Points3D::new([[t[0] as f32, t[1] as f32, t[2] as f32]])
                    .with_radii([0.02])
                    .with_colors([rerun::Color::from_rgb(20, 60, 230)])
                    .with_labels(["target"]),
            );
        }
        for d in &arm.dofs {
            let n = entity_name(&d.name);
            log_static(
                rec,
                &format!("{root}plots/arm/q/{n}"),
                &rerun::SeriesLines::new().with_names([format!("{} (rad or m)", d.name)]),
            );
            log_static(
                rec,
                &format!("{root}plots/arm/tau/{n}"),
                &rerun::SeriesLines::new().with_names([format!("τ {} (N·m or N)", d.name)]),
            );
        }
        ArmLogger {
            rec,
            arm,
            root: root.to_string(),
            every_s: 0.02,
            last: f64::NEG_INFINITY,
            ee_path: Vec::new(),
        }
    }

    /// Log the end-effector path, statically (call once the run is over).
    pub fn finish(self) {
        log_static(
            self.rec,
            &format!("{}arm/ee_path", self.root),
            &rerun::LineStrips3D::new([self.ee_path])
                .with_colors([rerun::Color::from_rgb(30, 150, 60)]),
        );
    }
}

impl ArmObserver for ArmLogger<'_> {
    fn observe(&mut self, s: &ArmSample<'_>) {
        let frames = self.arm.forward(s.q);
        let ee = frames[self.arm.ee].translation.vector;
        let p = [ee.x as f32, ee.y as f32, ee.z as f32];
        self.ee_path.push(p);
        if s.t - self.last < self.every_s {
            return;
        }
        self.last = s.t;
        let (rec, root) = (self.rec, &self.root);
        rec.set_duration_secs("sim_time", s.t);
        rec.set_time_sequence("step", s.step as i64);
        for (l, f) in self.arm.links.iter().zip(&frames) {
            log(
                rec,
                &format!("{root}arm/links/{}", entity_name(&l.name)),
                &transform(f),
            );
        }
        log(
            rec,
            &format!("{root}arm/ee"),
            &rerun::Points3D::new([p])
                .with_radii([0.012])
                .with_colors([rerun::Color::from_rgb(30, 150, 60)]),
        );
        for (i, d) in self.arm.dofs.iter().enumerate() {
            let n = entity_name(&d.name);
            log(
                rec,
                &format!("{root}plots/arm/q/{n}"),
                &rerun::Scalars::single(s.q[i]),
            );
            if let Some(t) = s.tau.get(i) {
                log(
                    rec,
                    &format!("{root}plots/arm/tau/{n}"),
                    &rerun::Scalars::single(*t),
                );
            }
        }
    }
}
