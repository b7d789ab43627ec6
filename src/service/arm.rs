//! `natmo/robot/{robot}` (kinematics and gravity of an arm at a configuration) and
//! `natmo/arm/{robot}` (the natural-motion torque through the kinematics, `docs/interface.md`).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{Limits, ServiceError, check_gain, check_vector};
use crate::nav::kinematic::{KinematicNav, Task};
use crate::robot::Arm;
use crate::robot::config::ArmConfig;
use crate::sim::arm::ArmGains;

/// An arm being served: the loaded URDF and its defaults.
#[derive(Clone, Debug)]
pub struct ArmEntry {
    /// The arm.
    pub arm: Arm,
    /// Default gains (the `.arm.toml`'s, else from the inertia at home).
    pub gains: ArmGains,
    /// The `.arm.toml`, if any.
    pub config: ArmConfig,
}

impl ArmEntry {
    /// An arm with the gains of its config (else [`ArmGains::hooke_default`] at 3 rad/s).
    pub fn new(arm: Arm, config: ArmConfig) -> Self {
        let auto = ArmGains::hooke_default(&arm, 3.0);
        let gains = ArmGains {
            kp: config.kp.unwrap_or(auto.kp),
            kd: config.kd.unwrap_or(auto.kd),
        };
        ArmEntry { arm, gains, config }
    }
}

/// A `natmo/robot/{robot}` request.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotRequest {
    /// The configuration, in the order of `joints` (default zeros).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q: Option<Vec<f64>>,
}

/// A joint of the reply.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointInfo {
    /// The joint's name.
    pub name: String,
    /// `revolute`, `continuous` or `prismatic`.
    #[serde(rename = "type")]
    pub kind: String,
    /// Lower limit (`null` when unbounded).
    pub lower: Option<f64>,
    /// Upper limit (`null` when unbounded).
    pub upper: Option<f64>,
}

/// A link's pose in the base frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinkPose {
    /// Position, m.
    pub xyz: [f64; 3],
    /// Rotation, rows.
    #[serde(rename = "R")]
    pub r: [[f64; 3]; 3],
}

/// A `natmo/robot/{robot}` reply.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotReply {
    /// The robot's URDF name.
    pub robot: String,
    /// The degrees of freedom, in the order of `q`.
    pub joints: Vec<JointInfo>,
    /// Every link's pose at `q`, base frame.
    pub links: BTreeMap<String, LinkPose>,
    /// The end-effector link.
    pub ee: String,
    /// Its origin at `q`, m.
    pub ee_xyz: [f64; 3],
    /// The 6×n Jacobian of the end-effector origin, linear rows first.
    pub jacobian: Vec<Vec<f64>>,
    /// The joint torques that hold `q` still against gravity.
    pub gravity: Vec<f64>,
    /// The default gains of `natmo/arm/{robot}` for this arm (its `.arm.toml`'s, else from
    /// its inertia); absent outside the service.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gains: Option<ArmGains>,
}

fn bound(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// The `natmo/robot/{robot}` reply at `q` (checked).
pub fn robot(e: &ArmEntry, r: &RobotRequest, limits: &Limits) -> Result<RobotReply, ServiceError> {
    let arm = &e.arm;
    let q = r.q.clone().unwrap_or_else(|| vec![0.0; arm.n()]);
    check_vector(&q, "q", Some(arm.n()), limits)?;
    Ok(RobotReply {
        gains: Some(e.gains),
        ..robot_at(arm, &q)
    })
}

/// The `natmo/robot/{robot}` reply at a configuration already checked.
pub fn robot_at(arm: &Arm, q: &[f64]) -> RobotReply {
    let frames = arm.forward(q);
    let mut links = BTreeMap::new();
    for (l, f) in arm.links.iter().zip(&frames) {
        let r = f.rotation.to_rotation_matrix();
        let t = f.translation.vector;
        links.insert(
            l.name.clone(),
            LinkPose {
                xyz: [t.x, t.y, t.z],
                r: std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)])),
            },
        );
    }
    let p = nalgebra::Point3::from(frames[arm.ee].translation.vector);
    let j = arm.jacobian(&frames, arm.ee, &p);
    RobotReply {
        robot: arm.name.clone(),
        joints: arm
            .dofs
            .iter()
            .map(|d| JointInfo {
                name: d.name.clone(),
                kind: d.kind.name().to_string(),
                lower: bound(d.lower),
                upper: bound(d.upper),
            })
            .collect(),
        links,
        ee: arm.links[arm.ee].name.clone(),
        ee_xyz: [p.x, p.y, p.z],
        jacobian: (0..6)
            .map(|r| (0..arm.n()).map(|c| j[(r, c)]).collect())
            .collect(),
        gravity: arm.gravity(q).iter().copied().collect(),
        gains: None,
    }
}

