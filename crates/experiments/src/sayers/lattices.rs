//! Sayers §5.3.2's two claims about Saxon & Mukerjee's motion map, and §5.2's lattice
//! suggestion, each measured:
//! - the torus: they say a sheet cannot learn the whole joint space because it "forms a
//!   torus"; Sayers says the sheet learned it all. The motion map is trained on a toroidal
//!   lattice and on the sheet; the share of joint space each learned and their planning.
//! - doubled edge gain: they suggest doubling the edge neurons' gain "so that the edges of the
//!   network are pulled to the boundaries"; Sayers says that lets an ordered map become
//!   unordered. Trained so, from scratch and continuing from an ordered map, beside the same
//!   runs without it: topographic error over time and how close the edges come to the joint
//!   limits.
//! - a hexagonal lattice for smoother paths (planning measured in the parent).

use neuromotor_robot::models;
use neuromotor_som::motion::{self, MotionSampler};
use neuromotor_som::{Lattice, LatticeKind, Neighbourhood, Schedule, Som, TrainSchedule};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{quality, som_err, MapRun, Snapshot, MOTION_MAP};
use crate::report::{Block, Cell, Figure, Series, Table};
use crate::Result;

/// Order counts as lost when the doubled-gain run's final topographic error exceeds the
/// plain run's by more than this.
pub const ORDER_LOST: f64 = 0.02;

/// A motion map on another lattice and the share of joint space it learned.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct LatticeMap {
    /// The run (curve and final weights).
    pub run: MapRun,
    /// Share of test postures within one cell diagonal (2 × [`coverage_radius`]) of some
    /// neuron's posture.
    pub coverage: f64,
    /// The same within half a diagonal ([`coverage_radius`]).
    pub coverage_strict: f64,
}

/// A run with the edge neurons' gain doubled or not.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct EdgeRun {
    /// The run.
    pub run: MapRun,
    /// Whether the edge neurons' gain was doubled.
    pub doubled: bool,
    /// From scratch (Fig. 5.3's schedule) or continuing from the ordered map.
    pub from_scratch: bool,
    /// The constant gain of a continuing run (0 from scratch).
    #[serde(default)]
    pub gain: f64,
    /// Mean distance of the edge neurons' postures from the joint-limit box's boundary, rad.
    pub edge_to_boundary: f64,
}

/// Everything of this part.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Lattices {
    /// Share of joint space the sheet (Fig. 5.3's map) learned (one cell diagonal).
    pub sheet_coverage: f64,
    /// The same within half a diagonal.
    pub sheet_coverage_strict: f64,
    /// The toroidal map.
    pub torus: LatticeMap,
    /// The hexagonal map.
    pub hexagonal: LatticeMap,
    /// The edge-gain runs: plain and doubled from scratch, plain and doubled continuing.
    pub edge: Vec<EdgeRun>,
    /// The coverage radius used, rad.
    pub radius: f64,
}

/// Half the diagonal of one cell of an even `MOTION_MAP × MOTION_MAP` grid over the joint
/// limits: an evenly spread sheet has every posture within it of some neuron.
pub fn coverage_radius(lim: [(f64, f64); 2]) -> f64 {
    let n = (MOTION_MAP - 1) as f64;
    0.5 * ((lim[0].1 - lim[0].0) / n).hypot((lim[1].1 - lim[1].0) / n)
}

/// Share of the test postures (components 0, 1 of `test`'s rows of 4) within `radius` of some
/// neuron's joint weights.
pub fn coverage(som: &Som, test: &[f64], radius: f64) -> f64 {
    let rows = test.len() / 4;
    let near = test
        .chunks(4)
        .filter(|x| {
            (0..som.len()).any(|i| {
                let w = som.weight(i);
                (w[0] - x[0]).hypot(w[1] - x[1]) <= radius
            })
        })
        .count();
    near as f64 / rows.max(1) as f64
}

/// Trains the motion map (Fig. 5.3's schedule, random start) on `lattice`, with its curve.
fn train(lattice: Lattice, seed: u64, trials: usize, test: &[f64]) -> Result<(Som, super::Curve)> {
    let arm = models::sayers();
    let mut sampler = MotionSampler::new(&arm.chain).map_err(som_err)?;
    let every = (trials / 60).max(1);
    let mut curve = Vec::new();
    let som =
        motion::train_on(&mut sampler, lattice, trials, motion::Start::Random, seed, |d, s| {
            if d % every == 0 {
                curve.push(quality(s, test, d));
            }
        })
        .map_err(som_err)?;
    Ok((som, curve))
}

