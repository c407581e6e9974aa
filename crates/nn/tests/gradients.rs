//! Backprop against central finite differences on random graphs of every node kind.

use neuromotor_nn::*;
use proptest::prelude::*;

#[derive(Debug, Clone)]
enum Pick {
    Dense(usize, u8, bool),
    Known(Vec<u8>, bool),
    Product(Vec<(usize, usize)>),
    Filter(usize, f64),
    Subnet(usize),
}

fn arb_pick() -> impl Strategy<Value = Pick> {
    prop_oneof![
        (1usize..4, 0u8..3, any::<bool>()).prop_map(|(u, a, b)| Pick::Dense(u, a, b)),
        (prop::collection::vec(0u8..5, 1..4), any::<bool>()).prop_map(|(f, b)| Pick::Known(f, b)),
        prop::collection::vec((0usize..100, 0usize..100), 1..3).prop_map(Pick::Product),
        (1usize..4, 0.5f64..3.0).prop_map(|(b, s)| Pick::Filter(b, s)),
        (1usize..3).prop_map(Pick::Subnet),
    ]
}

/// Builds a random valid spec from picks: every node draws its inputs from what exists.
// Over 80 lines: one arm per node kind of the spec language.
fn build(n_inputs: usize, picks: &[Pick], seed: u64) -> NetworkSpec {
    let mut b = NetworkBuilder::new(n_inputs);
    // Sizes of the scalar sources available so far: (source, width).
    let mut avail: Vec<(Source, usize)> = (0..n_inputs).map(|i| (Source::Input(i), 1)).collect();
    let mut widths = Vec::new();
    let pick_inputs = |avail: &Vec<(Source, usize)>, k: usize| -> Vec<Source> {
        let m = avail.len();
        let mut v = vec![avail[(k * 7 + seed as usize) % m].0];
        if m > 1 {
            let other = avail[(k * 3 + 1) % m].0;
            if other != v[0] {
                v.push(other);
            }
        }
        v
    };
    for (k, p) in picks.iter().enumerate() {
        let id = match p {
            Pick::Dense(u, a, bias) => {
                let act = [Activation::Sigmoid, Activation::Tanh, Activation::Linear][*a as usize];
                let id = b.dense(&pick_inputs(&avail, k), *u, act);
                if *bias {
                    b.with_bias(id);
                }
                widths.push(*u);
                id
            }
            Pick::Known(fs, bias) => {
                let fs: Vec<Function> = fs
                    .iter()
                    .map(|f| {
                        [
                            Function::Sin,
                            Function::Cos,
                            Function::Square,
                            Function::Identity,
                            Function::Tanh,
                        ][*f as usize]
                            .clone()
                    })
                    .collect();
                widths.push(fs.len());
                let id = b.known(&pick_inputs(&avail, k), fs);
                if *bias {
                    b.with_bias(id);
                }
                id
            }
            Pick::Product(fs) => {
                let scalars: Vec<Source> = avail
                    .iter()
                    .flat_map(|(s, w)| match *s {
                        Source::Node(n) => (0..*w).map(|u| Source::Unit(n, u)).collect::<Vec<_>>(),
                        other => vec![other],
                    })
                    .collect();
                let m = scalars.len();
                let factors: Vec<Vec<Source>> =
                    fs.iter().map(|&(a, c)| vec![scalars[a % m], scalars[c % m]]).collect();
                widths.push(factors.len());
                b.product(factors)
            }
            Pick::Filter(window, scale) => {
                let (src, w) = avail[k % avail.len()];
                widths.push(w);
                b.filter(src, FilterKind::DiffMovingAverage { b: *window, scale: *scale })
            }
            Pick::Subnet(u) => {
                let ins = pick_inputs(&avail, k);
                let n_in: usize =
                    ins.iter().map(|s| avail.iter().find(|(a, _)| a == s).unwrap().1).sum();
                let mut sb = NetworkBuilder::new(n_in);
                let h = sb.dense(&[Source::AllInputs], 3, Activation::Tanh);
                let o = sb.dense(&[Source::Node(h)], *u, Activation::Linear);
                sb.with_bias(o);
                sb.output(Source::Node(o));
                widths.push(*u);
                b.subnet(&ins, sb.build(), None, true)
            }
        };
        avail.push((Source::Node(id), widths[id]));
    }
    let last: Vec<Source> = avail.iter().rev().take(3).map(|(s, _)| *s).collect();
    let out = b.dense(&last, 2, Activation::Linear);
    b.output(Source::Node(out));
    b.build()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn backprop_matches_central_differences(
        n_inputs in 1usize..4,
        picks in prop::collection::vec(arb_pick(), 1..6),
        seed in 0u64..1000,
        x in prop::collection::vec(-1.0f64..1.0, 3),
        history in prop::collection::vec(-1.0f64..1.0, 9),
        c in prop::collection::vec(-1.0f64..1.0, 2),
    ) {
        let spec = build(n_inputs, &picks, seed);
        let net = Network::new(&spec, Init::Uniform { limit: 0.8 }, seed).unwrap();
        let mut ws = net.workspace();
        let mut y = vec![0.0; 2];
        // Fill the filters' history with earlier ticks.
        for t in 0..3 {
            net.forward(&mut ws, &history[3 * t..3 * t + n_inputs], &mut y).unwrap();
        }
        let x = &x[..n_inputs];
        net.evaluate(&mut ws, x, &mut y).unwrap();
        let mut grad = vec![0.0; net.params().len()];
        net.backward(&mut ws, &c, &mut grad).unwrap();
        let dx = ws.input_gradient().to_vec();
        let loss = |n: &Network, ws: &mut Workspace, x: &[f64]| {
            let mut y = vec![0.0; 2];
            n.evaluate(ws, x, &mut y).unwrap();
            y[0] * c[0] + y[1] * c[1]
        };
        let h = 1e-6;
        for i in 0..net.params().len() {
            let mut p = net.clone();
            p.params_mut()[i] += h;
            let up = loss(&p, &mut ws, x);
            p.params_mut()[i] -= 2.0 * h;
            let down = loss(&p, &mut ws, x);
            let fd = (up - down) / (2.0 * h);
            prop_assert!((fd - grad[i]).abs() <= 1e-6 * (1.0 + fd.abs()), "param {}: fd {} vs backprop {}\n{:?}", i, fd, grad[i], spec);
        }
        for k in 0..n_inputs {
            let mut xp = x.to_vec();
            xp[k] += h;
            let up = loss(&net, &mut ws, &xp);
            xp[k] -= 2.0 * h;
            let down = loss(&net, &mut ws, &xp);
            let fd = (up - down) / (2.0 * h);
            prop_assert!((fd - dx[k]).abs() <= 1e-6 * (1.0 + fd.abs()), "input {}: fd {} vs {}", k, fd, dx[k]);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn a_block_of_rows_gives_what_the_rows_give_one_by_one(
        n_inputs in 1usize..4,
        picks in prop::collection::vec(arb_pick(), 1..6),
        seed in 0u64..1000,
        rows in 1usize..9,
        xs in prop::collection::vec(-1.0f64..1.0, 24),
        dys in prop::collection::vec(-1.0f64..1.0, 16),
    ) {
        let picks: Vec<Pick> = picks.into_iter().filter(|p| !matches!(p, Pick::Filter(..))).collect();
        prop_assume!(!picks.is_empty());
        let spec = build(n_inputs, &picks, seed);
        let net = Network::new(&spec, Init::Uniform { limit: 0.8 }, seed).unwrap();
        let mut bws = net.batch_workspace(8).unwrap();
        let x = &xs[..rows * n_inputs];
        let dy = &dys[..rows * 2];
        let mut y = vec![0.0; rows * 2];
        net.batch_forward(&mut bws, x, &mut y).unwrap();
        let mut grad = vec![0.0; net.params().len()];
        net.batch_backward(&mut bws, dy, &mut grad).unwrap();
        let mut ws = net.workspace();
        let mut want = vec![0.0; net.params().len()];
        let mut yr = vec![0.0; 2];
        for r in 0..rows {
            net.evaluate(&mut ws, &x[r * n_inputs..(r + 1) * n_inputs], &mut yr).unwrap();
            for o in 0..2 {
                prop_assert!((yr[o] - y[2 * r + o]).abs() <= 1e-12 * (1.0 + yr[o].abs()), "row {} output {}: {} vs {}", r, o, y[2 * r + o], yr[o]);
            }
            net.backward(&mut ws, &dy[2 * r..2 * r + 2], &mut want).unwrap();
        }
        for (i, (a, b)) in grad.iter().zip(&want).enumerate() {
            prop_assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "param {}: block {} vs rows {}\n{:?}", i, a, b, spec);
        }
    }
}

#[test]
fn blocks_refuse_filters_and_wrong_sizes() {
    let mut b = NetworkBuilder::new(1);
    let f = b.filter(Source::Input(0), FilterKind::DiffMovingAverage { b: 3, scale: 1.0 });
    b.output(Source::Node(f));
    let net = Network::new(&b.build(), Init::Xavier, 0).unwrap();
    assert!(net.batch_workspace(4).is_err());
    let mut b = NetworkBuilder::new(2);
    let h = b.dense(&[Source::AllInputs], 3, Activation::Tanh);
    b.output(Source::Node(h));
    let net = Network::new(&b.build(), Init::Xavier, 0).unwrap();
    let mut ws = net.batch_workspace(2).unwrap();
    let mut y = vec![0.0; 9];
    assert!(net.batch_forward(&mut ws, &[0.0; 6], &mut y).is_err(), "3 rows > capacity 2");
    assert!(net.batch_forward(&mut ws, &[0.0; 3], &mut y[..3]).is_err(), "not whole rows");
    net.batch_forward(&mut ws, &[0.0; 4], &mut y[..6]).unwrap();
    let mut g = vec![0.0; net.params().len()];
    assert!(net.batch_backward(&mut ws, &[0.0; 3], &mut g).is_err(), "dy of other rows");
}

#[test]
fn bias_free_single_hidden_layer_is_point_symmetric() {
    // y(x) + y(−x) = 2 y(0) for a bias-free sigmoid net: why Tsuji–Ito's type D 10×1 fails.
    let mut b = NetworkBuilder::new(2);
    let h = b.dense(&[Source::AllInputs], 10, Activation::Sigmoid);
    let o = b.dense(&[Source::Node(h)], 1, Activation::Linear);
    b.output(Source::Node(o));
    let net = Network::new(&b.build(), Init::Uniform { limit: 1.0 }, 3).unwrap();
    let mut ws = net.workspace();
    let f = |ws: &mut Workspace, x: [f64; 2]| {
        let mut y = [0.0];
        net.evaluate(ws, &x, &mut y).unwrap();
        y[0]
    };
    let y0 = f(&mut ws, [0.0, 0.0]);
    for x in [[0.3, -0.7], [1.0, 1.0], [-0.2, 0.9]] {
        let s = f(&mut ws, x) + f(&mut ws, [-x[0], -x[1]]);
        assert!((s - 2.0 * y0).abs() < 1e-12);
    }
}

#[test]
fn differential_moving_average_matches_its_z_transform_on_a_step() {
    // (1 − z⁻ᵇ)/b on a unit step: 1/b for b ticks, then 0.
    for b_win in [1usize, 3, 12] {
        let mut b = NetworkBuilder::new(1);
        let f = b.filter(Source::Input(0), FilterKind::DiffMovingAverage { b: b_win, scale: 1.0 });
        b.output(Source::Node(f));
        let net = Network::new(&b.build(), Init::Xavier, 0).unwrap();
        let mut ws = net.workspace();
        let mut y = [0.0];
        for t in 0..3 * b_win {
            net.forward(&mut ws, &[1.0], &mut y).unwrap();
            let expected = if t < b_win { 1.0 / b_win as f64 } else { 0.0 };
            assert!((y[0] - expected).abs() < 1e-15, "b={b_win} t={t}: {} vs {expected}", y[0]);
        }
        ws.reset();
        net.forward(&mut ws, &[1.0], &mut y).unwrap();
        assert!((y[0] - 1.0 / b_win as f64).abs() < 1e-15, "reset clears the history");
    }
    // z⁻¹ gives the previous input.
    let mut b = NetworkBuilder::new(1);
    let f = b.filter(Source::Input(0), FilterKind::Delay);
    b.output(Source::Node(f));
    let net = Network::new(&b.build(), Init::Xavier, 0).unwrap();
    let mut ws = net.workspace();
    let mut y = [0.0];
    let mut seen = vec![];
    for x in [1.0, 2.0, 3.0] {
        net.forward(&mut ws, &[x], &mut y).unwrap();
        seen.push(y[0]);
    }
    assert_eq!(seen, [0.0, 1.0, 2.0]);
}

#[test]
fn fixed_weights_and_frozen_subnets_do_not_learn() {
    let mut sb = NetworkBuilder::new(1);
    let h = sb.dense(&[Source::AllInputs], 2, Activation::Tanh);
    sb.output(Source::Node(h));
    let sub = sb.build();
    let mut b = NetworkBuilder::new(1);
    let fixed = b.known(&[Source::AllInputs], vec![Function::Sin]);
    b.fixed_weights(fixed, vec![2.0]);
    let s = b.subnet(&[Source::AllInputs], sub, None, false);
    let o = b.dense(&[Source::Node(fixed), Source::Node(s)], 1, Activation::Linear);
    b.output(Source::Node(o));
    let mut net = Network::new(&b.build(), Init::Uniform { limit: 1.0 }, 1).unwrap();
    assert_eq!(net.n_trainable(), 3);
    assert_eq!(&net.params()[..1], &[2.0]);
    let before = net.params().to_vec();
    let data = Dataset::new(1, 1, vec![0.1, 0.5, 0.9], vec![1.0, -1.0, 0.5]).unwrap();
    let mut opt = Sgd::new(0.05).unwrap();
    Trainer::new(&net)
        .train(
            &mut net,
            &mut opt,
            &data,
            None,
            &TrainConfig { max_iterations: 50, ..TrainConfig::default() },
        )
        .unwrap();
    let after = net.params();
    assert_eq!(&after[..3], &before[..3], "fixed and frozen weights unchanged");
    assert_ne!(&after[3..], &before[3..], "the output layer learned");
}
