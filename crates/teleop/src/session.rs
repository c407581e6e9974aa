//! One teleoperation session: the simulated arm under PID + feedback-error learning, its
//! reference set by an operator's Cartesian target through inverse kinematics, the learning
//! rate by the operator's pressure — Newton & Xu's Fig. 11 — stepped one control tick at a time.
//!
//! Nothing here knows of a clock or a network: the server paces [`Session::tick`] on the wall
//! clock, the simulated operator and the replay call it as fast as they like, and the same
//! inputs at the same ticks give the same numbers bit for bit.

use nalgebra::Vector3;
use neuromotor_control::{Controller, Fel, FelConfig, ModelFeedforward, Pid, Reference, State};
use neuromotor_invdyn::fit::ModelFile;
use neuromotor_robot::{joint_positions, Plant, SensorConfig, Sensors, Workspace};
use serde::{Deserialize, Serialize};

use crate::arm::{Arm, MAX_JOINTS};
use crate::error::{config, Result};
use crate::task::{Beam, Mode, TaskResult, TaskRun};

/// The longest moving average of the reference, ticks.
pub(crate) const MAX_SMOOTHING: usize = 16;

/// A moving average over the last K values of up to [`MAX_JOINTS`] channels, exact when they
/// are all equal (so a stopped input gives a stopped output, bit for bit).
#[derive(Debug, Clone, Copy)]
struct Boxcar {
    hist: [[f64; MAX_JOINTS]; MAX_SMOOTHING],
    k: usize,
    at: usize,
}

impl Boxcar {
    fn filled(k: usize, v: &[f64]) -> Self {
        let mut row = [0.0; MAX_JOINTS];
        row[..v.len()].copy_from_slice(v);
        Boxcar { hist: [row; MAX_SMOOTHING], k, at: 0 }
    }

    fn push(&mut self, v: &[f64], out: &mut [f64]) {
        self.hist[self.at][..v.len()].copy_from_slice(v);
        self.at = (self.at + 1) % self.k;
        for (i, o) in out.iter_mut().enumerate() {
            let first = self.hist[0][i];
            let (mut sum, mut same) = (0.0, true);
            for h in &self.hist[..self.k] {
                sum += h[i];
                same &= h[i] == first;
            }
            *o = if same { first } else { sum / self.k as f64 };
        }
    }
}

/// Settings of a session.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SessionConfig {
    /// Control period, s (Newton & Xu: 25 Hz).
    pub dt: f64,
    /// The networks' learning rate at full pressure; the rate is `pressure × this`.
    pub max_learning_rate: f64,
    /// Length K (ticks) of each of the two moving averages that smooth the IK solution of the
    /// operator's target into the joint reference — a triangular filter 2K − 1 ticks wide —
    /// its velocity and acceleration taken by differences. When the target stops, the
    /// reference stops exactly 2K − 1 ticks later, so the networks' sgn(q̇) input is 0 at rest.
    pub reference_ticks: usize,
    /// The sensor chain (noise, encoder, low-pass).
    pub sensors: SensorConfig,
    /// Seed of the networks' initial weights (the sensors have their own).
    pub seed: u64,
    /// Transmission delay of the operator's hand to the arm, s (Newton & Xu §5.1: their
    /// loop's 50 ms): a target reaches the arm's inverse kinematics this long after it is
    /// given, rounded to whole ticks; the operator sees the arm as it is. One way, it stands
    /// for the round trip. 0 by default.
    #[serde(default)]
    pub delay: f64,
}

impl Default for SessionConfig {
    /// The SM² runs' settings: 25 Hz, the sensors of `reproduce newton-xu` (4 Hz low-pass),
    /// learning rate 0.01 at full pressure (their rate), a reference smoothed by two 4-tick
    /// moving averages (0.28 s wide, a lag of 0.12 s).
    fn default() -> Self {
        SessionConfig {
            dt: 0.04,
            max_learning_rate: 0.01,
            reference_ticks: 4,
            sensors: SensorConfig {
                position_noise: 2e-4,
                velocity_noise: 2e-3,
                encoder_resolution: Some(1e-5),
                lowpass_cutoff_hz: Some(4.0),
                seed: 7,
            },
            seed: 1,
            delay: 0.0,
        }
    }
}

