//! The control loop of the node, apart from DDS so that it is tested on a simulated arm: joint
//! states in (from one pinned publisher, matched by name, checked), a controller on a reference,
//! efforts out within the URDF's limits — and a watchdog that stops the arm when the states
//! stop.

use neuromotor_control::{Controller, Reference, State};

use crate::controller::{NodeController, Setting};
use crate::joints::{ArmState, JointMap, Refusal};
use crate::msgs::{JointState, JointTrajectory};
use crate::reference::ReferenceSource;

/// Who sent a message: its DDS writer's GUID (16 bytes).
pub type PublisherId = [u8; 16];

/// The loop's safety settings.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopConfig {
    /// No joint state for this long (s) trips the watchdog.
    pub state_timeout: f64,
    /// Damping of the watchdog's brake per joint, N·m·s/rad: `τ = −d q̇` on the last
    /// measured velocities, fading to zero over `brake_time`.
    pub brake_damping: Vec<f64>,
    /// How long the brake lasts before zero torque, s.
    pub brake_time: f64,
    /// Each joint's effort limit (the URDF's), N·m or N.
    pub torque_limit: Vec<f64>,
}

/// Why the loop stopped the arm.
#[derive(Debug, Clone, PartialEq)]
pub enum StopReason {
    /// No joint state arrived for longer than the timeout.
    StateTimeout {
        /// When the last one arrived, s.
        last: f64,
        /// When the watchdog tripped, s.
        at: f64,
    },
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopReason::StateTimeout { last, at } => write!(
                f,
                "no joint state for {:.3} s (the last at {last:.3} s): the watchdog braked the \
                 arm on its measured velocities, then set zero torque",
                at - last
            ),
        }
    }
}

/// What a tick asks of the arm.
#[derive(Debug, Clone, PartialEq)]
pub enum Output<'a> {
    /// No fresh state of every joint yet: command nothing.
    Wait,
    /// Efforts in the arm's joint order.
    Command(&'a [f64]),
    /// The watchdog's brake (efforts in the arm's order).
    Braking(&'a [f64]),
    /// Stopped: zero torque was sent; the node says why and ends.
    Stopped(&'a StopReason),
}

/// What the loop has refused and sent.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Counters {
    /// Joint states refused for their content.
    pub refused: usize,
    /// Joint states from a publisher other than the pinned one.
    pub foreign: usize,
    /// Commands sent.
    pub commands: usize,
    /// Commands that a torque limit cut.
    pub clamped: usize,
    /// Reference trajectories taken.
    pub references: usize,
    /// Reference trajectories refused for their content.
    pub refused_references: usize,
    /// Sum over commands of the squared tracking error `q_ref − q` of every joint, rad².
    pub tracking_sq: f64,
}

impl Counters {
    /// The RMS tracking error over the commands so far, rad (NaN before any).
    pub fn tracking_rms(&self, joints: usize) -> f64 {
        (self.tracking_sq / (self.commands * joints) as f64).sqrt()
    }
}

/// The rows of the telemetry matrix ([`ControlLoop::telemetry`]), one value per joint each.
pub const TELEMETRY_ROWS: [&str; 11] =
    ["q_ref", "qd_ref", "q", "qd", "p", "i", "d", "feedback", "network", "model", "total"];

/// The scalars before the telemetry matrix: the loop's time (s), the learning rate (NaN
/// without networks), learning frozen (0/1), the guard tripped (0/1), commands, refused
/// states, states from a second publisher, commands cut to a limit.
pub const TELEMETRY_SCALARS: [&str; 8] =
    ["time", "learning_rate", "frozen", "diverged", "commands", "refused", "foreign", "clamped"];

/// The node's loop: [`ControlLoop::on_state`] for each joint state, [`ControlLoop::tick`] at
/// the control rate.
pub struct ControlLoop {
    map: JointMap,
    state: ArmState,
    scratch: ArmState,
    last_state: Option<f64>,
    pinned: Option<PublisherId>,
    controller: NodeController,
    reference: ReferenceSource,
    start: Option<f64>,
    q_r: Vec<f64>,
    qd_r: Vec<f64>,
    qdd_r: Vec<f64>,
    tau: Vec<f64>,
    cfg: LoopConfig,
    // When the brake began, and the last state before the gap that tripped it.
    braking_since: Option<(f64, f64)>,
    stopped: Option<StopReason>,
    counters: Counters,
}

impl std::fmt::Debug for ControlLoop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ControlLoop")
            .field("joints", &self.map.names())
            .field("pinned", &self.pinned)
            .field("counters", &self.counters)
            .finish_non_exhaustive()
    }
}

