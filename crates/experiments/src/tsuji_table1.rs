//! `tsuji-table1`: Tsuji & Ito's Table 1 and Fig. 2 — preorganized networks against a
//! sigmoid-only network on the nine points of Eq. 5.
//!
//! Every row is a network with a layer of known-function units (sin, cos, x²: each a weighted
//! sum of x1, x2 through the function), sigmoid hidden layers (10 × 1, 10 × 2 or none), and a
//! linear output unit summing both branches, all without biases. Ten seeded random initial
//! weight sets (|w| < 1) per row, trained full batch; converged when `E = Σ (t − y)² < 10⁻³`,
//! a success if within 10⁴ iterations.

use neuromotor_nn::{
    Activation, Adam, Dataset, DeltaBarDelta, Function, Init, LevenbergMarquardt, Network,
    NetworkBuilder, NnError, Optimizer, Source, TrainConfig, Trainer,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::context::{Context, Outcome};
use crate::report::{Better, Block, Cell, Claim, Figure, Report, Section, Series, Style, Table};
use crate::Result;

/// Registry name.
pub const NAME: &str = "tsuji-table1";
/// Registry title.
pub const TITLE: &str =
    "Tsuji & Ito, Table 1 and Fig. 2: preorganized vs sigmoid networks on Eq. 5";

/// Convergence threshold on `E = Σ (t − y)²`.
pub const TARGET_ERROR: f64 = 1e-3;
/// Iteration cap for a success.
pub const MAX_ITERATIONS: usize = 10_000;
/// Delta-bar-delta constants: initial rate η₀, increment κ, decrement φ, averaging θ.
pub const DBD: (f64, f64, f64, f64) = (0.002, 0.0002, 0.2, 0.7);
/// Adam's learning rate.
pub const ADAM_LR: f64 = 0.01;

/// Eq. 5 in our reading (docs/papers.md, Tsuji & Ito Eq. 5).
pub fn eq5(x1: f64, x2: f64) -> f64 {
    2.0 * (x1 + x2).sin() - 2.0 * (x1 - 2.0 * x2).sin()
        + (2.0 * x1 - x2).cos()
        + 2.0 * (-x1 - 2.0 * x2).cos()
        - (-x1 + 2.0 * x2).powi(2)
        + (-2.0 * x1 + 2.0 * x2).powi(2)
}

/// The nine training points `x1, x2 ∈ {−1, 0, 1}`.
pub fn training_set() -> Dataset {
    let mut xs = Vec::new();
    let mut ts = Vec::new();
    for a in [-1.0, 0.0, 1.0] {
        for b in [-1.0, 0.0, 1.0] {
            xs.extend([a, b]);
            ts.push(eq5(a, b));
        }
    }
    Dataset::new(2, 1, xs, ts).expect("finite")
}

/// One row of Table 1.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RowSpec {
    /// Type letter (A–D).
    pub kind: char,
    /// Known functions, one entry per unit.
    pub functions: Vec<Function>,
    /// Sigmoid hidden layers (each 10 units).
    pub hidden_layers: usize,
    /// The paper's success rate (%).
    pub paper_success: f64,
    /// The paper's mean iteration number (None where it gives none).
    pub paper_min: Option<f64>,
}

impl RowSpec {
    /// "sin, cos (2+2)" etc.
    pub fn preorganized_label(&self) -> String {
        if self.functions.is_empty() {
            return "—".into();
        }
        let mut names: Vec<(&str, usize)> = Vec::new();
        for f in &self.functions {
            let n = match f {
                Function::Sin => "sin",
                Function::Cos => "cos",
                Function::Square => "x²",
                _ => "other",
            };
            match names.iter_mut().find(|(m, _)| *m == n) {
                Some(e) => e.1 += 1,
                None => names.push((n, 1)),
            }
        }
        format!(
            "{} ({})",
            names.iter().map(|e| e.0).collect::<Vec<_>>().join(", "),
            names.iter().map(|e| e.1.to_string()).collect::<Vec<_>>().join("+")
        )
    }

    /// "10×1", "10×2" or "—".
    pub fn hidden_label(&self) -> String {
        if self.hidden_layers == 0 {
            "—".into()
        } else {
            format!("10×{}", self.hidden_layers)
        }
    }

