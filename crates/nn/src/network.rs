//! The compiled network: a static graph over buffers allocated once, with exact
//! backpropagation.

use std::ops::Range;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{check_len, NnError, Result};
use crate::function::{tanh_slice, Activation, Function, Resolved, UserFunction};
use crate::spec::{FilterKind, NetworkSpec, NodeSpec, Source, SPEC_VERSION};

/// How weights without given values are initialised.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Init {
    /// Uniform in (−limit, limit) (Tsuji & Ito: |w| < 1).
    Uniform {
        /// Bound.
        limit: f64,
    },
    /// Uniform in ±√(6 / (fan_in + fan_out)) (Glorot & Bengio).
    Xavier,
}

#[derive(Debug, Clone)]
pub(crate) enum Affine {
    Dense(Activation),
    Known(Vec<Resolved>),
}

#[derive(Debug, Clone)]
pub(crate) enum Op {
    Affine {
        kind: Affine,
        inputs: Vec<usize>,
        /// Start of this node's gathered inputs in the `x` scratch.
        x: usize,
        units: usize,
        bias: bool,
        /// Parameter offset (row-major `units × (inputs + bias)`).
        w: usize,
        /// Start of outputs in `act` and of pre-activations in `pre`.
        out: usize,
        pre: usize,
    },
    Product {
        factors: Vec<Vec<usize>>,
        out: usize,
    },
    Filter {
        inputs: Vec<usize>,
        out: usize,
        hist: usize,
        window: usize,
        gain: f64,
        delay: bool,
        slot: usize,
    },
}

/// Scratch and state of one network: activations, gradients, filter histories. Allocated once
/// by [`Network::workspace`]; nothing allocates afterwards.
#[derive(Debug, Clone)]
pub struct Workspace {
    act: Vec<f64>,
    pre: Vec<f64>,
    x: Vec<f64>,
    dact: Vec<f64>,
    dx: Vec<f64>,
    hist: Vec<f64>,
    pos: Vec<usize>,
    n_inputs: usize,
}

impl Workspace {
    /// Clears the temporal filters' state (as at the start of a run).
    pub fn reset(&mut self) {
        self.hist.iter_mut().for_each(|h| *h = 0.0);
        self.pos.iter_mut().for_each(|p| *p = 0);
    }

    /// Gradient of the last backward pass with respect to the network inputs.
    pub fn input_gradient(&self) -> &[f64] {
        &self.dact[..self.n_inputs]
    }
}

/// A network ready to run: compiled graph plus its parameters.
#[derive(Debug, Clone)]
pub struct Network {
    spec: NetworkSpec,
    pub(crate) ops: Vec<Op>,
    pub(crate) n_inputs: usize,
    pub(crate) outputs: Vec<usize>,
    pub(crate) act_len: usize,
    pub(crate) pre_len: usize,
    pub(crate) x_len: usize,
    hist_len: usize,
    pub(crate) n_filters: usize,
    pub(crate) params: Vec<f64>,
    trainable: Vec<bool>,
    /// The mask the spec itself gives (fixed weights, frozen subnets).
    spec_trainable: Vec<bool>,
    node_params: Vec<Range<usize>>,
}

fn spec_err(field: impl Into<String>, message: impl Into<String>) -> NnError {
    NnError::Spec { field: field.into(), message: message.into() }
}

/// State of compilation shared through nested subnets.
struct Compiler<'a> {
    ops: Vec<Op>,
    act_len: usize,
    pre_len: usize,
    x_len: usize,
    hist_len: usize,
    n_filters: usize,
    params: Vec<f64>,
    trainable: Vec<bool>,
    rng: ChaCha8Rng,
    init: Init,
    functions: &'a [UserFunction],
}

/// A spec's version and input count.
fn check_header(spec: &NetworkSpec, inputs: usize, path: &str) -> Result<()> {
    if spec.version > SPEC_VERSION {
        return Err(spec_err(
            format!("{path}version"),
            format!("version {} is newer than the supported {SPEC_VERSION}", spec.version),
        ));
    }
    if spec.version == 0 {
        return Err(spec_err(format!("{path}version"), "version must be at least 1"));
    }
    if spec.inputs != inputs {
        return Err(spec_err(
            format!("{path}inputs"),
            format!("declares {} inputs but is given {inputs}", spec.inputs),
        ));
    }
    Ok(())
}

