//! The flexible-joint arm (Spong 1987).

use super::integration::{saturate, substeps, Integration};
use super::{friction_slope, friction_torque, Integrator, Plant, PlantConfig};
use crate::chain::Chain;
use crate::chain::Friction;
use crate::dynamics::{aba_unchecked, kinetic_energy, potential_energy};
use crate::error::{Result, RobotError};
use crate::workspace::Workspace;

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
        if cfg.integrator == Integrator::ImexEuler {
            for _ in 0..n_sub {
                imex_step(chain, cfg, ws, &mut self.st, tau, spring, qdd, h);
            }
        } else {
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

/// One step of [`Integrator::ImexEuler`] (see there).
#[expect(
    clippy::too_many_arguments,
    reason = "the plant's model, configuration, state, input and step: the integrator is a free function so that both integrators share nothing mutable"
)]
fn imex_step(
    chain: &Chain,
    cfg: &PlantConfig,
    ws: &mut Workspace,
    st: &mut Integration,
    tau: &[f64],
    spring: &mut [f64],
    qdd: &mut [f64],
    h: f64,
) {
    let n = chain.dof();
    // Motors first: J (v − θ̇)/h = τ − fr(v) − K (θ + h v − q) − D (v − q̇), v the new θ̇
    // (backward Euler in friction, damping and the spring's own motion). Taking the links
    // first and the motors after was tried: 20× the error at the same step.
    for i in 0..n {
        let j = &chain.joints()[i];
        let f = j.flexibility.expect("checked in new");
        let none = Friction::default();
        let fr = if cfg.friction { &j.friction } else { &none };
        let (q0, qd0, th, thd) = (st.pos[i], st.vel[i], st.pos[n + i], st.vel[n + i]);
        let a = f.motor_inertia / h + f.damping + f.stiffness * h;
        let rhs = tau[i] + f.motor_inertia / h * thd - f.stiffness * (th - q0) + f.damping * qd0;
        let v = solve_monotone(a, rhs, fr, cfg.friction_smoothing, thd);
        st.vel[n + i] = v;
        st.pos[n + i] = th + h * v;
    }
    // Links: semi-implicit Euler under the spring of the motors' new state.
    {
        let (q, th) = st.pos.split_at(n);
        let (qd, thd) = st.vel.split_at(n);
        for i in 0..n {
            let f = chain.joints()[i].flexibility.expect("checked in new");
            spring[i] = f.stiffness * (th[i] - q[i]) + f.damping * (thd[i] - qd[i]);
        }
        aba_unchecked(chain, ws, q, qd, spring, &cfg.gravity, None, qdd);
    }
    for i in 0..n {
        st.vel[i] += h * qdd[i];
        st.pos[i] += h * st.vel[i];
    }
}

/// The root of `a v + fr(v) = rhs` (`a > 0`, `fr` a friction law): Newton from `guess`, kept
/// inside a bracket that halves whenever a Newton step would leave it. The friction's own
/// viscous part and Coulomb level bound the root, so the bracket always holds it.
fn solve_monotone(a: f64, rhs: f64, fr: &Friction, smoothing: f64, guess: f64) -> f64 {
    let level = fr.coulomb.max(fr.stribeck.map_or(0.0, |s| s.static_friction)).abs();
    let lin = a + fr.viscous;
    let (mut lo, mut hi) = ((rhs - level) / lin, (rhs + level) / lin);
    if !(lo < hi) {
        return 0.5 * (lo + hi);
    }
    let g = |v: f64| a * v + friction_torque(fr, v, smoothing) - rhs;
    let mut v = guess.clamp(lo, hi);
    for _ in 0..60 {
        let gv = g(v);
        if gv == 0.0 {
            return v;
        }
        if gv > 0.0 {
            hi = v;
        } else {
            lo = v;
        }
        let d = a + friction_slope(fr, v, smoothing);
        let mut next = v - gv / d;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - v).abs() <= 1e-13 * (1.0 + v.abs()) || hi - lo <= 1e-13 * (1.0 + v.abs()) {
            return next;
        }
        v = next;
    }
    v
}