/// The toroidal and hexagonal motion maps, trained as Fig. 5.3's, and their coverage.
///
/// # Errors
/// A lattice the map cannot take (these it can).
pub fn other_lattices(
    seed: u64,
    trials: usize,
    test: &[f64],
) -> Result<(Som, LatticeMap, Som, LatticeMap)> {
    let lim = MotionSampler::new(&models::sayers().chain).map_err(som_err)?.limits();
    let radius = coverage_radius(lim);
    let mut out = Vec::new();
    for (kind, torus, label) in [
        (LatticeKind::Square, true, "toroidal lattice (opposite edges joined)"),
        (LatticeKind::Hexagonal, false, "hexagonal lattice"),
    ] {
        let lattice = Lattice::new(&[MOTION_MAP, MOTION_MAP], kind, torus).map_err(som_err)?;
        let (som, curve) = train(lattice, seed, trials, test)?;
        let map = LatticeMap {
            run: MapRun {
                label: label.into(),
                snapshots: vec![Snapshot { trial: trials, weights: som.weights().to_vec() }],
                curve,
            },
            coverage: coverage(&som, test, 2.0 * radius),
            coverage_strict: coverage(&som, test, radius),
        };
        out.push((som, map));
    }
    let (hex, hm) = out.pop().expect("two maps");
    let (torus, tm) = out.pop().expect("two maps");
    Ok((torus, tm, hex, hm))
}

/// Whether neuron `i` lies on the lattice's edge.
fn on_edge(lat: &Lattice, i: usize) -> bool {
    let c = lat.coords(i);
    let d = lat.dims();
    c[0] == 0 || c[1] == 0 || c[0] == d[0] - 1 || c[1] == d[1] - 1
}

/// Mean distance of the edge neurons' postures from the boundary of the joint-limit box.
fn edge_distance(som: &Som, lim: [(f64, f64); 2]) -> f64 {
    let lat = som.lattice().clone();
    let edge: Vec<usize> = (0..som.len()).filter(|&i| on_edge(&lat, i)).collect();
    edge.iter()
        .map(|&i| {
            let w = som.weight(i);
            let d0 = (w[0] - lim[0].0).abs().min((w[0] - lim[0].1).abs());
            let d1 = (w[1] - lim[1].0).abs().min((w[1] - lim[1].1).abs());
            d0.min(d1)
        })
        .sum::<f64>()
        / edge.len().max(1) as f64
}

/// Kohonen's update with the edge neurons' gain doubled (`doubled`) or not, for `trials`
/// trials of `sched` from `start`, every neuron moved by [`Som::pull`] — the same code for
/// both, so the doubling is the only difference.
fn edge_run(
    start: &Som,
    sched: &TrainSchedule,
    (trials, doubled, from_scratch, g): (usize, bool, bool, f64),
    seed: u64,
    test: &[f64],
) -> Result<EdgeRun> {
    let arm = models::sayers();
    let mut sampler = MotionSampler::new(&arm.chain).map_err(som_err)?;
    let lim = sampler.limits();
    let mut som = start.clone();
    let lat = som.lattice().clone();
    let edge: Vec<bool> = (0..som.len()).map(|i| on_edge(&lat, i)).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(17));
    let every = (trials / 60).max(1);
    let mut curve = vec![quality(&som, test, 0)];
    let mut hood: Vec<(usize, f64)> = Vec::with_capacity(som.len());
    for t in 0..trials {
        let x = sampler.sample(&mut rng);
        let c = som.winner(&x);
        let gain = sched.gain.value(t, trials);
        let size = sched.neighbourhood.size.value(t, trials);
        hood.clear();
        sched.neighbourhood.each_weight(&lat, c, size, |i, _, h| hood.push((i, h)));
        for &(i, h) in &hood {
            if h > 0.0 {
                let k = if doubled && edge[i] { 2.0 } else { 1.0 };
                som.pull(i, &x, k * gain * h);
            }
        }
        if (t + 1) % every == 0 {
            curve.push(quality(&som, test, t + 1));
        }
    }
    let label = format!(
        "{}, edge gain {}",
        if from_scratch {
            "from scratch (Fig. 5.3's schedule)".to_string()
        } else {
            format!("continuing from the ordered map (gain {g}, 3 × 3)")
        },
        if doubled { "doubled" } else { "as the rest" }
    );
    Ok(EdgeRun {
        edge_to_boundary: edge_distance(&som, lim),
        run: MapRun {
            label,
            snapshots: vec![Snapshot { trial: trials, weights: som.weights().to_vec() }],
            curve,
        },
        doubled,
        from_scratch,
        gain: g,
    })
}

