//! `visuomotor`: camera-guided reaching with a hierarchy of local linear maps (Martinez &
//! Schulten, Sayers §4): learning curves of the positioning and orientation errors over
//! trials, the errors after each corrective move, the cameras' error floor, Sayers'
//! objections (occlusion, the arm passing through the cylinder, "imagine"), the coarse move's
//! blend, and the coarse-to-fine lookup of §4.2.3.

use std::time::Instant;

use neuromotor_robot::{tool_position, Workspace};
use neuromotor_som::{
    metrics, Blend, CoarseToFine, Connectivity, Init, Lattice, Neighbourhood, Order, Schedule,
    Shape, Som, TrainSchedule,
};
use neuromotor_visuomotor::redundant::{Choice, MultiPosture, RedundantScene};
use neuromotor_visuomotor::{
    mean_curve, workspace_centre, ReachOptions, ReachRecord, Reacher, ReacherConfig, Scene, Sensor,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::context::{Context, Outcome};
use crate::report::{Better, Block, Cell, Claim, Figure, Report, Section, Series, Style, Table};
use crate::Result;

/// Registry name.
pub const NAME: &str = "visuomotor";
/// Registry title.
pub const TITLE: &str = "Martinez & Schulten (Sayers §4): camera-guided reaching with a hierarchy \
    of local linear maps, and the coarse-to-fine lookup";

/// The goal of the visuomotor issue: position error (% of the workspace) and orientation error
/// (degrees) after the corrective moves, within two trials per outer neuron.
pub const GOAL: (f64, f64) = (0.1, 1.0);

/// How strongly each posture slot of the redundant arm is drawn to its home posture.
pub const ANCHOR: f64 = 0.05;

/// The scenario group of the run trained with two trials per outer neuron.
pub const BUDGET: &str = "two trials per outer neuron";

/// The topographic error below which a map counts as ordered in the report's sentence.
pub const ORDERED: f64 = 0.05;

/// Summary of reaches for many targets.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Summary {
    /// Reaches made.
    pub reaches: usize,
    /// Mean position error after the coarse move, mm.
    pub coarse_mm: f64,
    /// Mean position error after the last corrective move, mm.
    pub final_mm: f64,
    /// Median of the same, mm.
    pub median_mm: f64,
    /// 90th percentile of the same, mm.
    pub p90_mm: f64,
    /// Mean orientation error after the coarse move, degrees.
    pub coarse_deg: f64,
    /// Mean orientation error at the end, degrees.
    pub final_deg: f64,
    /// Mean movements per reach (coarse included).
    pub movements: f64,
    /// Share of reaches in which a camera lost the gripper behind the target.
    pub hidden_share: f64,
    /// Share of reaches whose path touched the cylinder.
    pub collided_share: f64,
    /// Mean position error after each move (coarse first), mm.
    pub per_move_mm: Vec<f64>,
    /// Mean orientation error after each move, degrees.
    pub per_move_deg: Vec<f64>,
}

/// One point of the learning curve.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Trials learned from.
    pub trials: usize,
    /// Movements made in those trials.
    pub movements: usize,
    /// Reaches on the fixed test targets.
    pub summary: Summary,
}

/// A scenario: a setting and its reaches.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Scenario {
    /// What is compared.
    pub group: String,
    /// The setting.
    pub setting: String,
    /// Reaches.
    pub summary: Summary,
}

/// The coarse-to-fine lookup and piecewise training.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct CoarseFine {
    /// Fine lattice side.
    pub fine_side: usize,
    /// Coarse lattice side.
    pub coarse_side: usize,
    /// Neurons the full search evaluates.
    pub full_evaluated: usize,
    /// Mean neurons the coarse-to-fine search evaluates.
    pub c2f_evaluated: f64,
    /// Share of test queries where both searches find the same winner.
    pub agree: f64,
    /// Quantization error with the full search.
    pub qe_full: f64,
    /// Quantization error with the coarse-to-fine winner.
    pub qe_c2f: f64,
    /// Wall time per query, full search, ns.
    pub wall_full_ns: f64,
    /// Wall time per query, coarse-to-fine, ns.
    pub wall_c2f_ns: f64,
    /// Topographic error of the fine map trained whole.
    pub te_whole: f64,
    /// Topographic error of the fine map trained piecewise through subsections.
    pub te_piecewise: f64,
    /// Quantization error, trained whole.
    pub qe_whole: f64,
    /// Quantization error, trained piecewise.
    pub qe_piecewise: f64,
}

/// The redundant arm: one choice rule's reaches.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RedundantRow {
    /// The rule.
    pub choice: String,
    /// Mean position error after the coarse move, mm.
    pub coarse_mm: f64,
    /// Mean final position error, mm.
    pub final_mm: f64,
    /// Mean joint travel per reach, rad.
    pub travel: f64,
    /// Share of reaches that used the second posture.
    pub second_share: f64,
}

/// Everything measured.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct VisuomotorResults {
    /// Outer lattice.
    pub outer: [usize; 3],
    /// Inner lattice.
    pub inner: [usize; 2],
    /// Training trials.
    pub trials: usize,
    /// Corrective moves per training trial.
    pub corrections: usize,
    /// Workspace size (box diagonal), m.
    pub workspace_m: f64,
    /// Learning curve (ideal cameras).
    pub curve: Vec<CurvePoint>,
    /// At two trials per outer neuron in the same run: reaches with 12 corrective moves.
    pub at_budget: Summary,
    /// Scenarios after training.
    pub scenarios: Vec<Scenario>,
    /// The cameras' error floor at the workspace centre: (sensor, σ px, floor mm).
    pub floors: Vec<(String, f64, f64)>,
    /// Coarse-to-fine.
    pub coarse_fine: CoarseFine,
    /// Where each outer neuron's posture puts the jaws (x, y, z), m — the 3-D lattice in the
    /// workspace.
    pub lattice_points: Vec<[f64; 3]>,
    /// One inner map's weights (image angles, rad), neuron-major.
    pub inner_weights: Vec<f64>,
    /// The redundant 7-DOF arm with two postures per neuron.
    pub redundant: Vec<RedundantRow>,
    /// Mean joint distance between a neuron's two postures, rad.
    pub redundant_slot_distance: f64,
}

