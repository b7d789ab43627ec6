//! The JSON replies of `natmo/robot/{robot}` and `natmo/arm/{robot}` (docs/interface.md), as pure
//! functions so that the command line and a bus server produce the same bytes.

use serde::Deserialize;
use serde_json::{Value, json};

use super::Arm;
use crate::nav::kinematic::{KinematicNav, Task};
use crate::sim::arm::ArmGains;

fn bound(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

/// `{"robot", "joints":[{"name","type","lower","upper"}], "links":{"<link>":{"xyz","R"}},
/// "ee", "ee_xyz", "jacobian", "gravity"}` at `q` (checked by the caller): link frames in the
/// base frame, `jacobian` 6×n (linear rows first) of the end-effector link origin, `gravity`
/// the torques that hold `q` still. Unbounded limits are `null`.
pub fn robot_reply(arm: &Arm, q: &[f64]) -> Value {
    let frames = arm.forward(q);
    let mut links = serde_json::Map::new();
    for (l, f) in arm.links.iter().zip(&frames) {
        let r = f.rotation.to_rotation_matrix();
        let rows: Vec<Vec<f64>> = (0..3)
            .map(|i| (0..3).map(|j| r[(i, j)]).collect())
            .collect();
        let t = f.translation.vector;
        links.insert(l.name.clone(), json!({"xyz": [t.x, t.y, t.z], "R": rows}));
    }
    let p = nalgebra::Point3::from(frames[arm.ee].translation.vector);
    let j = arm.jacobian(&frames, arm.ee, &p);
    let jac: Vec<Vec<f64>> = (0..6)
        .map(|r| (0..arm.n()).map(|c| j[(r, c)]).collect())
        .collect();
    let g: Vec<f64> = arm.gravity(q).iter().copied().collect();
    json!({
        "robot": arm.name,
        "joints": arm.dofs.iter().map(|d| json!({
            "name": d.name, "type": d.kind.name(), "lower": bound(d.lower), "upper": bound(d.upper)
        })).collect::<Vec<_>>(),
        "links": links,
        "ee": arm.links[arm.ee].name,
        "ee_xyz": [p.x, p.y, p.z],
        "jacobian": jac,
        "gravity": g,
    })
}

/// A `natmo/arm/{robot}` request.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmRequest {
    /// Joint configuration.
    pub q: Vec<f64>,
    /// Joint velocities (default zero).
    pub dq: Option<Vec<f64>>,
    /// Hooke target in the base frame, m (required unless a world is given).
    pub target: Option<[f64; 3]>,
    /// A workspace world's name (resolved by the caller into a [`Task`]).
    pub world: Option<String>,
    /// Gain overrides.
    pub kp: Option<f64>,
    /// Gain overrides.
    pub kd: Option<f64>,
    /// Add the gravity torque.
    pub gravity: Option<bool>,
}

/// `{"tau", "phi", "grad", "ee"}`: `ee` the end-effector point `g(q)`, `phi = φ_W(g(q))`,
/// `grad` its joint-space gradient, `tau = −kp·grad − kd·dq (+ gravity torque)`. `world` is
/// the task when the request names a world; otherwise the Hooke target is used.
pub fn arm_reply(
    arm: &Arm,
    req: &ArmRequest,
    world: Option<Task>,
    gains: ArmGains,
) -> Result<Value, String> {
    arm.check_q(&req.q, "q")?;
    let dq = req.dq.clone().unwrap_or_else(|| vec![0.0; arm.n()]);
    arm.check_q(&dq, "dq")?;
    let task = match (world, req.target) {
        (Some(t), _) => t,
        (None, Some(t)) if t.iter().all(|v| v.is_finite()) => Task::Hooke { target: t.into() },
        (None, Some(_)) => return Err("target: values must be finite".into()),
        (None, None) => return Err("target: required (or name a world)".into()),
    };
    let kp = req.kp.unwrap_or(gains.kp);
    let kd = req.kd.unwrap_or(gains.kd);
    if !(kp.is_finite() && kp >= 0.0 && kd.is_finite() && kd >= 0.0) {
        return Err("kp, kd: must be finite and >= 0".into());
    }
    let nav = KinematicNav::new(arm, task);
    let ee = arm.ee_position(&req.q);
    if !nav.task.is_free(&ee) {
        return Err(format!(
            "q: the end effector ({:.4}, {:.4}, {:.4}) is not in the world's free space",
            ee.x, ee.y, ee.z
        ));
    }
    let (phi, grad, ee) = nav.gradient(&req.q);
    let mut tau: Vec<f64> = (0..arm.n()).map(|i| -kp * grad[i] - kd * dq[i]).collect();
    if req.gravity.unwrap_or(false) {
        for (t, g) in tau.iter_mut().zip(arm.gravity(&req.q).iter()) {
            *t += g;
        }
    }
    Ok(json!({
        "tau": tau,
        "phi": phi,
        "grad": grad.iter().copied().collect::<Vec<f64>>(),
        "ee": [ee.x, ee.y, ee.z],
    }))
}
