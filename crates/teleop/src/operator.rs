//! A simulated operator for tests and the report: reach-and-touch with a human-like reaction
//! delay, Fitts'-law hand movements with a minimum-jerk profile and aiming noise, visual
//! correction of the arm's offset, and Newton & Xu's "move-and-wait" strategy — each move
//! starts only once the arm has been seen on the previous mark.

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::session::{Input, Session};
use crate::task::SEQUENCE;

/// One simulated subject.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Subject {
    /// Name in the report.
    pub name: String,
    /// Reaction time: from seeing something to acting on it, s.
    pub reaction: f64,
    /// Fitts' law intercept, s.
    pub fitts_a: f64,
    /// Fitts' law slope, s per bit (`T = a + b log₂(D/W + 1)`, W the mark's side).
    pub fitts_b: f64,
    /// Aiming noise of a hand movement's end, m (standard deviation per horizontal axis).
    pub aim_noise: f64,
    /// The arm counts as still to the eye below this tool speed, m/s.
    pub still_speed: f64,
    /// How long it must look still before the operator corrects an offset, s.
    pub still_for: f64,
    /// Seed of the subject's noise.
    pub seed: u64,
}

/// `count` subjects drawn from `seed`: reaction 0.2–0.3 s (people at a desk); Fitts' law
/// intercept 0.8–1.2 s and slope 0.3–0.5 s/bit — slower than free pointing (a 25 cm move takes
/// about 2 s), as operators pace a slow, lagging arm; aiming noise 4–10 mm. How fast the hand
/// moves against the arm's lag decides how much of a run is waiting: the report also runs the
/// same subjects with slower hands ([`Subject::slower`]).
pub fn subjects(count: usize, seed: u64) -> Vec<Subject> {
    use rand::Rng;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|k| Subject {
            name: format!("subject {}", k + 1),
            reaction: rng.random_range(0.2..0.3),
            fitts_a: rng.random_range(0.8..1.2),
            fitts_b: rng.random_range(0.3..0.5),
            aim_noise: rng.random_range(0.004..0.01),
            still_speed: 0.02,
            still_for: rng.random_range(0.2..0.4),
            seed: seed.wrapping_mul(31).wrapping_add(k as u64 + 1),
        })
        .collect()
}

impl Subject {
    /// The same subject with every hand movement `extra` seconds longer (Fitts' intercept).
    pub fn slower(&self, extra: f64) -> Subject {
        Subject { fitts_a: self.fitts_a + extra, ..self.clone() }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// Waiting out the reaction time before aiming at `mark` (a correction when `correct`).
    React { until: f64, mark: usize, correct: bool },
    /// The hand on its way.
    Move { from: Vector3<f64>, to: Vector3<f64>, start: f64, duration: f64, mark: usize },
    /// Watching the arm on its way to `mark`.
    Watch { mark: usize, still: f64 },
}

/// What the operator is doing: timed runs or the training period.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Activity {
    /// Touching the marks of the session's timed run (learning off).
    Task,
    /// The brief training period: touring the marks in the task's order while pressing, so
    /// the networks learn the task's movements.
    Training,
}

/// The simulated operator.
#[derive(Debug, Clone)]
pub struct SimulatedOperator {
    subject: Subject,
    rng: ChaCha8Rng,
    phase: Phase,
    hand: Vector3<f64>,
    aim: Vector3<f64>,
    last_tool: Option<Vector3<f64>>,
    /// Training: index into the sequence of the mark being toured to; and the time on it.
    tour: usize,
    on_for: f64,
    pressing: bool,
}

impl SimulatedOperator {
    /// An operator whose hand rests at `hand`.
    pub fn new(subject: Subject, hand: Vector3<f64>) -> Self {
        let rng = ChaCha8Rng::seed_from_u64(subject.seed);
        SimulatedOperator {
            subject,
            rng,
            phase: Phase::React { until: 0.0, mark: SEQUENCE[0], correct: false },
            hand,
            aim: hand,
            last_tool: None,
            tour: 0,
            on_for: 0.0,
            pressing: false,
        }
    }

    /// The subject.
    pub fn subject(&self) -> &Subject {
        &self.subject
    }

