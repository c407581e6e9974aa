//! `sayers`: Sayers' Figs. 3.2–3.4 (a map learning the unit square under three gain
//! schedules), Fig. 5.3 (the motion map of a unit 2-link arm), Fig. 5.4 (a prior-knowledge
//! start), Figs. 5.5–5.6 (plasticity), and path planning on the motion map around obstacles,
//! measured over 100 random problems against a fine joint-space grid search.

pub mod lattices;
pub mod two_arms;

use std::time::Instant;

use neuromotor_robot::models;
use neuromotor_som::motion::{self, MotionSampler};
use neuromotor_som::plan::{grid_optimum, plan, ArmGeometry, Obstacle, PlanConfig, Search};
use neuromotor_som::{
    metrics, Connectivity, Init, Lattice, Neighbourhood, Schedule, Som, SomError, TrainSchedule,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::context::{Context, Outcome};
use crate::report::{Block, Cell, Claim, Figure, Report, Section, Series, Style, Table};
use crate::Result;

/// Registry name.
pub const NAME: &str = "sayers";
/// Registry title.
pub const TITLE: &str = "Sayers, Figs. 3.2–3.4 and 5.3–5.6: Kohonen maps, the motion map of a \
    2-link arm, path planning";

/// Side of the unit-square map (Figs. 3.x).
pub const SQUARE_MAP: usize = 10;
/// Side of the motion map (Figs. 5.x).
pub const MOTION_MAP: usize = 20;
/// Trials of the motion map.
pub const MOTION_TRIALS: usize = 60_000;

pub(crate) fn som_err(e: SomError) -> crate::ExperimentError {
    crate::ExperimentError::Som(e)
}

/// Quality over training: (trial, quantization error, topographic error).
pub type Curve = Vec<(usize, f64, f64)>;

/// A map's weights at one moment.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Snapshot {
    /// Trials done.
    pub trial: usize,
    /// Weights (neurons × dim).
    pub weights: Vec<f64>,
}

/// One training run with snapshots and a quality curve.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct MapRun {
    /// What it is.
    pub label: String,
    /// Snapshots.
    pub snapshots: Vec<Snapshot>,
    /// Quality over training, on a fixed test set.
    pub curve: Curve,
}

/// Path planning over random problems.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct PlanningStats {
    /// Problems posed.
    pub problems: usize,
    /// Problems the grid search proves solvable.
    pub solvable: usize,
    /// Solved by the map planner (wavefront).
    pub solved: usize,
    /// Of those, collision-free by the exact check.
    pub collision_free: usize,
    /// Path length / grid optimum, per solved problem (wavefront).
    pub length_ratios: Vec<f64>,
    /// Same for the shortest-path search on the map.
    pub length_ratios_shortest: Vec<f64>,
    /// Solved by the shortest-path search.
    pub solved_shortest: usize,
    /// Collision-free among those.
    pub collision_free_shortest: usize,
    /// Mean planning time, ms (wavefront).
    pub mean_plan_ms: f64,
    /// Failure messages (wavefront), counted.
    pub failures: Vec<(String, usize)>,
    /// Summed turning of each solved path (wavefront), rad.
    #[serde(default)]
    pub turning: Vec<f64>,
    /// The same for the shortest-path search.
    #[serde(default)]
    pub turning_shortest: Vec<f64>,
}

/// Everything measured.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SayersResults {
    /// Figs. 3.2, 3.3, 3.4.
    pub square: Vec<MapRun>,
    /// Fig. 5.3 (random start) and Fig. 5.4 (prior-knowledge start).
    pub motion: Vec<MapRun>,
    /// Trials each start needed to reach within 5 % of the random start's final quantization error.
    pub trials_to_quality: Vec<(String, Option<usize>)>,
    /// Figs. 5.5 and 5.6.
    pub plasticity: Vec<MapRun>,
    /// Share of the motion map's neurons whose tip lies in y > 0, before and after Fig. 5.5's training.
    pub upper_half_share: (f64, f64),
    /// Mean joint-space distance of neurons to the line θ1 = θ2 (0 < θ1 < π/3), before and after Fig. 5.6.
    pub line_density: (usize, usize),
    /// Planning.
    pub planning: PlanningStats,
    /// An example plan for the figure: obstacles, waypoints, disabled neurons.
    pub example: Example,
    /// Kohonen's two-arm map (§3.3).
    #[serde(default)]
    pub two_arms: two_arms::TwoArms,
    /// The torus, the hexagonal lattice and doubled edge gain (§5.2, §5.3.2).
    #[serde(default)]
    pub lattices: lattices::Lattices,
    /// Planning on the same problems on the toroidal and the hexagonal map.
    #[serde(default)]
    pub planning_lattices: Vec<(String, PlanningStats)>,
}

pub(crate) fn quality(som: &Som, test: &[f64], t: usize) -> (usize, f64, f64) {
    (
        t,
        metrics::quantization_error(som, test),
        metrics::topographic_error(som, test, Connectivity::Eight),
    )
}

/// The unit-square runs; `k` divides every trial count (1 for the report).
fn square_runs(seed: u64, k: usize) -> Result<Vec<MapRun>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let test: Vec<f64> = (0..4000).map(|_| rng.random_range(0.0..1.0)).collect();
    let schedules = [
        ("Fig. 3.2: gain 0.01", Schedule::Constant(0.01)),
        ("Fig. 3.3: gain 0.1", Schedule::Constant(0.1)),
        (
            "Fig. 3.4: gain 0.1, then 0.01 from trial 20,000",
            Schedule::Stepped(vec![(0, 0.1), (20_000 / k, 0.01)]),
        ),
    ];
    let total = 40_000 / k;
    let mut out = Vec::new();
    for (label, gain) in schedules {
        let mut som = Som::new(
            Lattice::grid(SQUARE_MAP, SQUARE_MAP).map_err(som_err)?,
            2,
            &Init::Random { low: 0.0, high: 0.05 },
            None,
            seed,
        )
        .map_err(som_err)?;
        let sched = TrainSchedule { gain, neighbourhood: Neighbourhood::square(3, 1) };
        let mut r = ChaCha8Rng::seed_from_u64(seed + 1);
        let mut snapshots = Vec::new();
        let mut curve = vec![quality(&som, &test, 0)];
        for t in 0..total {
            let x = [r.random_range(0.0..1.0), r.random_range(0.0..1.0)];
            som.step(&x, t, total, &sched);
            if (t + 1) % (10_000 / k) == 0 {
                snapshots.push(Snapshot { trial: t + 1, weights: som.weights().to_vec() });
            }
            if (t + 1) % (1000 / k) == 0 {
                curve.push(quality(&som, &test, t + 1));
            }
        }
        out.push(MapRun { label: label.into(), snapshots, curve });
    }
    Ok(out)
}

