//! Inverse-dynamics learning: the automatic preorganized layer, tyings, joint training,
//! random features and log reading.

use nalgebra::{DMatrix, Vector3};
use neuromotor_invdyn::log::{
    read_csv, validation_rows, ColumnMap, Derivative, ReadOptions, Split,
};
use neuromotor_invdyn::*;
use std::str::FromStr;

use neuromotor_nn::{generalization_index, Activation};
use neuromotor_robot::{models, rnea, Chain, Workspace};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const EPS: f64 = 0.01;

/// Random states within the limits, and their torques `rnea + armature q̈ + viscous q̇ +
/// Coulomb tanh(q̇/ε)` from the chain's own parameters, plus `extra(x)`.
fn samples(
    chain: &Chain,
    gravity: &Vector3<f64>,
    rows: usize,
    seed: u64,
    extra: &dyn Fn(&[f64], &mut [f64]),
) -> Samples {
    let n = chain.dof();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let lim = chain.position_limits();
    let mut ws = Workspace::new(chain);
    let (mut x, mut y) = (Vec::new(), Vec::new());
    let mut tau = vec![0.0; n];
    for _ in 0..rows {
        let q: Vec<f64> =
            (0..n).map(|i| rng.random_range(lim[i].0.max(-3.0)..lim[i].1.min(3.0))).collect();
        let qd: Vec<f64> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
        let qdd: Vec<f64> = (0..n).map(|_| rng.random_range(-3.0..3.0)).collect();
        rnea(chain, &mut ws, &q, &qd, &qdd, gravity, &mut tau).unwrap();
        for (i, j) in chain.joints().iter().enumerate() {
            tau[i] += j.armature() * qdd[i]
                + j.friction.viscous * qd[i]
                + j.friction.coulomb * (qd[i] / EPS).tanh();
        }
        let row: Vec<f64> = q.iter().chain(&qd).chain(&qdd).copied().collect();
        extra(&row, &mut tau);
        x.extend_from_slice(&row);
        y.extend_from_slice(&tau);
    }
    Samples { dof: n, outputs: n, x, y }
}

fn none(_: &[f64], _: &mut [f64]) {}

fn layer(chain: &Chain, gravity: &Vector3<f64>, terms: Terms, tying: Tying) -> KnownLayer {
    layer_with(chain, gravity, terms, tying, false)
}

fn layer_with(
    chain: &Chain,
    gravity: &Vector3<f64>,
    terms: Terms,
    tying: Tying,
    prune_zero: bool,
) -> KnownLayer {
    KnownLayer::new(LayerSpec {
        source: LayerSource::RigidBody {
            chain: Box::new(chain.clone()),
            gravity: [gravity.x, gravity.y, gravity.z],
        },
        terms,
        tying,
        seed: 3,
        prune_zero,
    })
    .unwrap()
}

fn rank(m: &DMatrix<f64>) -> usize {
    let sv = m.clone().svd(false, false).singular_values;
    let max = sv.max();
    sv.iter().filter(|&&s| s > 1e-9 * max).count()
}

/// Tsuji & Ito's hand-built units of Fig. 4 / Table 2 for joint `j` at state `x`.
fn hand_built(j: usize, x: &[f64]) -> Vec<f64> {
    let (q2, qd1, qd2, qdd1, qdd2) = (x[1], x[2], x[3], x[4], x[5]);
    let (c2, s2) = (q2.cos(), q2.sin());
    if j == 0 {
        vec![qdd1, qdd2, c2 * qdd1, c2 * qdd2, s2 * qd2 * qd2, s2 * qd1 * qd2]
    } else {
        vec![qdd1, qdd2, c2 * qdd1, s2 * qd1 * qd1]
    }
}

/// Ranks of (automatic units of joint `j`, hand-built units, both together).
fn span_ranks(l: &KnownLayer, data: &Samples, j: usize) -> (usize, usize, usize) {
    let names = l.names();
    let mut lw = l.workspace();
    let mut d = vec![0.0; l.design_len()];
    let units: Vec<usize> =
        (0..l.width()).filter(|&u| names[u].starts_with(&format!("tau{}:", j + 1))).collect();
    let rows = data.len();
    let (mut a, mut h) = (DMatrix::zeros(rows, units.len()), DMatrix::zeros(rows, 6 - 2 * j));
    for r in 0..rows {
        l.design(&mut lw, data.row(r), &mut d);
        for (c, &u) in units.iter().enumerate() {
            a[(r, c)] = d[u];
        }
        for (c, v) in hand_built(j, data.row(r)).into_iter().enumerate() {
            h[(r, c)] = v;
        }
    }
    let mut both = DMatrix::zeros(rows, a.ncols() + h.ncols());
    both.columns_mut(0, a.ncols()).copy_from(&a);
    both.columns_mut(a.ncols(), h.ncols()).copy_from(&h);
    (rank(&a), rank(&h), rank(&both))
}

/// The chain without friction or armature.
fn rigid_only(chain: &Chain) -> Chain {
    let mut joints = chain.joints().to_vec();
    for j in &mut joints {
        j.friction = Default::default();
        j.rotor_inertia = 0.0;
    }
    Chain::new(chain.name(), chain.base_name(), joints, chain.links().to_vec()).unwrap()
}