/// The longest transmission delay a session takes, s.
pub const MAX_DELAY: f64 = 10.0;

impl SessionConfig {
    /// The transmission delay in whole ticks.
    pub fn delay_ticks(&self) -> u64 {
        (self.delay / self.dt).round() as u64
    }

    /// Checks every field.
    ///
    /// # Errors
    /// The first bad field, named.
    pub fn validate(&self) -> Result<()> {
        if !(self.dt > 0.0 && self.dt <= 1.0) {
            return Err(config("session.dt", format!("must be in (0, 1] s, got {}", self.dt)));
        }
        if !(self.max_learning_rate >= 0.0 && self.max_learning_rate.is_finite()) {
            return Err(config("session.max_learning_rate", "must be finite and ≥ 0"));
        }
        if !(self.delay >= 0.0 && self.delay <= MAX_DELAY) {
            return Err(config(
                "session.delay",
                format!("must be 0 to {MAX_DELAY} s, got {}", self.delay),
            ));
        }
        if !(1..=MAX_SMOOTHING).contains(&self.reference_ticks) {
            return Err(config(
                "session.reference_ticks",
                format!("must be 1 to {MAX_SMOOTHING}, got {}", self.reference_ticks),
            ));
        }
        Ok(())
    }
}

/// What an operator does, applied at the start of a tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Input {
    /// The hand controller's position: the tool's Cartesian target, world frame, m.
    Target {
        /// x.
        x: f64,
        /// y.
        y: f64,
        /// z.
        z: f64,
    },
    /// Pressure on the transducer, 0 (none: nothing is learnt) to 1.
    Pressure {
        /// The pressure.
        value: f64,
    },
    /// The reset button: the networks' initial weights.
    Reset,
    /// Switches the networks in (PID + NN) or out (PID).
    Network {
        /// In.
        on: bool,
    },
    /// Starts a timed beam-task run under `mode` (switching the networks accordingly).
    StartTask {
        /// Controller.
        mode: Mode,
    },
    /// Abandons the run in progress.
    StopTask,
    /// Loads saved weights (one vector per joint).
    Weights {
        /// The weights.
        weights: Vec<Vec<f64>>,
    },
}

impl Input {
    /// Checks what can be checked without a session: every number finite, a target within
    /// `2 × reach + 1` m of the origin on each axis, a pressure in [0, 1].
    ///
    /// # Errors
    /// The field that is wrong.
    pub fn validate(&self, reach: f64) -> Result<()> {
        match self {
            Input::Target { x, y, z } => {
                for (name, v) in [("x", x), ("y", y), ("z", z)] {
                    if !v.is_finite() {
                        return Err(config(format!("target.{name}"), "must be a finite number"));
                    }
                }
                let far = 2.0 * reach + 1.0;
                if x.abs() > far || y.abs() > far || z.abs() > far {
                    return Err(config(
                        "target",
                        format!("({x}, {y}, {z}) m is outside the ±{far:.2} m box around the arm"),
                    ));
                }
                Ok(())
            }
            Input::Pressure { value } => {
                if !(*value >= 0.0 && *value <= 1.0) {
                    return Err(config(
                        "pressure.value",
                        format!("must be in [0, 1], got {value}"),
                    ));
                }
                Ok(())
            }
            Input::Weights { weights } => {
                for (j, w) in weights.iter().enumerate() {
                    if let Some(k) = w.iter().position(|v| !v.is_finite()) {
                        return Err(config(format!("weights[{j}][{k}]"), "must be finite"));
                    }
                }
                Ok(())
            }
            Input::Reset | Input::Network { .. } | Input::StartTask { .. } | Input::StopTask => {
                Ok(())
            }
        }
    }
}

/// An operator input whose values have been checked ([`Input::validate`]) for an arm of a
/// given reach: what the server queues for the loop thread, so that [`Session::apply_valid`]
/// does not check them again.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidInput {
    input: Input,
    reach: f64,
}

impl ValidInput {
    /// Checks `input`'s values for an arm of reach `reach` (m).
    ///
    /// # Errors
    /// As [`Input::validate`].
    pub fn new(input: Input, reach: f64) -> Result<Self> {
        input.validate(reach)?;
        Ok(ValidInput { input, reach })
    }

