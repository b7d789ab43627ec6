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
