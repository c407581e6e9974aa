//! Feedback-error learning (Kawato; Newton & Xu's Eq. 1): `τ = τ_net + u`, each joint's network
//! trained on-line after every control cycle toward `τ̂ = τ_net + s`, where `s` is the feedback
//! teaching signal (the PD part of the PID output, as Newton & Xu recommend, or all of it),
//! the target held within the joint's torque limit.
//! Our reading of the paper: docs/papers.md, Newton & Xu Eq. 1, "The networks".

use neuromotor_nn::{
    Activation, DensePlan, FilterKind, Init, Network, NetworkBuilder, Source, Workspace as NetWs,
};

use crate::controller::{check, Controller, Pid, Reference, State, TermBuf, Terms};
use crate::error::{config, Result};
use crate::inputs::FeatureEvaluator;
use crate::trajectory::Trajectory;

/// The hidden architecture of each joint's network.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Architecture {
    /// Experiment I: inputs → 13 tanh → 20 tanh → 1 linear.
    Standard,
    /// Experiment II: the first hidden layer's activations, and a filtered copy of them, feed
    /// the second layer.
    Recurrent(FilterKind),
}

/// Which feedback signal teaches the networks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Teach {
    /// The PD part of the PID output (Newton & Xu's choice: the integral makes the networks
    /// overshoot trajectory endpoints).
    Pd,
    /// The whole feedback output.
    Full,
}

/// Settings of a feedback-error-learning controller.
#[derive(Debug, Clone)]
pub struct FelConfig {
    /// Network architecture.
    pub architecture: Architecture,
    /// Hidden layer sizes (13 and 20 in the paper).
    pub hidden: [usize; 2],
    /// Initial weights uniform in ±this (the paper: small, |w| < 0.05).
    pub init_limit: f64,
    /// Learning rate of the output layer.
    pub learning_rate: f64,
    /// The hidden layers learn at this fraction of the output rate (the paper lowers them to
    /// avoid saturating the hidden units).
    pub hidden_rate_ratio: f64,
    /// The learning rate is multiplied by `shock.0` for the first `shock.1` seconds (the paper: ×5
    /// for 20 s).
    pub shock: (f64, f64),
    /// Teaching signal.
    pub teach: Teach,
    /// A network output above this (N·m) counts as divergence: learning freezes and the
    /// network is switched off.
    pub max_network_torque: Vec<f64>,
    /// Output saturation, N·m.
    pub torque_limit: Vec<f64>,
    /// Seed of the initial weights.
    pub seed: u64,
}

impl FelConfig {
    /// Newton & Xu's networks on any arm: the standard architecture, 13 and 20 tanh units,
    /// initial weights within ±0.05, the hidden layers at a fifth of `learning_rate`, no
    /// start-up boost, the PD teaching signal; outputs saturated at `torque_limit` and a network
    /// torque above 2.5 times it counted as divergence.
    pub fn newton_xu(torque_limit: Vec<f64>, learning_rate: f64, seed: u64) -> Self {
        FelConfig {
            architecture: Architecture::Standard,
            hidden: [13, 20],
            init_limit: 0.05,
            learning_rate,
            hidden_rate_ratio: 0.2,
            shock: (1.0, 0.0),
            teach: Teach::Pd,
            max_network_torque: torque_limit.iter().map(|l| 2.5 * l).collect(),
            torque_limit,
            seed,
        }
    }
}

/// What the divergence guard has seen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FelStatus {
    /// Learning is frozen (by the operator or the guard).
    pub frozen: bool,
    /// When (controller time, s) the guard tripped, and on which joint.
    pub diverged: Option<(f64, usize)>,
    /// Updates done.
    pub updates: u64,
}