    /// The input.
    pub fn input(&self) -> &Input {
        &self.input
    }
}

/// What the session reports each tick; fixed-size, so publishing it allocates nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Telemetry {
    /// Tick index.
    pub tick: u64,
    /// Time, s.
    pub t: f64,
    /// Joints in use.
    pub dof: usize,
    /// True link positions, rad.
    pub q: [f64; MAX_JOINTS],
    /// Reference positions, rad.
    pub q_ref: [f64; MAX_JOINTS],
    /// Tracking error `q_ref − q`, rad.
    pub error: [f64; MAX_JOINTS],
    /// Network torque, N·m.
    pub network: [f64; MAX_JOINTS],
    /// Feedback torque, N·m.
    pub feedback: [f64; MAX_JOINTS],
    /// The tool, m.
    pub tool: [f64; 3],
    /// The tool at the reference posture, m.
    pub tool_ref: [f64; 3],
    /// The joint origins and the tool point at the true posture, m (the first `dof + 1`).
    pub points: [[f64; 3]; MAX_JOINTS + 1],
    /// The same at the reference posture, m.
    pub points_ref: [[f64; 3]; MAX_JOINTS + 1],
    /// The operator's target, m.
    pub target: [f64; 3],
    /// Whether the target is within reach (an unreachable one leaves the reference where it
    /// was).
    pub reachable: bool,
    /// Pressure, 0–1.
    pub pressure: f64,
    /// Learning rate in force.
    pub learning_rate: f64,
    /// Networks switched in.
    pub network_on: bool,
    /// Network updates since the last reset.
    pub updates: u64,
    /// Whether the divergence guard has tripped.
    pub diverged: bool,
    /// Index into the task's sequence of the mark to touch next, when a run is on.
    pub task_next: Option<usize>,
    /// Time of the run in progress, s.
    pub task_elapsed: f64,
    /// Mode of the run in progress.
    pub task_mode: Option<Mode>,
}

/// The session.
#[derive(Debug)]
pub struct Session {
    arm: Arm,
    cfg: SessionConfig,
    plant: Box<dyn Plant>,
    fel: Fel,
    sensors: Sensors,
    ws: Workspace,
    beam: Beam,
    tick: u64,
    goal: Vec<f64>,
    solved: Vec<f64>,
    r: Vec<f64>,
    rd: Vec<f64>,
    rdd: Vec<f64>,
    smooth: [Boxcar; 2],
    mid: Vec<f64>,
    prev_r: Vec<f64>,
    prev_rd: Vec<f64>,
    qm: Vec<f64>,
    qdm: Vec<f64>,
    tau: Vec<f64>,
    pts: Vec<Vector3<f64>>,
    pts_ref: Vec<Vector3<f64>>,
    target: Vector3<f64>,
    reachable: bool,
    pressure: f64,
    tool: Vector3<f64>,
    tool_ref: Vector3<f64>,
    task: Option<TaskRun>,
    finished: Option<TaskResult>,
    /// A fitted model as feedforward under the networks and the PID, with its file (for the
    /// recording) and its torque at this tick.
    feedforward: Option<(Box<ModelFile>, ModelFeedforward, Vec<f64>)>,
    /// Targets on their way to the arm: (the tick they arrive, the target).
    in_transit: std::collections::VecDeque<(u64, Vector3<f64>)>,
}

