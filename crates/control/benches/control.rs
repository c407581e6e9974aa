//! Criterion benches of the control step.
//!
//! `cargo bench -p neuromotor-control --bench control`
//!
//! - `fel_step/sm2_3_networks`: PID + three Newton–Xu networks (forward, backward, update).
//! - `loop_tick/sm2_flexible_40ms`: that plus the flexible plant over one 25 Hz tick (40 RK4
//!   substeps) and the sensor chain.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use neuromotor_control::*;
use neuromotor_robot::{models, FlexibleArm, Plant, PlantConfig, SensorConfig, Sensors};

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
    let mut plant = FlexibleArm::new(
        m.chain.clone(),
        PlantConfig { gravity: m.gravity, max_step: 1e-3, ..PlantConfig::default() },
    )
    .unwrap();
    let mut sensors =
        Sensors::new(SensorConfig { lowpass_cutoff_hz: Some(4.0), ..SensorConfig::default() }, 3)
            .unwrap();
    let (mut qm, mut qdm) = ([0.0; 3], [0.0; 3]);
    c.bench_function("loop_tick/sm2_flexible_40ms", |b| {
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

/// Learned inverse dynamics: one prediction of the preorganized model (known layer + residual
/// network) per tying, and one predict-then-update of the on-line random features.
fn inverse_dynamics(c: &mut Criterion) {
    use neuromotor_control::inverse_dynamics::*;
    for (m, tying) in [
        (neuromotor_robot::models::tsuji_ito(), Tying::Free),
        (neuromotor_robot::models::tsuji_ito(), Tying::Base),
        (neuromotor_robot::models::seven_dof(), Tying::Base),
        (neuromotor_robot::models::seven_dof(), Tying::Consistent),
    ] {
        let n = m.chain.dof();
        let data = Samples::random_states(&m.chain, &m.gravity, 600, 1.5, 1).unwrap();
        let layer = KnownLayer::new(LayerSpec {
            source: LayerSource::RigidBody {
                chain: Box::new(m.chain.clone()),
                gravity: [m.gravity.x, m.gravity.y, m.gravity.z],
            },
            terms: Terms::default(),
            tying,
            seed: 1,
            prune_zero: false,
        })
        .unwrap();
        let spec =
            TrainSpec { iterations: 1, stopping: Stopping::Iterations, ..TrainSpec::default() };
        let model =
            Preorganized::fit(Some(layer), Some(&ResidualSpec::default()), &data, None, &spec)
                .unwrap();
        let mut pws = model.workspace();
        let mut out = vec![0.0; n];
        c.bench_function(&format!("preorganized predict {} {}", m.name, tying.name()), |b| {
            b.iter(|| model.predict_into(&mut pws, data.row(7), &mut out).unwrap())
        });
    }
    let rows: Vec<f64> = (0..9 * 400).map(|i| ((i as f64) * 0.37).sin()).collect();
    let data = Samples { dof: 3, outputs: 3, y: rows[..3 * 400].to_vec(), x: rows };
    let f = FeatureRegression::fit(FeatureSpec { features: 1000, ..FeatureSpec::default() }, &data)
        .unwrap();
    let one = data.select(&[5]);
    c.bench_function("random features (1000) predict and update", |b| {
        let mut g = f.clone();
        b.iter(|| g.stream(&one).unwrap())
    });
}

criterion_group!(benches, bench, inverse_dynamics);
criterion_main!(benches);
