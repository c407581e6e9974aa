//! Experiment-level tests: reproducibility and the claims the reports make.

use neuromotor_experiments::{dynamics, find, Context, NoProgress, Scale, EXPERIMENTS};

#[test]
fn data_sets_are_found_in_the_context_s_folders_in_order() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    std::fs::create_dir_all(a.join("icub-arm-dynamics")).unwrap();
    std::fs::create_dir_all(&b).unwrap();
    std::fs::write(b.join("x.csv"), "q1\n").unwrap();
    let dirs = [a.clone(), b.clone()];
    let ctx = Context { data_dirs: &dirs, ..Context::new(&NoProgress, 1) };
    assert_eq!(ctx.find_data("icub-arm-dynamics"), Some(a.join("icub-arm-dynamics")));
    assert_eq!(ctx.find_data("x.csv"), Some(b.join("x.csv")));
    assert_eq!(ctx.find_data("missing.csv"), None);
    assert_eq!(Context::new(&NoProgress, 1).find_data("x.csv"), None);
}

/// `v` without the fields that measure the machine rather than the run (the same rule as
/// `.ci/same-results.py`).
fn without_timings(v: &serde_json::Value) -> serde_json::Value {
    use serde_json::Value;
    let timing = |k: &str| {
        ["predict_micros", "fit_seconds", "four_controller_wall", "speed_ratio", "wall_time"]
            .contains(&k)
            || ["mean_plan_ms", "seconds", "wall", "ms"].contains(&k)
            || k.contains("wall")
            || k.ends_with("_ms")
            || k.ends_with("_seconds")
    };
    match v {
        Value::Object(m) => Value::Object(
            m.iter()
                .filter(|(k, _)| !timing(k))
                .map(|(k, x)| (k.clone(), without_timings(x)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.iter().map(without_timings).collect()),
        x => x.clone(),
    }
}

#[test]
fn same_seed_same_results() {
    // Every experiment, cut short (Scale::Smoke), run twice on one thread and once on three:
    // identical results.json, timings aside. CI does the same at full scale with `reproduce`.
    for e in EXPERIMENTS {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let ctx = Context { scale: Scale::Smoke, ..Context::new(&NoProgress, 7) };
            let out =
                pool.install(|| (e.run)(&ctx)).unwrap_or_else(|err| panic!("{}: {err}", e.name));
            without_timings(&out.results)
        };
        let one = run(1);
        assert_eq!(one, run(1), "{}: two runs on one thread differ", e.name);
        assert_eq!(one, run(3), "{}: one thread and three differ", e.name);
    }
}

#[test]
fn a_different_seed_gives_different_results() {
    // The comparison above can fail: the results do depend on the seed.
    let run = |seed| {
        let ctx = Context { scale: Scale::Smoke, ..Context::new(&NoProgress, seed) };
        without_timings(&(find("tsuji-arm").unwrap().run)(&ctx).unwrap().results)
    };
    assert_ne!(run(7), run(8));
}

#[test]
fn registry_names_are_unique_and_found() {
    for e in EXPERIMENTS {
        assert_eq!(find(e.name).unwrap().name, e.name);
        assert_eq!(EXPERIMENTS.iter().filter(|x| x.name == e.name).count(), 1);
    }
}

#[test]
fn dynamics_report_backs_its_claims() {
    let r = dynamics::run(&Context::new(&NoProgress, 1)).unwrap();
    assert!(r.closed_form.max_abs_error < 1e-12);
    for e in r.energy.iter().filter(|e| e.integrator == neuromotor_robot::Integrator::Rk4) {
        assert!(e.max_relative_drift < 1e-6, "{} {}: {}", e.arm, e.plant, e.max_relative_drift);
    }
    for t in &r.round_trips {
        // The report's goal, 1e-12 N·m (measured: 5.4e-14 at worst).
        assert!(t.max_aba_rnea_error < 1e-12 && t.max_regressor_error < 1e-12, "{t:?}");
        assert!(t.base_parameters < t.standard_parameters);
    }
    // The SM²-like arm: friction takes more than 30 % of the drive effort on every joint, and
    // its lowest elastic mode lies below 10 Hz (under half the 25 Hz control rate).
    assert!(r.sm2.friction_share.iter().all(|&s| s > 0.3), "{:?}", r.sm2.friction_share);
    assert!(
        r.sm2.modes_stretched_hz[0] < 10.0 && r.sm2.modes_stretched_hz[0] > 1.0,
        "{:?}",
        r.sm2.modes_stretched_hz
    );
    // With the elbow bent the modes move (the inertia the springs see changes with posture)
    // and the lowest stays below half the loop rate, as the README's row says.
    let (bent, stretched) = (&r.sm2.modes_bent_hz, &r.sm2.modes_stretched_hz);
    assert_eq!(bent.len(), 3);
    assert!(bent[0] > 1.0 && bent[0] < 12.5, "{bent:?}");
    assert!(
        bent.iter().zip(stretched).any(|(a, b)| (a - b).abs() > 0.1),
        "{bent:?} vs {stretched:?}"
    );
    // Semi-implicit Euler drifts as a first-order method does (≥ 1e-4, far above RK4's on the
    // same arm), and stays bounded (symplectic: no blow-up over the 10 s swing).
    for e in
        r.energy.iter().filter(|e| e.integrator == neuromotor_robot::Integrator::SemiImplicitEuler)
    {
        let rk4 = r
            .energy
            .iter()
            .find(|x| {
                x.arm == e.arm
                    && x.plant == e.plant
                    && x.integrator == neuromotor_robot::Integrator::Rk4
            })
            .unwrap();
        assert!(
            e.max_relative_drift >= 1e-4 && e.max_relative_drift < 0.5,
            "{} {}",
            e.arm,
            e.max_relative_drift
        );
        assert!(e.max_relative_drift > 1e3 * rk4.max_relative_drift, "{}", e.arm);
    }
}

mod tsuji_table1 {
    use neuromotor_experiments::tsuji_table1::*;
    use neuromotor_experiments::NoProgress;

    #[test]
    fn parallel_rows_give_the_same_results_as_serial() {
        let a = all_runs(3, 200, true, &NoProgress).unwrap();
        let b = all_runs(3, 200, false, &NoProgress).unwrap();
        assert_eq!(serde_json::to_value(&a).unwrap(), serde_json::to_value(&b).unwrap());
    }

    #[test]
    fn the_table1_summary_names_each_row_by_its_numbers() {
        let rows = rows();
        let stat = |it: f64, rms: f64| RowStats {
            success: 100.0,
            mean_iterations: Some(it),
            mean_grid_rms: Some(rms),
        };
        // Every row at 500 iterations, RMS 1; D 10×2 at 439 and 1.9: none faster, all better.
        let stats: Vec<Vec<RowStats>> = rows
            .iter()
            .map(|r| {
                let s = if r.kind == 'D' { stat(439.0, 1.9) } else { stat(500.0, 1.0) };
                vec![s.clone(), s.clone(), s]
            })
            .collect();
        let mut r =
            Table1Results { rows, stats, runs: vec![], slices: vec![], sensitivity: vec![] };
        let t = summary_text(&r);
        assert!(
            t.contains("0 of 10 preorganized rows need fewer") && t.contains("faster none"),
            "{t}"
        );
        assert!(t.contains("and not for none"), "{t}");
        r.stats[0][0].mean_iterations = Some(100.0);
        r.stats[0][0].mean_grid_rms = Some(3.0);
        let t = summary_text(&r);
        assert!(t.contains("1 of 10") && t.contains("faster A sin, cos (2+2) 10×1;"), "{t}");
        assert!(t.contains("not for A sin, cos (2+2) 10×1"), "{t}");
    }

    #[test]
    fn bias_free_type_d_with_one_hidden_layer_never_fits_eq5() {
        let rows = rows();
        let d1 = rows.iter().position(|r| r.kind == 'D' && r.hidden_layers == 1).unwrap();
        for k in 0..10 {
            let (run, _) =
                train_one(&rows[d1], d1, Method::DeltaBarDelta, k, 1, MAX_ITERATIONS, DBD).unwrap();
            assert!(!run.converged, "trial {k} converged with E = {}", run.final_error);
            // Not a matter of iterations: the symmetry y(x) + y(−x) = 2 y(0) bounds E from below.
            assert!(run.final_error > 1e-2, "{}", run.final_error);
        }
    }

    #[test]
    fn preorganized_type_c_fits_and_interpolates_better_than_sigmoid_only() {
        let rows = rows();
        let c = rows.iter().position(|r| r.kind == 'C' && r.functions.len() == 6).unwrap();
        let d2 = rows.iter().position(|r| r.kind == 'D' && r.hidden_layers == 2).unwrap();
        let mut c_rms = Vec::new();
        let mut d_rms = Vec::new();
        for k in 0..5 {
            let (rc, _) =
                train_one(&rows[c], c, Method::LevenbergMarquardt, k, 1, 200, DBD).unwrap();
            let (rd, _) =
                train_one(&rows[d2], d2, Method::LevenbergMarquardt, k, 1, 200, DBD).unwrap();
            if rc.converged {
                c_rms.push(rc.grid_rms);
            }
            if rd.converged {
                d_rms.push(rd.grid_rms);
            }
        }
        assert!(c_rms.len() >= 3 && d_rms.len() >= 3, "{c_rms:?} {d_rms:?}");
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        assert!(mean(&c_rms) < mean(&d_rms), "C {c_rms:?} vs D {d_rms:?}");
    }
}

mod sayers {
    use neuromotor_experiments::sayers::*;
    use neuromotor_robot::models;
    use neuromotor_som::motion::MotionSampler;
    use rand::SeedableRng;

    #[test]
    fn the_prior_knowledge_start_reaches_the_same_quality_sooner() {
        let arm = models::sayers();
        let mut s = MotionSampler::new(&arm.chain).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let test: Vec<f64> = (0..500).flat_map(|_| s.sample(&mut rng)).collect();
        let (_, random) = motion_map(1, false, &[], &test).unwrap();
        let (_, prior) = motion_map(1, true, &[], &test).unwrap();
        let target = 1.05 * random.curve.last().unwrap().1;
        let reach = |c: &Curve| c.iter().find(|x| x.1 <= target).map(|x| x.0).unwrap();
        assert!(
            reach(&prior.curve) < reach(&random.curve),
            "prior {} vs random {}",
            reach(&prior.curve),
            reach(&random.curve)
        );
        // Both maps order themselves.
        assert!(random.curve.last().unwrap().2 < 0.05 && prior.curve.last().unwrap().2 < 0.05);
    }

    #[test]
    fn the_two_arm_map_carries_one_arms_posture_to_the_others() {
        let r = two_arms::two_arms(3, 6000, 400).unwrap();
        let te = r.curve.last().unwrap().2;
        assert!(te < 0.1, "{te}");
        // Looked up by arm A alone, the neuron's arm-B posture lands near the point: far
        // closer than B's mean posture, and the two tips agree at every neuron's own weights.
        assert!(r.transfer[0] < 0.3 * r.baseline, "{:?} vs {}", r.transfer, r.baseline);
        assert!(r.coincidence < 0.02, "{}", r.coincidence);
        assert!(two_arms::text(&r).contains("carries one arm's posture"));
    }

    #[test]
    fn coverage_counts_the_joint_space_a_map_leaves_out() {
        use neuromotor_som::{Init, Lattice, Som};
        let lim = [(-1.0, 1.0), (0.0, 2.0)];
        let n = MOTION_MAP;
        let grid: Vec<f64> = (0..n * n)
            .flat_map(|i| {
                let (r, c) = ((i / n) as f64 / (n - 1) as f64, (i % n) as f64 / (n - 1) as f64);
                [-1.0 + 2.0 * r, 2.0 * c, 0.0, 0.0]
            })
            .collect();
        let map = |w: Vec<f64>| {
            Som::new(Lattice::grid(n, n).unwrap(), 4, &Init::Given(w), None, 0).unwrap()
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        use rand::Rng;
        let test: Vec<f64> = (0..2000)
            .flat_map(|_| [rng.random_range(-1.0..1.0), rng.random_range(0.0..2.0), 0.0, 0.0])
            .collect();
        let radius = lattices::coverage_radius(lim);
        let even = lattices::coverage(&map(grid.clone()), &test, radius);
        assert!(even > 0.999, "{even}");
        // The same grid squeezed into the lower half of θ1: half the space is left out.
        let half: Vec<f64> =
            grid.chunks(4).flat_map(|w| [-1.0 + (w[0] + 1.0) / 2.0, w[1], 0.0, 0.0]).collect();
        let c = lattices::coverage(&map(half), &test, radius);
        assert!((c - 0.5).abs() < 0.06, "{c}");
    }

    #[test]
    fn doubled_edge_gain_unorders_an_ordered_map_at_a_high_gain() {
        let arm = models::sayers();
        let mut s = MotionSampler::new(&arm.chain).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let test: Vec<f64> = (0..500).flat_map(|_| s.sample(&mut rng)).collect();
        let (ordered, _) = motion_map(1, false, &[], &test).unwrap();
        let runs = lattices::edge_runs(&ordered, &ordered, 1, 12_000, &test).unwrap();
        let l = lattices::Lattices { edge: runs, ..Default::default() };
        let (plain, doubled) = lattices::pair(&l, false, 0.5).unwrap();
        // The report measures 0.121 against 0.073 over 20,000 trials; the only difference
        // between the two runs is the edges' gain.
        let (a, b) = (lattices::final_te(plain), lattices::final_te(doubled));
        assert!(b > a + lattices::ORDER_LOST, "doubled {b} vs plain {a}");
        assert!(lattices::edge_text(&l).contains("at gain 0.5: topographic error"));
    }

    #[test]
    fn the_spacing_spread_of_an_even_grid_is_zero() {
        let n = SQUARE_MAP;
        let even: Vec<f64> =
            (0..n * n).flat_map(|i| [(i / n) as f64 / 9.0, (i % n) as f64 / 9.0]).collect();
        assert!(spacing_cv(&even, n) < 1e-12);
        let mut uneven = even.clone();
        uneven[0] = 0.05;
        assert!(spacing_cv(&uneven, n) > 0.01);
    }

    #[test]
    fn summed_turning_measures_a_paths_bends() {
        assert_eq!(turning(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]), 0.0);
        let right = turning(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [2.0, 1.0]]);
        assert!((right - std::f64::consts::PI).abs() < 1e-12, "{right}");
    }
}

