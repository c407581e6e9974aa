//! Real arms' description files (crates/robot/tests/data/urdf, with their licences): frames,
//! Jacobians and tips of the trees with grippers. Their RNEA, mass matrix and ABA against
//! Pinocchio's truth tables (tests/data/pinocchio, from bench/pinocchio/truth.sh) are compared
//! by the `dynamics` experiment (`neuromotor_experiments::dynamics::real_arms`) and held to
//! 1e-9 relative by its test.

use std::path::PathBuf;

use nalgebra::{DMatrix, Vector3};
use neuromotor_robot::*;

fn data(p: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(p)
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