impl Session {
    /// A session on `arm`: the arm at home, the target on its tool, no pressure.
    ///
    /// # Errors
    /// A bad setting; an arm the controller or the beam cannot be set up on.
    pub fn new(arm: Arm, cfg: SessionConfig) -> Result<Session> {
        cfg.validate()?;
        let n = arm.dof();
        let plant = arm.plant()?;
        let limit = arm.gains.torque_limit.clone();
        let fcfg = FelConfig::newton_xu(limit, 0.0, cfg.seed);
        let mut fel = Fel::new(Pid::new(arm.gains.clone())?, arm.evaluator()?, fcfg)?;
        calibrate(&mut fel, &arm, cfg.dt, cfg.seed)?;
        let mut ws = Workspace::new(&arm.chain);
        let tool = neuromotor_robot::tool_position(&arm.chain, &mut ws, &arm.home)?;
        let beam = Beam::for_arm(&arm)?;
        let z = || vec![0.0; n];
        let mut s = Session {
            sensors: Sensors::new(cfg.sensors, n)?,
            plant,
            fel,
            beam,
            tick: 0,
            goal: arm.home.clone(),
            solved: z(),
            r: arm.home.clone(),
            rd: z(),
            rdd: z(),
            smooth: [
                Boxcar::filled(cfg.reference_ticks, &arm.home),
                Boxcar::filled(cfg.reference_ticks, &arm.home),
            ],
            mid: arm.home.clone(),
            prev_r: arm.home.clone(),
            prev_rd: z(),
            qm: z(),
            qdm: z(),
            tau: z(),
            pts: vec![Vector3::zeros(); n + 1],
            pts_ref: vec![Vector3::zeros(); n + 1],
            target: tool,
            reachable: true,
            pressure: 0.0,
            tool,
            tool_ref: tool,
            task: None,
            finished: None,
            feedforward: None,
            in_transit: std::collections::VecDeque::with_capacity(cfg.delay_ticks() as usize + 16),
            ws,
            cfg,
            arm,
        };
        s.fel.set_learning_rate(0.0)?;
        s.forward()?;
        Ok(s)
    }

    /// The session with a fitted model as feedforward: each tick's torque is the model's at
    /// the reference plus the networks' and the PID's (saturated at the arm's limits), its
    /// joints matched to the arm's by name.
    ///
    /// # Errors
    /// A model whose joints are not the arm's (named) or that predicts other than torques.
    pub fn with_feedforward(mut self, file: ModelFile) -> Result<Session> {
        let names: Vec<String> = self.arm.chain.joints().iter().map(|j| j.name.clone()).collect();
        let model = ModelFeedforward::new(&file, &names)?;
        self.feedforward = Some((Box::new(file), model, vec![0.0; names.len()]));
        Ok(self)
    }

    /// The model file of the feedforward, if the session has one.
    pub fn feedforward(&self) -> Option<&ModelFile> {
        self.feedforward.as_ref().map(|f| &*f.0)
    }

    /// The arm.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }

    /// The settings.
    pub fn config(&self) -> &SessionConfig {
        &self.cfg
    }

    /// The beam of the task.
    pub fn beam(&self) -> &Beam {
        &self.beam
    }

    /// The controller.
    pub fn controller(&self) -> &Fel {
        &self.fel
    }

    /// Ticks run.
    pub fn ticks(&self) -> u64 {
        self.tick
    }

    /// Time, s.
    pub fn time(&self) -> f64 {
        self.tick as f64 * self.cfg.dt
    }

    /// The tool's position, m.
    pub fn tool(&self) -> Vector3<f64> {
        self.tool
    }

    /// The operator's target, m.
    pub fn target(&self) -> Vector3<f64> {
        self.target
    }

    /// The true link positions, rad.
    pub fn q(&self) -> &[f64] {
        self.plant.q()
    }

    /// The true link velocities, rad/s.
    pub fn qd(&self) -> &[f64] {
        self.plant.qd()
    }

    /// Whether a timed run is on.
    pub fn task(&self) -> Option<&TaskRun> {
        self.task.as_ref()
    }

    /// The run that finished at the last tick, taken.
    pub fn take_finished(&mut self) -> Option<TaskResult> {
        self.finished.take()
    }

    /// Checks an input without applying it: every number finite and in range (a target
    /// within the arm's reach bound of its first joint, a pressure in [0, 1], weights of the
    /// networks' sizes).
    ///
    /// # Errors
    /// The field that is wrong.
    pub fn check(&self, input: &Input) -> Result<()> {
        input.validate(self.arm.reach)?;
        self.check_sizes(input)
    }