#[test]
fn the_automatic_layer_of_the_tsuji_ito_arm_spans_the_hand_built_one() {
    let arm = models::tsuji_ito();
    let data = samples(&rigid_only(&arm.chain), &arm.gravity, 300, 1, &none);
    // Keeping only the parameters the model has (the forearm's centre of mass lies on its
    // axis, as the paper assumes): the paper's Fig. 4 — six units for τ1, four for τ2 —
    // spanning the same function space as the hand-built units.
    let l = layer_with(&arm.chain, &arm.gravity, Terms::NONE, Tying::Free, true);
    let names = l.names();
    assert_eq!(l.width(), 10, "{names:?}");
    assert_eq!(names.iter().filter(|n| n.starts_with("tau1:")).count(), 6, "{names:?}");
    for j in 0..2 {
        let k = 6 - 2 * j;
        assert_eq!(span_ranks(&l, &data, j), (k, k, k), "joint {j}");
    }
    // The weights least squares finds on noise-free data are the combinations of p1, p2, p3
    // the arm implies (Fig. 8), and they reproduce the torques exactly.
    let theta = l.least_squares(&data).unwrap();
    let truth = l.nominal_weights().unwrap();
    for (a, b) in theta.iter().zip(&truth) {
        assert!((a - b).abs() < 1e-9 * b.abs().max(1e-3), "{theta:?} vs {truth:?}");
    }
    // Without that assumption (a centre of mass anywhere in the plane) the layer is larger —
    // sin q2 joins cos q2 in every product — and contains the hand-built space.
    let l = layer(&arm.chain, &arm.gravity, Terms::NONE, Tying::Free);
    assert_eq!(l.width(), 16, "{:?}", l.names());
    for j in 0..2 {
        let (a, h, both) = span_ranks(&l, &data, j);
        assert_eq!((h, both), (6 - 2 * j, a), "joint {j}");
    }
}

#[test]
fn least_squares_recovers_every_built_in_arms_parameters_on_noise_free_data() {
    for m in models::all() {
        let mut chain = m.chain.clone();
        // Distinct friction per joint, so that every per-joint column is exercised.
        let mut joints = chain.joints().to_vec();
        for (i, j) in joints.iter_mut().enumerate() {
            j.friction.viscous = 0.2 + 0.1 * i as f64;
            j.friction.coulomb = 0.5 + 0.05 * i as f64;
            j.friction.stribeck = None;
        }
        chain = Chain::new(chain.name(), chain.base_name(), joints, chain.links().to_vec())
            .unwrap()
            .with_tool(*m.chain.tool())
            .unwrap();
        let data = samples(&chain, &m.gravity, 40 * chain.dof() + 200, 2, &none);
        let terms = Terms { coulomb: Coulomb::Tanh { smoothing: EPS }, ..Terms::default() };
        let base = layer(&chain, &m.gravity, terms, Tying::Base);
        let theta = base.least_squares(&data).unwrap();
        let truth = base.nominal_weights().unwrap();
        let scale = truth.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        for (k, (a, b)) in theta.iter().zip(&truth).enumerate() {
            assert!(
                (a - b).abs() < 1e-8 * scale,
                "{}: base parameter {} = {a} vs {b}",
                m.name,
                base.names()[k]
            );
        }
        // Tied to the standard parameters: the same base combinations, and the parameters
        // the data cannot see stay at the model's own values.
        let phys = layer(&chain, &m.gravity, terms, Tying::Physical);
        let phi = phys.least_squares(&data).unwrap();
        let nominal = phys.nominal_standard().unwrap();
        let pb = phys.weights_of_standard(&phi).unwrap();
        for (a, b) in pb.iter().zip(&truth) {
            assert!((a - b).abs() < 1e-8 * scale, "{}: {a} vs {b}", m.name);
        }
        for (a, b) in phi.iter().zip(nominal) {
            assert!((a - b).abs() < 1e-6 * scale, "{}: standard {a} vs {b}", m.name);
        }
    }
}

#[test]
fn random_state_samples_are_seeded_and_are_the_models_torques() {
    let m = models::seven_dof();
    let a = Samples::random_states(&m.chain, &m.gravity, 50, 1.5, 3).unwrap();
    assert_eq!(a, Samples::random_states(&m.chain, &m.gravity, 50, 1.5, 3).unwrap());
    assert_ne!(a, Samples::random_states(&m.chain, &m.gravity, 50, 1.5, 4).unwrap());
    assert_eq!((a.len(), a.dof, a.outputs), (50, 7, 7));
    assert!(a.x.iter().all(|v| v.abs() <= 1.5));
    let mut ws = Workspace::new(&m.chain);
    let mut tau = [0.0; 7];
    let r = a.row(17);
    rnea(&m.chain, &mut ws, &r[..7], &r[7..14], &r[14..], &m.gravity, &mut tau).unwrap();
    assert_eq!(&tau[..], a.target(17));
}

#[test]
fn a_generic_layer_fits_a_planar_arm_under_gravity_exactly() {
    let arm = models::tsuji_ito();
    let g = Vector3::new(0.0, -9.81, 0.0); // in the plane of motion
    let data = samples(&arm.chain, &g, 400, 4, &none);
    let l = KnownLayer::new(LayerSpec {
        source: LayerSource::Generic { dof: 2, outputs: 2, basis: GenericBasis::Full },
        terms: Terms { coulomb: Coulomb::Tanh { smoothing: EPS }, ..Terms::default() },
        tying: Tying::Free,
        seed: 1,
        prune_zero: false,
    })
    .unwrap();
    let m = Preorganized::fit(Some(l), None, &data, None, &TrainSpec::default()).unwrap();
    let test = samples(&arm.chain, &g, 100, 5, &none);
    let e = nmse(&test.y, &m.predict(&test.x).unwrap(), 2);
    assert!(e.iter().all(|v| *v < 1e-18), "{e:?}");
    // Tied weights need the arm's model.
    let err = KnownLayer::new(LayerSpec {
        source: LayerSource::Generic { dof: 2, outputs: 2, basis: GenericBasis::Full },
        terms: Terms::NONE,
        tying: Tying::Base,
        seed: 1,
        prune_zero: false,
    })
    .unwrap_err();
    assert!(err.to_string().contains("needs its model"), "{err}");
}

