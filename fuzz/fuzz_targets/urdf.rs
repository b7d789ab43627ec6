#![no_main]
//! `cargo +nightly fuzz run urdf`: see natmo::fuzz::urdf.
libfuzzer_sys::fuzz_target!(|data: &[u8]| natmo::fuzz::urdf(data));
