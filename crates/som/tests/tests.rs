//! Integration tests of neuromotor-som.

use neuromotor_som::*;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn uniform_square(n: usize, seed: u64) -> Vec<f64> {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    (0..2 * n).map(|_| r.random_range(0.0..1.0)).collect()
}

#[test]
fn hexagonal_neighbours_are_six_at_distance_one() {
    let l = Lattice::new(&[6, 7], LatticeKind::Hexagonal, false).unwrap();
    let mut nb = Vec::new();
    for i in 0..l.len() {
        l.neighbours(i, Connectivity::Four, &mut nb);
        let c = l.coords(i);
        let interior = c[0] > 0 && c[0] < 5 && c[1] > 0 && c[1] < 6;
        if interior {
            assert_eq!(nb.len(), 6, "neuron {i} at {c:?}: {nb:?}");
        }
        for &j in &nb {
            assert!((l.distance(i, j) - 1.0).abs() < 1e-12, "{i}–{j}: {}", l.distance(i, j));
        }
    }
    let t = Lattice::new(&[6, 6], LatticeKind::Hexagonal, true).unwrap();
    for i in 0..t.len() {
        t.neighbours(i, Connectivity::Four, &mut nb);
        assert_eq!(nb.len(), 6, "toroidal hex neuron {i}");
        for &j in &nb {
            assert!((t.distance(i, j) - 1.0).abs() < 1e-12);
        }
    }
    assert!(Lattice::new(&[5, 6], LatticeKind::Hexagonal, true).is_err(), "odd rows cannot close");
    assert!(Lattice::new(&[3, 3, 3], LatticeKind::Hexagonal, false).is_err());
}

#[test]
fn square_connectivity_counts_and_toroidal_wrap() {
    let l = Lattice::grid(5, 5).unwrap();
    let mut nb = Vec::new();
    l.neighbours(l.index([2, 2, 0]), Connectivity::Four, &mut nb);
    assert_eq!(nb.len(), 4);
    l.neighbours(l.index([2, 2, 0]), Connectivity::Eight, &mut nb);
    assert_eq!(nb.len(), 8);
    l.neighbours(0, Connectivity::Eight, &mut nb);
    assert_eq!(nb.len(), 3, "corner");
    let t = Lattice::new(&[5, 5], LatticeKind::Square, true).unwrap();
    t.neighbours(0, Connectivity::Eight, &mut nb);
    assert_eq!(nb.len(), 8, "a torus has no corners");
    assert!(t.adjacent(0, t.index([4, 4, 0]), Connectivity::Eight));
    assert!(!t.adjacent(0, t.index([4, 4, 0]), Connectivity::Four));
    assert!(t.adjacent(0, t.index([0, 4, 0]), Connectivity::Four));
    assert!((t.distance(0, t.index([0, 4, 0])) - 1.0).abs() < 1e-12);
    let line = Lattice::new(&[10], LatticeKind::Square, false).unwrap();
    line.neighbours(5, Connectivity::Four, &mut nb);
    assert_eq!(nb, vec![4, 6]);
    let cube = Lattice::new(&[3, 3, 3], LatticeKind::Square, false).unwrap();
    cube.neighbours(13, Connectivity::Four, &mut nb);
    assert_eq!(nb.len(), 6);
    cube.neighbours(13, Connectivity::Eight, &mut nb);
    assert_eq!(nb.len(), 26);
}

proptest! {
    #[test]
    fn the_update_window_covers_exactly_the_neighbourhood_once(
        dims in prop::collection::vec(1usize..7, 1..4),
        hex in any::<bool>(),
        toroidal in any::<bool>(),
        c in 0usize..1000,
        r in 0usize..4,
    ) {
        let mut dims = dims;
        let kind = if hex && dims.len() == 2 { LatticeKind::Hexagonal } else { LatticeKind::Square };
        if kind == LatticeKind::Hexagonal && toroidal && dims[0] % 2 == 1 { dims[0] += 1; }
        let l = Lattice::new(&dims, kind, toroidal).unwrap();
        let c = c % l.len();
        let mut seen = vec![0u32; l.len()];
        l.window(c, r, |i| seen[i] += 1);
        for i in 0..l.len() {
            prop_assert!(seen[i] <= 1, "neuron {} visited {} times", i, seen[i]);
            if l.steps(c, i) <= r {
                prop_assert_eq!(seen[i], 1, "neuron {} within {} steps of {} not visited", i, r, c);
            }
        }
    }
}

