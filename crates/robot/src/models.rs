//! Built-in arms, each exportable to URDF ([`crate::to_urdf`]).
//!
//! | name | what |
//! |---|---|
//! | `tsuji-ito` | Tsuji & Ito's 2-link direct-drive arm in the horizontal plane |
//! | `sm2` | an SM²-like flexible, high-friction 3-DOF arm, gravity compensated |
//! | `sayers` | Sayers' 2-link arm with unit links |
//! | `reach5` | a 5-DOF arm with a 2-DOF wrist for reaching |
//! | `seven-dof` | a 7-DOF arm with Panda-like kinematics (benchmarks) |

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{Isometry3, Matrix3, Vector3};

use crate::chain::{pose, Chain, Flexibility, Friction, Joint, JointKind, Limits, Link};
use crate::error::{Result, RobotError};

/// A built-in arm with the setting it is meant for.
#[derive(Debug, Clone)]
pub struct Model {
    /// Short name (`neuromotor models` lists them).
    pub name: &'static str,
    /// One-line description.
    pub description: &'static str,
    /// The chain.
    pub chain: Chain,
    /// The gravity the arm works under, base coordinates, m/s².
    pub gravity: Vector3<f64>,
}

/// Names of the built-in models.
pub const NAMES: [&str; 5] = ["tsuji-ito", "sm2", "sayers", "reach5", "seven-dof"];

/// All built-in models.
pub fn all() -> Vec<Model> {
    NAMES.iter().map(|n| by_name(n).expect("built-in models are valid")).collect()
}

/// The built-in model called `name`.
pub fn by_name(name: &str) -> Result<Model> {
    match name {
        "tsuji-ito" => Ok(tsuji_ito()),
        "sm2" => Ok(sm2()),
        "sayers" => Ok(sayers()),
        "reach5" => Ok(reach5()),
        "seven-dof" => Ok(seven_dof()),
        _ => Err(RobotError::UnknownModel { name: name.to_string(), known: NAMES.join(", ") }),
    }
}

fn lim(lower: f64, upper: f64, effort: f64, velocity: f64) -> Limits {
    Limits { lower, upper, effort, velocity }
}

fn body(name: &str, mass: f64, com: [f64; 3], diag: [f64; 3]) -> Link {
    Link {
        name: name.into(),
        mass,
        com: Vector3::from(com),
        inertia: Matrix3::from_diagonal(&Vector3::from(diag)),
    }
}

/// Link parameters of the Tsuji–Ito arm (SI units): lengths `l`, centre-of-mass distances `a`,
/// masses `m`, inertias `I` about the centre of mass (about the vertical axis).
pub mod tsuji_ito_params {
    /// Length of link 1 (the paper's 250 mm), m.
    pub const L1: f64 = 0.25;
    /// Length of link 2, m.
    pub const L2: f64 = 0.25;
    /// Mass of link 1 (with the elbow's direct-drive motor), kg.
    pub const M1: f64 = 5.0;
    /// Mass of link 2, kg.
    pub const M2: f64 = 2.0;
    /// Joint-1-to-centre-of-mass distance, m.
    pub const A1: f64 = 0.11;
    /// Joint-2-to-centre-of-mass distance, m.
    pub const A2: f64 = 0.12;
    /// Inertia of link 1 about its centre of mass, kg·m².
    pub const I1: f64 = 0.08;
    /// Inertia of link 2 about its centre of mass, kg·m².
    pub const I2: f64 = 0.02;
    /// `p1 = I1 + I2 + m1 a1² + m2 (l1² + a2²)` = 0.3143 kg·m².
    pub const P1: f64 = I1 + I2 + M1 * A1 * A1 + M2 * (L1 * L1 + A2 * A2);
    /// `p2 = I2 + m2 a2²` = 0.0488 kg·m².
    pub const P2: f64 = I2 + M2 * A2 * A2;
    /// `p3 = m2 l1 a2` = 0.06 kg·m².
    pub const P3: f64 = M2 * L1 * A2;
}

