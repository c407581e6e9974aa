//! Kohonen's two-arm map (Sayers §3.3 and §7): two planar 2-link arms move their tips to the
//! same random point of a rectangle in their common workspace; the four joint angles are the
//! map's input. The ordered map is a coordinate transformation between the arms: looked up by
//! one arm's posture alone, a neuron gives the other arm's posture for the same point.

use neuromotor_som::{Init, Lattice, Neighbourhood, Schedule, Som};
use neuromotor_som::{SomError, TrainSchedule};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{mesh, Curve, Snapshot};
use crate::report::{Block, Cell, Figure, Series, Table};
use crate::Result;

/// Side of the two-arm map.
pub const SIDE: usize = 12;
/// Link length of both arms (unit links, as Sayers' motion-map arm).
const LINK: f64 = 1.0;
/// Base of the second arm; the first stands at the origin.
pub const BASE_B: [f64; 2] = [1.6, 0.0];
/// The rectangle of target points, in the common workspace: (x range, y range).
pub const RECT: ((f64, f64), (f64, f64)) = ((0.5, 1.1), (0.4, 1.2));

/// The two-arm run.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct TwoArms {
    /// Trials.
    pub trials: usize,
    /// Quality over training on a fixed test set of both arms' postures.
    pub curve: Curve,
    /// The map's weights (θA1, θA2, θB1, θB2 per neuron) at a few moments.
    pub snapshots: Vec<Snapshot>,
    /// Reaching through the map alone: the distance from each test point to arm B's tip at the
    /// posture the neuron found by arm A's posture holds, m — mean, median, 95th percentile.
    pub transfer: [f64; 3],
    /// The same error with arm B's mean posture over training instead of the map's (the
    /// baseline a map that learned nothing would give), mean, m.
    pub baseline: f64,
    /// The mean distance between the two arms' tips at each neuron's own two postures, m.
    pub coincidence: f64,
    /// Test points.
    pub points: usize,
}

/// Tip of a unit 2-link arm based at `base` at joint angles `q`.
fn tip(base: [f64; 2], q: [f64; 2]) -> [f64; 2] {
    let a = q[0] + q[1];
    [base[0] + LINK * (q[0].cos() + a.cos()), base[1] + LINK * (q[0].sin() + a.sin())]
}

/// The posture of the arm based at `base` that puts its tip on `p`, elbow bent to the side
/// `elbow` (±1): arm A bends one way, arm B the other, so each point has one posture per arm.
fn reach(base: [f64; 2], p: [f64; 2], elbow: f64) -> [f64; 2] {
    let (x, y) = (p[0] - base[0], p[1] - base[1]);
    let c = ((x * x + y * y - 2.0 * LINK * LINK) / (2.0 * LINK * LINK)).clamp(-1.0, 1.0);
    let q2 = elbow * c.acos();
    [y.atan2(x) - (LINK * q2.sin()).atan2(LINK + LINK * q2.cos()), q2]
}

/// A random point of the rectangle.
fn point(rng: &mut ChaCha8Rng) -> [f64; 2] {
    let ((x0, x1), (y0, y1)) = RECT;
    [rng.random_range(x0..x1), rng.random_range(y0..y1)]
}

/// Both arms' postures at `p`: the map's input.
fn input(p: [f64; 2]) -> [f64; 4] {
    let (a, b) = (reach([0.0, 0.0], p, 1.0), reach(BASE_B, p, -1.0));
    [a[0], a[1], b[0], b[1]]
}