/// Trains the Fig. 5.3 motion map (random start) or the Fig. 5.4 one (prior knowledge: joint
/// weights on an even grid over the joint limits, frozen for the first half).
pub fn motion_map(seed: u64, prior: bool, snaps: &[usize], test: &[f64]) -> Result<(Som, MapRun)> {
    motion_map_of(seed, prior, snaps, test, MOTION_TRIALS)
}

fn motion_map_of(
    seed: u64,
    prior: bool,
    snaps: &[usize],
    test: &[f64],
    trials: usize,
) -> Result<(Som, MapRun)> {
    let arm = models::sayers();
    let mut sampler = MotionSampler::new(&arm.chain).map_err(som_err)?;
    let start = if prior { motion::Start::Prior } else { motion::Start::Random };
    let mut snapshots = Vec::new();
    let mut curve = Vec::new();
    let size = (MOTION_MAP, MOTION_MAP);
    let every = (trials / 60).max(1);
    let som = motion::train(&mut sampler, size, trials, start, seed, |done, som| {
        if snaps.contains(&done) {
            snapshots.push(Snapshot { trial: done, weights: som.weights().to_vec() });
        }
        if done % every == 0 {
            curve.push(quality(som, test, done));
        }
    })
    .map_err(som_err)?;
    let label = if prior {
        "Fig. 5.4: prior-knowledge start (joint weights on a grid, frozen to 30,000)"
    } else {
        "Fig. 5.3: random start"
    };
    Ok((som, MapRun { label: label.into(), snapshots, curve }))
}

/// Figs. 5.5 and 5.6; `k` divides the trial counts (1 for the report).
fn plasticity(base: &Som, seed: u64, test: &[f64], k: usize) -> Result<Plasticity> {
    let arm = models::sayers();
    let mut sampler = MotionSampler::new(&arm.chain).map_err(som_err)?;
    let upper = |som: &Som| {
        (0..som.len()).filter(|&i| som.weight(i)[3] > 0.0).count() as f64 / som.len() as f64
    };
    let near_line = |som: &Som| {
        (0..som.len())
            .filter(|&i| {
                let w = som.weight(i);
                (w[0] - w[1]).abs() < 0.1 && w[0] > 0.0 && w[0] < std::f64::consts::FRAC_PI_3
            })
            .count()
    };
    // Fig. 5.5: motion restricted to y > 0, gain 0.005, 3 × 3, 400,000 trials.
    let mut a = base.clone();
    let sched = TrainSchedule {
        gain: Schedule::Constant(0.005),
        neighbourhood: Neighbourhood::fixed_square(1),
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 55);
    let trials = 400_000 / k;
    let mut curve = vec![quality(&a, test, 0)];
    for t in 0..trials {
        let x = loop {
            let x = sampler.sample(&mut rng);
            if x[3] > 0.0 {
                break x;
            }
        };
        a.step(&x, t, trials, &sched);
        if (t + 1) % (20_000 / k) == 0 {
            curve.push(quality(&a, test, t + 1));
        }
    }
    let run55 = MapRun {
        label: "Fig. 5.5: continued with motion restricted to y > 0 (gain 0.005, 3 × 3, 400,000 \
            trials)"
            .into(),
        snapshots: vec![
            Snapshot { trial: 0, weights: base.weights().to_vec() },
            Snapshot { trial: trials, weights: a.weights().to_vec() },
        ],
        curve,
    };
    // Fig. 5.6: every tenth sample on θ1 = θ2, 0 < θ1 < π/3; gain 0.002, 3 × 3, 20,000 trials.
    let mut b = base.clone();
    let sched = TrainSchedule {
        gain: Schedule::Constant(0.002),
        neighbourhood: Neighbourhood::fixed_square(1),
    };
    let trials = 20_000 / k;
    let mut curve = vec![quality(&b, test, 0)];
    for t in 0..trials {
        let x = if t % 10 == 9 {
            let th = rng.random_range(0.0..std::f64::consts::FRAC_PI_3);
            sampler.input([th, th])
        } else {
            sampler.sample(&mut rng)
        };
        b.step(&x, t, trials, &sched);
        if (t + 1) % (1000 / k) == 0 {
            curve.push(quality(&b, test, t + 1));
        }
    }
    let run56 = MapRun {
        label: "Fig. 5.6: every tenth sample on θ1 = θ2, 0 < θ1 < π/3 (gain 0.002, 3 × 3, 20,000 \
            trials)"
            .into(),
        snapshots: vec![
            Snapshot { trial: 0, weights: base.weights().to_vec() },
            Snapshot { trial: trials, weights: b.weights().to_vec() },
        ],
        curve,
    };
    Ok((vec![run55, run56], (upper(base), upper(&a)), (near_line(base), near_line(&b))))
}

fn random_obstacle(rng: &mut ChaCha8Rng) -> Obstacle {
    let (r, a) = (rng.random_range(0.6..1.8), rng.random_range(-1.4..1.6));
    let c = [r * f64::cos(a), r * f64::sin(a)];
    if rng.random_bool(0.5) {
        Obstacle::Circle { center: c, radius: rng.random_range(0.08..0.25) }
    } else {
        let (w, h) = (rng.random_range(0.1..0.4), rng.random_range(0.1..0.4));
        Obstacle::Box {
            min: [c[0] - w / 2.0, c[1] - h / 2.0],
            max: [c[0] + w / 2.0, c[1] + h / 2.0],
        }
    }
}

/// An example plan: obstacles, joint-space waypoints, disabled neurons.
pub type Example = Option<(Vec<Obstacle>, Vec<[f64; 2]>, Vec<bool>)>;

/// Plasticity runs, the upper-half share before/after, and the line density before/after.
type Plasticity = (Vec<MapRun>, (f64, f64), (usize, usize));