fn summarise(recs: &[ReachRecord]) -> Summary {
    let n = recs.len().max(1) as f64;
    let mut fin: Vec<f64> =
        recs.iter().map(|r| *r.position.last().unwrap_or(&f64::NAN) * 1e3).collect();
    fin.sort_by(|a, b| a.total_cmp(b));
    let q = |p: f64| {
        fin.get(((fin.len() as f64 - 1.0) * p).round() as usize).copied().unwrap_or(f64::NAN)
    };
    let pos: Vec<Vec<f64>> =
        recs.iter().map(|r| r.position.iter().map(|v| v * 1e3).collect()).collect();
    let ori: Vec<Vec<f64>> = recs.iter().map(|r| r.orientation.clone()).collect();
    Summary {
        reaches: recs.len(),
        coarse_mm: recs.iter().map(|r| r.position[0] * 1e3).sum::<f64>() / n,
        final_mm: fin.iter().sum::<f64>() / n,
        median_mm: q(0.5),
        p90_mm: q(0.9),
        coarse_deg: recs.iter().map(|r| r.orientation[0]).sum::<f64>() / n,
        final_deg: recs.iter().map(|r| *r.orientation.last().unwrap_or(&f64::NAN)).sum::<f64>() / n,
        movements: recs.iter().map(|r| r.movements as f64).sum::<f64>() / n,
        hidden_share: recs.iter().filter(|r| r.hidden > 0).count() as f64 / n,
        collided_share: recs.iter().filter(|r| r.collided).count() as f64 / n,
        per_move_mm: mean_curve(&pos),
        per_move_deg: mean_curve(&ori),
    }
}

/// Reaches for `n` seeded targets.
pub fn evaluate(
    reacher: &Reacher,
    scene: &Scene,
    opts: &ReachOptions,
    n: usize,
    seed: u64,
) -> Summary {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut ws = Workspace::new(&scene.arm.chain);
    let mut recs = Vec::with_capacity(n);
    while recs.len() < n {
        let c = scene.random_target(&mut rng);
        if let Some(r) = reacher.reach(scene, &mut ws, &c, opts, &mut rng) {
            recs.push(r);
        }
    }
    summarise(&recs)
}

fn coarse_fine(seed: u64, smoke: bool) -> Result<CoarseFine> {
    let (fine_side, coarse_side) = if smoke { (30, 6) } else { (100, 10) };
    let trials = if smoke { 5_000 } else { 100_000 };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let data: Vec<f64> = (0..2 * 20_000).map(|_| rng.random_range(0.0..1.0)).collect();
    let test: Vec<f64> = (0..2 * 10_000).map(|_| rng.random_range(0.0..1.0)).collect();
    let sched = |from: f64, g: f64| TrainSchedule {
        gain: Schedule::Exponential { from: g, to: 0.01 },
        neighbourhood: Neighbourhood {
            shape: Shape::Gaussian,
            size: Schedule::Exponential { from, to: 0.5 },
        },
    };
    let mut whole = Som::new(
        Lattice::grid(fine_side, fine_side)?,
        2,
        &Init::Random { low: 0.45, high: 0.55 },
        None,
        seed,
    )?;
    whole.train(&data, trials, &sched(fine_side as f64 / 4.0, 0.5), Order::Random(seed + 1))?;
    let mut coarse = Som::new(
        Lattice::grid(coarse_side, coarse_side)?,
        2,
        &Init::Random { low: 0.45, high: 0.55 },
        None,
        seed + 2,
    )?;
    coarse.train(
        &data,
        trials / 5,
        &sched(coarse_side as f64 / 3.0, 0.5),
        Order::Random(seed + 3),
    )?;
    // Lookup on the whole-trained map, subsections from the training data.
    let c2f = CoarseToFine::from_data(coarse.clone(), &whole, &data, 2)?;
    let queries = test.len() / 2;
    let t0 = Instant::now();
    let full: Vec<usize> = test.chunks_exact(2).map(|x| whole.winner(x)).collect();
    let wall_full_ns = t0.elapsed().as_nanos() as f64 / queries as f64;
    let t0 = Instant::now();
    let fast: Vec<usize> = test.chunks_exact(2).map(|x| c2f.winner(&whole, x)).collect();
    let wall_c2f_ns = t0.elapsed().as_nanos() as f64 / queries as f64;
    let agree = full.iter().zip(&fast).filter(|(a, b)| a == b).count() as f64 / queries as f64;
    let qe = |w: &[usize]| {
        test.chunks_exact(2).zip(w).map(|(x, &i)| whole.cost(i, x).sqrt()).sum::<f64>()
            / queries as f64
    };
    let evaluated = test.chunks_exact(2).map(|x| c2f.cost(x) as f64).sum::<f64>() / queries as f64;
    // Piecewise training: the fine map starts from the coarse one and is read and written
    // only through the coarse winner's subsection.
    let fine_lat = Lattice::grid(fine_side, fine_side)?;
    let start = CoarseToFine::interpolate(&coarse, &fine_lat)?;
    let mut piecewise = Som::new(fine_lat.clone(), 2, &Init::Given(start), None, 0)?;
    let sections = CoarseToFine::proportional(coarse, &fine_lat, 3)?;
    sections.train_piecewise(
        &mut piecewise,
        &data,
        trials,
        &sched(1.5, 0.2),
        Order::Random(seed + 4),
    )?;
    Ok(CoarseFine {
        fine_side,
        coarse_side,
        full_evaluated: whole.len(),
        c2f_evaluated: evaluated,
        agree,
        qe_full: qe(&full),
        qe_c2f: qe(&fast),
        wall_full_ns,
        wall_c2f_ns,
        te_whole: metrics::topographic_error(&whole, &test, Connectivity::Eight),
        te_piecewise: metrics::topographic_error(&piecewise, &test, Connectivity::Eight),
        qe_whole: metrics::quantization_error(&whole, &test),
        qe_piecewise: metrics::quantization_error(&piecewise, &test),
    })
}

/// Runs everything.
pub fn run(ctx: &Context<'_>) -> Result<VisuomotorResults> {
    run_all(ctx).map(|r| r.0)
}

/// What every run of the experiment shares: the scale's sizes, the seed, the reacher's
/// configuration and reach options, the ideal scene.
struct Plan<'a, 'c> {
    ctx: &'a Context<'c>,
    trials: usize,
    tests: usize,
    seed: u64,
    config: ReacherConfig,
    opts: ReachOptions,
    ideal: Scene,
    /// Two trials per outer neuron.
    budget: usize,
}

impl Plan<'_, '_> {
    /// A reacher's summary over the fixed test targets.
    fn ev(&self, r: &Reacher, scene: &Scene, o: &ReachOptions) -> Summary {
        evaluate(r, scene, o, self.tests, self.seed + 200)
    }
}

fn scenario(group: &str, setting: String, summary: Summary) -> Scenario {
    Scenario { group: group.into(), setting, summary }
}

/// The main run: its learning curve, the summary at the budget, and the settings compared on
/// it (reported before and after the other runs' rows).
struct MainRun {
    reacher: Reacher,
    curve: Vec<CurvePoint>,
    at_budget: Summary,
    before: Vec<Scenario>,
    after: Vec<Scenario>,
}