/// A `natmo/arm/{robot}` request.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmRequest {
    /// Joint configuration.
    pub q: Vec<f64>,
    /// Joint velocities (default zero).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dq: Option<Vec<f64>>,
    /// Hooke target in the base frame, m (required unless a world is named).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<[f64; 3]>,
    /// A served workspace world whose navigation function is the task.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub world: Option<String>,
    /// Gain override.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kp: Option<f64>,
    /// Gain override.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kd: Option<f64>,
    /// Add the gravity torque (default `false`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<bool>,
}

/// A `natmo/arm/{robot}` reply.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmReply {
    /// `−kp·∇φ̂ − kd·q̇ (+ gravity)`, N·m (N for prismatic joints).
    pub tau: Vec<f64>,
    /// `φ̂(q) = φ_W(g(q))`.
    pub phi: f64,
    /// `∇φ̂(q)` in joint space.
    pub grad: Vec<f64>,
    /// The end-effector point `g(q)`, m.
    pub ee: [f64; 3],
}

pub use crate::control::arm::natural_motion_torque;

/// Answer a `natmo/arm/{robot}` request; `task` is the resolved world when the request names
/// one (the caller looks it up), else the Hooke target is used.
pub fn arm(
    e: &ArmEntry,
    r: &ArmRequest,
    task: Option<Task>,
    limits: &Limits,
) -> Result<ArmReply, ServiceError> {
    let arm = &e.arm;
    check_vector(&r.q, "q", Some(arm.n()), limits)?;
    let dq = r.dq.clone().unwrap_or_else(|| vec![0.0; arm.n()]);
    check_vector(&dq, "dq", Some(arm.n()), limits)?;
    check_gain(r.kp, "kp")?;
    check_gain(r.kd, "kd")?;
    let task = match (task, r.target) {
        (Some(t), _) => t,
        (None, Some(t)) => {
            check_vector(&t, "target", Some(3), limits)?;
            Task::Hooke { target: t.into() }
        }
        (None, None) => {
            return Err(ServiceError::bad(
                "field \"target\": required (or name a served world in \"world\")",
            ));
        }
    };
    let gains = ArmGains {
        kp: r.kp.unwrap_or(e.gains.kp),
        kd: r.kd.unwrap_or(e.gains.kd),
    };
    let nav = KinematicNav::new(arm, task);
    let ee = arm.ee_position(&r.q);
    if !nav.task.is_free(&ee) {
        return Err(ServiceError::bad(format!(
            "field \"q\": the end effector of \"{}\" at ({:.4}, {:.4}, {:.4}) is not in the free space of world \"{}\"",
            arm.name,
            ee.x,
            ee.y,
            ee.z,
            r.world.as_deref().unwrap_or("?")
        )));
    }
    let (phi, grad, ee) = nav.gradient(&r.q);
    let tau = natural_motion_torque(arm, &grad, &r.q, &dq, gains, r.gravity.unwrap_or(false));
    if !phi.is_finite() {
        return Err(ServiceError::internal(format!(
            "robot \"{}\": navigation function not finite at q = {:?}",
            arm.name, r.q
        )));
    }
    if tau.iter().any(|t| !t.is_finite()) {
        // Finite inputs overflowing together (a velocity or gain of 1e308).
        return Err(ServiceError::bad(format!(
            "field \"dq\": the torque overflows at q = {:?}, dq = {:?} for robot \"{}\" (a velocity or gain too large)",
            r.q, dq, arm.name
        )));
    }
    Ok(ArmReply {
        tau,
        phi,
        grad: grad.iter().copied().collect(),
        ee: [ee.x, ee.y, ee.z],
    })
}
