//! The `Controller` trait and the feedback controllers: PD, PID with a moving-sum integral and
//! anti-windup, and computed torque.

use nalgebra::{DMatrix, Vector3};
use neuromotor_robot::{bias_forces, mass_matrix, Chain, Workspace};

use crate::error::{config, ControlError, Result};

/// What the controller sees of the arm.
#[derive(Debug, Clone, Copy)]
pub struct State<'a> {
    /// Joint positions, rad.
    pub q: &'a [f64],
    /// Joint velocities, rad/s.
    pub qd: &'a [f64],
}

/// The desired motion at this tick.
#[derive(Debug, Clone, Copy)]
pub struct Reference<'a> {
    /// Positions, rad.
    pub q: &'a [f64],
    /// Velocities, rad/s.
    pub qd: &'a [f64],
    /// Accelerations, rad/s².
    pub qdd: &'a [f64],
}

/// Every term of the last control output, per joint, for logging.
#[derive(Debug, Clone, Copy)]
pub struct Terms<'a> {
    /// Proportional term, N·m.
    pub p: &'a [f64],
    /// Integral term, N·m.
    pub i: &'a [f64],
    /// Derivative term, N·m.
    pub d: &'a [f64],
    /// Feedback torque `u` (p + i + d, or the computed-torque output), N·m.
    pub feedback: &'a [f64],
    /// Network (feedforward) torque, N·m (zero without a network): the feedback-error
    /// learners', and an on-line learner's on top of a fitted model.
    pub network: &'a [f64],
    /// A fitted model's feedforward torque, N·m (zero without one).
    pub model: &'a [f64],
    /// Total torque sent, after saturation, N·m.
    pub total: &'a [f64],
}

/// A joint-space controller: one call per control tick, writing torques into a caller buffer.
pub trait Controller: Send + std::fmt::Debug {
    /// Degrees of freedom.
    fn dof(&self) -> usize;
    /// Computes the torques for this tick (`dt` since the last one) into `tau`.
    fn control(
        &mut self,
        measured: &State<'_>,
        reference: &Reference<'_>,
        dt: f64,
        tau: &mut [f64],
    ) -> Result<()>;
    /// Clears internal state (integrals, filters), as at the start of a run.
    fn reset(&mut self);
    /// The terms of the last output.
    fn terms(&self) -> Terms<'_>;
}

/// Buffers of the logged terms.
#[derive(Debug, Clone)]
pub(crate) struct TermBuf {
    pub(crate) p: Vec<f64>,
    pub(crate) i: Vec<f64>,
    pub(crate) d: Vec<f64>,
    pub(crate) feedback: Vec<f64>,
    pub(crate) network: Vec<f64>,
    pub(crate) model: Vec<f64>,
    pub(crate) total: Vec<f64>,
}

impl TermBuf {
    pub(crate) fn new(n: usize) -> Self {
        TermBuf {
            p: vec![0.0; n],
            i: vec![0.0; n],
            d: vec![0.0; n],
            feedback: vec![0.0; n],
            network: vec![0.0; n],
            model: vec![0.0; n],
            total: vec![0.0; n],
        }
    }
    pub(crate) fn view(&self) -> Terms<'_> {
        Terms {
            p: &self.p,
            i: &self.i,
            d: &self.d,
            feedback: &self.feedback,
            network: &self.network,
            model: &self.model,
            total: &self.total,
        }
    }
    pub(crate) fn clear(&mut self) {
        for v in [
            &mut self.p,
            &mut self.i,
            &mut self.d,
            &mut self.feedback,
            &mut self.network,
            &mut self.model,
            &mut self.total,
        ] {
            v.iter_mut().for_each(|x| *x = 0.0);
        }
    }
}

pub(crate) fn check(n: usize, m: &State<'_>, r: &Reference<'_>, tau: &[f64]) -> Result<()> {
    for (what, len) in [
        ("measured q", m.q.len()),
        ("measured qd", m.qd.len()),
        ("reference q", r.q.len()),
        ("reference qd", r.qd.len()),
        ("reference qdd", r.qdd.len()),
        ("tau", tau.len()),
    ] {
        if len != n {
            return Err(ControlError::Dimension { what, expected: n, got: len });
        }
    }
    Ok(())
}