/// Trains the main reacher, evaluating it at the curve's checkpoints and at the budget.
fn main_run(p: &Plan<'_, '_>) -> Result<MainRun> {
    let (ideal, opts, trials, tests, seed) = (&p.ideal, p.opts, p.trials, p.tests, p.seed);
    let checkpoints: Vec<usize> = [0usize, 50, 100, 144, 288, 500, 1000, 2000, 5000]
        .into_iter()
        .filter(|&c| c <= trials)
        .chain([trials])
        .collect();
    let mut reacher = Reacher::new(ideal, p.config.clone())?;
    let mut curve = vec![CurvePoint {
        trials: 0,
        movements: 0,
        summary: evaluate(&reacher, ideal, &opts, tests, seed + 100),
    }];
    let mut at_budget = Summary::default();
    reacher.train(ideal, trials, seed + 1, |t, r| {
        p.ctx.progress.advance(1);
        if t == p.budget.min(trials) {
            at_budget = evaluate(r, ideal, &ReachOptions { moves: 12, ..opts }, tests, seed + 100);
        }
        if checkpoints.contains(&t) && curve.last().is_none_or(|c| c.trials != t) {
            curve.push(CurvePoint {
                trials: t,
                movements: r.movements(),
                summary: evaluate(r, ideal, &opts, tests, seed + 100),
            });
        }
    });
    let (settings, split) = main_settings(opts);
    let mut before: Vec<Scenario> = settings
        .into_par_iter()
        .map(|(group, setting, o)| scenario(group, setting, p.ev(&reacher, ideal, &o)))
        .collect();
    let after = before.split_off(split);
    Ok(MainRun { reacher, curve, at_budget, before, after })
}

