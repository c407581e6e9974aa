//! The serialisable description of a network, and a builder for it.

use serde::{Deserialize, Serialize};

use crate::function::{Activation, Function};

/// Version of the spec format this build writes and reads.
pub const SPEC_VERSION: u32 = 1;

/// Where a node takes its inputs from. Sources are concatenated in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// One network input.
    Input(usize),
    /// All network inputs, in order.
    AllInputs,
    /// Every output of an earlier node.
    Node(usize),
    /// One output (unit) of an earlier node: `(node, unit)`.
    Unit(usize, usize),
}

/// A temporal filter applied element-wise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FilterKind {
    /// One-step delay `z⁻¹`.
    Delay,
    /// Differential moving average `scale · (1 − z⁻ᵇ) / b` (Newton & Xu's Experiment II with
    /// `scale = 1`; docs/papers.md, Newton & Xu Eq. 5).
    DiffMovingAverage {
        /// Window `b`, in ticks (≥ 1).
        b: usize,
        /// Gain applied to the output (1 for the paper's literal form).
        #[serde(default = "one")]
        scale: f64,
    },
}

fn one() -> f64 {
    1.0
}

fn yes() -> bool {
    true
}

/// One node of the graph. Nodes may only take inputs from the network inputs and from
/// earlier nodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum NodeSpec {
    /// `y = f(W x + b)`.
    Dense {
        /// Optional label.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// Input sources, concatenated.
        inputs: Vec<Source>,
        /// Number of units.
        units: usize,
        /// Activation.
        activation: Activation,
        /// Whether each unit has a bias term.
        #[serde(default)]
        bias: bool,
        /// Whether the weights learn (false: fixed weights).
        #[serde(default = "yes")]
        trainable: bool,
        /// Initial (or, when not trainable, fixed) weights, row-major `units × (inputs + bias)`;
        /// random when absent.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        weights: Option<Vec<f64>>,
    },
    /// Preorganized units: unit `u` computes `φ_u(w_u · x + b_u)` with a known function `φ_u`.
    Known {
        /// Optional label.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// Input sources, concatenated.
        inputs: Vec<Source>,
        /// One known function per unit.
        functions: Vec<Function>,
        /// Whether each unit has a bias term.
        #[serde(default)]
        bias: bool,
        /// Whether the weights learn.
        #[serde(default = "yes")]
        trainable: bool,
        /// Initial or fixed weights, row-major `units × (inputs + bias)`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        weights: Option<Vec<f64>>,
    },
    /// Product units: unit `u` multiplies the scalar sources `factors[u]`.
    Product {
        /// Optional label.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// For each unit, its factors (each a single scalar: an input, a unit, or a one-unit node).
        factors: Vec<Vec<Source>>,
    },
    /// A temporal filter over every scalar of `input`; its state is cleared by
    /// [`crate::Workspace::reset`].
    Filter {
        /// Optional label.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// What is filtered.
        input: Source,
        /// The filter.
        filter: FilterKind,
    },
    /// An embedded network, frozen or trainable.
    Subnet {
        /// Optional label.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// Input sources, concatenated (as many scalars as the subnet has inputs).
        inputs: Vec<Source>,
        /// The embedded network.
        network: Box<NetworkSpec>,
        /// Its parameters (as saved by [`crate::Network::params`]); random when absent.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        params: Option<Vec<f64>>,
        /// Whether its weights learn with the rest.
        #[serde(default = "yes")]
        trainable: bool,
    },
}

/// A network: inputs → nodes → outputs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkSpec {
    /// Format version ([`SPEC_VERSION`]).
    pub version: u32,
    /// Number of inputs.
    pub inputs: usize,
    /// Nodes in evaluation order.
    pub nodes: Vec<NodeSpec>,
    /// The network's outputs, concatenated.
    pub outputs: Vec<Source>,
}

