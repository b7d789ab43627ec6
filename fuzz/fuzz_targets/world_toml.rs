#![no_main]
//! `cargo +nightly fuzz run world_toml`: see natmo::fuzz::world_toml.
libfuzzer_sys::fuzz_target!(|data: &[u8]| natmo::fuzz::world_toml(data));
