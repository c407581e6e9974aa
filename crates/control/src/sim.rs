//! Running a controller on a plant: a simulation runner (plant at its fine step, controller at
//! the control rate, the sensor chain between them, every term logged), a real-time runner that
//! holds a fixed period on the wall clock, and a libfranka-style callback API.

use std::time::{Duration, Instant};

use neuromotor_robot::{Plant, SensorConfig, Sensors};

use crate::controller::{Controller, Reference, State};
use crate::error::{config, Result};
use crate::trajectory::Trajectory;

/// Settings of a run.
#[derive(Debug, Clone, Copy)]
pub struct RunConfig {
    /// Control period, s (0.04 for 25 Hz).
    pub dt: f64,
    /// Duration, s (a finite trajectory may end sooner).
    pub duration: f64,
    /// The sensor chain between plant and controller.
    pub sensors: SensorConfig,
    /// Keep the per-tick log.
    pub log: bool,
}

/// Per-tick log, each field `ticks × dof` row-major.
#[derive(Debug, Clone, Default)]
pub struct Log {
    /// Time of each tick, s.
    pub t: Vec<f64>,
    /// Reference positions.
    pub q_ref: Vec<f64>,
    /// True link positions.
    pub q: Vec<f64>,
    /// Measured (filtered) positions.
    pub q_measured: Vec<f64>,
    /// Feedback torque.
    pub feedback: Vec<f64>,
    /// Network torque.
    pub network: Vec<f64>,
    /// Torque sent.
    pub total: Vec<f64>,
}

/// The outcome of a run.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Mean squared tracking error per joint (reference − true link position), rad².
    pub mse: Vec<f64>,
    /// Mean absolute feedback torque per joint, N·m.
    pub mean_feedback: Vec<f64>,
    /// Ticks run.
    pub ticks: usize,
    /// Simulated seconds.
    pub sim_time: f64,
    /// Wall-clock seconds.
    pub wall_time: f64,
    /// The log (empty unless asked for).
    pub log: Log,
}

/// The buffers and sensor chain of one loop, and the part of a tick both runners share:
/// sample the reference, measure, run the controller.
struct Loop {
    sensors: Sensors,
    qr: Vec<f64>,
    qdr: Vec<f64>,
    qddr: Vec<f64>,
    qm: Vec<f64>,
    qdm: Vec<f64>,
    tau: Vec<f64>,
}

impl Loop {
    fn new(
        plant: &dyn Plant,
        controller: &dyn Controller,
        trajectory: &dyn Trajectory,
        cfg: &RunConfig,
    ) -> Result<Self> {
        let n = plant.dof();
        if controller.dof() != n || trajectory.dof() != n {
            return Err(config(
                "run",
                format!(
                    "plant has {n} joints, controller {}, trajectory {}",
                    controller.dof(),
                    trajectory.dof()
                ),
            ));
        }
        if !(cfg.dt > 0.0 && cfg.dt.is_finite() && cfg.duration >= 0.0) {
            return Err(config("run.dt", "control period must be positive and the duration ≥ 0"));
        }
        let z = || vec![0.0; n];
        Ok(Loop {
            sensors: Sensors::new(cfg.sensors, n)?,
            qr: z(),
            qdr: z(),
            qddr: z(),
            qm: z(),
            qdm: z(),
            tau: z(),
        })
    }

    /// Reference, measurement and control for the tick at `t`; the torques are in `self.tau`.
    /// Returns whether the trajectory goes on.
    fn control(
        &mut self,
        plant: &dyn Plant,
        controller: &mut dyn Controller,
        trajectory: &mut dyn Trajectory,
        t: f64,
        dt: f64,
    ) -> Result<bool> {
        let more = trajectory.sample(t, &mut self.qr, &mut self.qdr, &mut self.qddr);
        self.sensors.measure(plant.q(), plant.qd(), dt, &mut self.qm, &mut self.qdm);
        controller.control(
            &State { q: &self.qm, qd: &self.qdm },
            &Reference { q: &self.qr, qd: &self.qdr, qdd: &self.qddr },
            dt,
            &mut self.tau,
        )?;
        Ok(more)
    }
}

