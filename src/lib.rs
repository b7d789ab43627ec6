//! natmo: navigation functions from D. E. Koditschek's natural motion control.
// Numerical kernels index several arrays in lockstep; `for i in 0..D` reads best there.
#![allow(clippy::needless_range_loop)]
// `!(x > 0.0)` is the NaN-rejecting comparison meant wherever it appears.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
pub mod arena;
pub mod attitude;
#[cfg(feature = "bus")]
pub mod bus;
pub mod certify;
pub mod control;
pub mod cspace;
pub mod fuzz;
pub mod geometry;
pub mod interval;
pub mod linalg;
pub mod nav;
pub mod planner;
pub mod robot;
pub mod scalar;
pub mod service;
pub mod sim;
pub mod so3;
pub mod stats;
pub mod text;
pub mod viz;
pub mod world;

/// The README's Rust examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

/// The Rust examples of `docs/interface.md` (one per Zenoh key and client), compiled as
/// doctests.
#[cfg(doctest)]
#[doc = include_str!("../docs/interface.md")]
pub struct InterfaceDoctests;

/// The Rust example of `docs/arena/README.md` (worlds built in code), compiled and run as a
/// doctest.
#[cfg(doctest)]
#[doc = include_str!("../docs/arena/README.md")]
pub struct ArenaDoctests;
