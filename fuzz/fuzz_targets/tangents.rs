//! Fuzz target: [`tbn_fuzz::tangents`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| tbn_fuzz::tangents(data));
