//! Newton & Xu's training signals: §4.1's feedback share ("the mean feedback signal for each
//! joint had typically decreased by 65 %"), read from the mean |feedback torque| of each
//! training chunk of the learning runs; and their Fig. 6, the distribution of the joint moves
//! the stochastic scheme makes, with and without the critical-difference rule, drawn from the
//! trajectory generator itself.

use neuromotor_control::{PolarEndpoints, Stochastic};
use serde::{Deserialize, Serialize};

use super::{sm2_endpoints, NewtonXuResults, SM2_CRITICAL, SM2_START, SM2_VMAX};
use crate::report::{Block, Cell, Figure, Series, Style, Table};
use crate::Result;

/// The paper's §4.1 decrease of the mean feedback signal, %.
pub const PAPER_DECREASE: f64 = 65.0;
/// The band around [`PAPER_DECREASE`] within which ours counts as reproducing it, % points.
pub const DECREASE_BAND: f64 = 15.0;
/// Bins of the move histograms.
const BINS: usize = 24;

/// The moves of the stochastic scheme with and without the critical-difference rule (Fig. 6).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct EndpointSpread {
    /// Moves drawn for each.
    pub moves: usize,
    /// The critical difference per joint, rad.
    pub critical: Vec<f64>,
    /// Upper edge of the histograms, rad (bins of equal width from 0).
    pub upper: f64,
    /// Share of moves per bin of |Δq|, per joint, with the rule.
    pub with_rule: Vec<Vec<f64>>,
    /// The same without it (every drawn endpoint accepted).
    pub without_rule: Vec<Vec<f64>>,
    /// Mean |Δq| per joint with the rule, rad.
    pub mean_with: Vec<f64>,
    /// Mean |Δq| per joint without it, rad.
    pub mean_without: Vec<f64>,
    /// Share of moves in which no joint moves more than its critical difference, with the rule.
    pub small_with: f64,
    /// The same without it.
    pub small_without: f64,
}

/// The joint moves (|Δq| per joint) of `moves` moves of the scheme over `ends`.
fn move_sizes(ends: PolarEndpoints, moves: usize, seed: u64) -> Result<Vec<[f64; 3]>> {
    let seq =
        Stochastic::new(ends, &SM2_VMAX, 1.5, &SM2_START, seed)?.sequence(&SM2_START, moves)?;
    Ok(seq.moves().iter().map(|m| [m.dq[0].abs(), m.dq[1].abs(), m.dq[2].abs()]).collect())
}

/// Fig. 6 measured: `moves` moves of the SM² scheme with its critical differences and with
/// none, from the same seed.
///
/// # Errors
/// The scheme cannot be set up (it can on the SM² arm).
pub fn endpoint_spread(moves: usize, seed: u64) -> Result<EndpointSpread> {
    let with = move_sizes(sm2_endpoints(&SM2_CRITICAL)?, moves, seed)?;
    let without = move_sizes(sm2_endpoints(&[0.0; 3])?, moves, seed)?;
    let upper = with.iter().chain(&without).flatten().fold(0.0f64, |a, &b| a.max(b)) * 1.0001;
    let hist = |v: &[[f64; 3]]| -> Vec<Vec<f64>> {
        (0..3)
            .map(|j| {
                let mut h = vec![0.0; BINS];
                for m in v {
                    let b = ((m[j] / upper * BINS as f64) as usize).min(BINS - 1);
                    h[b] += 1.0 / v.len().max(1) as f64;
                }
                h
            })
            .collect()
    };
    let mean = |v: &[[f64; 3]]| -> Vec<f64> {
        (0..3).map(|j| v.iter().map(|m| m[j]).sum::<f64>() / v.len().max(1) as f64).collect()
    };
    let small = |v: &[[f64; 3]]| {
        let n = v.iter().filter(|m| (0..3).all(|j| m[j] <= SM2_CRITICAL[j])).count();
        n as f64 / v.len().max(1) as f64
    };
    Ok(EndpointSpread {
        moves,
        critical: SM2_CRITICAL.to_vec(),
        upper,
        with_rule: hist(&with),
        without_rule: hist(&without),
        mean_with: mean(&with),
        mean_without: mean(&without),
        small_with: small(&with),
        small_without: small(&without),
    })
}

