//! The rigid arm.

use super::integration::{saturate, substeps, Integration};
use super::{friction_torque, Plant, PlantConfig};
use crate::chain::Chain;
use crate::dynamics::{aba_unchecked, kinetic_energy, potential_energy};
use crate::error::{Result, RobotError};
use crate::workspace::Workspace;

/// A rigid arm: `(M(q) + diag(armature)) q̈ + C q̇ + g = τ − τ_friction(q̇)`.
#[derive(Debug, Clone)]
pub struct RigidArm {
    chain: Chain,
    cfg: PlantConfig,
    ws: Workspace,
    st: Integration,
    tau: Vec<f64>,
    net: Vec<f64>,
    armature: Vec<f64>,
    time: f64,
}

impl RigidArm {
    /// A rigid arm at rest at q = 0.
    ///
    /// # Errors
    /// An invalid configuration, or [`crate::Integrator::ImexEuler`] (a flexible plant's integrator).
    pub fn new(chain: Chain, cfg: PlantConfig) -> Result<Self> {
        cfg.validate()?;
        if cfg.integrator == super::Integrator::ImexEuler {
            return Err(RobotError::InvalidConfig {
                field: "integrator",
                message: "imex_euler treats the motors' friction implicitly: it is for the flexible plant; use rk4 or semi_implicit_euler".into(),
            });
        }
        let n = chain.dof();
        let armature = chain.joints().iter().map(|j| j.armature()).collect();
        Ok(RigidArm {
            ws: Workspace::new(&chain),
            st: Integration::new(n),
            tau: vec![0.0; n],
            net: vec![0.0; n],
            armature,
            chain,
            cfg,
            time: 0.0,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &PlantConfig {
        &self.cfg
    }
}

impl Plant for RigidArm {
    fn dof(&self) -> usize {
        self.chain.dof()
    }
    fn chain(&self) -> &Chain {
        &self.chain
    }
    fn time(&self) -> f64 {
        self.time
    }
    fn q(&self) -> &[f64] {
        &self.st.pos
    }
    fn qd(&self) -> &[f64] {
        &self.st.vel
    }
    fn motor_q(&self) -> &[f64] {
        &self.st.pos
    }
    fn applied_torque(&self) -> &[f64] {
        &self.tau
    }

    fn step(&mut self, tau: &[f64], dt: f64) -> Result<()> {
        saturate(&self.chain, &self.cfg, tau, &mut self.tau)?;
        let (n_sub, h) = substeps(dt, self.cfg.max_step)?;
        self.st.save();
        let (chain, cfg, ws, tau, net, arm) =
            (&self.chain, &self.cfg, &mut self.ws, &self.tau, &mut self.net, &self.armature);
        for _ in 0..n_sub {
            self.st.step(cfg.integrator, h, |q, qd, qdd| {
                for i in 0..q.len() {
                    net[i] = tau[i];
                    if cfg.friction {
                        net[i] -= friction_torque(
                            &chain.joints()[i].friction,
                            qd[i],
                            cfg.friction_smoothing,
                        );
                    }
                }
                aba_unchecked(chain, ws, q, qd, net, &cfg.gravity, Some(arm), qdd);
            });
        }
        if let Some(joint) = self.st.first_non_finite() {
            self.st.restore();
            return Err(RobotError::NonFinite { time: self.time, joint });
        }
        self.time += dt;
        Ok(())
    }

    fn reset(&mut self, q: &[f64], qd: &[f64]) -> Result<()> {
        self.chain.check_len("q", q)?;
        self.chain.check_len("qd", qd)?;
        self.st.pos.copy_from_slice(q);
        self.st.vel.copy_from_slice(qd);
        self.tau.iter_mut().for_each(|t| *t = 0.0);
        self.time = 0.0;
        Ok(())
    }

    fn energy(&mut self) -> f64 {
        let (q, qd) = (&self.st.pos, &self.st.vel);
        let ke = kinetic_energy(&self.chain, &mut self.ws, q, qd).unwrap_or(f64::NAN);
        let pe =
            potential_energy(&self.chain, &mut self.ws, q, &self.cfg.gravity).unwrap_or(f64::NAN);
        let rotor: f64 = self.armature.iter().zip(qd).map(|(a, v)| 0.5 * a * v * v).sum();
        ke + pe + rotor
    }
}
