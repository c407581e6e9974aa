//! The loop thread of `neuromotor serve`: it owns the session, applies what the routes queue
//! (at most [`ServerLimits::inputs_per_tick`](super::ServerLimits) a tick), ticks it on the
//! wall clock, and publishes each tick's frame.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

use tokio::sync::watch;

use super::{Command, Frame, LoopStats, Shared};
use crate::error::Result;
use crate::record::{Recorder, Recording};
use crate::session::{Input, Session};

/// The wall-clock bookkeeping of the loop: its start, its period, and the sums behind the
/// stats' means.
struct Clock {
    start: Instant,
    period: Duration,
    jitter_sq: f64,
    work_sum: f64,
}

impl Clock {
    /// Records a tick's start delay after its slot `k`; the slot's start.
    fn begin(&mut self, k: u32, stats: &mut LoopStats) -> (Duration, Duration) {
        let slot = self.period * k;
        let began = self.start.elapsed();
        let late = began.saturating_sub(slot).as_secs_f64();
        self.jitter_sq += late * late;
        stats.jitter_max_ms = stats.jitter_max_ms.max(1e3 * late);
        (slot, began)
    }

    /// Records a tick's work and whether it missed its deadline; the deadline.
    fn end(&mut self, slot: Duration, began: Duration, stats: &mut LoopStats) -> Duration {
        let work = self.start.elapsed() - began;
        self.work_sum += work.as_secs_f64();
        stats.work_max_ms = stats.work_max_ms.max(1e3 * work.as_secs_f64());
        stats.work_mean_ms = 1e3 * self.work_sum / stats.ticks as f64;
        stats.jitter_rms_ms = 1e3 * (self.jitter_sq / stats.ticks as f64).sqrt();
        let deadline = slot + self.period;
        let now = self.start.elapsed();
        if now > deadline {
            stats.missed += 1;
            stats.worst_lateness_ms =
                stats.worst_lateness_ms.max(1e3 * (now - deadline).as_secs_f64());
        }
        deadline
    }

    fn wall_ms(&self) -> f64 {
        1e3 * self.start.elapsed().as_secs_f64()
    }
}

/// The session, what it has recorded, and where it stores things: what a command acts on.
struct Owned<'a> {
    session: Session,
    recorder: Recorder,
    shared: &'a Shared,
}

impl Owned<'_> {
    /// Carries out one command; whether it was an operator input (which counts against the
    /// tick's quota).
    fn command(&mut self, cmd: Command, clock: &Clock, stats: &mut LoopStats) -> bool {
        match cmd {
            Command::Input { input, wall_ms } => {
                match self.session.apply_valid(&input) {
                    Ok(()) => {
                        self.recorder.input(&self.session, wall_ms, input.input());
                        stats.inputs += 1;
                    }
                    Err(_) => stats.refused += 1,
                }
                return true;
            }
            Command::Save { name, reply } => {
                let r = self.shared.weights.save(&name, &self.session);
                let _ = reply.send(r.map(|p| p.display().to_string()));
            }
            Command::Load { name, reply } => {
                let r = self.shared.weights.load(&name, &self.session).and_then(|w| {
                    let input = Input::Weights { weights: w };
                    self.session.apply(&input)?;
                    self.recorder.input(&self.session, clock.wall_ms(), &input);
                    Ok(name.as_str().to_string())
                });
                let _ = reply.send(r);
            }
            Command::SaveRecording { reply } => {
                let _ = reply.send(self.save_recording());
            }
            Command::Weights { reply } => {
                let _ = reply.send(self.session.controller().weights());
            }
        }
        false
    }

    /// Writes the recording so far where the configuration says (or into the data folder's
    /// `recordings/`); the file written.
    fn save_recording(&self) -> Result<String> {
        let cfg = &self.shared.cfg;
        let path = cfg.record.clone().unwrap_or_else(|| {
            cfg.data_dir.join("recordings").join(format!("recording-{}.json", self.session.ticks()))
        });
        if let Some(dir) = path.parent() {
            let _ = std::fs::create_dir_all(dir);
        }
        self.recorder.snapshot(&self.session).save(&path)?;
        Ok(path.display().to_string())
    }

    /// One tick of the session; a finished run goes to the shared list. The list's length.
    fn tick(&mut self, tasks: usize) -> Result<usize> {
        self.session.tick()?;
        let finished = self.session.take_finished();
        self.recorder.ticked(&self.session, finished.as_ref());
        let Some(r) = finished else { return Ok(tasks) };
        Ok(self.shared.tasks.lock().map_or(tasks, |mut t| {
            t.push(r);
            t.len()
        }))
    }
}

/// Runs the session until `stop`; the recording of everything it did.
///
/// # Errors
/// The plant or the controller failed.
pub(super) fn run(
    session: Session,
    rx: Receiver<Command>,
    frames: watch::Sender<Frame>,
    shared: &Shared,
    stop: &AtomicBool,
) -> Result<Recording> {
    let limit = shared.cfg.limits.inputs_per_tick;
    let recorder =
        Recorder::new(&session.arm().source, *session.config(), shared.cfg.checkpoint_every)
            .with_feedforward(session.feedforward());
    let period = Duration::from_secs_f64(session.config().dt);
    let mut owned = Owned { session, recorder, shared };
    let mut clock = Clock { start: Instant::now(), period, jitter_sq: 0.0, work_sum: 0.0 };
    let mut stats = LoopStats::default();
    let mut tel = Session::blank_telemetry();
    let (mut k, mut tasks) = (0u32, 0);
    while !stop.load(Ordering::SeqCst) {
        let (slot, began) = clock.begin(k, &mut stats);
        let mut applied = 0;
        while applied < limit {
            let Ok(cmd) = rx.try_recv() else { break };
            applied += usize::from(owned.command(cmd, &clock, &mut stats));
        }
        stats.max_inputs_in_a_tick = stats.max_inputs_in_a_tick.max(applied as u64);
        tasks = owned.tick(tasks)?;
        owned.session.telemetry(&mut tel);
        stats.ticks += 1;
        let deadline = clock.end(slot, began, &mut stats);
        frames.send_replace(Frame { telemetry: tel, stats, tasks });
        k += 1;
        let now = clock.start.elapsed();
        if now < deadline {
            std::thread::sleep(deadline - now);
        }
    }
    Ok(owned.recorder.snapshot(&owned.session))
}