/// The settings compared on the main run, and how many of them the report gives before the
/// other runs' rows.
fn main_settings(opts: ReachOptions) -> (Vec<(&'static str, String, ReachOptions)>, usize) {
    let imagine = |imagine: usize| {
        let o = ReachOptions { moves: 16, tolerance_px: 0.5, tolerance_deg: 0.2, imagine, ..opts };
        let label = if imagine == 0 {
            "no imagined corrections".to_string()
        } else {
            format!("{imagine} imagined corrections before each move")
        };
        ("imagine (stop within 0.5 px and 0.2°)", label, o)
    };
    let before = [
        ("output", "the winner's expansion θ_s + A_s(u − w_s) and A_s".into(), opts),
        (
            "output",
            "the neighbours' expansions and matrices blended, σ = 1".into(),
            ReachOptions { blend: Blend::Neighbours { sigma: 1.0 }, ..opts },
        ),
        ("corrective moves", "positioning and wrist together".into(), opts),
        (
            "corrective moves",
            "positioning and wrist alternating, as in training".into(),
            ReachOptions { together: false, ..opts },
        ),
    ];
    let after = [
        // The path through the cylinder.
        ("approach", "through the tucked posture".into(), opts),
        ("approach", "straight from home".into(), ReachOptions { tuck: 0.0, ..opts }),
        // Imagine: movements to reach 0.5 px and 0.2° with and without imagined corrections.
        imagine(0),
        imagine(3),
    ];
    let split = before.len();
    (before.into_iter().chain(after).collect(), split)
}

/// The budget of the goal: a run of exactly two trials per outer neuron (its schedules
/// annealed over those trials), reaching with 6 and with 12 corrective moves.
fn two_per_neuron(p: &Plan<'_, '_>) -> Result<Vec<Scenario>> {
    let mut rb = Reacher::new(&p.ideal, p.config.clone())?;
    let n = p.ctx.scale.pick(p.budget, p.budget.min(p.trials));
    rb.train(&p.ideal, n, p.seed + 1, |_, _| {});
    let settings: Vec<(usize, &str, Blend)> = [6usize, 12]
        .into_iter()
        .flat_map(|moves| {
            [("winner", Blend::Winner), ("blended, σ = 1", Blend::Neighbours { sigma: 1.0 })]
                .map(|(bl, blend)| (moves, bl, blend))
        })
        .collect();
    Ok(settings
        .into_par_iter()
        .map(|(moves, bl, blend)| {
            let summary = p.ev(&rb, &p.ideal, &ReachOptions { moves, blend, ..p.opts });
            scenario(BUDGET, format!("{moves} corrective moves, {bl}"), summary)
        })
        .collect())
}

/// The cameras compared: a label, the sensor, and σ per image coordinate (px; a uniform
/// rounding error of 1 px has σ = 1/√12).
fn sensors() -> [(&'static str, Sensor, f64); 3] {
    [
        ("ideal", Sensor::IDEAL, 0.0),
        ("σ = 0.1 px", Sensor { noise_px: 0.1, quantize: false }, 0.1),
        ("quantized to 1 px", Sensor { noise_px: 0.0, quantize: true }, 1.0 / 12f64.sqrt()),
    ]
}

/// The error floor each camera sets at the workspace centre, mm.
fn floors() -> Vec<(String, f64, f64)> {
    sensors()
        .iter()
        .map(|&(label, sensor, sigma)| {
            let scene = Scene::standard(sensor);
            (label.to_string(), sigma, 1e3 * scene.floor(&workspace_centre(&scene), sigma))
        })
        .collect()
}

/// The cameras: each trained and reaching under its own sensor.
fn cameras(p: &Plan<'_, '_>) -> Result<Vec<Scenario>> {
    sensors()
        .into_par_iter()
        .filter(|&(_, _, sigma)| sigma != 0.0)
        .map(|(label, sensor, _)| {
            let scene = Scene::standard(sensor);
            let mut r = Reacher::new(&scene, p.config.clone())?;
            r.train(&scene, p.trials, p.seed + 1, |_, _| {});
            Ok(scenario("cameras", label.to_string(), p.ev(&r, &scene, &p.opts)))
        })
        .collect()
}

/// Occlusion: short fingers whose markers the target often hides.
fn occlusion(p: &Plan<'_, '_>) -> Result<Vec<Scenario>> {
    let mut short = Scene::standard(Sensor::IDEAL);
    short.marker_reach = 0.02;
    let mut rs = Reacher::new(&short, p.config.clone())?;
    rs.train(&short, p.trials, p.seed + 1, |_, _| {});
    let group = "occlusion (markers 20 mm beyond the ends)";
    let (filled, stopped) = rayon::join(
        || p.ev(&rs, &short, &p.opts),
        || p.ev(&rs, &short, &ReachOptions { recover: false, ..p.opts }),
    );
    Ok(vec![
        scenario(group, "lost view filled by the forward map".into(), filled),
        scenario(group, "reach stops at a lost view".into(), stopped),
    ])
}

/// Where each outer neuron's positioning posture puts the jaws (the wrist at home).
fn lattice_points(reacher: &Reacher, ideal: &Scene) -> Result<Vec<[f64; 3]>> {
    let mut ws = Workspace::new(&ideal.arm.chain);
    let h = reacher.hierarchy();
    (0..h.outer().len())
        .map(|r| {
            let t = h.outer().theta(r);
            let q = [t[0], t[1], t[2], ideal.home[3], ideal.home[4]];
            let p = tool_position(&ideal.arm.chain, &mut ws, &q)?;
            Ok([p.x, p.y, p.z])
        })
        .collect()
}

/// Every run, side by side (each seeded on its own), gathered in the report's order.
fn run_all(ctx: &Context<'_>) -> Result<(VisuomotorResults, Reacher)> {
    let smoke = ctx.scale.pick(false, true);
    let seed = ctx.seed;
    let config =
        ReacherConfig { views: ctx.scale.pick(20_000, 2_000), seed, ..ReacherConfig::default() };
    let p = Plan {
        ctx,
        trials: ctx.scale.pick(5_000, 150),
        tests: ctx.scale.pick(200, 20),
        seed,
        budget: 2 * config.outer.iter().product::<usize>(),
        config,
        opts: ReachOptions::default(),
        ideal: Scene::standard(Sensor::IDEAL),
    };
    ctx.progress.stage("visuomotor: learning to reach", p.trials as u64);
    let views = ctx.scale.pick(10_000, 1_000);
    let ((main, budget_rows), ((camera_rows, occlusion_rows), (coarse_fine, redundant))) =
        rayon::join(
            || rayon::join(|| main_run(&p), || two_per_neuron(&p)),
            || {
                rayon::join(
                    || rayon::join(|| cameras(&p), || occlusion(&p)),
                    || {
                        rayon::join(
                            || coarse_fine(seed + 300, smoke),
                            || redundant_rows(seed + 400, p.trials, p.tests, views),
                        )
                    },
                )
            },
        );
    let main = main?;
    let scenarios: Vec<Scenario> = main
        .before
        .into_iter()
        .chain(budget_rows?)
        .chain(camera_rows?)
        .chain(occlusion_rows?)
        .chain(main.after)
        .collect();
    let (coarse_fine, (redundant, redundant_slot_distance)) = (coarse_fine?, redundant?);
    let h = main.reacher.hierarchy();
    let inner_weights = h.inner(h.outer().len() / 2).map().weights().to_vec();
    Ok((
        VisuomotorResults {
            outer: p.config.outer,
            inner: p.config.inner,
            trials: p.trials,
            corrections: p.config.corrections,
            workspace_m: p.ideal.workspace_size(),
            curve: main.curve,
            at_budget: main.at_budget,
            scenarios,
            floors: floors(),
            coarse_fine,
            lattice_points: lattice_points(&main.reacher, &p.ideal)?,
            inner_weights,
            redundant,
            redundant_slot_distance,
        },
        main.reacher,
    ))
}

/// The 7-DOF arm with two postures per neuron: reaches from a start posture drawn from
/// either family, under each choice rule, on the same targets.
fn redundant_rows(
    seed: u64,
    trials: usize,
    tests: usize,
    views: usize,
) -> Result<(Vec<RedundantRow>, f64)> {
    let scene = RedundantScene::standard();
    let mut m = MultiPosture::new(&scene, [5, 5, 4], views, seed)?;
    m.train(&scene, trials, 4, 0.05, ANCHOR, seed + 1);
    let mut ws = Workspace::new(&scene.arm.chain);
    let mut rows = Vec::new();
    for (label, choice) in [
        ("always the first posture", Choice::Slot(0)),
        ("always the second posture", Choice::Slot(1)),
        ("the least joint travel from the start", Choice::LeastTravel),
    ] {
        let mut rng = ChaCha8Rng::seed_from_u64(seed + 2);
        let (mut coarse, mut fin, mut travel, mut second, mut n) = (0.0, 0.0, 0.0, 0usize, 0usize);
        while n < tests {
            let p = scene.random_target(&mut rng);
            let from = scene.homes[rng.random_range(0..scene.homes.len())];
            let Some((r, _)) =
                m.reach(&scene, &mut ws, &p, &from, ReachOptions::default().moves, choice)
            else {
                continue;
            };
            coarse += r.coarse;
            fin += r.error;
            travel += r.travel;
            second += (r.slot == 1) as usize;
            n += 1;
        }
        let k = n.max(1) as f64;
        rows.push(RedundantRow {
            choice: label.into(),
            coarse_mm: 1e3 * coarse / k,
            final_mm: 1e3 * fin / k,
            travel: travel / k,
            second_share: second as f64 / k,
        });
    }
    Ok((rows, m.slot_distance()))
}

/// Whether a tail holds the mean up (the median below half the mean), said with its numbers.
fn tail_text(s: &Summary) -> String {
    if s.median_mm < 0.5 * s.final_mm {
        format!(
            " The mean is held up by a few reaches that end far off: the median is {:.2} mm \
                against a mean of {:.2} mm (90th percentile {:.2} mm).",
            s.median_mm, s.final_mm, s.p90_mm
        )
    } else {
        format!(
            " The errors are spread evenly: median {:.2} mm, mean {:.2} mm.",
            s.median_mm, s.final_mm
        )
    }
}

fn pct(mm: f64, ws_m: f64) -> f64 {
    100.0 * mm / (1e3 * ws_m)
}

/// The report.
/// The quantities the report's parts share: the workspace, the lattice sizes, the curve's
/// points at two trials per neuron and at the end.
struct View<'a> {
    r: &'a VisuomotorResults,
    ws: f64,
    outer_n: usize,
    inner_n: usize,
}

impl<'a> View<'a> {
    fn new(r: &'a VisuomotorResults) -> Self {
        View {
            r,
            ws: r.workspace_m,
            outer_n: r.outer.iter().product(),
            inner_n: r.inner.iter().product(),
        }
    }

    fn per_neuron(&self, t: usize) -> f64 {
        t as f64 / self.outer_n as f64
    }

    /// The last point of the curve within two trials per outer neuron.
    fn at_two(&self) -> Option<&'a CurvePoint> {
        self.r.curve.iter().rfind(|c| self.per_neuron(c.trials) <= 2.0)
    }

    fn meets(&self, c: &CurvePoint) -> bool {
        pct(c.summary.final_mm, self.ws) <= GOAL.0 && c.summary.final_deg <= GOAL.1
    }

    /// The run of only two trials per outer neuron, reached with the default (winner) at the
    /// stated move counts: a fixed setting, not the best of several on the test targets.
    fn two_trial(&self, moves: &str) -> Option<&'a Scenario> {
        self.r.scenarios.iter().find(|s| {
            s.group == BUDGET && s.setting.starts_with(moves) && s.setting.ends_with("winner")
        })
    }

    /// A scenario's summary by its group and setting (empty when it was not run).
    fn scenario(&self, group: &str, setting_prefix: &str) -> Summary {
        self.r
            .scenarios
            .iter()
            .find(|s| s.group.starts_with(group) && s.setting.starts_with(setting_prefix))
            .map(|s| s.summary.clone())
            .unwrap_or_default()
    }
}