#[test]
fn least_squares_reports_parameters_the_data_do_not_excite() {
    let m = models::tsuji_ito();
    // The elbow never moves: its parameters cannot be told apart from the shoulder's.
    let mut x = Vec::new();
    let mut y = Vec::new();
    let mut ws = Workspace::new(&m.chain);
    for k in 0..200 {
        let t = k as f64 * 0.05;
        let (q, qd, qdd) = ([t.sin(), 0.3], [t.cos(), 0.0], [-t.sin(), 0.0]);
        let mut tau = [0.0; 2];
        rnea(&m.chain, &mut ws, &q, &qd, &qdd, &m.gravity, &mut tau).unwrap();
        x.extend(q.iter().chain(&qd).chain(&qdd));
        y.extend(tau);
    }
    let data = Samples { dof: 2, outputs: 2, x, y };
    for tying in [Tying::Base, Tying::Free] {
        let err = layer(&m.chain, &m.gravity, Terms::NONE, tying).least_squares(&data).unwrap_err();
        // The error is typed: a caller gets the parameters it cannot identify, not a sentence.
        let InvdynError::NotIdentifiable { parameters, .. } = &err else { panic!("{err}") };
        assert!(!parameters.is_empty(), "{err}");
        assert!(err.to_string().contains("not identifiable"), "{err}");
    }
    // Too few rows for the parameters.
    let few = data.select(&[0]);
    let e = layer(&m.chain, &m.gravity, Terms::default(), Tying::Base)
        .least_squares(&few)
        .unwrap_err()
        .to_string();
    assert!(e.contains("too few"), "{e}");
}

/// Torque the rigid-body layer cannot express.
fn unmodelled(x: &[f64], tau: &mut [f64]) {
    tau[0] += 0.4 * (2.0 * x[0]).sin() * x[3];
    tau[1] += 0.3 * (x[0] - x[1]).cos();
}

fn fit_arm(tying: Tying, residual: Option<&ResidualSpec>, spec: &TrainSpec) -> (Preorganized, f64) {
    let arm = models::tsuji_ito();
    let train = samples(&arm.chain, &arm.gravity, 300, 6, &unmodelled);
    let val = samples(&arm.chain, &arm.gravity, 100, 7, &unmodelled);
    let test = samples(&arm.chain, &arm.gravity, 200, 8, &unmodelled);
    let l = layer(&arm.chain, &arm.gravity, Terms::NONE, tying);
    let m = Preorganized::fit(Some(l), residual, &train, Some(&val), spec).unwrap();
    let e = nmse(&test.y, &m.predict(&test.x).unwrap(), 2);
    (m, e.iter().sum::<f64>() / 2.0)
}

fn small() -> ResidualSpec {
    ResidualSpec { hidden: vec![16], activation: Activation::Tanh }
}

#[test]
fn joint_training_learns_what_the_model_lacks_from_the_least_squares_start() {
    let spec = TrainSpec {
        optimizer: OptimizerKind::Adam { lr: 3e-3 },
        iterations: 400,
        stopping: Stopping::HeldOut { patience: 400 },
        ..TrainSpec::default()
    };
    let (ls, e_ls) = fit_arm(Tying::Base, None, &spec);
    let (m, e) = fit_arm(Tying::Base, Some(&small()), &spec);
    // The joint stage starts where least squares ends, plus the mean of what it leaves (zero
    // output weights, the output bias at that mean): no worse, and only by an offset.
    let start = m.report.history[0].train;
    let ls_train = ls.report.least_squares_train.unwrap();
    assert!(start <= ls_train && start > 0.95 * ls_train, "{start} vs {ls_train}");
    // The residual network takes at least half of what the model misses, held out.
    assert!(e < 0.5 * e_ls, "preorganized {e} vs least squares {e_ls}");
}

/// The optimizer of `fit --optimizer NAME`.
fn optimizer(name: &str) -> OptimizerKind {
    match name {
        "adam" => OptimizerKind::ADAM,
        "sgd" => OptimizerKind::SGD,
        "momentum" => OptimizerKind::MOMENTUM,
        "dbd" => OptimizerKind::DELTA_BAR_DELTA,
        "lm" => OptimizerKind::LEVENBERG_MARQUARDT,
        _ => panic!("{name}"),
    }
}

#[test]
fn every_optimizer_trains_the_joint_model() {
    for opt in ["adam", "sgd", "momentum", "dbd", "lm"] {
        let spec = TrainSpec {
            optimizer: optimizer(opt),
            iterations: 150,
            stopping: Stopping::Iterations,
            ..TrainSpec::default()
        };
        let (m, _) = fit_arm(Tying::Free, Some(&small()), &spec);
        let h = &m.report.history;
        assert!(
            h.last().unwrap().train < 0.9 * h[0].train,
            "{opt}: {} → {}",
            h[0].train,
            h.last().unwrap().train
        );
    }
}

#[test]
fn levenberg_marquardt_trains_known_weights_and_network_together_in_few_steps() {
    let run = |opt: &str| {
        let spec = TrainSpec {
            optimizer: optimizer(opt),
            iterations: 25,
            stopping: Stopping::Iterations,
            ..TrainSpec::default()
        };
        let (m, e) = fit_arm(Tying::Consistent, Some(&small()), &spec);
        (m.report.history.last().unwrap().train, e, m)
    };
    let (lm_train, lm_test, m) = run("lm");
    let (adam_train, _, _) = run("adam");
    // Second order: in 25 steps it goes far below where Adam gets, and every step it takes
    // lowers the error (a rejected step is never kept).
    assert!(lm_train < 0.2 * adam_train, "LM {lm_train} vs Adam {adam_train}");
    assert!(m.report.history.windows(2).all(|w| w[1].train < w[0].train));
    assert!(lm_test.is_finite());
    let phi = m.standard_parameters().unwrap();
    assert!((0..2).all(|l| is_physically_consistent(&phi[10 * l..10 * l + 10], 1e-9)));
}