mod newton_xu {
    use neuromotor_experiments::newton_xu::*;

    #[test]
    fn feedback_error_learning_beats_pid_on_the_rigid_arm() {
        let r = tsuji_arm(1, 300.0).unwrap();
        let (pid, nn) = (&r.mse[1].1, &r.mse[2].1);
        // The report (seed 1) measures 21× and 45× lower; the bound keeps half of the smaller.
        for j in 0..2 {
            assert!(nn[j] < 0.1 * pid[j], "joint {j}: NN {} vs PID {}", nn[j], pid[j]);
        }
    }

    #[test]
    fn feedback_error_learning_beats_pid_on_the_flexible_arm() {
        let s = Sm2Setup::default();
        let pid = sm2_controller("PID", &s, 1, 1).unwrap();
        let nn = sm2_controller("PID + NN", &s, 2, 1).unwrap();
        let (a, b): (f64, f64) = (pid.mse.iter().sum(), nn.mse.iter().sum());
        // The report (seed 1) measures 14× lower; the bound keeps half of that, and the
        // learning curve falls.
        assert!(b < 0.15 * a, "NN {b} vs PID {a}");
        let first: f64 = nn.learning_curve.first().unwrap().1.iter().sum();
        let last: f64 = nn.learning_curve.last().unwrap().1.iter().sum();
        assert!(last < first, "{first} → {last}");
        assert!(!nn.diverged);
        // §4.1: the networks take over the feedback's work — the mean |feedback| of the last
        // training chunk is well below the first's on every joint (the report measures 73–87 %
        // less; the paper 65 %). The PID run keeps no such curve.
        assert_eq!(nn.feedback_curve.len(), 10);
        let (f0, f1) = (&nn.feedback_curve[0].1, &nn.feedback_curve[9].1);
        for j in 0..3 {
            assert!(f1[j] < 0.6 * f0[j], "joint {j}: {} → {}", f0[j], f1[j]);
        }
        assert!(pid.feedback_curve.is_empty());
    }
}

