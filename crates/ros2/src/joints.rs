//! Joint states as the arm's vector: a `sensor_msgs/JointState`'s joints matched to the URDF's
//! by *name* (any order, extra joints ignored), its lengths and values checked before anything
//! acts on them.

use crate::msgs::JointState;

/// Why a joint state was refused (each counted by the node, none acted on).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Refusal {
    /// A joint of the arm is not in the message.
    #[error("joint '{0}' is missing from the joint state")]
    Missing(String),
    /// `position` (or a non-empty `velocity` / `effort`) is not as long as `name`.
    #[error("{field} has {got} values for {names} names")]
    Length {
        /// The field.
        field: &'static str,
        /// Its length.
        got: usize,
        /// The names' count.
        names: usize,
    },
    /// A value the arm's joints need is NaN or infinite.
    #[error("{field} of joint '{joint}' is not finite ({value})")]
    NotFinite {
        /// The field.
        field: &'static str,
        /// The joint.
        joint: String,
        /// The value.
        value: f64,
    },
    /// A name appears twice.
    #[error("joint '{0}' appears twice")]
    Twice(String),
    /// The message has no velocity and the node needs it.
    #[error("the joint state has no velocity")]
    NoVelocity,
    /// A joint the arm does not have (a reference names only the arm's joints).
    #[error("joint '{0}' is not one of the arm's")]
    Unknown(String),
    /// A trajectory without points.
    #[error("the trajectory has no points")]
    Empty,
    /// A trajectory point's time not after the one before.
    #[error("a point at {at} s from the start follows one at {after} s: times must increase")]
    Time {
        /// Its time from the start, s.
        at: f64,
        /// The time before it, s.
        after: f64,
    },
    /// It came from a publisher other than the one the node pinned at start.
    #[error("a second publisher of joint states: refused (the node takes states from the one it pinned at start)")]
    Foreign,
}

/// The arm's joints by name, and where each sits in the last message's layout (cached: a
/// robot sends the same layout every time, so matching is a comparison, not a search).
#[derive(Debug, Clone)]
pub struct JointMap {
    names: Vec<String>,
    /// For each of the arm's joints, its index in the message layout last seen.
    index: Vec<usize>,
    /// The message layout `index` was made for.
    layout: Vec<String>,
}

/// One joint state in the arm's order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ArmState {
    /// Stamp, s.
    pub stamp: f64,
    /// Positions.
    pub q: Vec<f64>,
    /// Velocities.
    pub qd: Vec<f64>,
    /// Efforts, when the message has them.
    pub effort: Option<Vec<f64>>,
}

impl ArmState {
    /// An empty state for `n` joints.
    pub fn zeros(n: usize) -> ArmState {
        ArmState { stamp: 0.0, q: vec![0.0; n], qd: vec![0.0; n], effort: None }
    }
}

impl JointMap {
    /// The arm's joints, in its (the URDF's) order.
    pub fn new(names: Vec<String>) -> JointMap {
        JointMap { index: Vec::with_capacity(names.len()), names, layout: Vec::new() }
    }

    /// The arm's joint names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Reads `m` into `out` in the arm's order.
    ///
    /// # Errors
    /// A [`Refusal`]: a joint missing, a length that does not match the names, a value not
    /// finite, a name twice, no velocity; `out` is then left as it was.
    pub fn read(&mut self, m: &JointState, out: &mut ArmState) -> Result<(), Refusal> {
        let k = m.name.len();
        if m.position.len() != k {
            return Err(Refusal::Length { field: "position", got: m.position.len(), names: k });
        }
        if m.velocity.is_empty() {
            return Err(Refusal::NoVelocity);
        }
        for (field, v) in [("velocity", &m.velocity), ("effort", &m.effort)] {
            if !v.is_empty() && v.len() != k {
                return Err(Refusal::Length { field, got: v.len(), names: k });
            }
        }
        if self.layout != m.name {
            self.relayout(&m.name)?;
        }
        let finite = |field: &'static str, v: &[f64], j: usize| -> Result<f64, Refusal> {
            let x = v[self.index[j]];
            if x.is_finite() {
                Ok(x)
            } else {
                Err(Refusal::NotFinite { field, joint: self.names[j].clone(), value: x })
            }
        };
        // Check every value first: nothing is written from a message that is refused.
        for j in 0..self.names.len() {
            finite("position", &m.position, j)?;
            finite("velocity", &m.velocity, j)?;
            if !m.effort.is_empty() {
                finite("effort", &m.effort, j)?;
            }
        }
        out.q.resize(self.names.len(), 0.0);
        out.qd.resize(self.names.len(), 0.0);
        for j in 0..self.names.len() {
            out.q[j] = m.position[self.index[j]];
            out.qd[j] = m.velocity[self.index[j]];
        }
        if m.effort.is_empty() {
            out.effort = None;
        } else {
            // The buffer is kept from one message to the next: no allocation per state.
            let e = out.effort.get_or_insert_with(Vec::new);
            e.clear();
            e.extend(self.index.iter().map(|&i| m.effort[i]));
        }
        out.stamp = m.header.stamp.as_secs_f64();
        Ok(())
    }

    fn relayout(&mut self, layout: &[String]) -> Result<(), Refusal> {
        for (i, a) in layout.iter().enumerate() {
            if layout[..i].contains(a) {
                return Err(Refusal::Twice(a.clone()));
            }
        }
        let mut index = Vec::with_capacity(self.names.len());
        for n in &self.names {
            match layout.iter().position(|x| x == n) {
                Some(i) => index.push(i),
                None => return Err(Refusal::Missing(n.clone())),
            }
        }
        self.index = index;
        self.layout = layout.to_vec();
        Ok(())
    }
}