/// Runs `controller` on `plant` along `trajectory` in simulated time.
pub fn simulate(
    plant: &mut dyn Plant,
    controller: &mut dyn Controller,
    trajectory: &mut dyn Trajectory,
    cfg: &RunConfig,
) -> Result<RunResult> {
    let n = plant.dof();
    let mut lp = Loop::new(plant, controller, trajectory, cfg)?;
    let mut se = vec![0.0; n];
    let mut fb = vec![0.0; n];
    let ticks = (cfg.duration / cfg.dt).round() as usize;
    let mut log = Log::default();
    let wall = Instant::now();
    let mut done = 0;
    for k in 0..ticks {
        let t = k as f64 * cfg.dt;
        let more = lp.control(plant, controller, trajectory, t, cfg.dt)?;
        for j in 0..n {
            let e = lp.qr[j] - plant.q()[j];
            se[j] += e * e;
            fb[j] += controller.terms().feedback[j].abs();
        }
        if cfg.log {
            let terms = controller.terms();
            log.t.push(t);
            log.q_ref.extend_from_slice(&lp.qr);
            log.q.extend_from_slice(plant.q());
            log.q_measured.extend_from_slice(&lp.qm);
            log.feedback.extend_from_slice(terms.feedback);
            log.network.extend_from_slice(terms.network);
            log.total.extend_from_slice(terms.total);
        }
        plant.step(&lp.tau, cfg.dt)?;
        done += 1;
        if !more {
            break;
        }
    }
    let d = done.max(1) as f64;
    Ok(RunResult {
        mse: se.iter().map(|s| s / d).collect(),
        mean_feedback: fb.iter().map(|s| s / d).collect(),
        ticks: done,
        sim_time: done as f64 * cfg.dt,
        wall_time: wall.elapsed().as_secs_f64(),
        log,
    })
}

/// What a real-time run measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RealtimeStats {
    /// Ticks run (the watchdog's stop ticks not included).
    pub ticks: usize,
    /// Ticks whose work ended after their deadline.
    pub missed: usize,
    /// Largest lateness, s.
    pub worst_lateness: f64,
    /// RMS of how late each tick started after its slot `k · dt` began (the wake-up jitter),
    /// s.
    pub start_jitter_rms: f64,
    /// The largest such start delay, s.
    pub start_jitter_max: f64,
    /// The tick at which the watchdog stopped the arm, if it did.
    pub watchdog: Option<usize>,
    /// Ticks of the watchdog's safe stop.
    pub stop_ticks: usize,
}

/// How the watchdog stops the arm.
#[derive(Debug, Clone, PartialEq)]
pub enum SafeStop {
    /// Zero torque on every joint, from the tripping tick on: the drives are off (an arm with
    /// holding brakes engages them; one without falls under gravity).
    ZeroTorque,
    /// A damping brake: `τᵢ = −dᵢ q̇ᵢ` on the measured velocities until every joint turns
    /// slower than 0.01 rad/s (at most 2 s), then zero torque.
    Brake {
        /// Damping per joint, N·m·s/rad.
        damping: Vec<f64>,
    },
}

/// A watchdog on the real-time loop: when a tick's work ends more than `bound` after its
/// deadline (a stalled controller, a blocked thread), the loop stops calling the controller
/// and stops the arm as `stop` says.
#[derive(Debug, Clone, PartialEq)]
pub struct Watchdog {
    /// Overrun past a deadline that trips the watchdog.
    pub bound: Duration,
    /// What it then does.
    pub stop: SafeStop,
}

/// The time source of [`run_realtime_with`]: the wall clock in use, a simulated one in tests.
pub trait Clock {
    /// Time since the run started.
    fn elapsed(&mut self) -> Duration;
    /// Waits `d`.
    fn sleep(&mut self, d: Duration);
}