/// Where a (sub)network's sources live: its inputs' flat indices and each earlier node's
/// outputs.
struct Scope<'s> {
    inputs: &'s [usize],
    node_out: Vec<Vec<usize>>,
}

impl Scope<'_> {
    fn resolve(&self, s: &Source, field: &str) -> Result<Vec<usize>> {
        let inputs = self.inputs;
        match *s {
            Source::Input(i) => inputs.get(i).map(|&x| vec![x]).ok_or_else(|| {
                spec_err(field, format!("input {i} does not exist ({} inputs)", inputs.len()))
            }),
            Source::AllInputs => Ok(inputs.to_vec()),
            Source::Node(k) => self
                .node_out
                .get(k)
                .cloned()
                .ok_or_else(|| spec_err(field, format!("node {k} is not an earlier node"))),
            Source::Unit(k, u) => {
                let n = self
                    .node_out
                    .get(k)
                    .ok_or_else(|| spec_err(field, format!("node {k} is not an earlier node")))?;
                n.get(u).map(|&x| vec![x]).ok_or_else(|| {
                    spec_err(field, format!("node {k} has {} units, not {}", n.len(), u + 1))
                })
            }
        }
    }

    fn gather(&self, srcs: &[Source], field: String) -> Result<Vec<usize>> {
        let mut v = Vec::new();
        for (j, s) in srcs.iter().enumerate() {
            v.extend(self.resolve(s, &format!("{field}[{j}]"))?);
        }
        if v.is_empty() {
            return Err(spec_err(field, "no inputs"));
        }
        Ok(v)
    }
}

