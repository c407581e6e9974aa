//! Optimizers and training loops.

use neuromotor_nn::*;

fn mlp(inputs: usize, hidden: usize, act: Activation, seed: u64) -> Network {
    let mut b = NetworkBuilder::new(inputs);
    let h = b.dense(&[Source::AllInputs], hidden, act);
    b.with_bias(h);
    let o = b.dense(&[Source::Node(h)], 1, Activation::Linear);
    b.with_bias(o);
    b.output(Source::Node(o));
    Network::new(&b.build(), Init::Uniform { limit: 1.0 }, seed).unwrap()
}

fn sine_data(n: usize, offset: f64) -> Dataset {
    let xs: Vec<f64> = (0..n).map(|i| -1.0 + 2.0 * (i as f64 + offset) / n as f64).collect();
    let ts = xs.iter().map(|x| (2.0 * x).sin()).collect();
    Dataset::new(1, 1, xs, ts).unwrap()
}

fn final_error(opt: &mut dyn Optimizer, mode: Mode, iters: usize) -> (f64, f64) {
    let mut net = mlp(1, 8, Activation::Tanh, 5);
    let data = sine_data(20, 0.0);
    let mut t = Trainer::new(&net);
    let h = t
        .train(
            &mut net,
            opt,
            &data,
            None,
            &TrainConfig { mode, max_iterations: iters, ..TrainConfig::default() },
        )
        .unwrap();
    (h.error[0], *h.error.last().unwrap())
}

#[test]
fn every_optimizer_fits_a_sine() {
    let n = mlp(1, 8, Activation::Tanh, 5).params().len();
    let cases: Vec<(&str, Box<dyn Optimizer>, Mode)> = vec![
        ("sgd", Box::new(Sgd::new(0.01).unwrap()), Mode::FullBatch),
        ("momentum", Box::new(Momentum::new(n, 0.005, 0.9).unwrap()), Mode::FullBatch),
        (
            "delta-bar-delta",
            Box::new(DeltaBarDelta::new(n, 0.005, 0.001, 0.2, 0.7).unwrap()),
            Mode::FullBatch,
        ),
        ("adam", Box::new(Adam::new(n, 0.02).unwrap()), Mode::FullBatch),
        ("sgd on-line", Box::new(Sgd::new(0.02).unwrap()), Mode::Online),
    ];
    for (name, mut opt, mode) in cases {
        let (first, last) = final_error(opt.as_mut(), mode, 2000);
        assert!(last < 0.05 * first, "{name}: {first} → {last}");
    }
    let mut net = mlp(1, 8, Activation::Tanh, 5);
    let data = sine_data(20, 0.0);
    let h = LevenbergMarquardt::default()
        .train(&mut net, &data, &TrainConfig { max_iterations: 100, ..TrainConfig::default() })
        .unwrap();
    assert!(
        h.error.last().unwrap() < &(1e-3 * h.error[0]),
        "LM: {:?}",
        (h.error[0], h.error.last())
    );
}

#[test]
fn delta_bar_delta_raises_rates_along_a_consistent_slope_and_cuts_them_on_a_flip() {
    let mut opt = DeltaBarDelta::new(1, 0.1, 0.05, 0.5, 0.5).unwrap();
    let mut p = [0.0];
    for _ in 0..5 {
        opt.step(&mut p, &[1.0], &[true]);
    }
    // First step has no average yet; then four increments of κ.
    assert!((opt.rates()[0] - 0.3).abs() < 1e-12, "{}", opt.rates()[0]);
    opt.step(&mut p, &[-1.0], &[true]);
    assert!((opt.rates()[0] - 0.15).abs() < 1e-12, "{}", opt.rates()[0]);
}

#[test]
fn levenberg_marquardt_solves_a_linear_least_squares_problem_at_once() {
    let mut b = NetworkBuilder::new(2);
    let o = b.dense(&[Source::AllInputs], 1, Activation::Linear);
    b.with_bias(o);
    b.output(Source::Node(o));
    let mut net = Network::new(&b.build(), Init::Uniform { limit: 1.0 }, 0).unwrap();
    let xs = vec![0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 1.0, 2.0, -1.0];
    let ts: Vec<f64> = xs.chunks(2).map(|x| 3.0 * x[0] - 2.0 * x[1] + 0.5).collect();
    let data = Dataset::new(2, 1, xs, ts).unwrap();
    let lm = LevenbergMarquardt { lambda: 1e-9, ..LevenbergMarquardt::default() };
    let h = lm
        .train(
            &mut net,
            &data,
            &TrainConfig { max_iterations: 3, target_error: Some(1e-20), ..TrainConfig::default() },
        )
        .unwrap();
    assert!(h.iterations <= 2, "{h:?}");
    let p = net.params();
    assert!(
        (p[0] - 3.0).abs() < 1e-6 && (p[1] + 2.0).abs() < 1e-6 && (p[2] - 0.5).abs() < 1e-6,
        "{p:?}"
    );
}