/// Gains of a PID controller, per joint. Units: N·m/rad, N·m/(rad·s), N·m·s/rad.
#[derive(Debug, Clone, PartialEq)]
pub struct PidGains {
    /// Proportional gains.
    pub kp: Vec<f64>,
    /// Integral gains (0 for PD).
    pub ki: Vec<f64>,
    /// Derivative gains.
    pub kd: Vec<f64>,
    /// Moving-sum window of the integral, in ticks (Newton & Xu's friction fix; `usize::MAX`
    /// is not allowed — use a long window for a plain integral).
    pub window: usize,
    /// Anti-windup: the integral term is clamped to ±this, N·m.
    pub integral_limit: Vec<f64>,
    /// Output saturation, N·m (∞ for none).
    pub torque_limit: Vec<f64>,
}

impl PidGains {
    /// PD gains (no integral), unlimited.
    pub fn pd(kp: &[f64], kd: &[f64]) -> Self {
        let n = kp.len();
        PidGains {
            kp: kp.to_vec(),
            ki: vec![0.0; n],
            kd: kd.to_vec(),
            window: 1,
            integral_limit: vec![0.0; n],
            torque_limit: vec![f64::INFINITY; n],
        }
    }
}

/// PID with a moving-sum integral `I = Σ_{last N ticks} e · dt` and anti-windup; PD when the
/// integral gains are zero. `u = Kp e + Ki I + Kd ė`, `e = q_ref − q`.
#[derive(Debug, Clone)]
pub struct Pid {
    g: PidGains,
    n: usize,
    hist: Vec<f64>,
    pos: usize,
    sum: Vec<f64>,
    terms: TermBuf,
    /// The last finite reading of each joint (NaN before the first).
    held_q: Vec<f64>,
    held_qd: Vec<f64>,
    /// Whether a reading of the last tick was not finite and its last finite value was used.
    holding: bool,
}

impl Pid {
    /// A PID controller.
    ///
    /// # Errors
    /// Mismatched gain lengths, negative or non-finite gains, a zero window.
    pub fn new(g: PidGains) -> Result<Self> {
        let n = g.kp.len();
        for (name, v) in [
            ("ki", &g.ki),
            ("kd", &g.kd),
            ("integral_limit", &g.integral_limit),
            ("torque_limit", &g.torque_limit),
        ] {
            if v.len() != n {
                return Err(config(
                    format!("pid.{name}"),
                    format!("has {} entries; kp has {n}", v.len()),
                ));
            }
        }
        for (name, v) in
            [("kp", &g.kp), ("ki", &g.ki), ("kd", &g.kd), ("integral_limit", &g.integral_limit)]
        {
            if let Some(j) = v.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
                return Err(config(format!("pid.{name}[{j}]"), "must be finite and ≥ 0"));
            }
        }
        if g.torque_limit.iter().any(|x| !(*x > 0.0)) {
            return Err(config("pid.torque_limit", "must be positive"));
        }
        if g.window == 0 {
            return Err(config("pid.window", "must be at least one tick"));
        }
        Ok(Pid {
            hist: vec![0.0; n * g.window],
            pos: 0,
            sum: vec![0.0; n],
            terms: TermBuf::new(n),
            held_q: vec![f64::NAN; n],
            held_qd: vec![f64::NAN; n],
            holding: false,
            n,
            g,
        })
    }

    /// Whether a reading of the last tick was not finite (NaN from a failed sensor, say) and
    /// the joint's last finite reading was used in its place. Learning controllers built on
    /// this one learn nothing from such a tick.
    pub fn holding(&self) -> bool {
        self.holding
    }

    /// The gains.
    pub fn gains(&self) -> &PidGains {
        &self.g
    }

    /// The PD part (p + d) of the last output — the teaching signal Newton & Xu use.
    pub fn pd_part(&self, out: &mut [f64]) {
        for j in 0..self.n {
            out[j] = self.terms.p[j] + self.terms.d[j];
        }
    }
}

impl Controller for Pid {
    fn dof(&self) -> usize {
        self.n
    }

