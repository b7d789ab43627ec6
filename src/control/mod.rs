//! Feedback laws, shared by the simulators and the service: natural motion of a point mass
//! and of an arm, the laws under actuation limits, the paper's attitude tracking law on SO(3)
//! and the baselines it is compared with.
//!
//! - [`point`]: `u = −K_p∇φ − K_d q̇` and the [`PointFeedback`] interface.
//! - [`limited`]: the point-mass laws under `|u| ≤ a_max`, `|q̇| ≤ v_max`.
//! - [`arm`]: `τ = −K_p∇φ̂ − K_d q̇ (+ g)`, its gain rule and [`ArmController`].
//! - [`attitude`]: references `D(t)`, error coordinates `(E, e)`, the feed-forward that makes
//!   the error obey the closed loop (2) exactly, and [`TrackingLaw`] (the modified trace).
//! - [`baselines`]: every controller of `natmo attitude census|compare` behind one
//!   [`Controller`] type.
//! - [`synergistic`]: the warped modified-trace family behind the `hybrid` controller.

pub mod arm;
pub mod attitude;
pub mod baselines;
pub mod limited;
pub mod point;
pub mod synergistic;

pub use arm::{ArmController, ArmGains, NaturalMotionArm, natural_motion_torque};
pub use attitude::{Feedback, Reference, ReferenceSample, Sinusoid, TrackingLaw};
pub use baselines::{Controller, ControllerName, Memory};
pub use point::{NaturalMotion, PointControl, PointFeedback, natural_motion};
pub use synergistic::SynergisticFamily;

use limited::Law;

/// Why a feedback law gives no control: a law asked the wrong way, an unknown law's name, or
/// a controller of a higher layer that could not answer (a service over the bus).
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    /// [`Law::parse`]: no law of that name.
    #[error(
        "unknown law \"{0}\" (laws: {laws})",
        laws = Law::ALL.map(Law::name).join(", ")
    )]
    UnknownLaw(String),
    /// The governor law asked as a [`PointFeedback`]: it carries state, so it runs on its own.
    #[error(
        "the governor law carries a reference point: run it with \
         natmo::sim::governor::Governor::run"
    )]
    Stateful,
    /// A controller of a higher layer failed (`natmo::bus::RemoteNav`, `RemoteArm`: the
    /// service's error, or a reply that does not fit): its error, as it is.
    #[error(transparent)]
    Remote(Box<dyn std::error::Error + Send + Sync>),
}
