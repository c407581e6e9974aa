//! The CLI's own input parsers as entry points that take arbitrary bytes, for the cargo-fuzz
//! targets of `fuzz/` (the library parsers' entry points are in `neuromotor-fuzzkit`): the
//! option values (`--obstacle`, `--coulomb`, vectors, sizes, locks, arms, experiments…) and the
//! states CSV of `dynamics` (the model file of `fit` / `predict` is invdyn's, fuzzed there).
//! Each returns whatever the input is; a panic is a finding.

use std::path::Path;

use crate::{commands, values};

fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(&data[..data.len().min(64 * 1024)]).ok()
}

/// Every option value parser on every line of the input.
pub fn option_values(data: &[u8]) {
    let Some(t) = text(data) else { return };
    for s in t.lines().take(64) {
        let _ = (values::vec3(s), values::pair(s), values::positive(s), values::fraction(s));
        let _ = (values::count(s), values::lock(s), values::size(s), values::experiment(s));
        let _ = (values::obstacle(s), values::coulomb(s), values::length_scale(s), values::arm(s));
    }
}

/// The states CSV reader of `dynamics` (rows of 3 n or 2 n + n columns); accepted rows must
/// be finite and of an allowed width.
pub fn states_csv(data: &[u8]) {
    let data = &data[..data.len().min(64 * 1024)];
    if let Ok(rows) = commands::dynamics::read_rows_from(data, Path::new("fuzz.csv"), &[3, 6, 9]) {
        for r in rows {
            assert!(matches!(r.len(), 3 | 6 | 9) && r.iter().all(|v| v.is_finite()), "{r:?}");
        }
    }
}

/// Seed inputs of the option and states targets.
pub fn seeds() -> Vec<(&'static str, Vec<Vec<u8>>)> {
    vec![
        (
            "cli_options",
            vec![b"circle:1.1,1.0,0.2\nbox:0.2,1.0,0.5,1.3\n0,0,-9.81\n20x20\ntanh:0.01\nsign\nauto\n3.5\n0.7\nsm2\nsayers\nall\njoint1=0.3\n".to_vec()],
        ),
        ("cli_states", vec![b"q0,q1,q2\n0.1,0.2,0.3\n-1,0,1e-3\n".to_vec(), b"a,b,c,d,e,f\n1,2,3,4,5,6\n".to_vec()]),
    ]
}