/// Trains the two-arm map for `trials` trials (gain 0.5 → 0.01 exponential, square
/// neighbourhood 5 → 1 linear) and measures it on `tests` fresh points.
///
/// # Errors
/// The map cannot be built (it can).
pub fn two_arms(seed: u64, trials: usize, tests: usize) -> Result<TwoArms> {
    let err = |e: SomError| crate::ExperimentError::Som(e);
    let mut som = Som::new(
        Lattice::grid(SIDE, SIDE).map_err(err)?,
        4,
        &Init::Random { low: -0.05, high: 0.05 },
        None,
        seed,
    )
    .map_err(err)?;
    let sched = TrainSchedule {
        gain: Schedule::Exponential { from: 0.5, to: 0.01 },
        neighbourhood: Neighbourhood::square(5, 1),
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 31);
    let test_points: Vec<[f64; 2]> = (0..tests).map(|_| point(&mut rng)).collect();
    let test: Vec<f64> = test_points.iter().flat_map(|p| input(*p)).collect();
    let quality = |som: &Som, t: usize| super::quality(som, &test, t);
    let mut curve = vec![quality(&som, 0)];
    let mut snapshots = Vec::new();
    let mut mean_b = [0.0; 2];
    let every = (trials / 40).max(1);
    for t in 0..trials {
        let x = input(point(&mut rng));
        mean_b[0] += x[2] / trials as f64;
        mean_b[1] += x[3] / trials as f64;
        som.step(&x, t, trials, &sched);
        if (t + 1) % every == 0 {
            curve.push(quality(&som, t + 1));
        }
        if t + 1 == trials / 10 || t + 1 == trials {
            snapshots.push(Snapshot { trial: t + 1, weights: som.weights().to_vec() });
        }
    }
    // Reaching through the map: the winner by arm A's posture alone, arm B's tip at the
    // neuron's B posture.
    let a_only = [true, true, false, false];
    let mut errs: Vec<f64> = test_points
        .iter()
        .map(|&p| {
            let w = som.weight(som.winner_masked(&input(p), &a_only));
            dist(tip(BASE_B, [w[2], w[3]]), p)
        })
        .collect();
    errs.sort_by(f64::total_cmp);
    let mean = errs.iter().sum::<f64>() / errs.len().max(1) as f64;
    let pick =
        |f: f64| errs.get(((errs.len() as f64 * f) as usize).min(errs.len().saturating_sub(1)));
    let at_mean = tip(BASE_B, mean_b);
    let baseline = test_points.iter().map(|&p| dist(at_mean, p)).sum::<f64>() / tests.max(1) as f64;
    let coincidence = (0..som.len())
        .map(|i| {
            let w = som.weight(i);
            dist(tip([0.0, 0.0], [w[0], w[1]]), tip(BASE_B, [w[2], w[3]]))
        })
        .sum::<f64>()
        / som.len() as f64;
    Ok(TwoArms {
        trials,
        curve,
        snapshots,
        transfer: [mean, *pick(0.5).unwrap_or(&f64::NAN), *pick(0.95).unwrap_or(&f64::NAN)],
        baseline,
        coincidence,
        points: tests,
    })
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// The map's neurons as the two arms' tips: each neuron's arm-A tip and arm-B tip.
fn tips(w: &[f64], arm_b: bool) -> Vec<f64> {
    w.chunks(4)
        .flat_map(|n| {
            let p = if arm_b { tip(BASE_B, [n[2], n[3]]) } else { tip([0.0, 0.0], [n[0], n[1]]) };
            [p[0], p[1]]
        })
        .collect()
}

/// What the run shows, decided by it.
pub fn text(r: &TwoArms) -> String {
    let te = r.curve.last().map_or(f64::NAN, |c| c.2);
    let ordered = if te < 0.05 { "ordered" } else { "not ordered" };
    let [mean, median, p95] = r.transfer;
    let verdict = if mean < 0.25 * r.baseline {
        format!(
            "the map alone carries one arm's posture to the other's: {:.0} times closer than \
             arm B's mean posture",
            r.baseline / mean
        )
    } else {
        "the map alone does not carry one arm's posture to the other's much better than arm B's mean posture"
            .to_string()
    };
    format!(
        "After {} trials the {SIDE} × {SIDE} map is {ordered} (topographic error {te:.3}). \
         Looked up by arm A's posture alone, a neuron's arm-B posture puts B's tip {mean:.3} m \
         from the point (median {median:.3}, 95th percentile {p95:.3}; {} test points) against \
         {:.3} m for B's mean posture: {verdict}. At each neuron's own weights the two tips lie \
         {:.3} m apart on average (the neurons' spacing over the {:.1} × {:.1} m rectangle is \
         about {:.3} m).",
        r.trials,
        r.points,
        r.baseline,
        r.coincidence,
        RECT.0 .1 - RECT.0 .0,
        RECT.1 .1 - RECT.1 .0,
        (RECT.0 .1 - RECT.0 .0).max(RECT.1 .1 - RECT.1 .0) / (SIDE - 1) as f64,
    )
}

/// The report's blocks: setting, the two arms' tips as meshes, the quality curve, the table.
pub fn blocks(r: &TwoArms) -> Vec<Block> {
    let mut out = vec![Block::Text(format!(
        "Two planar arms with unit links, one based at the origin and one at ({}, {}), move their \
         tips to the same random point of the rectangle x ∈ [{}, {}], y ∈ [{}, {}]; arm A bends \
         its elbow one way, arm B the other. The map's input is the four joint angles (Kohonen's \
         example as Sayers gives it in §3.3); gain 0.5 → 0.01 exponential, square neighbourhood \
         11 × 11 → 3 × 3 linear. Each panel draws every neuron at the tip its postures give, \
         joined to its lattice neighbours.",
        BASE_B[0], BASE_B[1], RECT.0 .0, RECT.0 .1, RECT.1 .0, RECT.1 .1
    ))];
    for s in &r.snapshots {
        for (arm_b, name) in [(false, "A"), (true, "B")] {
            out.push(Block::Figure(mesh(
                &format!("two_arms_{}_{}", name.to_lowercase(), s.trial),
                &format!(
                    "The two-arm map after {} trials: arm {name}'s tip at each neuron",
                    s.trial
                ),
                &tips(&s.weights, arm_b),
                2,
                SIDE,
                (0, 1),
                ("x (m)", "y (m)"),
            )));
        }
    }
    out.push(Block::Figure(Figure {
        name: "two_arms_quality".into(),
        caption: "The two-arm map's quantization and topographic error over training".into(),
        x_label: "trial".into(),
        y_label: "error (rad; topographic: share of samples)".into(),
        series: vec![
            Series::line(
                "quantization error (rad)",
                r.curve.iter().map(|c| (c.0 as f64, c.1)).collect(),
            ),
            Series::line("topographic error", r.curve.iter().map(|c| (c.0 as f64, c.2)).collect()),
        ],
        ..Figure::default()
    }));
    let (qe, te) = r.curve.last().map_or((f64::NAN, f64::NAN), |c| (c.1, c.2));
    out.push(Block::Table(Table {
        name: "two_arms".into(),
        caption: "Kohonen's two-arm map: quality and reaching through the map alone".into(),
        columns: vec![
            "trials".into(),
            "quantization error".into(),
            "topographic error".into(),
            "reach error, mean (m)".into(),
            "median (m)".into(),
            "95th pct (m)".into(),
            "B's mean posture (m)".into(),
            "tips apart at a neuron (m)".into(),
        ],
        rows: vec![vec![
            Cell::Int(r.trials as i64),
            Cell::Num(qe, 3),
            Cell::Num(te, 3),
            Cell::Num(r.transfer[0], 3),
            Cell::Num(r.transfer[1], 3),
            Cell::Num(r.transfer[2], 3),
            Cell::Num(r.baseline, 3),
            Cell::Num(r.coincidence, 3),
        ]],
    }));
    out.push(Block::Text(text(r)));
    out
}