/// The wall clock: [`Instant`] and [`std::thread::sleep`].
#[derive(Debug, Clone, Copy)]
pub struct WallClock {
    start: Instant,
}

impl WallClock {
    /// A clock started now.
    pub fn start() -> Self {
        WallClock { start: Instant::now() }
    }
}

impl Clock for WallClock {
    fn elapsed(&mut self) -> Duration {
        self.start.elapsed()
    }
    fn sleep(&mut self, d: Duration) {
        std::thread::sleep(d);
    }
}

/// Runs the loop against the wall clock: each tick starts at `k · dt` and must finish before
/// `(k + 1) · dt`; late ticks are counted, not skipped. The plant is simulated in the tick.
pub fn run_realtime(
    plant: &mut dyn Plant,
    controller: &mut dyn Controller,
    trajectory: &mut dyn Trajectory,
    cfg: &RunConfig,
) -> Result<RealtimeStats> {
    run_realtime_with(plant, controller, trajectory, cfg, &mut WallClock::start())
}

/// As [`run_realtime`], against `clock`: a tick whose work ends after its deadline
/// `(k + 1) · dt` is counted as missed with its lateness, and the next tick starts at once;
/// otherwise the loop sleeps until the deadline.
pub fn run_realtime_with(
    plant: &mut dyn Plant,
    controller: &mut dyn Controller,
    trajectory: &mut dyn Trajectory,
    cfg: &RunConfig,
    clock: &mut dyn Clock,
) -> Result<RealtimeStats> {
    run_realtime_watched(plant, controller, trajectory, cfg, clock, None)
}

/// As [`run_realtime_with`], with a watchdog: when a tick's work ends more than
/// `watchdog.bound` past its deadline, the run stops calling the controller, stops the arm
/// by `watchdog.stop` (ticks paced as before) and returns, the tripping tick in
/// [`RealtimeStats::watchdog`].
///
/// # Errors
/// Mismatched sizes; a brake with the wrong number of joints; the controller's and plant's.
// Over 80 lines: a tick — wait for the deadline, measure, control, step,
// check the watchdog — is one loop body whose timing would be harder to audit spread out.
pub fn run_realtime_watched(
    plant: &mut dyn Plant,
    controller: &mut dyn Controller,
    trajectory: &mut dyn Trajectory,
    cfg: &RunConfig,
    clock: &mut dyn Clock,
    watchdog: Option<&Watchdog>,
) -> Result<RealtimeStats> {
    let mut lp = Loop::new(plant, controller, trajectory, cfg)?;
    if let Some(Watchdog { stop: SafeStop::Brake { damping }, .. }) = watchdog {
        if damping.len() != plant.dof() || damping.iter().any(|d| !(d.is_finite() && *d >= 0.0)) {
            return Err(config(
                "watchdog.damping",
                format!("needs {} finite values ≥ 0", plant.dof()),
            ));
        }
    }
    let ticks = (cfg.duration / cfg.dt).round() as usize;
    let period = Duration::from_secs_f64(cfg.dt);
    let mut stats = RealtimeStats {
        ticks: 0,
        missed: 0,
        worst_lateness: 0.0,
        start_jitter_rms: 0.0,
        start_jitter_max: 0.0,
        watchdog: None,
        stop_ticks: 0,
    };
    let mut sum_sq = 0.0;
    // Sleeps until the end of slot `k`, counting a miss when already past it.
    let pace = |k: usize, stats: &mut RealtimeStats, clock: &mut dyn Clock| -> Duration {
        let deadline = period * (k as u32 + 1);
        let now = clock.elapsed();
        if now > deadline {
            stats.missed += 1;
            stats.worst_lateness = stats.worst_lateness.max((now - deadline).as_secs_f64());
            now - deadline
        } else {
            clock.sleep(deadline - now);
            Duration::ZERO
        }
    };
    let mut k = 0;
    while k < ticks {
        let late = clock.elapsed().saturating_sub(period * k as u32).as_secs_f64();
        sum_sq += late * late;
        stats.start_jitter_max = stats.start_jitter_max.max(late);
        let more = lp.control(plant, controller, trajectory, k as f64 * cfg.dt, cfg.dt)?;
        plant.step(&lp.tau, cfg.dt)?;
        stats.ticks += 1;
        let over = pace(k, &mut stats, clock);
        k += 1;
        if let Some(w) = watchdog.filter(|w| over > w.bound) {
            stats.watchdog = Some(k - 1);
            // The safe stop: no controller from here on.
            let max_stop = (2.0 / cfg.dt).ceil() as usize;
            for _ in 0..max_stop {
                match &w.stop {
                    SafeStop::ZeroTorque => lp.tau.iter_mut().for_each(|t| *t = 0.0),
                    SafeStop::Brake { damping } => {
                        lp.sensors.measure(plant.q(), plant.qd(), cfg.dt, &mut lp.qm, &mut lp.qdm);
                        for ((t, d), v) in lp.tau.iter_mut().zip(damping).zip(&lp.qdm) {
                            *t = if v.is_finite() { -d * v } else { 0.0 };
                        }
                    }
                }
                plant.step(&lp.tau, cfg.dt)?;
                stats.stop_ticks += 1;
                pace(k, &mut stats, clock);
                k += 1;
                let moving = plant.qd().iter().any(|v| v.abs() >= 0.01);
                if matches!(w.stop, SafeStop::ZeroTorque) || !moving {
                    break;
                }
            }
            lp.tau.iter_mut().for_each(|t| *t = 0.0);
            break;
        }
        if !more {
            break;
        }
    }
    stats.start_jitter_rms = (sum_sq / stats.ticks.max(1) as f64).sqrt();
    Ok(stats)
}

