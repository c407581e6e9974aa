//! Forward, backward and every optimizer step allocate nothing after set-up (counting
//! allocator, per thread).

use neuromotor_nn::*;
use neuromotor_testkit::allocations;

/// The Newton–Xu per-joint network with the recurrent copy of Experiment II.
fn newton_xu_net() -> Network {
    let mut b = NetworkBuilder::new(5);
    let h1 = b.dense(&[Source::AllInputs], 13, Activation::Tanh);
    let f = b.filter(Source::Node(h1), FilterKind::DiffMovingAverage { b: 12, scale: 1.0 });
    let h2 = b.dense(&[Source::Node(h1), Source::Node(f)], 20, Activation::Tanh);
    let k = b.known(&[Source::AllInputs], vec![Function::Sin, Function::Square]);
    let p = b.product(vec![vec![Source::Input(0), Source::Input(1)]]);
    let o = b.dense(&[Source::Node(h2), Source::Node(k), Source::Node(p)], 1, Activation::Linear);
    b.with_bias(o);
    b.output(Source::Node(o));
    Network::new(&b.build(), Init::Xavier, 1).unwrap()
}

#[test]
fn forward_backward_and_updates_allocate_nothing() {
    let mut net = newton_xu_net();
    let n = net.params().len();
    let mut ws = net.workspace();
    let mut grad = vec![0.0; n];
    let mut y = [0.0];
    let mut opts: Vec<Box<dyn Optimizer>> = vec![
        Box::new(Sgd::new(0.01).unwrap()),
        Box::new(Momentum::new(n, 0.01, 0.9).unwrap()),
        Box::new(DeltaBarDelta::new(n, 0.01, 0.001, 0.1, 0.7).unwrap()),
        Box::new(Adam::new(n, 0.001).unwrap()),
    ];
    let mut trainer = Trainer::new(&net);
    let count = allocations(|| {
        for t in 0..200 {
            let x = [0.1 * (t as f64).sin(), 0.2, -0.3, 0.4, 0.5];
            net.forward(&mut ws, &x, &mut y).unwrap();
            grad.iter_mut().for_each(|g| *g = 0.0);
            net.backward(&mut ws, &[y[0] - 1.0], &mut grad).unwrap();
            for o in opts.iter_mut() {
                let (p, m) = net.params_and_mask();
                o.step(p, &grad, m);
            }
            trainer.online_step(&mut net, opts[0].as_mut(), &x, &[0.5]).unwrap();
        }
    });
    assert_eq!(count, 0, "{count} allocations");
}

#[test]
fn passes_over_blocks_of_rows_allocate_only_the_kernels_packing_buffers() {
    // The same graph without the filter (blocks refuse temporal state).
    let mut b = NetworkBuilder::new(5);
    let h1 = b.dense(&[Source::AllInputs], 13, Activation::Tanh);
    b.with_bias(h1);
    let h2 = b.dense(&[Source::Node(h1)], 20, Activation::Tanh);
    let k = b.known(&[Source::AllInputs], vec![Function::Sin, Function::Square]);
    let p = b.product(vec![vec![Source::Input(0), Source::Input(1)]]);
    let o = b.dense(&[Source::Node(h2), Source::Node(k), Source::Node(p)], 1, Activation::Linear);
    b.with_bias(o);
    b.output(Source::Node(o));
    let net = Network::new(&b.build(), Init::Xavier, 1).unwrap();
    let mut ws = net.batch_workspace(64).unwrap();
    let x: Vec<f64> = (0..64 * 5).map(|i| (i as f64 * 0.37).sin()).collect();
    let (mut y, dy) = (vec![0.0; 64], vec![0.1; 64]);
    let mut grad = vec![0.0; net.params().len()];
    // The matrix kernel takes its packing buffers from the heap, a few per product; nothing
    // else allocates, so the count does not grow with the rows.
    let mut pass = |rows: usize| {
        allocations(|| {
            net.batch_forward(&mut ws, &x[..rows * 5], &mut y[..rows]).unwrap();
            net.batch_backward(&mut ws, &dy[..rows], &mut grad).unwrap();
        })
    };
    let counts = [pass(64), pass(17), pass(2)];
    eprintln!("allocations per forward + backward pass: {counts:?}");
    // 3 dense layers: 3 products forward, 6 backward.
    assert!(counts.iter().all(|&c| c <= 2 * 9), "{counts:?}");
    assert!(counts[0] == counts[1] && counts[1] == counts[2], "{counts:?}");
}

#[test]
fn the_fused_plan_allocates_nothing() {
    let mut b = NetworkBuilder::new(5);
    let h1 = b.dense(&[Source::AllInputs], 13, Activation::Tanh);
    b.with_bias(h1);
    let h2 = b.dense(&[Source::Node(h1)], 20, Activation::Tanh);
    b.with_bias(h2);
    let o = b.dense(&[Source::Node(h2)], 1, Activation::Linear);
    b.with_bias(o);
    b.output(Source::Node(o));
    let net = Network::new(&b.build(), Init::Xavier, 1).unwrap();
    let mut plan = DensePlan::compile(&net).unwrap();
    let mut y = [0.0];
    let count = neuromotor_testkit::allocations(|| {
        for k in 0..1000 {
            let x = [0.1 * k as f64 % 1.0, 0.2, -0.3, 0.4, 0.5];
            plan.forward(&x, &mut y).unwrap();
            assert!(plan.backward_sgd(&[y[0] - 0.3], &[1e-3, 1e-3, 1e-3]).unwrap());
        }
    });
    assert_eq!(count, 0, "{count} allocations in 1000 fused updates");
}
