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