/// Summed turning of a joint-space path: the angle between each pair of consecutive segments,
/// summed over the interior waypoints, rad (a straight path: 0).
pub fn turning(w: &[[f64; 2]]) -> f64 {
    w.windows(3)
        .map(|p| {
            let (a, b) =
                ([p[1][0] - p[0][0], p[1][1] - p[0][1]], [p[2][0] - p[1][0], p[2][1] - p[1][1]]);
            let (na, nb) = (a[0].hypot(a[1]), b[0].hypot(b[1]));
            if na < 1e-12 || nb < 1e-12 {
                return 0.0;
            }
            ((a[0] * b[0] + a[1] * b[1]) / (na * nb)).clamp(-1.0, 1.0).acos()
        })
        .sum()
}

fn empty_stats(problems: usize) -> PlanningStats {
    PlanningStats {
        problems,
        solvable: 0,
        solved: 0,
        collision_free: 0,
        length_ratios: vec![],
        length_ratios_shortest: vec![],
        solved_shortest: 0,
        collision_free_shortest: 0,
        mean_plan_ms: 0.0,
        failures: vec![],
        turning: vec![],
        turning_shortest: vec![],
    }
}

/// One problem on one map: both searches, into `st`; the wavefront plan if it succeeded.
fn plan_on(
    map: &Som,
    chain: &neuromotor_robot::Chain,
    (from, to): ([f64; 2], [f64; 2]),
    obstacles: &[Obstacle],
    optimum: Option<f64>,
    st: &mut PlanningStats,
) -> Result<(Option<neuromotor_som::plan::Plan>, f64)> {
    let t0 = Instant::now();
    let res = plan(map, chain, from, to, obstacles, &PlanConfig::default());
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    let mut kept = None;
    match res {
        Ok(p) => {
            st.solved += 1;
            if p.collision_free {
                st.collision_free += 1;
            }
            if let Some(o) = optimum {
                st.length_ratios.push(p.length / o.max(1e-9));
            }
            st.turning.push(turning(&p.waypoints));
            kept = Some(p);
        }
        Err(SomError::Plan(why)) => match st.failures.iter_mut().find(|f| f.0 == why.to_string()) {
            Some(f) => f.1 += 1,
            None => st.failures.push((why.to_string(), 1)),
        },
        Err(e) => return Err(som_err(e)),
    }
    let cfg = PlanConfig { search: Search::ShortestPath, ..PlanConfig::default() };
    if let Ok(p) = plan(map, chain, from, to, obstacles, &cfg) {
        st.solved_shortest += 1;
        if p.collision_free {
            st.collision_free_shortest += 1;
        }
        if let Some(o) = optimum {
            st.length_ratios_shortest.push(p.length / o.max(1e-9));
        }
        st.turning_shortest.push(turning(&p.waypoints));
    }
    Ok((kept, ms))
}

/// The same random problems planned on each of `maps` (the grid optimum found once per
/// problem); the example plan is the first map's.
fn planning(maps: &[&Som], seed: u64, problems: usize) -> Result<(Vec<PlanningStats>, Example)> {
    let arm = models::sayers();
    let sampler = MotionSampler::new(&arm.chain).map_err(som_err)?;
    let mut geo = ArmGeometry::new(&arm.chain);
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 99);
    let mut stats: Vec<PlanningStats> = maps.iter().map(|_| empty_stats(problems)).collect();
    let mut example = None;
    let mut total_ms = vec![0.0; maps.len()];
    let mut posed = 0;
    while posed < problems {
        let k = rng.random_range(1..=3);
        let obstacles: Vec<Obstacle> = (0..k).map(|_| random_obstacle(&mut rng)).collect();
        let from = sampler.random_posture(&mut rng);
        let goal_q = sampler.random_posture(&mut rng);
        let to = *geo.points(&goal_q).last().expect("tip");
        // Pose only problems whose start and goal are themselves clear.
        if geo.clearance(&from, &obstacles) <= 0.0 || geo.clearance(&goal_q, &obstacles) <= 0.0 {
            continue;
        }
        posed += 1;
        let optimum = grid_optimum(&arm.chain, from, to, &obstacles, 241);
        for (m, map) in maps.iter().enumerate() {
            let st = &mut stats[m];
            if optimum.is_some() {
                st.solvable += 1;
            }
            let (p, ms) = plan_on(map, &arm.chain, (from, to), &obstacles, optimum, st)?;
            total_ms[m] += ms;
            if let Some(p) = p {
                if m == 0 && example.is_none() && p.neurons.len() > 8 {
                    example = Some((obstacles.clone(), p.waypoints.clone(), p.disabled.clone()));
                }
            }
        }
    }
    for (st, ms) in stats.iter_mut().zip(total_ms) {
        st.mean_plan_ms = ms / problems as f64;
    }
    Ok((stats, example))
}

/// Runs the experiment.
pub fn run(ctx: &Context<'_>) -> Result<SayersResults> {
    ctx.progress.stage("sayers: maps and planning", 8);
    // Smoke scale: every trial count divided by 20, five planning problems.
    let k = ctx.scale.pick(1, 20);
    let square = square_runs(ctx.seed, k)?;
    ctx.progress.advance(1);
    let arm = models::sayers();
    let mut sampler = MotionSampler::new(&arm.chain).map_err(som_err)?;
    let mut trng = ChaCha8Rng::seed_from_u64(ctx.seed + 3);
    let test: Vec<f64> = (0..4000).flat_map(|_| sampler.sample(&mut trng)).collect();
    let snaps = [200 / k, 20_000 / k, 40_000 / k, 60_000 / k];
    let (base, run53) = motion_map_of(ctx.seed, false, &snaps, &test, MOTION_TRIALS / k)?;
    ctx.progress.advance(1);
    let (_, run54) = motion_map_of(ctx.seed, true, &snaps, &test, MOTION_TRIALS / k)?;
    ctx.progress.advance(1);
    let final_qe = run53.curve.last().map_or(f64::NAN, |c| c.1);
    let reach = |r: &MapRun| r.curve.iter().find(|c| c.1 <= 1.05 * final_qe).map(|c| c.0);
    let trials_to_quality =
        vec![(run53.label.clone(), reach(&run53)), (run54.label.clone(), reach(&run54))];
    let (plasticity, upper_half_share, line_density) = plasticity(&base, ctx.seed, &test, k)?;
    ctx.progress.advance(1);
    // The torus, the hexagonal lattice, doubled edge gain.
    let (torus, torus_map, hex, hex_map) =
        lattices::other_lattices(ctx.seed, MOTION_TRIALS / k, &test)?;
    let radius = lattices::coverage_radius(sampler.limits());
    let scratch = Som::new(
        Lattice::grid(MOTION_MAP, MOTION_MAP).map_err(som_err)?,
        4,
        &Init::Random { low: -0.05, high: 0.05 },
        None,
        ctx.seed,
    )
    .map_err(som_err)?;
    let edge = lattices::edge_runs(&scratch, &base, ctx.seed, MOTION_TRIALS / k, &test)?;
    let lattices = lattices::Lattices {
        sheet_coverage: lattices::coverage(&base, &test, 2.0 * radius),
        sheet_coverage_strict: lattices::coverage(&base, &test, radius),
        torus: torus_map,
        hexagonal: hex_map,
        edge,
        radius,
    };
    ctx.progress.advance(1);
    let (mut stats, example) = planning(&[&base, &torus, &hex], ctx.seed, 100 / k)?;
    let planning = stats.remove(0);
    let planning_lattices =
        vec![("torus".to_string(), stats.remove(0)), ("hexagonal".to_string(), stats.remove(0))];
    ctx.progress.advance(2);
    let two_arms = two_arms::two_arms(ctx.seed, 20_000 / k, 2000 / k)?;
    ctx.progress.advance(1);
    Ok(SayersResults {
        square,
        motion: vec![run53, run54],
        trials_to_quality,
        plasticity,
        upper_half_share,
        line_density,
        planning,
        example,
        two_arms,
        lattices,
        planning_lattices,
    })
}

