//! The beam task of Newton & Xu's Fig. 12: four marks about 5 × 5 cm, 25 cm apart, on a beam
//! in front of the arm; the operator touches them in a fixed order, and the task time runs from
//! the touch of the first mark to the touch of the last.
//!
//! The figure itself is not in the text we have; the order of the marks is ours
//! ([`SEQUENCE`]: eight moves of 25, 50 and 75 cm), stated in `docs/papers.md`.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::arm::Arm;
use crate::error::{config, Result};

/// The marks in the order they are touched: the run starts when the first is touched and ends
/// when the last is; eight moves in all (1→2→3→4→1→3→2→4→1 in the paper's numbering).
pub const SEQUENCE: [usize; 9] = [0, 1, 2, 3, 0, 2, 1, 3, 0];

/// Moves of one run.
pub const MOVES: usize = SEQUENCE.len() - 1;

/// The beam and its marks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Beam {
    /// Centres of the four marks, world frame, m.
    pub marks: [[f64; 3]; 4],
    /// Side of a mark's square, m (the paper: about 5 cm).
    pub size: f64,
    /// How far above or below a mark's centre the tool may be and still touch it, m.
    pub height: f64,
    /// How long the tool must stay on a mark for the touch to count, s.
    pub hold: f64,
}

impl Beam {
    /// The beam for `arm`. On the SM² it lies along y at x = 0.95 m, 0.1 m above the base
    /// (marks at y = −0.375, −0.125, 0.125, 0.375 m: in front of the arm, below the
    /// shoulder, every mark within reach with the elbow bent). On any other arm it lies
    /// across the line from the first joint to the tool's home position, horizontal and
    /// perpendicular to it, its marks spaced 25 cm or, on an arm too small for that,
    /// 0.2 × its reach; where a mark is out of reach it is pulled in toward the first joint
    /// (to 0.85, 0.7, 0.55 of the way) and the spacing halved.
    ///
    /// # Errors
    /// A mark the arm cannot reach.
    pub fn for_arm(arm: &Arm) -> Result<Beam> {
        let mut ws = neuromotor_robot::Workspace::new(&arm.chain);
        let sm2 = matches!(&arm.source, crate::ArmSource::Builtin { name } if name == "sm2");
        // Candidate placements, tried in order: (centre, direction along the beam, spacing).
        let mut candidates = Vec::new();
        if sm2 {
            candidates.push((Vector3::new(0.95, 0.0, 0.1), Vector3::y(), 0.25));
        } else {
            let home = neuromotor_robot::tool_position(&arm.chain, &mut ws, &arm.home)?;
            let mut pts = vec![Vector3::zeros(); arm.dof() + 1];
            neuromotor_robot::joint_positions(&arm.chain, &mut ws, &arm.home, &mut pts)?;
            let radial = home - pts[0];
            let mut along = Vector3::z().cross(&radial);
            if along.norm() < 1e-6 {
                along = Vector3::x();
            }
            let along = along.normalize();
            // Pulled in toward the first joint when the home posture is stretched out.
            for pull in [1.0, 0.85, 0.7, 0.55] {
                for spacing in [(0.2 * arm.reach).min(0.25), 0.1 * arm.reach] {
                    candidates.push((pts[0] + radial * pull, along, spacing));
                }
            }
        }
        let mut last = None;
        for (centre, along, spacing) in candidates {
            let mut marks = [[0.0; 3]; 4];
            for (k, m) in marks.iter_mut().enumerate() {
                *m = (centre + along * spacing * (k as f64 - 1.5)).into();
            }
            let beam = Beam { marks, size: 0.05, height: 0.025, hold: 0.12 };
            let mut q = arm.home.clone();
            let mut ok = true;
            for (k, m) in beam.marks.iter().enumerate() {
                let from = q.clone();
                if !arm.solve(&mut ws, &Vector3::from(*m), &from, &mut q) {
                    last = Some((k, *m));
                    ok = false;
                    break;
                }
            }
            if ok {
                return Ok(beam);
            }
        }
        let (k, m) = last.unwrap_or((0, [0.0; 3]));
        Err(config(
            format!("beam.marks[{k}]"),
            format!(
                "no placement of the beam puts every mark within reach (mark at {m:?} m is not)"
            ),
        ))
    }