/// Builds a [`NetworkSpec`] node by node.
///
/// ```
/// use neuromotor_nn::{Activation, Function, NetworkBuilder, Source};
/// let mut b = NetworkBuilder::new(2);
/// let known = b.known(&[Source::AllInputs], vec![Function::Sin, Function::Cos]);
/// let hidden = b.dense(&[Source::AllInputs], 10, Activation::Sigmoid);
/// let out = b.dense(&[Source::Node(known), Source::Node(hidden)], 1, Activation::Linear);
/// b.output(Source::Node(out));
/// let spec = b.build();
/// assert_eq!(spec.nodes.len(), 3);
/// ```
#[derive(Debug, Clone)]
pub struct NetworkBuilder {
    spec: NetworkSpec,
}

impl NetworkBuilder {
    /// A network with `inputs` inputs and no nodes yet.
    pub fn new(inputs: usize) -> Self {
        NetworkBuilder {
            spec: NetworkSpec { version: SPEC_VERSION, inputs, nodes: vec![], outputs: vec![] },
        }
    }

    fn push(&mut self, n: NodeSpec) -> usize {
        self.spec.nodes.push(n);
        self.spec.nodes.len() - 1
    }

    /// A bias-free dense layer; returns its node index.
    pub fn dense(&mut self, inputs: &[Source], units: usize, activation: Activation) -> usize {
        self.push(NodeSpec::Dense {
            name: None,
            inputs: inputs.to_vec(),
            units,
            activation,
            bias: false,
            trainable: true,
            weights: None,
        })
    }

    /// A layer of known-function units (no bias); returns its node index.
    pub fn known(&mut self, inputs: &[Source], functions: Vec<Function>) -> usize {
        self.push(NodeSpec::Known {
            name: None,
            inputs: inputs.to_vec(),
            functions,
            bias: false,
            trainable: true,
            weights: None,
        })
    }

    /// Product units; returns the node index.
    pub fn product(&mut self, factors: Vec<Vec<Source>>) -> usize {
        self.push(NodeSpec::Product { name: None, factors })
    }

    /// A temporal filter node; returns the node index.
    pub fn filter(&mut self, input: Source, filter: FilterKind) -> usize {
        self.push(NodeSpec::Filter { name: None, input, filter })
    }

    /// An embedded network; returns the node index.
    pub fn subnet(
        &mut self,
        inputs: &[Source],
        network: NetworkSpec,
        params: Option<Vec<f64>>,
        trainable: bool,
    ) -> usize {
        self.push(NodeSpec::Subnet {
            name: None,
            inputs: inputs.to_vec(),
            network: Box::new(network),
            params,
            trainable,
        })
    }

    /// Gives node `id` bias terms.
    pub fn with_bias(&mut self, id: usize) -> &mut Self {
        if let Some(NodeSpec::Dense { bias, .. } | NodeSpec::Known { bias, .. }) =
            self.spec.nodes.get_mut(id)
        {
            *bias = true;
        }
        self
    }

    /// Fixes node `id`'s weights to `w` (they will not learn).
    pub fn fixed_weights(&mut self, id: usize, w: Vec<f64>) -> &mut Self {
        if let Some(
            NodeSpec::Dense { weights, trainable, .. } | NodeSpec::Known { weights, trainable, .. },
        ) = self.spec.nodes.get_mut(id)
        {
            *weights = Some(w);
            *trainable = false;
        }
        self
    }

    /// Sets node `id`'s initial weights (they still learn).
    pub fn initial_weights(&mut self, id: usize, w: Vec<f64>) -> &mut Self {
        if let Some(NodeSpec::Dense { weights, .. } | NodeSpec::Known { weights, .. }) =
            self.spec.nodes.get_mut(id)
        {
            *weights = Some(w);
        }
        self
    }

    /// Names node `id`.
    pub fn name(&mut self, id: usize, label: &str) -> &mut Self {
        if let Some(
            NodeSpec::Dense { name, .. }
            | NodeSpec::Known { name, .. }
            | NodeSpec::Product { name, .. }
            | NodeSpec::Filter { name, .. }
            | NodeSpec::Subnet { name, .. },
        ) = self.spec.nodes.get_mut(id)
        {
            *name = Some(label.to_string());
        }
        self
    }

    /// Adds a network output.
    pub fn output(&mut self, s: Source) -> &mut Self {
        self.spec.outputs.push(s);
        self
    }

    /// The spec (validated when a [`crate::Network`] is built from it).
    pub fn build(&self) -> NetworkSpec {
        self.spec.clone()
    }
}
