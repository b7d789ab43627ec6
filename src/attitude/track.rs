//! `natmo attitude run`: one closed-loop run of a satellite, with its trajectory, under a
//! controller that answers `natmo/attitude/{satellite}` requests — in process
//! ([`LocalAttitude`], the service's own handler) or from a service over the bus
//! (`natmo::bus::RemoteAttitude`). The plant is integrated here either way (RKMK4 on SO(3)),
//! so both give the same trajectory.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::Satellite;
use super::run::Start;
use crate::service::attitude::{AttitudeReply, AttitudeRequest, attitude};
use crate::sim::rigid_body::{BodyState, rkmk4_step};
use crate::so3::{Mat3, Vec3, angle, quat_to_rotation, rows};

/// A controller answering `natmo/attitude/{satellite}` requests.
pub trait AttitudeFeedback: Sync {
    /// The reply to `req`; `Err` when it cannot answer (the run stops with that error).
    fn feedback(&self, req: &AttitudeRequest) -> Result<AttitudeReply, String>;
}

/// The service's handler, in process.
pub struct LocalAttitude<'a> {
    /// The satellite.
    pub satellite: &'a Satellite,
}

impl AttitudeFeedback for LocalAttitude<'_> {
    fn feedback(&self, req: &AttitudeRequest) -> Result<AttitudeReply, String> {
        let v = serde_json::to_value(req).map_err(|e| e.to_string())?;
        attitude(self.satellite, &v).map_err(|e| e.error)
    }
}

/// One sample of a run, after each step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrackSample {
    /// Time, s.
    pub t: f64,
    /// Attitude, rows.
    #[serde(rename = "R")]
    pub r: [[f64; 3]; 3],
    /// Body rate, rad/s.
    pub omega: [f64; 3],
    /// The torque applied over the step that ends here (its first stage), N·m.
    pub torque: [f64; 3],
    /// `φ_T(E)` at the start of that step.
    pub phi: f64,
    /// The error angle of `E` at the start of that step, rad.
    pub error_angle: f64,
    /// The attitude error `E = DᵀR` at the start of that step, rows.
    #[serde(rename = "E")]
    pub e_mat: [[f64; 3]; 3],
}

/// A run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Track {
    /// The satellite.
    pub satellite: String,
    /// The start.
    pub start: Start,
    /// Step, s.
    pub dt: f64,
    /// One sample per step.
    pub samples: Vec<TrackSample>,
    /// Why it stopped early, if it did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

/// Integrate `duration` s at step `dt` from `start`, asking `fb` for the torque at every
/// stage with `reference` (a request's `reference` object; `None` is the identity).
pub fn track(
    sat: &Satellite,
    fb: &dyn AttitudeFeedback,
    reference: Option<&Value>,
    start: &Start,
    dt: f64,
    duration: f64,
) -> Track {
    let mut s = BodyState {
        attitude: quat_to_rotation(&start.quat),
        rate: Vec3::from(start.omega),
    };
    let mut t = 0.0;
    let mut samples = Vec::new();
    let mut failure: Option<String> = None;
    let n = (duration / dt).ceil() as usize;
    for _ in 0..n {
        let mut first: Option<AttitudeReply> = None;
        let next = rkmk4_step(&sat.body, &s, t, dt, |tt, st| {
            if failure.is_some() {
                return Vec3::zeros();
            }
            let req = AttitudeRequest {
                r: Some(rows(&st.attitude)),
                omega: [st.rate.x, st.rate.y, st.rate.z],
                t: Some(tt),
                reference: reference.cloned(),
                ..Default::default()
            };
            match fb.feedback(&req) {
                Ok(rep) => {
                    let u = Vec3::from(rep.torque);
                    first.get_or_insert(rep);
                    u
                }
                Err(e) => {
                    failure = Some(e);
                    Vec3::zeros()
                }
            }
        });
        if failure.is_some() {
            break;
        }
        s = next;
        t += dt;
        let rep = first.expect("a step asks for at least one torque");
        let e = Mat3::from_fn(|i, j| rep.e_mat[i][j]);
        samples.push(TrackSample {
            t,
            r: rows(&s.attitude),
            omega: [s.rate.x, s.rate.y, s.rate.z],
            torque: rep.torque,
            phi: rep.phi,
            error_angle: angle(&e),
            e_mat: rep.e_mat,
        });
    }
    Track {
        satellite: sat.name.clone(),
        start: *start,
        dt,
        samples,
        failure,
    }
}
