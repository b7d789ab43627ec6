//! natmo: navigation functions from D. E. Koditschek's natural motion control.
pub mod cli;
pub mod geometry;
pub mod linalg;
pub mod nav;
pub mod scalar;
pub mod service;
pub mod sim;
pub mod world;
