//! Criterion benches of learned inverse dynamics.
//!
//! `cargo bench -p neuromotor-invdyn --bench invdyn`
//!
//! - `preorganized predict ARM TYING`: one prediction of the known layer + 32×32 residual
//!   network.
//! - `random features (1000) predict and update`: one on-line step of the random features.

use criterion::{criterion_group, criterion_main, Criterion};
use neuromotor_invdyn::*;

/// Learned inverse dynamics: one prediction of the preorganized model (known layer + residual
/// network) per tying, and one predict-then-update of the on-line random features.
fn predict(c: &mut Criterion) {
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

criterion_group!(benches, predict);
criterion_main!(benches);