mod tsuji_arm {
    use neuromotor_experiments::tsuji_arm::*;
    use neuromotor_experiments::tsuji_ito::*;
    use neuromotor_nn::{LevenbergMarquardt, TrainConfig};

    #[test]
    fn least_squares_recovers_the_true_parameters_on_noise_free_data() {
        let data = arm_data_with(3, false, false);
        let ls = least_squares(&data);
        let truth: Vec<f64> = true_weights().iter().flatten().filter_map(|v| *v).collect();
        for (a, b) in ls.iter().zip(&truth) {
            assert!((a - b).abs() < 1e-10, "{ls:?} vs {truth:?}");
        }
        // Training the ten output weights of the Fig. 4 network finds the same solution.
        let (mut net, out) = preorganized(1, false).unwrap();
        let inputs = data.inputs.clone();
        let d = neuromotor_nn::Dataset::new(6, 2, inputs, data.targets.clone()).unwrap();
        LevenbergMarquardt::default()
            .train(&mut net, &d, &TrainConfig { max_iterations: 50, ..TrainConfig::default() })
            .unwrap();
        for (a, b) in output_weights(&net, &out, false).iter().zip(&truth) {
            assert!((a - b).abs() < 1e-8, "{a} vs {b}");
        }
        assert!(normalized_error(&net, &data) < 1e-16);
    }

    #[test]
    fn the_sigmoid_baseline_has_105_weights_and_the_preorganized_layer_ten() {
        assert_eq!(sigmoid_only(1).unwrap().n_trainable(), 105);
        assert_eq!(preorganized(1, false).unwrap().0.n_trainable(), 10);
        assert_eq!(preorganized(1, true).unwrap().0.n_trainable(), 10 + 14 + 91);
    }