    /// The network of this row (bias-free).
    pub fn network(&self, seed: u64) -> std::result::Result<Network, NnError> {
        let mut b = NetworkBuilder::new(2);
        let mut last = Vec::new();
        if !self.functions.is_empty() {
            last.push(Source::Node(b.known(&[Source::AllInputs], self.functions.clone())));
        }
        let mut src = Source::AllInputs;
        for _ in 0..self.hidden_layers {
            let h = b.dense(&[src], 10, Activation::Sigmoid);
            src = Source::Node(h);
        }
        if self.hidden_layers > 0 {
            last.push(src);
        }
        let out = b.dense(&last, 1, Activation::Linear);
        b.output(Source::Node(out));
        Network::new(&b.build(), Init::Uniform { limit: 1.0 }, seed)
    }
}

fn rep(f: Function, n: usize) -> Vec<Function> {
    vec![f; n]
}

/// The twelve rows of Table 1 with the paper's numbers.
pub fn rows() -> Vec<RowSpec> {
    use Function::{Cos, Sin, Square};
    let sc = |n| [rep(Sin, n), rep(Cos, n)].concat();
    let qc = |n| [rep(Square, n), rep(Cos, n)].concat();
    let scq = |n| [rep(Sin, n), rep(Cos, n), rep(Square, n)].concat();
    let r = |kind, functions, hidden_layers, paper_success, paper_min| RowSpec {
        kind,
        functions,
        hidden_layers,
        paper_success,
        paper_min,
    };
    vec![
        r('A', sc(2), 1, 60.0, Some(1078.0)),
        r('A', sc(2), 2, 100.0, Some(411.0)),
        r('A', sc(5), 1, 100.0, Some(155.0)),
        r('A', sc(5), 2, 90.0, Some(162.0)),
        r('B', qc(2), 1, 60.0, Some(1001.0)),
        r('B', qc(2), 2, 100.0, Some(1174.0)),
        r('B', qc(5), 1, 100.0, Some(1169.0)),
        r('B', qc(5), 2, 100.0, Some(1335.0)),
        r('C', scq(2), 0, 60.0, Some(239.0)),
        r('C', scq(5), 0, 100.0, Some(164.0)),
        r('D', vec![], 1, 0.0, None),
        r('D', vec![], 2, 100.0, Some(4067.0)),
    ]
}

/// The optimizers compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Delta-bar-delta ([`DBD`]), as in the paper.
    DeltaBarDelta,
    /// Adam ([`ADAM_LR`]).
    Adam,
    /// Levenberg–Marquardt.
    LevenbergMarquardt,
}

impl Method {
    /// All three.
    pub const ALL: [Method; 3] = [Method::DeltaBarDelta, Method::Adam, Method::LevenbergMarquardt];

    fn label(self) -> &'static str {
        match self {
            Method::DeltaBarDelta => "delta-bar-delta",
            Method::Adam => "Adam",
            Method::LevenbergMarquardt => "Levenberg–Marquardt",
        }
    }
}

/// One training run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Run {
    /// Row index.
    pub row: usize,
    /// Method.
    pub method: Method,
    /// Initial weight set (0–9).
    pub trial: usize,
    /// Converged within the cap.
    pub converged: bool,
    /// Iterations to convergence (or the cap).
    pub iterations: usize,
    /// Final error.
    pub final_error: f64,
    /// RMS error against Eq. 5 on a 41 × 41 grid over [−1, 1]².
    pub grid_rms: f64,
    /// E per iteration (every iteration up to 2,000, then every tenth).
    pub curve: Vec<(usize, f64)>,
}

/// Summary of a row for one method.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RowStats {
    /// Share of the ten runs that converged, %.
    pub success: f64,
    /// Mean iterations of the converged runs.
    pub mean_iterations: Option<f64>,
    /// Mean grid RMS of the converged runs.
    pub mean_grid_rms: Option<f64>,
}

/// Everything measured.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Table1Results {
    /// The rows.
    pub rows: Vec<RowSpec>,
    /// Per row, per method (in [`Method::ALL`] order).
    pub stats: Vec<Vec<RowStats>>,
    /// Every run.
    pub runs: Vec<Run>,
    /// Fig. 2 slices: (label, x, network output) for x1 ∈ [−1, 1] at x2 = 0.5, and the target.
    pub slices: Vec<(String, Vec<(f64, f64)>)>,
    /// Delta-bar-delta sensitivity: (η₀, row index, stats) with κ = η₀ / 10, φ = 0.2, θ = 0.7.
    pub sensitivity: Vec<(f64, usize, RowStats)>,
}

