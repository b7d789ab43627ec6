//! Controllers that ask a service: the plant is integrated here, the control comes over the
//! bus at every stage of every step. Each is the remote twin of an in-process controller
//! ([`NaturalMotion`](crate::sim::point_mass::NaturalMotion),
//! [`NaturalMotionArm`](crate::sim::arm::NaturalMotionArm),
//! [`LocalAttitude`](crate::attitude::track::LocalAttitude)); since the service computes the
//! same expression and JSON carries `f64` exactly, the trajectories agree to the last bit.

use super::{Client, ClientError};
use crate::attitude::track::AttitudeFeedback;
use crate::control::point::{PointControl, PointFeedback};
use crate::service::ErrorKind;
use crate::service::arm::ArmRequest;
use crate::service::attitude::{AttitudeReply, AttitudeRequest};
use crate::service::nav::NavRequest;
use crate::sim::arm::ArmController;

/// `natmo/nav/{world}` as a [`PointFeedback`]. A `q` the service finds outside free space is
/// a rejected stage (as in process); any other error stops the run.
pub struct RemoteNav<'a> {
    /// The client.
    pub client: &'a Client,
    /// The world's name on the bus.
    pub world: String,
    /// Gain overrides (default: the service's tuned gains).
    pub kp: Option<f64>,
    /// Gain overrides.
    pub kd: Option<f64>,
}

impl<const D: usize> PointFeedback<D> for RemoteNav<'_> {
    fn feedback(&self, q: &[f64; D], dq: &[f64; D]) -> Result<Option<PointControl<D>>, String> {
        let req = NavRequest {
            q: q.to_vec(),
            dq: Some(dq.to_vec()),
            kp: self.kp,
            kd: self.kd,
            ..Default::default()
        };
        match self.client.nav(&self.world, &req) {
            Ok(r) if r.u.len() == D => Ok(Some(PointControl {
                u: std::array::from_fn(|i| r.u[i]),
                phi: r.phi,
            })),
            Ok(r) => Err(format!(
                "the service sent {} controls for {D} coordinates",
                r.u.len()
            )),
            Err(ClientError::Service(e))
                if e.kind == ErrorKind::BadRequest && e.error.contains("is not in free space") =>
            {
                Ok(None)
            }
            Err(e) => Err(e.to_string()),
        }
    }
}

/// `natmo/arm/{robot}` as an [`ArmController`]: the Hooke target and gravity compensation
/// of the request.
pub struct RemoteArm<'a> {
    /// The client.
    pub client: &'a Client,
    /// The robot's name on the bus.
    pub robot: String,
    /// The Hooke target, m.
    pub target: [f64; 3],
    /// Ask for the gravity torque too.
    pub gravity: bool,
    /// Gain overrides.
    pub kp: Option<f64>,
    /// Gain overrides.
    pub kd: Option<f64>,
}

impl ArmController for RemoteArm<'_> {
    fn torque(&self, q: &[f64], dq: &[f64]) -> Result<Vec<f64>, String> {
        let req = ArmRequest {
            q: q.to_vec(),
            dq: Some(dq.to_vec()),
            target: Some(self.target),
            kp: self.kp,
            kd: self.kd,
            gravity: Some(self.gravity),
            ..Default::default()
        };
        self.client
            .arm(&self.robot, &req)
            .map(|r| r.tau)
            .map_err(|e| e.to_string())
    }
}

/// `natmo/attitude/{satellite}` as an [`AttitudeFeedback`].
pub struct RemoteAttitude<'a> {
    /// The client.
    pub client: &'a Client,
    /// The satellite's name on the bus.
    pub satellite: String,
}

impl AttitudeFeedback for RemoteAttitude<'_> {
    fn feedback(&self, req: &AttitudeRequest) -> Result<AttitudeReply, String> {
        self.client
            .attitude(&self.satellite, req)
            .map_err(|e| e.to_string())
    }
}