fn fig34_schedule() -> TrainSchedule {
    TrainSchedule {
        gain: Schedule::Stepped(vec![(0, 0.1), (20_000, 0.01)]),
        neighbourhood: Neighbourhood::square(3, 1),
    }
}

#[test]
fn a_map_on_a_uniform_square_orders_itself() {
    let data = uniform_square(5000, 1);
    let mut som = Som::new(
        Lattice::grid(10, 10).unwrap(),
        2,
        &Init::Random { low: 0.0, high: 0.05 },
        None,
        2,
    )
    .unwrap();
    let before = metrics::topographic_error(&som, &data, Connectivity::Eight);
    som.train(&data, 40_000, &fig34_schedule(), Order::Random(3)).unwrap();
    let te = metrics::topographic_error(&som, &data, Connectivity::Eight);
    let qe = metrics::quantization_error(&som, &data);
    // Bound stated: under 5 % topographic error; quantization error near the grid's
    // (a 10 × 10 grid on the unit square has mean distance ≈ 0.038 to the nearest node).
    assert!(te < 0.05, "topographic error {te} (before {before})");
    assert!(qe < 0.06, "quantization error {qe}");
    // Corners of the map went to corners of the square.
    let corner = |i: usize| som.weight(i).to_vec();
    let (a, b) = (corner(0), corner(99));
    assert!((a[0] - b[0]).abs() > 0.7 && (a[1] - b[1]).abs() > 0.7, "{a:?} {b:?}");
}

#[test]
fn same_seed_same_map_bit_for_bit() {
    let data = uniform_square(1000, 4);
    let run = || {
        let mut som = Som::new(
            Lattice::grid(8, 8).unwrap(),
            2,
            &Init::Random { low: 0.0, high: 0.1 },
            None,
            5,
        )
        .unwrap();
        som.train(&data, 5000, &fig34_schedule(), Order::Random(6)).unwrap();
        som.train_batch(
            &data,
            3,
            &Neighbourhood {
                shape: Shape::Gaussian,
                size: Schedule::Linear { from: 2.0, to: 0.5 },
            },
        )
        .unwrap();
        som.weights().iter().map(|w| w.to_bits()).collect::<Vec<_>>()
    };
    assert_eq!(run(), run());
}

#[test]
fn masks_freeze_and_select_components_and_nan_is_skipped() {
    let data: Vec<f64> =
        uniform_square(500, 7).chunks(2).flat_map(|p| [p[0], p[1], p[0] + p[1], 5.0]).collect();
    let init = Init::PerComponent(vec![
        ComponentInit::Grid { axis: 0, low: 0.0, high: 1.0 },
        ComponentInit::Grid { axis: 1, low: 0.0, high: 1.0 },
        ComponentInit::Random { low: 0.0, high: 0.1 },
        ComponentInit::Constant(-1.0),
    ]);
    let mut som = Som::new(Lattice::grid(6, 6).unwrap(), 4, &init, None, 1).unwrap();
    let frozen: Vec<[f64; 2]> =
        (0..som.len()).map(|i| [som.weight(i)[0], som.weight(i)[1]]).collect();
    som.set_learning(&[false, false, true, false]).unwrap();
    som.set_matching(&[true, true, false, false]).unwrap();
    som.train(
        &data,
        3000,
        &TrainSchedule {
            gain: Schedule::Constant(0.2),
            neighbourhood: Neighbourhood::fixed_square(1),
        },
        Order::Cyclic,
    )
    .unwrap();
    for i in 0..som.len() {
        let w = som.weight(i);
        assert_eq!([w[0], w[1]], frozen[i], "frozen components unchanged");
        assert_eq!(w[3], -1.0, "a component that does not learn stays");
        // The learning component learned x + y from the grid positions it matches by.
        assert!((w[2] - (w[0] + w[1])).abs() < 0.3, "neuron {i}: {w:?}");
    }
    // Matching on the third component alone: NaN elsewhere is ignored.
    let target = som.weight(20)[2];
    let c =
        som.winner_masked(&[f64::NAN, f64::NAN, target, f64::NAN], &[false, false, true, false]);
    assert_eq!(som.weight(c)[2], target);
    // A NaN component of a training sample leaves that component alone.
    let before = som.weight(0).to_vec();
    som.set_learning(&[true; 4]).unwrap();
    som.update(&[f64::NAN, 0.5, f64::NAN, f64::NAN], 0, 0.5, &Neighbourhood::fixed_square(0), 0.0);
    assert_eq!(som.weight(0)[0], before[0]);
    assert_ne!(som.weight(0)[1], before[1]);
}

