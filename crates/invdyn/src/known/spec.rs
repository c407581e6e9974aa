//! What defines a known layer (what a model file stores): the source of the known
//! functions, the per-joint friction and armature columns, and how the weights are tied.

use neuromotor_robot::Chain;
use serde::{Deserialize, Serialize};

/// The shape of the Coulomb friction column.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Coulomb {
    /// No Coulomb column.
    Off,
    /// `sgn q̇` (0 at rest).
    Sign,
    /// `tanh(q̇/ε)`, the smooth form the plants use.
    Tanh {
        /// ε, rad/s (> 0).
        smoothing: f64,
    },
}

impl Coulomb {
    /// The column's value at joint velocity `v`.
    pub fn eval(self, v: f64) -> f64 {
        match self {
            Coulomb::Off => 0.0,
            Coulomb::Sign => {
                if v > 0.0 {
                    1.0
                } else if v < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
            Coulomb::Tanh { smoothing } => (v / smoothing).tanh(),
        }
    }
}

/// Per-joint columns beside the rigid-body terms.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Terms {
    /// A viscous friction column `q̇ᵢ`.
    pub viscous: bool,
    /// A Coulomb friction column.
    pub coulomb: Coulomb,
    /// An armature (reflected rotor inertia) column `q̈ᵢ` (rigid-body source only).
    pub armature: bool,
}

impl Terms {
    /// The rigid-body terms alone.
    pub const NONE: Terms = Terms { viscous: false, coulomb: Coulomb::Off, armature: false };
}

impl Default for Terms {
    /// Viscous, smooth Coulomb (ε = 0.01 rad/s) and armature columns.
    fn default() -> Self {
        Terms { viscous: true, coulomb: Coulomb::Tanh { smoothing: 0.01 }, armature: true }
    }
}

/// How the output weights are tied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Tying {
    /// One weight per product unit and output (the paper's Fig. 4; the generic layer).
    Free,
    /// Shared by all joints: the weights are the base parameters.
    Base,
    /// Shared: the weights are the standard parameters of every link (`m, m c, I` about the
    /// link origin) and the per-joint terms; directions the data cannot identify stay at the
    /// model's nominal values.
    Physical,
    /// As [`Tying::Physical`], kept physically consistent: positive mass, a positive
    /// semi-definite pseudo-inertia per link (so positive-definite inertias satisfying the
    /// triangle inequality), non-negative friction and armature.
    Consistent,
}

impl Tying {
    /// The lower-case name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Tying::Free => "free",
            Tying::Base => "base",
            Tying::Physical => "physical",
            Tying::Consistent => "consistent",
        }
    }
}

/// Where the known functions come from.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LayerSource {
    /// An arm's rigid-body model; the outputs are its joint torques.
    RigidBody {
        /// The arm.
        chain: Box<Chain>,
        /// Gravity in base coordinates, m/s².
        gravity: [f64; 3],
    },
    /// For an unknown chain of revolute joints, terms that stay bounded or physical outside
    /// the data: `q̈ᵢ` and `sin/cos(q_k)·q̈ᵢ` (inertia), `q̇ᵢq̇ₘ` (and with the full basis
    /// `sin/cos(q_k)·q̇ᵢq̇ₘ`: Coriolis and centrifugal), `sin/cos` of each joint angle, of the
    /// cumulative sums and of pairwise sums and differences (gravity), a constant, and the
    /// friction terms. Any number of outputs (joint torques, a force/torque sensor's six
    /// values).
    Generic {
        /// Joints.
        dof: usize,
        /// Targets per sample.
        outputs: usize,
        /// Which terms.
        #[serde(default)]
        basis: GenericBasis,
    },
}

/// The size of the generic layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GenericBasis {
    /// Velocity products without angle factors: `O(n²)` terms per output (256 for 7 joints with
    /// friction).
    #[default]
    Compact,
    /// Velocity products times `sin/cos` of every angle as well: `O(n³)` terms (the exact
    /// function space of a planar arm's Coriolis terms; 648 for 7 joints).
    Full,
}

impl GenericBasis {
    /// The lower-case name used in files and tables.
    pub fn name(self) -> &'static str {
        match self {
            GenericBasis::Compact => "compact",
            GenericBasis::Full => "full",
        }
    }
}

/// Everything that defines a layer; what a model file stores.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayerSpec {
    /// The known functions' source.
    pub source: LayerSource,
    /// Per-joint friction and armature columns.
    pub terms: Terms,
    /// How the output weights are tied.
    pub tying: Tying,
    /// Seed of the random states used to find the independent columns and units.
    pub seed: u64,
    /// Keep only the parameters the arm's model has: a standard parameter that is zero in
    /// the model (a centre of mass on the link axis, a product of inertia, absent friction)
    /// is taken as structurally zero, as a hand-built layer assumes.
    #[serde(default)]
    pub prune_zero: bool,
}
