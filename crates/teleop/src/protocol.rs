//! Newton & Xu's protocol (Section 5.2) for simulated subjects: each subject does the beam
//! task four times under PID and four times under PID + NN, then four more under PID + NN and
//! four under PID, a brief teleoperated training period (pressing) before each PID + NN block,
//! all on one session, the networks starting from their initial weights.

use serde::{Deserialize, Serialize};

use crate::arm::Arm;
use crate::error::{config, Result};
use crate::operator::{Activity, SimulatedOperator, Subject};
use crate::session::{Input, Session, SessionConfig};
use crate::task::{Mode, TaskResult};

/// Settings of the protocol.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Protocol {
    /// Runs per block (the paper: 4).
    pub runs_per_block: usize,
    /// The training period before each PID + NN block, s of simulated time. The paper says
    /// only "brief"; 300 s by default: with 60 s at the paper's learning rate our networks
    /// learn too little to change the task (both are in the report).
    pub training: f64,
    /// A run not finished after this long is abandoned and reported, s.
    pub timeout: f64,
    /// Rest between runs, s.
    pub rest: f64,
}

impl Default for Protocol {
    fn default() -> Self {
        Protocol { runs_per_block: 4, training: 300.0, timeout: 120.0, rest: 1.0 }
    }
}

/// One subject's runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SubjectResult {
    /// The subject.
    pub subject: Subject,
    /// Finished runs, in the order done.
    pub runs: Vec<TaskResult>,
    /// Runs abandoned at the timeout.
    pub abandoned: usize,
    /// RMS tracking error (over joints and ticks) of each training period, rad.
    pub training_error: Vec<f64>,
    /// The network's share of the torque, Σ|τ_net| / (Σ|τ_net| + Σ|u|), over each training
    /// period's last quarter.
    pub network_share: Vec<f64>,
    /// Whether the divergence guard tripped.
    pub diverged: bool,
}

impl SubjectResult {
    /// Mean task time under `mode`, s (NaN when no run of it finished).
    pub fn mean_time(&self, mode: Mode) -> f64 {
        mean(self.runs.iter().filter(|r| r.mode == mode).map(|r| r.time))
    }

    /// Mean settling pause per move under `mode`, s.
    pub fn mean_pause(&self, mode: Mode) -> f64 {
        mean(self.runs.iter().filter(|r| r.mode == mode).map(|r| r.mean_pause()))
    }
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        s / n as f64
    }
}

/// Runs the protocol for one subject on a fresh session.
///
/// # Errors
/// A bad setting; the session's errors.
// Over 80 lines: the protocol is one sequence — blocks, training periods,
// timed runs — over one session and one operator, read top to bottom as the paper states it.
pub fn run_subject(
    arm: Arm,
    cfg: SessionConfig,
    subject: &Subject,
    p: &Protocol,
) -> Result<SubjectResult> {
    if p.runs_per_block == 0 || !(p.training >= 0.0 && p.timeout > 0.0 && p.rest >= 0.0) {
        return Err(config("protocol", "runs per block ≥ 1, training and rest ≥ 0, timeout > 0"));
    }
    let mut s = Session::new(arm, cfg)?;
    let mut op = SimulatedOperator::new(subject.clone(), s.tool());
    let mut out = Vec::new();
    let mut result = SubjectResult {
        subject: subject.clone(),
        runs: Vec::new(),
        abandoned: 0,
        training_error: Vec::new(),
        network_share: Vec::new(),
        diverged: false,
    };
    let blocks = [(Mode::Pid, false), (Mode::PidNn, true), (Mode::PidNn, true), (Mode::Pid, false)];
    let step = |s: &mut Session,
                op: &mut SimulatedOperator,
                act: Activity,
                out: &mut Vec<Input>|
     -> Result<()> {
        out.clear();
        op.act(s, act, out);
        for i in out.iter() {
            s.apply(i)?;
        }
        s.tick()
    };
    for (mode, train) in blocks {
        if train {
            s.apply(&Input::Network { on: true })?;
            op.begin(s.time());
            let end = s.time() + p.training;
            let (mut se, mut k, mut net, mut fb) = (0.0, 0usize, 0.0, 0.0);
            let mut tel = Session::blank_telemetry();
            let n = s.arm().dof();
            while s.time() < end - 1e-9 {
                step(&mut s, &mut op, Activity::Training, &mut out)?;
                s.telemetry(&mut tel);
                se += tel.error[..n].iter().map(|e| e * e).sum::<f64>() / n as f64;
                k += 1;
                if s.time() > end - 0.25 * p.training {
                    net += tel.network[..n].iter().map(|v| v.abs()).sum::<f64>();
                    fb += tel.feedback[..n].iter().map(|v| v.abs()).sum::<f64>();
                }
            }
            result.training_error.push((se / k.max(1) as f64).sqrt());
            result.network_share.push(net / (net + fb).max(1e-12));
            // Stop pressing.
            out.clear();
            op.act(&s, Activity::Task, &mut out);
            for i in &out {
                s.apply(i)?;
            }
            s.apply(&Input::Pressure { value: 0.0 })?;
        }
        for _ in 0..p.runs_per_block {
            s.apply(&Input::StartTask { mode })?;
            op.begin(s.time());
            let end = s.time() + p.timeout;
            let mut done = None;
            while s.time() < end - 1e-9 {
                step(&mut s, &mut op, Activity::Task, &mut out)?;
                if let Some(r) = s.take_finished() {
                    done = Some(r);
                    break;
                }
            }
            match done {
                Some(r) => result.runs.push(r),
                None => {
                    s.apply(&Input::StopTask)?;
                    result.abandoned += 1;
                }
            }
            let rest = s.time() + p.rest;
            while s.time() < rest - 1e-9 {
                s.tick()?;
            }
        }
    }
    result.diverged = s.controller().status().diverged.is_some();
    Ok(result)
}