impl Compiler<'_> {
    /// Compiles `spec` whose inputs live at flat indices `inputs`; returns the flat indices of
    /// its outputs and the parameter range of each of its nodes.
    fn compile(
        &mut self,
        spec: &NetworkSpec,
        inputs: &[usize],
        path: &str,
        trainable: bool,
    ) -> Result<(Vec<usize>, Vec<Range<usize>>)> {
        check_header(spec, inputs.len(), path)?;
        let mut scope = Scope { inputs, node_out: Vec::with_capacity(spec.nodes.len()) };
        let mut ranges = Vec::with_capacity(spec.nodes.len());
        for (i, node) in spec.nodes.iter().enumerate() {
            let field = format!("{path}nodes[{i}]");
            let p0 = self.params.len();
            let outs = match node {
                NodeSpec::Dense {
                    inputs: srcs,
                    units,
                    activation,
                    bias,
                    trainable: tr,
                    weights,
                    ..
                } => {
                    let idx = scope.gather(srcs, format!("{field}.inputs"))?;
                    let kind = Affine::Dense(*activation);
                    let tr = trainable && *tr;
                    self.affine(kind, idx, *units, *bias, weights.as_deref(), tr, &field)?
                }
                NodeSpec::Known {
                    inputs: srcs, functions, bias, trainable: tr, weights, ..
                } => {
                    let idx = scope.gather(srcs, format!("{field}.inputs"))?;
                    let fs = self.resolve_functions(functions, &field)?;
                    let units = fs.len();
                    let (kind, tr) = (Affine::Known(fs), trainable && *tr);
                    self.affine(kind, idx, units, *bias, weights.as_deref(), tr, &field)?
                }
                NodeSpec::Product { factors, .. } => self.product(factors, &scope, &field)?,
                NodeSpec::Filter { input, filter, .. } => {
                    let idx = scope.resolve(input, &format!("{field}.input"))?;
                    self.filter(idx, *filter, &field)?
                }
                NodeSpec::Subnet { inputs: srcs, network, params, trainable: tr, .. } => {
                    let idx = scope.gather(srcs, format!("{field}.inputs"))?;
                    let sub = format!("{field}.network.");
                    let (outs, _) = self.compile(network, &idx, &sub, trainable && *tr)?;
                    if let Some(p) = params {
                        self.set_subnet_params(p0, p, &field)?;
                    }
                    outs
                }
            };
            ranges.push(p0..self.params.len());
            scope.node_out.push(outs);
        }
        if spec.outputs.is_empty() {
            return Err(spec_err(format!("{path}outputs"), "a network needs at least one output"));
        }
        let outs = scope.gather(&spec.outputs, format!("{path}outputs"))?;
        Ok((outs, ranges))
    }

    /// A known-function node's functions, the custom ones looked up by name.
    fn resolve_functions(&self, functions: &[Function], field: &str) -> Result<Vec<Resolved>> {
        functions
            .iter()
            .enumerate()
            .map(|(j, f)| {
                Ok(match f {
                    Function::Sin => Resolved::Sin,
                    Function::Cos => Resolved::Cos,
                    Function::Square => Resolved::Square,
                    Function::Identity => Resolved::Identity,
                    Function::Sign => Resolved::Sign,
                    Function::Tanh => Resolved::Tanh,
                    Function::Custom(name) => Resolved::User(
                        *self.functions.iter().find(|u| u.name == name).ok_or_else(|| {
                            spec_err(
                                format!("{field}.functions[{j}]"),
                                format!("custom function '{name}' is not registered"),
                            )
                        })?,
                    ),
                })
            })
            .collect()
    }

    /// A product node: each unit the product of its factors.
    fn product(
        &mut self,
        factors: &[Vec<Source>],
        scope: &Scope<'_>,
        field: &str,
    ) -> Result<Vec<usize>> {
        if factors.is_empty() {
            return Err(spec_err(format!("{field}.factors"), "no units"));
        }
        let mut fs = Vec::with_capacity(factors.len());
        for (u, f) in factors.iter().enumerate() {
            fs.push(scope.gather(f, format!("{field}.factors[{u}]"))?);
        }
        let out = self.act_len;
        self.act_len += fs.len();
        let units = fs.len();
        self.ops.push(Op::Product { factors: fs, out });
        Ok((out..out + units).collect())
    }

    /// A temporal filter node over `idx`, with its history.
    fn filter(&mut self, idx: Vec<usize>, filter: FilterKind, field: &str) -> Result<Vec<usize>> {
        let (window, gain, delay) = match filter {
            FilterKind::Delay => (1, 1.0, true),
            FilterKind::DiffMovingAverage { b, scale } => {
                if b == 0 {
                    return Err(spec_err(format!("{field}.filter.b"), "window must be at least 1"));
                }
                if !scale.is_finite() {
                    return Err(spec_err(format!("{field}.filter.scale"), "must be finite"));
                }
                (b, scale / b as f64, false)
            }
        };
        let out = self.act_len;
        let n = idx.len();
        self.act_len += n;
        let hist = self.hist_len;
        self.hist_len += n * window;
        let slot = self.n_filters;
        self.n_filters += 1;
        self.ops.push(Op::Filter { inputs: idx, out, hist, window, gain, delay, slot });
        Ok((out..out + n).collect())
    }

    /// A subnet's parameters as its spec gives them (all of them, finite).
    fn set_subnet_params(&mut self, p0: usize, p: &[f64], field: &str) -> Result<()> {
        let n = self.params.len() - p0;
        if p.len() != n {
            return Err(spec_err(
                format!("{field}.params"),
                format!("has {} values; the subnet has {n} parameters", p.len()),
            ));
        }
        if let Some(j) = p.iter().position(|v| !v.is_finite()) {
            return Err(spec_err(format!("{field}.params[{j}]"), "is not finite"));
        }
        self.params[p0..].copy_from_slice(p);
        Ok(())
    }

    #[expect(
        clippy::too_many_arguments,
        reason = "one node spec's fields, unpacked by the caller's match"
    )]
    fn affine(
        &mut self,
        kind: Affine,
        inputs: Vec<usize>,
        units: usize,
        bias: bool,
        weights: Option<&[f64]>,
        trainable: bool,
        field: &str,
    ) -> Result<Vec<usize>> {
        if units == 0 {
            return Err(spec_err(format!("{field}.units"), "a layer needs at least one unit"));
        }
        let stride = inputs.len() + bias as usize;
        let n = units * stride;
        let w = self.params.len();
        match weights {
            Some(given) => {
                if given.len() != n {
                    return Err(spec_err(format!("{field}.weights"), format!("has {} values; expected units × (inputs + bias) = {units} × {stride} = {n}", given.len())));
                }
                if let Some(j) = given.iter().position(|v| !v.is_finite()) {
                    return Err(spec_err(format!("{field}.weights[{j}]"), "is not finite"));
                }
                self.params.extend_from_slice(given);
            }
            None => {
                let limit = match self.init {
                    Init::Uniform { limit } => limit,
                    Init::Xavier => (6.0 / (inputs.len() + units) as f64).sqrt(),
                };
                for _ in 0..n {
                    self.params.push(if limit > 0.0 {
                        self.rng.random_range(-limit..limit)
                    } else {
                        0.0
                    });
                }
            }
        }
        self.trainable.extend(std::iter::repeat_n(trainable, n));
        let x = self.x_len;
        self.x_len += inputs.len();
        let out = self.act_len;
        self.act_len += units;
        let pre = self.pre_len;
        self.pre_len += units;
        self.ops.push(Op::Affine { kind, inputs, x, units, bias, w, out, pre });
        Ok((out..out + units).collect())
    }
}