#[test]
fn training_stops_at_the_target_error() {
    let mut net = mlp(1, 8, Activation::Tanh, 2);
    let data = sine_data(20, 0.0);
    let mut opt = Adam::new(net.params().len(), 0.02).unwrap();
    let cfg =
        TrainConfig { target_error: Some(0.01), max_iterations: 5000, ..TrainConfig::default() };
    let h = Trainer::new(&net).train(&mut net, &mut opt, &data, None, &cfg).unwrap();
    assert!(h.converged());
    assert_eq!(h.error.len(), h.iterations + 1);
    assert!(h.error[h.iterations] < 0.01 && h.error[h.iterations - 1] >= 0.01);
}

#[test]
fn held_out_patience_stops_and_restores_the_best_weights() {
    let mut net = mlp(1, 30, Activation::Tanh, 9);
    // Noisy training targets: the held-out error reaches a minimum, then rises.
    let xs: Vec<f64> = (0..12).map(|i| -1.0 + i as f64 / 6.0).collect();
    let ts: Vec<f64> =
        xs.iter().enumerate().map(|(i, x)| x.sin() + if i % 2 == 0 { 0.3 } else { -0.3 }).collect();
    let train = Dataset::new(1, 1, xs, ts).unwrap();
    let held = sine_data(25, 0.5);
    let mut opt = Adam::new(net.params().len(), 0.01).unwrap();
    let cfg = TrainConfig { patience: Some(200), max_iterations: 20_000, ..TrainConfig::default() };
    let h = Trainer::new(&net).train(&mut net, &mut opt, &train, Some(&held), &cfg).unwrap();
    assert_eq!(h.stop, Stop::HeldOut);
    let best = h.best_iteration.unwrap();
    let min = h.held_out.iter().cloned().fold(f64::INFINITY, f64::min);
    assert_eq!(h.held_out[best], min);
    let mut ws = net.workspace();
    let now = sum_squared_error(&net, &mut ws, &held, &mut [0.0]).unwrap();
    assert_eq!(now, min, "best weights restored");
}

#[test]
fn divergence_is_an_error_and_keeps_finite_weights() {
    let mut net = mlp(1, 8, Activation::Linear, 1);
    let data = Dataset::new(1, 1, vec![10.0, -10.0, 5.0], vec![100.0, -100.0, 50.0]).unwrap();
    let start = net.clone();
    // A rate that diverges after a few iterations, not at the first.
    let mut opt = Sgd::new(0.002).unwrap();
    let err = Trainer::new(&net)
        .train(&mut net, &mut opt, &data, None, &TrainConfig::default())
        .unwrap_err();
    let NnError::Diverged { iteration, .. } = err else { panic!("{err}") };
    assert!(iteration >= 3 && net.is_finite(), "{iteration}");
    // The weights kept are the last ones whose error was finite: those a run stopped one
    // iteration before the divergence ends with.
    let mut replay = start.clone();
    let cfg = TrainConfig { max_iterations: iteration - 1, ..TrainConfig::default() };
    Trainer::new(&replay)
        .train(&mut replay, &mut Sgd::new(0.002).unwrap(), &data, None, &cfg)
        .unwrap();
    assert_eq!(replay.params(), net.params());
    assert_ne!(start.params(), net.params(), "training moved the weights before diverging");
}

#[test]
fn non_finite_data_is_rejected_with_its_position() {
    let e =
        Dataset::new(2, 1, vec![0.0, 1.0, f64::NAN, 2.0], vec![1.0, 2.0]).unwrap_err().to_string();
    assert!(e.contains("input sample 1, column 0"), "{e}");
    let e = Dataset::new(1, 1, vec![0.0, 1.0], vec![1.0, f64::INFINITY]).unwrap_err().to_string();
    assert!(e.contains("target sample 1"), "{e}");
    assert!(Dataset::new(2, 1, vec![0.0; 3], vec![1.0]).is_err());
}

#[test]
fn per_weight_freezing_holds_those_weights() {
    let mut net = mlp(2, 4, Activation::Sigmoid, 3);
    net.set_trainable(0..5, false).unwrap();
    let before = net.params().to_vec();
    let data =
        Dataset::new(2, 1, vec![0.1, 0.2, 0.5, -0.5, -0.9, 0.3], vec![1.0, 0.0, -1.0]).unwrap();
    let mut opt = Adam::new(net.params().len(), 0.05).unwrap();
    Trainer::new(&net)
        .train(
            &mut net,
            &mut opt,
            &data,
            None,
            &TrainConfig { max_iterations: 100, ..TrainConfig::default() },
        )
        .unwrap();
    assert_eq!(&net.params()[..5], &before[..5]);
    assert_ne!(&net.params()[5..], &before[5..]);
}

#[test]
fn xavier_and_uniform_init_respect_their_bounds() {
    let mut b = NetworkBuilder::new(5);
    let h = b.dense(&[Source::AllInputs], 13, Activation::Tanh);
    b.output(Source::Node(h));
    let spec = b.build();
    let x = Network::new(&spec, Init::Xavier, 1).unwrap();
    let bound = (6.0f64 / 18.0).sqrt();
    assert!(x.params().iter().all(|w| w.abs() < bound));
    let u = Network::new(&spec, Init::Uniform { limit: 1.0 }, 1).unwrap();
    assert!(u.params().iter().all(|w| w.abs() < 1.0));
    assert_ne!(x.params(), Network::new(&spec, Init::Xavier, 2).unwrap().params());
}
