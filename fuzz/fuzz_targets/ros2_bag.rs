#![no_main]
//! cargo-fuzz target: `neuromotor_fuzzkit::ros2_bag` (see that crate for what it checks).
libfuzzer_sys::fuzz_target!(|data: &[u8]| neuromotor_fuzzkit::ros2_bag(data));
