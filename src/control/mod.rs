//! Feedback laws: the paper's attitude tracking law on SO(3) and the baselines it is
//! compared with.
//!
//! - [`attitude`]: references `D(t)`, error coordinates `(E, e)`, the feed-forward that makes
//!   the error obey the closed loop (2) exactly, and [`TrackingLaw`] (the modified trace).
//! - [`baselines`]: every controller of `natmo attitude census|compare` behind one
//!   [`Controller`] type.
//! - [`synergistic`]: the warped modified-trace family behind the `hybrid` controller.

pub mod attitude;
pub mod baselines;
pub mod synergistic;

pub use attitude::{Feedback, Reference, ReferenceSample, Sinusoid, TrackingLaw};
pub use baselines::{Controller, ControllerName, Memory};
pub use synergistic::SynergisticFamily;
