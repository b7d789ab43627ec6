#![no_main]
//! `cargo +nightly fuzz run mesh`: see natmo::fuzz::mesh.
libfuzzer_sys::fuzz_target!(|data: &[u8]| natmo::fuzz::mesh(data));
