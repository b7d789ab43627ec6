//! Pictures of worlds and their navigation functions.

pub mod svg;