impl Network {
    /// Builds a network from a spec; weights not given in the spec are drawn by `init` from a
    /// generator seeded with `seed`.
    ///
    /// # Errors
    /// [`NnError::Spec`] naming the field for mismatched sizes, references to later or
    /// missing nodes, a future version, unknown custom functions, non-finite weights.
    pub fn new(spec: &NetworkSpec, init: Init, seed: u64) -> Result<Network> {
        Self::with_functions(spec, &[], init, seed)
    }

    /// [`Network::new`] with user-supplied functions for `Function::Custom` units.
    pub fn with_functions(
        spec: &NetworkSpec,
        functions: &[UserFunction],
        init: Init,
        seed: u64,
    ) -> Result<Network> {
        if let Init::Uniform { limit } = init {
            if !(limit >= 0.0 && limit.is_finite()) {
                return Err(NnError::Config {
                    field: "init.limit",
                    message: format!("must be finite and ≥ 0, got {limit}"),
                });
            }
        }
        let mut c = Compiler {
            ops: vec![],
            act_len: spec.inputs,
            pre_len: 0,
            x_len: 0,
            hist_len: 0,
            n_filters: 0,
            params: vec![],
            trainable: vec![],
            rng: ChaCha8Rng::seed_from_u64(seed),
            init,
            functions,
        };
        let inputs: Vec<usize> = (0..spec.inputs).collect();
        if spec.inputs == 0 {
            return Err(spec_err("inputs", "a network needs at least one input"));
        }
        let (outputs, node_params) = c.compile(spec, &inputs, "", true)?;
        Ok(Network {
            spec: spec.clone(),
            ops: c.ops,
            n_inputs: spec.inputs,
            outputs,
            act_len: c.act_len,
            pre_len: c.pre_len,
            x_len: c.x_len,
            hist_len: c.hist_len,
            n_filters: c.n_filters,
            params: c.params,
            spec_trainable: c.trainable.clone(),
            trainable: c.trainable,
            node_params,
        })
    }

    /// The spec it was built from.
    pub fn spec(&self) -> &NetworkSpec {
        &self.spec
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }

    /// All parameters, flat (node by node; a node's weights row-major `units × (inputs + bias)`).
    pub fn params(&self) -> &[f64] {
        &self.params
    }

    /// Mutable parameters.
    pub fn params_mut(&mut self) -> &mut [f64] {
        &mut self.params
    }

    /// Which parameters learn.
    pub fn trainable(&self) -> &[bool] {
        &self.trainable
    }

    /// Number of parameters that learn.
    pub fn n_trainable(&self) -> usize {
        self.trainable.iter().filter(|&&t| t).count()
    }

    /// Freezes (`false`) or unfreezes (`true`) the parameters in `range`.
    pub fn set_trainable(&mut self, range: Range<usize>, trainable: bool) -> Result<()> {
        if range.end > self.params.len() {
            return Err(NnError::Dimension {
                what: "parameter range end",
                expected: self.params.len(),
                got: range.end,
            });
        }
        self.trainable[range].iter_mut().for_each(|t| *t = trainable);
        Ok(())
    }

    /// Parameter range of top-level node `node`.
    pub fn node_params(&self, node: usize) -> Range<usize> {
        self.node_params.get(node).cloned().unwrap_or(0..0)
    }

