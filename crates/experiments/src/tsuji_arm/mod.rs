//! `tsuji-arm`: Tsuji & Ito's Section 4 — learning the inverse dynamics of their 2-link
//! direct-drive arm with the preorganized layer of Fig. 4 (least-squares start, then a sigmoid
//! hidden layer), against a sigmoid-only network of 105 weights; learning history (Fig. 5), the
//! generalization index G(k) for stopping (Eq. 18, Fig. 6), held-out errors (Table 3), learned
//! weights against p1, p2, p3 (Fig. 8) and predicted torques (Fig. 7).

pub mod subnet;

use nalgebra::{DMatrix, DVector};
use neuromotor_nn::{
    Activation, Dataset, DeltaBarDelta, EarlyStopping, Function, Init, Network, NetworkBuilder,
    Optimizer, Source, TrainConfig, Trainer, Verdict,
};
use neuromotor_robot::models::tsuji_ito_params as tp;
use serde::{Deserialize, Serialize};

use crate::context::{Context, Outcome};
use crate::report::{Better, Block, Cell, Claim, Figure, Report, Section, Series, Style, Table};
use crate::tsuji_ito::{
    arm_data, arm_data_with, true_weights, unit_values, ArmData, NOISE, SAMPLE_PERIOD, SET_SIZE,
};
use crate::Result;

/// Registry name.
pub const NAME: &str = "tsuji-arm";
/// Registry title.
pub const TITLE: &str =
    "Tsuji & Ito, Section 4: inverse dynamics of a direct-drive arm with a preorganized network";

/// Iterations of full-batch training.
pub const ITERATIONS: usize = 2000;
/// The hidden layer joins the preorganized network at this iteration (the paper: 100).
pub const STAGE2_AT: usize = 100;
/// Delta-bar-delta constants (η₀, κ, φ, θ).
pub const DBD: (f64, f64, f64, f64) = (0.0005, 0.00005, 0.2, 0.7);

/// A set as a network data set.
fn dataset(d: &ArmData) -> Dataset {
    Dataset::new(6, 2, d.inputs.clone(), d.targets.clone()).expect("finite")
}

/// The network of Fig. 4 (preorganized layer, fixed weights 1 from θ2 into cos and sin, product
/// units, ten trainable output weights) with an optional 7 × 2 sigmoid hidden layer beside it,
/// all bias-free. Returns the network and the parameter range of the output layer.
pub fn preorganized(seed: u64, hidden: bool) -> Result<(Network, std::ops::Range<usize>)> {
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
    let mut last = vec![Source::Node(p)];
    if hidden {
        let h1 = b.dense(&[Source::AllInputs], 7, Activation::Sigmoid);
        let h2 = b.dense(&[Source::Node(h1)], 7, Activation::Sigmoid);
        last.push(Source::Node(h2));
    }
    let o = b.dense(&last, 2, Activation::Linear);
    b.output(Source::Node(o));
    let mut net = Network::new(&b.build(), Init::Uniform { limit: 1.0 }, seed)?;
    let out = net.node_params(net.spec().nodes.len() - 1);
    let stride = if hidden { 14 } else { 7 };
    // The four structural zeros, and (stage 1) the hidden layer's output weights.
    let tw = true_weights();
    for r in 0..2 {
        for c in 0..7 {
            if tw[r][c].is_none() {
                let idx = out.start + r * stride + c;
                net.params_mut()[idx] = 0.0;
                net.set_trainable(idx..idx + 1, false)?;
            }
        }
        if hidden {
            let idx = out.start + r * stride + 7;
            net.params_mut()[idx..idx + 7].iter_mut().for_each(|w| *w = 0.0);
        }
    }
    Ok((net, out))
}

/// The sigmoid-only baseline: 6 → 7 → 7 → 2, no biases: 105 weights.
pub fn sigmoid_only(seed: u64) -> Result<Network> {
    let mut b = NetworkBuilder::new(6);
    let h1 = b.dense(&[Source::AllInputs], 7, Activation::Sigmoid);
    let h2 = b.dense(&[Source::Node(h1)], 7, Activation::Sigmoid);
    let o = b.dense(&[Source::Node(h2)], 2, Activation::Linear);
    b.output(Source::Node(o));
    Ok(Network::new(&b.build(), Init::Uniform { limit: 1.0 }, seed)?)
}

