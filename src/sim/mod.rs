//! Simulation of natural-motion closed loops.

pub mod point_mass;
pub mod rigid_body;

pub use point_mass::{Run, SimOptions, simulate};