/// Tsuji & Ito's two-joint planar direct-drive arm, moving in the horizontal plane (joint axes
/// vertical, so gravity does no work).
///
/// Parameters ([`tsuji_ito_params`]): l1 = l2 = 0.25 m, m1 = 5 kg, m2 = 2 kg, a1 = 0.11 m,
/// a2 = 0.12 m, I1 = 0.08 kg·m², I2 = 0.02 kg·m², hence **p1 = 0.3143, p2 = 0.0488,
/// p3 = 0.06 kg·m²** in `M = [[p1 + 2p3 cos θ2, p2 + p3 cos θ2], [p2 + p3 cos θ2, p2]]`.
/// Direct drive: no gear, small friction (viscous 0.2 / 0.1 N·m·s/rad, Coulomb 0.3 / 0.2 N·m),
/// which the rigid-body model lacks and the plant adds.
pub fn tsuji_ito() -> Model {
    use tsuji_ito_params::*;
    let mut j1 =
        Joint::revolute("shoulder", Isometry3::identity(), Vector3::z(), lim(-2.6, 2.6, 60.0, 8.0));
    j1.friction = Friction { viscous: 0.2, coulomb: 0.3, stribeck: None };
    let mut j2 = Joint::revolute(
        "elbow",
        pose([L1, 0.0, 0.0], [0.0; 3]),
        Vector3::z(),
        lim(-2.6, 2.6, 20.0, 10.0),
    );
    j2.friction = Friction { viscous: 0.1, coulomb: 0.2, stribeck: None };
    let links = vec![
        body("upper_arm", M1, [A1, 0.0, 0.0], [0.3 * I1, 0.8 * I1, I1]),
        body("forearm", M2, [A2, 0.0, 0.0], [0.3 * I2, 0.8 * I2, I2]),
    ];
    let chain = Chain::new("tsuji-ito", "base", vec![j1, j2], links)
        .and_then(|c| c.with_tool(pose([L2, 0.0, 0.0], [0.0; 3])))
        .expect("valid model");
    Model {
        name: "tsuji-ito",
        description: "Tsuji & Ito's 2-link direct-drive arm, horizontal plane (l1 = 0.25 m)",
        chain,
        gravity: Vector3::new(0.0, 0.0, -9.81),
    }
}

/// An SM²-like 3-DOF arm: joint 0 about the vertical axis, joints 1–2 pitch; light links, a
/// lumped mass for the dorsal joints and gripper at the tip; harmonic drives (100:1, 100:1,
/// 60:1) with heavy friction (Coulomb 1.5–2.5 N·m plus viscous 1–2 N·m·s/rad) and joint elasticity whose lowest
/// modes lie at a few hertz, so only low feedback gains are stable at 25 Hz. Gravity is
/// compensated (the model's gravity is zero), as by the paper's GCII rig.
///
/// The measured friction share and structural modes are printed by `neuromotor reproduce
/// dynamics`.
pub fn sm2() -> Model {
    let mut joints = vec![
        Joint::revolute(
            "j0_yaw",
            pose([0.0, 0.0, 0.2], [0.0; 3]),
            Vector3::z(),
            lim(-PI, PI, 60.0, 1.0),
        ),
        Joint::revolute(
            "j1_pitch",
            pose([0.0, 0.0, 0.1], [0.0; 3]),
            Vector3::y(),
            lim(-2.0, 2.0, 60.0, 1.0),
        ),
        Joint::revolute(
            "j2_pitch",
            pose([0.7, 0.0, 0.0], [0.0; 3]),
            Vector3::y(),
            lim(-2.5, 2.5, 40.0, 1.2),
        ),
    ];
    let drive = [
        (100.0, 3.0e-5, 2.0, 2.5, 300.0, 2.0),
        (100.0, 3.0e-5, 2.0, 2.5, 250.0, 2.0),
        (60.0, 3.0e-5, 1.0, 1.5, 120.0, 1.0),
    ];
    for (j, &(gear, rotor, viscous, coulomb, stiffness, damping)) in joints.iter_mut().zip(&drive) {
        j.gear_ratio = gear;
        j.rotor_inertia = rotor;
        j.friction = Friction { viscous, coulomb, stribeck: None };
        j.flexibility =
            Some(Flexibility { motor_inertia: gear * gear * rotor, stiffness, damping });
    }
    let tip_mass: f64 = 3.0;
    let (m2, l2): (f64, f64) = (2.0, 0.7);
    let m2_total = m2 + tip_mass;
    let com2 = (m2 * l2 / 2.0 + tip_mass * l2) / m2_total;
    let iyy2 = m2 * l2 * l2 / 12.0
        + m2 * (l2 / 2.0 - com2).powi(2)
        + tip_mass * (l2 - com2).powi(2)
        + 0.01;
    let links = vec![
        body("turret", 2.0, [0.0, 0.0, 0.05], [0.01, 0.01, 0.008]),
        Link::rod("upper_link", 3.0, 0.7, 0.03),
        body("fore_link_and_dorsal", m2_total, [com2, 0.0, 0.0], [0.02, iyy2, iyy2]),
    ];
    let chain = Chain::new("sm2", "base", joints, links)
        .and_then(|c| c.with_tool(pose([l2, 0.0, 0.0], [0.0; 3])))
        .expect("valid model");
    Model {
        name: "sm2",
        description: "SM²-like flexible 3-DOF arm, yaw-pitch-pitch, friction > 30 % of torque, gravity compensated",
        chain,
        gravity: Vector3::zeros(),
    }
}

