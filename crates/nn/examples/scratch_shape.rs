//! scratch
use neuromotor_nn::*;
use std::hint::black_box;
use std::time::Instant;
fn net(h: &[usize], out: usize, act: Activation) -> Network {
    let mut b = NetworkBuilder::new(5);
    let mut src = Source::AllInputs;
    for &u in h {
        let n = b.dense(&[src], u, act);
        b.with_bias(n);
        src = Source::Node(n);
    }
    let o = b.dense(&[src], out, Activation::Linear);
    b.with_bias(o);
    b.output(Source::Node(o));
    Network::new(&b.build(), Init::Xavier, 1).unwrap()
}
fn main() {
    let n = 20000;
    let xs: Vec<[f64; 5]> = (0..n)
        .map(|i| {
            let t = i as f64 * 0.01;
            [t.sin() * 0.5, t.cos() * 0.5, (2.0 * t).sin() * 0.3, 0.1, -0.2]
        })
        .collect();
    let only = std::env::args().nth(1);
    for (name, net) in [
        ("5-13-20-1 tanh", net(&[13, 20], 1, Activation::Tanh)),
        ("5-13-20-1 linear", net(&[13, 20], 1, Activation::Linear)),
        ("5-16-20-4 tanh", net(&[16, 20], 4, Activation::Tanh)),
        ("5-13-1 tanh", net(&[13], 1, Activation::Tanh)),
        ("5-1 tanh", net(&[], 1, Activation::Tanh)),
    ] {
        if only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        for k in [Kernel::Avx2] {
            let mut p1 = DensePlan::compile_for(&net, k).unwrap();
            let no = p1.n_outputs();
            let mut y = vec![0.0; no];
            let (mut one, mut fwd, mut lat) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
            let rates = vec![1e-4; p1.n_layers()];
            let mut dy = vec![0.0; no];
            for _ in 0..20 {
                let t = Instant::now();
                for x in &xs {
                    p1.forward(black_box(x), &mut y).unwrap();
                    dy[0] = y[0] - 0.5 * x[0];
                    p1.backward_sgd(&dy, &rates).unwrap();
                }
                one = one.min(t.elapsed().as_secs_f64() * 1e9 / n as f64);
                let t = Instant::now();
                for x in &xs {
                    p1.forward(black_box(x), &mut y).unwrap();
                    black_box(&y);
                }
                fwd = fwd.min(t.elapsed().as_secs_f64() * 1e9 / n as f64);
                let t = Instant::now();
                let mut carry = 0.0;
                for x in &xs {
                    let mut xx = *x;
                    xx[0] += carry;
                    p1.forward(&xx, &mut y).unwrap();
                    carry = y[0] * 1e-30;
                }
                black_box(carry);
                lat = lat.min(t.elapsed().as_secs_f64() * 1e9 / n as f64);
            }
            println!(
                "{name:18} {:?}: update {one:.1} ns, forward {fwd:.1}, forward chained {lat:.1}",
                k
            );
        }
    }
}
