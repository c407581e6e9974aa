//! Criterion benches of the control step.
//!
//! `cargo bench -p neuromotor-control --bench control`
//!
//! - `fel_step/sm2_3_networks`: PID + three Newton–Xu networks (forward, backward, update).
//! - `loop_tick/sm2_flexible_40ms`: that plus the flexible plant over one 25 Hz tick (40 RK4
//!   substeps) and the sensor chain; `…_imex_20ms` the same with the plant's `ImexEuler` at
//!   20 ms (two steps a tick; 4.6 × 10⁻³ rad from fine RK4 over a 10 s move).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use neuromotor_control::*;
use neuromotor_robot::{
    models, FlexibleArm, Integrator, Plant, PlantConfig, SensorConfig, Sensors,
};

fn fel() -> Fel {
    let pid = Pid::new(PidGains {
        kp: vec![40.0, 40.0, 20.0],
        ki: vec![40.0, 40.0, 20.0],
        kd: vec![15.0, 15.0, 6.0],
        window: 25,
        integral_limit: vec![15.0; 3],
        torque_limit: vec![60.0, 60.0, 40.0],
    })
    .unwrap();
    let cfg = FelConfig {
        architecture: Architecture::Standard,
        hidden: [13, 20],
        init_limit: 0.05,
        learning_rate: 1e-6,
        hidden_rate_ratio: 0.2,
        shock: (1.0, 0.0),
        teach: Teach::Pd,
        max_network_torque: vec![1e9; 3],
        torque_limit: vec![60.0, 60.0, 40.0],
        seed: 1,
    };
    Fel::new(pid, FeatureEvaluator::new(newton_xu_features(), None).unwrap(), cfg).unwrap()
}

fn bench(c: &mut Criterion) {
    let mut f = fel();
    let (q, qd) = ([0.1, -0.3, 0.8], [0.05, 0.02, -0.01]);
    let (qr, qdr, qddr) = ([0.12, -0.28, 0.79], [0.1, 0.05, -0.02], [0.2, 0.1, -0.1]);
    let mut tau = [0.0; 3];
    c.bench_function("fel_step/sm2_3_networks", |b| {
        b.iter(|| {
            f.control(
                &State { q: black_box(&q), qd: &qd },
                &Reference { q: &qr, qd: &qdr, qdd: &qddr },
                0.04,
                &mut tau,
            )
            .unwrap()
        })
    });
    let m = models::sm2();
    for (name, integrator, step) in [
        ("loop_tick/sm2_flexible_40ms", Integrator::Rk4, 1e-3),
        ("loop_tick/sm2_flexible_40ms_imex_20ms", Integrator::ImexEuler, 2e-2),
    ] {
        let mut plant = FlexibleArm::new(
            m.chain.clone(),
            PlantConfig {
                gravity: m.gravity,
                max_step: step,
                integrator,
                ..PlantConfig::default()
            },
        )
        .unwrap();
        let mut sensors = Sensors::new(
            SensorConfig { lowpass_cutoff_hz: Some(4.0), ..SensorConfig::default() },
            3,
        )
        .unwrap();
        let (mut qm, mut qdm) = ([0.0; 3], [0.0; 3]);
        c.bench_function(name, |b| {
            b.iter(|| {
                plant.reset(&q, &qd).unwrap();
                sensors.measure(plant.q(), plant.qd(), 0.04, &mut qm, &mut qdm);
                f.control(
                    &State { q: &qm, qd: &qdm },
                    &Reference { q: &qr, qd: &qdr, qdd: &qddr },
                    0.04,
                    &mut tau,
                )
                .unwrap();
                plant.step(&tau, 0.04).unwrap();
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