/// Initial rates of the delta-bar-delta sensitivity study.
pub const SENSITIVITY_RATES: [f64; 4] = [0.0005, 0.002, 0.008, 0.03];
/// Rows of the sensitivity study: A (2+2) 10×2, C (2+2+2), D 10×2.
pub const SENSITIVITY_ROWS: [usize; 3] = [1, 8, 11];

fn stats_of(runs: &[Run]) -> RowStats {
    let ok: Vec<&Run> = runs.iter().filter(|x| x.converged).collect();
    let mean = |f: &dyn Fn(&Run) -> f64| {
        (!ok.is_empty()).then(|| ok.iter().map(|x| f(x)).sum::<f64>() / ok.len() as f64)
    };
    RowStats {
        success: 100.0 * ok.len() as f64 / runs.len().max(1) as f64,
        mean_iterations: mean(&|x| x.iterations as f64),
        mean_grid_rms: mean(&|x| x.grid_rms),
    }
}

/// Seed of trial `k` of row `row` (shared by the methods, so they start from the same weights).
fn seed(base: u64, row: usize, k: usize) -> u64 {
    base.wrapping_mul(1_000_003).wrapping_add((row * 100 + k) as u64)
}

fn grid_rms(net: &Network) -> f64 {
    let mut ws = net.workspace();
    let mut y = [0.0];
    let mut s = 0.0;
    for i in 0..41 {
        for j in 0..41 {
            let (a, b) = (-1.0 + i as f64 / 20.0, -1.0 + j as f64 / 20.0);
            net.evaluate(&mut ws, &[a, b], &mut y).expect("sizes match");
            s += (y[0] - eq5(a, b)).powi(2);
        }
    }
    (s / (41.0 * 41.0)).sqrt()
}

/// Trains one row with one method from initial weight set `k`; returns the run and the net.
pub fn train_one(
    row: &RowSpec,
    row_idx: usize,
    method: Method,
    k: usize,
    base_seed: u64,
    cap: usize,
    dbd: (f64, f64, f64, f64),
) -> Result<(Run, Network)> {
    let data = training_set();
    let mut net = row.network(seed(base_seed, row_idx, k))?;
    let cfg = TrainConfig {
        max_iterations: cap,
        target_error: Some(TARGET_ERROR),
        ..TrainConfig::default()
    };
    let n = net.params().len();
    let hist = match method {
        Method::LevenbergMarquardt => LevenbergMarquardt::default().train(&mut net, &data, &cfg),
        _ => {
            let mut opt: Box<dyn Optimizer> = match method {
                Method::DeltaBarDelta => {
                    Box::new(DeltaBarDelta::new(n, dbd.0, dbd.1, dbd.2, dbd.3)?)
                }
                _ => Box::new(Adam::new(n, ADAM_LR)?),
            };
            Trainer::new(&net).train(&mut net, opt.as_mut(), &data, None, &cfg)
        }
    };
    let (converged, iterations, final_error, curve) = match hist {
        Ok(h) => {
            let curve = h
                .error
                .iter()
                .enumerate()
                .filter(|(i, _)| *i < 2000 || i % 10 == 0)
                .map(|(i, &e)| (i, e))
                .collect();
            (h.converged(), h.iterations, *h.error.last().unwrap_or(&f64::NAN), curve)
        }
        // A diverged run is a failure, not an experiment error.
        Err(NnError::Diverged { iteration, error }) => (false, iteration, error, vec![]),
        Err(e) => return Err(e.into()),
    };
    let run = Run {
        row: row_idx,
        method,
        trial: k,
        converged,
        iterations,
        final_error,
        grid_rms: grid_rms(&net),
        curve,
    };
    Ok((run, net))
}

/// All runs (rows × methods × 10 trials), in parallel or not; the results are identical.
pub fn all_runs(
    base_seed: u64,
    cap: usize,
    parallel: bool,
    progress: &dyn crate::context::Progress,
) -> Result<Vec<Run>> {
    let rows = rows();
    let jobs: Vec<(usize, Method, usize)> = (0..rows.len())
        .flat_map(|r| Method::ALL.into_iter().flat_map(move |m| (0..10).map(move |k| (r, m, k))))
        .collect();
    let one = |&(r, m, k): &(usize, Method, usize)| {
        let out = train_one(&rows[r], r, m, k, base_seed, cap, DBD).map(|(run, _)| run);
        progress.advance(1);
        out
    };
    if parallel {
        jobs.par_iter().map(one).collect()
    } else {
        jobs.iter().map(one).collect()
    }
}