#[test]
fn early_stopping_keeps_the_weights_of_the_minimum() {
    for stopping in
        [Stopping::GeneralizationIndex { patience: 50 }, Stopping::HeldOut { patience: 50 }]
    {
        let spec = TrainSpec {
            optimizer: OptimizerKind::Adam { lr: 1e-2 },
            iterations: 600,
            stopping,
            ..TrainSpec::default()
        };
        let arm = models::tsuji_ito();
        // Few noisy rows and a big network: it overfits, and the stop must find the minimum.
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut noisy = samples(&arm.chain, &arm.gravity, 40, 10, &unmodelled);
        noisy.y.iter_mut().for_each(|v| *v += rng.random_range(-0.3..0.3));
        let val = samples(&arm.chain, &arm.gravity, 100, 11, &unmodelled);
        let l = layer(&arm.chain, &arm.gravity, Terms::NONE, Tying::Base);
        let big = ResidualSpec { hidden: vec![48, 48], activation: Activation::Sigmoid };
        let m = Preorganized::fit(Some(l), Some(&big), &noisy, Some(&val), &spec).unwrap();
        let h = &m.report.history;
        let key = |e: &Epoch| match stopping {
            Stopping::GeneralizationIndex { .. } => e.g_index,
            _ => e.validation,
        };
        let best = (0..h.len()).min_by(|&a, &b| key(&h[a]).total_cmp(&key(&h[b]))).unwrap();
        assert_eq!(m.report.kept_iteration, best, "{stopping:?}");
        assert!(h.len() < 600, "{stopping:?}: it should stop early ({} iterations)", h.len());
        // The kept weights are those of that iteration.
        let pred = m.predict(&val.x).unwrap();
        let sse: Vec<f64> = (0..2)
            .map(|o| (0..val.len()).map(|r| (pred[2 * r + o] - val.y[2 * r + o]).powi(2)).sum())
            .collect();
        let g = generalization_index(&sse, val.len());
        assert!((g - h[best].g_index).abs() < 1e-6 * g.abs(), "{g} vs {}", h[best].g_index);
    }
}

#[test]
fn the_consistent_tying_keeps_every_link_physical() {
    let arm = models::tsuji_ito();
    // Torques of an arm with negative inertia: least squares on the standard parameters
    // must then leave the physical set; the consistent tying may not.
    let mut data = samples(&arm.chain, &arm.gravity, 200, 12, &none);
    data.y.iter_mut().for_each(|v| *v = -*v);
    let phys = layer(&arm.chain, &arm.gravity, Terms::default(), Tying::Physical);
    let phi = phys.least_squares(&data).unwrap();
    assert!(
        (0..2).any(|l| !is_physically_consistent(&phi[10 * l..10 * l + 10], 1e-9)),
        "the physical tying's least squares should be inconsistent here"
    );
    let spec = TrainSpec {
        optimizer: OptimizerKind::Adam { lr: 1e-2 },
        iterations: 200,
        stopping: Stopping::Iterations,
        ..TrainSpec::default()
    };
    let cons = layer(&arm.chain, &arm.gravity, Terms::default(), Tying::Consistent);
    let m = Preorganized::fit(Some(cons), Some(&small()), &data, None, &spec).unwrap();
    let phi = m.standard_parameters().unwrap();
    for l in 0..2 {
        assert!(is_physically_consistent(&phi[10 * l..10 * l + 10], 1e-9), "link {l}: {phi:?}");
    }
    assert!(phi[20..].iter().all(|v| *v >= 0.0), "friction and armature: {:?}", &phi[20..]);
    // On consistent data the consistent tying loses nothing: it fits as well as base.
    let good = samples(&arm.chain, &arm.gravity, 200, 13, &none);
    let cons = layer(&arm.chain, &arm.gravity, Terms::default(), Tying::Consistent);
    let m = Preorganized::fit(Some(cons), None, &good, None, &spec).unwrap();
    let e = nmse(&good.y, &m.predict(&good.x).unwrap(), 2);
    assert!(e.iter().all(|v| *v < 1e-10), "{e:?}");
}

#[test]
fn the_consistent_gradient_matches_finite_differences() {
    let arm = models::tsuji_ito();
    let l = layer(&arm.chain, &arm.gravity, Terms::default(), Tying::Consistent);
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let theta: Vec<f64> = (0..l.n_params()).map(|_| rng.random_range(-1.0..1.0)).collect();
    let g_psi: Vec<f64> = (0..l.width()).map(|_| rng.random_range(-1.0..1.0)).collect();
    let mut g = vec![0.0; theta.len()];
    l.weights_vjp(&theta, &g_psi, &mut g);
    let f = |t: &[f64]| {
        let mut psi = vec![0.0; l.width()];
        l.weights(t, &mut psi);
        psi.iter().zip(&g_psi).map(|(a, b)| a * b).sum::<f64>()
    };
    for k in 0..theta.len() {
        let (mut p, mut m) = (theta.clone(), theta.clone());
        p[k] += 1e-6;
        m[k] -= 1e-6;
        let fd = (f(&p) - f(&m)) / 2e-6;
        assert!((fd - g[k]).abs() < 1e-6 * (1.0 + fd.abs()), "θ{k}: {fd} vs {}", g[k]);
    }
}

#[test]
fn models_survive_a_round_trip_through_json_bit_for_bit() {
    let spec = TrainSpec { iterations: 30, stopping: Stopping::Iterations, ..TrainSpec::default() };
    for tying in [Tying::Free, Tying::Base, Tying::Consistent] {
        let (m, _) = fit_arm(tying, Some(&small()), &spec);
        let model = Model::Preorganized(Box::new(m));
        let text = serde_json::to_string(&model).unwrap();
        let back: Model = serde_json::from_str(&text).unwrap();
        let arm = models::tsuji_ito();
        let x = samples(&arm.chain, &arm.gravity, 20, 15, &none).x;
        assert_eq!(model.predict(&x).unwrap(), back.predict(&x).unwrap(), "{tying:?}");
    }
    // A damaged file is an error, not a panic at prediction.
    let (m, _) = fit_arm(Tying::Base, None, &spec);
    let good = serde_json::to_value(Model::Preorganized(Box::new(m))).unwrap();
    let mut bad = good.clone();
    bad["preorganized"]["known"]["theta"] = serde_json::json!([1.0]);
    let e = serde_json::from_value::<Model>(bad).unwrap_err().to_string();
    assert!(e.contains("known parameters"), "{e}");
    let mut bad = good;
    bad["preorganized"]["outputs"] = serde_json::json!(3);
    assert!(serde_json::from_value::<Model>(bad).is_err());
    let arm = models::tsuji_ito();
    let data = samples(&arm.chain, &arm.gravity, 100, 16, &none);
    let f = FeatureRegression::fit(FeatureSpec { features: 50, ..FeatureSpec::default() }, &data)
        .unwrap();
    let model = Model::Features(Box::new(f));
    let back: Model = serde_json::from_str(&serde_json::to_string(&model).unwrap()).unwrap();
    assert_eq!(model.predict(&data.x).unwrap(), back.predict(&data.x).unwrap());
}