/// The learning runs' mean |feedback| per joint over their first and last training chunk:
/// (label, chunk length s, first, last).
pub fn feedback_ends(r: &NewtonXuResults) -> Vec<(String, f64, Vec<f64>, Vec<f64>)> {
    r.runs
        .iter()
        .filter_map(|c| {
            let (first, last) = (c.feedback_curve.first()?, c.feedback_curve.last()?);
            Some((c.label.clone(), first.0, first.1.clone(), last.1.clone()))
        })
        .collect()
}

/// The median over joints of Experiment I's feedback decrease, first chunk to last, %; `None`
/// when no learning run recorded its feedback.
pub fn typical_decrease(r: &NewtonXuResults) -> Option<f64> {
    let ends = feedback_ends(r);
    let (_, _, first, last) = ends.first()?;
    let mut d: Vec<f64> = first.iter().zip(last).map(|(a, b)| decrease(*a, *b)).collect();
    d.sort_by(f64::total_cmp);
    d.get(d.len() / 2).copied()
}

/// Decrease from `a` to `b`, %.
fn decrease(a: f64, b: f64) -> f64 {
    100.0 * (1.0 - b / a)
}

/// The feedback-share table: per learning run and joint, the first and last chunk's mean
/// |feedback| and the decrease beside the paper's 65 %.
pub fn feedback_table(r: &NewtonXuResults) -> Table {
    let mut rows = Vec::new();
    for (label, chunk, first, last) in feedback_ends(r) {
        for j in 0..first.len().min(last.len()) {
            rows.push(vec![
                Cell::text(&label),
                Cell::Int(j as i64),
                Cell::Num(first[j], 3),
                Cell::Num(last[j], 3),
                Cell::Num(decrease(first[j], last[j]), 3),
                Cell::Num(PAPER_DECREASE, 2),
                Cell::Num(chunk, 3),
            ]);
        }
    }
    Table {
        name: "feedback_share".into(),
        caption: "Mean |feedback torque| per joint over the first and the last training chunk"
            .into(),
        columns: vec![
            "controller".into(),
            "joint".into(),
            "first chunk (N·m)".into(),
            "last chunk (N·m)".into(),
            "decrease (%)".into(),
            "paper (%)".into(),
            "chunk (s)".into(),
        ],
        rows,
    }
}

/// What the feedback share shows for Experiment I, decided by the run.
pub fn feedback_text(r: &NewtonXuResults) -> String {
    let ends = feedback_ends(r);
    let Some((label, chunk, first, last)) = ends.first() else {
        return "No learning run recorded its feedback.".into();
    };
    let d: Vec<f64> = first.iter().zip(last).map(|(a, b)| decrease(*a, *b)).collect();
    let typical = typical_decrease(r).unwrap_or(f64::NAN);
    let list = d.iter().map(|v| format!("{v:.0} %")).collect::<Vec<_>>().join(", ");
    let verdict = if (typical - PAPER_DECREASE).abs() <= DECREASE_BAND {
        format!("reproduces the paper's 65 % (within ±{DECREASE_BAND:.0} points)")
    } else if typical > 0.0 {
        format!(
            "falls as the paper's does but not by its 65 % (outside ±{DECREASE_BAND:.0} points)"
        )
    } else {
        "does not fall: the networks take over none of the feedback's work".into()
    };
    let up: Vec<String> =
        d.iter().enumerate().filter(|(_, v)| **v <= 0.0).map(|(j, _)| j.to_string()).collect();
    let rising = if up.is_empty() {
        String::new()
    } else {
        format!(" Joint(s) {} end with more feedback than they began with.", up.join(", "))
    };
    format!(
        "{label}: the mean |feedback| per joint over the last {chunk:.0} s of training against the first {chunk:.0} s \
         falls by {list} (joints 0, 1, 2); the median, {typical:.0} %, {verdict}.{rising}"
    )
}

