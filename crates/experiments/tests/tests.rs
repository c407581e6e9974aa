//! Experiment-level tests: reproducibility and the claims the reports make.

use neuromotor_experiments::{dynamics, find, Context, NoProgress, EXPERIMENTS};

#[test]
fn same_seed_same_results() {
    let ctx = Context { progress: &NoProgress, seed: 7 };
    let a = (find("dynamics").unwrap().run)(&ctx).unwrap();
    let b = (find("dynamics").unwrap().run)(&ctx).unwrap();
    assert_eq!(a.results, b.results);
}

#[test]
fn registry_names_are_unique_and_found() {
    for e in EXPERIMENTS {
        assert_eq!(find(e.name).unwrap().name, e.name);
        assert_eq!(EXPERIMENTS.iter().filter(|x| x.name == e.name).count(), 1);
    }
}

#[test]
fn dynamics_report_backs_its_claims() {
    let r = dynamics::run(&Context { progress: &NoProgress, seed: 1 }).unwrap();
    assert!(r.closed_form.max_abs_error < 1e-12);
    for e in r.energy.iter().filter(|e| e.integrator == neuromotor_robot::Integrator::Rk4) {
        assert!(e.max_relative_drift < 1e-6, "{} {}: {}", e.arm, e.plant, e.max_relative_drift);
    }
    for t in &r.round_trips {
        assert!(t.max_aba_rnea_error < 1e-9 && t.max_regressor_error < 1e-9, "{t:?}");
        assert!(t.base_parameters < t.standard_parameters);
    }
    // The SM²-like arm: friction takes more than 30 % of the drive effort on every joint, and
    // its lowest elastic mode lies below 10 Hz (under half the 25 Hz control rate).
    assert!(r.sm2.friction_share.iter().all(|&s| s > 0.3), "{:?}", r.sm2.friction_share);
    assert!(
        r.sm2.modes_stretched_hz[0] < 10.0 && r.sm2.modes_stretched_hz[0] > 1.0,
        "{:?}",
        r.sm2.modes_stretched_hz
    );
}