#[test]
fn random_features_learn_on_a_stream_by_predicting_then_updating() {
    let arm = models::tsuji_ito();
    let first = samples(&arm.chain, &arm.gravity, 100, 17, &unmodelled);
    let stream = samples(&arm.chain, &arm.gravity, 600, 18, &unmodelled);
    let spec = FeatureSpec { features: 200, length_scale: 2.0, ridge: 1e-4, seed: 2 };
    let fixed = FeatureRegression::fit(spec, &first).unwrap();
    let e_fixed = nmse(&stream.y, &fixed.predict(&stream.x).unwrap(), 2);
    let mut learner = fixed.clone();
    let report = learner.stream(&stream).unwrap();
    // Predictions are made before each update, so no row is scored after learning from it;
    // over the stream the learner still beats the fixed model on every output.
    for o in 0..2 {
        assert!(report.nmse[o] < 0.7 * e_fixed[o], "{:?} vs {:?}", report.nmse, e_fixed);
    }
    // The recursive updates equal the batch solution on all rows seen.
    let mut all = first.clone();
    all.x.extend_from_slice(&stream.x);
    all.y.extend_from_slice(&stream.y);
    let batch = fixed.refit(&all).unwrap();
    let (a, b) = (learner.predict(&first.x).unwrap(), batch.predict(&first.x).unwrap());
    let diff = a.iter().zip(&b).map(|(u, v)| (u - v).abs()).fold(0.0, f64::max);
    assert!(diff < 1e-6, "recursive vs batch: {diff}");
}