#[test]
fn updates_touch_only_the_neighbourhood() {
    let mut som =
        Som::new(Lattice::grid(9, 9).unwrap(), 2, &Init::Random { low: 0.0, high: 1.0 }, None, 3)
            .unwrap();
    let before = som.weights().to_vec();
    let c = som.lattice().index([4, 4, 0]);
    som.update(&[10.0, 10.0], c, 0.5, &Neighbourhood::fixed_square(1), 1.0);
    for i in 0..som.len() {
        let changed = som.weight(i) != &before[i * 2..i * 2 + 2];
        assert_eq!(changed, som.lattice().steps(c, i) <= 1, "neuron {i}");
    }
}

#[test]
fn schedules_give_the_stated_values() {
    assert_eq!(Schedule::Stepped(vec![(0, 0.1), (20_000, 0.01)]).value(19_999, 40_000), 0.1);
    assert_eq!(Schedule::Stepped(vec![(0, 0.1), (20_000, 0.01)]).value(20_000, 40_000), 0.01);
    let e = Schedule::Exponential { from: 0.5, to: 0.001 };
    assert!(
        (e.value(0, 60_000) - 0.5).abs() < 1e-15 && (e.value(59_999, 60_000) - 0.001).abs() < 1e-15
    );
    let l = Schedule::Linear { from: 3.0, to: 1.0 };
    assert_eq!(l.value(0, 11), 3.0);
    assert!((l.value(5, 11) - 2.0).abs() < 1e-15);
    assert_eq!(Schedule::InverseTime { from: 1.0 }.value(50, 100), 0.5);
    assert_eq!(Schedule::Custom(|t, n| t as f64 / n as f64).value(1, 4), 0.25);
    assert!(Schedule::Exponential { from: 0.0, to: 1.0 }.validate("gain").is_err());
    assert!(Schedule::Stepped(vec![(5, 0.1), (1, 0.2)]).validate("gain").is_err());
}

#[test]
fn batch_training_orders_a_map_and_lowers_its_error() {
    let data = uniform_square(2000, 9);
    let mut som = Som::new(Lattice::grid(12, 12).unwrap(), 2, &Init::Pca, Some(&data), 1).unwrap();
    let qe0 = metrics::quantization_error(&som, &data);
    som.train_batch(
        &data,
        10,
        &Neighbourhood { shape: Shape::Gaussian, size: Schedule::Linear { from: 3.0, to: 0.7 } },
    )
    .unwrap();
    let qe = metrics::quantization_error(&som, &data);
    assert!(qe < qe0, "{qe0} → {qe}");
    assert!(metrics::topographic_error(&som, &data, Connectivity::Eight) < 0.1);
}

#[test]
fn dot_product_response_keeps_weights_normalised() {
    let mut som =
        Som::new(Lattice::grid(4, 4).unwrap(), 3, &Init::Random { low: 0.1, high: 1.0 }, None, 1)
            .unwrap()
            .with_response(Response::DotProduct);
    let x = [0.6, 0.8, 0.0];
    let c = som.winner(&x);
    som.update(&x, c, 0.3, &Neighbourhood::fixed_square(1), 1.0);
    for i in 0..som.len() {
        let n: f64 = som.weight(i).iter().map(|v| v * v).sum();
        assert!((n - 1.0).abs() < 1e-12);
    }
    let best = (0..som.len()).max_by(|&a, &b| {
        let d = |i: usize| som.weight(i).iter().zip(&x).map(|(w, v)| w * v).sum::<f64>();
        d(a).total_cmp(&d(b))
    });
    assert_eq!(Some(som.winner(&x)), best);
}

#[test]
fn u_matrix_and_hits_have_one_value_per_neuron() {
    let data = uniform_square(500, 2);
    let som = Som::new(
        Lattice::new(&[5, 6], LatticeKind::Hexagonal, false).unwrap(),
        2,
        &Init::Samples,
        Some(&data),
        3,
    )
    .unwrap();
    let u = metrics::u_matrix(&som, Connectivity::Four);
    assert_eq!(u.len(), 30);
    assert!(u.iter().all(|v| v.is_finite() && *v >= 0.0));
    assert_eq!(metrics::hits(&som, &data).iter().sum::<usize>(), 500);
}

