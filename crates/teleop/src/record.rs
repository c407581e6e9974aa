//! Record and replay: an operator's run — every accepted input with its tick and wall-clock
//! time, the arm, the settings and seeds, and weight checkpoints — kept as one versioned JSON
//! file, and replayed tick for tick on a fresh session, every checkpoint compared bit for bit.

use std::path::Path;

use serde::{Deserialize, Serialize};

use neuromotor_invdyn::fit::ModelFile;

use crate::arm::{Arm, ArmSource};
use crate::error::{Result, TeleopError};
use crate::session::{Input, Session, SessionConfig};
use crate::task::TaskResult;

/// The `format` field of a recording.
pub const FORMAT: &str = "neuromotor-teleop-recording";
/// The version this build writes and reads.
pub const VERSION: u32 = 1;

/// One accepted input.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Applied at the start of this tick (the session's tick count then).
    pub tick: u64,
    /// Wall-clock time since the session began, ms (for reading; replay goes by `tick`).
    pub wall_ms: f64,
    /// The input.
    pub input: Input,
}

/// The state at a tick, to compare a replay against.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Ticks run when it was taken.
    pub tick: u64,
    /// Every joint's network weights.
    pub weights: Vec<Vec<f64>>,
    /// True link positions.
    pub q: Vec<f64>,
}

/// A recording.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recording {
    /// [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// The arm.
    pub arm: ArmSource,
    /// The session's settings (seeds included).
    pub config: SessionConfig,
    /// Ticks the session ran.
    pub ticks: u64,
    /// The inputs, in the order applied.
    pub events: Vec<Event>,
    /// Checkpoints, by tick.
    pub checkpoints: Vec<Checkpoint>,
    /// Timed runs finished, with the tick each finished at.
    pub tasks: Vec<(u64, TaskResult)>,
    /// The model file (its JSON text) the session ran as feedforward (`serve
    /// --feedforward`), if any; a replay reads it as `fit`'s files are read, every check made.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feedforward: Option<String>,
}

/// Keeps a recording while a session runs.
#[derive(Debug, Clone)]
pub struct Recorder {
    rec: Recording,
    every: u64,
}

impl Recorder {
    /// Starts a recording of a fresh session on `arm` with `config`, a checkpoint every
    /// `every` ticks (0: only the final one).
    pub fn new(arm: &ArmSource, config: SessionConfig, every: u64) -> Self {
        Recorder {
            rec: Recording {
                format: FORMAT.into(),
                version: VERSION,
                arm: arm.clone(),
                config,
                ticks: 0,
                events: Vec::new(),
                checkpoints: Vec::new(),
                tasks: Vec::new(),
                feedforward: None,
            },
            every,
        }
    }

    /// Records that the session runs `file` as feedforward (so that a replay runs it too).
    pub fn with_feedforward(mut self, file: Option<&ModelFile>) -> Self {
        self.rec.feedforward = file.and_then(|f| serde_json::to_string(f).ok());
        self
    }

    /// Notes an input accepted before the session's next tick.
    pub fn input(&mut self, s: &Session, wall_ms: f64, input: &Input) {
        self.rec.events.push(Event { tick: s.ticks(), wall_ms, input: input.clone() });
    }

    /// Notes a tick done (a checkpoint when one is due, a finished run).
    pub fn ticked(&mut self, s: &Session, finished: Option<&TaskResult>) {
        self.rec.ticks = s.ticks();
        if let Some(r) = finished {
            self.rec.tasks.push((s.ticks(), *r));
        }
        if self.every > 0 && s.ticks() % self.every == 0 {
            self.rec.checkpoints.push(checkpoint(s));
        }
    }

    /// The recording so far, with a checkpoint of the present state.
    pub fn snapshot(&self, s: &Session) -> Recording {
        let mut r = self.rec.clone();
        r.ticks = s.ticks();
        if r.checkpoints.last().is_none_or(|c| c.tick != s.ticks()) {
            r.checkpoints.push(checkpoint(s));
        }
        r
    }
}

fn checkpoint(s: &Session) -> Checkpoint {
    Checkpoint { tick: s.ticks(), weights: s.controller().weights(), q: s.q().to_vec() }
}