/// Runs the experiment.
// Over 80 lines: the table's protocol in its order (runs, statistics, Fig. 2 slices, the
// sensitivity sweep), each step a few lines on the previous one's results.
pub fn run(ctx: &Context<'_>) -> Result<Table1Results> {
    let rows = rows();
    let max_iterations = ctx.scale.pick(MAX_ITERATIONS, 100);
    ctx.progress.stage("tsuji-table1: 12 rows × 3 methods × 10 trials", (rows.len() * 30) as u64);
    let runs = all_runs(ctx.seed, max_iterations, true, ctx.progress)?;
    let stats = (0..rows.len())
        .map(|r| {
            Method::ALL
                .iter()
                .map(|&m| {
                    stats_of(
                        &runs
                            .iter()
                            .filter(|x| x.row == r && x.method == m)
                            .cloned()
                            .collect::<Vec<_>>(),
                    )
                })
                .collect()
        })
        .collect();
    let jobs: Vec<(f64, usize, usize)> = SENSITIVITY_RATES
        .iter()
        .flat_map(|&eta| {
            SENSITIVITY_ROWS.iter().flat_map(move |&r| (0..10).map(move |k| (eta, r, k)))
        })
        .collect();
    let sens_runs: Vec<(f64, usize, Run)> = jobs
        .par_iter()
        .map(|&(eta, r, k)| {
            train_one(
                &rows[r],
                r,
                Method::DeltaBarDelta,
                k,
                ctx.seed,
                max_iterations,
                (eta, eta / 10.0, 0.2, 0.7),
            )
            .map(|(run, _)| (eta, r, run))
        })
        .collect::<Result<_>>()?;
    let mut sensitivity = Vec::new();
    for &eta in &SENSITIVITY_RATES {
        for &r in &SENSITIVITY_ROWS {
            let rs: Vec<Run> = sens_runs
                .iter()
                .filter(|(e, rr, _)| *e == eta && *rr == r)
                .map(|x| x.2.clone())
                .collect();
            sensitivity.push((eta, r, stats_of(&rs)));
        }
    }
    // Fig. 2: the paper's two networks (D 10×2 and C 2+2+2), first converged trial of each
    // under delta-bar-delta, along x1 at x2 = 0.5 (between training points) and along x2 at x1 = 0.
    let mut slices = Vec::new();
    for (label, r) in [("sigmoid-type D (10×2)", 11usize), ("preorganized C (2+2+2)", 8usize)] {
        let trial = runs
            .iter()
            .find(|x| x.row == r && x.method == Method::DeltaBarDelta && x.converged)
            .map(|x| x.trial);
        if let Some(k) = trial {
            let (_, net) =
                train_one(&rows[r], r, Method::DeltaBarDelta, k, ctx.seed, max_iterations, DBD)?;
            let mut ws = net.workspace();
            let mut y = [0.0];
            for (axis, fixed) in [("x1, x2 = 0.5", 0.5), ("x2, x1 = 0", 0.0)] {
                let pts = (0..=100)
                    .map(|i| {
                        let s = -1.0 + i as f64 / 50.0;
                        let x = if axis.starts_with("x1") { [s, fixed] } else { [fixed, s] };
                        net.evaluate(&mut ws, &x, &mut y).expect("sizes match");
                        (s, y[0])
                    })
                    .collect();
                slices.push((format!("{label} along {axis}"), pts));
            }
        }
    }
    for (axis, fixed) in [("x1, x2 = 0.5", 0.5), ("x2, x1 = 0", 0.0)] {
        let pts = (0..=100)
            .map(|i| {
                let s = -1.0 + i as f64 / 50.0;
                (s, if axis.starts_with("x1") { eq5(s, fixed) } else { eq5(fixed, s) })
            })
            .collect();
        slices.push((format!("target Eq. 5 along {axis}"), pts));
    }
    Ok(Table1Results { rows, stats, runs, slices, sensitivity })
}

fn opt_num(v: Option<f64>, digits: usize) -> Cell {
    v.map_or(Cell::Empty, |x| Cell::Num(x, digits))
}