/// Per-output sums of squared errors and of squared targets over `data`: what Eq. 12 and
/// Eq. 18 are both made of, from one pass.
fn error_sums(net: &Network, ws: &mut neuromotor_nn::Workspace, data: &ArmData) -> ([f64; 2], f64) {
    let mut y = [0.0; 2];
    let (mut e, mut t2) = ([0.0; 2], 0.0);
    for s in 0..SET_SIZE {
        net.evaluate(ws, &data.inputs[6 * s..6 * s + 6], &mut y).expect("sizes match");
        for j in 0..2 {
            let t = data.targets[2 * s + j];
            e[j] += (t - y[j]).powi(2);
            t2 += t * t;
        }
    }
    (e, t2)
}

fn normalized(sums: &([f64; 2], f64)) -> f64 {
    (sums.0[0] + sums.0[1]) / sums.1
}

fn g_index(sums: &([f64; 2], f64)) -> f64 {
    neuromotor_nn::generalization_index(&sums.0, SET_SIZE)
}

/// Eq. 12: `Σ‖t − y‖² / Σ‖t‖²`.
pub fn normalized_error(net: &Network, data: &ArmData) -> f64 {
    normalized(&error_sums(net, &mut net.workspace(), data))
}

/// Eq. 18: `G = (N/2) Σ_j log(2π (1/N) Σ_i e_ij²) + N L / 2` on `data`.
pub fn generalization_index(net: &Network, data: &ArmData) -> f64 {
    g_index(&error_sums(net, &mut net.workspace(), data))
}

/// The closed-form least-squares solution for the ten output weights of Fig. 4.
pub fn least_squares(data: &ArmData) -> Vec<f64> {
    let tw = true_weights();
    let cols: Vec<(usize, usize)> = (0..2)
        .flat_map(|r| (0..7).filter(move |&c| tw[r][c].is_some()).map(move |c| (r, c)))
        .collect();
    let mut a = DMatrix::zeros(2 * SET_SIZE, cols.len());
    let mut b = DVector::zeros(2 * SET_SIZE);
    for s in 0..SET_SIZE {
        let u = unit_values(&data.inputs[6 * s..6 * s + 6]);
        for (k, &(r, c)) in cols.iter().enumerate() {
            a[(2 * s + r, k)] = u[c];
        }
        b[2 * s] = data.targets[2 * s];
        b[2 * s + 1] = data.targets[2 * s + 1];
    }
    a.svd(true, true).solve(&b, 1e-12).expect("solvable").iter().copied().collect()
}

/// The ten trainable output weights of a preorganized network, in [`least_squares`] order.
pub fn output_weights(net: &Network, out: &std::ops::Range<usize>, hidden: bool) -> Vec<f64> {
    let tw = true_weights();
    let stride = if hidden { 14 } else { 7 };
    (0..2)
        .flat_map(|r| (0..7).filter(move |&c| tw[r][c].is_some()).map(move |c| (r, c)))
        .map(|(r, c)| net.params()[out.start + r * stride + c])
        .collect()
}

/// One training run's history.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct History {
    /// Normalized training error per iteration.
    pub train: Vec<f64>,
    /// Generalization index on the validation set per iteration.
    pub g: Vec<f64>,
    /// Normalized error on the validation set per iteration.
    pub validation: Vec<f64>,
    /// First iteration with training E < 0.05.
    pub to_005: Option<usize>,
}

