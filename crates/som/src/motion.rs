//! The motion map of a planar 2-link arm (Saxon & Mukerjee, reproduced by Sayers): a 2-D map
//! over the 4-D input (θ1, θ2, x, y) of random joint configurations and the end-effector
//! positions they reach.

use neuromotor_robot::{tool_position, Chain, Workspace};
use rand::Rng;

use crate::error::{config, Result};

/// Matching mask of the joint components.
pub const JOINTS: [bool; 4] = [true, true, false, false];
/// Matching mask of the Cartesian components.
pub const CARTESIAN: [bool; 4] = [false, false, true, true];
/// Component labels.
pub const LABELS: [&str; 4] = ["theta1", "theta2", "x", "y"];

/// Samples motion-map inputs of a planar 2-joint chain.
#[derive(Debug, Clone)]
pub struct MotionSampler {
    chain: Chain,
    ws: Workspace,
    limits: [(f64, f64); 2],
}

impl MotionSampler {
    /// For a 2-joint chain moving in the x–y plane, joints within their limits.
    pub fn new(chain: &Chain) -> Result<Self> {
        if chain.dof() != 2 {
            return Err(config(
                "chain",
                format!(
                    "a motion map needs a 2-joint planar arm; '{}' has {} joints",
                    chain.name(),
                    chain.dof()
                ),
            ));
        }
        let lim = chain.position_limits();
        for (i, l) in lim.iter().enumerate() {
            if !(l.0.is_finite() && l.1.is_finite()) {
                return Err(config(
                    format!("chain.joints[{i}].limits"),
                    "a motion map needs finite joint limits",
                ));
            }
        }
        Ok(MotionSampler {
            ws: Workspace::new(chain),
            chain: chain.clone(),
            limits: [lim[0], lim[1]],
        })
    }

    /// The joint limits.
    pub fn limits(&self) -> [(f64, f64); 2] {
        self.limits
    }

    /// The chain.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The input vector `(θ1, θ2, x, y)` of configuration `q`.
    pub fn input(&mut self, q: [f64; 2]) -> [f64; 4] {
        let p = tool_position(&self.chain, &mut self.ws, &q).expect("2 joints");
        [q[0], q[1], p.x, p.y]
    }

    /// A uniformly random configuration within the limits.
    pub fn random_posture(&self, rng: &mut impl Rng) -> [f64; 2] {
        [
            rng.random_range(self.limits[0].0..self.limits[0].1),
            rng.random_range(self.limits[1].0..self.limits[1].1),
        ]
    }

    /// A random input vector.
    pub fn sample(&mut self, rng: &mut impl Rng) -> [f64; 4] {
        let q = self.random_posture(rng);
        self.input(q)
    }
}
