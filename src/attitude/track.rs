//! `natmo attitude run`: one closed-loop run of a satellite, with its trajectory, under a
//! controller that answers `natmo/attitude/{satellite}` requests — in process
//! ([`LocalAttitude`], the service's own handler) or from a service over the bus
//! (`natmo::bus::RemoteAttitude`). The plant is integrated here either way (RKMK4 on SO(3)),
//! so both give the same trajectory.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::Satellite;
use super::feedback::{AttitudeReply, AttitudeRequest, attitude_feedback};
use super::run::{AttitudeLaw, Start, integrate};
use crate::sim::rigid_body::BodyState;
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
        let reply = attitude_feedback(self.satellite, &v).map_err(|e| e.to_string())?;
        serde_json::from_value(reply)
            .map_err(|e| format!("satellite \"{}\": attitude reply: {e}", self.satellite.name))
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

/// A request-answering controller as an [`AttitudeLaw`]: each stage is one request; the
/// reply to a step's first stage is kept for its sample.
struct Asking<'a> {
    fb: &'a dyn AttitudeFeedback,
    reference: Option<&'a Value>,
    first: Option<AttitudeReply>,
}

impl AttitudeLaw for Asking<'_> {
    fn begin_step(&mut self, _t: f64, _measured: &Mat3) {
        self.first = None;
    }
    fn torque(&mut self, t: f64, measured: &Mat3, rate: &Vec3) -> Result<Vec3, String> {
        let req = AttitudeRequest {
            r: Some(rows(measured)),
            omega: [rate.x, rate.y, rate.z],
            t: Some(t),
            reference: self.reference.cloned(),
            ..Default::default()
        };
        let rep = self.fb.feedback(&req)?;
        let u = Vec3::from(rep.torque);
        self.first.get_or_insert(rep);
        Ok(u)
    }
}

/// Integrate `duration` s at step `dt` from `start`, asking `fb` for the torque at every
/// stage with `reference` (a request's `reference` object; `None` is the identity): the
/// attitude loop of [`super::run::integrate`], which [`super::run::run`] shares.
pub fn track(
    sat: &Satellite,
    fb: &dyn AttitudeFeedback,
    reference: Option<&Value>,
    start: &Start,
    dt: f64,
    duration: f64,
) -> Track {
    let s = BodyState {
        attitude: quat_to_rotation(&start.quat),
        rate: Vec3::from(start.omega),
    };
    let mut samples = Vec::new();
    let n = (duration / dt).ceil() as usize;
    let mut law = Asking {
        fb,
        reference,
        first: None,
    };
    let (_, _, failure) = integrate(
        sat,
        &mut law,
        s,
        dt,
        n,
        |_| None,
        |law, step| {
            let s = step.state;
            let rep = law
                .first
                .take()
                .expect("a step asks for at least one torque");
            let e = Mat3::from_fn(|i, j| rep.e_mat[i][j]);
            samples.push(TrackSample {
                t: step.t,
                r: rows(&s.attitude),
                omega: [s.rate.x, s.rate.y, s.rate.z],
                torque: rep.torque,
                phi: rep.phi,
                error_angle: angle(&e),
                e_mat: rep.e_mat,
            });
            std::ops::ControlFlow::Continue(())
        },
    );
    Track {
        satellite: sat.name.clone(),
        start: *start,
        dt,
        samples,
        failure,
    }
}
