//! Faults in the feedback-error-learning loop (Experiment I on the SM²-like arm): after
//! training, each fault is injected into a copy of the trained loop and the run compared, tick
//! by tick, with the same copy run without it (same trajectory, same sensor noise). Reported:
//! whether every torque stayed finite and within its limit, whether the divergence guard
//! tripped, the largest deviation from the fault-free run, how long after the fault ended the
//! arm came back within 0.01 rad of that run for good, and the tracking error over the last
//! ten seconds against the fault-free run's.

use nalgebra::{DMatrix, Vector3};
use neuromotor_control::{Architecture, Controller, Fel, Reference, State, Trajectory};
use neuromotor_robot::{frame_jacobian, FlexibleArm, Plant, Sensors, Workspace};
use serde::{Deserialize, Serialize};

use super::{fel, sm2_plant, sm2_scheme, sm2_sensors, Sm2Setup, SM2_START};
use crate::Result;

/// Torque limits of the SM² loop (the controller's), N·m.
const LIMITS: [f64; 3] = [60.0, 60.0, 40.0];
/// When the fault starts, s after the trained copy starts.
pub const FAULT_AT: f64 = 10.0;
/// Length of each faulted run, s.
pub const RUN: f64 = 40.0;
/// "Back": within this of the fault-free run (rad), for the rest of the run.
const BACK: f64 = 0.01;

/// One fault and what it did.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FaultRun {
    /// The fault.
    pub fault: String,
    /// How long it lasted, s (the whole rest of the run for a persistent one).
    pub duration: f64,
    /// Every torque sent was finite.
    pub finite: bool,
    /// Largest |τ| / limit over the run.
    pub max_torque_share: f64,
    /// The divergence guard tripped.
    pub guard_tripped: bool,
    /// Largest |q − q_fault-free| over joints and ticks, rad.
    pub peak_deviation: f64,
    /// Seconds after the fault ended until the arm stayed within 0.01 rad of the fault-free
    /// run; `None` when it did not within the run.
    pub recovery: Option<f64>,
    /// Tracking RMS (rad, all joints) over the last 10 s, faulted / fault-free.
    pub tracking_ratio: f64,
}

#[derive(Debug, Clone, Copy)]
enum Fault {
    None,
    /// Joint 0's position and velocity readings NaN.
    Nan,
    /// Joint 1's readings lost (read as zero).
    Dropout,
    /// One tick with joint 0 read 0.5 rad off.
    Spike,
    /// Every reading frozen at its value when the fault began.
    Frozen,
    /// Joint 2's encoder jumps 0.1 rad for three ticks.
    Glitch,
    /// The drives deliver at most 2 % of their limit (about a third of what the loop asks at
    /// its peaks).
    Saturation,
    /// A 2 kg payload's weight appears at the tip.
    Payload,
    /// The controller misses ten ticks; the last torque is held.
    Stall,
}

impl Fault {
    fn label(self) -> &'static str {
        match self {
            Fault::None => "none",
            Fault::Nan => "sensor NaN, joint 0 (position and velocity)",
            Fault::Dropout => "sensor dropout, joint 1 (reads 0)",
            Fault::Spike => "spike: joint 0 read 0.5 rad off for one tick",
            Fault::Frozen => "frozen readings, every joint",
            Fault::Glitch => "encoder glitch: joint 2 jumps 0.1 rad for 3 ticks",
            Fault::Saturation => "torque saturation at 2 % of the limits",
            Fault::Payload => "payload: 2 kg appears at the tip (its weight, from then on)",
            Fault::Stall => "stalled ticks: 10 missed, last torque held",
        }
    }

    /// Duration in s at a tick of `dt`.
    fn duration(self, dt: f64) -> f64 {
        match self {
            Fault::None => 0.0,
            Fault::Spike => dt,
            Fault::Glitch => 3.0 * dt,
            Fault::Stall => 10.0 * dt,
            Fault::Nan | Fault::Dropout => 1.0,
            Fault::Frozen => 0.5,
            Fault::Saturation => 2.0,
            Fault::Payload => RUN - FAULT_AT,
        }
    }
}

/// The loop's parts, cloned for each faulted run.
#[derive(Clone)]
struct Rig {
    plant: FlexibleArm,
    fel: Fel,
    sensors: Sensors,
    traj: neuromotor_control::Stochastic,
    t: f64,
}

struct Trace {
    q: Vec<[f64; 3]>,
    qr: Vec<[f64; 3]>,
    finite: bool,
    max_share: f64,
    tripped: bool,
}