/// The report's summary, decided per row: under delta-bar-delta (the paper's method), which
/// preorganized rows learn Eq. 5 in fewer mean iterations than the sigmoid-only D 10×2 and
/// which interpolate it better (grid RMS).
pub fn summary_text(r: &Table1Results) -> String {
    let dbd = |k: usize| r.stats.get(k).and_then(|m| m.first());
    let Some(base) = r.rows.iter().position(|x| x.kind == 'D' && x.hidden_layers == 2) else {
        return "Table 1 without its sigmoid-only D 10×2 row.".into();
    };
    let (d_it, d_rms) = dbd(base).map_or((None, None), |s| (s.mean_iterations, s.mean_grid_rms));
    let label = |k: usize| {
        let x = &r.rows[k];
        let hidden =
            if x.hidden_layers == 0 { String::new() } else { format!(" 10×{}", x.hidden_layers) };
        format!("{} {}{hidden}", x.kind, x.preorganized_label())
    };
    let (mut faster, mut slower, mut better, mut worse) = (vec![], vec![], vec![], vec![]);
    for k in (0..r.rows.len()).filter(|&k| r.rows[k].kind != 'D') {
        let Some(s) = dbd(k) else { continue };
        match (s.mean_iterations, d_it) {
            (Some(a), Some(b)) if a < b => faster.push(label(k)),
            (Some(_), Some(_)) | (None, _) => slower.push(label(k)),
            _ => {}
        }
        match (s.mean_grid_rms, d_rms) {
            (Some(a), Some(b)) if a < b => better.push(label(k)),
            (Some(_), Some(_)) => worse.push(label(k)),
            _ => {}
        }
    }
    let list = |v: &[String]| if v.is_empty() { "none".to_string() } else { v.join(", ") };
    let n = faster.len() + slower.len();
    format!(
        "Networks with known-function units (sin, cos, x²) beside sigmoid ones, learning Eq. 5 from nine points, set beside \
         the paper's Table 1 (Adam and Levenberg–Marquardt as extra columns). Under delta-bar-delta, {} of {n} \
         preorganized rows need fewer mean iterations than the sigmoid-only D 10×2 ({}): faster {}; not faster {}. \
         Interpolation (grid RMS) is better than D 10×2's for {} and not for {}.",
        faster.len(),
        d_it.map_or("did not converge".to_string(), |v| format!("{v:.0}")),
        list(&faster),
        list(&slower),
        list(&better),
        list(&worse),
    )
}

/// Turns the results into a report.
pub fn report(r: &Table1Results) -> Report {
    Report {
        name: NAME.into(),
        title: TITLE.into(),
        summary: summary_text(r),
        sections: vec![
            Section { heading: "Table 1".into(), blocks: vec![Block::Text(settings_text()), Block::Table(table1(r)), Block::Text(remarks_text(r))] },
            Section {
                heading: "Fig. 2: interpolation".into(),
                blocks: vec![
                    Block::Text(
                        "The paper's two networks (sigmoid-type 10×2 and preorganized type C), first converged delta-bar-delta run \
                         of each, against Eq. 5 between and on the training points. The last table \
                         column is the RMS error over a \
                         41 × 41 grid on [−1, 1]², averaged over each row's converged runs."
                            .into(),
                    ),
                    Block::Figure(slice_fig(r, "x1, x2 = 0.5", "fig2_x1")),
                    Block::Figure(slice_fig(r, "x2, x1 = 0", "fig2_x2")),
                ],
            },
            Section {
                heading: "How much the delta-bar-delta constants matter".into(),
                blocks: vec![
                    Block::Text(sensitivity_text(r)),
                    Block::Table(sensitivity_table(r)),
                ],
            },
            Section {
                heading: "Learning curves".into(),
                blocks: vec![Block::Figure(learning_curves(r))],
            },
        ],
        claims: claims(r),
        key_figure: Some("fig2_x1".into()),
    }
}

