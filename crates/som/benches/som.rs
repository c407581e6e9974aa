//! Criterion benches of the map: the winner search, one on-line update, a whole on-line
//! training run and one batch epoch.
//!
//! `cargo bench -p neuromotor-som --bench som`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use neuromotor_robot::models;
use neuromotor_som::motion::MotionSampler;
use neuromotor_som::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn bench(c: &mut Criterion) {
    let arm = models::sayers();
    let mut s = MotionSampler::new(&arm.chain).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let data: Vec<f64> = (0..60_000).flat_map(|_| s.sample(&mut rng)).collect();
    let mut som = Som::new(
        Lattice::grid(20, 20).unwrap(),
        4,
        &Init::Random { low: -0.1, high: 0.1 },
        None,
        1,
    )
    .unwrap();
    let x = [0.3, 0.5, 1.2, 0.9];
    c.bench_function("winner/20x20x4", |b| b.iter(|| som.winner(black_box(&x))));
    let nb = Neighbourhood { shape: Shape::Gaussian, size: Schedule::Constant(1.5) };
    c.bench_function("update/20x20x4_gaussian_sigma1.5", |b| {
        b.iter(|| som.update(black_box(&x), 210, 0.01, &nb, 1.5))
    });
    let sq = Neighbourhood::fixed_square(3);
    c.bench_function("update/20x20x4_square_7x7", |b| {
        b.iter(|| som.update(black_box(&x), 210, 0.01, &sq, 3.0))
    });
    let sched = TrainSchedule {
        gain: Schedule::Exponential { from: 0.5, to: 0.001 },
        neighbourhood: Neighbourhood::square(3, 1),
    };
    let start = som.clone();
    c.bench_function("train/motion_map_20x20_60000_trials", |b| {
        b.iter(|| {
            let mut m = start.clone();
            m.train(&data, 60_000, &sched, Order::Cyclic).unwrap();
            m
        })
    });
    let big = Som::new(
        Lattice::grid(50, 50).unwrap(),
        4,
        &Init::Random { low: -0.1, high: 0.1 },
        None,
        1,
    )
    .unwrap();
    let gauss = Neighbourhood { shape: Shape::Gaussian, size: Schedule::Constant(2.0) };
    let mut g = c.benchmark_group("batch");
    g.sample_size(10);
    g.bench_function("epoch/50x50x4_60000_samples", |b| {
        b.iter(|| {
            let mut m = big.clone();
            m.train_batch(&data, 1, &gauss).unwrap();
            m
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