/// Gains of the runs continuing from the ordered map (doubled at the edges: 0.5 and 1).
pub const CONTINUING_GAINS: [f64; 2] = [0.25, 0.5];

/// The edge-gain runs: plain and doubled, from scratch (a random start like `scratch`'s,
/// Fig. 5.3's schedule, `trials`) and continuing from the ordered map `ordered` at each of
/// [`CONTINUING_GAINS`] (3 × 3, `trials / 3`).
///
/// # Errors
/// As the sampler's.
pub fn edge_runs(
    scratch: &Som,
    ordered: &Som,
    seed: u64,
    trials: usize,
    test: &[f64],
) -> Result<Vec<EdgeRun>> {
    let mut out = Vec::new();
    for doubled in [false, true] {
        out.push(edge_run(scratch, &motion::schedule(), (trials, doubled, true, 0.0), seed, test)?);
    }
    for g in CONTINUING_GAINS {
        let fixed = TrainSchedule {
            gain: Schedule::Constant(g),
            neighbourhood: Neighbourhood::fixed_square(1),
        };
        for doubled in [false, true] {
            out.push(edge_run(ordered, &fixed, (trials / 3, doubled, false, g), seed + 1, test)?);
        }
    }
    Ok(out)
}

/// The plain and doubled runs of one setting (from scratch: gain 0).
pub fn pair(l: &Lattices, scratch: bool, gain: f64) -> Option<(&EdgeRun, &EdgeRun)> {
    let find = |d: bool| {
        l.edge
            .iter()
            .find(|e| e.from_scratch == scratch && e.doubled == d && (scratch || e.gain == gain))
    };
    Some((find(false)?, find(true)?))
}

/// Final topographic error of a run.
pub fn final_te(e: &EdgeRun) -> f64 {
    e.run.curve.last().map_or(f64::NAN, |c| c.2)
}

/// The torus finding, decided by the coverages and the planning successes
/// `(sheet, torus)` solved of `problems`.
pub fn torus_text(l: &Lattices, solved: (usize, usize), problems: usize) -> String {
    let (s, t) = (l.sheet_coverage, l.torus.coverage);
    let learned = if s >= 0.95 {
        format!(
            "The sheet learned {:.0} % of the joint space (postures within one cell diagonal, {:.3} \
             rad, of a neuron; {:.0} % within half of it, the inward shrink of a map's border), as \
             Sayers says — not the part Saxon & Mukerjee say a sheet cannot",
            100.0 * s,
            2.0 * l.radius,
            100.0 * l.sheet_coverage_strict
        )
    } else {
        format!(
            "The sheet learned {:.0} % of the joint space (postures within one cell diagonal, \
             {:.3} rad, of a neuron; the rule here: 95 % or more is the whole), short of the whole \
             space Sayers sees in his figure — {:.0} % lies farther from every neuron",
            100.0 * s,
            2.0 * l.radius,
            100.0 * (1.0 - s)
        )
    };
    let torus = if t > s + 0.02 {
        "more"
    } else if t < s - 0.02 {
        "less"
    } else {
        "about as much"
    };
    format!(
        "{learned}. The torus learned {:.0} %, {torus} (Sayers' argument: the joints are limited, so their space \
         is a rectangle and a planar map suffices). Planning on the same {problems} problems: \
         {} solved on the sheet, {} on the torus.",
        100.0 * t,
        solved.0,
        solved.1
    )
}