fn write(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("neuromotor-id-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn logs_are_read_by_header_name_and_bad_cells_are_named() {
    let p = write("named.csv", "t,pos1,pos2,vel1,vel2,acc1,acc2,eff1,eff2\n0,1,2,3,4,5,6,7,8\n1,1,2,3,4,5,6,7,8\n2,1,2,3,4,5,6,7,8\n");
    let opts = ReadOptions {
        columns: ColumnMap::from_str("q=pos*;qd=vel*;qdd=acc*;tau=eff2,eff1").unwrap(),
        ..ReadOptions::default()
    };
    let log = read_csv(&p, &opts).unwrap();
    assert_eq!(log.samples.row(0), &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    assert_eq!(log.samples.target(0), &[8.0, 7.0]);
    let cases = [
        ("q1,q2,qd1,qdd1,qdd2,tau1,tau2\n", "1 velocity columns"),
        ("q1,qd1,qdd1,tau1\n1,2,x,4\n", ":2: column 'qdd1': 'x' is not a number"),
        ("q1,qd1,qdd1,tau1\n1,2,3,4\n1,2,NaN,4\n", ":3: column 'qdd1': 'NaN' is not finite"),
        ("q1,qd1,qdd1,tau1\n1,2,3\n", ":2: 3 columns, but the header has 4"),
        ("q1,qd1,tau1\n1,2,3\n", "give the sample step (--dt)"),
        ("a,b\n1,2\n", "no joint-position columns"),
        ("q1,qd1,qdd1\n1,2,3\n", "no target columns"),
        ("q1,qd1,qdd1,tau1\n1,2,3,4\n", "1 data rows are too few"),
    ];
    for (i, (text, want)) in cases.iter().enumerate() {
        let p = write(&format!("bad{i}.csv"), text);
        let e = read_csv(&p, &ReadOptions::default()).unwrap_err().to_string();
        assert!(e.contains(want) && e.contains(&format!("bad{i}.csv")), "{e} (wanted '{want}')");
    }
    for bad in ["q", "x=a*", "q=*"] {
        assert!(ColumnMap::from_str(bad).is_err(), "{bad}");
    }
}

#[test]
fn accelerations_are_derived_from_positions_or_velocities_by_a_named_filter() {
    let dt = 0.01;
    let mut text = String::from("traj,q1,qd1,tau1\n");
    for (g, phase) in [("a", 0.0), ("b", 1.0)] {
        for k in 0..200 {
            let t = k as f64 * dt;
            text.push_str(&format!("{g},{},{},0\n", (t + phase).sin(), (t + phase).cos()));
        }
    }
    let p = write("derive.csv", &text);
    for (filter, from_q, tol) in [
        ("central", false, 1e-3),
        ("central", true, 1e-3),
        ("savgol:9:3", true, 5e-4), // the window spans 0.08 s: truncation ~1e-4
        ("savgol:7", false, 1e-6),
    ] {
        let opts = ReadOptions {
            dt: Some(dt),
            derivative: Derivative::from_str(filter).unwrap(),
            qdd_from_q: from_q,
            group: Some("traj".into()),
            ..ReadOptions::default()
        };
        let log = read_csv(&p, &opts).unwrap();
        assert!(log.derived[0].starts_with(if from_q { "qdd from q" } else { "qdd from qd" }));
        // Away from each trajectory's two ends the derivative is −sin.
        let mut worst: f64 = 0.0;
        for r in (5..195).chain(205..395) {
            let t = (r % 200) as f64 * dt + if r >= 200 { 1.0 } else { 0.0 };
            worst = worst.max((log.samples.row(r)[2] + t.sin()).abs());
        }
        assert!(worst < tol, "{filter} from q {from_q}: {worst}");
    }
    for bad in ["savgol:8:3", "savgol:5:5", "smooth", "savgol:x"] {
        assert!(Derivative::from_str(bad).is_err(), "{bad}");
    }
}

#[test]
fn held_out_parts_are_blocks_or_whole_trajectories() {
    let text: String = std::iter::once("traj,q1,qd1,qdd1,tau1\n".to_string())
        .chain((0..100).map(|k| format!("{},{k},0,0,0\n", k / 10)))
        .collect();
    let p = write("split.csv", &text);
    let opts = ReadOptions { group: Some("traj".into()), ..ReadOptions::default() };
    let log = read_csv(&p, &opts).unwrap();
    let (tr, te) = Split::from_str("trajectory-column:traj").unwrap().rows(&log).unwrap();
    assert_eq!((tr.len(), te.len()), (70, 30));
    assert_eq!(te[0], 70);
    let (fit, val) = validation_rows(&tr, log.groups.as_deref(), 0.2);
    assert_eq!((fit.len(), val.len(), val[0]), (60, 10, 60));
    let (tr, te) = Split::from_str("blocks:0.8").unwrap().rows(&log).unwrap();
    assert_eq!((tr.len(), te[0]), (80, 80));
    for bad in ["blocks:1.5", "random:0.5", "trajectory-column:"] {
        assert!(Split::from_str(bad).is_err(), "{bad}");
    }
}

#[test]
fn a_learning_rate_that_diverges_is_an_error_naming_the_iteration() {
    let arm = models::tsuji_ito();
    let train = samples(&arm.chain, &arm.gravity, 300, 6, &unmodelled);
    let spec = TrainSpec {
        optimizer: OptimizerKind::Sgd { lr: 1e6 },
        iterations: 200,
        stopping: Stopping::Iterations,
        ..TrainSpec::default()
    };
    let l = layer(&arm.chain, &arm.gravity, Terms::NONE, Tying::Free);
    let e = Preorganized::fit(Some(l), Some(&small()), &train, None, &spec).unwrap_err();
    assert!(e.to_string().contains("diverged at iteration"), "{e}");
}

#[test]
fn an_untrained_network_predicts_the_targets_mean() {
    let arm = models::tsuji_ito();
    let data = samples(&arm.chain, &arm.gravity, 200, 9, &unmodelled);
    let spec = TrainSpec { iterations: 0, stopping: Stopping::Iterations, ..TrainSpec::default() };
    let m = Preorganized::fit(None, Some(&small()), &data, None, &spec).unwrap();
    let p = m.predict(&data.x).unwrap();
    for o in 0..2 {
        let mean = data.y.iter().skip(o).step_by(2).sum::<f64>() / 200.0;
        assert!(mean.abs() > 1e-3, "a target with an offset");
        for v in p.iter().skip(o).step_by(2) {
            assert!((v - mean).abs() < 1e-12 * mean.abs().max(1.0), "{v} vs {mean}");
        }
    }
}

#[test]
fn a_known_layer_on_a_tree_fits_the_panda_with_its_fingers() {
    // The Panda with both fingers (a kinematic tree): base parameters, least squares on the
    // model's own torques, residual at rounding level.
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../robot/tests/data/urdf/panda.urdf");
    let chain = neuromotor_robot::load_urdf(file).unwrap();
    assert!(!chain.is_serial());
    let g = Vector3::new(0.0, 0.0, -9.81);
    let data = Samples::random_states(&chain, &g, 400, 1.0, 5).unwrap();
    let layer = layer(&chain, &g, Terms::NONE, Tying::Base);
    let theta = layer.least_squares(&data).unwrap();
    let m = Preorganized::fit(Some(layer), None, &data, None, &TrainSpec::default()).unwrap();
    let e = nmse(&data.y, &m.predict(&data.x).unwrap(), data.outputs);
    assert!(e.iter().all(|v| *v < 1e-12), "{e:?} ({} parameters)", theta.len());
}

mod fit_protocol {
    use super::*;
    use neuromotor_invdyn::compare::{evaluate, Method, Settings};

    fn settings() -> Settings {
        Settings {
            layer: None,
            terms: Terms { coulomb: Coulomb::Tanh { smoothing: EPS }, ..Terms::default() },
            generic_basis: None,
            residual: ResidualSpec { hidden: vec![8], activation: Activation::Tanh },
            train: TrainSpec {
                optimizer: OptimizerKind::Adam { lr: 3e-3 },
                iterations: 60,
                stopping: Stopping::HeldOut { patience: 20 },
                train_known: false,
                seed: 3,
            },
            features: FeatureSpec { features: 40, length_scale: 0.0, ridge: 1e-3, seed: 3 },
            gp: GpSpec { optimize_rows: 60, iterations: 8, seed: 3, ..GpSpec::default() },
            lwpr: LwprSpec { init_d: 4.0, passes: 2, max_fields: 50, ..LwprSpec::default() },
            lagrangian: LagrangianSpec { hidden: 8, epochs: 20, every: 5, ..Default::default() },
        }
    }

    /// The Tsuji–Ito arm's torques plus an unmodelled term and noise: fit, validation and
    /// held-out parts.
    fn parts() -> (Samples, Samples, Samples) {
        let arm = models::tsuji_ito();
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut s = samples(&arm.chain, &arm.gravity, 260, 5, &unmodelled);
        s.y.iter_mut().for_each(|y| *y += 0.01 * rng.random_range(-1.0..1.0));
        let rows: Vec<usize> = (0..s.len()).collect();
        (s.select(&rows[..150]), s.select(&rows[150..200]), s.select(&rows[200..]))
    }

    #[test]
    fn poisoned_held_out_targets_change_no_model_and_no_choice() {
        let (fit, val, test) = parts();
        let mut poisoned = test.clone();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        poisoned.y.iter_mut().for_each(|y| *y = *y * 100.0 + rng.random_range(-50.0..50.0));
        let s = settings();
        for m in Method::ALL.into_iter().filter(|m| *m != Method::FeaturesOnline) {
            let a = evaluate(m, &s, &fit, Some(&val), &test).unwrap();
            let b = evaluate(m, &s, &fit, Some(&val), &poisoned).unwrap();
            let (ja, jb) = (
                serde_json::to_string(&a.model).unwrap(),
                serde_json::to_string(&b.model).unwrap(),
            );
            assert!(ja == jb, "{m:?}: the saved model read the held-out targets");
            assert_eq!(a.validation, b.validation, "{m:?}");
            assert_eq!(a.choices, b.choices, "{m:?}");
            assert_eq!(a.predictions, b.predictions, "{m:?}: predictions are of the inputs only");
            assert_ne!(a.nmse, b.nmse, "{m:?}: the held-out score does read them");
        }
        // The on-line method learns from the held-out stream by design; its saved model is
        // the state before the stream, and its validation score and choices ignore the
        // held-out rows too.
        let a = evaluate(Method::FeaturesOnline, &s, &fit, Some(&val), &test).unwrap();
        let b = evaluate(Method::FeaturesOnline, &s, &fit, Some(&val), &poisoned).unwrap();
        assert_eq!(
            serde_json::to_string(&a.model).unwrap(),
            serde_json::to_string(&b.model).unwrap()
        );
        assert_eq!((a.validation, a.choices), (b.validation, b.choices));
    }

    #[test]
    fn baselines_are_what_they_say_and_the_known_layer_beats_them() {
        let (fit, val, test) = parts();
        let s = settings();
        let mean = evaluate(Method::Mean, &s, &fit, Some(&val), &test).unwrap();
        // The mean of the training rows (fit and validation) whatever the inputs.
        let all_y: Vec<f64> = fit.y.iter().chain(&val.y).copied().collect();
        let (mu, _) = column_moments(&all_y, 2);
        assert!(mean
            .predictions
            .chunks(2)
            .all(|p| (p[0] - mu[0]).abs() < 1e-12 && (p[1] - mu[1]).abs() < 1e-12));
        let linear = evaluate(Method::Linear, &s, &fit, Some(&val), &test).unwrap();
        let known = evaluate(Method::Known, &s, &fit, Some(&val), &test).unwrap();
        let m = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        assert!(m(&linear.nmse) < m(&mean.nmse), "{:?} {:?}", linear.nmse, mean.nmse);
        assert!(m(&known.nmse) < 0.5 * m(&linear.nmse), "{:?} {:?}", known.nmse, linear.nmse);
        assert!(known.choices.starts_with("basis "), "{}", known.choices);
    }

    #[test]
    fn the_residual_is_switched_off_where_it_validates_worse_than_the_known_layer() {
        let (fit, val, test) = parts();
        let s = settings();
        let known = evaluate(Method::Known, &s, &fit, Some(&val), &test).unwrap();
        for m in [Method::Preorganized, Method::KnownGp] {
            let o = evaluate(m, &s, &fit, Some(&val), &test).unwrap();
            let (v, kv) = (o.validation.as_ref().unwrap(), known.validation.as_ref().unwrap());
            for k in 0..2 {
                assert!(v[k] <= kv[k] * (1.0 + 1e-12), "{m:?} output {k}: {v:?} vs {kv:?}");
            }
        }
    }

    #[test]
    fn a_gp_learns_what_a_linear_model_cannot() {
        let (fit, val, test) = parts();
        let s = settings();
        let linear = evaluate(Method::Linear, &s, &fit, Some(&val), &test).unwrap();
        let gp = evaluate(Method::Gp, &s, &fit, Some(&val), &test).unwrap();
        for k in 0..2 {
            assert!(gp.nmse[k] < 0.5 * linear.nmse[k], "{:?} vs {:?}", gp.nmse, linear.nmse);
        }
    }

    #[test]
    fn extrapolation_is_measured_per_input_and_jointly() {
        let (fit, _, test) = parts();
        let range = TrainingRange::of(&fit).unwrap();
        assert!(!range.check(&fit.x).any(), "training rows are inside their own range");
        let mut far = test.clone();
        for r in 0..far.len() / 2 {
            far.x[r * 6] += 10.0; // q1 of the first half of the rows
        }
        let e = range.check(&far.x);
        assert_eq!(e.per_input[0], far.len() / 2, "{e:?}");
        assert!(e.outside_range >= far.len() / 2 && e.beyond_distance >= far.len() / 2, "{e:?}");
        assert!(e.describe(2).contains("q1 "), "{}", e.describe(2));
    }

    #[test]
    fn a_savitzky_golay_window_longer_than_a_trajectory_is_an_error_naming_both() {
        let mut text = String::from("traj,q1,qd1,tau1\n");
        for r in 0..30 {
            let traj = if r < 25 { "a" } else { "b" };
            text.push_str(&format!("{traj},{},{},{}\n", r as f64 * 0.01, 1.0, 0.5));
        }
        let p = write("short.csv", &text);
        let opts = ReadOptions {
            dt: Some(0.01),
            derivative: Derivative::SavitzkyGolay { window: 7, order: 3 },
            group: Some("traj".into()),
            ..ReadOptions::default()
        };
        let e = read_csv(&p, &opts).unwrap_err().to_string();
        assert!(
            e.contains("window of 7") && e.contains("trajectory 'b'") && e.contains("5 samples"),
            "{e}"
        );
        let order1 = ReadOptions {
            derivative: Derivative::SavitzkyGolay { window: 5, order: 1 },
            qdd_from_q: true,
            ..opts.clone()
        };
        let e = read_csv(&p, &order1).unwrap_err().to_string();
        assert!(e.contains("order 1") && e.contains("order 2"), "{e}");
        assert!(read_csv(&p, &ReadOptions { group: None, ..opts }).is_ok(), "one 30-row run fits");
    }
}

#[test]
fn a_robot_logs_column_convention_is_recognised_and_its_roles_said() {
    use neuromotor_invdyn::log::{read_csv_from, ReadOptions};
    let mut text = String::from("t,q_shoulder,q_elbow,dq_shoulder,dq_elbow,qdd_shoulder,qdd_elbow,effort_shoulder,effort_elbow\n");
    for r in 0..10 {
        let v = r as f64 * 0.1;
        text.push_str(&format!("{v},{v},{},{},0.5,0,0,{},{}\n", 2.0 * v, 1.0, 3.0 * v, -v));
    }
    let log =
        read_csv_from(text.as_bytes(), std::path::Path::new("log.csv"), &ReadOptions::default())
            .unwrap();
    assert_eq!(log.samples.dof, 2);
    assert_eq!(log.joints.as_deref(), Some(&["shoulder".to_string(), "elbow".to_string()][..]));
    let roles = log.roles.clone().unwrap();
    assert!(
        roles.contains("qd = dq_shoulder,dq_elbow")
            && roles.contains("tau = effort_shoulder,effort_elbow"),
        "{roles}"
    );
    assert_eq!(log.samples.row(1), &[0.1, 0.2, 1.0, 0.5, 0.0, 0.0]);
    assert_eq!(log.samples.target(1), &[0.30000000000000004, -0.1]);
    // Matched to an arm whose joints come the other way round: by name, not by order.
    let mut swapped = log.clone();
    let arm = ["elbow".to_string(), "shoulder".to_string()];
    assert!(swapped.in_joint_order(&arm).unwrap());
    assert_eq!(swapped.samples.row(1), &[0.2, 0.1, 0.5, 1.0, 0.0, 0.0]);
    assert_eq!(swapped.samples.target(1), &[-0.1, 0.30000000000000004]);
    assert_eq!(swapped.joints.as_deref(), Some(&arm[..]));
    assert!(!swapped.in_joint_order(&arm).unwrap(), "already in order");
    let e = log.clone().in_joint_order(&["shoulder".into(), "wrist".into()]).unwrap_err();
    let e = e.to_string();
    assert!(e.contains("the log has no wrist") && e.contains("the arm has no elbow"), "{e}");
    // position_/velocity_/effort_ columns, accelerations derived.
    let mut text = String::from("position_a,velocity_a,effort_a\n");
    for r in 0..10 {
        text.push_str(&format!("{},{},{}\n", r as f64 * 0.01, 1.0, 2.0));
    }
    let opts = ReadOptions { dt: Some(0.01), ..ReadOptions::default() };
    let log = read_csv_from(text.as_bytes(), std::path::Path::new("log.csv"), &opts).unwrap();
    assert_eq!((log.samples.dof, log.samples.outputs), (1, 1));
    assert!(
        log.roles.unwrap().contains("qdd absent")
            && log.derived.iter().any(|d| d.starts_with("qdd from qd"))
    );
}

/// A robot's stamps are irregular: derivatives on the time column follow the real axis (a
/// fixed step would misread them), and a gap splits the log so that no derivative crosses it.
#[test]
fn derivatives_follow_an_irregular_time_axis_and_stop_at_its_gaps() {
    use neuromotor_invdyn::log::read_csv_from;
    let w: f64 = 3.0;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut t: f64 = 0.0;
    let mut rows: Vec<f64> = Vec::new();
    for r in 0..400 {
        // 2 ms ± 40 % jitter, and a 0.2 s gap (a dropped stream) after row 200.
        t += 0.002 * rng.random_range(0.6..1.4) + if r == 200 { 0.2 } else { 0.0 };
        rows.push(t);
    }
    let mut text = String::from("stamp,q_a,tau_a\n");
    for &t in &rows {
        text.push_str(&format!("{t:?},{:?},0.5\n", (w * t).sin()));
    }
    let path = std::path::Path::new("bag.csv");
    for (filter, tol_v, tol_a) in [
        (Derivative::Central, 2e-4, 0.08),
        (Derivative::SavitzkyGolay { window: 9, order: 3 }, 1e-5, 0.01),
    ] {
        let opts = ReadOptions {
            time: Some("stamp".into()),
            derivative: filter,
            ..ReadOptions::default()
        };
        let log = read_csv_from(text.as_bytes(), path, &opts).unwrap();
        assert!(
            log.derived.iter().any(|d| d.contains("column 'stamp'") && d.contains("1 gap")),
            "{:?}",
            log.derived
        );
        let x = &log.samples.x;
        // Interior rows of both runs (the ends of a run are one-sided), the gap's neighbours
        // included: row 201 is the first of the second run.
        for r in (3..197).chain(204..397) {
            let (v, a) = (x[r * 3 + 1], x[r * 3 + 2]);
            let t = rows[r];
            assert!((v - w * (w * t).cos()).abs() < tol_v, "{filter:?} row {r}: qd {v}");
            assert!((a + w * w * (w * t).sin()).abs() < tol_a, "{filter:?} row {r}: qdd {a}");
        }
        // Across the gap a difference would read the 0.2 s jump as a velocity.
        for r in [200, 201] {
            let v = x[r * 3 + 1];
            assert!((v - w * (w * rows[r]).cos()).abs() < 0.05, "{filter:?} row {r}: qd {v}");
        }
    }
    // Read on a fixed step instead, the same rows give other velocities.
    let fixed = ReadOptions { dt: Some(0.002), ..ReadOptions::default() };
    let text_fixed = text.replace("stamp,", "t_unused,");
    let log = read_csv_from(text_fixed.as_bytes(), path, &fixed).unwrap();
    let off = (3..197)
        .map(|r| (log.samples.x[r * 3 + 1] - w * (w * rows[r]).cos()).abs())
        .fold(0.0, f64::max);
    assert!(off > 0.5, "a fixed step misreads jittered stamps: {off}");
    // An even grid: the time axis gives what the fixed step gives.
    let mut even = String::from("stamp,q_a,tau_a\n");
    for r in 0..50 {
        let t: f64 = r as f64 * 0.25;
        even.push_str(&format!("{t:?},{:?},0.5\n", (w * t).sin()));
    }
    let a = read_csv_from(
        even.as_bytes(),
        path,
        &ReadOptions { time: Some("stamp".into()), ..ReadOptions::default() },
    )
    .unwrap();
    let b = read_csv_from(
        even.replace("stamp,", "t_unused,").as_bytes(),
        path,
        &ReadOptions { dt: Some(0.25), ..ReadOptions::default() },
    )
    .unwrap();
    for (p, q) in a.samples.x.iter().zip(&b.samples.x) {
        assert!((p - q).abs() <= 1e-12 * q.abs().max(1.0), "{p} vs {q}");
    }
    // The time column missing, or beside a fixed step, is named.
    let e = read_csv_from(
        text.as_bytes(),
        path,
        &ReadOptions { time: Some("when".into()), ..ReadOptions::default() },
    )
    .unwrap_err();
    assert!(e.to_string().contains("no column named 'when' (the time column)"), "{e}");
    let e = read_csv_from(
        text.as_bytes(),
        path,
        &ReadOptions { time: Some("stamp".into()), dt: Some(0.01), ..ReadOptions::default() },
    )
    .unwrap_err();
    assert!(e.to_string().contains("time column"), "{e}");
}