/// The report: the learning run, the settings and Sayers' objections, the maps, and the
/// coarse-to-fine lookup — each part a function below.
pub fn report(r: &VisuomotorResults) -> Report {
    let v = View::new(r);
    let mut learning = vec![
        Block::Text(setup_text(&v)),
        Block::Table(curve_table(&v)),
        Block::Text(goal_text(&v)),
        Block::Table(per_move_table(&v)),
        Block::Figure(curve_figure(r)),
    ];
    if let Some(f) = per_move_figure(r) {
        learning.push(Block::Figure(f));
    }
    learning.push(Block::Table(anchors_table(&v)));
    learning.push(Block::Table(floor_table(&v)));
    let settings = vec![
        Block::Table(scenarios_table(r)),
        Block::Text(objections_text(&v)),
        Block::Table(redundant_table(r)),
        Block::Text(redundant_text(r)),
    ];
    let maps = vec![
        Block::Text(
            "Where each outer neuron's positioning posture θ_r puts the jaws (through the \
            true kinematics, the wrist at its home posture): the layer in the middle of the \
            lattice axis that runs along the line of sight, its lattice neighbours joined. Then \
            one inner map's neurons in the space of the two image angles."
                .into(),
        ),
        Block::Figure(lattice_figure(
            r,
            "lattice",
            "seen from above",
            2,
            (0, 1),
            ("x (m)", "y (m)"),
        )),
        Block::Figure(lattice_figure(
            r,
            "lattice_side",
            "seen from the side",
            1,
            (0, 2),
            ("x (m)", "z (m)"),
        )),
        Block::Figure(inner_figure(r)),
    ];
    let (c2f_table, c2f_timing) = coarse_fine_tables(&r.coarse_fine);
    let c2f = vec![
        Block::Table(c2f_table),
        Block::Text(coarse_fine_text(&r.coarse_fine)),
        Block::Table(c2f_timing),
    ];
    Report {
        name: NAME.into(),
        title: TITLE.into(),
        summary: "A hierarchy of local linear maps learns to reach and orient a gripper from two \
            cameras' views alone: the coarse move from the maps, corrective moves from the image \
            errors, every movement refining the Jacobians."
            .into(),
        sections: vec![
            Section { heading: "Learning to reach".into(), blocks: learning },
            Section { heading: "Settings and Sayers' objections".into(), blocks: settings },
            Section { heading: "The maps".into(), blocks: maps },
            Section { heading: "Coarse-to-fine lookup".into(), blocks: c2f },
        ],
        claims: claims(r),
        key_figure: None,
    }
}

/// The arm, the cameras, the lattices and the training, in a paragraph.
fn setup_text(v: &View<'_>) -> String {
    let (r, ws, outer_n, inner_n) = (v.r, v.ws, v.outer_n, v.inner_n);
    format!(
        "The built-in 5-DOF arm (base yaw, shoulder and elbow pitch, wrist pitch and roll; the \
            jaws' centre 0.15 m beyond the wrist axes) grasps cylinders of 25 mm radius and 100 mm \
            length by their ends, centres in a {:.3} m-diagonal box, axes up to 40° from vertical, \
            seen by two pinhole cameras (1000 px focal length, 1280 × 960 px; one beside the arm, \
            one in front). The learner sees the target's two end images and the gripper's three \
            fingertip markers in each camera — image positions and axis angles — and its own joint \
            commands: no model of the arm or the cameras. Outer lattice {}×{}×{} ({} neurons), an \
            inner {}×{} map per outer neuron ({} inner neurons in all); the input maps are ordered \
            from views of targets alone before the first movement. {} trials with {} corrective \
            moves each (alternating positioning and wrist, so each movement teaches one Jacobian); \
            test reaches make 6 corrective moves, positioning and wrist together.",
        ws,
        r.outer[0],
        r.outer[1],
        r.outer[2],
        outer_n,
        r.inner[0],
        r.inner[1],
        outer_n * inner_n,
        r.trials,
        r.corrections
    )
}

/// Whether the goal is met within two trials per neuron, then what more corrective moves and
/// a run of only those trials give.
fn goal_text(v: &View<'_>) -> String {
    let (r, ws) = (v.r, v.ws);
    let per_neuron = |t: usize| v.per_neuron(t);
    let meets = |c: &CurvePoint| v.meets(c);
    let at_two = v.at_two();
    let first_meeting = r.curve.iter().find(|c| c.trials > 0 && meets(c));
    let goal: String = match (at_two, first_meeting) {
        (Some(c), _) if meets(c) => format!(
            "The goal (≤ {} % and ≤ {}° within two trials per outer neuron) is met: after {} \
                trials ({:.2} per neuron) the mean errors are {:.3} % and {:.2}°.",
            GOAL.0,
            GOAL.1,
            c.trials,
            per_neuron(c.trials),
            pct(c.summary.final_mm, ws),
            c.summary.final_deg
        ),
        (Some(c), Some(m)) => format!(
            "The goal (≤ {} % and ≤ {}° within two trials per outer neuron) is not met: after {} \
                trials ({:.2} per neuron) the mean errors are {:.3} % and {:.2}° (median {:.3} %); \
                the mean first meets it after {} trials ({:.1} per neuron).{}",
            GOAL.0,
            GOAL.1,
            c.trials,
            per_neuron(c.trials),
            pct(c.summary.final_mm, ws),
            c.summary.final_deg,
            pct(c.summary.median_mm, ws),
            m.trials,
            per_neuron(m.trials),
            tail_text(&c.summary)
        ),
        (Some(c), None) => format!(
            "The goal (≤ {} % and ≤ {}° within two trials per outer neuron) is not met: after {} \
                trials ({:.2} per neuron) the mean errors are {:.3} % and {:.2}° (median {:.3} %), \
                and no point of the curve meets it.",
            GOAL.0,
            GOAL.1,
            c.trials,
            per_neuron(c.trials),
            pct(c.summary.final_mm, ws),
            c.summary.final_deg,
            pct(c.summary.median_mm, ws)
        ),
        _ => "No point of the learning curve is within two trials per neuron.".into(),
    };
    goal + &more_moves_text(v) + &budget_text(v)
}

/// What more corrective moves give at two trials per neuron.
fn more_moves_text(v: &View<'_>) -> String {
    let ws = v.ws;
    let ab = &v.r.at_budget;
    let first_move = ab
        .per_move_mm
        .iter()
        .zip(&ab.per_move_deg)
        .position(|(mm, deg)| pct(*mm, ws) <= GOAL.0 && *deg <= GOAL.1);
    match first_move {
        Some(k) => format!(
            " With more corrective moves it is: at two trials per neuron the mean errors fall \
                within both bounds after {k} corrective moves ({:.3} %, {:.2}°; table below).",
            pct(ab.per_move_mm[k], ws),
            ab.per_move_deg[k]
        ),
        None => format!(
            " Nor with more corrective moves: at two trials per neuron, after {} corrective moves \
                the mean errors are {:.3} % and {:.2}° (table below).",
            ab.per_move_mm.len().saturating_sub(1),
            pct(ab.per_move_mm.last().copied().unwrap_or(f64::NAN), ws),
            ab.per_move_deg.last().copied().unwrap_or(f64::NAN)
        ),
    }
}