/// Trains `net` for `iterations` full-batch delta-bar-delta iterations, recording the history;
/// with `stage2`, the hidden layer's output weights are frozen until [`STAGE2_AT`]. Returns the
/// history and the weights at the minimum of G.
pub fn train(
    net: &mut Network,
    train: &ArmData,
    validation: &ArmData,
    iterations: usize,
    stage2: Option<&std::ops::Range<usize>>,
) -> Result<(History, Vec<f64>)> {
    let n = net.params().len();
    let mut opt = DeltaBarDelta::new(n, DBD.0, DBD.1, DBD.2, DBD.3)?;
    let data = dataset(train);
    let mut trainer = Trainer::new(net);
    let hidden_out: Vec<usize> = stage2.map_or(vec![], |o| {
        (0..2).flat_map(|r| (7..14).map(move |c| o.start + r * 14 + c)).collect()
    });
    let mut saved_hidden = Vec::new();
    if let Some(outs) = stage2 {
        // Stage 1: only the ten output weights of the preorganized layer learn.
        saved_hidden = net.trainable().to_vec();
        let outs = outs.clone();
        for i in 0..n {
            let keep = outs.contains(&i) && !hidden_out.contains(&i) && saved_hidden[i];
            net.set_trainable(i..i + 1, keep)?;
        }
    }
    let mut h = History { train: vec![], g: vec![], validation: vec![], to_005: None };
    // Every iteration runs (Fig. 6 shows the whole curve); the rule only keeps the minimum of G.
    let mut at_min_g = EarlyStopping::new(usize::MAX);
    let mut best = net.params().to_vec();
    let cfg = TrainConfig { max_iterations: 1, ..TrainConfig::default() };
    let mut ws = net.workspace();
    for it in 0..iterations {
        if stage2.is_some() && it == STAGE2_AT {
            for (i, &t) in saved_hidden.iter().enumerate() {
                net.set_trainable(i..i + 1, t)?;
            }
            opt.reset();
        }
        let e = normalized(&error_sums(net, &mut ws, train));
        let v = error_sums(net, &mut ws, validation);
        let g = g_index(&v);
        h.train.push(e);
        h.g.push(g);
        h.validation.push(normalized(&v));
        if e < 0.05 && h.to_005.is_none() {
            h.to_005 = Some(it);
        }
        if at_min_g.observe(it, g) == Verdict::Improved {
            best.copy_from_slice(net.params());
        }
        trainer.train(net, &mut opt as &mut dyn Optimizer, &data, None, &cfg)?;
    }
    Ok((h, best))
}

/// Everything measured.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TsujiArmResults {
    /// Histories of the first weight seed: preorganized, sigmoid-only.
    pub history: (History, History),
    /// Iterations to E < 0.05 over ten seeds: (mean, std, reached) for preorganized, sigmoid-only.
    pub to_005: [(f64, f64, usize); 2],
    /// The same on data without the unmodelled friction (noise only): how much of the
    /// preorganized network's lead the friction takes away.
    pub to_005_frictionless: [(f64, f64, usize); 2],
    /// Iteration of the minimum of G, and of the minimum validation error (preorganized, sigmoid-only).
    pub minima: [(usize, usize); 2],
    /// Normalized error on the teaching set and the nine held-out sets at the G-chosen stop.
    pub table3: [Vec<f64>; 2],
    /// Stage 1 weights by delta-bar-delta after 100 iterations, the closed-form least squares, the true values.
    pub weights: (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>),
    /// Held-out set 1: (sample, true τ1, preorganized τ1, sigmoid τ1, true τ2, preorganized τ2, sigmoid τ2).
    pub fig7: Vec<[f64; 7]>,
    /// §2: Coulomb friction through a frozen subnet.
    #[serde(default)]
    pub frozen: subnet::Frozen,
}

/// The paper's Table 3: teaching patterns, then sets 1–9.
pub const PAPER_TABLE3: [[f64; 10]; 2] = [
    [0.03, 0.05, 0.08, 0.09, 0.05, 0.10, 0.05, 0.10, 0.06, 0.10],
    [0.04, 0.18, 0.16, 0.34, 0.13, 0.23, 0.21, 0.34, 0.24, 0.36],
];

/// One weight seed: preorganized (history, weights at min G, final net), then sigmoid-only.
type SeedRun = (History, Vec<f64>, Network, History, Vec<f64>, Network);