/// Sayers' two-link arm with unit links (1 m, 1 kg rods), moving in the horizontal plane.
/// Limits θ1 ∈ [−π/2, π/2], θ2 ∈ [−π/6, 5π/6] (a small region reachable with both elbow signs).
pub fn sayers() -> Model {
    let j1 = Joint::revolute(
        "theta1",
        Isometry3::identity(),
        Vector3::z(),
        lim(-FRAC_PI_2, FRAC_PI_2, 50.0, 3.0),
    );
    let j2 = Joint::revolute(
        "theta2",
        pose([1.0, 0.0, 0.0], [0.0; 3]),
        Vector3::z(),
        lim(-PI / 6.0, 5.0 * PI / 6.0, 50.0, 3.0),
    );
    let links = vec![Link::rod("link1", 1.0, 1.0, 0.02), Link::rod("link2", 1.0, 1.0, 0.02)];
    let chain = Chain::new("sayers", "base", vec![j1, j2], links)
        .and_then(|c| c.with_tool(pose([1.0, 0.0, 0.0], [0.0; 3])))
        .expect("valid model");
    Model {
        name: "sayers",
        description: "Sayers' 2-link arm with unit links, horizontal plane",
        chain,
        gravity: Vector3::new(0.0, 0.0, -9.81),
    }
}

/// A 5-DOF reaching arm: base yaw, shoulder and elbow pitch, and a 2-DOF wrist (pitch, roll),
/// as in Martinez & Schulten's reaching task.
pub fn reach5() -> Model {
    let joints = vec![
        Joint::revolute(
            "base_yaw",
            pose([0.0, 0.0, 0.3], [0.0; 3]),
            Vector3::z(),
            lim(-PI, PI, 80.0, 2.0),
        ),
        Joint::revolute(
            "shoulder_pitch",
            pose([0.0, 0.0, 0.05], [0.0; 3]),
            Vector3::y(),
            lim(-2.0, 2.0, 80.0, 2.0),
        ),
        Joint::revolute(
            "elbow_pitch",
            pose([0.4, 0.0, 0.0], [0.0; 3]),
            Vector3::y(),
            lim(-2.6, 2.6, 40.0, 2.5),
        ),
        Joint::revolute(
            "wrist_pitch",
            pose([0.35, 0.0, 0.0], [0.0; 3]),
            Vector3::y(),
            lim(-2.0, 2.0, 10.0, 3.0),
        ),
        Joint::revolute(
            "wrist_roll",
            pose([0.05, 0.0, 0.0], [0.0; 3]),
            Vector3::x(),
            lim(-PI, PI, 5.0, 4.0),
        ),
    ];
    let links = vec![
        body("turret", 3.0, [0.0, 0.0, 0.03], [0.02, 0.02, 0.015]),
        Link::rod("upper_arm", 2.5, 0.4, 0.04),
        Link::rod("forearm", 1.5, 0.35, 0.03),
        body("wrist", 0.5, [0.02, 0.0, 0.0], [4e-4, 5e-4, 5e-4]),
        body("hand", 0.3, [0.05, 0.0, 0.0], [3e-4, 6e-4, 6e-4]),
    ];
    let chain = Chain::new("reach5", "base", joints, links)
        .and_then(|c| c.with_tool(pose([0.1, 0.0, 0.0], [0.0; 3])))
        .expect("valid model");
    Model {
        name: "reach5",
        description: "5-DOF reaching arm with a 2-DOF wrist",
        chain,
        gravity: Vector3::new(0.0, 0.0, -9.81),
    }
}