/// Tsuji & Ito's Table 1 claims for the front page, each against our delta-bar-delta runs:
/// the preorganized rows faster than the sigmoid-only D 10×2 (it holds when as many are as in
/// the paper), the
/// A (2+2) 10×2's lead, D 10×1 never converging, and C (2+2+2)'s success rate.
pub fn claims(r: &Table1Results) -> Vec<Claim> {
    const PAPER: &str = "Tsuji & Ito, Table 1";
    const SECTION: &str = "Table 1";
    let spec = rows();
    let dbd = |k: usize| r.stats.get(k).and_then(|m| m.first());
    let find = |kind: char, layers: usize, units: usize| {
        r.rows
            .iter()
            .position(|x| x.kind == kind && x.hidden_layers == layers && x.functions.len() == units)
    };
    let mut out = Vec::new();
    let Some(base) = r.rows.iter().position(|x| x.kind == 'D' && x.hidden_layers == 2) else {
        return out;
    };
    let (ours_d, paper_d) =
        (dbd(base).and_then(|s| s.mean_iterations), spec.get(base).and_then(|s| s.paper_min));
    let pre: Vec<usize> = (0..r.rows.len()).filter(|&k| r.rows[k].kind != 'D').collect();
    let ours_fast = pre
        .iter()
        .filter(|&&k| matches!((dbd(k).and_then(|s| s.mean_iterations), ours_d), (Some(a), Some(b)) if a < b))
        .count();
    let paper_fast = pre
        .iter()
        .filter(|&&k| matches!((spec.get(k).and_then(|s| s.paper_min), paper_d), (Some(a), Some(b)) if a < b))
        .count();
    let n = pre.len();
    let c = Claim::stated(
        PAPER,
        "Preorganized networks learn Eq. 5 in fewer iterations than the sigmoid-only D 10×2 \
         (rows faster, delta-bar-delta)",
        format!("{paper_fast} of {n}"),
        format!("{ours_fast} of {n}"),
        ours_fast >= paper_fast,
        SECTION,
    );
    out.push(if ours_fast >= paper_fast { c } else { c.because(summary_text(r)) });
    if let Some(a) = find('A', 2, 4) {
        let ours = ours_d.zip(dbd(a).and_then(|s| s.mean_iterations)).map(|(d, x)| d / x);
        let paper = paper_d.zip(spec.get(a).and_then(|s| s.paper_min)).map(|(d, x)| d / x);
        if let (Some(ours), Some(paper)) = (ours, paper) {
            let c = Claim::stated(
                PAPER,
                "The preorganized A (2+2) 10×2 learns faster than D 10×2 (D's iterations ÷ A's)",
                format!("{paper:.0}×"),
                format!("{ours:.1}×"),
                ours > 1.0,
                SECTION,
            )
            .with_numbers(paper, ours, Better::Higher);
            out.push(if ours > 1.0 { c } else { c.because(remarks_text(r)) });
        }
    }
    if let Some(d1) = r.rows.iter().position(|x| x.kind == 'D' && x.hidden_layers == 1) {
        let ours = dbd(d1).map_or(f64::NAN, |s| s.success);
        out.push(Claim::stated(
            PAPER,
            "The sigmoid-only D 10×1 never learns Eq. 5 (success rate)",
            format!("{:.0} %", spec[d1].paper_success),
            format!("{ours:.0} %"),
            ours == 0.0,
            SECTION,
        ));
    }
    if let Some(c2) = find('C', 0, 6) {
        let ours = dbd(c2).map_or(f64::NAN, |s| s.success);
        let paper = spec[c2].paper_success;
        let c = Claim::stated(
            PAPER,
            "Type C (2+2+2), Eq. 5's own units, learns it (success rate)",
            format!("{paper:.0} %"),
            format!("{ours:.0} %"),
            ours > 0.0,
            SECTION,
        )
        .with_numbers(paper, ours, Better::Higher);
        out.push(c);
    }
    out
}

/// Table 1: ours beside the paper's, one column pair per method.
fn table1(r: &Table1Results) -> Table {
    let mut rows = Vec::new();
    for (i, spec) in r.rows.iter().enumerate() {
        let s = &r.stats[i];
        let mut row = vec![
            Cell::text(spec.kind.to_string()),
            Cell::text(spec.preorganized_label()),
            Cell::text(spec.hidden_label()),
            Cell::Num(spec.paper_success, 3),
            opt_num(spec.paper_min, 4),
        ];
        for st in s {
            row.push(Cell::Num(st.success, 3));
            row.push(opt_num(st.mean_iterations, 4));
        }
        row.push(opt_num(s[0].mean_grid_rms, 3));
        rows.push(row);
    }
    let mut columns: Vec<String> =
        ["type", "preorganized layer", "hidden", "paper success %", "paper MIN"]
            .iter()
            .map(|s| s.to_string())
            .collect();
    for m in Method::ALL {
        columns.push(format!("{} success %", m.label()));
        columns.push(format!("{} MIN", m.label()));
    }
    columns.push("grid RMS (DBD, converged)".into());
    Table {
        name: "table1".into(),
        caption: format!(
            "Table 1: success rate within {MAX_ITERATIONS} iterations and mean iteration number \
                (MIN) to E < {TARGET_ERROR:e}, 10 initial weight sets per row"
        ),
        columns,
        rows,
    }
}