    /// Whether `p` is on mark `k`: within the square's half side along the two horizontal
    /// axes and within [`Beam::height`] of its centre vertically.
    pub fn on_mark(&self, k: usize, p: &Vector3<f64>) -> bool {
        let m = Vector3::from(self.marks[k]);
        let d = p - m;
        d.x.abs() <= 0.5 * self.size && d.y.abs() <= 0.5 * self.size && d.z.abs() <= self.height
    }
}

/// Which controller a run is timed under.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// The PID alone.
    Pid,
    /// PID + the networks (Newton & Xu's "PID/Neural").
    PidNn,
}

/// One move of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct MoveRecord {
    /// Mark left (0-based).
    pub from: usize,
    /// Mark touched.
    pub to: usize,
    /// From the touch of `from` to the touch of `to`, s.
    pub duration: f64,
    /// The settling pause: from the moment the operator's target last came onto the mark to
    /// the touch, s — the wait for the arm that Newton & Xu saw shrink under PID + NN.
    pub pause: f64,
}

/// A finished run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TaskResult {
    /// Controller.
    pub mode: Mode,
    /// From the first touch to the last, s.
    pub time: f64,
    /// Each move.
    pub moves: [MoveRecord; MOVES],
}

impl TaskResult {
    /// Mean settling pause over the moves, s.
    pub fn mean_pause(&self) -> f64 {
        self.moves.iter().map(|m| m.pause).sum::<f64>() / MOVES as f64
    }
}

/// The timer of a run in progress: fed the tool and the operator's target every tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskRun {
    /// Controller.
    pub mode: Mode,
    /// Index into [`SEQUENCE`] of the mark to touch next.
    pub next: usize,
    /// Time the tool has been on the next mark, s.
    on_for: f64,
    /// When the target last came onto the next mark.
    target_on_since: Option<f64>,
    /// When the first mark was touched.
    started: Option<f64>,
    /// When the previous mark was touched.
    last_touch: f64,
    moves: [MoveRecord; MOVES],
}

impl TaskRun {
    /// A run not yet started: the first touch of mark 1 starts the clock.
    pub fn new(mode: Mode) -> Self {
        TaskRun {
            mode,
            next: 0,
            on_for: 0.0,
            target_on_since: None,
            started: None,
            last_touch: 0.0,
            moves: [MoveRecord::default(); MOVES],
        }
    }

    /// Time since the first touch, s (0 before it).
    pub fn elapsed(&self, t: f64) -> f64 {
        self.started.map_or(0.0, |s| t - s)
    }

    /// The moves done so far.
    pub fn moves_done(&self) -> &[MoveRecord] {
        &self.moves[..self.next.saturating_sub(1)]
    }

    /// Advances the timer to time `t` (the tick's end) with the tool at `tool` and the
    /// operator's target at `target`; returns the finished run once the last mark is touched.
    pub fn update(
        &mut self,
        beam: &Beam,
        t: f64,
        dt: f64,
        tool: &Vector3<f64>,
        target: &Vector3<f64>,
    ) -> Option<TaskResult> {
        if self.next >= SEQUENCE.len() {
            return None;
        }
        let mark = SEQUENCE[self.next];
        if beam.on_mark(mark, target) {
            self.target_on_since.get_or_insert(t);
        } else {
            self.target_on_since = None;
        }
        if beam.on_mark(mark, tool) {
            self.on_for += dt;
        } else {
            self.on_for = 0.0;
        }
        if self.on_for + 1e-9 < beam.hold {
            return None;
        }
        // Touched: dated, like the target's arrival, to the tick the tool was first seen on
        // the mark.
        let touch = t - self.on_for + dt;
        if self.next == 0 {
            self.started = Some(touch);
        } else {
            let arrived = self.target_on_since.unwrap_or(touch).min(touch);
            self.moves[self.next - 1] = MoveRecord {
                from: SEQUENCE[self.next - 1],
                to: mark,
                duration: touch - self.last_touch,
                pause: touch - arrived,
            };
        }
        self.last_touch = touch;
        self.next += 1;
        self.on_for = 0.0;
        self.target_on_since = None;
        (self.next == SEQUENCE.len()).then(|| TaskResult {
            mode: self.mode,
            time: touch - self.started.unwrap_or(touch),
            moves: self.moves,
        })
    }
}
