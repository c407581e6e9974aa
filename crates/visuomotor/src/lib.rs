//! # neuromotor-visuomotor
//!
//! Camera-guided reaching after Martinez & Schulten (Sayers §4): a 5-DOF arm learns to grasp
//! a cylinder it sees in two cameras, with no model of itself or of the cameras. An outer 3-D
//! map of local linear maps over the target's four image coordinates holds, per neuron, a
//! posture of the three positioning joints and a Jacobian from image to joints; per outer
//! neuron an inner 2-D map over the target's two image angles holds the wrist's posture and
//! Jacobian ([`neuromotor_som::Hierarchy`]). A reach is a coarse move from the maps and
//! corrective moves from the observed image errors; every movement teaches the Jacobians
//! (Widrow–Hoff) and the postures ([`Reacher`]).
//!
//! The [`scene`] answers Sayers' objections in simulation: the target can hide the gripper
//! from a camera (detected; the forward map fills the lost view), the arm's path is checked
//! against the cylinder's volume (and approaches through a tucked posture), and the forward
//! map from posture to image lets a reach correct itself before moving ("imagine").
//!
//! ```
//! use neuromotor_visuomotor::*;
//! use rand::SeedableRng;
//!
//! let scene = Scene::standard(Sensor::IDEAL);
//! let config = ReacherConfig { outer: [3, 3, 2], inner: [2, 2], forward: [3, 3, 3], views: 2000, ..ReacherConfig::default() };
//! let mut reacher = Reacher::new(&scene, config).unwrap();
//! reacher.train(&scene, 200, 7, |_, _| {});
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
//! let mut ws = neuromotor_robot::Workspace::new(&scene.arm.chain);
//! let target = scene.random_target(&mut rng);
//! let rec = reacher.reach(&scene, &mut ws, &target, &ReachOptions::default(), &mut rng).unwrap();
//! // Corrective moves bring the gripper closer than the coarse move did.
//! assert!(rec.position.last().unwrap() < &rec.position[0]);
//! ```
#![deny(missing_docs)]

pub mod camera;
mod error;
mod reacher;
pub mod redundant;
pub mod scene;

pub use camera::Camera;
pub use error::{Result, VisuomotorError};
pub use reacher::{
    mean_curve, workspace_centre, ReachOptions, ReachRecord, Reacher, ReacherConfig, TrialStats,
    REACHER_FORMAT, REACHER_VERSION,
};
pub use scene::{Cylinder, GripperView, Scene, Sensor, View};

/// `out = a v` for an `m × v.len()` row-major matrix.
pub(crate) fn mat_vec(a: &[f64], m: usize, v: &[f64], out: &mut [f64]) {
    let d = v.len();
    for k in 0..m {
        out[k] = a[k * d..(k + 1) * d].iter().zip(v).map(|(x, y)| x * y).sum();
    }
}