/// What reproduces and what does not; each comparison decided by the run.
pub fn remarks_text(r: &Table1Results) -> String {
    let (d1, c2) = (&r.stats[10][0], &r.stats[8][0]);
    let d = r.stats[11][0].mean_iterations.unwrap_or(f64::NAN);
    let a = r.stats[1][0].mean_iterations.unwrap_or(f64::NAN);
    let spec = rows();
    let paper_d = spec[11].paper_min.unwrap_or(f64::NAN);
    let paper = paper_d / spec[1].paper_min.unwrap_or(f64::NAN);
    let ours = d / a;
    let lead = if !(ours.is_finite()) {
        "the lead cannot be measured (a row did not converge)".to_string()
    } else if ours < 1.0 {
        format!("the preorganized A (2+2) 10×2 is not faster here ({ours:.1}×; paper {paper:.0}×)")
    } else if ours < paper {
        format!(
            "the preorganized networks' lead is smaller here than in the paper ({ours:.1}× \
            over A (2+2) 10×2 against the paper's {paper:.0}×)"
        )
    } else {
        format!(
            "the preorganized networks' lead is as large here as in the paper or larger \
            ({ours:.1}× over A (2+2) 10×2 against the paper's {paper:.0}×)"
        )
    };
    format!(
        "Type D 10×1 converges in {:.0} % of our runs (paper: 0 %): a bias-free one-hidden-layer sigmoid network obeys \
         y(x) + y(−x) = 2 y(0), and Eq. 5's nine points break that symmetry, so no weights fit \
         them. \
         Type C (2+2+2) — exactly the units Eq. 5 is made of — converges in {:.0} % of runs with \
         delta-bar-delta (paper: 60 %). \
         Our sigmoid-only network D 10×2 needs {d:.0} iterations on average against the paper's \
         {:.0}, so {lead}. \
         Where they differ, likely causes: the unstated delta-bar-delta constants (see the \
         sensitivity table below), the \
         OCR-garbled exponents of the threshold and cap (we read E < 10⁻³ and 10⁴), and whether \
         the paper's E carries a \
         factor ½.",
        d1.success, c2.success, paper_d,
    )
}

/// The methods' settings.
fn settings_text() -> String {
    format!(
        "Delta-bar-delta constants: η₀ = {}, κ = {}, φ = {}, θ = {} (full batch, gradient of E = Σ (t − y)²). \
         Adam: learning rate {ADAM_LR}, β = (0.9, 0.999). Levenberg–Marquardt: λ₀ = 1e-3, ×10 / \
         ÷10. \
         The three methods start from the same ten weight sets per row.",
        DBD.0, DBD.1, DBD.2, DBD.3
    )
}

/// Fig. 2: the networks' output and Eq. 5 along a line.
fn slice_fig(r: &Table1Results, which: &str, name: &str) -> Figure {
    Figure {
        name: name.into(),
        caption: format!("Fig. 2: network output and target along {which}"),
        x_label: which.split(',').next().unwrap_or("x").into(),
        y_label: "output y (dimensionless, Eq. 5's scale)".into(),
        series: r
            .slices
            .iter()
            .filter(|(l, _)| l.ends_with(which))
            .map(|(l, p)| Series {
                label: l.clone(),
                style: if l.starts_with("target") { Style::Dashed } else { Style::Line },
                points: p.clone(),
            })
            .collect(),
        ..Figure::default()
    }
}