/// A feedback controller (PID) plus per-joint networks learning the feedforward torque.
#[derive(Debug, Clone)]
pub struct Fel {
    pid: Pid,
    cfg: FelConfig,
    eval: FeatureEvaluator,
    nets: Vec<Network>,
    /// The fused plan of each network that is a plain dense chain (the standard
    /// architecture): it then holds the live weights and `nets` is brought up to date when
    /// read ([`Fel::networks`]); `None` runs the engine's passes (the recurrent one).
    plans: Vec<Option<DensePlan>>,
    /// Each plan's per-layer step multipliers (hidden layers `hidden_rate_ratio`, output 1).
    layer_rates: Vec<Vec<f64>>,
    /// Scratch: the steps of this tick.
    steps: Vec<f64>,
    /// Whether the plans run (see [`Fel::set_fused`]).
    fused: bool,
    initial: Vec<Vec<f64>>,
    ws: Vec<NetWs>,
    grads: Vec<Vec<f64>>,
    rates: Vec<Vec<f64>>,
    scales: Vec<Vec<f64>>,
    x: Vec<Vec<f64>>,
    teach: Vec<f64>,
    lr: f64,
    time: f64,
    status: FelStatus,
    terms: TermBuf,
    network_on: bool,
    /// The networks' own period (s) when they run slower than the loop (Newton & Xu's dual
    /// rate: control at 40 Hz, networks at 25 Hz); `None`: every tick.
    network_period: Option<f64>,
    /// When the networks next run (controller time, s).
    next_network: f64,
    /// Each joint's network torque, held between the networks' ticks.
    held_net: Vec<f64>,
}

fn joint_network(inputs: usize, cfg: &FelConfig) -> Result<Network> {
    let mut b = NetworkBuilder::new(inputs);
    let h1 = b.dense(&[Source::AllInputs], cfg.hidden[0], Activation::Tanh);
    b.with_bias(h1);
    let h2_inputs = match cfg.architecture {
        Architecture::Standard => vec![Source::Node(h1)],
        Architecture::Recurrent(f) => {
            let copy = b.filter(Source::Node(h1), f);
            vec![Source::Node(h1), Source::Node(copy)]
        }
    };
    let h2 = b.dense(&h2_inputs, cfg.hidden[1], Activation::Tanh);
    b.with_bias(h2);
    let o = b.dense(&[Source::Node(h2)], 1, Activation::Linear);
    b.with_bias(o);
    b.output(Source::Node(o));
    Ok(Network::new(&b.build(), Init::Uniform { limit: cfg.init_limit }, cfg.seed)?)
}

