//! The node's controller — a parameter of the node: PID alone, computed torque from the URDF,
//! feedback-error learning, or a fitted model as feedforward (under the PID or the learner) —
//! and what an operator may change while it runs ([`Setting`]: the learning rate, freeze,
//! reset, save and load the weights).

use std::path::{Path, PathBuf};

use neuromotor_control::{
    ComputedTorque, ControlError, Controller, Feedforward, Fel, Pid, Reference, State, Terms,
};
use serde::{Deserialize, Serialize};

/// The `format` of a weights file of the node.
pub const WEIGHTS_FORMAT: &str = "neuromotor-ros2-weights";

/// The controller the node runs.
#[derive(Debug)]
pub enum NodeController {
    /// PID alone.
    Pid(Box<Pid>),
    /// Computed torque from the arm's model.
    ComputedTorque(Box<ComputedTorque>),
    /// PID + feedback-error learning.
    Fel(Box<Fel>),
    /// A fitted model as feedforward, under the PID or the learner.
    Feedforward(Box<Feedforward>),
}

/// A change an operator asks of the running controller (the node's ROS 2 parameters).
#[derive(Debug, Clone, PartialEq)]
pub enum Setting {
    /// The networks' learning rate (0 stops learning).
    LearningRate(f64),
    /// Freeze (true) or resume (false) learning.
    Freeze(bool),
    /// The networks back to their initial weights, the guard cleared.
    Reset,
    /// Save the networks' weights to this file (written atomically).
    Save(PathBuf),
    /// Load the networks' weights from this file.
    Load(PathBuf),
}

/// A weights file: the arm's joints and each joint's network weights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WeightsFile {
    /// [`WEIGHTS_FORMAT`].
    pub format: String,
    /// 1.
    pub version: u32,
    /// The arm's joints, in the order of `weights`.
    pub joints: Vec<String>,
    /// Each joint's network weights.
    pub weights: Vec<Vec<f64>>,
}

impl NodeController {
    /// Its name, as the CLI takes it.
    pub fn name(&self) -> &'static str {
        match self {
            NodeController::Pid(_) => "pid",
            NodeController::ComputedTorque(_) => "computed-torque",
            NodeController::Fel(_) => "fel",
            NodeController::Feedforward(f) if f.fel().is_some() => "fel + feedforward",
            NodeController::Feedforward(_) => "pid + feedforward",
        }
    }

    fn inner(&mut self) -> &mut dyn Controller {
        match self {
            NodeController::Pid(c) => &mut **c,
            NodeController::ComputedTorque(c) => &mut **c,
            NodeController::Fel(c) => &mut **c,
            NodeController::Feedforward(c) => &mut **c,
        }
    }

    /// The feedback-error learner, if the controller has one.
    pub fn fel(&self) -> Option<&Fel> {
        match self {
            NodeController::Fel(f) => Some(f),
            NodeController::Feedforward(f) => f.fel(),
            _ => None,
        }
    }

    fn fel_mut(&mut self) -> Option<&mut Fel> {
        match self {
            NodeController::Fel(f) => Some(f),
            NodeController::Feedforward(f) => f.fel_mut(),
            _ => None,
        }
    }

    /// Applies `s`; `joints` names the arm's joints (a weights file's check).
    ///
    /// # Errors
    /// A controller that does not learn; a rate out of range; a weights file that cannot be
    /// written, read, or is not this arm's (its joints or weight counts) — naming the file.
    pub fn apply(&mut self, s: &Setting, joints: &[String]) -> Result<(), String> {
        let name = self.name();
        if let (Setting::Freeze(f), NodeController::Feedforward(ff)) = (s, &mut *self) {
            ff.freeze(*f);
            return Ok(());
        }
        let Some(fel) = self.fel_mut() else {
            return Err(format!("the {name} controller does not learn"));
        };
        match s {
            Setting::LearningRate(lr) => fel.set_learning_rate(*lr).map_err(|e| e.to_string()),
            Setting::Freeze(f) => {
                fel.freeze(*f);
                Ok(())
            }
            Setting::Reset => {
                fel.reset_weights();
                Ok(())
            }
            Setting::Save(path) => save(path, joints, fel.weights()),
            Setting::Load(path) => {
                let w = load(path, joints, &fel.weight_counts())?;
                fel.set_weights(&w).map_err(|e| format!("{}: {e}", path.display()))
            }
        }
    }
}

fn save(path: &Path, joints: &[String], weights: Vec<Vec<f64>>) -> Result<(), String> {
    let f =
        WeightsFile { format: WEIGHTS_FORMAT.into(), version: 1, joints: joints.to_vec(), weights };
    let body = serde_json::to_vec(&f).map_err(|e| format!("{}: {e}", path.display()))?;
    neuromotor_robot::write_atomic(path, &body).map_err(|e| format!("{}: {e}", path.display()))
}

/// Reads a weights file of this arm (its joints, in order, and each network's weight count).
///
/// # Errors
/// The file unreadable, not JSON of [`WeightsFile`], another format or version, other joints,
/// another weight count, a value not finite — each naming the file and the field.
pub fn load(path: &Path, joints: &[String], counts: &[usize]) -> Result<Vec<Vec<f64>>, String> {
    let at = |m: String| format!("{}: {m}", path.display());
    let text = std::fs::read_to_string(path).map_err(|e| at(e.to_string()))?;
    let f: WeightsFile = serde_json::from_str(&text).map_err(|e| at(e.to_string()))?;
    if f.format != WEIGHTS_FORMAT || f.version != 1 {
        return Err(at(format!(
            "format '{}' version {}: not {WEIGHTS_FORMAT} 1",
            f.format, f.version
        )));
    }
    if f.joints != joints {
        return Err(at(format!("joints {:?}: this arm's are {joints:?}", f.joints)));
    }
    if f.weights.len() != counts.len() {
        return Err(at(format!(
            "weights: {} networks for {} joints",
            f.weights.len(),
            counts.len()
        )));
    }
    for (j, (w, &c)) in f.weights.iter().zip(counts).enumerate() {
        if w.len() != c {
            return Err(at(format!("weights[{j}]: {} values, the network has {c}", w.len())));
        }
        if let Some(k) = w.iter().position(|v| !v.is_finite()) {
            return Err(at(format!("weights[{j}][{k}]: not finite")));
        }
    }
    Ok(f.weights)
}

impl Controller for NodeController {
    fn dof(&self) -> usize {
        match self {
            NodeController::Pid(c) => c.dof(),
            NodeController::ComputedTorque(c) => c.dof(),
            NodeController::Fel(c) => c.dof(),
            NodeController::Feedforward(c) => c.dof(),
        }
    }

    fn control(
        &mut self,
        m: &State<'_>,
        r: &Reference<'_>,
        dt: f64,
        tau: &mut [f64],
    ) -> Result<(), ControlError> {
        self.inner().control(m, r, dt, tau)
    }

    fn reset(&mut self) {
        self.inner().reset();
    }

    fn terms(&self) -> Terms<'_> {
        match self {
            NodeController::Pid(c) => c.terms(),
            NodeController::ComputedTorque(c) => c.terms(),
            NodeController::Fel(c) => c.terms(),
            NodeController::Feedforward(c) => c.terms(),
        }
    }
}