/// What a run of only two trials per neuron reaches after 6 and 12 corrective moves.
fn budget_text(v: &View<'_>) -> String {
    let ws = v.ws;
    match (v.two_trial("6 "), v.two_trial("12 ")) {
        (Some(six), Some(twelve)) => {
            let ok = |m: &Summary| pct(m.final_mm, ws) <= GOAL.0 && m.final_deg <= GOAL.1;
            format!(
                " A run of only those trials (schedules annealed over them) ends at {:.3} % and \
                    {:.2}° after 6 corrective moves (goal {}) and {:.3} % and {:.2}° after 12 \
                    (goal {}).",
                pct(six.summary.final_mm, ws),
                six.summary.final_deg,
                if ok(&six.summary) { "met" } else { "not met" },
                pct(twelve.summary.final_mm, ws),
                twelve.summary.final_deg,
                if ok(&twelve.summary) { "met" } else { "not met" },
            )
        }
        _ => String::new(),
    }
}

/// Two trials per outer neuron: the mean errors after each corrective move.
fn per_move_table(v: &View<'_>) -> Table {
    let (r, ws, ab) = (v.r, v.ws, &v.r.at_budget);
    let budget_run = r
        .scenarios
        .iter()
        .find(|s| s.group == BUDGET && s.setting.starts_with("12 corrective moves, winner"));
    Table {
        name: "per_move_at_budget".into(),
        caption: "Two trials per outer neuron: mean errors after each corrective move (0 = the \
            coarse move), at that point of the learning run and for a run of only those trials"
            .into(),
        columns: [
            "move",
            "learning run (mm)",
            "(% of workspace)",
            "(°)",
            "two-trial run (mm)",
            "(% of workspace)",
            "(°)",
        ]
        .map(String::from)
        .to_vec(),
        rows: (0..ab.per_move_mm.len())
            .map(|k| {
                let other = budget_run.map(|b| {
                    (b.summary.per_move_mm.get(k).copied(), b.summary.per_move_deg.get(k).copied())
                });
                let num = |v: Option<f64>, d: usize| v.map_or(Cell::Empty, |x| Cell::Num(x, d));
                vec![
                    Cell::Int(k as i64),
                    Cell::Num(ab.per_move_mm[k], 3),
                    Cell::Num(pct(ab.per_move_mm[k], ws), 3),
                    Cell::Num(ab.per_move_deg[k], 3),
                    num(other.and_then(|o| o.0), 3),
                    num(other.and_then(|o| o.0).map(|v| pct(v, ws)), 3),
                    num(other.and_then(|o| o.1), 3),
                ]
            })
            .collect(),
    }
}

/// The learning curve's points.
fn curve_table(v: &View<'_>) -> Table {
    let (r, ws) = (v.r, v.ws);
    let per_neuron = |t: usize| v.per_neuron(t);
    Table {
        name: "learning_curve".into(),
        caption: format!(
            "Learning curve, ideal cameras: mean errors over {} fixed test targets \
            after the coarse move and after {} corrective moves",
            r.curve.first().map_or(0, |c| c.summary.reaches),
            ReachOptions::default().moves
        ),
        columns: [
            "trials",
            "trials per outer neuron",
            "movements per outer neuron",
            "coarse (mm)",
            "final (mm)",
            "final (% of workspace)",
            "median final (mm)",
            "90th percentile (mm)",
            "coarse (°)",
            "final (°)",
            "lost a view",
            "path touched cylinder",
        ]
        .map(String::from)
        .to_vec(),
        rows: r
            .curve
            .iter()
            .map(|c| {
                let s = &c.summary;
                vec![
                    Cell::Int(c.trials as i64),
                    Cell::Num(per_neuron(c.trials), 3),
                    Cell::Num(per_neuron(c.movements), 3),
                    Cell::Num(s.coarse_mm, 3),
                    Cell::Num(s.final_mm, 3),
                    Cell::Num(pct(s.final_mm, ws), 3),
                    Cell::Num(s.median_mm, 3),
                    Cell::Num(s.p90_mm, 3),
                    Cell::Num(s.coarse_deg, 3),
                    Cell::Num(s.final_deg, 3),
                    Cell::Num(s.hidden_share, 2),
                    Cell::Num(s.collided_share, 2),
                ]
            })
            .collect(),
    }
}

/// Ours beside the published numbers.
fn anchors_table(v: &View<'_>) -> Table {
    let ws = v.ws;
    let per_neuron = |t: usize| v.per_neuron(t);
    let (at_two, last) = (v.at_two(), v.r.curve.last());
    Table {
        name: "anchors".into(),
        caption: "Ours beside the published numbers".into(),
        columns: ["system", "position", "orientation", "trials"].map(String::from).to_vec(),
        rows: {
            let mut rows = vec![
                vec![
                    Cell::text("Martinez & Schulten (simulation)"),
                    Cell::text("0.3 % of the robot's size"),
                    Cell::text("3.8°"),
                    Cell::text("< 2 per neuron"),
                ],
                vec![
                    Cell::text("Martinetz & Schulten, PUMA 560, two cameras"),
                    Cell::text("≈ 1.3 mm (the cameras' resolution)"),
                    Cell::Empty,
                    Cell::Empty,
                ],
                vec![
                    Cell::text("Kuperstein (1988)"),
                    Cell::text("4 %"),
                    Cell::text("4°"),
                    Cell::Empty,
                ],
            ];
            for c in [at_two, last].into_iter().flatten() {
                rows.push(vec![
                    Cell::text(format!("ours, {} trials", c.trials)),
                    Cell::text(format!(
                        "{:.3} % ({:.2} mm; median {:.2} mm)",
                        pct(c.summary.final_mm, ws),
                        c.summary.final_mm,
                        c.summary.median_mm
                    )),
                    Cell::text(format!("{:.2}°", c.summary.final_deg)),
                    Cell::text(format!("{:.2} per neuron", per_neuron(c.trials))),
                ]);
            }
            rows
        },
    }
}

/// Martinez & Schulten's claims (as Sayers reviews them) for the front page: the position and
/// orientation errors after two trials per outer neuron, against theirs; each holds when it is
/// below the untrained start's.
pub fn claims(r: &VisuomotorResults) -> Vec<Claim> {
    const PAPER: &str = "Martinez & Schulten (in Sayers' review)";
    const SECTION: &str = "Learning to reach";
    let v = View::new(r);
    let Some(c) = v.at_two() else { return Vec::new() };
    let position = pct(c.summary.final_mm, v.ws);
    let per = v.per_neuron(c.trials);
    // What the claim states beyond its numbers: the reach is learnt (below the untrained
    // start's error).
    let start =
        r.curve.first().map_or((f64::NAN, f64::NAN), |s| (s.summary.final_mm, s.summary.final_deg));
    vec![
        Claim::stated(
            PAPER,
            "Reaching learns to 0.3 % of the robot's size within 2 trials per neuron",
            "0.3 %",
            format!("{position:.3} % after {per:.2} trials per neuron"),
            c.summary.final_mm < start.0,
            SECTION,
        )
        .with_numbers(0.3, position, Better::Lower),
        Claim::stated(
            PAPER,
            "… and the gripper's orientation to 3.8°",
            "3.8°",
            format!("{:.2}°", c.summary.final_deg),
            c.summary.final_deg < start.1,
            SECTION,
        )
        .with_numbers(3.8, c.summary.final_deg, Better::Lower),
    ]
}

