//! The arm an operator drives: its model, the plant that simulates it, its feedback gains, the
//! network inputs of its feedback-error learner, and its inverse kinematics.

use std::path::Path;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use neuromotor_control::{newton_xu_features, ArmSetup, Feature, FeatureEvaluator, PidGains};
use neuromotor_robot::{
    dls_ik, models, parse_urdf, parse_urdf_with_notes, to_urdf, tool_position, Chain, DlsOptions,
    FlexibleArm, IkChoice, InertiaPolicy, Plant, PlantConfig, RigidArm, UrdfNote, UrdfOptions,
    Workspace, YawPitchPitchIk,
};
use serde::{Deserialize, Serialize};

use crate::error::{Result, TeleopError};

/// Where an arm comes from: what a recording stores to rebuild it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ArmSource {
    /// A built-in model of `neuromotor_robot::models`, by name.
    Builtin {
        /// The model's name (`sm2`, `tsuji-ito`, …).
        name: String,
    },
    /// A URDF, its text kept so a recording replays without the file.
    Urdf {
        /// The file it was read from (for messages).
        path: String,
        /// Its text.
        text: String,
        /// What the loader did with an inertia no real body has (`refuse` when absent).
        #[serde(default, skip_serializing_if = "is_refuse")]
        inertia: InertiaPolicy,
    },
}

fn is_refuse(p: &InertiaPolicy) -> bool {
    *p == InertiaPolicy::Refuse
}

/// How the arm's reference is solved from a Cartesian target.
#[derive(Debug, Clone)]
pub enum Ik {
    /// Closed form for yaw–pitch–pitch arms (the SM²): allocation-free, the solution nearest
    /// the present reference.
    YawPitchPitch(YawPitchPitchIk),
    /// Damped least squares from the present reference, for any arm (allocates).
    Dls(DlsOptions),
}

/// An arm ready to drive.
#[derive(Debug, Clone)]
pub struct Arm {
    /// Where it came from.
    pub source: ArmSource,
    /// Its model.
    pub chain: Chain,
    /// Gravity of its world, m/s² (zero for the gravity-compensated SM²).
    pub gravity: Vector3<f64>,
    /// The URDF text the page draws.
    pub urdf: String,
    /// Start posture.
    pub home: Vec<f64>,
    /// Feedback gains.
    pub gains: PidGains,
    /// Each joint's network inputs.
    pub features: Vec<Vec<Feature>>,
    /// Inverse kinematics.
    pub ik: Ik,
    /// The largest distance from the first joint a target may be, m (for validation).
    pub reach: f64,
}

/// The most joints a session drives (the telemetry's fixed arrays).
pub const MAX_JOINTS: usize = 8;

/// The SM²'s start posture (that of every Newton–Xu run).
pub const SM2_HOME: [f64; 3] = [0.0, -0.4, 0.9];

impl Arm {
    /// A built-in arm by name. The SM² (`sm2`, the default of `neuromotor serve`) gets the
    /// gains and network inputs of Newton & Xu's runs (`reproduce newton-xu`); any other gets
    /// the generic set-up of [`Arm::from_chain`].
    ///
    /// # Errors
    /// An unknown name.
    pub fn builtin(name: &str) -> Result<Arm> {
        let m = models::by_name(name)?;
        let source = ArmSource::Builtin { name: name.to_string() };
        if m.name == "sm2" {
            let chain = m.chain;
            let gains = PidGains {
                kp: vec![40.0, 40.0, 20.0],
                ki: vec![40.0, 40.0, 20.0],
                kd: vec![15.0, 15.0, 6.0],
                window: 25,
                integral_limit: vec![15.0; 3],
                torque_limit: vec![60.0, 60.0, 40.0],
            };
            let ik = Ik::YawPitchPitch(YawPitchPitchIk::from_chain(&chain)?);
            let reach = reach_of(&chain);
            return Ok(Arm {
                source,
                urdf: to_urdf(&chain),
                chain,
                gravity: m.gravity,
                home: SM2_HOME.to_vec(),
                gains,
                features: newton_xu_features(),
                ik,
                reach,
            });
        }
        Arm::from_chain(source, m.chain, m.gravity, None)
    }

    /// A URDF arm, set up as [`Arm::from_chain`] says, moving gravity-compensated as the SM²
    /// testbed did (Newton & Xu's arm ran on a gravity-compensation rig, so the networks learn
    /// inertia and friction, not the arm's weight): the plant's gravity is zero.
    ///
    /// # Errors
    /// The file cannot be read or is not a usable URDF (the message names the file and line).
    pub fn from_urdf(path: &Path) -> Result<Arm> {
        Ok(Arm::from_urdf_with(path, InertiaPolicy::Refuse)?.0)
    }

