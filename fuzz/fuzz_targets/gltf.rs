//! Fuzz target: [`tbn_fuzz::gltf`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| tbn_fuzz::gltf(data));