    /// Starts over on a new run or training period: react, then aim at the first mark.
    pub fn begin(&mut self, t: f64) {
        self.phase =
            Phase::React { until: t + self.subject.reaction, mark: SEQUENCE[0], correct: false };
        self.tour = 0;
        self.on_for = 0.0;
    }

    fn fitts(&self, distance: f64, width: f64) -> f64 {
        self.subject.fitts_a + self.subject.fitts_b * (distance / width + 1.0).log2()
    }

    /// The operator's inputs for the tick about to run, seeing the session as the last tick
    /// left it; pushed onto `out`.
    // Over 80 lines: the operator's state machine (react, move, wait, correct)
    // is one match over its phases, each arm a few lines that hand over to the next.
    pub fn act(&mut self, s: &Session, activity: Activity, out: &mut Vec<Input>) {
        let t = s.time();
        let dt = s.config().dt;
        let beam = *s.beam();
        let tool = s.tool();
        let speed = self.last_tool.map_or(0.0, |p| (tool - p).norm() / dt);
        self.last_tool = Some(tool);
        let press = activity == Activity::Training;
        if press != self.pressing {
            self.pressing = press;
            out.push(Input::Pressure { value: if press { 1.0 } else { 0.0 } });
        }
        // The mark wanted now: the run's next, or the tour's.
        let wanted = match activity {
            Activity::Task => match s.task() {
                Some(run) => SEQUENCE[run.next.min(SEQUENCE.len() - 1)],
                None => return,
            },
            Activity::Training => {
                if beam.on_mark(SEQUENCE[self.tour], &tool) {
                    self.on_for += dt;
                } else {
                    self.on_for = 0.0;
                }
                if self.on_for + 1e-9 >= beam.hold {
                    self.tour = (self.tour + 1) % (SEQUENCE.len() - 1);
                    self.on_for = 0.0;
                }
                SEQUENCE[self.tour]
            }
        };
        let mark = Vector3::from(beam.marks[wanted]);
        match self.phase {
            Phase::React { until, mark: m, correct } => {
                if t + 1e-9 >= until {
                    let aim = if correct {
                        // Correct by the offset seen: move the hand by the mark − tool error.
                        self.aim + (Vector3::from(beam.marks[m]) - tool)
                    } else {
                        let noise = Normal::new(0.0, self.subject.aim_noise).expect("σ ≥ 0");
                        let mut a = Vector3::from(beam.marks[m]);
                        a.x += noise.sample(&mut self.rng);
                        a.y += noise.sample(&mut self.rng);
                        a
                    };
                    let d = (aim - self.hand).norm();
                    let duration = self.fitts(d, beam.size);
                    self.aim = aim;
                    self.phase =
                        Phase::Move { from: self.hand, to: aim, start: t, duration, mark: m };
                }
            }
            Phase::Move { from, to, start, duration, mark: m } => {
                let x = ((t + dt - start) / duration).clamp(0.0, 1.0);
                // Minimum jerk: 10x³ − 15x⁴ + 6x⁵.
                let p = x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
                self.hand = from + (to - from) * p;
                out.push(Input::Target { x: self.hand.x, y: self.hand.y, z: self.hand.z });
                if x >= 1.0 {
                    self.phase = Phase::Watch { mark: m, still: 0.0 };
                }
            }
            Phase::Watch { mark: m, still } => {
                if m != wanted {
                    // The last mark was touched (seen): move on after the reaction time.
                    self.phase = Phase::React {
                        until: t + self.subject.reaction,
                        mark: wanted,
                        correct: false,
                    };
                } else {
                    let still = if speed < self.subject.still_speed { still + dt } else { 0.0 };
                    let off = (mark - tool).xy().norm() > 0.5 * beam.size
                        || (mark.z - tool.z).abs() > beam.height;
                    if still >= self.subject.still_for && off {
                        self.phase = Phase::React {
                            until: t + self.subject.reaction,
                            mark: m,
                            correct: true,
                        };
                    } else {
                        self.phase = Phase::Watch { mark: m, still };
                    }
                }
            }
        }
    }
}