/// Runs the experiment.
// Over 80 lines: the paper's protocol in its order (data, ten seeds, minima, Table 3, weights,
// Fig. 7), each step a few lines on the previous one's results.
pub fn run(ctx: &Context<'_>) -> Result<(TsujiArmResults, Vec<(String, ArmData)>)> {
    use rayon::prelude::*;
    let s = ctx.seed;
    let iterations = ctx.scale.pick(ITERATIONS, 40);
    let teach = arm_data(s * 1000 + 1);
    let validation = arm_data(s * 1000 + 2);
    let held: Vec<ArmData> = (0..9).map(|k| arm_data(s * 1000 + 10 + k)).collect();
    ctx.progress.stage("tsuji-arm: 2 networks × 10 seeds, with and without friction", 40);
    let seeds = |teach: &ArmData, validation: &ArmData| -> Result<Vec<SeedRun>> {
        (0..10u64)
            .into_par_iter()
            .map(|k| -> Result<_> {
                let (mut pre, out) = preorganized(s + k, true)?;
                let (hp, bp) = train(&mut pre, teach, validation, iterations, Some(&out))?;
                ctx.progress.advance(1);
                let mut sig = sigmoid_only(s + k)?;
                let (hs, bs) = train(&mut sig, teach, validation, iterations, None)?;
                ctx.progress.advance(1);
                Ok((hp, bp, pre, hs, bs, sig))
            })
            .collect()
    };
    let runs = seeds(&teach, &validation)?;
    let stats = |runs: &[SeedRun], f: &dyn Fn(&SeedRun) -> Option<usize>| {
        let v: Vec<f64> = runs.iter().filter_map(f).map(|x| x as f64).collect();
        let m = v.iter().sum::<f64>() / v.len().max(1) as f64;
        let sd =
            (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len().max(2) - 1) as f64).sqrt();
        (m, sd, v.len())
    };
    let to_005 = [stats(&runs, &|r| r.0.to_005), stats(&runs, &|r| r.3.to_005)];
    let clean = seeds(
        &arm_data_with(s * 1000 + 1, true, false),
        &arm_data_with(s * 1000 + 2, true, false),
    )?;
    let to_005_frictionless = [stats(&clean, &|r| r.0.to_005), stats(&clean, &|r| r.3.to_005)];
    let argmin =
        |v: &[f64]| v.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)).map_or(0, |x| x.0);
    let r0 = &runs[0];
    let minima =
        [(argmin(&r0.0.g), argmin(&r0.0.validation)), (argmin(&r0.3.g), argmin(&r0.3.validation))];
    let at_g = |net: &Network, w: &[f64]| {
        let mut n = net.clone();
        n.params_mut().copy_from_slice(w);
        n
    };
    let (pre_g, sig_g) = (at_g(&r0.2, &r0.1), at_g(&r0.5, &r0.4));
    let table = |n: &Network| {
        std::iter::once(normalized_error(n, &teach))
            .chain(held.iter().map(|h| normalized_error(n, h)))
            .collect::<Vec<_>>()
    };
    let table3 = [table(&pre_g), table(&sig_g)];
    // Stage 1 alone: the ten weights after 100 iterations, against least squares.
    let (mut stage1, out1) = preorganized(s, false)?;
    // Without the hidden layer, the only trainable weights are the ten output weights.
    train(&mut stage1, &teach, &validation, STAGE2_AT, None)?;
    let dbd_w = output_weights(&stage1, &out1, false);
    let (_, out_full) = preorganized(s, true)?;
    let final_w = output_weights(&pre_g, &out_full, true);
    let truth: Vec<f64> = true_weights().iter().flatten().filter_map(|v| *v).collect();
    let ls = least_squares(&teach);
    let mut fig7 = Vec::new();
    let (mut wp, mut wsg) = (pre_g.workspace(), sig_g.workspace());
    let (mut yp, mut ys) = ([0.0; 2], [0.0; 2]);
    for k in 0..SET_SIZE {
        let x = &held[0].inputs[6 * k..6 * k + 6];
        pre_g.evaluate(&mut wp, x, &mut yp)?;
        sig_g.evaluate(&mut wsg, x, &mut ys)?;
        fig7.push([
            k as f64 * SAMPLE_PERIOD,
            held[0].targets[2 * k],
            yp[0],
            ys[0],
            held[0].targets[2 * k + 1],
            yp[1],
            ys[1],
        ]);
    }
    let frozen = subnet::frozen_subnet(s, &teach, &validation, &held, iterations)?;
    let mut data = vec![
        ("train.csv".to_string(), teach.clone()),
        ("validation.csv".to_string(), validation.clone()),
    ];
    for (k, h) in held.iter().enumerate() {
        data.push((format!("heldout_{}.csv", k + 1), h.clone()));
    }
    Ok((
        TsujiArmResults {
            history: (r0.0.clone(), r0.3.clone()),
            to_005,
            to_005_frictionless,
            minima,
            table3,
            weights: (dbd_w, ls, final_w, truth),
            fig7,
            frozen,
        },
        data,
    ))
}

