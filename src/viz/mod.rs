//! Pictures of what natmo computes: SVG pictures of planar worlds ([`svg`]) and recordings
//! for the Rerun viewer ([`rr`], behind the `rerun` feature). The math never imports this
//! room.

#[cfg(feature = "rerun")]
pub mod rr;
pub mod svg;