/// A mesh figure of components `(a, b)` of a map's weights on a rows × cols lattice.
pub(crate) fn mesh(
    name: &str,
    caption: &str,
    w: &[f64],
    dim: usize,
    side: usize,
    (a, b): (usize, usize),
    labels: (&str, &str),
) -> Figure {
    let at = |r: usize, c: usize| {
        let i = r * side + c;
        (w[i * dim + a], w[i * dim + b])
    };
    let mut series = Vec::new();
    for r in 0..side {
        series.push(Series {
            label: String::new(),
            style: Style::Mesh,
            points: (0..side).map(|c| at(r, c)).collect(),
        });
    }
    for c in 0..side {
        series.push(Series {
            label: String::new(),
            style: Style::Mesh,
            points: (0..side).map(|r| at(r, c)).collect(),
        });
    }
    Figure {
        name: name.into(),
        caption: caption.into(),
        x_label: labels.0.into(),
        y_label: labels.1.into(),
        equal_axes: true,
        series,
        ..Figure::default()
    }
}

fn curve_figs(name: &str, runs: &[MapRun]) -> Vec<Block> {
    let qe = Figure {
        name: format!("{name}_qe"),
        caption: "Quantization error over training (fixed test set)".into(),
        x_label: "trial".into(),
        y_label: "quantization error".into(),
        series: runs
            .iter()
            .map(|r| Series::line(&r.label, r.curve.iter().map(|c| (c.0 as f64, c.1)).collect()))
            .collect(),
        ..Figure::default()
    };
    let te = Figure {
        name: format!("{name}_te"),
        caption: "Topographic error over training (8-neighbour)".into(),
        x_label: "trial".into(),
        y_label: "topographic error".into(),
        series: runs
            .iter()
            .map(|r| Series::line(&r.label, r.curve.iter().map(|c| (c.0 as f64, c.2)).collect()))
            .collect(),
        ..Figure::default()
    };
    vec![Block::Figure(qe), Block::Figure(te)]
}

fn final_table(name: &str, runs: &[MapRun]) -> Table {
    Table {
        name: name.into(),
        caption: "Final quality".into(),
        columns: vec![
            "run".into(),
            "trials".into(),
            "quantization error".into(),
            "topographic error".into(),
        ],
        rows: runs
            .iter()
            .map(|r| {
                let c = r.curve.last().copied().unwrap_or((0, f64::NAN, f64::NAN));
                vec![
                    Cell::text(&r.label),
                    Cell::Int(c.0 as i64),
                    Cell::Num(c.1, 3),
                    Cell::Num(c.2, 3),
                ]
            })
            .collect(),
    }
}

/// Turns the results into a report.
pub fn report(r: &SayersResults) -> Report {
    Report {
        name: NAME.into(),
        title: TITLE.into(),
        summary: "Kohonen maps as Sayers describes them, his Figs. 3.2–3.4 and 5.3–5.6 reproduced with the stated gains and \
                  neighbourhoods, and path planning around obstacles on the motion map, checked \
                  against the arm's true geometry. \
                  The paper shows these qualitatively; here each comes with quantization and \
                  topographic error."
            .into(),
        sections: vec![
            Section { heading: "Summary".into(), blocks: summary_blocks(r) },
            Section { heading: "Figs. 3.2–3.4: learning the unit square".into(), blocks: square_blocks(r) },
            Section { heading: "Figs. 5.3–5.4: the motion map".into(), blocks: motion_blocks(r) },
            Section { heading: "Figs. 5.5–5.6: plasticity".into(), blocks: plasticity_blocks(r) },
            Section { heading: "Path planning on the motion map (Fig. 5.2)".into(), blocks: planning_blocks(r) },
            Section { heading: "§5.2: planning on other lattices".into(), blocks: lattice_planning_blocks(r) },
            Section {
                heading: "§5.3.2: a torus, and doubled edge gain".into(),
                blocks: lattices::blocks(&r.lattices, (r.planning.solved, r.planning_lattices.first().map_or(0, |p| p.1.solved)), r.planning.problems),
            },
            Section { heading: "§3.3: Kohonen's two-arm map".into(), blocks: two_arms::blocks(&r.two_arms) },
        ],
        claims: claims(r),
        key_figure: None,
    }
}

/// The summary's rows: each result, ours, the paper's (qualitative) statement, and whether
/// ours shows it — each computed from the run.
fn summary_rows(r: &SayersResults) -> Vec<Vec<Cell>> {
    let mut rows = square_rows(r);
    rows.extend(motion_rows(r));
    rows.extend(plasticity_rows(r));
    rows.push(planning_row(r));
    rows.extend(new_rows(r));
    rows
}