#[test]
fn files_round_trip_and_bad_files_are_named() {
    let som =
        Som::new(Lattice::grid(3, 4).unwrap(), 2, &Init::Random { low: 0.0, high: 1.0 }, None, 3)
            .unwrap()
            .with_labels(&["a", "b"]);
    let text = som.to_json().unwrap();
    assert_eq!(Som::from_json(&text, "m.json").unwrap(), som);
    let e = Som::from_json(&text.replacen("\"version\":1", "\"version\":9", 1), "m.json")
        .unwrap_err()
        .to_string();
    assert!(e.contains("version 9 is newer"), "{e}");
    let e = Som::from_json("{\"format\":", "m.json").unwrap_err().to_string();
    assert!(e.starts_with("m.json:") && e.contains("line"), "{e}");
    let e =
        Som::from_json(&text.replace("\"dim\":2", "\"dim\":3"), "m.json").unwrap_err().to_string();
    assert!(e.contains("map.weights: 24 values"), "{e}");
    let e =
        Som::from_json(&text.replace("\"kind\":\"square\"", "\"kind\":\"triangular\""), "m.json")
            .unwrap_err()
            .to_string();
    assert!(e.contains("unknown variant `triangular`"), "{e}");
}

#[test]
fn bad_settings_are_errors() {
    assert!(Som::new(
        Lattice::grid(2, 2).unwrap(),
        0,
        &Init::Random { low: 0.0, high: 1.0 },
        None,
        0
    )
    .is_err());
    assert!(Som::new(Lattice::grid(2, 2).unwrap(), 2, &Init::Samples, None, 0)
        .unwrap_err()
        .to_string()
        .contains("needs data"));
    assert!(Som::new(
        Lattice::grid(2, 2).unwrap(),
        2,
        &Init::Random { low: 1.0, high: 0.0 },
        None,
        0
    )
    .is_err());
    let mut som =
        Som::new(Lattice::grid(2, 2).unwrap(), 2, &Init::Random { low: 0.0, high: 1.0 }, None, 0)
            .unwrap();
    assert!(som.train(&[1.0, 2.0, 3.0], 10, &fig34_schedule(), Order::Cyclic).is_err());
    assert!(som.set_learning(&[true]).is_err());
    assert!(Lattice::grid(0, 3).is_err());
}

mod planning {
    use super::*;
    use neuromotor_robot::models;
    use neuromotor_som::motion::{MotionSampler, LABELS};
    use neuromotor_som::plan::*;

    pub(crate) fn motion_map() -> Som {
        let arm = models::sayers();
        let mut s = MotionSampler::new(&arm.chain).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let data: Vec<f64> = (0..8000).flat_map(|_| s.sample(&mut rng)).collect();
        let mut som = Som::new(Lattice::grid(20, 20).unwrap(), 4, &Init::Pca, Some(&data), 1)
            .unwrap()
            .with_labels(&LABELS);
        let sched = TrainSchedule {
            gain: Schedule::Exponential { from: 0.5, to: 0.001 },
            neighbourhood: Neighbourhood::square(3, 1),
        };
        som.train(&data, 60_000, &sched, Order::Random(2)).unwrap();
        som
    }

    #[test]
    fn planned_paths_are_collision_free_by_the_exact_check() {
        let arm = models::sayers();
        let som = motion_map();
        let mut geo = ArmGeometry::new(&arm.chain);
        let (mut solved, mut solvable) = (0, 0);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let s = MotionSampler::new(&arm.chain).unwrap();
        for _ in 0..30 {
            let obstacles = [Obstacle::Circle {
                center: [rng.random_range(0.6..1.6), rng.random_range(-1.0..1.0)],
                radius: rng.random_range(0.1..0.25),
            }];
            let from = s.random_posture(&mut rng);
            let goal_q = s.random_posture(&mut rng);
            let g = geo.points(&goal_q);
            let to = *g.last().unwrap();
            // The reference: a fine grid search over the joint limits, independent of the map.
            let optimum = grid_optimum(&arm.chain, from, to, &obstacles, 121);
            solvable += optimum.is_some() as usize;
            match plan(&som, &arm.chain, from, to, &obstacles, &PlanConfig::default()) {
                Ok(p) => {
                    solved += 1;
                    // Re-check independently, at a finer step than the planner's.
                    let c = path_clearance(&mut geo, &p.waypoints, &obstacles, 0.0005);
                    assert_eq!(p.collision_free, c > 0.0);
                    assert!(p.collision_free, "path touches the obstacle (clearance {c})");
                    let end = *geo.points(p.waypoints.last().unwrap()).last().unwrap();
                    assert!(
                        ((end[0] - to[0]).powi(2) + (end[1] - to[1]).powi(2)).sqrt() < 1e-9,
                        "ends at the goal"
                    );
                }
                // A problem the grid search cannot solve must be refused with a reason; one it
                // can solve may be missed only as the lattice's coarseness allows (below).
                Err(SomError::Plan(why)) => assert!(!why.to_string().is_empty()),
                Err(e) => panic!("{e}"),
            }
        }
        // Collision-freedom holds by construction; what the map is measured on is how many of
        // the solvable problems it solves.
        assert!(solvable >= 15, "the test poses too few solvable problems: {solvable}");
        assert!(solved * 10 >= solvable * 9, "{solved} of {solvable} solvable problems solved");
    }