/// The robot state handed to a callback.
#[derive(Debug, Clone, Copy)]
pub struct RobotState<'a> {
    /// Measured joint positions.
    pub q: &'a [f64],
    /// Measured joint velocities.
    pub qd: &'a [f64],
    /// Time since the start, s.
    pub time: f64,
}

/// Torques returned by a callback (up to 8 joints, no allocation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Torques {
    values: [f64; 8],
    len: usize,
}

impl Torques {
    /// From a slice (at most 8 values).
    pub fn new(v: &[f64]) -> Self {
        let mut values = [0.0; 8];
        let len = v.len().min(8);
        values[..len].copy_from_slice(&v[..len]);
        Torques { values, len }
    }

    /// The values.
    pub fn as_slice(&self) -> &[f64] {
        &self.values[..self.len]
    }
}

/// libfranka-style control: `callback(&state, dt) -> torques` every `cfg.dt` for
/// `cfg.duration` seconds of simulated time.
pub fn run_callback(
    plant: &mut dyn Plant,
    cfg: &RunConfig,
    mut callback: impl FnMut(&RobotState<'_>, f64) -> Torques,
) -> Result<usize> {
    let n = plant.dof();
    if n > 8 {
        return Err(config("plant", "the callback API handles up to 8 joints"));
    }
    let mut sensors = Sensors::new(cfg.sensors, n)?;
    let (mut qm, mut qdm) = (vec![0.0; n], vec![0.0; n]);
    let ticks = (cfg.duration / cfg.dt).round() as usize;
    for k in 0..ticks {
        sensors.measure(plant.q(), plant.qd(), cfg.dt, &mut qm, &mut qdm);
        let tau = callback(&RobotState { q: &qm, qd: &qdm, time: k as f64 * cfg.dt }, cfg.dt);
        if tau.len != n {
            return Err(config("callback", format!("returned {} torques for {n} joints", tau.len)));
        }
        plant.step(tau.as_slice(), cfg.dt)?;
    }
    Ok(ticks)
}
