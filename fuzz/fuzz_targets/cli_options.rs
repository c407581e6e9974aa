#![no_main]
//! cargo-fuzz target: `neuromotor_cli::inputs::option_values` (the CLI's own parser).
libfuzzer_sys::fuzz_target!(|data: &[u8]| neuromotor_cli::inputs::option_values(data));
