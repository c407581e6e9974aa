//! Real arms' description files (crates/robot/tests/data/urdf, with their licences) against
//! Pinocchio's truth tables (tests/data/pinocchio, from bench/pinocchio/truth.sh): RNEA, the
//! mass matrix and ABA, for the full trees (the Panda's fingers included) and for a locked
//! model, to 1e-9 relative.

use std::path::PathBuf;

use nalgebra::{DMatrix, Vector3};
use neuromotor_robot::*;
use serde_json::Value;

fn data(p: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(p)
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

/// Largest difference relative to the truth's scale.
fn rel(ours: &[f64], truth: &[f64]) -> f64 {
    let scale = truth.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    ours.iter().zip(truth).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / scale
}

fn check(table: &str) {
    let t: Value = serde_json::from_str(
        &std::fs::read_to_string(data(&format!("pinocchio/{table}.json"))).unwrap(),
    )
    .unwrap();
    let lock: Vec<(String, f64)> = t["lock"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p[0].as_str().unwrap().to_string(), p[1].as_f64().unwrap()))
        .collect();
    let file = data(&format!("urdf/{}", t["file"].as_str().unwrap()));
    let opt = UrdfOptions { lock, ..UrdfOptions::default() };
    let (chain, _) = load_urdf_with_notes(&file, &opt).unwrap();
    let names: Vec<&str> =
        t["joints"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert_eq!(chain.dof(), names.len(), "{table}: joints");
    // Pinocchio's joint k is our joint of[k].
    let of: Vec<usize> = names
        .iter()
        .map(|n| chain.joints().iter().position(|j| j.name == *n).unwrap_or_else(|| panic!("{n}")))
        .collect();
    let n = chain.dof();
    let ours = |v: &[f64]| {
        let mut o = vec![0.0; n];
        for (k, &i) in of.iter().enumerate() {
            o[i] = v[k];
        }
        o
    };
    let theirs = |v: &[f64]| of.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let g = Vector3::new(0.0, 0.0, -9.81);
    let mut ws = Workspace::new(&chain);
    let (mut tau, mut acc, mut m) = (vec![0.0; n], vec![0.0; n], DMatrix::zeros(n, n));
    let mut worst = [0.0f64; 3];
    for s in t["states"].as_array().unwrap() {
        let (q, qd, qdd, tin) = (
            ours(&floats(&s["q"])),
            ours(&floats(&s["qd"])),
            ours(&floats(&s["qdd"])),
            ours(&floats(&s["tau_in"])),
        );
        rnea(&chain, &mut ws, &q, &qd, &qdd, &g, &mut tau).unwrap();
        worst[0] = worst[0].max(rel(&theirs(&tau), &floats(&s["rnea"])));
        mass_matrix(&chain, &mut ws, &q, &mut m).unwrap();
        let mt = floats(&s["mass"]);
        let mm: Vec<f64> = (0..n * n).map(|e| m[(of[e / n], of[e % n])]).collect();
        worst[1] = worst[1].max(rel(&mm, &mt));
        aba(&chain, &mut ws, &q, &qd, &tin, &g, &mut acc).unwrap();
        worst[2] = worst[2].max(rel(&theirs(&acc), &floats(&s["aba"])));
    }
    eprintln!(
        "{table}: rnea / M / aba relative errors {:.1e} {:.1e} {:.1e}",
        worst[0], worst[1], worst[2]
    );
    assert!(worst.iter().all(|w| *w < 1e-9), "{table}: rnea / M / aba relative errors {worst:?}");
}

#[test]
fn panda_with_its_hand_equals_pinocchio() {
    check("panda");
}

#[test]
fn panda_with_locked_fingers_equals_pinocchio_s_reduced_model() {
    check("panda_locked");
}

#[test]
fn ur5_with_gripper_equals_pinocchio() {
    check("ur5_gripper");
}

#[test]
fn ur5e_with_a_robotiq_2f85_gripper_equals_pinocchio() {
    check("ur5e_robotiq_2f85");
}

#[test]
fn ur5e_with_the_robotiq_gripper_locked_equals_pinocchio_s_reduced_model() {
    check("ur5e_robotiq_2f85_locked");
}

#[test]
fn kinova_equals_pinocchio() {
    check("kinova");
}

#[test]
fn xarm7_equals_pinocchio() {
    check("xarm7");
}

#[test]
fn z1_equals_pinocchio() {
    check("z1");
}

#[test]
fn the_panda_s_fingers_and_tcp_are_frames_with_their_own_jacobians() {
    let (chain, notes) =
        load_urdf_with_notes(data("urdf/panda.urdf"), &UrdfOptions::default()).unwrap();
    assert_eq!(chain.dof(), 9);
    assert!(notes
        .iter()
        .any(|n| matches!(n, UrdfNote::Mimic { joint, .. } if joint == "panda_finger_joint2")));
    assert!(notes.iter().any(|n| matches!(n, UrdfNote::Ignored { meshes, .. } if *meshes > 0)));
    let n = chain.dof();
    let mut ws = Workspace::new(&chain);
    let q: Vec<f64> = (0..n).map(|i| 0.1 + 0.05 * i as f64).collect();
    let f1 = chain.joints().iter().position(|j| j.name == "panda_finger_joint1").unwrap();
    let f2 = chain.joints().iter().position(|j| j.name == "panda_finger_joint2").unwrap();
    for (frame, other) in
        [("panda_leftfinger", f2), ("panda_rightfinger", f1), ("panda_hand_tcp", f1)]
    {
        let mut jac = DMatrix::zeros(6, n);
        frame_jacobian(&chain, &mut ws, &q, frame, &mut jac).unwrap();
        // Linear rows against central differences of the frame's position.
        let h = 1e-6;
        for c in 0..n {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[c] += h;
            qm[c] -= h;
            let dp = (frame_pose(&chain, &mut ws, &qp, frame).unwrap().translation.vector
                - frame_pose(&chain, &mut ws, &qm, frame).unwrap().translation.vector)
                / (2.0 * h);
            for r in 0..3 {
                assert!((jac[(r, c)] - dp[r]).abs() < 1e-6, "{frame} J[{r},{c}]");
            }
        }
        // The other finger's joint does not move this frame.
        assert!(jac.column(other).iter().all(|v| *v == 0.0), "{frame}");
    }
    let e = frame_pose(&chain, &mut ws, &q, "nope").unwrap_err().to_string();
    assert!(e.contains("no link or frame named 'nope'"), "{e}");
}

#[test]
fn a_tip_before_the_gripper_keeps_its_mass_and_says_where_it_went() {
    // The user's case of old: the tip at the gripper's base dropped its ~1 kg of fingers
    // silently. Now they are locked at zero and lumped, and gravity torques at rest equal the
    // full tree's with the gripper at zero.
    let file = data("urdf/ur5e_robotiq_2f85.urdf");
    let full = load_urdf(&file).unwrap();
    let tip = UrdfOptions { tip: Some("gripper_base_link".into()), ..UrdfOptions::default() };
    let (arm, notes) = load_urdf_with_notes(&file, &tip).unwrap();
    assert_eq!((full.dof(), arm.dof()), (12, 6));
    let locked: Vec<&UrdfNote> =
        notes.iter().filter(|n| matches!(n, UrdfNote::Locked { .. })).collect();
    assert_eq!(locked.len(), 6, "{notes:?}");
    let lumped: f64 = locked
        .iter()
        .map(|n| if let UrdfNote::Locked { mass, .. } = n { *mass } else { 0.0 })
        .sum();
    let total = |c: &Chain| c.links().iter().map(|l| l.mass).sum::<f64>();
    assert!((total(&arm) - total(&full)).abs() < 1e-12 && lumped > 0.1, "lumped {lumped} kg");
    // Asked to, the tip leaves the gripper out instead, saying how much it left.
    let drop = UrdfOptions { drop_branches: true, ..tip.clone() };
    let (bare, notes) = load_urdf_with_notes(&file, &drop).unwrap();
    let left: f64 = notes
        .iter()
        .map(|n| if let UrdfNote::Dropped { mass, .. } = n { *mass } else { 0.0 })
        .sum();
    assert!(
        (total(&bare) + left - total(&full)).abs() < 1e-9,
        "{} + {left} vs {}",
        total(&bare),
        total(&full)
    );
    let g = Vector3::new(0.0, 0.0, -9.81);
    let q: Vec<f64> = (0..12).map(|i| if i < 6 { 0.3 * i as f64 - 0.7 } else { 0.0 }).collect();
    let (mut tf, mut ta) = (vec![0.0; 12], vec![0.0; 6]);
    gravity_torque(&full, &mut Workspace::new(&full), &q, &g, &mut tf).unwrap();
    gravity_torque(&arm, &mut Workspace::new(&arm), &q[..6], &g, &mut ta).unwrap();
    for i in 0..6 {
        assert!(
            (tf[i] - ta[i]).abs() < 1e-10 * (1.0 + tf[i].abs()),
            "joint {i}: {} vs {}",
            tf[i],
            ta[i]
        );
    }
}