fn csv_of(d: &ArmData) -> String {
    let mut s = String::from("q1,q2,qd1,qd2,qdd1,qdd2,tau1,tau2\n");
    for k in 0..SET_SIZE {
        let row: Vec<String> = d.inputs[6 * k..6 * k + 6]
            .iter()
            .chain(&d.targets[2 * k..2 * k + 2])
            .map(|v| format!("{v:?}"))
            .collect();
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

/// Turns the results into a report.
pub fn report(r: &TsujiArmResults) -> Report {
    let (hp, hs) = &r.history;
    Report {
        name: NAME.into(),
        title: TITLE.into(),
        summary: "The preorganized layer of Fig. 4 learns the arm's dynamics as least-squares identification; with a hidden \
                  layer beside it, it generalizes better than a sigmoid network of about the same \
                  size, and learns faster \
                  where the known functions explain most of the torque."
            .into(),
        sections: vec![
            Section { heading: "Set-up".into(), blocks: vec![Block::Text(setup_text(r))] },
            Section { heading: "Fig. 5: learning history".into(), blocks: vec![Block::Figure(fig5(r)), Block::Table(iterations_table(r))] },
            Section {
                heading: "Fig. 6 and Table 3: generalization".into(),
                blocks: vec![Block::Text(minima_text(r)), Block::Figure(fig6(hp, "fig6_preorganized", "preorganized")), Block::Figure(fig6(hs, "fig6_sigmoid", "sigmoid-only")), Block::Table(table3(r))],
            },
            Section { heading: "Fig. 8: the learned weights against the physical parameters".into(), blocks: vec![Block::Text(weights_text(r)), Block::Table(weights_table(r))] },
            Section { heading: "Fig. 7: predicted torques".into(), blocks: vec![Block::Figure(fig7(r, 0)), Block::Figure(fig7(r, 1))] },
            Section { heading: "§2: a nondifferentiable function as a frozen subnet".into(), blocks: subnet::blocks(&r.frozen) },
            Section { heading: "Where ours differs".into(), blocks: vec![Block::Text(differs_text(r))] },
        ],
        claims: claims(r),
        key_figure: Some("fig5_learning".into()),
    }
}

/// Tsuji & Ito's claims on the 2-link arm for the front page, the findings of
/// [`differs_text`] each against our run.
pub fn claims(r: &TsujiArmResults) -> Vec<Claim> {
    const PAPER: &str = "Tsuji & Ito, §4 (Figs. 5–6, Table 3)";
    let (dbd, ls, _, _) = &r.weights;
    let max_ls = dbd.iter().zip(ls).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let mean = |v: &[f64]| v[1..].iter().sum::<f64>() / 9.0;
    let (pre, sig) = (mean(&r.table3[0]), mean(&r.table3[1]));
    let (paper_pre, paper_sig) = (mean(&PAPER_TABLE3[0]), mean(&PAPER_TABLE3[1]));
    let (g, v) = r.minima[0];
    let (fast, slow) = (r.to_005[0].0, r.to_005[1].0);
    let why = differs_text(r);
    let mark = |c: Claim| if c.holds { c } else { c.because(why.clone()) };
    vec![
        mark(Claim::stated(
            PAPER,
            "Stage 1's output weights are least-squares identification",
            "stated",
            format!("within {max_ls:.1e} of the closed form"),
            max_ls < 1e-6,
            "Fig. 8: the learned weights against the physical parameters",
        )),
        mark(
            Claim::stated(
                PAPER,
                "The preorganized network learns faster (iterations to E < 0.05, sigmoid-only ÷ preorganized)",
                "600 ÷ 191",
                format!("{slow:.0} ÷ {fast:.0}"),
                fast < slow,
                "Fig. 5: learning history",
            )
            .with_numbers(600.0 / 191.0, slow / fast, Better::Higher),
        ),
        mark(
            Claim::stated(
                PAPER,
                "The preorganized network generalizes better (mean held-out normalized error, preorganized ÷ sigmoid-only)",
                format!("{paper_pre:.3} ÷ {paper_sig:.2}"),
                format!("{pre:.2} ÷ {sig:.2}"),
                pre < sig,
                "Fig. 6 and Table 3: generalization",
            )
            .with_numbers(paper_pre / paper_sig, pre / sig, Better::Lower),
        ),
        mark(Claim::stated(
            PAPER,
            "The generalization index G(k) stops training near the validation minimum",
            "stated",
            format!("iteration {g} against {v}"),
            g.abs_diff(v) <= ITERATIONS / 20,
            "Fig. 6 and Table 3: generalization",
        )),
    ]
}

/// Fig. 5: the normalized error on the teaching set.
fn fig5(r: &TsujiArmResults) -> Figure {
    let (hp, hs) = &r.history;
    Figure {
        name: "fig5_learning".into(),
        caption: "Fig. 5: normalized error (Eq. 12) on the teaching set, first weight set".into(),
        x_label: "iteration".into(),
        y_label: "normalized error E (dimensionless)".into(),
        log_y: true,
        series: vec![
            Series::line(
                "preorganized (hidden layer added at 100)",
                hp.train.iter().enumerate().map(|(i, e)| (i as f64, *e)).collect(),
            ),
            Series {
                label: "sigmoid-only 7×2".into(),
                style: Style::Dashed,
                points: hs.train.iter().enumerate().map(|(i, e)| (i as f64, *e)).collect(),
            },
        ],
        ..Figure::default()
    }
}

/// Fig. 6: G(k) on the validation set beside its normalized error.
fn fig6(h: &History, name: &str, label: &str) -> Figure {
    {
        Figure {
            name: name.into(),
            caption: format!(
                "Fig. 6: generalization index G(k) on the validation set and its \
            normalized error — {label}"
            ),
            x_label: "iteration".into(),
            y_label: "G(k) (scaled to [0, 1]) / validation E".into(),
            series: {
                let (lo, hi) =
                    h.g.iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| (a.0.min(v), a.1.max(v)));
                vec![
                    Series::line(
                        "G(k), rescaled",
                        h.g.iter()
                            .enumerate()
                            .map(|(i, g)| (i as f64, (g - lo) / (hi - lo).max(1e-12)))
                            .collect(),
                    ),
                    Series::line(
                        "validation E",
                        h.validation.iter().enumerate().map(|(i, e)| (i as f64, *e)).collect(),
                    ),
                ]
            },
            ..Figure::default()
        }
    }
}

/// Fig. 8 / Table 2: the ten output weights.
fn weights_table(r: &TsujiArmResults) -> Table {
    let names: Vec<String> = [
        "τ1: p1",
        "τ1: p2",
        "τ1: 2p3",
        "τ1: p3",
        "τ1: −p3",
        "τ1: −2p3",
        "τ2: p2",
        "τ2: p2",
        "τ2: p3",
        "τ2: p3",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let (dbd, ls, fin, truth) = &r.weights;
    Table {
        name: "fig8_weights".into(),
        caption: "Fig. 8 / Table 2: the ten output weights — after 100 stage-1 iterations, \
            closed-form least squares, after stage 2 (at min G), true"
            .into(),
        columns: vec![
            "weight".into(),
            "stage 1 (DBD)".into(),
            "least squares".into(),
            "stage 2".into(),
            "true".into(),
        ],
        rows: (0..10)
            .map(|k| {
                vec![
                    Cell::text(&names[k]),
                    Cell::Num(dbd[k], 4),
                    Cell::Num(ls[k], 4),
                    Cell::Num(fin[k], 4),
                    Cell::Num(truth[k], 4),
                ]
            })
            .collect(),
    }
}

/// Table 3 beside the paper's.
fn table3(r: &TsujiArmResults) -> Table {
    Table {
        name: "table3".into(),
        caption: "Table 3: normalized error at the G-chosen stop — teaching set and nine held-out sets, ours beside the paper's; \
                  ours is one run, the first of the ten weight seeds"
            .into(),
        columns: std::iter::once("network".to_string()).chain(std::iter::once("teaching".to_string())).chain((1..=9).map(|k| format!("set {k}"))).chain(std::iter::once("mean (1–9)".to_string())).collect(),
        rows: (0..2)
            .flat_map(|n| {
                let lab = ["preorganized", "sigmoid-only"][n];
                let ours = &r.table3[n];
                let mean = ours[1..].iter().sum::<f64>() / 9.0;
                let pmean = PAPER_TABLE3[n][1..].iter().sum::<f64>() / 9.0;
                [
                    std::iter::once(Cell::text(format!("{lab} (ours)"))).chain(ours.iter().map(|v| Cell::Num(*v, 2))).chain(std::iter::once(Cell::Num(mean, 2))).collect::<Vec<_>>(),
                    std::iter::once(Cell::text(format!("{lab} (paper)"))).chain(PAPER_TABLE3[n].iter().map(|v| Cell::Num(*v, 2))).chain(std::iter::once(Cell::Num(pmean, 2))).collect(),
                ]
            })
            .collect(),
    }
}

/// Iterations to E < 0.05.
fn iterations_table(r: &TsujiArmResults) -> Table {
    Table {
        name: "iterations".into(),
        caption: "Iterations to normalized error < 0.05 over ten weight sets".into(),
        columns: vec![
            "network".into(),
            "mean".into(),
            "std".into(),
            "reached".into(),
            "paper mean".into(),
            "paper std".into(),
        ],
        rows: vec![
            vec![
                Cell::text("preorganized"),
                Cell::Num(r.to_005[0].0, 4),
                Cell::Num(r.to_005[0].1, 3),
                Cell::Int(r.to_005[0].2 as i64),
                Cell::Num(190.8, 4),
                Cell::Num(92.3, 3),
            ],
            vec![
                Cell::text("sigmoid-only 7×2"),
                Cell::Num(r.to_005[1].0, 4),
                Cell::Num(r.to_005[1].1, 3),
                Cell::Int(r.to_005[1].2 as i64),
                Cell::Num(599.8, 4),
                Cell::Num(161.7, 3),
            ],
            vec![
                Cell::text("preorganized, data without friction"),
                Cell::Num(r.to_005_frictionless[0].0, 4),
                Cell::Num(r.to_005_frictionless[0].1, 3),
                Cell::Int(r.to_005_frictionless[0].2 as i64),
                Cell::text("–"),
                Cell::text("–"),
            ],
            vec![
                Cell::text("sigmoid-only 7×2, data without friction"),
                Cell::Num(r.to_005_frictionless[1].0, 4),
                Cell::Num(r.to_005_frictionless[1].1, 3),
                Cell::Int(r.to_005_frictionless[1].2 as i64),
                Cell::text("–"),
                Cell::text("–"),
            ],
        ],
    }
}

/// Fig. 7: measured and predicted torque of joint `j`.
fn fig7(r: &TsujiArmResults, j: usize) -> Figure {
    Figure {
        name: format!("fig7_tau{}", j + 1),
        caption: format!("Fig. 7: torque τ{} on held-out set 1 — measured and predicted", j + 1),
        x_label: "t (s)".into(),
        y_label: "torque (N·m)".into(),
        series: vec![
            Series {
                label: "measured".into(),
                style: Style::Dashed,
                points: r.fig7.iter().map(|x| (x[0], x[1 + 3 * j])).collect(),
            },
            Series::line("preorganized", r.fig7.iter().map(|x| (x[0], x[2 + 3 * j])).collect()),
            Series::line("sigmoid-only", r.fig7.iter().map(|x| (x[0], x[3 + 3 * j])).collect()),
        ],
        ..Figure::default()
    }
}

/// The set-up, with the stage-1 check.
fn setup_text(r: &TsujiArmResults) -> String {
    let (dbd, ls, _, _) = &r.weights;
    let max_ls = dbd.iter().zip(ls).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    format!(
        "Data: the built-in Tsuji–Ito arm (p1 = {:.4}, p2 = {:.4}, p3 = {:.4} kg·m²) along random cycloidal moves, sampled every \
         125 ms; torques are the rigid-body model plus the arm's viscous and Coulomb friction \
         (which the preorganized layer does \
         not model), with Gaussian noise of {:?} on q, q̇, q̈, τ. A teaching set, a validation set \
         for G(k), and nine held-out sets \
         of 100 samples each (CSV beside this report). Training: full-batch delta-bar-delta η₀ = \
         {}, κ = {}, φ = {}, θ = {}, \
         {ITERATIONS} iterations; the preorganized network trains only its ten output weights for \
         the first {STAGE2_AT} \
         (least-squares identification: after those 100 iterations the weights are within \
         {max_ls:.2e} of the closed-form \
         least-squares solution), then its 7 × 2 sigmoid hidden layer joins (115 trainable weights \
         against the baseline's 105).",
        tp::P1, tp::P2, tp::P3, NOISE, DBD.0, DBD.1, DBD.2, DBD.3
    )
}

/// Where G(k) and the validation error are minimal.
fn minima_text(r: &TsujiArmResults) -> String {
    format!(
        "Minimum of G(k) at iteration {} and of the validation error at {} for the preorganized network; {} and {} for the \
         sigmoid-only one. G(k) on data not used for the gradient tracks the held-out error, so \
         its minimum is a stopping rule.",
        r.minima[0].0, r.minima[0].1, r.minima[1].0, r.minima[1].1
    )
}

/// "better" or "no better" for a smaller-is-better pair.
fn better(ours: f64, theirs: f64) -> &'static str {
    if ours < theirs {
        "better"
    } else {
        "no better"
    }
}

/// What reproduces and what does not: every clause decided by the run's numbers.
pub fn differs_text(r: &TsujiArmResults) -> String {
    let (dbd, ls, _, _) = &r.weights;
    let max_ls = dbd.iter().zip(ls).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let mean = |v: &[f64]| v[1..].iter().sum::<f64>() / 9.0;
    let (pre, sig) = (mean(&r.table3[0]), mean(&r.table3[1]));
    let (paper_pre, paper_sig) = (mean(&PAPER_TABLE3[0]), mean(&PAPER_TABLE3[1]));
    // Each finding goes to the list its numbers put it in.
    let (mut holds, mut fails) = (Vec::new(), Vec::new());
    let identified = format!(
        "stage 1's ten output weights are least-squares identification (within {max_ls:.1e} of \
         the closed form after {STAGE2_AT} iterations)"
    );
    if max_ls < 1e-6 { &mut holds } else { &mut fails }.push(identified);
    let generalization = format!(
        "the preorganized network generalizes {} than the sigmoid-only one (mean held-out \
         normalized error {pre:.2} against {sig:.2}; paper {paper_pre:.3} against {paper_sig:.2})",
        better(pre, sig)
    );
    if pre < sig { &mut holds } else { &mut fails }.push(generalization);
    let (g, v) = r.minima[0];
    let stop = format!(
        "G(k) on unseen data stops training at iteration {g} against the validation minimum's {v}"
    );
    // "Near": within a twentieth of the run.
    if g.abs_diff(v) <= ITERATIONS / 20 { &mut holds } else { &mut fails }.push(stop);
    let (fast, slow) = (r.to_005[0].0, r.to_005[1].0);
    if fast < slow {
        holds.push(format!(
            "learning speed reproduces too: {fast:.0} iterations to E < 0.05 against the sigmoid \
             network's {slow:.0} (paper: 191 against 600)"
        ));
    } else {
        // The level stage 1 leaves: the training error when the hidden layer starts learning.
        let h = &r.history.0.train;
        let left = h.get(STAGE2_AT.min(h.len().saturating_sub(1))).copied().unwrap_or(f64::NAN);
        fails.push(format!(
            "learning speed on these data — ours needs {fast:.0} iterations to E < 0.05 against \
             the sigmoid network's {slow:.0} (paper: 191 against 600); after stage 1 our training \
             error is {left:.2}, what the rigid-body layer leaves of these torques (the friction \
             the data carry), for the hidden layer to learn on its own"
        ));
    }
    let (ff, fs) = (r.to_005_frictionless[0].0, r.to_005_frictionless[1].0);
    let frictionless = if ff < fs {
        format!(
            "On the same arm's data without the friction (noise only) the preorganized network \
             leads: {ff:.0} iterations against {fs:.0} ({}× the sigmoid network's speed; the \
             paper's {:.1}×)",
            format_ratio(fs / ff),
            600.0 / 191.0
        )
    } else {
        format!(
            "Without the friction the preorganized network does not lead either: {ff:.0} \
             iterations against {fs:.0}"
        )
    };
    let list = |v: &[String]| if v.is_empty() { "nothing".to_string() } else { v.join("; ") };
    format!("What reproduces: {}. What does not: {}. {frictionless}.", list(&holds), list(&fails))
}

/// How the learned weights compare with the arm's: for least squares and for stage 2, how many
/// of the ten have the true sign and how many are within 25 % of the true value.
pub fn weights_text(r: &TsujiArmResults) -> String {
    let (_, ls, fin, truth) = &r.weights;
    let count = |w: &[f64]| {
        let sign = w.iter().zip(truth).filter(|(a, t)| a.signum() == t.signum()).count();
        let near = w.iter().zip(truth).filter(|(a, t)| (*a - *t).abs() <= 0.25 * t.abs()).count();
        (sign, near)
    };
    let ((ls_sign, ls_near), (st_sign, st_near)) = (count(ls), count(fin));
    let verdict = if ls_sign == truth.len() && ls_near == truth.len() {
        "least squares recovers the physical parameters, as the paper's Fig. 8 shows"
    } else {
        "on these data (friction and noise included) least squares does not recover the \
         physical parameters; on noise-free, frictionless data it does, to 1e-10 (a test)"
    };
    format!(
        "Of the ten weights, least squares gives {ls_sign} the true sign and {ls_near} within 25 % \
         of the true value; after stage 2, {st_sign} and {st_near}: {verdict}."
    )
}

fn format_ratio(v: f64) -> String {
    if v >= 10.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.1}")
    }
}

/// Registry entry point; the data sets are written as CSV beside the report.
pub fn outcome(ctx: &Context<'_>) -> Result<Outcome> {
    let (r, data) = run(ctx)?;
    let artifacts = data.iter().map(|(n, d)| (n.clone(), csv_of(d))).collect();
    Ok(Outcome { report: report(&r), results: serde_json::to_value(&r)?, artifacts })
}