    #[test]
    fn motion_maps_train_on_hexagonal_and_toroidal_lattices_and_plan_on_them() {
        use neuromotor_som::motion::{train_on, Start};
        let arm = models::sayers();
        let mut s = MotionSampler::new(&arm.chain).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let test: Vec<f64> = (0..400).flat_map(|_| s.sample(&mut rng)).collect();
        for (kind, torus) in [(LatticeKind::Hexagonal, false), (LatticeKind::Square, true)] {
            let lat = Lattice::new(&[20, 20], kind, torus).unwrap();
            let som = train_on(&mut s, lat, 30_000, Start::Random, 3, |_, _| {}).unwrap();
            assert_eq!(som.lattice().kind(), kind);
            assert_eq!(som.lattice().is_toroidal(), torus);
            // Ordered on its own lattice's adjacency (the six on a hexagonal one).
            let te = metrics::topographic_error(&som, &test, Connectivity::Eight);
            assert!(te < 0.15, "{kind:?} torus {torus}: topographic error {te}");
            // An open problem plans on it, end to end.
            let from = [0.0, 0.5];
            let to = *ArmGeometry::new(&arm.chain).points(&[0.6, 1.2]).last().unwrap();
            let p = plan(&som, &arm.chain, from, to, &[], &PlanConfig::default()).unwrap();
            assert!(p.collision_free && p.neurons.len() >= 2, "{kind:?}: {p:?}");
        }
        // A motion map is 2-D.
        let line = Lattice::new(&[20], LatticeKind::Square, false).unwrap();
        let e = train_on(&mut s, line, 10, Start::Random, 3, |_, _| {}).unwrap_err();
        assert!(e.to_string().contains("2-D"), "{e}");
    }

    #[test]
    fn impossible_problems_get_clear_messages() {
        let arm = models::sayers();
        let som = motion_map();
        let obstacle = [Obstacle::Circle { center: [1.0, 0.0], radius: 0.2 }];
        let e = plan(&som, &arm.chain, [0.0, 0.0], [0.0, 1.5], &obstacle, &PlanConfig::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("touches an obstacle"), "{e}");
        let e = plan(&som, &arm.chain, [1.0, 0.5], [3.0, 0.0], &[], &PlanConfig::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("out of the arm's reach"), "{e}");
        let e = plan(
            &som,
            &arm.chain,
            [1.0, 0.5],
            [1.0, -1.0],
            &[Obstacle::Circle { center: [1.0, -1.0], radius: 0.1 }],
            &PlanConfig::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("inside obstacle 0"), "{e}");
        let e = plan(
            &som,
            &arm.chain,
            [1.0, 0.5],
            [1.0, 1.0],
            &[Obstacle::Circle { center: [1.0, 1.0], radius: -1.0 }],
            &PlanConfig::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("obstacle 0 is invalid"), "{e}");
    }

    #[test]
    fn box_clearance_is_exact_for_simple_cases() {
        let b = Obstacle::Box { min: [0.0, 0.0], max: [1.0, 1.0] };
        assert!((b.clearance([2.0, 0.5], [3.0, 0.5]) - 1.0).abs() < 1e-12);
        assert_eq!(b.clearance([-1.0, 0.5], [2.0, 0.5]), 0.0, "passes through");
        assert_eq!(b.clearance([0.5, 0.5], [0.6, 0.6]), 0.0, "inside");
        let c = Obstacle::Circle { center: [0.0, 0.0], radius: 1.0 };
        assert!((c.clearance([-2.0, 2.0], [2.0, 2.0]) - 1.0).abs() < 1e-12);
    }
}

#[test]
fn planning_with_an_arm_that_is_not_2_link_is_an_error_not_a_panic() {
    let som =
        Som::new(Lattice::grid(3, 3).unwrap(), 4, &Init::Random { low: 0.0, high: 1.0 }, None, 1)
            .unwrap();
    let arm = neuromotor_robot::models::seven_dof();
    let e = neuromotor_som::plan::plan(
        &som,
        &arm.chain,
        [0.0, 0.0],
        [1.0, 1.0],
        &[],
        &Default::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("2-joint planar arm"), "{e}");
}

