//! The fuzz targets' entry points under a stable-Rust proptest: arbitrary bytes, and the
//! seeds with random byte edits (flips, insertions, deletions, truncation). The long runs are
//! `fuzz/run.sh` (cargo-fuzz, nightly); this is the short smoke in every test run.

use neuromotor_fuzzkit::{seeds, Target, TARGETS};
use proptest::prelude::*;

/// Edits at relative positions: replace, insert or delete a byte, or cut the input there.
fn mutate(seed: &[u8], edits: &[(f64, u8, u8)]) -> Vec<u8> {
    let mut v = seed.to_vec();
    for &(at, byte, kind) in edits {
        let i = ((at * v.len() as f64) as usize).min(v.len());
        // Mostly byte edits; one edit in eight cuts the input there.
        match kind % 8 {
            0..=2 if i < v.len() => v[i] = byte,
            3 | 4 => v.insert(i, byte),
            5 | 6 if i < v.len() => {
                v.remove(i);
            }
            7 => v.truncate(i),
            _ => {}
        }
    }
    v
}

fn all_seeds() -> &'static [(Target, Vec<Vec<u8>>)] {
    static SEEDS: std::sync::OnceLock<Vec<(Target, Vec<Vec<u8>>)>> = std::sync::OnceLock::new();
    SEEDS.get_or_init(seeds)
}

#[test]
fn every_target_has_seeds_and_accepts_them() {
    for (t, inputs) in all_seeds() {
        assert!(!inputs.is_empty(), "{}: no seeds", t.name);
        for input in inputs {
            (t.run)(input);
        }
    }
    // The seeds are real inputs: the URDF and log seeds parse.
    let urdf = &all_seeds()[0].1[0];
    let text = std::str::from_utf8(urdf).unwrap();
    neuromotor_robot::parse_urdf(text, "seed.urdf", &Default::default()).unwrap();
    assert!(all_seeds()[2].1.len() >= 6, "a model of every kind");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(data in proptest::collection::vec(any::<u8>(), 0..512)) {
        for t in TARGETS {
            (t.run)(&data);
        }
    }

    #[test]
    fn mutated_seeds_never_panic(
        pick in any::<prop::sample::Index>(),
        edits in proptest::collection::vec((0.0..1.0f64, any::<u8>(), any::<u8>()), 1..12),
    ) {
        for (t, inputs) in all_seeds() {
            let seed = pick.get(inputs);
            (t.run)(&mutate(seed, &edits));
        }
    }
}

/// Every input a fuzzer found a crash with (`tests/regressions/TARGET/`), run through its
/// target: each once panicked and must not again.
#[test]
fn fuzzer_findings_stay_fixed() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/regressions");
    let mut n = 0;
    for t in TARGETS {
        let Ok(entries) = std::fs::read_dir(dir.join(t.name)) else { continue };
        for e in entries.flatten() {
            (t.run)(&std::fs::read(e.path()).unwrap());
            n += 1;
        }
    }
    assert!(n >= 1, "the regression inputs are found");
}

/// A bag whose zstd chunk ends before its stated uncompressed size is refused (mcap 0.24's
/// streaming reader spins for ever on it; found by the `ros2_bag` target's mutations).
#[test]
fn a_truncated_mcap_chunk_is_refused_not_spun_on() {
    use neuromotor_ros2::bag::{mcap_states, to_mcap};
    use neuromotor_ros2::msgs::JointState;
    let states: Vec<JointState> = (0..50)
        .map(|k| JointState {
            name: vec!["a".into()],
            position: vec![k as f64],
            velocity: vec![0.0],
            ..Default::default()
        })
        .collect();
    let good = to_mcap(&states, "/joint_states").unwrap();
    let mut out = Vec::new();
    mcap_states(&good, std::path::Path::new("good.mcap"), "/joint_states", &mut out).unwrap();
    assert_eq!(out.len(), 50);
    // Every single-byte change of the file's first 600 bytes returns (an error or the rows).
    for i in 8..good.len().min(600) {
        for b in [0u8, 0xff, good[i].wrapping_add(1)] {
            let mut bad = good.clone();
            bad[i] = b;
            let _ = mcap_states(
                &bad,
                std::path::Path::new("bad.mcap"),
                "/joint_states",
                &mut Vec::new(),
            );
        }
    }
}