/// A 7-DOF arm with the Franka Panda's kinematics (joint origins of its public URDF),
/// illustrative link inertias and 100:1 gears (armature 0.1 kg·m² per joint): the benchmark chain.
pub fn seven_dof() -> Model {
    let h = FRAC_PI_2;
    let origins = [
        ([0.0, 0.0, 0.333], [0.0, 0.0, 0.0]),
        ([0.0, 0.0, 0.0], [-h, 0.0, 0.0]),
        ([0.0, -0.316, 0.0], [h, 0.0, 0.0]),
        ([0.0825, 0.0, 0.0], [h, 0.0, 0.0]),
        ([-0.0825, 0.384, 0.0], [-h, 0.0, 0.0]),
        ([0.0, 0.0, 0.0], [h, 0.0, 0.0]),
        ([0.088, 0.0, 0.0], [h, 0.0, 0.0]),
    ];
    let limits = [
        (-2.9, 2.9),
        (-1.76, 1.76),
        (-2.9, 2.9),
        (-3.07, -0.07),
        (-2.9, 2.9),
        (-0.02, 3.75),
        (-2.9, 2.9),
    ];
    let masses = [4.97, 0.65, 3.23, 3.59, 1.23, 1.67, 0.74];
    let coms = [
        [0.0035, -0.0316, -0.0733],
        [-0.0032, -0.0763, 0.0342],
        [0.0273, 0.0393, -0.0666],
        [-0.0532, 0.1043, 0.0274],
        [-0.0120, 0.0413, -0.0388],
        [0.0601, -0.0141, -0.0104],
        [0.0105, 0.0043, 0.0616],
    ];
    let joints = origins
        .iter()
        .zip(limits)
        .enumerate()
        .map(|(i, (&(xyz, rpy), (lo, hi)))| {
            let mut j = Joint::revolute(
                &format!("joint{}", i + 1),
                pose(xyz, rpy),
                Vector3::z(),
                lim(lo, hi, 87.0, 2.2),
            );
            j.kind = JointKind::Revolute;
            // Geared like the Panda: the reflected rotor inertia (armature) is part of each joint.
            j.gear_ratio = 100.0;
            j.rotor_inertia = 1.0e-5;
            j
        })
        .collect();
    let links = masses
        .iter()
        .zip(coms)
        .enumerate()
        .map(|(i, (&m, c))| {
            let mut l = body(&format!("link{}", i + 1), m, c, [0.01 * m, 0.008 * m, 0.006 * m]);
            l.inertia[(0, 1)] = 0.0005 * m;
            l.inertia[(1, 0)] = 0.0005 * m;
            l
        })
        .collect();
    let chain = Chain::new("seven-dof", "link0", joints, links)
        .and_then(|c| c.with_tool(pose([0.0, 0.0, 0.107], [0.0; 3])))
        .expect("valid model");
    Model {
        name: "seven-dof",
        description: "7-DOF arm, Panda-like kinematics, illustrative inertias (benchmarks)",
        chain,
        gravity: Vector3::new(0.0, 0.0, -9.81),
    }
}
