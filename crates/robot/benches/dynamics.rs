//! Criterion benches of the dynamics algorithms and a plant step on 2-, 3- and 7-DOF chains
//! (the built-in arms, on their generated code; `*_specialised` on the kernels without it).
//!
//! `cargo bench -p neuromotor-robot --bench dynamics`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::DMatrix;
use neuromotor_robot::{
    aba, mass_matrix, models, regressor, rnea, rnea_batch, FlexibleArm, Plant, PlantConfig,
    RigidArm, Workspace,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn arms() -> Vec<models::Model> {
    ["tsuji-ito", "sm2", "seven-dof"].iter().map(|n| models::by_name(n).unwrap()).collect()
}

fn state(n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut r = ChaCha8Rng::seed_from_u64(42);
    let mut v = || (0..n).map(|_| r.random_range(-1.0..1.0)).collect::<Vec<f64>>();
    (v(), v(), v())
}

// Over 80 lines: a listing of benches, one group per algorithm and arm.
fn bench(c: &mut Criterion) {
    for m in arms() {
        let n = m.chain.dof();
        let label = format!("{}dof", n);
        let (q, qd, qdd) = state(n);
        let mut ws = Workspace::new(&m.chain);
        let mut out = vec![0.0; n];
        let mut mm = DMatrix::zeros(n, n);
        let mut y = DMatrix::zeros(n, 10 * n);
        c.bench_with_input(BenchmarkId::new("rnea", &label), &n, |b, _| {
            b.iter(|| {
                rnea(
                    &m.chain,
                    &mut ws,
                    black_box(&q),
                    black_box(&qd),
                    black_box(&qdd),
                    &m.gravity,
                    &mut out,
                )
                .unwrap()
            })
        });
        c.bench_with_input(BenchmarkId::new("aba", &label), &n, |b, _| {
            b.iter(|| {
                aba(
                    &m.chain,
                    &mut ws,
                    black_box(&q),
                    black_box(&qd),
                    black_box(&qdd),
                    &m.gravity,
                    &mut out,
                )
                .unwrap()
            })
        });
        c.bench_with_input(BenchmarkId::new("mass_matrix", &label), &n, |b, _| {
            b.iter(|| mass_matrix(&m.chain, &mut ws, black_box(&q), &mut mm).unwrap())
        });
        // The same arm on the kernels specialised at load time, without its generated code
        // (what a URDF of one's own runs until code is generated for it).
        let plain = m.chain.clone().without_generated();
        let mut pws = Workspace::new(&plain);
        c.bench_with_input(BenchmarkId::new("rnea_specialised", &label), &n, |b, _| {
            b.iter(|| {
                let (q, qd, qdd) = (black_box(&q), black_box(&qd), black_box(&qdd));
                rnea(&plain, &mut pws, q, qd, qdd, &m.gravity, &mut out).unwrap()
            })
        });
        c.bench_with_input(BenchmarkId::new("aba_specialised", &label), &n, |b, _| {
            b.iter(|| {
                let (q, qd, tau) = (black_box(&q), black_box(&qd), black_box(&qdd));
                aba(&plain, &mut pws, q, qd, tau, &m.gravity, &mut out).unwrap()
            })
        });
        c.bench_with_input(BenchmarkId::new("mass_matrix_specialised", &label), &n, |b, _| {
            b.iter(|| mass_matrix(&plain, &mut pws, black_box(&q), &mut mm).unwrap())
        });
        // The batched RNEA: 64 states in one call, four per SIMD lane group (the generated
        // four-lane code on these built-in arms).
        let (bq, bqd, bqdd) = (q.repeat(64), qd.repeat(64), qdd.repeat(64));
        let mut btau = vec![0.0; 64 * n];
        c.bench_with_input(BenchmarkId::new("rnea_batch_64_states", &label), &n, |b, _| {
            b.iter(|| {
                rnea_batch(
                    &m.chain,
                    &mut ws,
                    black_box(&bq),
                    black_box(&bqd),
                    black_box(&bqdd),
                    &m.gravity,
                    &mut btau,
                )
                .unwrap()
            })
        });
        c.bench_with_input(BenchmarkId::new("regressor", &label), &n, |b, _| {
            b.iter(|| {
                regressor(
                    &m.chain,
                    &mut ws,
                    black_box(&q),
                    black_box(&qd),
                    black_box(&qdd),
                    &m.gravity,
                    &mut y,
                )
                .unwrap()
            })
        });
        // One 1 ms plant step (RK4, one substep): four ABA calls plus friction.
        let mut plant = RigidArm::new(
            m.chain.clone(),
            PlantConfig { gravity: m.gravity, ..PlantConfig::default() },
        )
        .unwrap();
        plant.reset(&q, &qd).unwrap();
        let tau = vec![0.1; n];
        c.bench_with_input(BenchmarkId::new("rigid_plant_step_1ms", &label), &n, |b, _| {
            b.iter(|| {
                plant.reset(&q, &qd).unwrap();
                plant.step(black_box(&tau), 1e-3).unwrap()
            })
        });
        if m.chain.joints().iter().all(|j| j.flexibility.is_some()) {
            let cfg =
                PlantConfig { gravity: m.gravity, max_step: 2.5e-4, ..PlantConfig::default() };
            let mut flex = FlexibleArm::new(m.chain.clone(), cfg).unwrap();
            c.bench_with_input(BenchmarkId::new("flexible_plant_step_40ms", &label), &n, |b, _| {
                b.iter(|| {
                    flex.reset(&q, &qd).unwrap();
                    flex.step(black_box(&tau), 0.04).unwrap()
                })
            });
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