    #[test]
    fn g_on_unseen_data_and_stage_one_behave_as_stated() {
        let teach = arm_data(11);
        let val = arm_data(12);
        let (mut net, out) = preorganized(2, true).unwrap();
        let (h, _) = train(&mut net, &teach, &val, 300, Some(&out)).unwrap();
        // Stage 1 is least squares: delta-bar-delta on the ten weights converges to the closed form.
        let (mut s1, o1) = preorganized(2, false).unwrap();
        train(&mut s1, &teach, &val, 2000, None).unwrap();
        for (a, b) in output_weights(&s1, &o1, false).iter().zip(least_squares(&teach)) {
            assert!((a - b).abs() < 1e-6, "{a} vs {b}");
        }
        // The training error falls once the hidden layer joins.
        assert!(h.train[299] < h.train[STAGE2_AT - 1]);
        assert_eq!(h.g.len(), 300);
    }

    #[test]
    fn without_unmodelled_friction_the_preorganized_network_learns_far_faster() {
        let (teach, val) = (arm_data_with(21, true, false), arm_data_with(22, true, false));
        let (mut pre, out) = preorganized(3, true).unwrap();
        let (hp, _) = train(&mut pre, &teach, &val, 400, Some(&out)).unwrap();
        let mut sig = sigmoid_only(3).unwrap();
        let (hs, _) = train(&mut sig, &teach, &val, 400, None).unwrap();
        let (p, s) = (hp.to_005.unwrap(), hs.to_005.unwrap_or(400));
        assert!(3 * p < s, "preorganized {p} vs sigmoid-only {s} iterations to E < 0.05");
    }

    #[test]
    fn a_frozen_sign_subnet_learns_the_coulomb_term_and_stays_frozen() {
        use neuromotor_experiments::tsuji_arm::subnet::{frozen_subnet, text, CoulombUnit};
        let held: Vec<_> = (0..3).map(|k| arm_data(40 + k)).collect();
        let f = frozen_subnet(1, &arm_data(31), &arm_data(32), &held, ITERATIONS).unwrap();
        assert!(f.subnet.rms_away < 0.05, "{:?}", f.subnet.rms_away);
        let run = |u| f.runs.iter().find(|r| r.unit == u).unwrap();
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let (none, sub) = (run(CoulombUnit::None), run(CoulombUnit::FrozenSubnet));
        // The subnet's weights did not move, and the unit it gives carries the friction the
        // network without it cannot: the report measures 0.0126 against 0.0474.
        assert!(sub.subnet_unchanged);
        assert!(mean(&sub.heldout) < 0.6 * mean(&none.heldout), "{sub:?} vs {none:?}");
        assert!(sub.coulomb.iter().all(|c| *c > 0.1), "{:?}", sub.coulomb);
        assert!(text(&f).contains("lowers the held-out error"));
    }
}

mod inverse_dynamics {
    use neuromotor_experiments::inverse_dynamics::*;
    use neuromotor_experiments::tsuji_ito::arm_data;
    use neuromotor_experiments::{Context, NoProgress};
    use neuromotor_invdyn::compare::Method;

    #[test]
    fn the_automatic_layer_is_fig_4_with_the_papers_weights() {
        let (units, ranks, unpruned) = automatic_layer(&arm_data(1001)).unwrap();
        assert_eq!(units.len(), 10);
        assert_eq!(ranks, vec![(6, 6, 6), (4, 4, 4)]);
        assert!(unpruned > units.len());
        for u in &units {
            let paper = u.paper_weight.unwrap_or_else(|| panic!("{} matches no unit", u.name));
            assert!(
                (u.model_weight - paper).abs() < 1e-12,
                "{}: {} vs {paper}",
                u.name,
                u.model_weight
            );
        }
    }

    #[test]
    fn friction_columns_and_the_residual_network_each_beat_the_rigid_body_layer() {
        let t = tyings(&Context::new(&NoProgress, 1)).unwrap();
        let e = |label: &str| t.iter().find(|r| r.label.starts_with(label)).unwrap();
        let rigid = e("base, rigid body only").held_out_error;
        assert!(e("base + friction").held_out_error < 0.2 * rigid, "{t:?}");
        assert!(e("preorganized: base").held_out_error < 0.6 * rigid, "{t:?}");
        assert_eq!(e("consistent").consistent, Some(true));
    }

    #[test]
    fn delan_characters_are_fitted_far_below_delans_error() {
        let dirs = [std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data"))];
        let ctx = Context { data_dirs: &dirs, ..Context::new(&NoProgress, 1) };
        let (_, runs) = delan(&ctx, &[Method::Known, Method::Mlp]).unwrap().unwrap();
        let known = runs.iter().find(|r| r.method == "known-functions").unwrap();
        assert!(known.mse < 1e-6 * DELAN_MSE, "{known:?}");
        let mlp = runs.iter().find(|r| r.method == "mlp").unwrap();
        // Measured 8.0e-4 (the report); the bound leaves 25 %.
        assert!(mlp.mse < 1.0e-3, "{mlp:?}");
    }
}

/// Report sentences are computed: a perturbed result changes them.
mod claims {
    use neuromotor_experiments::{Better, Claim, Verdict};

    fn claim(paper: f64, ours: f64, better: Better) -> Claim {
        Claim::stated("p", "c", "", "", true, "s").with_numbers(paper, ours, better)
    }

    /// The verdict rule, both sides of every boundary: a factor of two, in the claim's favour
    /// without limit, a failed statement whatever the number, a number that is not finite.
    #[test]
    fn the_verdict_rule_has_both_sides_of_each_boundary() {
        use Better::*;
        use Verdict::*;
        for (paper, ours, better, v) in [
            (1.0, 2.0, Lower, Reproduces),
            (1.0, 2.01, Lower, Partly),
            (1.0, 0.01, Lower, Reproduces),
            (1.0, 0.5, Higher, Reproduces),
            (1.0, 0.49, Higher, Partly),
            (1.0, 100.0, Higher, Reproduces),
            (1.0, 0.5, Near, Reproduces),
            (1.0, 0.49, Near, Partly),
            (1.0, 2.01, Near, Partly),
            (1.0, f64::NAN, Near, Partly),
        ] {
            assert_eq!(claim(paper, ours, better).verdict(), v, "{paper} {ours} {better:?}");
        }
        let mut c = claim(1.0, 1.0, Near);
        c.holds = false;
        assert_eq!(c.verdict(), DoesNot);
        assert_eq!(Claim::stated("p", "c", "", "", true, "s").verdict(), Reproduces);
    }

