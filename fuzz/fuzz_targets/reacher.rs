#![no_main]
//! cargo-fuzz target: `neuromotor_fuzzkit::reacher` (see that crate for what it checks).
libfuzzer_sys::fuzz_target!(|data: &[u8]| neuromotor_fuzzkit::reacher(data));
