#![no_main]
//! `cargo +nightly fuzz run payload`: see natmo::fuzz::payload.
libfuzzer_sys::fuzz_target!(|data: &[u8]| natmo::fuzz::payload(data));