/// The feedback curve of each learning run (sum over joints) against training time.
pub fn feedback_figure(r: &NewtonXuResults) -> Figure {
    Figure {
        name: "feedback_share".into(),
        caption: "Mean |feedback torque| (sum over joints) per training chunk".into(),
        x_label: "training time (s)".into(),
        y_label: "mean |feedback| (N·m)".into(),
        series: r
            .runs
            .iter()
            .filter(|c| !c.feedback_curve.is_empty())
            .map(|c| {
                Series::line(
                    &c.label,
                    c.feedback_curve.iter().map(|(t, v)| (*t, v.iter().sum())).collect(),
                )
            })
            .collect(),
        ..Figure::default()
    }
}

/// Fig. 6's blocks: per joint the distribution of |Δq| with and without the rule, the table of
/// means and small-move shares, and the computed reading.
pub fn endpoint_blocks(e: &EndpointSpread) -> Vec<Block> {
    let w = e.upper / BINS as f64;
    let mut blocks = Vec::new();
    for j in 0..e.with_rule.len() {
        let steps = |h: &[f64]| -> Vec<(f64, f64)> {
            h.iter()
                .enumerate()
                .flat_map(|(b, v)| [(b as f64 * w, *v), ((b + 1) as f64 * w, *v)])
                .collect()
        };
        blocks.push(Block::Figure(Figure {
            name: format!("fig6_joint{j}"),
            caption: format!(
                "Fig. 6: joint {j}'s moves, with the critical difference and without ({} moves)",
                e.moves
            ),
            x_label: "|Δq| (rad)".into(),
            y_label: "share of moves".into(),
            series: vec![
                Series::line("with the rule", steps(&e.with_rule[j])),
                Series {
                    label: "without".into(),
                    style: Style::Dashed,
                    points: steps(&e.without_rule[j]),
                },
            ],
            ..Figure::default()
        }));
    }
    blocks.push(Block::Table(Table {
        name: "fig6".into(),
        caption: "Moves of the training scheme with and without the critical-difference rule"
            .into(),
        columns: vec![
            "joint".into(),
            "critical (rad)".into(),
            "mean move, with the rule (rad)".into(),
            "mean move, without (rad)".into(),
        ],
        rows: (0..e.critical.len())
            .map(|j| {
                vec![
                    Cell::Int(j as i64),
                    Cell::Num(e.critical[j], 3),
                    Cell::Num(e.mean_with[j], 3),
                    Cell::Num(e.mean_without[j], 3),
                ]
            })
            .collect(),
    }));
    blocks.push(Block::Text(endpoint_text(e)));
    blocks
}

/// What Fig. 6 shows here, decided by the draws.
pub fn endpoint_text(e: &EndpointSpread) -> String {
    let larger = (0..e.mean_with.len()).filter(|&j| e.mean_with[j] > e.mean_without[j]).count();
    let effect = if e.small_with < e.small_without && larger == e.mean_with.len() {
        "the rule does what the paper says: it removes the small moves and every joint's mean move grows"
    } else if e.small_with < e.small_without {
        "the rule removes the small moves, but not every joint's mean move grows"
    } else {
        "the rule removes no small moves here"
    };
    format!(
        "Without the rule, {:.1} % of {} moves leave every joint within its critical difference \
         (the paper's Fig. 6: the difference of two bounded random endpoints piles up near zero); \
         with it, {:.1} % ({} by construction: such a draw is refused). The mean move grows on \
         {larger} of {} joints: {effect}.",
        100.0 * e.small_without,
        e.moves,
        100.0 * e.small_with,
        if e.small_with == 0.0 { "none" } else { "some, which should not happen" },
        e.mean_with.len(),
    )
}
