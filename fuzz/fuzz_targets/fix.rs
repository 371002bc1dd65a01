//! Fuzz target: [`tbn_fuzz::fix`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| tbn_fuzz::fix(data));