#[test]
fn issue_14_a_joint_that_cannot_move_is_an_error_for_a_motion_map_not_a_panic() {
    use neuromotor_robot::{models, Limits};
    let mut chain = models::sayers().chain;
    let mut joints = chain.joints().to_vec();
    joints[1].limits = Some(Limits { lower: 0.4, upper: 0.4, effort: 1.0, velocity: 1.0 });
    chain = neuromotor_robot::Chain::new("stuck", "base", joints, chain.links().to_vec()).unwrap();
    let e = neuromotor_som::motion::MotionSampler::new(&chain).unwrap_err().to_string();
    assert!(e.contains("joint 1 cannot move"), "{e}");
}

#[test]
fn issue_14_a_file_of_another_kind_is_not_a_map_file() {
    let e = neuromotor_som::Som::from_json(
        r#"{"format":"neuromotor-inverse-dynamics","version":2,"model":{}}"#,
        "m.json",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("m.json") && e.contains("not a map file"), "{e}");
}

#[test]
fn issue_14_a_failed_save_leaves_no_temporary_file() {
    use neuromotor_som::{Init, Lattice, Som};
    let dir = tempfile::tempdir().unwrap();
    let som =
        Som::new(Lattice::grid(2, 2).unwrap(), 2, &Init::Random { low: 0.0, high: 1.0 }, None, 1)
            .unwrap();
    // The target is a directory: the rename fails.
    let target = dir.path().join("taken");
    std::fs::create_dir(&target).unwrap();
    assert!(som.save(&target).is_err());
    let left: Vec<_> =
        std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left, vec![std::ffi::OsString::from("taken")], "{left:?}");
    som.save(dir.path().join("ok.json")).unwrap();
    assert!(Som::load(dir.path().join("ok.json")).is_ok());
}

mod local_linear {
    use super::*;

    fn gauss(g: f64, s: Schedule) -> TrainSchedule {
        TrainSchedule {
            gain: Schedule::Constant(g),
            neighbourhood: Neighbourhood { shape: Shape::Gaussian, size: s },
        }
    }

    #[test]
    fn a_local_linear_map_learns_a_linear_function_exactly() {
        // y = M u + b on a 3-D lattice, 3 inputs → 2 outputs.
        let m = [[0.7, -1.2, 0.3], [2.0, 0.1, -0.5]];
        let b = [0.25, -1.0];
        let f = |u: &[f64]| -> [f64; 2] {
            [0, 1].map(|k| b[k] + (0..3).map(|j| m[k][j] * u[j]).sum::<f64>())
        };
        let lat = Lattice::new(&[3, 3, 3], LatticeKind::Square, false).unwrap();
        let som = Som::new(lat, 3, &Init::Random { low: 0.0, high: 1.0 }, None, 4).unwrap();
        let mut llm = LocalLinearMap::new(som, 2).unwrap();
        let sched = LlmSchedule {
            input: gauss(0.05, Schedule::Exponential { from: 1.5, to: 0.3 }),
            output: gauss(0.3, Schedule::Constant(0.7)),
            jacobian: gauss(0.3, Schedule::Constant(0.7)),
        };
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let total = 20_000;
        for t in 0..total {
            let u: Vec<f64> = (0..3).map(|_| rng.random_range(0.0..1.0)).collect();
            llm.learn(&u, &f(&u), t, total, &sched);
        }
        let mut out = [0.0; 2];
        let mut worst = 0.0f64;
        for _ in 0..500 {
            let u: Vec<f64> = (0..3).map(|_| rng.random_range(0.0..1.0)).collect();
            llm.output(&u, Blend::Winner, &mut out);
            let y = f(&u);
            worst = worst.max((out[0] - y[0]).abs()).max((out[1] - y[1]).abs());
        }
        assert!(worst < 1e-6, "largest error {worst}");
        for r in 0..llm.len() {
            for k in 0..2 {
                for j in 0..3 {
                    assert!((llm.jacobian(r)[k * 3 + j] - m[k][j]).abs() < 1e-6);
                }
            }
        }
    }