    /// What only the session can check: weights of the networks' sizes.
    fn check_sizes(&self, input: &Input) -> Result<()> {
        if let Input::Weights { weights } = input {
            let counts = self.fel.weight_counts();
            if weights.len() != counts.len() {
                return Err(config(
                    "weights",
                    format!("{} networks for {} joints", weights.len(), counts.len()),
                ));
            }
            for (j, (w, n)) in weights.iter().zip(&counts).enumerate() {
                if w.len() != *n {
                    return Err(config(
                        format!("weights[{j}]"),
                        format!("{} weights where the network has {n}", w.len()),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Applies an operator input (checked first; a bad one changes nothing). A target is
    /// solved by inverse kinematics from the present reference; out of reach, the reference
    /// stays where it was and the session reports the target unreachable. With the SM²'s
    /// closed-form IK this allocates nothing.
    ///
    /// # Errors
    /// As [`Session::check`].
    pub fn apply(&mut self, input: &Input) -> Result<()> {
        self.check(input)?;
        self.act(input)
    }

    /// [`Session::apply`] of an input whose values were checked where it entered (the
    /// server's door): only what the session alone can check is checked here.
    ///
    /// # Errors
    /// The input was checked for an arm of another reach; weights of the wrong sizes.
    pub fn apply_valid(&mut self, input: &ValidInput) -> Result<()> {
        if input.reach != self.arm.reach {
            return Err(config(
                "input",
                format!(
                    "checked for a reach of {} m, not this arm's {}",
                    input.reach, self.arm.reach
                ),
            ));
        }
        self.check_sizes(&input.input)?;
        self.act(&input.input)
    }

    /// The arm's goal posture for `target` (kept where it is when the target is out of reach).
    fn aim(&mut self, target: Vector3<f64>) {
        self.reachable = self.arm.solve(&mut self.ws, &target, &self.goal, &mut self.solved);
        if self.reachable {
            self.goal.copy_from_slice(&self.solved);
        }
    }

    /// Carries out a checked input.
    fn act(&mut self, input: &Input) -> Result<()> {
        match input {
            Input::Target { x, y, z } => {
                self.target = Vector3::new(*x, *y, *z);
                let d = self.cfg.delay_ticks();
                if d == 0 {
                    self.aim(self.target);
                } else {
                    self.in_transit.push_back((self.tick + d, self.target));
                }
            }
            Input::Pressure { value } => {
                self.pressure = *value;
                self.fel.set_learning_rate(value * self.cfg.max_learning_rate)?;
            }
            Input::Reset => self.fel.reset_weights(),
            Input::Network { on } => self.fel.set_network_enabled(*on),
            Input::StartTask { mode } => {
                self.fel.set_network_enabled(*mode == Mode::PidNn);
                self.task = Some(TaskRun::new(*mode));
            }
            Input::StopTask => self.task = None,
            Input::Weights { weights } => self.fel.set_weights(weights)?,
        }
        Ok(())
    }

    /// One control tick: the reference filter moves toward the IK goal, the sensors measure,
    /// the controller (learning at the pressure's rate) computes the torques, the plant moves
    /// by one period, and the task timer is fed. Allocates nothing.
    ///
    /// # Errors
    /// From the controller or the plant.
    pub fn tick(&mut self) -> Result<()> {
        let dt = self.cfg.dt;
        while let Some(&(due, target)) = self.in_transit.front() {
            if due > self.tick {
                break;
            }
            self.in_transit.pop_front();
            self.aim(target);
        }
        self.smooth[0].push(&self.goal, &mut self.mid);
        self.smooth[1].push(&self.mid, &mut self.r);
        for i in 0..self.r.len() {
            self.rd[i] = (self.r[i] - self.prev_r[i]) / dt;
            self.rdd[i] = (self.rd[i] - self.prev_rd[i]) / dt;
        }
        self.prev_r.copy_from_slice(&self.r);
        self.prev_rd.copy_from_slice(&self.rd);
        self.sensors.measure(self.plant.q(), self.plant.qd(), dt, &mut self.qm, &mut self.qdm);
        self.fel.control(
            &State { q: &self.qm, qd: &self.qdm },
            &Reference { q: &self.r, qd: &self.rd, qdd: &self.rdd },
            dt,
            &mut self.tau,
        )?;
        if let Some((_, model, ff)) = &mut self.feedforward {
            model.torque(&self.r, &self.rd, &self.rdd, ff)?;
            let limit = &self.arm.gains.torque_limit;
            for j in 0..self.tau.len() {
                let f = if ff[j].is_finite() { ff[j] } else { 0.0 };
                self.tau[j] = (self.tau[j] + f).clamp(-limit[j], limit[j]);
            }
        }
        self.plant.step(&self.tau, dt)?;
        self.tick += 1;
        self.forward()?;
        if let Some(run) = &mut self.task {
            let t = self.tick as f64 * dt;
            if let Some(done) = run.update(&self.beam, t, dt, &self.tool, &self.target) {
                self.finished = Some(done);
                self.task = None;
            }
        }
        Ok(())
    }

    /// The joint origins and tool point at the true and reference postures.
    fn forward(&mut self) -> Result<()> {
        let n = self.goal.len();
        joint_positions(&self.arm.chain, &mut self.ws, &self.r, &mut self.pts_ref)?;
        self.tool_ref = self.pts_ref[n];
        joint_positions(&self.arm.chain, &mut self.ws, self.plant.q(), &mut self.pts)?;
        self.tool = self.pts[n];
        Ok(())
    }

    /// The joint origins and the tool point (world frame) at the true posture, computed by
    /// the last tick.
    pub fn points(&self) -> &[Vector3<f64>] {
        &self.pts
    }

    /// Fills `out` with this tick's report. Allocates nothing.
    pub fn telemetry(&self, out: &mut Telemetry) {
        let n = self.goal.len();
        let q = self.plant.q();
        let terms = self.fel.terms();
        out.tick = self.tick;
        out.t = self.time();
        out.dof = n;
        for i in 0..MAX_JOINTS {
            let on = i < n;
            out.q[i] = if on { q[i] } else { 0.0 };
            out.q_ref[i] = if on { self.r[i] } else { 0.0 };
            out.error[i] = if on { self.r[i] - q[i] } else { 0.0 };
            out.network[i] = if on { terms.network[i] } else { 0.0 };
            out.feedback[i] = if on { terms.feedback[i] } else { 0.0 };
        }
        for k in 0..=MAX_JOINTS {
            out.points[k] = self.pts.get(k).map_or([0.0; 3], |p| (*p).into());
            out.points_ref[k] = self.pts_ref.get(k).map_or([0.0; 3], |p| (*p).into());
        }
        out.tool = self.tool.into();
        out.tool_ref = self.tool_ref.into();
        out.target = self.target.into();
        out.reachable = self.reachable;
        out.pressure = self.pressure;
        out.learning_rate = self.fel.learning_rate();
        out.network_on = self.fel.network_enabled();
        let st = self.fel.status();
        out.updates = st.updates;
        out.diverged = st.diverged.is_some();
        out.task_next = self.task.as_ref().map(|r| r.next);
        out.task_elapsed = self.task.as_ref().map_or(0.0, |r| r.elapsed(self.time()));
        out.task_mode = self.task.as_ref().map(|r| r.mode);
    }

    /// A zeroed report to fill.
    pub fn blank_telemetry() -> Telemetry {
        Telemetry {
            tick: 0,
            t: 0.0,
            dof: 0,
            q: [0.0; MAX_JOINTS],
            q_ref: [0.0; MAX_JOINTS],
            error: [0.0; MAX_JOINTS],
            network: [0.0; MAX_JOINTS],
            feedback: [0.0; MAX_JOINTS],
            tool: [0.0; 3],
            tool_ref: [0.0; 3],
            points: [[0.0; 3]; MAX_JOINTS + 1],
            points_ref: [[0.0; 3]; MAX_JOINTS + 1],
            target: [0.0; 3],
            reachable: true,
            pressure: 0.0,
            learning_rate: 0.0,
            network_on: true,
            updates: 0,
            diverged: false,
            task_next: None,
            task_elapsed: 0.0,
            task_mode: None,
        }
    }
}

/// The input scales from an exploratory motion before any learning (as every Newton–Xu run
/// has them): 3000 ticks of random cycloidal moves between postures within the middle half of
/// each joint's range around home, at 0.6 × each joint's velocity limit (0.6 rad/s where it has
/// none) — the speeds an operator drives at.
fn calibrate(fel: &mut Fel, arm: &Arm, dt: f64, seed: u64) -> Result<()> {
    use neuromotor_control::{motion_box, velocity_bounds, JointBox, RandomMoves};
    let limits = motion_box(&arm.chain, &arm.home);
    let vmax = velocity_bounds(&arm.chain, 0.6);
    let mut moves = RandomMoves::new(JointBox { limits }, &vmax, 0.5, &arm.home, seed ^ 0x5eed)?;
    fel.calibrate_along(&mut moves, dt, 3000);
    Ok(())
}
