//! Fuzz target: [`tbn_fuzz::obj`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| tbn_fuzz::obj(data));
