//! The plants' integrators: RK4 or semi-implicit Euler over position/velocity blocks, at a
//! step finer than the control step; torque saturation.

use super::{Integrator, PlantConfig};
use crate::chain::Chain;
use crate::error::{Result, RobotError};

/// State in position/velocity blocks, integrated with RK4 or semi-implicit Euler.
#[derive(Debug, Clone)]
pub(super) struct Integration {
    pub(super) pos: Vec<f64>,
    pub(super) vel: Vec<f64>,
    pub(super) k_pos: [Vec<f64>; 4],
    pub(super) k_vel: [Vec<f64>; 4],
    pub(super) tmp_pos: Vec<f64>,
    pub(super) tmp_vel: Vec<f64>,
    pub(super) saved_pos: Vec<f64>,
    pub(super) saved_vel: Vec<f64>,
}

impl Integration {
    pub(super) fn new(k: usize) -> Self {
        let z = || vec![0.0; k];
        Integration {
            pos: z(),
            vel: z(),
            k_pos: [z(), z(), z(), z()],
            k_vel: [z(), z(), z(), z()],
            tmp_pos: z(),
            tmp_vel: z(),
            saved_pos: z(),
            saved_vel: z(),
        }
    }

    /// One step of size `h`; `acc(pos, vel, out)` gives accelerations.
    pub(super) fn step(
        &mut self,
        integrator: Integrator,
        h: f64,
        mut acc: impl FnMut(&[f64], &[f64], &mut [f64]),
    ) {
        let k = self.pos.len();
        match integrator {
            // The flexible plant runs ImexEuler itself (it needs the motors' structure); the
            // rigid plant refuses it at construction.
            Integrator::SemiImplicitEuler | Integrator::ImexEuler => {
                acc(&self.pos, &self.vel, &mut self.k_vel[0]);
                for i in 0..k {
                    self.vel[i] += h * self.k_vel[0][i];
                    self.pos[i] += h * self.vel[i];
                }
            }
            Integrator::Rk4 => {
                let coef = [0.0, 0.5, 0.5, 1.0];
                for s in 0..4 {
                    if s == 0 {
                        self.tmp_pos.copy_from_slice(&self.pos);
                        self.tmp_vel.copy_from_slice(&self.vel);
                    } else {
                        for i in 0..k {
                            self.tmp_pos[i] = self.pos[i] + coef[s] * h * self.k_pos[s - 1][i];
                            self.tmp_vel[i] = self.vel[i] + coef[s] * h * self.k_vel[s - 1][i];
                        }
                    }
                    self.k_pos[s].copy_from_slice(&self.tmp_vel);
                    acc(&self.tmp_pos, &self.tmp_vel, &mut self.k_vel[s]);
                }
                for i in 0..k {
                    self.pos[i] += h / 6.0
                        * (self.k_pos[0][i]
                            + 2.0 * self.k_pos[1][i]
                            + 2.0 * self.k_pos[2][i]
                            + self.k_pos[3][i]);
                    self.vel[i] += h / 6.0
                        * (self.k_vel[0][i]
                            + 2.0 * self.k_vel[1][i]
                            + 2.0 * self.k_vel[2][i]
                            + self.k_vel[3][i]);
                }
            }
        }
    }

    pub(super) fn save(&mut self) {
        self.saved_pos.copy_from_slice(&self.pos);
        self.saved_vel.copy_from_slice(&self.vel);
    }

    pub(super) fn restore(&mut self) {
        self.pos.copy_from_slice(&self.saved_pos);
        self.vel.copy_from_slice(&self.saved_vel);
    }

    pub(super) fn first_non_finite(&self) -> Option<usize> {
        let k = self.pos.len();
        (0..k).find(|&i| !self.pos[i].is_finite() || !self.vel[i].is_finite())
    }
}

pub(super) fn saturate(
    chain: &Chain,
    cfg: &PlantConfig,
    tau: &[f64],
    out: &mut [f64],
) -> Result<()> {
    chain.check_len("tau", tau)?;
    for (i, (&t, o)) in tau.iter().zip(out.iter_mut()).enumerate() {
        if !t.is_finite() {
            return Err(RobotError::NonFiniteTorque { joint: i, value: t });
        }
        let lim = if cfg.torque_limits {
            chain.joints()[i].limits.map_or(f64::INFINITY, |l| l.effort)
        } else {
            f64::INFINITY
        };
        *o = t.clamp(-lim, lim);
    }
    Ok(())
}

pub(super) fn substeps(dt: f64, max_step: f64) -> Result<(usize, f64)> {
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(RobotError::InvalidConfig {
            field: "dt",
            message: format!("step must be positive, got {dt}"),
        });
    }
    let n = (dt / max_step - 1e-9).ceil().max(1.0) as usize;
    Ok((n, dt / n as f64))
}