impl Recording {
    /// As JSON.
    ///
    /// # Errors
    /// Never in practice (every field serialises).
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string(self)
            .map_err(|e| TeleopError::Parse { file: "recording".into(), message: e.to_string() })
    }

    /// Writes the file atomically.
    ///
    /// # Errors
    /// I/O.
    pub fn save(&self, path: &Path) -> Result<()> {
        neuromotor_robot::write_atomic(path, self.to_json()?.as_bytes())
            .map_err(|e| TeleopError::Io { path: path.display().to_string(), source: e.into() })
    }

    /// Reads a recording: the format, the version, and that events and checkpoints are in
    /// tick order within the recorded ticks are checked; the message names the file and field.
    ///
    /// # Errors
    /// I/O, malformed JSON (with its line and column), a wrong format, a newer version, events
    /// out of order.
    pub fn from_json(text: &str, file: &str) -> Result<Recording> {
        let parse = |message: String| TeleopError::Parse { file: file.into(), message };
        let v: serde_json::Value = serde_json::from_str(text).map_err(|e| parse(e.to_string()))?;
        match v.get("format").and_then(|f| f.as_str()) {
            Some(FORMAT) => {}
            other => {
                return Err(parse(format!(
                    "field 'format': expected \"{FORMAT}\", found {other:?}"
                )))
            }
        }
        match v.get("version").and_then(|f| f.as_u64()) {
            Some(n) if n as u32 == VERSION => {}
            Some(n) => {
                return Err(parse(format!("field 'version': {n}; this build reads {VERSION}")))
            }
            None => return Err(parse("field 'version': missing or not a number".into())),
        }
        let r: Recording = serde_json::from_value(v).map_err(|e| parse(e.to_string()))?;
        r.config.validate().map_err(|e| parse(format!("field 'config': {e}")))?;
        let in_order = |field: &str, ticks: &mut dyn Iterator<Item = u64>| -> Result<()> {
            let mut last = 0;
            for (k, t) in ticks.enumerate() {
                if t < last || t > r.ticks {
                    return Err(parse(format!(
                        "field '{field}[{k}].tick': {t} is out of order or past the {} ticks",
                        r.ticks
                    )));
                }
                last = t;
            }
            Ok(())
        };
        in_order("events", &mut r.events.iter().map(|e| e.tick))?;
        in_order("checkpoints", &mut r.checkpoints.iter().map(|c| c.tick))?;
        Ok(r)
    }

    /// Reads a recording file.
    ///
    /// # Errors
    /// As [`Recording::from_json`].
    pub fn load(path: &Path) -> Result<Recording> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| TeleopError::Io { path: path.display().to_string(), source: e })?;
        Recording::from_json(&text, &path.display().to_string())
    }
}

/// What a replay found.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayReport {
    /// Ticks replayed.
    pub ticks: u64,
    /// Inputs applied.
    pub events: usize,
    /// Checkpoints compared, every one equal bit for bit.
    pub checkpoints: usize,
    /// Timed runs finished, as recorded.
    pub tasks: Vec<(u64, TaskResult)>,
}

/// Replays a recording on a fresh session: every input at its tick, every checkpoint's
/// weights and link positions compared bit for bit, and the finished runs compared.
///
/// # Errors
/// The arm or settings cannot be rebuilt; an input is rejected; the first difference (tick
/// and what differed).
pub fn replay(rec: &Recording) -> Result<ReplayReport> {
    let arm = Arm::from_source(&rec.arm)?;
    let mut s = Session::new(arm, rec.config)?;
    if let Some(text) = &rec.feedforward {
        let file =
            ModelFile::parse(text, Path::new("the recording's feedforward")).map_err(|e| {
                TeleopError::Replay { tick: 0, message: format!("its feedforward model: {e}") }
            })?;
        s = s.with_feedforward(file)?;
    }
    let mut ev = rec.events.iter().peekable();
    let mut cp = rec.checkpoints.iter().peekable();
    let mut tasks = Vec::new();
    let compare = |s: &Session, c: &Checkpoint| -> Result<()> {
        let w = s.controller().weights();
        if w != c.weights {
            return Err(TeleopError::Replay {
                tick: c.tick,
                message: "the network weights differ".into(),
            });
        }
        if s.q() != &c.q[..] {
            return Err(TeleopError::Replay {
                tick: c.tick,
                message: "the link positions differ".into(),
            });
        }
        Ok(())
    };
    let mut compared = 0;
    let mut applied = 0;
    while let Some(c) = cp.peek().filter(|c| c.tick == 0) {
        compare(&s, c)?;
        compared += 1;
        cp.next();
    }
    for _ in 0..rec.ticks {
        while let Some(e) = ev.peek().filter(|e| e.tick == s.ticks()) {
            s.apply(&e.input).map_err(|err| TeleopError::Replay {
                tick: e.tick,
                message: format!("input rejected: {err}"),
            })?;
            applied += 1;
            ev.next();
        }
        s.tick()?;
        if let Some(r) = s.take_finished() {
            tasks.push((s.ticks(), r));
        }
        while let Some(c) = cp.peek().filter(|c| c.tick == s.ticks()) {
            compare(&s, c)?;
            compared += 1;
            cp.next();
        }
    }
    if tasks != rec.tasks {
        return Err(TeleopError::Replay {
            tick: rec.ticks,
            message: format!(
                "{} timed runs finished where the recording has {}",
                tasks.len(),
                rec.tasks.len()
            ),
        });
    }
    Ok(ReplayReport { ticks: rec.ticks, events: applied, checkpoints: compared, tasks })
}
