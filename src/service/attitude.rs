//! `natmo/satellite/{satellite}` and `natmo/attitude/{satellite}`: the satellite's parameters,
//! and the paper's attitude-tracking torque (`docs/interface.md`; the law and its request
//! format are [`crate::attitude::feedback`]).

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::{ServiceError, from_value};
use crate::attitude::{Satellite, attitude_feedback};

/// A `natmo/attitude/{satellite}` request, for clients that build it in Rust. Exactly one of
/// `R` and `quat` is given. `reference` is one of the objects of
/// [`crate::attitude::feedback`] (`{"kind": "constant" | "spin" | "sample" | "sinusoid", ...}`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AttitudeRequest {
    /// The attitude, rows (body to world).
    #[serde(rename = "R", default, skip_serializing_if = "Option::is_none")]
    pub r: Option<[[f64; 3]; 3]>,
    /// The attitude as a unit quaternion `[w, x, y, z]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quat: Option<[f64; 4]>,
    /// Body angular velocity, rad/s.
    pub omega: [f64; 3],
    /// Time, s (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t: Option<f64>,
    /// The reference (default: constant identity).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<Value>,
}

/// A `natmo/attitude/{satellite}` reply.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AttitudeReply {
    /// Body torque, N·m.
    pub torque: [f64; 3],
    /// `φ_T(E)`.
    pub phi: f64,
    /// The attitude error `E = DᵀR`, rows.
    #[serde(rename = "E")]
    pub e_mat: [[f64; 3]; 3],
    /// The rate error `e = ω − Eᵀd`, rad/s.
    pub e: [f64; 3],
    /// `½ eᵀMe + k_p φ_T(E)`, J.
    pub energy: f64,
}

/// A `natmo/satellite/{satellite}` reply.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SatelliteReply {
    /// The satellite's name.
    pub name: String,
    /// `M`, kg·m², rows.
    pub inertia: [[f64; 3]; 3],
    /// `P` of the modified trace, rows.
    pub potential: [[f64; 3]; 3],
    /// `K₂`, N·m·s/rad, rows.
    pub damping: [[f64; 3]; 3],
    /// `k_p`, N·m.
    pub stiffness: f64,
    /// Warp gain of the synergistic family.
    pub warp: f64,
}

/// The `natmo/satellite/{satellite}` reply.
pub fn satellite(sat: &Satellite) -> SatelliteReply {
    let rows = crate::so3::rows;
    SatelliteReply {
        name: sat.name.clone(),
        inertia: rows(&sat.inertia),
        potential: rows(&sat.potential_matrix),
        damping: rows(&sat.damping),
        stiffness: sat.stiffness,
        warp: sat.warp,
    }
}

/// Answer a `natmo/attitude/{satellite}` request given as JSON (every error is a
/// `bad_request` naming the field).
pub fn attitude(sat: &Satellite, request: &Value) -> Result<AttitudeReply, ServiceError> {
    let v = attitude_feedback(sat, request).map_err(|e| ServiceError::bad(e.to_string()))?;
    from_value(v, "attitude reply")
        .map_err(|e| ServiceError::internal(format!("satellite \"{}\": {}", sat.name, e.error)))
}