    fn control(
        &mut self,
        m: &State<'_>,
        r: &Reference<'_>,
        dt: f64,
        tau: &mut [f64],
    ) -> Result<()> {
        check(self.n, m, r, tau)?;
        let w = self.g.window;
        self.holding = false;
        for j in 0..self.n {
            // A non-finite reading (a sensor fault) is replaced by the joint's last finite one;
            // before any, the error is not finite and the joint gets no torque.
            let mut hold = |v: f64, last: &mut f64| {
                if v.is_finite() {
                    *last = v;
                    v
                } else {
                    self.holding = true;
                    *last
                }
            };
            let q = hold(m.q[j], &mut self.held_q[j]);
            let qd = hold(m.qd[j], &mut self.held_qd[j]);
            let e = r.q[j] - q;
            let ed = r.qd[j] - qd;
            let slot = j * w + self.pos;
            let ei = if e.is_finite() { e * dt } else { 0.0 };
            self.sum[j] += ei - self.hist[slot];
            self.hist[slot] = ei;
            let p = self.g.kp[j] * e;
            let i = (self.g.ki[j] * self.sum[j])
                .clamp(-self.g.integral_limit[j], self.g.integral_limit[j]);
            let d = self.g.kd[j] * ed;
            let u = (p + i + d).clamp(-self.g.torque_limit[j], self.g.torque_limit[j]);
            let u = if u.is_finite() { u } else { 0.0 };
            self.terms.p[j] = p;
            self.terms.i[j] = i;
            self.terms.d[j] = d;
            self.terms.feedback[j] = u;
            self.terms.total[j] = u;
            tau[j] = u;
        }
        self.pos = (self.pos + 1) % w;
        Ok(())
    }

    fn reset(&mut self) {
        self.hist.iter_mut().for_each(|h| *h = 0.0);
        self.sum.iter_mut().for_each(|s| *s = 0.0);
        self.pos = 0;
        self.terms.clear();
        self.held_q.iter_mut().chain(&mut self.held_qd).for_each(|v| *v = f64::NAN);
        self.holding = false;
    }

    fn terms(&self) -> Terms<'_> {
        self.terms.view()
    }
}

/// Computed torque from a model: `τ = M(q) (q̈_ref + Kd ė + Kp e) + C(q, q̇) q̇ + g(q)`, `M`
/// the rigid-body mass matrix plus each joint's armature as the plants have it (a reference
/// controller: it needs the model the learning controllers do without).
#[derive(Debug, Clone)]
pub struct ComputedTorque {
    chain: Chain,
    ws: Workspace,
    gravity: Vector3<f64>,
    kp: Vec<f64>,
    kd: Vec<f64>,
    mass: DMatrix<f64>,
    bias: Vec<f64>,
    a: Vec<f64>,
    terms: TermBuf,
}

impl ComputedTorque {
    /// From the arm model and gains (rad/s², per rad and per rad/s).
    pub fn new(chain: Chain, gravity: Vector3<f64>, kp: &[f64], kd: &[f64]) -> Result<Self> {
        let n = chain.dof();
        if kp.len() != n || kd.len() != n {
            return Err(ControlError::Dimension {
                what: "computed-torque gains",
                expected: n,
                got: kp.len().min(kd.len()),
            });
        }
        Ok(ComputedTorque {
            ws: Workspace::new(&chain),
            mass: DMatrix::zeros(n, n),
            bias: vec![0.0; n],
            a: vec![0.0; n],
            terms: TermBuf::new(n),
            kp: kp.to_vec(),
            kd: kd.to_vec(),
            chain,
            gravity,
        })
    }
}

impl Controller for ComputedTorque {
    fn dof(&self) -> usize {
        self.chain.dof()
    }

    fn control(
        &mut self,
        m: &State<'_>,
        r: &Reference<'_>,
        _dt: f64,
        tau: &mut [f64],
    ) -> Result<()> {
        let n = self.chain.dof();
        check(n, m, r, tau)?;
        mass_matrix(&self.chain, &mut self.ws, m.q, &mut self.mass)?;
        // The inertia the motors drive: the links' and the rotors' (the plants add the
        // armature to the rigid-body mass matrix, so the exact model does too).
        for (j, joint) in self.chain.joints().iter().enumerate() {
            self.mass[(j, j)] += joint.armature();
        }
        bias_forces(&self.chain, &mut self.ws, m.q, m.qd, &self.gravity, &mut self.bias)?;
        for j in 0..n {
            self.terms.p[j] = self.kp[j] * (r.q[j] - m.q[j]);
            self.terms.d[j] = self.kd[j] * (r.qd[j] - m.qd[j]);
            self.a[j] = r.qdd[j] + self.terms.p[j] + self.terms.d[j];
        }
        for j in 0..n {
            let mut s = self.bias[j];
            for k in 0..n {
                s += self.mass[(j, k)] * self.a[k];
            }
            let s = if s.is_finite() { s } else { 0.0 };
            tau[j] = s;
            self.terms.feedback[j] = s;
            self.terms.total[j] = s;
        }
        Ok(())
    }

    fn reset(&mut self) {
        self.terms.clear();
    }

    fn terms(&self) -> Terms<'_> {
        self.terms.view()
    }
}
