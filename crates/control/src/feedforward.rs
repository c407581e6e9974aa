//! A fitted inverse-dynamics model as feedforward (Tsuji & Ito learn the model for this):
//! `τ = f̂(q_r, q̇_r, q̈_r) + feedback`, the model's joints mapped to the arm's by name, with
//! optional on-line adaptation on top: Newton & Xu's networks (a [`Fel`] as the feedback),
//! learning by feedback error what the model leaves, or the model itself learning from what
//! the arm did ([`Adaptation`]: the random-feature model's recursive least squares, LWPR's
//! receptive fields).

use neuromotor_invdyn::fit::ModelFile;
use neuromotor_invdyn::Predictor;

use crate::controller::{check, Controller, Pid, Reference, State, TermBuf, Terms};
use crate::error::{config, Result};
use crate::fel::Fel;

/// A model file's prediction at the reference, in the arm's joint order, allocation-free.
#[derive(Debug, Clone)]
pub struct ModelFeedforward {
    predictor: Predictor,
    /// Model joint `k` is arm joint `map[k]`.
    map: Vec<usize>,
    x: Vec<f64>,
    out: Vec<f64>,
    method: String,
    forgetting: f64,
}

impl ModelFeedforward {
    /// The model of `file` for an arm whose joints are `joints` (in its order): a file naming
    /// its joints is matched by name (any order); one that does not is taken in the arm's
    /// order when the counts agree.
    ///
    /// # Errors
    /// A model of other outputs than joint torques, joints of the model the arm lacks or of
    /// the arm the model lacks (named), or a count that differs.
    pub fn new(file: &ModelFile, joints: &[String]) -> Result<Self> {
        let n = joints.len();
        if file.outputs() != file.dof() {
            return Err(config(
                "feedforward",
                format!(
                    "the model predicts {} outputs for {} joints; a feedforward needs one torque \
                     per joint",
                    file.outputs(),
                    file.dof()
                ),
            ));
        }
        let map = match file.joints() {
            Some(names) => {
                let missing: Vec<&str> =
                    names.iter().filter(|m| !joints.contains(m)).map(String::as_str).collect();
                let extra: Vec<&str> =
                    joints.iter().filter(|j| !names.contains(j)).map(String::as_str).collect();
                if !missing.is_empty() || !extra.is_empty() {
                    let mut m = String::from("the model's joints are not the arm's:");
                    if !missing.is_empty() {
                        m.push_str(&format!(" the arm has no {}", missing.join(", ")));
                    }
                    if !extra.is_empty() {
                        m.push_str(&format!(
                            "{} the model has no {}",
                            if missing.is_empty() { "" } else { ";" },
                            extra.join(", ")
                        ));
                    }
                    return Err(config("feedforward", m));
                }
                names.iter().map(|m| joints.iter().position(|j| j == m).expect("found")).collect()
            }
            None if file.dof() == n => (0..n).collect(),
            None => {
                return Err(config(
                    "feedforward",
                    format!("the model has {} joints, the arm {n}", file.dof()),
                ))
            }
        };
        Ok(ModelFeedforward {
            predictor: Predictor::new(file.model()),
            map,
            x: vec![0.0; 3 * n],
            out: vec![0.0; n],
            method: file.method().to_string(),
            forgetting: 1.0,
        })
    }

    /// Joints.
    pub fn dof(&self) -> usize {
        self.map.len()
    }

    /// The method that fitted the model.
    pub fn method(&self) -> &str {
        &self.method
    }

    /// The model's torque at `(q, q̇, q̈)` (arm order) into `tau` (arm order).
    ///
    /// # Errors
    /// Wrong lengths.
    pub fn torque(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) -> Result<()> {
        let n = self.map.len();
        for (k, &j) in self.map.iter().enumerate() {
            self.x[k] = q[j];
            self.x[n + k] = qd[j];
            self.x[2 * n + k] = qdd[j];
        }
        self.predictor.predict_row(&self.x, &mut self.out)?;
        for (k, &j) in self.map.iter().enumerate() {
            tau[j] = self.out[k];
        }
        Ok(())
    }
}

impl ModelFeedforward {
    /// Whether the model learns on-line (random features, LWPR, or a per-output model with
    /// such a part).
    pub fn learns(&self) -> bool {
        self.predictor.learns()
    }

