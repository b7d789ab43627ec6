#![no_main]
//! `cargo +nightly fuzz run satellite_toml`: see natmo::fuzz::satellite_toml.
libfuzzer_sys::fuzz_target!(|data: &[u8]| natmo::fuzz::satellite_toml(data));