    #[test]
    fn the_jacobians_make_a_nonlinear_function_far_better_than_the_outputs_alone() {
        let f = |u: &[f64]| [(3.0 * u[0]).sin() * u[1]];
        let som = Som::new(
            Lattice::grid(8, 8).unwrap(),
            2,
            &Init::Random { low: 0.4, high: 0.6 },
            None,
            2,
        )
        .unwrap();
        let mut llm = LocalLinearMap::new(som, 1).unwrap();
        let sched = LlmSchedule {
            input: gauss(0.1, Schedule::Exponential { from: 3.0, to: 0.5 }),
            output: gauss(0.2, Schedule::Exponential { from: 2.0, to: 0.3 }),
            jacobian: gauss(0.2, Schedule::Exponential { from: 2.0, to: 0.3 }),
        };
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let total = 30_000;
        for t in 0..total {
            let u = [rng.random_range(0.0..1.0), rng.random_range(0.0..1.0)];
            llm.learn(&u, &f(&u), t, total, &sched);
        }
        let (mut with_a, mut theta_only) = (0.0, 0.0);
        let mut out = [0.0];
        for _ in 0..1000 {
            let u = [rng.random_range(0.0..1.0), rng.random_range(0.0..1.0)];
            let s = llm.output(&u, Blend::Winner, &mut out);
            with_a += (out[0] - f(&u)[0]).powi(2);
            theta_only += (llm.theta(s)[0] - f(&u)[0]).powi(2);
        }
        assert!(with_a < 0.1 * theta_only, "{with_a} vs {theta_only}");
    }

    #[test]
    fn the_hierarchy_looks_up_the_outer_then_the_inner_winner() {
        let outer = Som::new(
            Lattice::new(&[2, 2, 2], LatticeKind::Square, false).unwrap(),
            4,
            &Init::Random { low: 0.0, high: 1.0 },
            None,
            1,
        )
        .unwrap();
        let inner = Som::new(
            Lattice::grid(3, 3).unwrap(),
            2,
            &Init::Random { low: 0.0, high: 1.0 },
            None,
            2,
        )
        .unwrap();
        let mut h = Hierarchy::new(
            LocalLinearMap::new(outer, 3).unwrap(),
            LocalLinearMap::new(inner, 2).unwrap(),
        );
        // Give each inner map its own weights so that the two-step lookup matters.
        for s in 0..8 {
            let w: Vec<f64> = (0..18).map(|k| ((k * 7 + s * 3) % 11) as f64 / 10.0).collect();
            *h.inner_mut(s).map_mut() =
                Som::new(Lattice::grid(3, 3).unwrap(), 2, &Init::Given(w), None, 0).unwrap();
        }
        assert!(h.validate().is_ok());
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for _ in 0..200 {
            let u: Vec<f64> = (0..4).map(|_| rng.random_range(0.0..1.0)).collect();
            let v: Vec<f64> = (0..2).map(|_| rng.random_range(0.0..1.0)).collect();
            let (s, t) = h.lookup(&u, &v);
            assert_eq!(s, h.outer().map().winner(&u));
            assert_eq!(t, h.inner(s).map().winner(&v));
        }
        assert_eq!(h.neurons(), 8 + 8 * 9);
    }

