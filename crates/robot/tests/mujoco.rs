//! MuJoCo against our dynamics (feature `mujoco`; `eval "$(scripts/mujoco-setup.sh)"` first):
//! the same URDF compiled by both — `mj_rne` equal to our RNEA, and the trajectories under the
//! same torques equal over a stated horizon.

use nalgebra::Vector3;
use neuromotor_robot::{
    models, rnea, to_urdf, Chain, MujocoArm, Plant, PlantConfig, RigidArm, Workspace,
};

/// A built-in arm without friction (MuJoCo's dry friction is a constraint, ours a smoothed
/// Coulomb term: compared elsewhere, not here), as URDF, and its chain read back from it.
fn frictionless(name: &str) -> (String, Chain) {
    damped(name, 0.0, 0.0)
}

/// As [`frictionless`], with every joint given `armature` (kg·m², gear ratio 1) and viscous
/// friction `viscous` (N·m·s/rad): what `MujocoArm` sets as MuJoCo's `armature` and `damping`.
fn damped(name: &str, armature: f64, viscous: f64) -> (String, Chain) {
    let m = models::by_name(name).unwrap();
    let mut joints = m.chain.joints().to_vec();
    for j in &mut joints {
        j.friction = Default::default();
        j.friction.viscous = viscous;
        j.flexibility = None;
        j.gear_ratio = 1.0;
        j.rotor_inertia = armature;
    }
    let chain = Chain::new(m.chain.name(), m.chain.base_name(), joints, m.chain.links().to_vec())
        .unwrap()
        .with_tool(*m.chain.tool())
        .unwrap();
    let text = to_urdf(&chain);
    // URDF carries no armature: the chain keeps ours, as `MujocoArm` expects.
    let mut back = neuromotor_robot::parse_urdf(&text, "arm.urdf", &Default::default()).unwrap();
    for (i, j) in chain.joints().iter().enumerate() {
        back.set_joint(i, j.clone()).unwrap();
    }
    (text, back)
}

#[test]
fn mj_rne_equals_our_rnea() {
    for name in ["tsuji-ito", "seven-dof", "reach5"] {
        let (urdf, chain) = frictionless(name);
        let mut mj = MujocoArm::from_urdf(&urdf, chain.clone(), 1e-3).unwrap();
        let n = chain.dof();
        let mut ws = Workspace::new(&chain);
        let g = Vector3::new(0.0, 0.0, -9.81);
        let mut worst: f64 = 0.0;
        for k in 0..20 {
            let s =
                |o: f64| (0..n).map(|i| (0.37 * (k * n + i) as f64 + o).sin()).collect::<Vec<_>>();
            let (q, qd, qdd) = (s(0.0), s(1.0), s(2.0));
            let (mut ours, mut theirs) = (vec![0.0; n], vec![0.0; n]);
            rnea(&chain, &mut ws, &q, &qd, &qdd, &g, &mut ours).unwrap();
            mj.rne(&q, &qd, &qdd, &mut theirs).unwrap();
            for (a, b) in ours.iter().zip(&theirs) {
                worst = worst.max((a - b).abs() / (1.0 + b.abs()));
            }
        }
        eprintln!("{name}: max relative |RNEA − mj_rne| = {worst:.2e}");
        assert!(worst < 1e-9, "{name}: {worst}");
    }
}

#[test]
fn trajectories_under_the_same_torques_agree_over_two_seconds() {
    for (name, armature, viscous) in
        [("tsuji-ito", 0.0, 0.0), ("seven-dof", 0.0, 0.0), ("seven-dof", 0.05, 0.3)]
    {
        let (urdf, chain) = damped(name, armature, viscous);
        let n = chain.dof();
        let mut mj = MujocoArm::from_urdf(&urdf, chain.clone(), 1e-3).unwrap();
        let cfg = PlantConfig {
            gravity: Vector3::new(0.0, 0.0, -9.81),
            max_step: 1e-3,
            ..PlantConfig::default()
        };
        let mut ours = RigidArm::new(chain.clone(), cfg).unwrap();
        // The middle of each joint's range: MuJoCo enforces URDF limits, our rigid plant does not.
        let q0: Vec<f64> = chain
            .position_limits()
            .iter()
            .map(|&(lo, hi)| if lo.is_finite() && hi.is_finite() { 0.5 * (lo + hi) } else { 0.0 })
            .collect();
        ours.reset(&q0, &vec![0.0; n]).unwrap();
        mj.reset(&q0, &vec![0.0; n]).unwrap();
        // Each plant under its own gravity compensation and PD hold toward q0 plus a sinusoid,
        // at 1 kHz (the motion stays inside the joint limits, which MuJoCo enforces as
        // constraints and our rigid plant does not).
        let dt = 1e-3;
        let mut worst: f64 = 0.0;
        let mut ws = Workspace::new(&chain);
        let z = vec![0.0; n];
        let mut torque = |q: &[f64], qd: &[f64], t: f64| -> Vec<f64> {
            let mut g = vec![0.0; n];
            rnea(&chain, &mut ws, q, &z, &z, &Vector3::new(0.0, 0.0, -9.81), &mut g).unwrap();
            (0..n)
                .map(|i| g[i] + 20.0 * (q0[i] - q[i]) - 2.0 * qd[i] + 0.5 * (1.0 + t).sin())
                .collect()
        };
        for k in 0..2000 {
            let t = k as f64 * dt;
            let a = torque(ours.q(), ours.qd(), t);
            let b = torque(mj.q(), mj.qd(), t);
            ours.step(&a, dt).unwrap();
            mj.step(&b, dt).unwrap();
            for (x, y) in ours.q().iter().zip(mj.q()) {
                worst = worst.max((x - y).abs());
            }
        }
        eprintln!(
            "{name} (armature {armature}, viscous {viscous}): max |q_ours − q_mujoco| over 2 s = {worst:.2e} rad"
        );
        assert!(worst < 1e-6, "{name}: {worst}");
        assert!((mj.time() - 2.0).abs() < 1e-9);
    }
}

#[test]
fn a_urdf_mujoco_refuses_or_of_other_joints_is_an_error() {
    let (urdf, chain) = frictionless("tsuji-ito");
    let (_, other) = frictionless("seven-dof");
    let e = MujocoArm::from_urdf(&urdf, other, 1e-3).unwrap_err().to_string();
    assert!(e.contains("the chain has 7 joints"), "{e}");
    let e = MujocoArm::from_urdf("<robot name=\"x\"><link", chain.clone(), 1e-3)
        .unwrap_err()
        .to_string();
    assert!(e.contains("MuJoCo refused"), "{e}");
    let e = MujocoArm::from_urdf(&urdf, chain, 0.0).unwrap_err().to_string();
    assert!(e.contains("max_step"), "{e}");
}
