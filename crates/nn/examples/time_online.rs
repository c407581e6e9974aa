//! Times one on-line update (forward + backward + SGD step, one sample) of the Newton–Xu
//! per-joint network 5 → 13 → 20 → 1 (tanh hidden layers, biases, linear output), the protocol
//! of `bench/pytorch/online_update.py`: mean over `N` updates, minimum over repetitions, three
//! ways side by side — the fused plan ([`DensePlan`], what the feedback-error learner runs; the
//! `update_ns` reported), the general engine (`engine_ns`) and the plain hand-written loop of
//! `bench/floor/plain_update.rs` (`plain_ns`, the floor to beat). Prints JSON with the times,
//! the update's floating-point operation count, and this core's measured scalar throughput,
//! so the time can be set against the arithmetic it does.
//!
//! `cargo run --release -p neuromotor-nn --example time_online -- [UPDATES] [REPS]`

use std::hint::black_box;
use std::time::Instant;

use neuromotor_nn::*;

#[path = "../../../bench/floor/plain_update.rs"]
#[allow(
    missing_docs,
    unreachable_pub,
    reason = "the plain loop of bench/floor, shared as its source file; which lints fire depends on what this example uses of it"
)]
mod plain;

fn network() -> Network {
    let mut b = NetworkBuilder::new(5);
    let h1 = b.dense(&[Source::AllInputs], 13, Activation::Tanh);
    b.with_bias(h1);
    let h2 = b.dense(&[Source::Node(h1)], 20, Activation::Tanh);
    b.with_bias(h2);
    let o = b.dense(&[Source::Node(h2)], 1, Activation::Linear);
    b.with_bias(o);
    b.output(Source::Node(o));
    Network::new(&b.build(), Init::Xavier, 1).expect("valid network")
}

/// Scalar multiply-add throughput (flop/s): eight independent chains of `x = x·c + d`, kept
/// scalar (each chain passes through `black_box` every 64 steps so it cannot be packed).
fn scalar_throughput() -> f64 {
    let (c, d) = (black_box(0.999_999_9), black_box(1e-9));
    let mut best = f64::INFINITY;
    let iters = 2_000_000u64;
    for _ in 0..5 {
        let mut x = [1.0f64, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7];
        let t = Instant::now();
        for i in 0..iters {
            x[0] = x[0] * c + d;
            x[1] = x[1] * c + d;
            x[2] = x[2] * c + d;
            x[3] = x[3] * c + d;
            x[4] = x[4] * c + d;
            x[5] = x[5] * c + d;
            x[6] = x[6] * c + d;
            x[7] = x[7] * c + d;
            if i % 64 == 0 {
                x = black_box(x);
            }
        }
        black_box(x);
        best = best.min(t.elapsed().as_secs_f64());
    }
    (iters * 16) as f64 / best
}

fn main() {
    let args: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let updates = args.first().copied().unwrap_or(20_000);
    let reps = args.get(1).copied().unwrap_or(20);
    let mut net = network();
    let mut ws = net.workspace();
    let mut grad = vec![0.0; net.params().len()];
    let mut opt = Sgd::new(1e-4).expect("valid rate");
    let xs: Vec<[f64; 5]> = (0..updates)
        .map(|i| {
            let t = i as f64 * 0.01;
            [t.sin() * 0.5, t.cos() * 0.5, (2.0 * t).sin() * 0.3, 0.1, -0.2]
        })
        .collect();
    let mut y = [0.0];
    let mut plan = DensePlan::compile(&net).expect("a dense chain");
    let mut others: Vec<DensePlan> = [Kernel::Avx2, Kernel::Portable]
        .into_iter()
        .filter(|&k| k != plan.kernel())
        .filter_map(|k| DensePlan::compile_for(&net, k))
        .collect();
    let mut other_ns = vec![f64::INFINITY; others.len()];
    let mut floor = plain::Plain::from_params(net.params());
    let (mut engine_ns, mut best, mut plain_ns) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let lr = 1e-4;
    for _ in 0..reps {
        let t = Instant::now();
        for x in &xs {
            net.forward(&mut ws, black_box(x), &mut y).expect("sizes match");
            grad.iter_mut().for_each(|g| *g = 0.0);
            net.backward(&mut ws, &[y[0] - 0.5 * x[0]], &mut grad).expect("sizes match");
            let (p, m) = net.params_and_mask();
            opt.step(p, &grad, m);
        }
        engine_ns = engine_ns.min(t.elapsed().as_secs_f64() * 1e9 / updates as f64);
        let t = Instant::now();
        for x in &xs {
            plan.forward(black_box(x), &mut y).expect("sizes match");
            plan.backward_sgd(&[y[0] - 0.5 * x[0]], &[lr, lr, lr]).expect("sizes match");
        }
        best = best.min(t.elapsed().as_secs_f64() * 1e9 / updates as f64);
        for (other, ns) in others.iter_mut().zip(&mut other_ns) {
            let t = Instant::now();
            for x in &xs {
                other.forward(black_box(x), &mut y).expect("sizes match");
                other.backward_sgd(&[y[0] - 0.5 * x[0]], &[lr, lr, lr]).expect("sizes match");
            }
            *ns = ns.min(t.elapsed().as_secs_f64() * 1e9 / updates as f64);
        }
        let t = Instant::now();
        for x in &xs {
            y[0] = floor.update(black_box(x), 0.5 * x[0], lr);
        }
        plain_ns = plain_ns.min(t.elapsed().as_secs_f64() * 1e9 / updates as f64);
    }
    // Multiply-adds: 5·13 + 13·20 + 20·1 weights plus 34 biases = 379 parameters.
    // Forward 2 flop per weight; backward 2 for the weight gradient and 2 for the input
    // gradient (layers 2 and 3); SGD 2 per parameter. tanh counted as one operation each.
    let (w1, w2, w3, biases) = (65.0, 260.0, 20.0, 34.0);
    let flops = 2.0 * (w1 + w2 + w3)
        + biases
        + 33.0
        + 2.0 * (w1 + w2 + w3)
        + 2.0 * (w2 + w3)
        + biases
        + 2.0 * (w1 + w2 + w3 + biases);
    let peak = scalar_throughput();
    let ideal_ns = flops / peak * 1e9;
    let kernels: Vec<String> = others
        .iter()
        .zip(&other_ns)
        .map(|(p, ns)| format!("\"{}\":{ns:.1}", p.kernel().name()))
        .collect();
    println!(
        "{{\"lib\":\"neuromotor\",\"update_ns\":{best:.1},\"engine_ns\":{engine_ns:.1},\"plain_ns\":{plain_ns:.1},\"kernel\":\"{}\",\"other_kernels_ns\":{{{}}},\"flops\":{flops},\"scalar_flops_per_s\":{peak:.4e},\"ideal_ns\":{ideal_ns:.1},\"ratio_to_ideal\":{:.2},\"output\":{}}}",
        plan.kernel().name(),
        kernels.join(","),
        best / ideal_ns,
        y[0]
    );
}
