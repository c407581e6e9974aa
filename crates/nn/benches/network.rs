//! Criterion benches of the network engine.
//!
//! `cargo bench -p neuromotor-nn --bench network`
//!
//! - `online_update/newton_xu_5_13_20_1`: forward + backward + SGD update of the Newton–Xu
//!   per-joint network (5 → 13 → 20 → 1, tanh, biases), one sample, on the general engine;
//!   `online_update/fused_newton_xu_5_13_20_1` the same on its fused plan (what the
//!   feedback-error learner runs).
//! - `table1_iteration/*`: one full-batch delta-bar-delta iteration (nine samples) of Tsuji &
//!   Ito's Table 1 networks.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use neuromotor_nn::*;

fn newton_xu() -> Network {
    let mut b = NetworkBuilder::new(5);
    let h1 = b.dense(&[Source::AllInputs], 13, Activation::Tanh);
    b.with_bias(h1);
    let h2 = b.dense(&[Source::Node(h1)], 20, Activation::Tanh);
    b.with_bias(h2);
    let o = b.dense(&[Source::Node(h2)], 1, Activation::Linear);
    b.with_bias(o);
    b.output(Source::Node(o));
    Network::new(&b.build(), Init::Xavier, 1).unwrap()
}

fn table1(functions: Vec<Function>, hidden: usize) -> Network {
    let mut b = NetworkBuilder::new(2);
    let mut last = vec![];
    if !functions.is_empty() {
        last.push(Source::Node(b.known(&[Source::AllInputs], functions)));
    }
    let mut src = Source::AllInputs;
    for _ in 0..hidden {
        src = Source::Node(b.dense(&[src], 10, Activation::Sigmoid));
    }
    if hidden > 0 {
        last.push(src);
    }
    let o = b.dense(&last, 1, Activation::Linear);
    b.output(Source::Node(o));
    Network::new(&b.build(), Init::Uniform { limit: 1.0 }, 1).unwrap()
}

fn bench(c: &mut Criterion) {
    let mut net = newton_xu();
    let mut ws = net.workspace();
    let mut grad = vec![0.0; net.params().len()];
    let mut opt = Sgd::new(1e-4).unwrap();
    let x = [0.1, -0.2, 0.3, 0.4, -0.5];
    let mut y = [0.0];
    c.bench_function("online_update/newton_xu_5_13_20_1", |b| {
        b.iter(|| {
            net.forward(&mut ws, black_box(&x), &mut y).unwrap();
            grad.iter_mut().for_each(|g| *g = 0.0);
            net.backward(&mut ws, &[y[0] - 0.5], &mut grad).unwrap();
            let (p, m) = net.params_and_mask();
            opt.step(p, &grad, m);
        })
    });
    let mut plan = DensePlan::compile(&newton_xu()).unwrap();
    c.bench_function("online_update/fused_newton_xu_5_13_20_1", |b| {
        b.iter(|| {
            plan.forward(black_box(&x), &mut y).unwrap();
            plan.backward_sgd(&[y[0] - 0.5], &[1e-4, 1e-4, 1e-4]).unwrap()
        })
    });
    let mut xs = vec![];
    let mut ts = vec![];
    for a in [-1.0, 0.0, 1.0] {
        for bb in [-1.0, 0.0, 1.0] {
            xs.extend([a, bb]);
            ts.push(a * bb);
        }
    }
    let data = Dataset::new(2, 1, xs, ts).unwrap();
    use Function::{Cos, Sin, Square};
    let cases = [
        ("A_sincos_5+5_10x2", vec![Sin, Sin, Sin, Sin, Sin, Cos, Cos, Cos, Cos, Cos], 2),
        ("C_sincosx2_2+2+2", vec![Sin, Sin, Cos, Cos, Square, Square], 0),
        ("D_10x2", vec![], 2),
    ];
    for (name, fs, hidden) in cases {
        let mut net = table1(fs, hidden);
        let mut opt = DeltaBarDelta::new(net.params().len(), 0.002, 0.0002, 0.2, 0.7).unwrap();
        let mut trainer = Trainer::new(&net);
        let cfg = TrainConfig { max_iterations: 1, ..TrainConfig::default() };
        c.bench_function(&format!("table1_iteration/{name}"), |b| {
            b.iter(|| trainer.train(&mut net, &mut opt, black_box(&data), None, &cfg).unwrap())
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
