#![no_main]
//! cargo-fuzz target: `neuromotor_cli::inputs::states_csv` (the CLI's own parser).
libfuzzer_sys::fuzz_target!(|data: &[u8]| neuromotor_cli::inputs::states_csv(data));