/// The review's claims for the front page: one per summary row (the review states them
/// without numbers, so each holds or not; ours is the measurement that decides it).
pub fn claims(r: &SayersResults) -> Vec<Claim> {
    summary_rows(r)
        .iter()
        .filter_map(|row| match row.as_slice() {
            [result, ours, paper, shows] => {
                let said = paper.display();
                let said = said.trim_start_matches("Sayers: ").trim_matches('"');
                Some(Claim::stated(
                    "Sayers",
                    format!("{said} — {}", result.display()),
                    "shown qualitatively",
                    ours.display(),
                    shows.display() == "yes",
                    "Summary",
                ))
            }
            _ => None,
        })
        .collect()
}

/// One row per result beside the paper's (qualitative) statement, with whether ours shows it.
fn summary_blocks(r: &SayersResults) -> Vec<Block> {
    let rows = summary_rows(r);
    vec![Block::Table(Table {
        name: "summary".into(),
        caption: "Each result beside the paper's statement".into(),
        columns: vec!["result".into(), "ours".into(), "paper".into(), "shows".into()],
        rows,
    })]
}

/// A summary row's "shows" cell.
fn shows(b: bool) -> Cell {
    Cell::text(if b { "yes" } else { "**no**" })
}

/// A map run's last point of its curve: trials, QE, TE.
fn last_point(run: &MapRun) -> (usize, f64, f64) {
    run.curve.last().map_or((0, f64::NAN, f64::NAN), |c| *c)
}

/// The coefficient of variation of the distances between lattice neighbours (4-connected) of
/// a `side × side` map of 2-D weights: 0 for an even grid.
pub fn spacing_cv(w: &[f64], side: usize) -> f64 {
    let at = |r: usize, c: usize| (w[2 * (r * side + c)], w[2 * (r * side + c) + 1]);
    let mut d = Vec::new();
    for r in 0..side {
        for c in 0..side {
            let p = at(r, c);
            for q in [(r + 1 < side).then(|| at(r + 1, c)), (c + 1 < side).then(|| at(r, c + 1))]
                .into_iter()
                .flatten()
            {
                d.push((p.0 - q.0).hypot(p.1 - q.1));
            }
        }
    }
    let m = d.iter().sum::<f64>() / d.len().max(1) as f64;
    let v = d.iter().map(|x| (x - m).powi(2)).sum::<f64>() / d.len().max(1) as f64;
    v.sqrt() / m
}

/// Trials until the topographic error first falls to 0.01 or below (the grid ordered).
pub fn trials_to_order(run: &MapRun) -> Option<usize> {
    run.curve.iter().find(|c| c.2 <= 0.01).map(|c| c.0)
}

/// The unit square's three gains: speed as the trials each gain needs to order the grid,
/// evenness as the spread of the neighbours' spacing at the end.
fn square_rows(r: &SayersResults) -> Vec<Vec<Cell>> {
    let last = last_point;
    let slash = |v: Vec<String>| v.join(" / ");
    let mut rows = Vec::new();
    if r.square.len() == 3 {
        let trials = last(&r.square[0]).0;
        let qe = slash(r.square.iter().map(|m| format!("{:.3}", last(m).1)).collect());
        let order: Vec<Option<usize>> = r.square.iter().map(trials_to_order).collect();
        let cv: Vec<f64> = r
            .square
            .iter()
            .map(|m| m.snapshots.last().map_or(f64::NAN, |s| spacing_cv(&s.weights, SQUARE_MAP)))
            .collect();
        let fmt = |o: &Option<usize>| o.map_or("never".to_string(), |t| t.to_string());
        let fast = matches!((order[1], order[0]), (Some(a), Some(b)) if a < b)
            || (order[1].is_some() && order[0].is_none());
        let uneven = cv[1] > cv[0];
        rows.push(vec![
            Cell::text(format!(
                "unit square, {SQUARE_MAP} × {SQUARE_MAP}, gains 0.01 / 0.1 / 0.1 → \
                0.01, {trials} trials"
            )),
            Cell::text(format!(
                "ordered (topographic error ≤ 0.01) after {} trials; spread of the neighbours' \
                 spacing at the end {:.3} / {:.3} / {:.3}; QE {qe}",
                slash(order.iter().map(fmt).collect()),
                cv[0],
                cv[1],
                cv[2]
            )),
            Cell::text("0.1 unfolds fast but unevenly, 0.01 slowly"),
            shows(fast && uneven),
        ]);
    }
    rows
}

/// The motion map from a random start and from prior knowledge.
fn motion_rows(r: &SayersResults) -> Vec<Vec<Cell>> {
    let last = last_point;
    let mut rows = Vec::new();
    if let [random, prior] = &r.motion[..] {
        let (t, qe, te) = last(random);
        rows.push(vec![
            Cell::text(format!("motion map 20 × 20, gain 0.5 → 0.001, 7 × 7 → 3 × 3, {t} trials")),
            Cell::text(format!("QE {qe:.3}, topographic error {te:.3}")),
            Cell::text("ordered over joint and Cartesian space"),
            shows(te < 0.05),
        ]);
        let reach = |i: usize| r.trials_to_quality.get(i).and_then(|x| x.1);
        let (_, pqe, pte) = last(prior);
        let fmt = |x: Option<usize>| x.map_or("never".to_string(), |t| t.to_string());
        rows.push(vec![
            Cell::text("prior-knowledge start (joint weights on a grid, frozen to 30,000)"),
            Cell::text(format!(
                "reaches the random start's final QE (+5 %) at {} trials vs {}; final QE {pqe:.3}, \
                    TE {pte:.3}",
                fmt(reach(1)),
                fmt(reach(0))
            )),
            Cell::text("\"much more quickly\""),
            shows(matches!((reach(1), reach(0)), (Some(a), Some(b)) if a < b)),
        ]);
    }
    rows
}

/// The plasticity runs.
fn plasticity_rows(r: &SayersResults) -> Vec<Vec<Cell>> {
    let mut rows = Vec::new();
    let (b, a) = r.upper_half_share;
    rows.push(vec![
        Cell::text("plasticity: motion restricted to y > 0"),
        Cell::text(format!("neurons with y > 0: {:.0} % → {:.0} %", 100.0 * b, 100.0 * a)),
        Cell::text("the map moves into the allowed region"),
        shows(a > b),
    ]);
    let (b, a) = r.line_density;
    rows.push(vec![
        Cell::text("plasticity: every tenth sample on θ1 = θ2"),
        Cell::text(format!("neurons within 0.1 rad of the line: {b} → {a}")),
        Cell::text("more neurons near the line"),
        shows(a > b),
    ]);
    rows
}

