//! Fuzz target: [`tbn_fuzz::normal_map`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| tbn_fuzz::normal_map(data));