impl Fel {
    /// A controller: `pid` for feedback, one network per joint over `features`.
    // Over 80 lines: every setting is checked against the joint count, then
    // each joint's network, plan and buffers are built in one pass (config apart from state,
    // allocated once).
    pub fn new(pid: Pid, features: FeatureEvaluator, cfg: FelConfig) -> Result<Self> {
        let n = pid.dof();
        if features.features().len() != n {
            return Err(config(
                "fel.features",
                format!("{} feature lists for {n} joints", features.features().len()),
            ));
        }
        if cfg.max_network_torque.len() != n || cfg.torque_limit.len() != n {
            return Err(config("fel.max_network_torque", format!("needs {n} entries")));
        }
        if !(cfg.learning_rate >= 0.0
            && cfg.learning_rate.is_finite()
            && cfg.hidden_rate_ratio >= 0.0
            && cfg.init_limit >= 0.0)
        {
            return Err(config(
                "fel.learning_rate",
                "rates and the initial-weight bound must be finite and ≥ 0",
            ));
        }
        let mut nets = Vec::new();
        let mut rates = Vec::new();
        for (j, f) in features.features().iter().enumerate() {
            if f.is_empty() {
                return Err(config(
                    format!("fel.features[{j}]"),
                    "a joint needs at least one input",
                ));
            }
            let mut c = cfg.clone();
            c.seed = cfg.seed.wrapping_add(j as u64);
            let net = joint_network(f.len(), &c)?;
            let out = net.spec().nodes.len() - 1;
            let out_range = net.node_params(out);
            rates.push(
                (0..net.params().len())
                    .map(|i| if out_range.contains(&i) { 1.0 } else { cfg.hidden_rate_ratio })
                    .collect(),
            );
            nets.push(net);
        }
        let plans: Vec<Option<DensePlan>> = nets.iter().map(DensePlan::compile).collect();
        let layer_rates: Vec<Vec<f64>> = plans
            .iter()
            .map(|p| match p {
                Some(p) => (0..p.n_layers())
                    .map(|l| if l + 1 == p.n_layers() { 1.0 } else { cfg.hidden_rate_ratio })
                    .collect(),
                None => Vec::new(),
            })
            .collect();
        let steps = vec![0.0; layer_rates.iter().map(Vec::len).max().unwrap_or(0)];
        let ws = nets.iter().map(|n| n.workspace()).collect();
        let grads = nets.iter().map(|n| vec![0.0; n.params().len()]).collect();
        let scales = features.features().iter().map(|f| vec![1.0; f.len()]).collect();
        let x = features.features().iter().map(|f| vec![0.0; f.len()]).collect();
        let initial = nets.iter().map(|n| n.params().to_vec()).collect();
        Ok(Fel {
            lr: cfg.learning_rate,
            pid,
            eval: features,
            nets,
            plans,
            layer_rates,
            steps,
            fused: true,
            initial,
            ws,
            grads,
            rates,
            scales,
            x,
            teach: vec![0.0; n],
            time: 0.0,
            status: FelStatus { frozen: false, diverged: None, updates: 0 },
            terms: TermBuf::new(n),
            network_on: true,
            network_period: None,
            next_network: 0.0,
            held_net: vec![0.0; n],
            cfg,
        })
    }

    /// Sets the input scales from an exploratory motion: each feature divided by 1.1 × its
    /// largest magnitude along `samples` of `(q, q̇, q̈)`, so that |x| < 1.
    pub fn calibrate<'a>(
        &mut self,
        samples: impl IntoIterator<Item = (&'a [f64], &'a [f64], &'a [f64])>,
    ) {
        let mut peak: Vec<Vec<f64>> = self.scales.iter().map(|s| vec![0.0; s.len()]).collect();
        for (q, qd, qdd) in samples {
            self.eval.prepare(q, qd, qdd);
            for (j, p) in peak.iter_mut().enumerate() {
                for (k, pk) in p.iter_mut().enumerate() {
                    *pk = pk.max(self.eval.value(j, k, q, qd, qdd).abs());
                }
            }
        }
        for (s, p) in self.scales.iter_mut().zip(&peak) {
            for (sk, &pk) in s.iter_mut().zip(p) {
                *sk = if pk > 1e-12 { 1.0 / (1.1 * pk) } else { 1.0 };
            }
        }
    }

    /// [`Fel::calibrate`] on `ticks` samples of `trajectory`, one every `dt` seconds from 0:
    /// the inputs' scales from an exploratory motion.
    pub fn calibrate_along(&mut self, trajectory: &mut dyn Trajectory, dt: f64, ticks: usize) {
        let n = trajectory.dof();
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut samples = Vec::with_capacity(ticks);
        for k in 0..ticks {
            trajectory.sample(k as f64 * dt, &mut q, &mut qd, &mut qdd);
            samples.push((q.clone(), qd.clone(), qdd.clone()));
        }
        self.calibrate(samples.iter().map(|(a, b, c)| (&a[..], &b[..], &c[..])));
    }

    /// The input scales.
    pub fn scales(&self) -> &[Vec<f64>] {
        &self.scales
    }

    /// Changes the learning rate (the operator's setting; any tick; 0 stops learning).
    ///
    /// # Errors
    /// A negative or non-finite rate (the rate is left as it was).
    pub fn set_learning_rate(&mut self, lr: f64) -> Result<()> {
        if !(lr >= 0.0 && lr.is_finite()) {
            return Err(config("learning_rate", format!("must be finite and ≥ 0, got {lr}")));
        }
        self.lr = lr;
        Ok(())
    }