/// Success and MIN under other initial delta-bar-delta rates.
fn sensitivity_table(r: &Table1Results) -> Table {
    Table {
        name: "dbd_sensitivity".into(),
        caption: "Success % and MIN under delta-bar-delta with different initial rates".into(),
        columns: std::iter::once("η₀".to_string())
            .chain(SENSITIVITY_ROWS.iter().flat_map(|&i| {
                let lab = format!(
                    "{} {} {}",
                    r.rows[i].kind,
                    r.rows[i].preorganized_label(),
                    r.rows[i].hidden_label()
                );
                [format!("{lab} success %"), format!("{lab} MIN")]
            }))
            .collect(),
        rows: SENSITIVITY_RATES
            .iter()
            .map(|&eta| {
                std::iter::once(Cell::Num(eta, 2))
                    .chain(r.sensitivity.iter().filter(|(e, _, _)| *e == eta).flat_map(
                        |(_, _, st)| [Cell::Num(st.success, 3), opt_num(st.mean_iterations, 4)],
                    ))
                    .collect()
            })
            .collect(),
    }
}

/// Learning curves, delta-bar-delta, first weight set of each row.
fn learning_curves(r: &Table1Results) -> Figure {
    let mut curves = Vec::new();
    for (i, spec) in r.rows.iter().enumerate() {
        if let Some(run) =
            r.runs.iter().find(|x| x.row == i && x.method == Method::DeltaBarDelta && x.trial == 0)
        {
            curves.push(Series::line(
                format!("{} {} {}", spec.kind, spec.preorganized_label(), spec.hidden_label()),
                run.curve.iter().map(|&(k, e)| (k as f64, e.max(1e-12))).collect(),
            ));
        }
    }
    Figure {
        name: "learning_curves".into(),
        caption: "E per iteration, delta-bar-delta, first weight set of each row".into(),
        x_label: "iteration".into(),
        y_label: "E = Σ (t − y)²".into(),
        log_y: true,
        series: curves,
        ..Figure::default()
    }
}

/// The sensitivity study's sentence: whether the iterations fall as η₀ grows (for each row
/// that converged at every rate) and the D/A ratio at each rate.
pub fn sensitivity_text(r: &Table1Results) -> String {
    let at = |eta: f64, row: usize| {
        r.sensitivity
            .iter()
            .find(|(e, rr, _)| *e == eta && *rr == row)
            .and_then(|(_, _, st)| st.mean_iterations)
    };
    let ratios: Vec<String> = SENSITIVITY_RATES
        .iter()
        .map(|&eta| match (at(eta, 11), at(eta, 1)) {
            (Some(d), Some(a)) => format!("{:.1}× at η₀ = {eta}", d / a),
            _ => format!("– at η₀ = {eta}"),
        })
        .collect();
    let falling: Vec<bool> = SENSITIVITY_ROWS
        .iter()
        .filter_map(|&row| {
            let v: Option<Vec<f64>> = SENSITIVITY_RATES.iter().map(|&e| at(e, row)).collect();
            v.map(|v| v.windows(2).all(|w| w[1] < w[0]))
        })
        .collect();
    let trend = match (falling.iter().all(|f| *f), falling.iter().any(|f| *f)) {
        _ if falling.is_empty() => "no row converged at every rate".to_string(),
        (true, _) => "the mean iteration number falls as η₀ grows in every row".to_string(),
        (false, true) => {
            "the mean iteration number falls as η₀ grows in some rows, not all".to_string()
        }
        (false, false) => {
            "the mean iteration number does not fall steadily as η₀ grows".to_string()
        }
    };
    let slower: Vec<bool> =
        SENSITIVITY_RATES.iter().filter_map(|&e| Some(at(e, 11)? > at(e, 1)?)).collect();
    let d_vs_a = if !slower.is_empty() && slower.iter().all(|s| *s) {
        "the sigmoid-only network D 10×2 stays slower than the preorganized A (2+2) 10×2 at every \
            rate"
    } else {
        "the sigmoid-only network D 10×2 is not slower than the preorganized A (2+2) 10×2 at every \
            rate"
    };
    format!(
        "The paper does not give its delta-bar-delta constants. The same ten weight sets per row, with the initial rate η₀ \
         varied (κ = η₀ / 10, φ = 0.2, θ = 0.7): {trend}, and {d_vs_a} (D/A: {}).",
        ratios.join(", ")
    )
}

/// Registry entry point.
pub fn outcome(ctx: &Context<'_>) -> Result<Outcome> {
    let r = run(ctx)?;
    Ok(Outcome { report: report(&r), results: serde_json::to_value(&r)?, artifacts: vec![] })
}
