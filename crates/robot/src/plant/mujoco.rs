//! MuJoCo as a plant (feature `mujoco`): the same URDF compiled by MuJoCo, stepped by its own
//! integrator under our torques (`qfrc_applied`), behind the [`Plant`] trait — so every
//! controller and runner of the workspace drives it unchanged.

use mujoco_rs::prelude::*;

use super::Plant;
use crate::chain::Chain;
use crate::error::{Result, RobotError};

/// An arm simulated by MuJoCo 3.17 from a URDF: joint order as in our chain (checked by name),
/// RK4 at `max_step`, gravity −9.81 m/s² along z (MuJoCo's default, as our URDF arms'; or another
/// by [`MujocoArm::with_gravity`]), applied torques held over each step.
///
/// Each degree of freedom takes the chain's armature (URDF has none), viscous friction as
/// MuJoCo's `damping` and Coulomb friction as its `frictionloss` — dry friction that MuJoCo
/// solves as a constraint, where our plants smooth the sign function: the one modelling
/// difference between the two. Contacts are off (our plants have none); joint limits stay
/// MuJoCo's constraints.
pub struct MujocoArm {
    data: MjData<Box<MjModel>>,
    chain: Chain,
    q: Vec<f64>,
    qd: Vec<f64>,
    applied: Vec<f64>,
    step: f64,
    time: f64,
}

impl std::fmt::Debug for MujocoArm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MujocoArm")
            .field("chain", &self.chain.name())
            .field("time", &self.time)
            .finish()
    }
}

fn mj(message: impl std::fmt::Display) -> RobotError {
    RobotError::InvalidConfig { field: "mujoco", message: message.to_string() }
}

impl MujocoArm {
    /// MuJoCo's compilation of `urdf` (its text) beside our `chain` of the same file, RK4 at
    /// `max_step` seconds.
    ///
    /// # Errors
    /// MuJoCo refuses the file; its joints are not the chain's (count, names, order, one
    /// degree of freedom each); a non-positive step.
    pub fn from_urdf(urdf: &str, chain: Chain, max_step: f64) -> Result<MujocoArm> {
        MujocoArm::with_gravity(urdf, chain, max_step, [0.0, 0.0, -9.81])
    }

    /// As [`MujocoArm::from_urdf`], in a world of gravity `g` (m/s², world frame).
    ///
    /// # Errors
    /// As [`MujocoArm::from_urdf`], and a non-finite gravity.
    pub fn with_gravity(urdf: &str, chain: Chain, max_step: f64, g: [f64; 3]) -> Result<MujocoArm> {
        if !g.iter().all(|v| v.is_finite()) {
            return Err(mj(format!("gravity must be finite, got {g:?}")));
        }
        if !(max_step > 0.0 && max_step.is_finite()) {
            return Err(mj(format!("max_step must be positive, got {max_step}")));
        }
        let mut model = Box::new(
            MjModel::from_xml_string(urdf)
                .map_err(|e| mj(format!("MuJoCo refused the URDF: {e}")))?,
        );
        let n = chain.dof();
        let m = model.ffi();
        if m.nq as usize != n || m.nv as usize != n {
            return Err(mj(format!(
                "MuJoCo compiled {} position and {} velocity coordinates; the chain has {n} joints",
                m.nq, m.nv
            )));
        }
        for (i, j) in chain.joints().iter().enumerate() {
            let name = model.id_to_name(MjtObjBase::mjOBJ_JOINT, i).unwrap_or_default();
            if name != j.name {
                return Err(mj(format!(
                    "MuJoCo's joint {i} is '{name}', the chain's '{}'",
                    j.name
                )));
            }
        }
        for (i, j) in chain.joints().iter().enumerate() {
            model.dof_armature_mut()[i] = j.armature();
            model.dof_damping_mut()[i] = j.friction.viscous;
            model.dof_frictionloss_mut()[i] = j.friction.coulomb;
        }
        model.opt_mut().timestep = max_step;
        model.opt_mut().integrator = MjtIntegrator::mjINT_RK4 as i32;
        model.opt_mut().gravity = g;
        model.opt_mut().disableflags |= mujoco_rs::mujoco_c::mjtDisableBit::mjDSBL_CONTACT as i32;
        let data = MjData::new(model);
        Ok(MujocoArm {
            data,
            chain,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            applied: vec![0.0; n],
            step: max_step,
            time: 0.0,
        })
    }

    /// MuJoCo's inverse dynamics `M(q) q̈ + c(q, q̇)` (`mj_rne`, gravity included; no passive
    /// forces) at a state, into `tau`.
    pub fn rne(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) -> Result<()> {
        self.chain.check_len("q", q)?;
        self.chain.check_len("qd", qd)?;
        self.chain.check_len("qdd", qdd)?;
        self.chain.check_len("tau", tau)?;
        self.data.qpos_mut().copy_from_slice(q);
        self.data.qvel_mut().copy_from_slice(qd);
        self.data.forward();
        self.data.qacc_mut().copy_from_slice(qdd);
        self.data.rne_into(true, tau);
        // Restore the plant's own state.
        let (q0, qd0) = (self.q.clone(), self.qd.clone());
        self.data.qpos_mut().copy_from_slice(&q0);
        self.data.qvel_mut().copy_from_slice(&qd0);
        Ok(())
    }
}

impl Plant for MujocoArm {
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
        &self.q
    }
    fn qd(&self) -> &[f64] {
        &self.qd
    }
    fn motor_q(&self) -> &[f64] {
        &self.q
    }
    fn applied_torque(&self) -> &[f64] {
        &self.applied
    }
    fn step(&mut self, tau: &[f64], dt: f64) -> Result<()> {
        self.chain.check_len("tau", tau)?;
        if let Some(j) = tau.iter().position(|t| !t.is_finite()) {
            return Err(RobotError::NonFiniteTorque { joint: j, value: tau[j] });
        }
        let steps = (dt / self.step).round().max(1.0) as usize;
        self.data.qfrc_applied_mut().copy_from_slice(tau);
        for _ in 0..steps {
            self.data.step();
        }
        let (q, qd) = (self.data.qpos(), self.data.qvel());
        if let Some(j) = q.iter().chain(qd).position(|v| !v.is_finite()) {
            return Err(RobotError::NonFinite { time: self.time, joint: j % self.q.len().max(1) });
        }
        self.q.copy_from_slice(q);
        self.qd.copy_from_slice(qd);
        self.applied.copy_from_slice(tau);
        self.time += steps as f64 * self.step;
        Ok(())
    }
    fn reset(&mut self, q: &[f64], qd: &[f64]) -> Result<()> {
        self.chain.check_len("q", q)?;
        self.chain.check_len("qd", qd)?;
        self.data.reset();
        self.data.qpos_mut().copy_from_slice(q);
        self.data.qvel_mut().copy_from_slice(qd);
        self.q.copy_from_slice(q);
        self.qd.copy_from_slice(qd);
        self.time = 0.0;
        Ok(())
    }
    fn energy(&mut self) -> f64 {
        f64::NAN
    }
}