    /// The learning rate.
    pub fn learning_rate(&self) -> f64 {
        self.lr
    }

    /// The output saturation per joint, N·m.
    pub fn torque_limit(&self) -> &[f64] {
        &self.cfg.torque_limit
    }

    /// Freezes (true) or resumes (false) learning. Resuming after the divergence guard tripped
    /// requires [`Fel::reset_weights`].
    pub fn freeze(&mut self, frozen: bool) {
        self.status.frozen = frozen || self.status.diverged.is_some();
    }

    /// Restores the initial weights and clears the guard.
    pub fn reset_weights(&mut self) {
        for (n, w) in self.nets.iter_mut().zip(&self.initial) {
            n.params_mut().copy_from_slice(w);
        }
        self.reload_plans();
        for w in &mut self.ws {
            w.reset();
        }
        self.status = FelStatus { frozen: false, diverged: None, updates: 0 };
        self.time = 0.0;
    }

    /// Runs the networks at their own period (s), slower than the loop, as Newton & Xu's
    /// dual-rate system did (PID at 40 Hz, networks at 25 Hz): at the first control tick at or
    /// after each network tick they compute and learn; between, their last torque is held and
    /// nothing is learnt. `None` (the default) runs them every tick.
    ///
    /// # Errors
    /// A period that is not finite and positive (nothing is changed).
    pub fn set_network_period(&mut self, period: Option<f64>) -> Result<()> {
        if let Some(p) = period {
            if !(p.is_finite() && p > 0.0) {
                return Err(config(
                    "fel.network_period",
                    format!("must be finite and > 0 s, got {p}"),
                ));
            }
        }
        self.network_period = period;
        self.next_network = self.time;
        Ok(())
    }

    /// The networks' own period, if they run slower than the loop.
    pub fn network_period(&self) -> Option<f64> {
        self.network_period
    }

    /// Switches the networks in (true, the default) or out (false): out, the controller is its
    /// PID alone — no network torque and no learning — with the weights kept as they are, so an
    /// operator can compare PID and PID + network on one arm without losing what was learnt.
    pub fn set_network_enabled(&mut self, on: bool) {
        self.network_on = on;
    }

    /// Whether the networks are switched in.
    pub fn network_enabled(&self) -> bool {
        self.network_on
    }

    /// The weights of every joint's network (one vector per joint, in the networks' parameter
    /// order).
    pub fn weights(&self) -> Vec<Vec<f64>> {
        self.nets
            .iter()
            .zip(&self.plans)
            .map(|(n, plan)| {
                let mut w = n.params().to_vec();
                if let (Some(p), true) = (plan, self.fused) {
                    p.store_params(&mut w).expect("the plan was compiled from this network");
                }
                w
            })
            .collect()
    }

    /// Runs the fused plans (true, the default) or the engine's general passes (false) for the
    /// networks that have a plan: the same learning up to rounding (tested), the plans about
    /// 2.5× faster. Switching carries the weights over.
    pub fn set_fused(&mut self, on: bool) {
        if on == self.fused {
            return;
        }
        if on {
            self.fused = true;
            self.reload_plans();
        } else {
            let _ = self.networks();
            self.fused = false;
        }
    }

    /// How many weights each joint's network has.
    pub fn weight_counts(&self) -> Vec<usize> {
        self.nets.iter().map(|n| n.params().len()).collect()
    }

    /// The plans take the networks' parameters (after they were set from outside).
    fn reload_plans(&mut self) {
        if !self.fused {
            return;
        }
        for (p, n) in self.plans.iter_mut().zip(&self.nets) {
            if let Some(p) = p {
                p.load(n).expect("the plan was compiled from this network");
            }
        }
    }