    /// The front page's thumbnail is the key figure where the report has it, else its first
    /// figure (a misnamed key never leaves a broken image), and none without figures.
    #[test]
    fn the_thumbnail_is_a_figure_the_report_has() {
        use neuromotor_experiments::{Block, Figure, Report, Section};
        let fig = |n: &str| Block::Figure(Figure { name: n.into(), ..Figure::default() });
        let mut r = Report {
            sections: vec![Section { heading: "s".into(), blocks: vec![fig("a"), fig("b")] }],
            ..Report::default()
        };
        assert_eq!(r.thumbnail(), Some("a"));
        r.key_figure = Some("b".into());
        assert_eq!(r.thumbnail(), Some("b"));
        r.key_figure = Some("curves".into());
        assert_eq!(r.thumbnail(), Some("a"));
        assert_eq!(Report::default().thumbnail(), None);
    }
}

mod computed_text {
    use neuromotor_experiments::newton_xu::calibrated::Calibrated;
    use neuromotor_experiments::newton_xu::faults::FaultRun;
    use neuromotor_experiments::newton_xu::training::{
        endpoint_spread, endpoint_text, feedback_text,
    };
    use neuromotor_experiments::newton_xu::{
        calibrated_text, faults_text, findings_text, summary_text, ControllerRun, NewtonXuResults,
        RigidResults, Sm2Setup,
    };

    fn run(label: &str, mse: f64, diverged: bool, speed: f64) -> ControllerRun {
        ControllerRun {
            label: label.into(),
            mse: vec![mse; 3],
            learning_curve: vec![],
            speed_ratio: speed,
            wall_time: 1.0,
            trace: vec![],
            diverged,
            feedback_curve: vec![],
        }
    }

    fn results(exp2: f64, scaled_diverged: bool, speed: f64, wall: f64) -> NewtonXuResults {
        NewtonXuResults {
            setup: Sm2Setup::default(),
            runs: vec![
                run("PD", 4.0, false, speed),
                run("PID", 1.0, false, speed),
                run("PID + NN (Experiment I)", 0.1, false, speed),
                run(
                    "PID + recurrent NN, (1 − z⁻¹²)/12 literal (Experiment II)",
                    exp2,
                    false,
                    speed,
                ),
                run("PID + recurrent NN, 12 · (1 − z⁻¹²)/12 scaled", 1.0, scaled_diverged, speed),
            ],
            rigid: RigidResults { mse: vec![], train_time: 1.0, speed_ratio: 1.0 },
            four_controller_wall: wall,
            calibrated: Calibrated {
                gains: [0.2, 0.7, 0.7],
                base_friction: 2.0,
                evaluations: 1,
                runs: ["PD", "PID", "PID + NN", "Exp II"]
                    .iter()
                    .zip([
                        [0.1342, 0.0064, 0.0089],
                        [0.0350, 0.0012, 0.0030],
                        [0.05, 0.0004, 0.0010],
                        [0.0046, 0.0001, 0.0005],
                    ])
                    .map(|(l, m)| ControllerRun { mse: m.to_vec(), ..run(l, 0.0, false, speed) })
                    .collect(),
                spread: vec![],
                friction_split: vec![],
                base_joint: Default::default(),
            },
            dual_rate: vec![],
            faults: ["sensor NaN", "spike"]
                .iter()
                .map(|f| FaultRun {
                    fault: f.to_string(),
                    duration: 1.0,
                    finite: true,
                    max_torque_share: 0.5,
                    guard_tripped: false,
                    peak_deviation: 0.02,
                    recovery: Some(1.5),
                    tracking_ratio: 1.01,
                })
                .collect(),
            endpoints: Default::default(),
            imex: None,
        }
    }

    #[test]
    fn the_loop_tick_goal_is_judged_on_the_integrator_it_names() {
        use neuromotor_experiments::newton_xu::ImexCheck;
        let mut r = results(0.1, true, 500.0, 5.0);
        let imex = |speed| ImexCheck {
            imex_max_rad: 4.6e-3,
            rk4_max_rad: 1e-6,
            fine_step: 1e-4,
            run: ControllerRun {
                speed_ratio: speed,
                ..run("PID + NN, ImexEuler", 0.1, false, speed)
            },
        };
        r.imex = Some(imex(36_000.0));
        let t = findings_text(&r);
        assert!(
            t.contains("500× the paper's real time on the report's RK4 plant")
                && t.contains("36000× with the plant on ImexEuler"),
            "{t}"
        );
        assert!(
            t.contains("within 4.6e-3 rad of RK4") && t.contains("ImexEuler at 20 ms: met"),
            "{t}"
        );
        r.imex = Some(imex(9_000.0));
        assert!(findings_text(&r).contains("ImexEuler at 20 ms: not met"));
    }

    #[test]
    fn the_calibrated_rows_spread_over_seeds_is_reported() {
        let mut r = results(0.1, true, 500.0, 5.0);
        assert!(!calibrated_text(&r).contains("further seeds"));
        r.calibrated.spread = vec![vec![0.02, 0.0005, 0.001], vec![0.05, 0.0003, 0.004]];
        let t = calibrated_text(&r);
        assert!(t.contains("Over 2 further seeds the PID + NN row spans joint 0 2.00e-2–5.00e-2 (1 of 2 worse than PID's 3.50e-2)"), "{t}");
        assert!(t.contains("joint 2 1.00e-3–4.00e-3 (1 of 2 worse"), "{t}");
    }