/// Planning on the motion map. Collision-free holds by construction (the planner walks only
/// lattice moves its own check cleared), so it is stated, not scored; what is scored is how
/// many of the problems the grid search can solve the map solves (90 % or more shows it).
fn planning_row(r: &SayersResults) -> Vec<Cell> {
    let p = &r.planning;
    let mut ratios = p.length_ratios.clone();
    ratios.sort_by(f64::total_cmp);
    let median = ratios.get(ratios.len() / 2).copied().unwrap_or(f64::NAN);
    let mean = ratios.iter().sum::<f64>() / ratios.len().max(1) as f64;
    vec![
        Cell::text(format!("planning, {} random problems (1–3 obstacles)", p.problems)),
        Cell::text(format!(
            "{} solved of the {} the grid search solves; {} / {} collision-free (by construction: \
             the planner walks only moves its check cleared); length / optimum median {median:.2}, \
             mean {mean:.2}",
            p.solved, p.solvable, p.collision_free, p.solved
        )),
        Cell::text("paths around obstacles on the map"),
        shows(p.solvable > 0 && p.solved as f64 >= 0.9 * p.solvable as f64),
    ]
}

/// The median of `v` (NaN when empty).
fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s.get(s.len() / 2).copied().unwrap_or(f64::NAN)
}

/// The square sheet's, the torus' and the hexagonal map's planning stats, labelled.
fn lattice_stats(r: &SayersResults) -> Vec<(&str, &PlanningStats)> {
    let mut v = vec![("square sheet (Fig. 5.3's map, 8 neighbours)", &r.planning)];
    v.extend(r.planning_lattices.iter().map(|(n, p)| (n.as_str(), p)));
    v
}

/// Whether the hexagonal map's wavefront paths turn less than the square sheet's (medians),
/// with the two medians.
fn hex_smoother(r: &SayersResults) -> Option<(bool, f64, f64)> {
    let hex = r.planning_lattices.iter().find(|p| p.0 == "hexagonal")?;
    let (h, q) = (median(&hex.1.turning), median(&r.planning.turning));
    Some((h < q, h, q))
}

/// The summary rows of the two-arm map, the torus, doubled edge gain and the hexagonal lattice.
fn new_rows(r: &SayersResults) -> Vec<Vec<Cell>> {
    let mut rows = Vec::new();
    let t = &r.two_arms;
    if let Some(&(_, _, te)) = t.curve.last() {
        rows.push(vec![
            Cell::text(format!("Kohonen's two-arm map, {0} × {0}, {1} trials", two_arms::SIDE, t.trials)),
            Cell::text(format!(
                "topographic error {te:.3}; reaching through the map alone {:.3} m (B's mean posture: {:.3} m)",
                t.transfer[0], t.baseline
            )),
            Cell::text("an ordered map over both arms' joint angles"),
            shows(te < 0.05 && t.transfer[0] < 0.25 * t.baseline),
        ]);
    }
    let l = &r.lattices;
    rows.push(vec![
        Cell::text("a sheet learns the whole joint space (against a torus)"),
        Cell::text(format!(
            "share learned: sheet {:.0} %, torus {:.0} %",
            100.0 * l.sheet_coverage,
            100.0 * l.torus.coverage
        )),
        Cell::text("Sayers: the sheet learned it all; a planar map is adequate"),
        shows(l.sheet_coverage >= 0.95),
    ]);
    let continuing: Vec<_> =
        lattices::CONTINUING_GAINS.iter().filter_map(|g| lattices::pair(l, false, *g)).collect();
    if !continuing.is_empty() {
        let te = lattices::final_te;
        let list = continuing
            .iter()
            .map(|(a, b)| format!("gain {}: {:.3} doubled vs {:.3} plain", a.gain, te(b), te(a)))
            .collect::<Vec<_>>()
            .join("; ");
        rows.push(vec![
            Cell::text("doubled edge gain on an ordered map"),
            Cell::text(format!("topographic error {list}")),
            Cell::text("Sayers: order can be lost"),
            shows(continuing.iter().any(|(a, b)| te(b) > te(a) + lattices::ORDER_LOST)),
        ]);
    }
    if let Some((smoother, h, q)) = hex_smoother(r) {
        rows.push(vec![
            Cell::text("planning on a hexagonal lattice"),
            Cell::text(format!("median summed turning {h:.2} rad vs {q:.2} on the square sheet")),
            Cell::text("may give smoother paths"),
            shows(smoother),
        ]);
    }
    rows
}

/// §5.2: the same problems on the square sheet, the torus and the hexagonal map.
fn lattice_planning_blocks(r: &SayersResults) -> Vec<Block> {
    let mut rows = Vec::new();
    for (name, p) in lattice_stats(r) {
        for (search, solved, free, ratios, turning) in [
            ("wavefront", p.solved, p.collision_free, &p.length_ratios, &p.turning),
            (
                "shortest path",
                p.solved_shortest,
                p.collision_free_shortest,
                &p.length_ratios_shortest,
                &p.turning_shortest,
            ),
        ] {
            rows.push(vec![
                Cell::text(name),
                Cell::text(search),
                Cell::Int(solved as i64),
                Cell::Int(p.solvable as i64),
                Cell::Int(free as i64),
                Cell::Num(median(ratios), 3),
                Cell::Num(median(turning), 3),
            ]);
        }
    }
    let text = match hex_smoother(r) {
        Some((smoother, h, q)) => format!(
            "Sayers suggests a hexagonal lattice may give smoother paths than the square one. On the same {} problems,              the median summed turning of a wavefront path is {h:.2} rad on the hexagonal map against {q:.2} on the square              sheet: {}. (Summed turning: the angle between consecutive joint-space segments, summed along the path.)",
            r.planning.problems,
            if smoother { "the hexagonal paths are smoother" } else { "the hexagonal paths are not smoother" }
        ),
        None => "No hexagonal map was planned on.".into(),
    };
    vec![
        Block::Text(text),
        Block::Table(Table {
            name: "planning_lattices".into(),
            caption: "The same planning problems on three lattices".into(),
            columns: vec![
                "map".into(),
                "search".into(),
                "solved".into(),
                "solvable (grid)".into(),
                "collision-free".into(),
                "length / optimum (median)".into(),
                "summed turning (median, rad)".into(),
            ],
            rows,
        }),
    ]
}