    /// Replaces every joint's weights (saved by [`Fel::weights`]) and clears the guard; the
    /// filters' state is cleared too. The initial weights that [`Fel::reset_weights`] restores
    /// are unchanged.
    ///
    /// # Errors
    /// The wrong number of joints or of weights for a joint, or a non-finite weight (nothing
    /// is changed).
    pub fn set_weights(&mut self, weights: &[Vec<f64>]) -> Result<()> {
        if weights.len() != self.nets.len() {
            return Err(config(
                "weights",
                format!("{} networks for {} joints", weights.len(), self.nets.len()),
            ));
        }
        for (j, (n, w)) in self.nets.iter().zip(weights).enumerate() {
            if w.len() != n.params().len() {
                return Err(config(
                    format!("weights[{j}]"),
                    format!("{} weights where the network has {}", w.len(), n.params().len()),
                ));
            }
            if let Some(k) = w.iter().position(|v| !v.is_finite()) {
                return Err(config(format!("weights[{j}][{k}]"), "must be finite"));
            }
        }
        for (n, w) in self.nets.iter_mut().zip(weights) {
            n.params_mut().copy_from_slice(w);
        }
        self.reload_plans();
        for w in &mut self.ws {
            w.reset();
        }
        self.status.diverged = None;
        Ok(())
    }

    /// The guard's and learner's state.
    pub fn status(&self) -> FelStatus {
        self.status
    }

    /// The networks, their parameters brought up to date from the fused plans.
    pub fn networks(&mut self) -> &[Network] {
        if self.fused {
            for (n, p) in self.nets.iter_mut().zip(&self.plans) {
                if let Some(p) = p {
                    p.store(n).expect("the plan was compiled from this network");
                }
            }
        }
        &self.nets
    }

    /// The feedback controller.
    pub fn feedback(&self) -> &Pid {
        &self.pid
    }

    fn trip(&mut self, joint: usize) {
        if self.status.diverged.is_none() {
            self.status.diverged = Some((self.time, joint));
        }
        self.status.frozen = true;
    }

    /// Joint `j`'s network torque on its present inputs; a non-finite or too large one trips
    /// the guard and gives 0.
    #[inline]
    fn network_torque(&mut self, j: usize) -> Result<f64> {
        let mut y = [0.0];
        match &mut self.plans[j] {
            Some(p) if self.fused => p.forward(&self.x[j], &mut y)?,
            _ => self.nets[j].forward(&mut self.ws[j], &self.x[j], &mut y)?,
        }
        let tn = y[0];
        if !tn.is_finite() || tn.abs() > self.cfg.max_network_torque[j] {
            self.trip(j);
            return Ok(0.0);
        }
        Ok(tn)
    }

    /// One step of joint `j`'s network toward `τ_net + s` (`dL/dy = −s`, `s` the teaching
    /// signal) at rate `lr`; parameters that go non-finite are put back to their initial
    /// values and trip the guard.
    #[inline]
    fn learn_joint(&mut self, j: usize, lr: f64) -> Result<()> {
        let finite = if let (Some(plan), true) = (&mut self.plans[j], self.fused) {
            let steps = &mut self.steps[..self.layer_rates[j].len()];
            for (st, r) in steps.iter_mut().zip(&self.layer_rates[j]) {
                *st = lr * r;
            }
            plan.backward_sgd(&[-self.teach[j]], steps)?
        } else {
            let g = &mut self.grads[j];
            g.iter_mut().for_each(|v| *v = 0.0);
            self.nets[j].backward(&mut self.ws[j], &[-self.teach[j]], g)?;
            let (p, mask) = self.nets[j].params_and_mask();
            let mut finite = true;
            for ((pi, (&gi, &ri)), &t) in p.iter_mut().zip(g.iter().zip(&self.rates[j])).zip(mask) {
                if t {
                    *pi -= lr * ri * gi;
                    finite &= pi.is_finite();
                }
            }
            finite
        };
        if !finite {
            let init = &self.initial[j];
            self.nets[j].params_mut().copy_from_slice(init);
            if let (Some(plan), true) = (&mut self.plans[j], self.fused) {
                plan.load_params(init)?;
            }
            self.trip(j);
        }
        Ok(())
    }
}

