//! `natmo/satellite/{satellite}` and `natmo/attitude/{satellite}`: the satellite's parameters,
//! and the paper's attitude-tracking torque (`docs/interface.md`; the law and its request
//! format are [`crate::attitude::feedback`]).

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::{ServiceError, from_value};
use crate::attitude::{Satellite, attitude_feedback};

pub use crate::attitude::feedback::{AttitudeReply, AttitudeRequest};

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
    let v = attitude_feedback(sat, request)?;
    from_value(v, "attitude reply")
        .map_err(|e| ServiceError::internal(format!("satellite \"{}\": {}", sat.name, e.error)))
}