    /// A workspace for this network.
    pub fn workspace(&self) -> Workspace {
        Workspace {
            act: vec![0.0; self.act_len],
            pre: vec![0.0; self.pre_len],
            x: vec![0.0; self.x_len],
            dact: vec![0.0; self.act_len],
            dx: vec![0.0; self.x_len],
            hist: vec![0.0; self.hist_len],
            pos: vec![0; self.n_filters],
            n_inputs: self.n_inputs,
        }
    }

    fn check_ws(&self, ws: &Workspace) -> Result<()> {
        if ws.act.len() != self.act_len || ws.hist.len() != self.hist_len {
            return Err(NnError::Dimension {
                what: "workspace (from another network?)",
                expected: self.act_len,
                got: ws.act.len(),
            });
        }
        Ok(())
    }

    /// Forward pass: writes the outputs into `y` and advances the temporal filters one tick.
    pub fn forward(&self, ws: &mut Workspace, x: &[f64], y: &mut [f64]) -> Result<()> {
        self.evaluate(ws, x, y)?;
        self.advance_filters(ws);
        Ok(())
    }

    /// Forward pass without advancing the filters (evaluating the same tick again).
    pub fn evaluate(&self, ws: &mut Workspace, x: &[f64], y: &mut [f64]) -> Result<()> {
        check_len("network input", self.n_inputs, x.len())?;
        check_len("network output", self.outputs.len(), y.len())?;
        self.check_ws(ws)?;
        ws.act[..self.n_inputs].copy_from_slice(x);
        let p = &self.params;
        for op in &self.ops {
            match op {
                Op::Affine { kind, inputs, x, units, bias, w, out, pre } => {
                    let n_in = inputs.len();
                    let xs = &mut ws.x[*x..*x + n_in];
                    for (d, &i) in xs.iter_mut().zip(inputs) {
                        *d = ws.act[i];
                    }
                    let stride = n_in + *bias as usize;
                    for u in 0..*units {
                        let row = &p[*w + u * stride..*w + (u + 1) * stride];
                        let mut z = dot(&row[..n_in], xs);
                        if *bias {
                            z += row[n_in];
                        }
                        ws.pre[*pre + u] = z;
                    }
                    let z = &ws.pre[*pre..*pre + units];
                    let a = &mut ws.act[*out..*out + units];
                    match kind {
                        Affine::Dense(Activation::Tanh) => tanh_slice(z, a),
                        Affine::Dense(f) => {
                            a.iter_mut().zip(z).for_each(|(a, &z)| *a = f.apply(z));
                        }
                        Affine::Known(fs) => {
                            for ((a, &z), f) in a.iter_mut().zip(z).zip(fs) {
                                *a = f.apply(z);
                            }
                        }
                    }
                }
                Op::Product { factors, out } => product_forward(factors, *out, &mut ws.act),
                Op::Filter { inputs, out, hist, window, gain, delay, slot } => {
                    let pos = ws.pos[*slot];
                    for (k, &i) in inputs.iter().enumerate() {
                        let old = ws.hist[*hist + k * window + pos];
                        ws.act[*out + k] = if *delay { old } else { gain * (ws.act[i] - old) };
                    }
                }
            }
        }
        for (o, &i) in y.iter_mut().zip(&self.outputs) {
            *o = ws.act[i];
        }
        Ok(())
    }

    fn advance_filters(&self, ws: &mut Workspace) {
        for op in &self.ops {
            if let Op::Filter { inputs, hist, window, slot, .. } = op {
                let pos = ws.pos[*slot];
                for (k, &i) in inputs.iter().enumerate() {
                    ws.hist[*hist + k * window + pos] = ws.act[i];
                }
                ws.pos[*slot] = (pos + 1) % window;
            }
        }
    }