/// Figs. 3.2–3.4: the unit square learnt with three gains.
fn square_blocks(r: &SayersResults) -> Vec<Block> {
    let mut sq_blocks = vec![Block::Text(format!(
        "A {SQUARE_MAP} × {SQUARE_MAP} map, weights started at small random values (uniform in [0, 0.05)), learns inputs uniform on \
         the unit square; square neighbourhood 7 × 7 → 3 × 3 (linear). Each panel shows the point \
         each neuron responds to most, \
         joined to its lattice neighbours. Paper: with gain 0.01 the grid unfolds smoothly but \
         slowly; with 0.1 it is square \
         within 20,000 trials but uneven; 0.1 then 0.01 gives the best of both."
    ))];
    for (k, run) in r.square.iter().enumerate() {
        for s in &run.snapshots {
            sq_blocks.push(Block::Figure(mesh(
                &format!("fig3_{}_{}k", k + 2, s.trial / 1000),
                &format!("{} — after {} trials", run.label, s.trial),
                &s.weights,
                2,
                SQUARE_MAP,
                (0, 1),
                ("input x₁ (dimensionless)", "input x₂ (dimensionless)"),
            )));
        }
    }
    sq_blocks.push(Block::Table(final_table("square_final", &r.square)));
    let at = |k: usize, t: usize| {
        r.square
            .get(k)
            .and_then(|run| run.curve.iter().find(|c| c.0 == t))
            .map_or((f64::NAN, f64::NAN), |c| (c.1, c.2))
    };
    let order: Vec<Option<usize>> = r.square.iter().map(trials_to_order).collect();
    let cv: Vec<f64> = r
        .square
        .iter()
        .map(|m| m.snapshots.last().map_or(f64::NAN, |s| spacing_cv(&s.weights, SQUARE_MAP)))
        .collect();
    sq_blocks.push(Block::Text(square_text(at, &order, &cv)));
    sq_blocks.extend(curve_figs("square", &r.square));
    sq_blocks
}

/// Figs. 5.3–5.4: the motion map from a random and a prior-knowledge start.
fn motion_blocks(r: &SayersResults) -> Vec<Block> {
    let mut mm = vec![Block::Text(format!(
        "A {MOTION_MAP} × {MOTION_MAP} map over (θ1, θ2, x, y) of random postures of Sayers' unit 2-link arm (θ1 ∈ [−π/2, π/2], \
         θ2 ∈ [−π/6, 5π/6]); gain 0.5 → 0.001 exponential, neighbourhood 7 × 7 → 3 × 3 linear, \
         {MOTION_TRIALS} trials. Each \
         snapshot in joint space (θ1, θ2 weights) and Cartesian space (x, y weights)."
    ))];
    for run in &r.motion {
        for s in &run.snapshots {
            let tag = if run.label.starts_with("Fig. 5.4") { "fig5_4" } else { "fig5_3" };
            mm.push(Block::Figure(mesh(
                &format!("{tag}_joint_{}", s.trial),
                &format!("{} — joint space, {} trials", run.label, s.trial),
                &s.weights,
                4,
                MOTION_MAP,
                (0, 1),
                ("θ1 (rad)", "θ2 (rad)"),
            )));
            mm.push(Block::Figure(mesh(
                &format!("{tag}_cart_{}", s.trial),
                &format!("{} — Cartesian space, {} trials", run.label, s.trial),
                &s.weights,
                4,
                MOTION_MAP,
                (2, 3),
                ("x (link lengths)", "y (link lengths)"),
            )));
        }
    }
    mm.push(Block::Table(final_table("motion_final", &r.motion)));
    mm.push(Block::Table(Table {
        name: "prior_knowledge".into(),
        caption: "Trials to reach within 5 % of the random start's final quantization error".into(),
        columns: vec!["start".into(), "trials".into()],
        rows: r
            .trials_to_quality
            .iter()
            .map(|(l, t)| vec![Cell::text(l), t.map_or(Cell::Empty, |v| Cell::Int(v as i64))])
            .collect(),
    }));
    mm.extend(curve_figs("motion", &r.motion));
    mm
}

/// Figs. 5.5–5.6: plasticity.
fn plasticity_blocks(r: &SayersResults) -> Vec<Block> {
    let mut pl = vec![Block::Text(format!(
        "Plasticity, continuing from the Fig. 5.3 map. Restricting motion to y > 0 moves neurons into the upper half: the share \
         of neurons whose Cartesian weights lie at y > 0 goes from {:.2} to {:.2}. Presenting \
         every tenth sample on θ1 = θ2 \
         draws neurons to that line: neurons within 0.1 rad of it (0 < θ1 < π/3) go from {} to {}. \
         Paper: both adapt the map \
         while it stays ordered.",
        r.upper_half_share.0, r.upper_half_share.1, r.line_density.0, r.line_density.1
    ))];
    for (k, run) in r.plasticity.iter().enumerate() {
        let tag = if k == 0 { "fig5_5" } else { "fig5_6" };
        for s in &run.snapshots {
            let when = if s.trial == 0 {
                "before".to_string()
            } else {
                format!("after {} trials", s.trial)
            };
            pl.push(Block::Figure(mesh(
                &format!("{tag}_joint_{}", s.trial),
                &format!("{} — joint space, {when}", run.label),
                &s.weights,
                4,
                MOTION_MAP,
                (0, 1),
                ("θ1 (rad)", "θ2 (rad)"),
            )));
            pl.push(Block::Figure(mesh(
                &format!("{tag}_cart_{}", s.trial),
                &format!("{} — Cartesian space, {when}", run.label),
                &s.weights,
                4,
                MOTION_MAP,
                (2, 3),
                ("x (link lengths)", "y (link lengths)"),
            )));
        }
    }
    pl.push(Block::Table(final_table("plasticity_final", &r.plasticity)));
    pl
}

