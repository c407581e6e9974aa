//! Plants: what turns torques into motion. Rigid and flexible-joint arms with friction, torque
//! limits and a sensor chain, integrated at a step finer than (and independent of) the control
//! step.

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::chain::{Chain, Friction};
use crate::dynamics::{aba_unchecked, kinetic_energy, potential_energy, Workspace};
use crate::error::{Result, RobotError};

/// Friction torque opposing motion at velocity `v`: `b v + F(v) tanh(v / ε)`, with
/// `F(v) = Fc + (Fs − Fc) exp(−(v/vs)²)` when a Stribeck effect is given.
///
/// `smoothing` (ε, rad/s) replaces `sgn` by `tanh(v/ε)`, so the equations stay smooth enough for
/// an explicit integrator; `ε = 0` gives the discontinuous `sgn`.
#[inline]
pub fn friction_torque(f: &Friction, v: f64, smoothing: f64) -> f64 {
    let level = match f.stribeck {
        Some(s) => f.coulomb + (s.static_friction - f.coulomb) * (-(v / s.velocity).powi(2)).exp(),
        None => f.coulomb,
    };
    let sign = if smoothing > 0.0 {
        (v / smoothing).tanh()
    } else {
        v.signum() * (v != 0.0) as i32 as f64
    };
    f.viscous * v + level * sign
}

/// The numerical integrator of a plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Classical fourth-order Runge–Kutta.
    Rk4,
    /// Semi-implicit (symplectic) Euler: velocity first, then position with the new velocity.
    SemiImplicitEuler,
}

/// Settings shared by the plants.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlantConfig {
    /// Gravity in base coordinates, m/s².
    pub gravity: Vector3<f64>,
    /// Integrator.
    pub integrator: Integrator,
    /// Largest integration step, s; a call to [`Plant::step`] with a longer `dt` takes
    /// `ceil(dt / max_step)` equal substeps.
    pub max_step: f64,
    /// Apply the joints' friction.
    pub friction: bool,
    /// ε of the smooth Coulomb term (rad/s); see [`friction_torque`].
    pub friction_smoothing: f64,
    /// Clamp the input torque to the joints' effort limits.
    pub torque_limits: bool,
}

impl Default for PlantConfig {
    fn default() -> Self {
        PlantConfig {
            gravity: Vector3::new(0.0, 0.0, -9.81),
            integrator: Integrator::Rk4,
            max_step: 1e-3,
            friction: true,
            friction_smoothing: 0.01,
            torque_limits: true,
        }
    }
}

impl PlantConfig {
    fn validate(&self) -> Result<()> {
        if !(self.max_step > 0.0 && self.max_step.is_finite()) {
            return Err(RobotError::InvalidConfig {
                field: "max_step",
                message: format!("must be positive, got {}", self.max_step),
            });
        }
        if !(self.friction_smoothing >= 0.0 && self.friction_smoothing.is_finite()) {
            return Err(RobotError::InvalidConfig {
                field: "friction_smoothing",
                message: "must be ≥ 0".into(),
            });
        }
        if self.gravity.iter().any(|g| !g.is_finite()) {
            return Err(RobotError::InvalidConfig {
                field: "gravity",
                message: "must be finite".into(),
            });
        }
        Ok(())
    }
}

/// A simulated arm.
pub trait Plant: Send + std::fmt::Debug {
    /// Degrees of freedom (joints).
    fn dof(&self) -> usize;
    /// The arm's chain.
    fn chain(&self) -> &Chain;
    /// Simulated time, s.
    fn time(&self) -> f64;
    /// Link-side joint positions.
    fn q(&self) -> &[f64];
    /// Link-side joint velocities.
    fn qd(&self) -> &[f64];
    /// Motor positions (link side of the gear); equal to [`Plant::q`] for a rigid arm.
    fn motor_q(&self) -> &[f64];
    /// The torque actually applied during the last step (after saturation).
    fn applied_torque(&self) -> &[f64];
    /// Applies `tau` (held constant) for `dt` seconds.
    ///
    /// # Errors
    /// [`RobotError::NonFiniteTorque`] for a non-finite input, [`RobotError::NonFinite`] if the
    /// state diverges; the state is then left at its last finite value.
    fn step(&mut self, tau: &[f64], dt: f64) -> Result<()>;
    /// Puts the arm at rest-or-moving state `(q, q̇)` (motors aligned with the links) at t = 0.
    fn reset(&mut self, q: &[f64], qd: &[f64]) -> Result<()>;
    /// Total mechanical energy (kinetic + gravitational + elastic), J.
    fn energy(&mut self) -> f64;
}