/// The settings compared on the same test targets.
fn scenarios_table(r: &VisuomotorResults) -> Table {
    Table {
        name: "scenarios".into(),
        caption: format!("After {} trials: settings compared on the same test targets", r.trials),
        columns: [
            "comparison",
            "setting",
            "final (mm)",
            "median (mm)",
            "final (°)",
            "movements",
            "lost a view",
            "path touched cylinder",
        ]
        .map(String::from)
        .to_vec(),
        rows: r
            .scenarios
            .iter()
            .map(|s| {
                let m = &s.summary;
                vec![
                    Cell::text(&s.group),
                    Cell::text(&s.setting),
                    Cell::Num(m.final_mm, 3),
                    Cell::Num(m.median_mm, 3),
                    Cell::Num(m.final_deg, 3),
                    Cell::Num(m.movements, 3),
                    Cell::Num(m.hidden_share, 2),
                    Cell::Num(m.collided_share, 2),
                ]
            })
            .collect(),
    }
}

/// The error floor the cameras set.
fn floor_table(v: &View<'_>) -> Table {
    let (r, ws) = (v.r, v.ws);
    Table {
        name: "floor".into(),
        caption: "The error floor the cameras set at the workspace centre: σ · \
            sqrt(trace((JᵀJ)⁻¹)), J the two cameras' 4 × 3 projection Jacobian"
            .into(),
        columns: ["cameras", "σ per image coordinate (px)", "floor (mm)", "floor (% of workspace)"]
            .map(String::from)
            .to_vec(),
        rows: r
            .floors
            .iter()
            .map(|(l, s, f)| {
                vec![Cell::text(l), Cell::Num(*s, 3), Cell::Num(*f, 3), Cell::Num(pct(*f, ws), 3)]
            })
            .collect(),
    }
}

/// Sayers' objections (occlusion, the path, imagined corrections), measured.
fn objections_text(v: &View<'_>) -> String {
    let find = |group: &str, setting_prefix: &str| v.scenario(group, setting_prefix);
    let (tuck, direct) = (find("approach", "through"), find("approach", "straight"));
    let (rec, stop) = (find("occlusion", "lost view filled"), find("occlusion", "reach stops"));
    let (no_im, im) = (find("imagine", "no"), find("imagine", "3"));
    format!(
        "Sayers' objections, measured. Occlusion: with markers 20 mm beyond the target's ends, \
            {:.0} % of reaches lose a camera's view of the gripper behind the target (detected: \
            the camera reports the marker missing); filling the lost view from the forward map \
            ends at {:.2} mm mean against {:.2} mm when the reach stops at the lost view. The \
            path: {} ({:.1} % of paths touch the cylinder through the tucked posture against {:.1} \
            % straight from home). Imagine: stopping within 0.5 px and 0.2°, reaches take {:.2} \
            movements with imagined corrections against {:.2} without ({}).",
        100.0 * rec.hidden_share,
        rec.final_mm,
        stop.final_mm,
        if tuck.collided_share < direct.collided_share {
            "the tucked approach touches the cylinder less often"
        } else {
            "the \
            tucked approach does not touch the cylinder less often"
        },
        100.0 * tuck.collided_share,
        100.0 * direct.collided_share,
        im.movements,
        no_im.movements,
        if im.movements < no_im.movements {
            "imagining saves movements"
        } else {
            "imagining saves no movements"
        },
    )
}

/// The redundant arm's two postures per neuron.
fn redundant_table(r: &VisuomotorResults) -> Table {
    Table {
        name: "redundant".into(),
        caption: format!(
            "Redundant postures: the 7-DOF arm positioning its flange, a 5×5×4 map \
            keeping two postures per neuron, learned from trials anchored to two home postures \
            (upper-arm roll ±0.5 rad; anchor {ANCHOR}); a neuron's two postures end {:.2} rad \
            apart on average. Each test reach starts in one of the two home postures, drawn at \
            random",
            r.redundant_slot_distance
        ),
        columns: [
            "choice of posture",
            "coarse (mm)",
            "final (mm)",
            "joint travel (rad)",
            "second posture used",
        ]
        .map(String::from)
        .to_vec(),
        rows: r
            .redundant
            .iter()
            .map(|x| {
                vec![
                    Cell::text(&x.choice),
                    Cell::Num(x.coarse_mm, 3),
                    Cell::Num(x.final_mm, 3),
                    Cell::Num(x.travel, 3),
                    Cell::Num(x.second_share, 2),
                ]
            })
            .collect(),
    }
}

/// Whether choosing the nearer posture saves joint travel.
fn redundant_text(r: &VisuomotorResults) -> String {
    let fixed = r
        .redundant
        .iter()
        .filter(|x| x.choice.starts_with("always"))
        .map(|x| x.travel)
        .fold(f64::INFINITY, f64::min);
    let least = r
        .redundant
        .iter()
        .find(|x| x.choice.starts_with("the least"))
        .map_or(f64::NAN, |x| x.travel);
    format!(
        "Choosing, per reach, the posture nearest the arm's current one {} joint travel: {:.3} \
                rad against {:.3} rad for the better fixed posture ({:+.1} %).",
        if least < fixed { "saves" } else { "does not save" },
        least,
        fixed,
        100.0 * (least / fixed - 1.0)
    )
}

/// The coarse-to-fine lookup against the full search, and its timing.
fn coarse_fine_tables(cf: &CoarseFine) -> (Table, Table) {
    let c2f_table = Table {
        name: "coarse_to_fine".into(),
        caption: format!(
            "Coarse-to-fine lookup (§4.2.3): a {0} × {0} map selects a subsection of \
            a {1} × {1} map (2-D uniform data)",
            cf.coarse_side, cf.fine_side
        ),
        columns: ["quantity", "full search / trained whole", "coarse-to-fine / trained piecewise"]
            .map(String::from)
            .to_vec(),
        rows: vec![
            vec![
                Cell::text("neurons evaluated per query"),
                Cell::Int(cf.full_evaluated as i64),
                Cell::Num(cf.c2f_evaluated, 4),
            ],
            vec![
                Cell::text("share of queries with the same winner"),
                Cell::Num(1.0, 3),
                Cell::Num(cf.agree, 4),
            ],
            vec![
                Cell::text("quantization error of the winners"),
                Cell::Num(cf.qe_full, 4),
                Cell::Num(cf.qe_c2f, 4),
            ],
            vec![
                Cell::text("topographic error of the large map"),
                Cell::Num(cf.te_whole, 3),
                Cell::Num(cf.te_piecewise, 3),
            ],
            vec![
                Cell::text("quantization error of the large map"),
                Cell::Num(cf.qe_whole, 4),
                Cell::Num(cf.qe_piecewise, 4),
            ],
        ],
    };
    let c2f_timing = Table {
        name: "coarse_to_fine_timing".into(),
        caption: "Wall time of the winner search on this machine (single thread)".into(),
        columns: ["search", "ns per query"].map(String::from).to_vec(),
        rows: vec![
            vec![
                Cell::text(format!("full, {} neurons", cf.full_evaluated)),
                Cell::Num(cf.wall_full_ns, 3),
            ],
            vec![Cell::text("coarse-to-fine"), Cell::Num(cf.wall_c2f_ns, 3)],
        ],
    };
    (c2f_table, c2f_timing)
}

