//! Feedback-error learning on MuJoCo's plant (feature `mujoco`; `eval "$(scripts/mujoco-setup.sh)"`
//! first): the same protocol on both plants agrees, and the `mujoco` experiment runs.

#![cfg(feature = "mujoco")]
use neuromotor_experiments::learn::{learn, LearnArm, LearnConfig, PlantKind};
use neuromotor_experiments::{find, Context, NoProgress, Scale};

#[test]
fn learning_on_mujoco_matches_learning_on_ours() {
    let arm = LearnArm::builtin("seven-dof").unwrap();
    let cfg =
        |plant| LearnConfig { plant, train_seconds: 300.0, test_moves: 6, ..Default::default() };
    let ours = learn(&arm, &cfg(PlantKind::Ours)).unwrap();
    let mj = learn(&arm, &cfg(PlantKind::Mujoco)).unwrap();
    eprintln!(
        "seven-dof, 300 s: ours {:.1} %, MuJoCo {:.1} %",
        ours.improvement_percent, mj.improvement_percent
    );
    // Without Coulomb friction (the one modelling difference) the two plants are one model:
    // PID alone tracks alike on both.
    for (a, b) in ours.pid_rms.iter().zip(&mj.pid_rms) {
        assert!((a / b - 1.0).abs() < 0.02, "PID: ours {a}, MuJoCo {b}");
    }
    assert!(mj.diverged.is_none());
    assert!(mj.improvement_percent > 30.0, "{mj:?}");
    assert!((ours.improvement_percent - mj.improvement_percent).abs() < 10.0);
}

#[test]
fn the_mujoco_experiment_cross_checks_the_dynamics() {
    let e = find("mujoco").expect("registered with the feature");
    let ctx = Context { scale: Scale::Smoke, ..Context::new(&NoProgress, 3) };
    let out = (e.run)(&ctx).unwrap();
    let rne = out.results["rne"].as_array().unwrap();
    assert_eq!(rne.len(), 3);
    for c in rne {
        assert!(c["max_relative"].as_f64().unwrap() < 1e-12, "{c}");
    }
    assert_eq!(out.results["runs"].as_array().unwrap().len(), 6);
    // The same seed gives the same numbers (all but the wall-clock times).
    let again = (e.run)(&ctx).unwrap();
    assert_eq!(timeless(out.results), timeless(again.results));
}

fn timeless(mut v: serde_json::Value) -> serde_json::Value {
    for r in v["runs"].as_array_mut().unwrap() {
        r.as_object_mut().unwrap().remove("wall_seconds");
    }
    v
}