    #[test]
    fn the_newton_xu_summary_follows_the_runs() {
        let mut r = results(0.1, true, 500.0, 5.0);
        r.runs[2].mse = vec![0.05; 3];
        let t = summary_text(&r);
        assert!(t.contains("falls by an order of magnitude or more (20× lower)"), "{t}");
        assert!(t.contains("against PID, on every joint"), "{t}");
        // The calibrated plant's PID + NN row has joint 0 above PID's (0.05 vs 0.035).
        assert!(t.contains("leave joint 0 (1.4× PID's) worse than PID alone"), "{t}");
        r.runs[2].mse = vec![0.5, 0.5, 1.5];
        let t = summary_text(&r);
        assert!(
            t.contains("falls 1.2×, less than an order")
                && t.contains("worse on joint 2 (1.5× PID's)"),
            "{t}"
        );
        r.calibrated.runs[2].mse = vec![0.01, 0.0004, 0.0010];
        assert!(summary_text(&r).contains("better on every joint"));
    }

    /// The front page's verdicts on Newton & Xu follow the runs: the learned feedforward's cut
    /// of PID's error reproduces the paper's 85 % (within a factor of two), partly reproduces
    /// at a tenth of it, and does not when it makes things worse; the calibrated plant's joint
    /// 0 claim turns with its row, carrying the measured reason when it fails.
    #[test]
    fn the_newton_xu_claims_follow_the_runs() {
        use neuromotor_experiments::{newton_xu::claims, Verdict};
        let verdict = |r: &NewtonXuResults, start: &str| {
            let c = claims(r);
            let c =
                c.iter().find(|c| c.claim.starts_with(start)).unwrap_or_else(|| panic!("{start}"));
            (c.verdict(), c.reason.clone())
        };
        let nn = "Learned feedforward";
        let mut r = results(0.1, true, 500.0, 5.0);
        assert_eq!(verdict(&r, nn).0, Verdict::Reproduces);
        r.runs[2].mse = vec![0.92; 3];
        assert_eq!(verdict(&r, nn).0, Verdict::Partly);
        r.runs[2].mse = vec![1.5; 3];
        let (v, why) = verdict(&r, nn);
        assert_eq!(v, Verdict::DoesNot);
        assert!(why.contains("the learned feedforward cuts PID's by -50 %"), "{why}");
        let cal = "On the plant as the paper's PD row";
        // Joint 0: 0.05 against PID's 0.035.
        assert_eq!(verdict(&r, cal).0, Verdict::DoesNot);
        r.calibrated.runs[2].mse = vec![0.0101, 0.0004, 0.0010];
        assert_eq!(verdict(&r, cal), (Verdict::Reproduces, String::new()));
    }

    #[test]
    fn the_feedback_share_sentence_follows_the_runs() {
        let mut r = results(0.1, true, 500.0, 5.0);
        r.runs[2].feedback_curve = vec![
            (60.0, vec![10.0, 4.0, 2.0]),
            (300.0, vec![5.0, 2.0, 1.0]),
            (600.0, vec![3.5, 1.4, 0.7]),
        ];
        let t = feedback_text(&r);
        assert!(
            t.contains("falls by 65 %, 65 %, 65 %") && t.contains("reproduces the paper's 65 %"),
            "{t}"
        );
        r.runs[2].feedback_curve[2].1 = vec![8.0, 3.6, 1.9];
        let t = feedback_text(&r);
        assert!(t.contains("falls as the paper's does but not by its 65 %"), "{t}");
        r.runs[2].feedback_curve[2].1 = vec![11.0, 3.6, 2.5];
        let t = feedback_text(&r);
        assert!(t.contains("does not fall") && t.contains("Joint(s) 0, 2 end with more"), "{t}");
    }

    #[test]
    fn the_critical_difference_rule_removes_small_moves_from_the_scheme_itself() {
        let e = endpoint_spread(600, 5).unwrap();
        // Without the rule, draws that move no joint past its critical difference do occur;
        // the rule refuses every one of them, so the mean move grows on every joint.
        assert!(e.small_without > 0.05, "{e:?}");
        assert_eq!(e.small_with, 0.0, "{e:?}");
        for j in 0..3 {
            assert!(e.mean_with[j] > e.mean_without[j], "joint {j}: {e:?}");
            let total: f64 = e.with_rule[j].iter().sum();
            assert!((total - 1.0).abs() < 1e-9, "{total}");
        }
        let t = endpoint_text(&e);
        assert!(t.contains("the rule does what the paper says"), "{t}");
        let mut broken = e.clone();
        broken.small_with = broken.small_without;
        assert!(endpoint_text(&broken).contains("removes no small moves"));
    }

    #[test]
    fn the_faults_sentence_follows_the_runs() {
        let mut r = results(0.1, true, 500.0, 5.0);
        let t = faults_text(&r);
        assert!(
            t.contains("Under 2 faults every torque sent stayed finite (and within its limit"),
            "{t}"
        );
        assert!(
            t.contains("the divergence guard did not trip")
                && t.contains("after every fault the arm came back"),
            "{t}"
        );
        r.faults[1].guard_tripped = true;
        r.faults[0].max_torque_share = 1.2;
        r.faults[0].recovery = None;
        let t = faults_text(&r);
        assert!(t.contains("left its limits or was not finite under: sensor NaN"), "{t}");
        assert!(t.contains("the divergence guard tripped under: spike"), "{t}");
        assert!(
            t.contains("did not come back within 0.01 rad of the fault-free run after: sensor NaN"),
            "{t}"
        );
    }

    #[test]
    fn newton_xu_findings_follow_the_numbers() {
        let base = findings_text(&results(0.1, true, 500.0, 5.0));
        assert!(base.contains("cuts PD's error by 75 %") && base.contains("does not:"), "{base}");
        assert!(base.contains("drove its network past the divergence guard"), "{base}");
        assert!(
            base.contains("goal 10000× with the plant on ImexEuler at 20 ms: not met")
                && base.contains("goal < 10 s: met"),
            "{base}"
        );
        let better = findings_text(&results(0.04, false, 20_000.0, 12.0));
        assert!(better.contains("reproduces the paper's gain: -60 %"), "{better}");
        assert!(better.contains("trained without tripping the divergence guard"), "{better}");
        assert!(
            better.contains("goal 10000× with the plant on ImexEuler at 20 ms: met")
                && better.contains("goal < 10 s: not met"),
            "{better}"
        );
        // The calibrated rows: PD matched; PID + NN j0 is 5× the paper's, the rest equal.
        let mut r = results(0.1, true, 500.0, 5.0);
        let t = calibrated_text(&r);
        assert!(t.contains("matches the paper's PD row within 15 % on every joint"), "{t}");
        assert!(t.contains("not for: PID + NN j0 (4.95×)"), "{t}");
        r.calibrated.runs[0].mse[1] *= 1.5;
        let t = calibrated_text(&r);
        assert!(
            t.contains("does not match the paper's PD row within 15 % on joint 1 (1.50×"),
            "{t}"
        );
    }

