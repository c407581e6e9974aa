//! Tsuji & Ito §2: "if it is required to embed a nondifferentiable function into the network,
//! the function should be learned in advance by \[a\] back-propagation-type neural network (a
//! subnet), and then the subnet might be embedded into the preorganized network … the
//! weighting coefficients within the subnet should be fixed during learning."
//!
//! On the direct-drive arm, whose torques carry Coulomb friction `c_j sgn(q̇_j)` that Fig. 4's
//! layer has no unit for: a small tanh network is trained first on `sgn(v)`, frozen, and
//! embedded once per joint on `q̇_j`; the outer network (Fig. 4's layer, a viscous unit `q̇_j`
//! per joint, the subnets) is then trained around it as the rest of the experiment trains.
//! Beside it: the same network without a Coulomb unit, and with the exact sign as a known unit
//! (the engine takes it: its input weights are fixed, so its zero derivative is never used).

use neuromotor_nn::{
    Activation, Dataset, Function, Init, LevenbergMarquardt, Network, NetworkBuilder, NetworkSpec,
    Source, TrainConfig,
};
use neuromotor_robot::models::tsuji_ito;
use serde::{Deserialize, Serialize};

use super::{normalized_error, train};
use crate::report::{Block, Cell, Table};
use crate::tsuji_ito::{true_weights, ArmData};
use crate::Result;

/// Hidden tanh units of the sign subnet.
pub const SUBNET_HIDDEN: usize = 8;
/// The subnet learns `sgn(v)` on `[−VMAX, VMAX]`, rad/s (the data's joint speeds stay below
/// 2.5).
pub const VMAX: f64 = 3.0;
/// Levenberg–Marquardt iterations of the subnet.
const SUBNET_ITERATIONS: usize = 400;

/// How the Coulomb term enters the outer network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CoulombUnit {
    /// No unit for it.
    None,
    /// The frozen subnet trained on `sgn(v)`.
    FrozenSubnet,
    /// The exact `sgn` as a known unit.
    ExactSign,
}

/// The sign subnet as trained.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct SignSubnet {
    /// Its spec.
    pub spec: Option<NetworkSpec>,
    /// Its trained parameters.
    pub params: Vec<f64>,
    /// RMS error against `sgn(v)` on 2001 points of `[−VMAX, VMAX]`.
    pub rms: f64,
    /// The same over `|v| ≥ 0.05` (away from the step).
    pub rms_away: f64,
}

/// One outer network, trained and scored.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FrozenRun {
    /// Its Coulomb unit.
    pub unit: CoulombUnit,
    /// Trainable weights.
    pub trainable: usize,
    /// Normalized error (Eq. 12) on the teaching set at the G-chosen stop.
    pub teach: f64,
    /// The same on each held-out set.
    pub heldout: Vec<f64>,
    /// Learned viscous coefficient per joint, N·m·s/rad.
    pub viscous: [f64; 2],
    /// Learned Coulomb coefficient per joint (the weight on the unit), N·m; NaN without one.
    pub coulomb: [f64; 2],
    /// Whether the subnets' weights were the same after training as before.
    pub subnet_unchanged: bool,
}

/// This part's results.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Frozen {
    /// The subnet.
    pub subnet: SignSubnet,
    /// The three outer networks.
    pub runs: Vec<FrozenRun>,
    /// The arm's true viscous and Coulomb coefficients per joint.
    pub truth: ([f64; 2], [f64; 2]),
}

/// Trains the sign subnet: 1 → [`SUBNET_HIDDEN`] tanh (biased) → 1 linear (biased), by
/// Levenberg–Marquardt on 401 evenly spaced speeds of `[−VMAX, VMAX]`.
///
/// # Errors
/// From the engine (none for this spec).
pub fn sign_subnet(seed: u64) -> Result<SignSubnet> {
    let mut b = NetworkBuilder::new(1);
    let h = b.dense(&[Source::AllInputs], SUBNET_HIDDEN, Activation::Tanh);
    b.with_bias(h);
    let o = b.dense(&[Source::Node(h)], 1, Activation::Linear);
    b.with_bias(o);
    b.output(Source::Node(o));
    let spec = b.build();
    let mut net = Network::new(&spec, Init::Uniform { limit: 1.0 }, seed)?;
    let v: Vec<f64> = (0..=400).map(|k| -VMAX + 2.0 * VMAX * k as f64 / 400.0).collect();
    let t: Vec<f64> = v.iter().map(|x| sgn(*x)).collect();
    let data = Dataset::new(1, 1, v, t)?;
    let cfg = TrainConfig { max_iterations: SUBNET_ITERATIONS, ..TrainConfig::default() };
    LevenbergMarquardt::default().train(&mut net, &data, &cfg)?;
    let mut ws = net.workspace();
    let (mut all, mut away, mut n_away) = (0.0, 0.0, 0usize);
    let mut y = [0.0];
    for k in 0..=2000 {
        let x = -VMAX + 2.0 * VMAX * k as f64 / 2000.0;
        net.evaluate(&mut ws, &[x], &mut y)?;
        let e = (y[0] - sgn(x)).powi(2);
        all += e;
        if x.abs() >= 0.05 {
            away += e;
            n_away += 1;
        }
    }
    Ok(SignSubnet {
        spec: Some(spec),
        params: net.params().to_vec(),
        rms: (all / 2001.0).sqrt(),
        rms_away: (away / n_away.max(1) as f64).sqrt(),
    })
}

fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The outer network: Fig. 4's layer, the viscous units `q̇_1, q̇_2`, and the Coulomb unit of
/// `unit`, into a linear output layer whose structural zeros (Fig. 4's, and every cross-joint
/// friction weight) are fixed at 0. Returns the net, the output layer's parameter range, its
/// row stride, and the subnets' nodes.
fn outer(
    unit: CoulombUnit,
    sub: &SignSubnet,
    seed: u64,
) -> Result<(Network, std::ops::Range<usize>, usize, Vec<usize>)> {
    let mut b = NetworkBuilder::new(6);
    let k = b.known(&[Source::AllInputs], vec![Function::Cos, Function::Sin]);
    b.fixed_weights(k, vec![0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    let (i, u) = (Source::Input, |n| Source::Unit(k, n));
    let p = b.product(vec![
        vec![i(4)],
        vec![i(5)],
        vec![u(0), i(4)],
        vec![u(0), i(5)],
        vec![u(1), i(2), i(2)],
        vec![u(1), i(3), i(3)],
        vec![u(1), i(2), i(3)],
    ]);
    let mut sources = vec![Source::Node(p), i(2), i(3)];
    let mut subnets = Vec::new();
    match unit {
        CoulombUnit::None => {}
        CoulombUnit::FrozenSubnet => {
            let spec = sub.spec.clone().expect("a trained subnet has its spec");
            for j in [2, 3] {
                let s = b.subnet(&[i(j)], spec.clone(), Some(sub.params.clone()), false);
                subnets.push(s);
                sources.push(Source::Node(s));
            }
        }
        CoulombUnit::ExactSign => {
            let s = b.known(&[i(2), i(3)], vec![Function::Sign, Function::Sign]);
            b.fixed_weights(s, vec![1.0, 0.0, 0.0, 1.0]);
            sources.push(Source::Node(s));
        }
    }
    let o = b.dense(&sources, 2, Activation::Linear);
    b.output(Source::Node(o));
    let mut net = Network::new(&b.build(), Init::Uniform { limit: 1.0 }, seed)?;
    let out = net.node_params(net.spec().nodes.len() - 1);
    let stride = out.len() / 2;
    let tw = true_weights();
    for r in 0..2 {
        // Fig. 4's zeros; then the other joint's viscous and Coulomb weights.
        let mut zero: Vec<usize> = (0..7).filter(|&c| tw[r][c].is_none()).collect();
        zero.push(7 + (1 - r));
        if unit != CoulombUnit::None {
            zero.push(9 + (1 - r));
        }
        for c in zero {
            let idx = out.start + r * stride + c;
            net.params_mut()[idx] = 0.0;
            net.set_trainable(idx..idx + 1, false)?;
        }
    }
    Ok((net, out, stride, subnets))
}

/// Trains the outer network of each Coulomb unit on `teach` (delta-bar-delta, `iterations`,
/// stopped at the minimum of G on `validation`, as the rest of the experiment) and scores it
/// on `held`.
///
/// # Errors
/// From the engine.
pub fn frozen_subnet(
    seed: u64,
    teach: &ArmData,
    validation: &ArmData,
    held: &[ArmData],
    iterations: usize,
) -> Result<Frozen> {
    let subnet = sign_subnet(seed)?;
    let mut runs = Vec::new();
    for unit in [CoulombUnit::None, CoulombUnit::FrozenSubnet, CoulombUnit::ExactSign] {
        let (mut net, out, stride, subnets) = outer(unit, &subnet, seed)?;
        let before: Vec<Vec<f64>> =
            subnets.iter().map(|&s| net.params()[net.node_params(s)].to_vec()).collect();
        let (_, best) = train(&mut net, teach, validation, iterations, None)?;
        net.params_mut().copy_from_slice(&best);
        let subnet_unchanged =
            subnets.iter().zip(&before).all(|(&s, b)| net.params()[net.node_params(s)] == b[..]);
        let w = |r: usize, c: usize| net.params()[out.start + r * stride + c];
        let coulomb = if unit == CoulombUnit::None { [f64::NAN; 2] } else { [w(0, 9), w(1, 10)] };
        runs.push(FrozenRun {
            unit,
            trainable: net.trainable().iter().filter(|&&t| t).count(),
            teach: normalized_error(&net, teach),
            heldout: held.iter().map(|h| normalized_error(&net, h)).collect(),
            viscous: [w(0, 7), w(1, 8)],
            coulomb,
            subnet_unchanged,
        });
    }
    let j = tsuji_ito();
    let f = |k: usize| &j.chain.joints()[k].friction;
    Ok(Frozen { subnet, runs, truth: ([f(0).viscous, f(1).viscous], [f(0).coulomb, f(1).coulomb]) })
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn label(u: CoulombUnit) -> &'static str {
    match u {
        CoulombUnit::None => "Fig. 4 + viscous units, no Coulomb unit",
        CoulombUnit::FrozenSubnet => "+ frozen sign subnet per joint (trained first)",
        CoulombUnit::ExactSign => "+ exact sgn as a known unit",
    }
}

/// What the runs show, decided by them.
pub fn text(f: &Frozen) -> String {
    let find = |u: CoulombUnit| f.runs.iter().find(|r| r.unit == u);
    let (Some(none), Some(sub), Some(exact)) =
        (find(CoulombUnit::None), find(CoulombUnit::FrozenSubnet), find(CoulombUnit::ExactSign))
    else {
        return String::new();
    };
    let (n, s, e) = (mean(&none.heldout), mean(&sub.heldout), mean(&exact.heldout));
    let helps = if s < n {
        format!("lowers the held-out error {:.1}× against the network without it", n / s)
    } else {
        "does not lower the held-out error against the network without it".to_string()
    };
    let close = if s < e {
        "below even the exact unit's"
    } else if s <= 1.1 * e {
        "within 10 % of the exact unit's"
    } else {
        "short of the exact unit's by more than 10 %"
    };
    format!(
        "The sign subnet ({SUBNET_HIDDEN} tanh units) learns sgn(v) to an RMS error of {:.3} ({:.1e} away from the step, \
         |v| ≥ 0.05 rad/s). Frozen and embedded per joint, it {helps} (mean over the held-out sets {s:.4} against {n:.4}), \
         {close} ({e:.4}); its weights are {} after training. The Coulomb coefficients it learns are {:.3} and {:.3} \
         N·m (the exact unit: {:.3}, {:.3}; the arm's: {:.3}, {:.3}).",
        f.subnet.rms,
        f.subnet.rms_away,
        if sub.subnet_unchanged { "exactly as before" } else { "changed — the freeze failed" },
        sub.coulomb[0],
        sub.coulomb[1],
        exact.coulomb[0],
        exact.coulomb[1],
        f.truth.1[0],
        f.truth.1[1],
    )
}

/// The report's blocks.
pub fn blocks(f: &Frozen) -> Vec<Block> {
    let num = |v: f64| if v.is_nan() { Cell::Empty } else { Cell::Num(v, 3) };
    vec![
        Block::Text(text(f)),
        Block::Table(Table {
            name: "frozen_subnet".into(),
            caption: "Coulomb friction through a frozen subnet: normalized errors (Eq. 12) and the learned friction"
                .into(),
            columns: vec![
                "network".into(),
                "trainable weights".into(),
                "teaching".into(),
                "held-out, mean".into(),
                "viscous j1".into(),
                "viscous j2".into(),
                "Coulomb j1".into(),
                "Coulomb j2".into(),
            ],
            rows: f
                .runs
                .iter()
                .map(|r| {
                    vec![
                        Cell::text(label(r.unit)),
                        Cell::Int(r.trainable as i64),
                        Cell::Num(r.teach, 3),
                        Cell::Num(mean(&r.heldout), 3),
                        num(r.viscous[0]),
                        num(r.viscous[1]),
                        num(r.coulomb[0]),
                        num(r.coulomb[1]),
                    ]
                })
                .chain(std::iter::once(vec![
                    Cell::text("the arm"),
                    Cell::Empty,
                    Cell::Empty,
                    Cell::Empty,
                    num(f.truth.0[0]),
                    num(f.truth.0[1]),
                    num(f.truth.1[0]),
                    num(f.truth.1[1]),
                ]))
                .collect(),
        }),
    ]
}
