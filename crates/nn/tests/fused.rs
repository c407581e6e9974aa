//! The fused dense plan against the engine's passes.

use neuromotor_nn::*;

fn chain(inputs: usize, hidden: &[usize], outputs: usize, act: Activation, bias: bool) -> Network {
    let mut b = NetworkBuilder::new(inputs);
    let mut src = Source::AllInputs;
    for &h in hidden {
        let n = b.dense(&[src], h, act);
        if bias {
            b.with_bias(n);
        }
        src = Source::Node(n);
    }
    let o = b.dense(&[src], outputs, Activation::Linear);
    if bias {
        b.with_bias(o);
    }
    b.output(Source::Node(o));
    Network::new(&b.build(), Init::Xavier, 3).unwrap()
}

fn input(k: usize, n: usize) -> Vec<f64> {
    (0..n).map(|i| (0.7 * (k * n + i) as f64).sin() * 1.5).collect()
}

/// Engine SGD: θ ← θ − rate[layer] ∂L/∂θ, L = ½‖y − t‖².
fn engine_step(
    net: &mut Network,
    ws: &mut Workspace,
    x: &[f64],
    t: &[f64],
    rates: &[f64],
) -> Vec<f64> {
    let mut y = vec![0.0; t.len()];
    net.forward(ws, x, &mut y).unwrap();
    let dy: Vec<f64> = y.iter().zip(t).map(|(a, b)| a - b).collect();
    let mut g = vec![0.0; net.params().len()];
    net.backward(ws, &dy, &mut g).unwrap();
    let layers = net.spec().nodes.len();
    let ranges: Vec<_> = (0..layers).map(|l| net.node_params(l)).collect();
    let p = net.params_mut();
    for (l, r) in ranges.iter().enumerate() {
        for i in r.clone() {
            p[i] -= rates[l] * g[i];
        }
    }
    y
}

#[test]
fn the_plan_learns_as_the_engine_does() {
    for (net, rates) in [
        (chain(5, &[13, 20], 1, Activation::Tanh, true), vec![0.002, 0.002, 0.01]),
        (chain(3, &[7], 2, Activation::Sigmoid, false), vec![0.05, 0.05]),
        (chain(2, &[4, 4, 5], 3, Activation::Tanh, true), vec![0.01, 0.01, 0.01, 0.02]),
        // Wider than eight chunks (40 units: the grouped path), into a narrow layer of 37
        // inputs; a sigmoid layer of 33 (nine chunks, one unit in the last).
        (chain(6, &[37], 2, Activation::Tanh, true), vec![0.002, 0.004]),
        (chain(3, &[33, 9], 1, Activation::Sigmoid, true), vec![0.01, 0.01, 0.01]),
        // One narrow layer: no input gradient, no hidden layer.
        (chain(7, &[], 3, Activation::Tanh, true), vec![0.02]),
    ] {
        let mut engine = net.clone();
        let mut ws = engine.workspace();
        let mut plans = vec![
            DensePlan::compile(&net).expect("a dense chain"),
            DensePlan::compile(&net).unwrap(),
        ];
        plans[1].set_baseline(true);
        let (ni, no) = (plans[0].n_inputs(), plans[0].n_outputs());
        let mut worst: f64 = 0.0;
        for k in 0..2000 {
            let x = input(k, ni);
            let t: Vec<f64> = (0..no).map(|o| (x[0] * (o + 1) as f64).sin()).collect();
            let ye = engine_step(&mut engine, &mut ws, &x, &t, &rates);
            for plan in &mut plans {
                let mut y = vec![0.0; no];
                plan.forward(&x, &mut y).unwrap();
                for (a, b) in y.iter().zip(&ye) {
                    worst = worst.max((a - b).abs() / (1.0 + b.abs()));
                }
                let dy: Vec<f64> = y.iter().zip(&t).map(|(a, b)| a - b).collect();
                assert!(plan.backward_sgd(&dy, &rates).unwrap());
            }
        }
        for plan in &plans {
            let mut p = vec![0.0; engine.params().len()];
            plan.store_params(&mut p).unwrap();
            for (a, b) in p.iter().zip(engine.params()) {
                worst = worst.max((a - b).abs() / (1.0 + b.abs()));
            }
        }
        eprintln!("plan vs engine after 2000 steps: {worst:.2e} (simd: {})", plans[0].uses_simd());
        assert!(worst < 1e-10, "{worst}");
    }
}

#[test]
fn load_and_store_round_trip_and_other_graphs_are_refused() {
    let mut net = chain(5, &[13, 20], 1, Activation::Tanh, true);
    let plan = DensePlan::compile(&net).unwrap();
    let before = net.params().to_vec();
    net.params_mut().iter_mut().for_each(|p| *p = 0.0);
    plan.store(&mut net).unwrap();
    assert_eq!(net.params(), &before[..]);
    assert!(plan.store_params(&mut [0.0; 3]).is_err());
    let mut plan = plan;
    assert!(plan.forward(&[0.0; 4], &mut [0.0]).is_err());
    assert!(plan.backward_sgd(&[0.0], &[0.1]).is_err());

    let mut b = NetworkBuilder::new(2);
    let k = b.known(&[Source::AllInputs], vec![Function::Sin, Function::Cos]);
    let o = b.dense(&[Source::Node(k)], 1, Activation::Linear);
    b.output(Source::Node(o));
    assert!(DensePlan::compile(&Network::new(&b.build(), Init::Xavier, 1).unwrap()).is_none());

    let mut frozen = chain(2, &[3], 1, Activation::Tanh, true);
    frozen.set_trainable(0..2, false).unwrap();
    assert!(DensePlan::compile(&frozen).is_none());

    // Two sources into one layer (the recurrent architecture's shape) is not a chain.
    let mut b = NetworkBuilder::new(2);
    let h = b.dense(&[Source::AllInputs], 3, Activation::Tanh);
    let o = b.dense(&[Source::Node(h), Source::AllInputs], 1, Activation::Linear);
    b.output(Source::Node(o));
    assert!(DensePlan::compile(&Network::new(&b.build(), Init::Xavier, 1).unwrap()).is_none());
}

#[test]
fn a_diverging_step_is_reported_by_both_kernels() {
    for baseline in [false, true] {
        let net = chain(5, &[13, 20], 1, Activation::Tanh, true);
        let mut plan = DensePlan::compile(&net).unwrap();
        plan.set_baseline(baseline);
        let mut y = [0.0];
        let x = [0.3, -0.2, 0.5, 0.1, 0.9];
        plan.forward(&x, &mut y).unwrap();
        assert!(plan.backward_sgd(&[y[0] - 0.1], &[1e-3; 3]).unwrap());
        // A huge output gradient sends the output layer's weights past f64::MAX.
        plan.forward(&x, &mut y).unwrap();
        assert!(!plan.backward_sgd(&[1e306], &[1e5; 3]).unwrap(), "baseline: {baseline}");
        // A NaN gradient is caught as well.
        let mut plan = DensePlan::compile(&net).unwrap();
        plan.set_baseline(baseline);
        plan.forward(&x, &mut y).unwrap();
        assert!(!plan.backward_sgd(&[f64::NAN], &[1e-3; 3]).unwrap(), "baseline: {baseline}");
    }
}