    /// Learns that `tau` (arm order) moved the arm at `(q, q̇, q̈)`; allocation-free once
    /// adaptation is prepared.
    ///
    /// # Errors
    /// A model that does not learn on-line.
    pub fn learn(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &[f64]) -> Result<()> {
        let n = self.map.len();
        for (k, &j) in self.map.iter().enumerate() {
            self.x[k] = q[j];
            self.x[n + k] = qd[j];
            self.x[2 * n + k] = qdd[j];
            self.out[k] = tau[j];
        }
        self.predictor.learn_row(&self.x, &self.out, self.forgetting)?;
        Ok(())
    }
}

/// On-line adaptation of the feedforward model from what the arm did: every `every` ticks,
/// the torque applied over the last tick is learned at the measured state at the tick's middle
/// and the acceleration its velocity change gives — what the arm's inverse dynamics maps to
/// that torque, so that the model learns the plant (friction, a payload) and not the
/// controller. The random-feature model learns by recursive least squares, LWPR by its own
/// updates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adaptation {
    /// Ticks between updates (≥ 1): an update of 500 random features costs about as much as
    /// a few hundred predictions.
    pub every: usize,
    /// The recursive least squares' forgetting factor, in `(0, 1]` (1: none).
    pub forgetting: f64,
}

impl Default for Adaptation {
    fn default() -> Self {
        Adaptation { every: 5, forgetting: 1.0 }
    }
}

/// The last tick, for learning from it at the next.
#[derive(Debug, Clone)]
struct Online {
    spec: Adaptation,
    tick: usize,
    have: bool,
    learned: usize,
    q: Vec<f64>,
    qd: Vec<f64>,
    tau: Vec<f64>,
    mid_q: Vec<f64>,
    mid_qd: Vec<f64>,
    qdd: Vec<f64>,
}

impl Online {
    fn new(spec: Adaptation, n: usize) -> Self {
        let z = vec![0.0; n];
        Online {
            spec,
            tick: 0,
            have: false,
            learned: 0,
            q: z.clone(),
            qd: z.clone(),
            tau: z.clone(),
            mid_q: z.clone(),
            mid_qd: z.clone(),
            qdd: z,
        }
    }

    /// Learns the last tick into `model` when one is due.
    fn learn(&mut self, model: &mut ModelFeedforward, m: &State<'_>, dt: f64) -> Result<()> {
        if self.have && dt > 0.0 && self.tick % self.spec.every == 0 {
            for j in 0..self.q.len() {
                self.mid_q[j] = 0.5 * (self.q[j] + m.q[j]);
                self.mid_qd[j] = 0.5 * (self.qd[j] + m.qd[j]);
                self.qdd[j] = (m.qd[j] - self.qd[j]) / dt;
            }
            model.learn(&self.mid_q, &self.mid_qd, &self.qdd, &self.tau)?;
            self.learned += 1;
        }
        Ok(())
    }

    fn remember(&mut self, m: &State<'_>, tau: &[f64]) {
        self.q.copy_from_slice(m.q);
        self.qd.copy_from_slice(m.qd);
        self.tau.copy_from_slice(tau);
        self.have = true;
        self.tick += 1;
    }
}

/// The feedback under the model.
#[derive(Debug, Clone)]
enum Feedback {
    Pid(Box<Pid>),
    Fel(Box<Fel>),
}

impl Feedback {
    fn controller(&mut self) -> &mut dyn Controller {
        match self {
            Feedback::Pid(p) => &mut **p,
            Feedback::Fel(f) => &mut **f,
        }
    }
}

/// `τ = f̂(q_r, q̇_r, q̈_r) + feedback`, the feedback a PID or a feedback-error
/// learner (whose networks then learn what the model leaves); the sum saturated at the
/// torque limits. Allocation-free per tick.
#[derive(Debug, Clone)]
pub struct Feedforward {
    model: ModelFeedforward,
    feedback: Feedback,
    limit: Vec<f64>,
    model_tau: Vec<f64>,
    terms: TermBuf,
    online: Option<Online>,
    frozen: bool,
}

impl Feedforward {
    /// The model over a PID.
    ///
    /// # Errors
    /// The model's joints other than the PID's count.
    pub fn with_pid(model: ModelFeedforward, pid: Pid) -> Result<Self> {
        let limit = pid.gains().torque_limit.clone();
        Self::build(model, Feedback::Pid(Box::new(pid)), limit)
    }

    /// The model over a feedback-error learner: its networks learn what the model leaves.
    ///
    /// # Errors
    /// The model's joints other than the learner's count.
    pub fn with_fel(model: ModelFeedforward, fel: Fel) -> Result<Self> {
        let limit = fel.torque_limit().to_vec();
        Self::build(model, Feedback::Fel(Box::new(fel)), limit)
    }

