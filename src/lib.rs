//! natmo: navigation functions from D. E. Koditschek's natural motion control.
pub mod attitude;
pub mod cli;
pub mod control;
pub mod geometry;
pub mod linalg;
pub mod nav;
pub mod scalar;
pub mod service;
pub mod sim;
pub mod so3;
pub mod world;