/// What the coarse-to-fine lookup saves and costs.
fn coarse_fine_text(cf: &CoarseFine) -> String {
    format!(
        "The coarse-to-fine search evaluates {:.0} neurons instead of {} ({:.1} % of the cost) and \
            finds the full search's winner on {:.1} % of queries, adding {:.2} % to the \
            quantization error. Trained piecewise through overlapping subsections from the coarse \
            map's interpolation, the large map {} (topographic error {:.3}, against {:.3} trained \
            whole; ordered here means at most {ORDERED}).",
        cf.c2f_evaluated,
        cf.full_evaluated,
        100.0 * cf.c2f_evaluated / cf.full_evaluated as f64,
        100.0 * cf.agree,
        100.0 * (cf.qe_c2f / cf.qe_full - 1.0),
        if cf.te_piecewise <= ORDERED { "stays ordered" } else { "does not stay ordered" },
        cf.te_piecewise,
        cf.te_whole
    )
}

/// Mean position error over trials.
fn curve_figure(r: &VisuomotorResults) -> Figure {
    Figure {
        name: "learning_curve".into(),
        caption:
            "Mean position error over trials: after the coarse move and after the corrective moves"
                .into(),
        x_label: "trials".into(),
        y_label: "mean position error (mm)".into(),
        log_y: true,
        series: vec![
            Series::line(
                "after the coarse move",
                r.curve.iter().map(|c| (c.trials as f64, c.summary.coarse_mm)).collect(),
            ),
            Series::line(
                "after the corrective moves",
                r.curve.iter().map(|c| (c.trials as f64, c.summary.final_mm)).collect(),
            ),
            Series {
                label: "median after the corrective moves".into(),
                style: Style::Dashed,
                points: r.curve.iter().map(|c| (c.trials as f64, c.summary.median_mm)).collect(),
            },
        ],
        ..Figure::default()
    }
}

/// After the last trials: the error after each move.
fn per_move_figure(r: &VisuomotorResults) -> Option<Figure> {
    r.curve.last().map(|c| Figure {
        name: "per_move".into(),
        caption: format!(
            "After {} trials: mean position error after each move (0 = coarse)",
            c.trials
        ),
        x_label: "move".into(),
        y_label: "mean position error (mm)".into(),
        log_y: true,
        series: vec![Series::line(
            "position",
            c.summary.per_move_mm.iter().enumerate().map(|(k, v)| (k as f64, *v)).collect(),
        )],
        ..Figure::default()
    })
}

/// One layer of the outer lattice seen along a world axis.
fn lattice_figure(
    r: &VisuomotorResults,
    name: &str,
    view: &str,
    along: usize,
    plot: (usize, usize),
    labels: (&str, &str),
) -> Figure {
    Figure {
        name: name.into(),
        caption: format!(
            "The {}×{}×{} outer lattice {view} (middle layer): the jaws at each neuron's posture",
            r.outer[0], r.outer[1], r.outer[2]
        ),
        x_label: labels.0.into(),
        y_label: labels.1.into(),
        equal_axes: true,
        series: lattice_lines(&r.lattice_points, r.outer, along, plot),
        ..Figure::default()
    }
}

/// One inner map's neurons in the space of the two image angles.
fn inner_figure(r: &VisuomotorResults) -> Figure {
    Figure {
        name: "inner_map".into(),
        caption: format!(
            "One {}×{} inner map: its neurons' image angles (camera 1 against camera 2)",
            r.inner[0], r.inner[1]
        ),
        x_label: "camera 1 angle (rad)".into(),
        y_label: "camera 2 angle (rad)".into(),
        series: inner_lines(&r.inner_weights, r.inner),
        ..Figure::default()
    }
}

/// The mesh of one layer of a 3-D lattice seen along world axis `along` (0 x, 1 y, 2 z), in
/// world coordinates `plot`: the layer is the middle one across the lattice axis whose steps
/// move most along `along` (so the layers seen edge-on do not pile up), its neighbours joined.
fn lattice_lines(
    points: &[[f64; 3]],
    dims: [usize; 3],
    along: usize,
    plot: (usize, usize),
) -> Vec<Series> {
    let idx = |c: [usize; 3]| (c[0] * dims[1] + c[1]) * dims[2] + c[2];
    // Mean move along `along` per step of each lattice axis.
    let spread = |ax: usize| {
        let (mut s, mut n) = (0.0, 0usize);
        for i in 0..points.len() {
            let c = [i / (dims[1] * dims[2]), (i / dims[2]) % dims[1], i % dims[2]];
            if c[ax] + 1 < dims[ax] {
                let mut d = c;
                d[ax] += 1;
                s += (points[idx(d)][along] - points[i][along]).abs();
                n += 1;
            }
        }
        if n == 0 {
            0.0
        } else {
            s / n as f64
        }
    };
    let drop = (0..3).max_by(|&a, &b| spread(a).total_cmp(&spread(b))).unwrap_or(2);
    let (u, v) = match drop {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    };
    let mid = dims[drop] / 2;
    let mut out = Vec::new();
    for (line, step) in [(u, v), (v, u)] {
        for k in 0..dims[line] {
            let pts = (0..dims[step])
                .map(|j| {
                    let mut c = [0; 3];
                    c[drop] = mid;
                    c[line] = k;
                    c[step] = j;
                    let p = points[idx(c)];
                    (p[plot.0], p[plot.1])
                })
                .collect();
            out.push(Series { label: String::new(), style: Style::Mesh, points: pts });
        }
    }
    out
}

fn inner_lines(w: &[f64], dims: [usize; 2]) -> Vec<Series> {
    let at = |a: usize, b: usize| {
        let i = a * dims[1] + b;
        (w[2 * i], w[2 * i + 1])
    };
    let mut out: Vec<Series> = (0..dims[0])
        .map(|a| Series {
            label: String::new(),
            style: Style::Mesh,
            points: (0..dims[1]).map(|b| at(a, b)).collect(),
        })
        .collect();
    out.extend((0..dims[1]).map(|b| Series {
        label: String::new(),
        style: Style::Mesh,
        points: (0..dims[0]).map(|a| at(a, b)).collect(),
    }));
    out
}

/// Registry entry point; also writes the trained reacher as `reacher.json` for
/// `neuromotor reach`.
pub fn outcome(ctx: &Context<'_>) -> Result<Outcome> {
    let (r, reacher) = run_all(ctx)?;
    let artifacts = vec![("reacher.json".to_string(), reacher.to_json()?)];
    Ok(Outcome { report: report(&r), results: serde_json::to_value(&r)?, artifacts })
}
