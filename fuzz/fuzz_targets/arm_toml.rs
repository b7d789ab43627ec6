#![no_main]
//! `cargo +nightly fuzz run arm_toml`: see natmo::fuzz::arm_toml.
libfuzzer_sys::fuzz_target!(|data: &[u8]| natmo::fuzz::arm_toml(data));