/// The edge-gain finding, decided by the runs: per start, whether doubling lost order.
pub fn edge_text(l: &Lattices) -> String {
    let mut parts = Vec::new();
    let settings = std::iter::once((true, 0.0)).chain(CONTINUING_GAINS.iter().map(|g| (false, *g)));
    for (scratch, g) in settings {
        let Some((plain, doubled)) = pair(l, scratch, g) else { continue };
        let peak = |e: &EdgeRun| e.run.curve.iter().map(|c| c.2).fold(0.0f64, f64::max);
        let (a, b) = (final_te(plain), final_te(doubled));
        let lost = b > a + ORDER_LOST;
        let pulled = doubled.edge_to_boundary < plain.edge_to_boundary;
        parts.push(format!(
            "{}: topographic error {b:.3} with doubled edges against {a:.3} without (peak {:.3} \
             against {:.3}) — {}; the edge neurons end {:.3} rad from the joint limits against \
             {:.3} ({})",
            if scratch {
                "From scratch".to_string()
            } else {
                format!("Continuing from the ordered map at gain {g}")
            },
            peak(doubled),
            peak(plain),
            if lost { "order is lost, as Sayers argues" } else { "order is kept" },
            doubled.edge_to_boundary,
            plain.edge_to_boundary,
            if pulled { "pulled closer, as Saxon & Mukerjee intend" } else { "not pulled closer" },
        ));
    }
    format!(
        "{}. Order counts as lost when the final topographic error rises more than {ORDER_LOST} \
         above the plain run's.",
        parts.join(". ")
    )
}

/// The torus and edge-gain blocks (planning rows come from the parent's table).
pub fn blocks(l: &Lattices, solved: (usize, usize), problems: usize) -> Vec<Block> {
    let mut out = vec![Block::Text(torus_text(l, solved, problems))];
    if let Some(s) = l.torus.run.snapshots.last() {
        out.push(Block::Figure(super::mesh(
            "torus_joint",
            "The motion map on a toroidal lattice — joint space (wrap edges not drawn)",
            &s.weights,
            4,
            MOTION_MAP,
            (0, 1),
            ("θ1 (rad)", "θ2 (rad)"),
        )));
    }
    out.push(Block::Table(coverage_table(l)));
    out.push(Block::Text(edge_text(l)));
    out.push(Block::Figure(Figure {
        name: "edge_gain_te".into(),
        caption: "Topographic error over training with the edge neurons' gain doubled and not"
            .into(),
        x_label: "trial".into(),
        y_label: "topographic error".into(),
        series: l
            .edge
            .iter()
            .map(|e| {
                Series::line(&e.run.label, e.run.curve.iter().map(|c| (c.0 as f64, c.2)).collect())
            })
            .collect(),
        ..Figure::default()
    }));
    out.push(Block::Table(edge_table(l)));
    out
}

fn last_te(r: &MapRun) -> f64 {
    r.curve.last().map_or(f64::NAN, |c| c.2)
}

/// The share of joint space each lattice learned.
fn coverage_table(l: &Lattices) -> Table {
    Table {
        name: "coverage".into(),
        caption: format!(
            "Share of joint space learned: postures within one cell diagonal ({:.3} rad) and \
             within half of it of a neuron",
            2.0 * l.radius
        ),
        columns: vec![
            "lattice".into(),
            "within a diagonal".into(),
            "within half".into(),
            "topographic error".into(),
        ],
        rows: [
            ("sheet (Fig. 5.3)", l.sheet_coverage, l.sheet_coverage_strict, f64::NAN),
            ("torus", l.torus.coverage, l.torus.coverage_strict, last_te(&l.torus.run)),
            (
                "hexagonal",
                l.hexagonal.coverage,
                l.hexagonal.coverage_strict,
                last_te(&l.hexagonal.run),
            ),
        ]
        .iter()
        .map(|(n, c, c2, te)| {
            vec![
                Cell::text(*n),
                Cell::Num(*c, 3),
                Cell::Num(*c2, 3),
                if te.is_nan() { Cell::Empty } else { Cell::Num(*te, 3) },
            ]
        })
        .collect(),
    }
}

/// The edge-gain runs' final quality.
fn edge_table(l: &Lattices) -> Table {
    Table {
        name: "edge_gain".into(),
        caption: "Doubled edge gain: final quality and the edges' distance to the joint limits"
            .into(),
        columns: vec![
            "run".into(),
            "trials".into(),
            "quantization error".into(),
            "topographic error".into(),
            "edges to limits (rad)".into(),
        ],
        rows: l
            .edge
            .iter()
            .map(|e| {
                let c = e.run.curve.last().copied().unwrap_or((0, f64::NAN, f64::NAN));
                vec![
                    Cell::text(&e.run.label),
                    Cell::Int(c.0 as i64),
                    Cell::Num(c.1, 3),
                    Cell::Num(c.2, 3),
                    Cell::Num(e.edge_to_boundary, 3),
                ]
            })
            .collect(),
    }
}