    /// The friction split's sentence: which term stops joint 0 learning follows the runs, as
    /// does whether PD alone can break the Coulomb level free and whether the PD row tells the
    /// terms apart.
    /// The dual rate's sentence follows its runs: the reduction, the comparison with the single
    /// loop and the joints left worse.
    #[test]
    fn the_dual_rate_sentence_follows_the_runs() {
        use neuromotor_experiments::newton_xu::dual_rate_text;
        let mut r = results(0.1, true, 500.0, 5.0);
        let mse = |m: [f64; 3]| ControllerRun { mse: m.to_vec(), ..run("x", 0.0, false, 1.0) };
        r.runs[1] = mse([1e-3, 1e-3, 1e-3]);
        r.runs[2] = mse([1e-4, 1e-4, 1e-4]);
        r.dual_rate = vec![mse([1e-3, 1e-3, 1e-3]), mse([6e-5, 6e-5, 6e-5])];
        let t = dual_rate_text(&r);
        assert!(
            t.contains(
                "by 94 % (every joint better), about as much as on the single 25 Hz loop (90 %"
            ),
            "{t}"
        );
        r.dual_rate[1] = mse([2e-3, 1e-4, 1e-4]);
        let t = dual_rate_text(&r);
        assert!(t.contains("by 27 % (joint 0 worse), less than on the single"), "{t}");
        r.dual_rate.clear();
        assert_eq!(dual_rate_text(&r), "");
    }

    #[test]
    fn the_friction_split_names_the_term_its_runs_point_to() {
        use neuromotor_experiments::newton_xu::calibrated::{BaseJoint, FrictionCase};
        use neuromotor_experiments::newton_xu::friction_split_text;
        let case = |label: &str, v: f64, c: f64, learning: [f64; 3], misfit: f64| FrictionCase {
            label: label.into(),
            viscous: v,
            coulomb: c,
            pd: vec![0.12, 0.006, 0.009],
            pd_misfit: misfit,
            pid: vec![0.13, 0.002, 0.002],
            learning: learning.iter().map(|&x| vec![x, 0.0002, 0.0003]).collect(),
        };
        let mut c = Calibrated {
            gains: [0.0625, 0.7, 0.7],
            base_friction: 16.0,
            evaluations: 1,
            runs: vec![],
            spread: vec![],
            friction_split: vec![
                case("as calibrated", 16.0, 16.0, [0.5, 0.2, 0.06], 0.022),
                case("Coulomb at the model's value", 16.0, 1.0, [0.03, 0.02, 0.07], 0.050),
                case("viscous at the model's value", 1.0, 16.0, [0.17, 0.2, 0.1], 0.021),
            ],
            base_joint: BaseJoint { coulomb: 40.0, kp: 2.5, largest_move: 0.9 },
        };
        let t = friction_split_text(&c);
        assert!(t.contains("The Coulomb term is what stops joint 0 learning"), "{t}");
        assert!(t.contains("1.54× PID's (2 of 3 seeds worse) as calibrated"), "{t}");
        assert!(t.contains("0.23× PID's (0 of 3 seeds worse) with the Coulomb term"), "{t}");
        assert!(t.contains("only at a 16.0 rad error, 18× the largest test move"), "{t}");
        assert!(t.contains("cannot tell the terms apart"), "{t}");
        // The runs the other way round: the viscous term is named.
        let (a, b) = (c.friction_split[1].learning.clone(), c.friction_split[2].learning.clone());
        (c.friction_split[1].learning, c.friction_split[2].learning) = (b, a);
        let t = friction_split_text(&c);
        assert!(t.contains("The viscous term is what stops joint 0 learning"), "{t}");
        // Joint 0 learning as calibrated; a gain that breaks the Coulomb level within a move;
        // a PD row that separates the terms.
        c.friction_split[0].learning = vec![vec![0.01, 0.0, 0.0]; 3];
        c.base_joint.kp = 100.0;
        c.friction_split[1].pd_misfit = 0.9;
        let t = friction_split_text(&c);
        assert!(t.contains("Joint 0 learns on the calibrated plant"), "{t}");
        assert!(t.contains("PD balances it at a 0.40 rad error, within the largest"), "{t}");
        assert!(t.contains("tells the terms apart"), "{t}");
    }

    #[test]
    fn sayers_square_sentence_follows_the_numbers() {
        use neuromotor_experiments::sayers::square_text;
        let q = |k: usize, t: usize| {
            if t == 40_000 {
                (0.10 + 0.005 * k as f64, 0.0)
            } else {
                (0.0, 0.0)
            }
        };
        let paper = square_text(q, &[Some(20_000), Some(5_000), Some(5_000)], &[0.2, 0.3, 0.2]);
        assert!(paper.contains("about the same"), "{paper}");
        assert!(
            paper.contains("faster, as the paper says")
                && paper.contains("less even, as the paper says"),
            "{paper}"
        );
        let ours = square_text(q, &[Some(4_000), Some(11_000), None], &[0.3, 0.2, 0.2]);
        assert!(
            ours.contains("after 11000 trials, gain 0.01 after 4000 trials — not faster"),
            "{ours}"
        );
        assert!(ours.contains("not less even"), "{ours}");
        assert!(square_text(q, &[None, Some(9), None], &[0.1, 0.2, 0.1])
            .contains("faster, as the paper says"));
        // The line is 20 %: 19 % apart is "about the same", 25 % apart is not.
        let at = |spread: f64| {
            square_text(
                move |k, t| {
                    if t == 40_000 {
                        ([0.10, 0.10 * (1.0 + spread), 0.10][k], 0.0)
                    } else {
                        (0.0, 0.1)
                    }
                },
                &[None; 3],
                &[0.0; 3],
            )
        };
        assert!(at(0.19).contains("about the same"), "{}", at(0.19));
        assert!(
            at(0.25).contains("different quantization errors (0.100, 0.125, 0.100"),
            "{}",
            at(0.25)
        );
    }

