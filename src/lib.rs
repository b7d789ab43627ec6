//! natmo: navigation functions from D. E. Koditschek's natural motion control.
pub mod geometry;
pub mod linalg;
pub mod nav;
pub mod scalar;
pub mod world;