/// A setting out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct ConfigError {
    /// The field.
    pub field: &'static str,
    /// What is wrong.
    pub message: String,
}

impl ControlLoop {
    /// The loop for the arm's `joints` (the URDF's order), its controller and reference.
    ///
    /// # Errors
    /// Sizes that do not match the joints; a timeout, brake or limit that is not positive and
    /// finite.
    pub fn new(
        joints: Vec<String>,
        controller: NodeController,
        reference: ReferenceSource,
        cfg: LoopConfig,
    ) -> Result<ControlLoop, ConfigError> {
        let n = joints.len();
        let bad = |field: &'static str, message: String| Err(ConfigError { field, message });
        if controller.dof() != n || reference.dof() != n {
            return bad("controller", format!("needs {n} joints"));
        }
        if cfg.torque_limit.len() != n
            || cfg.torque_limit.iter().any(|l| !(l.is_finite() && *l > 0.0))
        {
            return bad("torque_limit", format!("needs {n} finite values > 0"));
        }
        if cfg.brake_damping.len() != n
            || cfg.brake_damping.iter().any(|d| !(d.is_finite() && *d >= 0.0))
        {
            return bad("brake_damping", format!("needs {n} finite values ≥ 0"));
        }
        for (field, v) in [("state_timeout", cfg.state_timeout), ("brake_time", cfg.brake_time)] {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, format!("must be positive and finite, got {v}"));
            }
        }
        Ok(ControlLoop {
            map: JointMap::new(joints),
            state: ArmState::zeros(n),
            scratch: ArmState::zeros(n),
            last_state: None,
            pinned: None,
            controller,
            reference,
            start: None,
            q_r: vec![0.0; n],
            qd_r: vec![0.0; n],
            qdd_r: vec![0.0; n],
            tau: vec![0.0; n],
            cfg,
            braking_since: None,
            stopped: None,
            counters: Counters::default(),
        })
    }

    /// Takes a joint state from `publisher` at `now` (s, the node's clock): the first one
    /// accepted pins its publisher, and any other publisher's states are refused from then on.
    ///
    /// # Errors
    /// The state's [`Refusal`], or [`Refusal::Foreign`]; it is counted and not acted on.
    pub fn on_state(
        &mut self,
        m: &JointState,
        publisher: PublisherId,
        now: f64,
    ) -> Result<(), Refusal> {
        if let Some(p) = self.pinned {
            if p != publisher {
                self.counters.foreign += 1;
                return Err(Refusal::Foreign);
            }
        }
        if let Err(e) = self.map.read(m, &mut self.scratch) {
            self.counters.refused += 1;
            return Err(e);
        }
        std::mem::swap(&mut self.state, &mut self.scratch);
        self.pinned = Some(publisher);
        self.last_state = Some(now);
        Ok(())
    }

    /// The arm's joints.
    pub fn dof(&self) -> usize {
        self.tau.len()
    }

    /// The publisher the loop takes states from, once pinned.
    pub fn pinned(&self) -> Option<PublisherId> {
        self.pinned
    }

    /// What was refused and sent.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// The controller (its terms, its learning state).
    pub fn controller(&self) -> &NodeController {
        &self.controller
    }

    /// Applies an operator's setting to the controller.
    ///
    /// # Errors
    /// As [`NodeController::apply`].
    pub fn apply(&mut self, s: &Setting) -> Result<(), String> {
        self.controller.apply(s, self.map.names())
    }

    /// Takes a reference trajectory at `now`, when the reference comes from the topic.
    ///
    /// # Errors
    /// The trajectory's [`Refusal`] (counted, the old reference kept), or
    /// [`Refusal::Unknown`] naming the topic when the loop runs a built-in reference.
    pub fn on_reference(&mut self, m: &JointTrajectory, now: f64) -> Result<(), Refusal> {
        let ReferenceSource::Topic(r) = &mut self.reference else {
            self.counters.refused_references += 1;
            return Err(Refusal::Unknown("the reference topic (a built-in reference runs)".into()));
        };
        // It starts from the reference as it is now (or the measured posture before any).
        if !r.sample(now, &mut self.q_r, &mut self.qd_r, &mut self.qdd_r) {
            self.q_r.copy_from_slice(&self.state.q);
            self.qd_r.fill(0.0);
        }
        match r.take(m, now, &self.q_r, &self.qd_r) {
            Ok(()) => {
                self.counters.references += 1;
                Ok(())
            }
            Err(e) => {
                self.counters.refused_references += 1;
                Err(e)
            }
        }
    }

    /// The telemetry of the last tick into `out` (cleared first): [`TELEMETRY_SCALARS`], then
    /// the [`TELEMETRY_ROWS`] × joints matrix, row by row. Allocation-free once `out` holds
    /// it.
    pub fn telemetry(&self, now: f64, out: &mut Vec<f64>) {
        out.clear();
        let fel = self.controller.fel();
        let st = fel.map(|f| f.status());
        let c = &self.counters;
        out.extend_from_slice(&[
            now,
            fel.map_or(f64::NAN, |f| f.learning_rate()),
            st.as_ref().map_or(0.0, |s| f64::from(u8::from(s.frozen))),
            st.as_ref().map_or(0.0, |s| f64::from(u8::from(s.diverged.is_some()))),
            c.commands as f64,
            c.refused as f64,
            c.foreign as f64,
            c.clamped as f64,
        ]);
        let t = self.controller.terms();
        for row in [
            &self.q_r[..],
            &self.qd_r,
            &self.state.q,
            &self.state.qd,
            t.p,
            t.i,
            t.d,
            t.feedback,
            t.network,
            t.model,
            &self.tau,
        ] {
            out.extend_from_slice(row);
        }
    }

    /// One control tick at `now` (s) of length `dt`.
    ///
    /// # Errors
    /// The controller's own error (named by it).
    pub fn tick(
        &mut self,
        now: f64,
        dt: f64,
    ) -> Result<Output<'_>, neuromotor_control::ControlError> {
        // `if let Some(r) = &self.stopped { return … r }` keeps `self.stopped` borrowed over
        // the rest of the function today (the borrow checker's "problem case 3").
        #[allow(clippy::unnecessary_unwrap)]
        if self.stopped.is_some() {
            return Ok(Output::Stopped(self.stopped.as_ref().expect("checked")));
        }
        let Some(last) = self.last_state else { return Ok(Output::Wait) };
        if now - last > self.cfg.state_timeout || self.braking_since.is_some() {
            // The state before the gap that tripped it: a state that arrives while the brake
            // acts does not call the stop off (the robot's stream was not to be trusted), and
            // the reason names the gap, not that late state.
            let (since, last) = *self.braking_since.get_or_insert((now, last));
            let fade = 1.0 - (now - since) / self.cfg.brake_time;
            if fade <= 0.0 {
                self.tau.fill(0.0);
                self.stopped = Some(StopReason::StateTimeout { last, at: since });
                return Ok(Output::Stopped(self.stopped.as_ref().expect("just set")));
            }
            for j in 0..self.tau.len() {
                let l = self.cfg.torque_limit[j];
                self.tau[j] = (-self.cfg.brake_damping[j] * self.state.qd[j] * fade).clamp(-l, l);
            }
            return Ok(Output::Braking(&self.tau));
        }
        let t = now - *self.start.get_or_insert(now);
        match &mut self.reference {
            ReferenceSource::Builtin(r) => {
                r.sample(t, &mut self.q_r, &mut self.qd_r, &mut self.qdd_r);
            }
            ReferenceSource::Topic(r) => {
                r.hold_at(&self.state.q);
                r.sample(now, &mut self.q_r, &mut self.qd_r, &mut self.qdd_r);
            }
        }
        self.controller.control(
            &State { q: &self.state.q, qd: &self.state.qd },
            &Reference { q: &self.q_r, qd: &self.qd_r, qdd: &self.qdd_r },
            dt,
            &mut self.tau,
        )?;
        let mut cut = false;
        for (t, &l) in self.tau.iter_mut().zip(&self.cfg.torque_limit) {
            if !t.is_finite() {
                *t = 0.0;
                cut = true;
            } else if t.abs() > l {
                *t = t.clamp(-l, l);
                cut = true;
            }
        }
        self.counters.clamped += usize::from(cut);
        self.counters.commands += 1;
        self.counters.tracking_sq +=
            self.q_r.iter().zip(&self.state.q).map(|(r, q)| (r - q).powi(2)).sum::<f64>();
        Ok(Output::Command(&self.tau))
    }
}