    fn build(model: ModelFeedforward, feedback: Feedback, limit: Vec<f64>) -> Result<Self> {
        let n = model.dof();
        if limit.len() != n {
            return Err(config(
                "feedforward",
                format!("the model has {n} joints, the feedback {}", limit.len()),
            ));
        }
        Ok(Feedforward {
            model,
            feedback,
            limit,
            model_tau: vec![0.0; n],
            terms: TermBuf::new(n),
            online: None,
            frozen: false,
        })
    }

    /// The model adapting on-line ([`Adaptation`]) under the PID; every buffer made here.
    ///
    /// # Errors
    /// A model that does not learn on-line (naming its method), a feedback-error learner as
    /// the feedback (its networks and the model would learn the same torque), `every` of 0 or
    /// a forgetting factor outside `(0, 1]`.
    pub fn adapting(mut self, spec: Adaptation) -> Result<Self> {
        if !self.model.learns() {
            return Err(config(
                "adapt",
                format!(
                    "the feedforward model ({}) does not learn on-line; fit it with features or \
                     lwpr",
                    self.model.method
                ),
            ));
        }
        if matches!(self.feedback, Feedback::Fel(_)) {
            return Err(config(
                "adapt",
                "the model adapts under a PID; under feedback-error learning the networks \
                 learn what it leaves",
            ));
        }
        if spec.every == 0 || !(spec.forgetting > 0.0 && spec.forgetting <= 1.0) {
            return Err(config("adapt", "every ≥ 1 and a forgetting factor in (0, 1] are needed"));
        }
        self.model.forgetting = spec.forgetting;
        self.model.predictor.prepare_online();
        self.online = Some(Online::new(spec, self.model.dof()));
        Ok(self)
    }

    /// Rows the model has learned on-line.
    pub fn learned(&self) -> usize {
        self.online.as_ref().map_or(0, |o| o.learned)
    }

    /// Stops (or resumes) the learning: the networks' on top of the model, or the model's own.
    pub fn freeze(&mut self, frozen: bool) {
        if let Feedback::Fel(f) = &mut self.feedback {
            f.freeze(frozen);
        }
        self.frozen = frozen;
    }

    /// The model under the feedback.
    pub fn model(&self) -> &ModelFeedforward {
        &self.model
    }

    /// The feedback-error learner under the model, if that is the feedback.
    pub fn fel(&self) -> Option<&Fel> {
        match &self.feedback {
            Feedback::Fel(f) => Some(f),
            Feedback::Pid(_) => None,
        }
    }

    /// The feedback-error learner under the model, to change (its learning rate, weights).
    pub fn fel_mut(&mut self) -> Option<&mut Fel> {
        match &mut self.feedback {
            Feedback::Fel(f) => Some(f),
            Feedback::Pid(_) => None,
        }
    }
}

impl Controller for Feedforward {
    fn dof(&self) -> usize {
        self.model.dof()
    }

    fn control(
        &mut self,
        m: &State<'_>,
        r: &Reference<'_>,
        dt: f64,
        tau: &mut [f64],
    ) -> Result<()> {
        let n = self.model.dof();
        check(n, m, r, tau)?;
        if let Some(o) = self.online.as_mut().filter(|_| !self.frozen) {
            o.learn(&mut self.model, m, dt)?;
        }
        self.model.torque(r.q, r.qd, r.qdd, &mut self.model_tau)?;
        self.feedback.controller().control(m, r, dt, tau)?;
        let t = self.feedback.controller().terms();
        for j in 0..n {
            let ff = if self.model_tau[j].is_finite() { self.model_tau[j] } else { 0.0 };
            let total = (ff + t.feedback[j] + t.network[j]).clamp(-self.limit[j], self.limit[j]);
            self.terms.p[j] = t.p[j];
            self.terms.i[j] = t.i[j];
            self.terms.d[j] = t.d[j];
            self.terms.feedback[j] = t.feedback[j];
            self.terms.network[j] = t.network[j];
            self.terms.model[j] = ff;
            self.terms.total[j] = total;
            tau[j] = total;
        }
        if let Some(o) = self.online.as_mut() {
            o.remember(m, tau);
        }
        Ok(())
    }

    fn reset(&mut self) {
        self.feedback.controller().reset();
        self.terms.clear();
        if let Some(o) = self.online.as_mut() {
            o.have = false;
        }
    }

    fn terms(&self) -> Terms<'_> {
        self.terms.view()
    }
}