fn run(rig: &mut Rig, s: &Sm2Setup, duration: f64, fault: Fault) -> Result<Trace> {
    let dt = s.dt;
    let ticks = (duration / dt).round() as usize;
    let (fault_at, fault_len) = ((FAULT_AT / dt).round() as usize, fault.duration(dt));
    let fault_ticks = (fault_len / dt).round() as usize;
    let chain = neuromotor_robot::models::sm2().chain;
    let tip = chain.links().last().map(|l| l.name.clone()).unwrap_or_default();
    let mut ws = Workspace::new(&chain);
    let mut jac = DMatrix::zeros(6, 3);
    let weight = Vector3::new(0.0, 0.0, -9.81 * 2.0);
    let (mut qr, mut qdr, mut qddr) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    let (mut qm, mut qdm, mut tau, mut frozen) = ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 6]);
    let mut out = Trace {
        q: Vec::with_capacity(ticks),
        qr: Vec::with_capacity(ticks),
        finite: true,
        max_share: 0.0,
        tripped: false,
    };
    for k in 0..ticks {
        let active = !matches!(fault, Fault::None) && k >= fault_at && k < fault_at + fault_ticks;
        rig.traj.sample(rig.t, &mut qr, &mut qdr, &mut qddr);
        rig.sensors.measure(rig.plant.q(), rig.plant.qd(), dt, &mut qm, &mut qdm);
        if k == fault_at {
            frozen[..3].copy_from_slice(&qm);
            frozen[3..].copy_from_slice(&qdm);
        }
        if active {
            match fault {
                Fault::Nan => (qm[0], qdm[0]) = (f64::NAN, f64::NAN),
                Fault::Dropout => (qm[1], qdm[1]) = (0.0, 0.0),
                Fault::Spike => qm[0] += 0.5,
                Fault::Frozen => {
                    qm.copy_from_slice(&frozen[..3]);
                    qdm.copy_from_slice(&frozen[3..]);
                }
                Fault::Glitch => qm[2] += 0.1,
                _ => {}
            }
        }
        if !(active && matches!(fault, Fault::Stall)) {
            rig.fel.control(
                &State { q: &qm, qd: &qdm },
                &Reference { q: &qr, qd: &qdr, qdd: &qddr },
                dt,
                &mut tau,
            )?;
        }
        let mut sent = tau;
        if active && matches!(fault, Fault::Saturation) {
            for (t, l) in sent.iter_mut().zip(LIMITS) {
                *t = t.clamp(-0.02 * l, 0.02 * l);
            }
        }
        for (t, l) in sent.iter().zip(LIMITS) {
            out.finite &= t.is_finite();
            out.max_share = out.max_share.max(t.abs() / l);
        }
        let mut applied = sent;
        if active && matches!(fault, Fault::Payload) {
            frame_jacobian(&chain, &mut ws, rig.plant.q(), &tip, &mut jac)?;
            for (j, a) in applied.iter_mut().enumerate() {
                // τ = Jᵥᵀ (−m g): the joint torque that holds the payload's weight, which
                // the arm must now supply.
                *a -= (0..3).map(|r| jac[(r, j)] * weight[r]).sum::<f64>();
            }
        }
        rig.plant.step(&applied, dt)?;
        rig.t += dt;
        let q = rig.plant.q();
        out.q.push([q[0], q[1], q[2]]);
        out.qr.push(qr);
    }
    out.tripped = rig.fel.status().diverged.is_some();
    Ok(out)
}

fn rms_tail(t: &Trace, from: usize) -> f64 {
    let n = (t.q.len() - from) * 3;
    let s: f64 = t.q[from..]
        .iter()
        .zip(&t.qr[from..])
        .flat_map(|(q, r)| (0..3).map(move |j| (q[j] - r[j]).powi(2)))
        .sum();
    (s / n.max(1) as f64).sqrt()
}

/// Trains Experiment I for `train_time` s, then runs every fault on a copy of the trained loop.
///
/// # Errors
/// Those of the plant and controller.
pub fn faults(s: &Sm2Setup, seed: u64, train_time: f64) -> Result<Vec<FaultRun>> {
    let mut plant = sm2_plant(s)?;
    plant.reset(&SM2_START, &[0.0; 3])?;
    let mut rig = Rig {
        plant,
        fel: fel(s, Architecture::Standard, seed)?,
        sensors: Sensors::new(sm2_sensors(s, seed), 3)?,
        traj: sm2_scheme(&SM2_START, seed)?,
        t: 0.0,
    };
    run(&mut rig, s, train_time, Fault::None)?;
    let clean = run(&mut rig.clone(), s, RUN, Fault::None)?;
    let tail = ((RUN - 10.0) / s.dt).round() as usize;
    let clean_rms = rms_tail(&clean, tail);
    let faults = [
        Fault::Nan,
        Fault::Dropout,
        Fault::Spike,
        Fault::Frozen,
        Fault::Glitch,
        Fault::Saturation,
        Fault::Payload,
        Fault::Stall,
    ];
    let mut out = Vec::new();
    for f in faults {
        let tr = run(&mut rig.clone(), s, RUN, f)?;
        let dev: Vec<f64> =
            tr.q.iter()
                .zip(&clean.q)
                .map(|(a, b)| (0..3).map(|j| (a[j] - b[j]).abs()).fold(0.0, f64::max))
                .collect();
        let end = ((FAULT_AT + f.duration(s.dt)) / s.dt).round() as usize;
        let last_out = dev.iter().rposition(|&d| !(d <= BACK));
        let recovery = match last_out {
            None => Some(0.0),
            Some(k) if k + 1 >= dev.len() => None,
            Some(k) => Some(((k + 1).saturating_sub(end)) as f64 * s.dt),
        };
        out.push(FaultRun {
            fault: f.label().into(),
            duration: f.duration(s.dt),
            finite: tr.finite,
            max_torque_share: tr.max_share,
            guard_tripped: tr.tripped,
            peak_deviation: dev.iter().cloned().fold(0.0, f64::max),
            recovery,
            tracking_ratio: rms_tail(&tr, tail) / clean_rms,
        });
    }
    Ok(out)
}