/// State in position/velocity blocks, integrated with RK4 or semi-implicit Euler.
#[derive(Debug, Clone)]
struct Integration {
    pos: Vec<f64>,
    vel: Vec<f64>,
    k_pos: [Vec<f64>; 4],
    k_vel: [Vec<f64>; 4],
    tmp_pos: Vec<f64>,
    tmp_vel: Vec<f64>,
    saved_pos: Vec<f64>,
    saved_vel: Vec<f64>,
}

impl Integration {
    fn new(k: usize) -> Self {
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
    fn step(
        &mut self,
        integrator: Integrator,
        h: f64,
        mut acc: impl FnMut(&[f64], &[f64], &mut [f64]),
    ) {
        let k = self.pos.len();
        match integrator {
            Integrator::SemiImplicitEuler => {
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

    fn save(&mut self) {
        self.saved_pos.copy_from_slice(&self.pos);
        self.saved_vel.copy_from_slice(&self.vel);
    }

    fn restore(&mut self) {
        self.pos.copy_from_slice(&self.saved_pos);
        self.vel.copy_from_slice(&self.saved_vel);
    }

    fn first_non_finite(&self) -> Option<usize> {
        let k = self.pos.len();
        (0..k).find(|&i| !self.pos[i].is_finite() || !self.vel[i].is_finite())
    }
}

fn saturate(chain: &Chain, cfg: &PlantConfig, tau: &[f64], out: &mut [f64]) -> Result<()> {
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

fn substeps(dt: f64, max_step: f64) -> Result<(usize, f64)> {
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(RobotError::InvalidConfig {
            field: "dt",
            message: format!("step must be positive, got {dt}"),
        });
    }
    let n = (dt / max_step - 1e-9).ceil().max(1.0) as usize;
    Ok((n, dt / n as f64))
}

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
    pub fn new(chain: Chain, cfg: PlantConfig) -> Result<Self> {
        cfg.validate()?;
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

/// A flexible-joint arm (Spong 1987): link coordinates `q` and motor coordinates `θ` (on the
/// link side of the gear), coupled by a spring and damper per joint:
///
/// `M(q) q̈ + C q̇ + g = K (θ − q) + D (θ̇ − q̇)`,
/// `J θ̈ + K (θ − q) + D (θ̇ − q̇) = τ − τ_friction(θ̇)`.
///
/// Friction acts on the motor side (the gear and bearings). Every joint must have
/// [`crate::Flexibility`]. The state has 2n coordinates (4n numbers).
#[derive(Debug, Clone)]
pub struct FlexibleArm {
    chain: Chain,
    cfg: PlantConfig,
    ws: Workspace,
    /// pos = [q, θ], vel = [q̇, θ̇].
    st: Integration,
    tau: Vec<f64>,
    spring: Vec<f64>,
    qdd: Vec<f64>,
    time: f64,
}

impl FlexibleArm {
    /// A flexible-joint arm at rest at q = θ = 0.
    ///
    /// # Errors
    /// [`RobotError::InvalidModel`] naming the first joint without flexibility parameters.
    pub fn new(chain: Chain, cfg: PlantConfig) -> Result<Self> {
        cfg.validate()?;
        if let Some(j) = chain.joints().iter().find(|j| j.flexibility.is_none()) {
            return Err(RobotError::InvalidModel {
                element: "joint",
                name: j.name.clone(),
                message: "a flexible-joint plant needs motor inertia, stiffness and damping on every joint".into(),
            });
        }
        let n = chain.dof();
        Ok(FlexibleArm {
            ws: Workspace::new(&chain),
            st: Integration::new(2 * n),
            tau: vec![0.0; n],
            spring: vec![0.0; n],
            qdd: vec![0.0; n],
            chain,
            cfg,
            time: 0.0,
        })
    }

    /// Joint deflections `θ − q`.
    pub fn deflection(&self, out: &mut [f64]) {
        let n = self.chain.dof();
        for i in 0..n {
            out[i] = self.st.pos[n + i] - self.st.pos[i];
        }
    }

    /// Motor velocities θ̇.
    pub fn motor_qd(&self) -> &[f64] {
        &self.st.vel[self.chain.dof()..]
    }
}

impl Plant for FlexibleArm {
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
        &self.st.pos[..self.chain.dof()]
    }
    fn qd(&self) -> &[f64] {
        &self.st.vel[..self.chain.dof()]
    }
    fn motor_q(&self) -> &[f64] {
        &self.st.pos[self.chain.dof()..]
    }
    fn applied_torque(&self) -> &[f64] {
        &self.tau
    }

    fn step(&mut self, tau: &[f64], dt: f64) -> Result<()> {
        saturate(&self.chain, &self.cfg, tau, &mut self.tau)?;
        let (n_sub, h) = substeps(dt, self.cfg.max_step)?;
        self.st.save();
        let n = self.chain.dof();
        let (chain, cfg, ws, tau, spring, qdd) =
            (&self.chain, &self.cfg, &mut self.ws, &self.tau, &mut self.spring, &mut self.qdd);
        for _ in 0..n_sub {
            self.st.step(cfg.integrator, h, |pos, vel, acc| {
                let (q, th) = pos.split_at(n);
                let (qd, thd) = vel.split_at(n);
                for i in 0..n {
                    let f = chain.joints()[i].flexibility.expect("checked in new");
                    spring[i] = f.stiffness * (th[i] - q[i]) + f.damping * (thd[i] - qd[i]);
                }
                aba_unchecked(chain, ws, q, qd, spring, &cfg.gravity, None, qdd);
                for i in 0..n {
                    let j = &chain.joints()[i];
                    let f = j.flexibility.expect("checked in new");
                    let fr = if cfg.friction {
                        friction_torque(&j.friction, thd[i], cfg.friction_smoothing)
                    } else {
                        0.0
                    };
                    acc[i] = qdd[i];
                    acc[n + i] = (tau[i] - fr - spring[i]) / f.motor_inertia;
                }
            });
        }
        if let Some(joint) = self.st.first_non_finite() {
            self.st.restore();
            return Err(RobotError::NonFinite { time: self.time, joint: joint % n });
        }
        self.time += dt;
        Ok(())
    }

    fn reset(&mut self, q: &[f64], qd: &[f64]) -> Result<()> {
        self.chain.check_len("q", q)?;
        self.chain.check_len("qd", qd)?;
        let n = self.chain.dof();
        self.st.pos[..n].copy_from_slice(q);
        self.st.pos[n..].copy_from_slice(q);
        self.st.vel[..n].copy_from_slice(qd);
        self.st.vel[n..].copy_from_slice(qd);
        self.tau.iter_mut().for_each(|t| *t = 0.0);
        self.time = 0.0;
        Ok(())
    }

    fn energy(&mut self) -> f64 {
        let n = self.chain.dof();
        let (q, th) = self.st.pos.split_at(n);
        let (qd, thd) = self.st.vel.split_at(n);
        let ke = kinetic_energy(&self.chain, &mut self.ws, q, qd).unwrap_or(f64::NAN);
        let pe =
            potential_energy(&self.chain, &mut self.ws, q, &self.cfg.gravity).unwrap_or(f64::NAN);
        let mut el = 0.0;
        for i in 0..n {
            let f = self.chain.joints()[i].flexibility.expect("checked in new");
            el += 0.5 * f.stiffness * (th[i] - q[i]).powi(2)
                + 0.5 * f.motor_inertia * thd[i] * thd[i];
        }
        ke + pe + el
    }
}

/// Settings of the sensor chain between a plant and its controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorConfig {
    /// Standard deviation of Gaussian noise on positions, rad.
    pub position_noise: f64,
    /// Standard deviation of Gaussian noise on velocities, rad/s.
    pub velocity_noise: f64,
    /// Encoder resolution (quantization step of positions), rad; `None` for none.
    pub encoder_resolution: Option<f64>,
    /// Cut-off of a first-order low-pass filter on positions and velocities, Hz; `None` for none.
    pub lowpass_cutoff_hz: Option<f64>,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for SensorConfig {
    fn default() -> Self {
        SensorConfig {
            position_noise: 0.0,
            velocity_noise: 0.0,
            encoder_resolution: None,
            lowpass_cutoff_hz: None,
            seed: 0,
        }
    }
}

/// Sensor chain: noise → encoder quantization → first-order low-pass filter. What the
/// controller sees.
#[derive(Debug, Clone)]
pub struct Sensors {
    cfg: SensorConfig,
    rng: ChaCha8Rng,
    q: Vec<f64>,
    qd: Vec<f64>,
    primed: bool,
}

impl Sensors {
    /// A sensor chain for `dof` joints.
    pub fn new(cfg: SensorConfig, dof: usize) -> Result<Self> {
        let bad = |field, message: &str| {
            Err(RobotError::InvalidConfig { field, message: message.into() })
        };
        if !(cfg.position_noise >= 0.0 && cfg.position_noise.is_finite()) {
            return bad("position_noise", "must be finite and ≥ 0");
        }
        if !(cfg.velocity_noise >= 0.0 && cfg.velocity_noise.is_finite()) {
            return bad("velocity_noise", "must be finite and ≥ 0");
        }
        if cfg.encoder_resolution.is_some_and(|r| !(r > 0.0 && r.is_finite())) {
            return bad("encoder_resolution", "must be positive");
        }
        if cfg.lowpass_cutoff_hz.is_some_and(|f| !(f > 0.0 && f.is_finite())) {
            return bad("lowpass_cutoff_hz", "must be positive");
        }
        Ok(Sensors {
            cfg,
            rng: ChaCha8Rng::seed_from_u64(cfg.seed),
            q: vec![0.0; dof],
            qd: vec![0.0; dof],
            primed: false,
        })
    }

    /// Clears the filter (the next measurement initialises it) and reseeds the noise.
    pub fn reset(&mut self) {
        self.primed = false;
        self.rng = ChaCha8Rng::seed_from_u64(self.cfg.seed);
    }

    /// Measures `(q, q̇)` sampled every `dt` seconds into `q_out`, `qd_out`.
    pub fn measure(
        &mut self,
        q: &[f64],
        qd: &[f64],
        dt: f64,
        q_out: &mut [f64],
        qd_out: &mut [f64],
    ) {
        let alpha = match self.cfg.lowpass_cutoff_hz {
            Some(fc) if self.primed => 1.0 - (-std::f64::consts::TAU * fc * dt).exp(),
            _ => 1.0,
        };
        for i in 0..q.len() {
            let mut p = q[i];
            let mut v = qd[i];
            if self.cfg.position_noise > 0.0 {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                p += self.cfg.position_noise * z;
            }
            if self.cfg.velocity_noise > 0.0 {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                v += self.cfg.velocity_noise * z;
            }
            if let Some(r) = self.cfg.encoder_resolution {
                p = (p / r).round() * r;
            }
            self.q[i] += alpha * (p - self.q[i]);
            self.qd[i] += alpha * (v - self.qd[i]);
            q_out[i] = self.q[i];
            qd_out[i] = self.qd[i];
        }
        self.primed = true;
    }
}