    /// Backward pass after [`Network::forward`] (or [`Network::evaluate`]): given `dy = ∂L/∂y`,
    /// **adds** `∂L/∂θ` into `grad` (length = parameter count) and leaves `∂L/∂x` in
    /// [`Workspace::input_gradient`]. Temporal filters pass the gradient of their current input
    /// only (their history is held fixed: one-step truncated backpropagation through time).
    pub fn backward(&self, ws: &mut Workspace, dy: &[f64], grad: &mut [f64]) -> Result<()> {
        check_len("output gradient", self.outputs.len(), dy.len())?;
        check_len("parameter gradient", self.params.len(), grad.len())?;
        self.check_ws(ws)?;
        ws.dact.iter_mut().for_each(|d| *d = 0.0);
        for (&i, &g) in self.outputs.iter().zip(dy) {
            ws.dact[i] += g;
        }
        let p = &self.params;
        for op in self.ops.iter().rev() {
            match op {
                Op::Affine { kind, inputs, x, units, bias, w, out, pre } => {
                    let n_in = inputs.len();
                    let stride = n_in + *bias as usize;
                    let xs = &ws.x[*x..*x + n_in];
                    let dxs = &mut ws.dx[*x..*x + n_in];
                    dxs.iter_mut().for_each(|d| *d = 0.0);
                    for u in 0..*units {
                        let g = ws.dact[*out + u];
                        if g == 0.0 {
                            continue;
                        }
                        let dz = g * match kind {
                            Affine::Dense(a) => a.derivative_from_output(ws.act[*out + u]),
                            Affine::Known(fs) => fs[u].derivative(ws.pre[*pre + u]),
                        };
                        let base = *w + u * stride;
                        let grow = &mut grad[base..base + stride];
                        let row = &p[base..base + n_in];
                        for (((gk, &xk), dk), &wk) in
                            grow[..n_in].iter_mut().zip(xs).zip(dxs.iter_mut()).zip(row)
                        {
                            *gk += dz * xk;
                            *dk += dz * wk;
                        }
                        if *bias {
                            grow[n_in] += dz;
                        }
                    }
                    for (k, &i) in inputs.iter().enumerate() {
                        ws.dact[i] += ws.dx[*x + k];
                    }
                }
                Op::Product { factors, out } => {
                    product_backward(factors, *out, &ws.act, &mut ws.dact)
                }
                Op::Filter { inputs, out, gain, delay, .. } => {
                    if !*delay {
                        for (k, &i) in inputs.iter().enumerate() {
                            ws.dact[i] += gain * ws.dact[*out + k];
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// `true` when every parameter is finite.
    pub fn is_finite(&self) -> bool {
        self.params.iter().all(|p| p.is_finite())
    }
}

/// Product units of one sample: `act[out + u] = Π act[factors[u]]`.
pub(crate) fn product_forward(factors: &[Vec<usize>], out: usize, act: &mut [f64]) {
    for (u, f) in factors.iter().enumerate() {
        act[out + u] = f.iter().map(|&i| act[i]).product();
    }
}

/// Their backward pass: adds each factor's share of `dact[out + u]` into its gradient.
pub(crate) fn product_backward(factors: &[Vec<usize>], out: usize, act: &[f64], dact: &mut [f64]) {
    for (u, f) in factors.iter().enumerate() {
        let g = dact[out + u];
        if g == 0.0 {
            continue;
        }
        for (a, &i) in f.iter().enumerate() {
            let mut others = g;
            for (b, &j) in f.iter().enumerate() {
                if a != b {
                    others *= act[j];
                }
            }
            dact[i] += others;
        }
    }
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    // Four accumulators: independent chains the core can overlap.
    let n = a.len().min(b.len());
    let (mut s0, mut s1, mut s2, mut s3) = (0.0, 0.0, 0.0, 0.0);
    let chunks = n / 4;
    for c in 0..chunks {
        let k = 4 * c;
        s0 += a[k] * b[k];
        s1 += a[k + 1] * b[k + 1];
        s2 += a[k + 2] * b[k + 2];
        s3 += a[k + 3] * b[k + 3];
    }
    for k in 4 * chunks..n {
        s0 += a[k] * b[k];
    }
    (s0 + s1) + (s2 + s3)
}

impl Network {
    /// Indices frozen beyond what the spec fixes (by [`Network::set_trainable`]).
    pub(crate) fn extra_frozen(&self) -> Vec<usize> {
        (0..self.params.len()).filter(|&i| !self.trainable[i] && self.spec_trainable[i]).collect()
    }

    /// Whether no parameter is frozen, by the spec or by [`Network::set_trainable`].
    pub(crate) fn fully_trainable(&self) -> bool {
        self.trainable.iter().all(|&t| t)
    }

    /// Parameters and the trainable mask at once (for an optimizer step).
    pub fn params_and_mask(&mut self) -> (&mut [f64], &[bool]) {
        (&mut self.params, &self.trainable)
    }
}
