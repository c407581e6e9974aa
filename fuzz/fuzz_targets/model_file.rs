#![no_main]
//! cargo-fuzz target: `neuromotor_fuzzkit::model_file` (invdyn's model file reader).
libfuzzer_sys::fuzz_target!(|data: &[u8]| neuromotor_fuzzkit::model_file(data));