    /// [`Arm::from_urdf`] with a policy for inertias no real body has, and what the loader
    /// did that the file does not say.
    ///
    /// # Errors
    /// As [`Arm::from_urdf`].
    pub fn from_urdf_with(path: &Path, inertia: InertiaPolicy) -> Result<(Arm, Vec<UrdfNote>)> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| TeleopError::Io { path: path.display().to_string(), source: e })?;
        let name = path.display().to_string();
        let opt = UrdfOptions { inertia, ..UrdfOptions::default() };
        let (chain, notes) = parse_urdf_with_notes(&text, &name, &opt)?;
        let source = ArmSource::Urdf { path: name, text: text.clone(), inertia };
        Ok((Arm::from_chain(source, chain, Vector3::zeros(), Some(text))?, notes))
    }

    /// Rebuilds an arm from its source (a recording's).
    ///
    /// # Errors
    /// As [`Arm::builtin`] and [`Arm::from_urdf`].
    pub fn from_source(source: &ArmSource) -> Result<Arm> {
        match source {
            ArmSource::Builtin { name } => Arm::builtin(name),
            ArmSource::Urdf { path, text, inertia } => {
                let opt = UrdfOptions { inertia: *inertia, ..UrdfOptions::default() };
                let chain = parse_urdf(text, path, &opt)?;
                Arm::from_chain(source.clone(), chain, Vector3::zeros(), Some(text.clone()))
            }
        }
    }

    /// The generic set-up of any arm ([`ArmSetup::for_chain`]: armature for the 1 ms
    /// integration, home mid-range, PID gains from the inertia at home, regressor network
    /// inputs) and damped-least-squares IK.
    ///
    /// # Errors
    /// A chain with no joints or more than [`MAX_JOINTS`].
    pub fn from_chain(
        source: ArmSource,
        chain: Chain,
        gravity: Vector3<f64>,
        urdf: Option<String>,
    ) -> Result<Arm> {
        let n = chain.dof();
        if n == 0 || n > MAX_JOINTS {
            return Err(TeleopError::Config {
                field: "arm".into(),
                message: format!("{n} joints; teleoperation drives 1 to {}", MAX_JOINTS),
            });
        }
        let ArmSetup { chain, home, gains, features } = ArmSetup::for_chain(chain, &gravity)?;
        let reach = reach_of(&chain);
        Ok(Arm {
            source,
            urdf: urdf.unwrap_or_else(|| to_urdf(&chain)),
            features,
            gravity,
            home,
            gains,
            ik: Ik::Dls(DlsOptions { tolerance: 1e-6, max_iterations: 200, ..Default::default() }),
            reach,
            chain,
        })
    }

    /// A short name: the built-in model's, or the URDF robot's.
    pub fn source_name(&self) -> String {
        match &self.source {
            ArmSource::Builtin { name } => name.clone(),
            ArmSource::Urdf { .. } => self.chain.name().to_string(),
        }
    }

    /// Degrees of freedom.
    pub fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// The network inputs' evaluator.
    ///
    /// # Errors
    /// As [`FeatureEvaluator::new`].
    pub fn evaluator(&self) -> Result<FeatureEvaluator> {
        Ok(FeatureEvaluator::new(self.features.clone(), Some((&self.chain, self.gravity)))?)
    }

    /// The plant: flexible joints where the model has them (the SM²), rigid otherwise; 1 ms
    /// integration steps.
    ///
    /// # Errors
    /// As the plants' constructors.
    pub fn plant(&self) -> Result<Box<dyn Plant>> {
        let cfg = PlantConfig { gravity: self.gravity, max_step: 1e-3, ..PlantConfig::default() };
        let mut p: Box<dyn Plant> = if self.chain.joints().iter().any(|j| j.flexibility.is_some()) {
            Box::new(FlexibleArm::new(self.chain.clone(), cfg)?)
        } else {
            Box::new(RigidArm::new(self.chain.clone(), cfg)?)
        };
        p.reset(&self.home, &vec![0.0; self.dof()])?;
        Ok(p)
    }

    /// Joint positions reaching `target` (the tool point, world frame) from `from`, or `None`
    /// when it is out of reach. `out` gets the solution.
    pub fn solve(
        &self,
        ws: &mut Workspace,
        target: &Vector3<f64>,
        from: &[f64],
        out: &mut [f64],
    ) -> bool {
        match &self.ik {
            Ik::YawPitchPitch(ik) => match ik.solve(target).choose(IkChoice::Closest(from)) {
                Some(q) => {
                    out.copy_from_slice(&q);
                    true
                }
                None => false,
            },
            Ik::Dls(opt) => {
                let pose =
                    Isometry3::from_parts(Translation3::from(*target), UnitQuaternion::identity());
                match dls_ik(&self.chain, &pose, from, opt) {
                    Ok(r) => {
                        let reached = tool_position(&self.chain, ws, &r.q)
                            .map(|p| (p - target).norm() < 1e-3)
                            .unwrap_or(false);
                        if reached {
                            out.copy_from_slice(&r.q);
                        }
                        reached
                    }
                    Err(_) => false,
                }
            }
        }
    }
}

/// The sum of the joint-to-joint and last-joint-to-tool distances at zero: an upper bound on
/// how far the tool gets from the first joint.
fn reach_of(chain: &Chain) -> f64 {
    let mut ws = Workspace::new(chain);
    let n = chain.dof();
    let mut pts = vec![Vector3::zeros(); n + 1];
    if neuromotor_robot::joint_positions(chain, &mut ws, &vec![0.0; n], &mut pts).is_err() {
        return 10.0;
    }
    pts.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<f64>().max(0.05)
}