/// Path planning on the motion map (Fig. 5.2), checked against the exact geometry.
fn planning_blocks(r: &SayersResults) -> Vec<Block> {
    let p = &r.planning;
    let stats = |v: &[f64]| {
        let mut s = v.to_vec();
        s.sort_by(|a, b| a.total_cmp(b));
        let mean = s.iter().sum::<f64>() / s.len().max(1) as f64;
        (
            mean,
            s.get(s.len() / 2).copied().unwrap_or(f64::NAN),
            s.last().copied().unwrap_or(f64::NAN),
        )
    };
    let (wm, wmed, wmax) = stats(&p.length_ratios);
    let (sm, smed, smax) = stats(&p.length_ratios_shortest);
    let mut plan_blocks = vec![
        Block::Text(format!(
            "On the Fig. 5.3 map: {} random problems (1–3 circles or boxes, random start posture and reachable goal point, both \
             clear), each also solved by Dijkstra over a 241 × 241 grid of the joint limits for \
             the optimum. Neurons are disabled \
             where obstacle points win with the Cartesian components, and where the neuron's own \
             posture comes within 2 cm of an \
             obstacle; a lattice move counts only if the straight joint-space move between the two \
             postures is clear. The exact \
             check samples every path every 0.002 rad and tests both arm segments against every \
             obstacle.",
            p.problems
        )),
        Block::Table(Table {
            name: "planning".into(),
            caption: "Path planning on the motion map".into(),
            columns: vec!["search".into(), "solved".into(), "solvable (grid)".into(), "collision-free".into(), "length / optimum (mean)".into(), "median".into(), "max".into()],
            rows: vec![
                vec![Cell::text("wavefront (Fig. 5.2)"), Cell::Int(p.solved as i64), Cell::Int(p.solvable as i64), Cell::Int(p.collision_free as i64), Cell::Num(wm, 3), Cell::Num(wmed, 3), Cell::Num(wmax, 3)],
                vec![Cell::text("shortest path on the lattice"), Cell::Int(p.solved_shortest as i64), Cell::Int(p.solvable as i64), Cell::Int(p.collision_free_shortest as i64), Cell::Num(sm, 3), Cell::Num(smed, 3), Cell::Num(smax, 3)],
            ],
        }),
        Block::Text(format!(
            "Mean planning time {:.2} ms (wavefront, including the obstacle lookup and the exact \
                check). Failures: {}.",
            p.mean_plan_ms,
            if p.failures.is_empty() { "none".to_string() } else { p.failures.iter().map(|(m, c)| format!("{c} × “{m}”")).collect::<Vec<_>>().join("; ") }
        )),
    ];
    if let Some((obs, wps, _)) = &r.example {
        let arm = models::sayers();
        let mut geo = ArmGeometry::new(&arm.chain);
        let mut series: Vec<Series> = obs
            .iter()
            .map(|o| Series { label: String::new(), style: Style::Obstacle, points: o.outline(48) })
            .collect();
        let step = (wps.len() / 12).max(1);
        for w in wps.iter().step_by(step).chain(wps.last()) {
            series.push(Series {
                label: String::new(),
                style: Style::Mesh,
                points: geo.points(w).iter().map(|p| (p[0], p[1])).collect(),
            });
        }
        series.push(Series::line(
            "tip path",
            wps.iter().map(|w| *geo.points(w).last().expect("tip")).map(|p| (p[0], p[1])).collect(),
        ));
        plan_blocks.push(Block::Figure(Figure {
            name: "plan_example".into(),
            caption:
                "An example plan: the arm along the path (thin), obstacles (red), the tip's path"
                    .into(),
            x_label: "x (link lengths)".into(),
            y_label: "y (link lengths)".into(),
            equal_axes: true,
            series,
            ..Figure::default()
        }));
    }
    plan_blocks
}

/// Registry entry point; also writes the trained motion map as `motion_map.json` for
/// `neuromotor plan`.
pub fn outcome(ctx: &Context<'_>) -> Result<Outcome> {
    let r = run(ctx)?;
    let map = {
        let w = r.motion[0].snapshots.last().map(|s| s.weights.clone()).unwrap_or_default();
        Som::new(
            Lattice::grid(MOTION_MAP, MOTION_MAP).map_err(som_err)?,
            4,
            &Init::Given(w),
            None,
            0,
        )
        .map_err(som_err)?
        .with_labels(&motion::LABELS)
    };
    let artifacts = vec![("motion_map.json".to_string(), map.to_json().map_err(som_err)?)];
    Ok(Outcome { report: report(&r), results: serde_json::to_value(&r)?, artifacts })
}

/// The square runs' finding, decided by the numbers: `at(run, trials)` gives (quantization
/// error, topographic error) of the gain-0.01, gain-0.1 and stepped runs; `order` the trials
/// each needed to order the grid ([`trials_to_order`]); `cv` the spread of its neighbours'
/// spacing at the end ([`spacing_cv`]).
pub fn square_text(
    at: impl Fn(usize, usize) -> (f64, f64),
    order: &[Option<usize>],
    cv: &[f64],
) -> String {
    let q: Vec<f64> = (0..3).map(|k| at(k, 40_000).0).collect();
    let (lo, hi) = q.iter().fold((f64::INFINITY, 0.0f64), |(l, h), v| (l.min(*v), h.max(*v)));
    // "About the same": within 20 % of each other.
    let ending = if hi <= 1.2 * lo {
        format!(
            "all three gains end at about the same quantization error ({:.3}, {:.3}, {:.3} at 40,000 trials, \
             within 20 %), because the neighbourhood, not the gain, sets the final spread",
            q[0], q[1], q[2]
        )
    } else {
        format!(
            "the three gains end at different quantization errors ({:.3}, {:.3}, {:.3} at 40,000 trials; the \
             largest {:.0} % above the smallest)",
            q[0],
            q[1],
            q[2],
            100.0 * (hi / lo - 1.0)
        )
    };
    let get = |k: usize| order.get(k).copied().flatten();
    let fmt = |o: Option<usize>| o.map_or("never".to_string(), |t| format!("{t} trials"));
    let (slow, fast) = (get(0), get(1));
    let faster =
        matches!((fast, slow), (Some(a), Some(b)) if a < b) || (fast.is_some() && slow.is_none());
    let speed = format!(
        "gain 0.1 orders the grid (topographic error ≤ 0.01) after {}, gain 0.01 after {} — {}",
        fmt(fast),
        fmt(slow),
        if faster { "faster, as the paper says" } else { "not faster, against the paper" }
    );
    let (c_slow, c_fast) =
        (cv.first().copied().unwrap_or(f64::NAN), cv.get(1).copied().unwrap_or(f64::NAN));
    let even = format!(
        "the spread of the neighbours' spacing at the end is {c_fast:.3} for gain 0.1 against {c_slow:.3} for \
         0.01 — {}",
        if c_fast > c_slow { "less even, as the paper says" } else { "not less even, against the paper" }
    );
    format!("Where ours differs: with the neighbourhood shrinking as in Sayers' Fig. 5.3, {ending}. Speed: {speed}; evenness: {even}.")
}