impl Controller for Fel {
    fn dof(&self) -> usize {
        self.pid.dof()
    }

    fn control(
        &mut self,
        m: &State<'_>,
        r: &Reference<'_>,
        dt: f64,
        tau: &mut [f64],
    ) -> Result<()> {
        let n = self.pid.dof();
        check(n, m, r, tau)?;
        self.pid.control(m, r, dt, tau)?;
        match self.cfg.teach {
            Teach::Pd => self.pid.pd_part(&mut self.teach),
            Teach::Full => self.teach.copy_from_slice(self.pid.terms().feedback),
        }
        // On the dual rate, the networks run at the first tick at or after their own; the
        // tolerance absorbs the sum of the loop's steps drifting from the exact times.
        let net_tick = match self.network_period {
            None => true,
            Some(p) if self.time + 1e-9 >= self.next_network => {
                while self.next_network <= self.time + 1e-9 {
                    self.next_network += p;
                }
                true
            }
            Some(_) => false,
        };
        if net_tick {
            self.eval.prepare(r.q, r.qd, r.qdd);
        }
        let shock = if self.time < self.cfg.shock.1 { self.cfg.shock.0 } else { 1.0 };
        let lr = if net_tick { self.lr * shock } else { 0.0 };
        for j in 0..n {
            let net_on = self.network_on && self.status.diverged.is_none();
            let tn = if !net_on {
                0.0
            } else if net_tick {
                for k in 0..self.x[j].len() {
                    self.x[j][k] = self.eval.value(j, k, r.q, r.qd, r.qdd) * self.scales[j][k];
                }
                let tn = self.network_torque(j)?;
                self.held_net[j] = tn;
                tn
            } else {
                self.held_net[j]
            };
            let u = self.pid.terms().feedback[j];
            let total = (tn + u).clamp(-self.cfg.torque_limit[j], self.cfg.torque_limit[j]);
            tau[j] = if total.is_finite() {
                total
            } else {
                u.clamp(-self.cfg.torque_limit[j], self.cfg.torque_limit[j])
            };
            self.terms.p[j] = self.pid.terms().p[j];
            self.terms.i[j] = self.pid.terms().i[j];
            self.terms.d[j] = self.pid.terms().d[j];
            self.terms.feedback[j] = u;
            self.terms.network[j] = tn;
            self.terms.total[j] = tau[j];
            // Learn from this cycle: toward τ̂ = τ_net + s, i.e. dL/dy = −s.
            // Nothing is learnt from a tick whose reading was replaced by a held one: the
            // feedback then teaches about the held reading, not the arm.
            let held = self.pid.holding();
            if net_on && !held && !self.status.frozen && lr > 0.0 && self.status.diverged.is_none()
            {
                // The target no further than the actuator reaches: a PD part beyond the torque
                // limit (the arm far off its reference, the output saturated) would teach a
                // torque no command can deliver and grow the network to the guard's level.
                let l = self.cfg.torque_limit[j];
                self.teach[j] = (tn + self.teach[j]).clamp(-l, l) - tn;
                self.learn_joint(j, lr)?;
            }
        }
        if !self.status.frozen && self.network_on && lr > 0.0 {
            self.status.updates += 1;
        }
        self.time += dt;
        Ok(())
    }

    fn reset(&mut self) {
        self.pid.reset();
        self.next_network = self.time;
        self.held_net.fill(0.0);
        for w in &mut self.ws {
            w.reset();
        }
        self.terms.clear();
    }

    fn terms(&self) -> Terms<'_> {
        self.terms.view()
    }
}