    #[test]
    fn the_coarse_to_fine_lookup_finds_the_full_search_winner_at_a_fraction_of_the_cost() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let data: Vec<f64> = (0..8000).map(|_| rng.random_range(0.0..1.0)).collect();
        let sched = |from: f64| TrainSchedule {
            gain: Schedule::Exponential { from: 0.5, to: 0.01 },
            neighbourhood: Neighbourhood {
                shape: Shape::Gaussian,
                size: Schedule::Exponential { from, to: 0.5 },
            },
        };
        let mut fine = Som::new(
            Lattice::grid(40, 40).unwrap(),
            2,
            &Init::Random { low: 0.4, high: 0.6 },
            None,
            1,
        )
        .unwrap();
        fine.train(&data, 40_000, &sched(10.0), Order::Random(2)).unwrap();
        let mut coarse = Som::new(
            Lattice::grid(8, 8).unwrap(),
            2,
            &Init::Random { low: 0.4, high: 0.6 },
            None,
            3,
        )
        .unwrap();
        coarse.train(&data, 20_000, &sched(3.0), Order::Random(4)).unwrap();
        let c2f = CoarseToFine::from_data(coarse, &fine, &data, 2).unwrap();
        let test: Vec<f64> = (0..4000).map(|_| rng.random_range(0.0..1.0)).collect();
        let (mut agree, mut cost) = (0, 0);
        for x in test.chunks_exact(2) {
            agree += (c2f.winner(&fine, x) == fine.winner(x)) as usize;
            cost += c2f.cost(x);
        }
        let share = agree as f64 / 2000.0;
        let mean_cost = cost as f64 / 2000.0;
        assert!(share > 0.97, "winners agree on {share}");
        assert!(mean_cost < 0.25 * 1600.0, "mean cost {mean_cost}");
    }

    #[test]
    fn a_large_map_trained_piecewise_through_subsections_stays_ordered() {
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let data: Vec<f64> = (0..8000).map(|_| rng.random_range(0.0..1.0)).collect();
        let mut coarse = Som::new(
            Lattice::grid(8, 8).unwrap(),
            2,
            &Init::Random { low: 0.4, high: 0.6 },
            None,
            3,
        )
        .unwrap();
        coarse
            .train(
                &data,
                20_000,
                &TrainSchedule {
                    gain: Schedule::Exponential { from: 0.5, to: 0.01 },
                    neighbourhood: Neighbourhood {
                        shape: Shape::Gaussian,
                        size: Schedule::Exponential { from: 3.0, to: 0.5 },
                    },
                },
                Order::Random(4),
            )
            .unwrap();
        let fine_lat = Lattice::grid(40, 40).unwrap();
        let start = CoarseToFine::interpolate(&coarse, &fine_lat).unwrap();
        let mut fine = Som::new(fine_lat.clone(), 2, &Init::Given(start), None, 0).unwrap();
        let c2f = CoarseToFine::proportional(coarse, &fine_lat, 3).unwrap();
        let sched = TrainSchedule {
            gain: Schedule::Exponential { from: 0.2, to: 0.01 },
            neighbourhood: Neighbourhood {
                shape: Shape::Gaussian,
                size: Schedule::Exponential { from: 1.5, to: 0.5 },
            },
        };
        c2f.train_piecewise(&mut fine, &data, 40_000, &sched, Order::Random(5)).unwrap();
        let te = metrics::topographic_error(&fine, &data, Connectivity::Eight);
        let qe = metrics::quantization_error(&fine, &data);
        assert!(te < 0.05, "topographic error {te}");
        assert!(qe < 0.02, "quantization error {qe}");
        // A wrong fine size is refused, not indexed out of bounds.
        let mut small = Som::new(
            Lattice::grid(10, 10).unwrap(),
            2,
            &Init::Random { low: 0.0, high: 1.0 },
            None,
            0,
        )
        .unwrap();
        assert!(c2f.train_piecewise(&mut small, &data, 10, &sched, Order::Cyclic).is_err());
    }
}

#[test]
fn the_weight_cache_gives_weight_at_s_numbers_to_the_bit() {
    use neuromotor_som::{LatticeKind, Neighbourhood, Schedule, Shape, WeightCache};
    let lattices = [
        Lattice::new(&[9, 11], LatticeKind::Square, false).unwrap(),
        Lattice::new(&[9, 11], LatticeKind::Square, true).unwrap(),
        Lattice::new(&[40], LatticeKind::Square, false).unwrap(),
        Lattice::new(&[5, 6, 7], LatticeKind::Square, true).unwrap(),
        Lattice::new(&[8, 9], LatticeKind::Hexagonal, false).unwrap(),
        // Squared distances past the cache's 512 entries.
        Lattice::new(&[60, 60], LatticeKind::Square, false).unwrap(),
    ];
    let mut checked = 0;
    for lat in &lattices {
        for shape in [Shape::Gaussian, Shape::Bubble, Shape::Triangle] {
            for size in [0.0, 0.4, 1.3, 2.5, 9.0] {
                let nb = Neighbourhood { shape, size: Schedule::Constant(size) };
                for c in [0, lat.len() / 2, lat.len() - 1] {
                    let cc = lat.coords(c);
                    let mut cache = WeightCache::new();
                    let mut from_each = Vec::new();
                    nb.each_weight(lat, c, size, |i, _, h| from_each.push((i, h)));
                    let mut k = 0;
                    lat.window_at(c, nb.reach(size), |i, ci| {
                        let want = nb.weight_at(lat, (c, cc), (i, ci), size);
                        // Twice: computed, then remembered.
                        for _ in 0..2 {
                            let got = cache.weight_at(&nb, lat, (c, cc), (i, ci), size);
                            assert_eq!(got.to_bits(), want.to_bits(), "{shape:?} {size} {c}→{i}");
                        }
                        assert_eq!(from_each[k], (i, want));
                        k += 1;
                        checked += 1;
                    });
                    assert_eq!(k, from_each.len());
                }
            }
        }
    }
    assert!(checked > 10_000, "{checked}");
}
