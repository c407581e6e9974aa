//! Real arms' description files against Pinocchio: RNEA, the mass matrix and ABA of eight
//! makers' URDFs (the robot crate's test data, with their licences, embedded here so that the
//! report needs no file beside the binary) compared with Pinocchio's values at the same
//! seeded states (`bench/pinocchio/truth.sh`).

use std::path::PathBuf;

use nalgebra::{DMatrix, Vector3};
use neuromotor_robot::{aba, mass_matrix, parse_urdf, rnea, UrdfOptions, Workspace};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::{ExperimentError, Result};

macro_rules! data {
    ($p:literal) => {
        include_str!(concat!("../../../robot/tests/data/", $p))
    };
}

/// (what it is, URDF file name, URDF text, Pinocchio's truth table as JSON).
const ARMS: [(&str, &str, &str, &str); 8] = [
    (
        "Franka Panda with hand (two fingers, one a mimic)",
        "panda.urdf",
        data!("urdf/panda.urdf"),
        data!("pinocchio/panda.json"),
    ),
    (
        "〃 fingers locked (reduced model)",
        "panda.urdf",
        data!("urdf/panda.urdf"),
        data!("pinocchio/panda_locked.json"),
    ),
    (
        "UR5e + Robotiq 2F-85 (six gripper joints, five mimics)",
        "ur5e_robotiq_2f85.urdf",
        data!("urdf/ur5e_robotiq_2f85.urdf"),
        data!("pinocchio/ur5e_robotiq_2f85.json"),
    ),
    (
        "〃 gripper locked",
        "ur5e_robotiq_2f85.urdf",
        data!("urdf/ur5e_robotiq_2f85.urdf"),
        data!("pinocchio/ur5e_robotiq_2f85_locked.json"),
    ),
    (
        "UR5 with fixed gripper",
        "ur5_gripper.urdf",
        data!("urdf/ur5_gripper.urdf"),
        data!("pinocchio/ur5_gripper.json"),
    ),
    (
        "Kinova (continuous joints)",
        "kinova.urdf",
        data!("urdf/kinova.urdf"),
        data!("pinocchio/kinova.json"),
    ),
    ("UFactory xArm 7", "xarm7.urdf", data!("urdf/xarm7.urdf"), data!("pinocchio/xarm7.json")),
    ("Unitree Z1 with gripper joint", "z1.urdf", data!("urdf/z1.urdf"), data!("pinocchio/z1.json")),
];

/// One description file against Pinocchio.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RealArm {
    /// What it is.
    pub label: String,
    /// The URDF file.
    pub file: String,
    /// Joints of the model compared (after locking).
    pub joints: usize,
    /// States compared.
    pub states: usize,
    /// Largest RNEA difference relative to the largest torque of Pinocchio's.
    pub rnea: f64,
    /// The same for the mass matrix.
    pub mass: f64,
    /// The same for ABA's accelerations.
    pub aba: f64,
}

fn bad(file: &str, message: impl Into<String>) -> ExperimentError {
    ExperimentError::Data { file: PathBuf::from(file), line: 0, message: message.into() }
}

fn floats(v: &Value, what: &str, file: &str) -> Result<Vec<f64>> {
    v.as_array()
        .and_then(|a| a.iter().map(Value::as_f64).collect::<Option<Vec<f64>>>())
        .ok_or_else(|| bad(file, format!("'{what}' is not an array of numbers")))
}

/// Largest difference relative to the truth's scale (at least 1).
fn rel(ours: &[f64], truth: &[f64]) -> f64 {
    let scale = truth.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    ours.iter().zip(truth).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / scale
}

/// Every embedded description file against its truth table.
pub fn compare() -> Result<Vec<RealArm>> {
    ARMS.iter().map(|&(label, file, urdf, truth)| compare_one(label, file, urdf, truth)).collect()
}

fn compare_one(label: &str, file: &str, urdf: &str, truth: &str) -> Result<RealArm> {
    let t: Value = serde_json::from_str(truth).map_err(|e| bad(file, e.to_string()))?;
    let lock = t["lock"]
        .as_array()
        .ok_or_else(|| bad(file, "no 'lock' list"))?
        .iter()
        .map(|p| Some((p[0].as_str()?.to_string(), p[1].as_f64()?)))
        .collect::<Option<Vec<_>>>()
        .ok_or_else(|| bad(file, "'lock' is not a list of [joint, value]"))?;
    let chain = parse_urdf(urdf, file, &UrdfOptions { lock, ..UrdfOptions::default() })?;
    let names = t["joints"]
        .as_array()
        .and_then(|a| a.iter().map(Value::as_str).collect::<Option<Vec<_>>>())
        .ok_or_else(|| bad(file, "'joints' is not a list of names"))?;
    let n = chain.dof();
    if names.len() != n {
        return Err(bad(file, format!("Pinocchio's model has {} joints, ours {n}", names.len())));
    }
    // Pinocchio's joint k is our joint of[k].
    let of = names
        .iter()
        .map(|name| {
            chain
                .joints()
                .iter()
                .position(|j| j.name == *name)
                .ok_or_else(|| bad(file, format!("no joint '{name}' in our model")))
        })
        .collect::<Result<Vec<usize>>>()?;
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
    let states = t["states"].as_array().ok_or_else(|| bad(file, "no 'states' list"))?;
    let mut worst = [0.0f64; 3];
    for s in states {
        let get = |k: &str| floats(&s[k], k, file);
        let (q, qd, qdd, tin) =
            (ours(&get("q")?), ours(&get("qd")?), ours(&get("qdd")?), ours(&get("tau_in")?));
        rnea(&chain, &mut ws, &q, &qd, &qdd, &g, &mut tau)?;
        worst[0] = worst[0].max(rel(&theirs(&tau), &get("rnea")?));
        mass_matrix(&chain, &mut ws, &q, &mut m)?;
        let mm: Vec<f64> = (0..n * n).map(|e| m[(of[e / n], of[e % n])]).collect();
        worst[1] = worst[1].max(rel(&mm, &get("mass")?));
        aba(&chain, &mut ws, &q, &qd, &tin, &g, &mut acc)?;
        worst[2] = worst[2].max(rel(&theirs(&acc), &get("aba")?));
    }
    Ok(RealArm {
        label: label.into(),
        file: file.into(),
        joints: n,
        states: states.len(),
        rnea: worst[0],
        mass: worst[1],
        aba: worst[2],
    })
}
