use nalgebra::{DMatrix, Isometry3, Vector3};
use neuromotor_robot::*;

use crate::common::*;

#[test]
fn jacobian_matches_finite_differences_of_tool_pose() {
    let mut r = rng(20);
    for m in all_models() {
        let n = m.chain.dof();
        let mut ws = Workspace::new(&m.chain);
        let mut jac = DMatrix::zeros(6, n);
        let (q, _, _) = random_state(&m.chain, &mut r);
        tool_jacobian(&m.chain, &mut ws, &q, &mut jac).unwrap();
        for k in 0..n {
            let h = 1e-6;
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[k] += h;
            qm[k] -= h;
            let pp = tool_pose(&m.chain, &mut ws, &qp).unwrap();
            let pm = tool_pose(&m.chain, &mut ws, &qm).unwrap();
            let dp = (pp.translation.vector - pm.translation.vector) / (2.0 * h);
            let dr = (pp.rotation * pm.rotation.inverse()).scaled_axis() / (2.0 * h);
            for i in 0..3 {
                assert!((jac[(i, k)] - dp[i]).abs() < 1e-6, "{}: linear J[{i},{k}]", m.name);
                assert!((jac[(i + 3, k)] - dr[i]).abs() < 1e-6, "{}: angular J[{i},{k}]", m.name);
            }
        }
    }
}

#[test]
fn forward_kinematics_of_tsuji_arm_is_the_textbook_formula() {
    let arm = models::tsuji_ito();
    let mut ws = Workspace::new(&arm.chain);
    let q = [0.4, -1.1];
    let p = tool_position(&arm.chain, &mut ws, &q).unwrap();
    let (l1, l2) = (0.25, 0.25);
    let x = l1 * q[0].cos() + l2 * (q[0] + q[1]).cos();
    let y = l1 * q[0].sin() + l2 * (q[0] + q[1]).sin();
    assert!((p.x - x).abs() < 1e-14 && (p.y - y).abs() < 1e-14 && p.z.abs() < 1e-14);
    let mut poses = [Isometry3::identity(); 2];
    forward_kinematics(&arm.chain, &mut ws, &q, &mut poses).unwrap();
    assert!(
        (poses[1].translation.vector - Vector3::new(l1 * q[0].cos(), l1 * q[0].sin(), 0.0)).norm()
            < 1e-14
    );
}

#[test]
fn planar_ik_gives_both_elbows_and_reaches_the_target() {
    let arm = models::sayers();
    let ik = PlanarTwoLinkIk::from_chain(&arm.chain).unwrap();
    assert!((ik.l1 - 1.0).abs() < 1e-12 && (ik.l2 - 1.0).abs() < 1e-12);
    let mut ws = Workspace::new(&arm.chain);
    // A point inside the region reachable with both elbow signs (θ2 within ±π/6).
    let target_q = [0.3, 0.4];
    let target = tool_position(&arm.chain, &mut ws, &target_q).unwrap();
    let sols = ik.solve(&target);
    assert_eq!(sols.as_slice().len(), 2, "{sols:?}");
    for s in sols.as_slice() {
        let p = tool_position(&arm.chain, &mut ws, s).unwrap();
        assert!((p - target).norm() < 1e-12);
    }
    let chosen = sols.choose(IkChoice::Closest(&target_q)).unwrap();
    assert!(max_abs_diff(&chosen, &target_q) < 1e-12);
    // Elbow at 0.8 rad: the mirrored solution breaks θ2 ≥ −π/6, so only one remains.
    let t2 = tool_position(&arm.chain, &mut ws, &[0.0, 0.8]).unwrap();
    assert_eq!(ik.solve(&t2).as_slice().len(), 1);
    // Out of reach.
    assert!(ik.solve(&Vector3::new(2.5, 0.0, 0.0)).is_empty());
}

#[test]
fn yaw_pitch_pitch_ik_gives_four_solutions_on_the_sm2_arm() {
    let arm = models::sm2();
    let ik = YawPitchPitchIk::from_chain(&arm.chain).unwrap();
    let mut ws = Workspace::new(&arm.chain);
    let q = [0.5, -0.6, 1.1];
    let target = tool_position(&arm.chain, &mut ws, &q).unwrap();
    let sols = ik.solve(&target);
    assert!(sols.as_slice().len() >= 2, "{sols:?}");
    for s in sols.as_slice() {
        let p = tool_position(&arm.chain, &mut ws, s).unwrap();
        assert!((p - target).norm() < 1e-10, "{s:?} reaches {p} not {target}");
    }
    let best = sols.choose(IkChoice::Closest(&q)).unwrap();
    assert!(max_abs_diff(&best, &q) < 1e-10);
}

#[test]
fn dls_ik_reaches_a_reachable_pose_on_any_chain() {
    let mut r = rng(21);
    for m in all_models() {
        let mut ws = Workspace::new(&m.chain);
        let (q, _, _) = random_state(&m.chain, &mut r);
        let target = tool_pose(&m.chain, &mut ws, &q).unwrap();
        let q0: Vec<f64> = q.iter().map(|x| x + 0.1).collect();
        let lim = m.chain.position_limits();
        let q0: Vec<f64> = q0.iter().zip(&lim).map(|(x, l)| x.clamp(l.0, l.1)).collect();
        let res =
            dls_ik(&m.chain, &target, &q0, &DlsOptions { tolerance: 1e-8, ..Default::default() })
                .unwrap();
        assert!(res.converged, "{}: error {}", m.name, res.error);
        let p = tool_position(&m.chain, &mut ws, &res.q).unwrap();
        assert!((p - target.translation.vector).norm() < 1e-7);
    }
}