    #[test]
    fn tsuji_sentences_follow_the_numbers() {
        use neuromotor_experiments::tsuji_arm::{differs_text, run};
        use neuromotor_experiments::{Context, NoProgress};
        let (mut r, _) = run(&Context::new(&NoProgress, 1)).unwrap();
        let text = differs_text(&r);
        r.to_005[0].0 = r.to_005[1].0 * 0.5;
        let flipped = differs_text(&r);
        assert_ne!(text, flipped);
        assert!(flipped.contains("learning speed reproduces too"), "{flipped}");
        r.table3[0] = r.table3[1].iter().map(|v| v * 2.0).collect();
        let t = differs_text(&r);
        assert!(t.contains("generalizes no better"), "{t}");
        // Each finding sits in the list its numbers put it in.
        let does_not = t.split("What does not:").nth(1).unwrap();
        assert!(does_not.contains("generalizes no better"), "{t}");
        r.minima[0] = (10, 1900);
        let t = differs_text(&r);
        assert!(t.split("What does not:").nth(1).unwrap().contains("G(k)"), "{t}");
        // The weights' sentence: the data's least squares against the arm's parameters.
        use neuromotor_experiments::tsuji_arm::weights_text;
        let w = weights_text(&r);
        assert!(w.contains("does not recover"), "{w}");
        r.weights.1 = r.weights.3.clone();
        assert!(weights_text(&r).contains("recovers the physical parameters"));
    }
}

#[test]
fn faults_in_the_loop_keep_the_torque_finite_and_within_its_limits() {
    use neuromotor_experiments::newton_xu::{faults::faults, Sm2Setup};
    // 60 s of training (the report: 600 s), then every fault.
    let runs = faults(&Sm2Setup::default(), 1, 60.0).unwrap();
    assert_eq!(runs.len(), 8);
    for r in &runs {
        // Finite under every fault (a NaN reading must not reach the torque); the share of
        // the limit is not asserted: the controller clamps to it.
        assert!(r.finite, "{r:?}");
        assert!(r.tracking_ratio.is_finite() && r.peak_deviation.is_finite(), "{r:?}");
    }
    let by = |p: &str| runs.iter().find(|r| r.fault.starts_with(p)).unwrap();
    // A NaN reading is held, not learnt from: the guard does not trip.
    assert!(!by("sensor NaN").guard_tripped, "{:?}", by("sensor NaN"));
    // Brief faults are recovered from: back on the fault-free run within seconds.
    for f in ["spike", "stalled ticks", "encoder glitch"] {
        assert!(by(f).recovery.is_some_and(|t| t < 10.0), "{:?}", by(f));
    }
}

#[test]
fn real_arms_equal_pinocchio() {
    // Eight makers' URDFs, full trees (the Panda's fingers, the Robotiq's mimics) and locked
    // models: RNEA, the mass matrix and ABA against Pinocchio's tables, to 1e-12 relative.
    let arms = dynamics::real_arms::compare().unwrap();
    assert_eq!(arms.len(), 8);
    for a in &arms {
        assert!(a.states >= 12 && a.joints >= 6, "{a:?}");
        // The report's goal (measured: 2.2e-15 at worst).
        assert!(a.rnea < 1e-12 && a.mass < 1e-12 && a.aba < 1e-12, "{a:?}");
    }
}

mod learn {
    use neuromotor_experiments::learn::{learn, LearnArm, LearnConfig, PlantKind};

    fn short(plant: PlantKind) -> LearnConfig {
        LearnConfig { plant, train_seconds: 300.0, test_moves: 6, ..LearnConfig::default() }
    }

    #[test]
    fn the_networks_learn_on_a_5_joint_arm_and_the_run_is_seeded() {
        let arm = LearnArm::builtin("reach5").unwrap();
        let a = learn(&arm, &short(PlantKind::Ours)).unwrap();
        eprintln!("reach5, 300 s: {:.1} %, share {:.2}", a.improvement_percent, a.network_share);
        assert!(a.diverged.is_none());
        assert!(a.improvement_percent > 20.0, "{a:?}");
        assert!(a.network_share > 0.2, "{a:?}");
        let b = learn(&arm, &short(PlantKind::Ours)).unwrap();
        assert_eq!(a.fel_rms, b.fel_rms);
        assert_eq!(a.pid_rms, b.pid_rms);
        let c = learn(&arm, &LearnConfig { seed: 2, ..short(PlantKind::Ours) }).unwrap();
        assert_ne!(a.fel_rms, c.fel_rms);
        // The test moves have their own seed: PID alone sees the same test under any seed
        // but for the sensors' noise.
        for (x, y) in a.pid_rms.iter().zip(&c.pid_rms) {
            assert!((x / y - 1.0).abs() < 0.05, "{x} {y}");
        }
    }

    #[test]
    fn bad_settings_and_a_missing_mujoco_are_clear_errors() {
        let arm = LearnArm::builtin("tsuji-ito").unwrap();
        for (cfg, field) in [
            (LearnConfig { rate_hz: 0.0, ..LearnConfig::default() }, "rate_hz"),
            (LearnConfig { rate_hz: 5000.0, ..LearnConfig::default() }, "rate_hz"),
            (LearnConfig { test_moves: 0, ..LearnConfig::default() }, "test_moves"),
            (LearnConfig { train_seconds: f64::NAN, ..LearnConfig::default() }, "train_seconds"),
            (LearnConfig { learning_rate: -1.0, ..LearnConfig::default() }, "learning_rate"),
        ] {
            let e = learn(&arm, &cfg).unwrap_err().to_string();
            assert!(e.contains(field), "{e}");
        }
        if !PlantKind::Mujoco.available() {
            let e = learn(&arm, &short(PlantKind::Mujoco)).unwrap_err().to_string();
            assert!(e.contains("no MuJoCo") && e.contains("--features mujoco"), "{e}");
        }
        let e = LearnArm::from_urdf(std::path::Path::new("/nonexistent/arm.urdf")).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/arm.urdf"), "{e}");
    }
}
