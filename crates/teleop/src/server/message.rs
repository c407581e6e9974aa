//! What a client may send, checked where it enters: an operator input is the session's own
//! [`Input`] (the same type on the wire, in the session and in the recording), the rest are
//! requests to the server (the operator's role, the weights store, the recording).

use std::time::Instant;

use serde::Deserialize;

use crate::error::{Result, TeleopError};
use crate::session::{Input, ValidInput};
use crate::weights::WeightsName;

/// A client's message, parsed and checked.
#[derive(Debug, Clone, PartialEq)]
pub enum ClientMessage {
    /// An operator input for the session (a target, the pressure, reset, the networks, a
    /// timed run), its values checked here, once.
    Input(ValidInput),
    /// Asks to be the operator (granted when no one else is).
    Drive,
    /// Gives the operator's role up.
    Release,
    /// Saves the weights under a name.
    Save {
        /// Name.
        name: WeightsName,
    },
    /// Loads saved weights.
    Load {
        /// Name.
        name: WeightsName,
    },
    /// Writes the recording so far.
    SaveRecording,
}

/// The requests to the server, as they arrive.
#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
enum Request {
    // Braced, so that an unknown field is refused for these too (serde lets a unit variant
    // of an internally tagged enum carry any).
    Drive {},
    Release {},
    Save { name: WeightsName },
    Load { name: WeightsName },
    SaveRecording {},
}

/// The `type`s of [`Request`].
const REQUESTS: [&str; 5] = ["drive", "release", "save", "load", "save_recording"];

fn bad(e: impl std::fmt::Display) -> TeleopError {
    TeleopError::Message { message: e.to_string() }
}

/// Checks a text message and turns it into what it asks for; an input's values are checked
/// against an arm of reach `reach` (the session checks the rest when it applies it).
///
/// # Errors
/// [`TeleopError::Message`]: not JSON, an unknown type or field, a missing field, weights sent
/// as values; [`TeleopError::Config`] naming the field out of range.
pub fn parse_message(text: &str, reach: f64) -> Result<ClientMessage> {
    let v: serde_json::Value = serde_json::from_str(text).map_err(bad)?;
    let kind = v.get("type").and_then(|t| t.as_str()).unwrap_or("");
    if REQUESTS.contains(&kind) {
        return Ok(match serde_json::from_value::<Request>(v).map_err(bad)? {
            Request::Drive {} => ClientMessage::Drive,
            Request::Release {} => ClientMessage::Release,
            Request::Save { name } => ClientMessage::Save { name },
            Request::Load { name } => ClientMessage::Load { name },
            Request::SaveRecording {} => ClientMessage::SaveRecording,
        });
    }
    let input: Input = serde_json::from_value(v).map_err(bad)?;
    if matches!(input, Input::Weights { .. }) {
        return Err(bad("weights are loaded by name ({\"type\":\"load\",\"name\":…})"));
    }
    Ok(ClientMessage::Input(ValidInput::new(input, reach)?))
}

/// A token bucket: `rate` per second, `burst` at most.
#[derive(Debug, Clone, Copy)]
pub struct Bucket {
    tokens: f64,
    rate: f64,
    burst: f64,
    last: Instant,
}

impl Bucket {
    /// Full.
    pub fn new(rate: f64, burst: f64) -> Self {
        Bucket { tokens: burst, rate, burst, last: Instant::now() }
    }

    /// Takes a token at time `now`, if there is one.
    pub fn take(&mut self, now: Instant) -> bool {
        let dt = now.saturating_duration_since(self.last).as_secs_f64();
        self.last = now;
        self.tokens = (self.tokens + dt * self.rate).min(self.burst);
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            true
        } else {
            false
        }
    }
}
