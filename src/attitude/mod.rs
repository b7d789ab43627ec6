//! Satellite attitude: satellite files, closed-loop runs, the census and the published
//! comparisons behind `natmo attitude`, and the bus's `natmo/attitude/{satellite}` feedback.
//!
//! The math lives elsewhere: [`crate::so3`] (the group), [`crate::nav::so3`] (the modified
//! trace `φ_T`), [`crate::control`] (the tracking law and the baselines) and
//! [`crate::sim::rigid_body`] (Euler's equations and the RKMK4 integrator).

pub mod census;
pub mod compare;
pub mod feedback;
pub mod parse;
pub mod run;
pub mod satellite;
pub mod track;

pub use census::{CensusOptions, CensusReport, census};
pub use feedback::{FeedbackError, attitude_feedback};
pub use run::{EndState, RunOptions, RunReport, Start, run};
pub use satellite::{Satellite, SatelliteError, load, resolve};

use crate::control::synergistic::FamilyError;

/// Why an attitude run or controller cannot go on: the `hybrid` controller without its
/// family, or a request-answering controller that could not answer.
#[derive(Debug, thiserror::Error)]
pub enum AttitudeError {
    /// [`Satellite::check_controller`]: the satellite's potential admits no synergistic
    /// family at the default warp, so `hybrid` would run the plain modified trace.
    #[error(
        "satellite \"{satellite}\": hybrid is unavailable: its potential admits no synergistic \
         warped family at the default warp ({family}); set `warp` or leave hybrid out"
    )]
    HybridUnavailable {
        /// The satellite.
        satellite: String,
        /// Why the family cannot be built.
        family: FamilyError,
    },
    /// The request could not be put into JSON for the in-process handler.
    #[error("{0}")]
    Request(String),
    /// The in-process handler refused the request.
    #[error(transparent)]
    Feedback(#[from] FeedbackError),
    /// The handler's reply is not an attitude reply.
    #[error("satellite \"{satellite}\": attitude reply: {error}")]
    Reply {
        /// The satellite.
        satellite: String,
        /// serde's reason.
        error: String,
    },
    /// A controller of a higher layer failed (`natmo::bus::RemoteAttitude`: the service's
    /// error, or no answer): its error, as it is.
    #[error(transparent)]
    Remote(Box<dyn std::error::Error + Send + Sync>),
}
