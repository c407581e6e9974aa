//! A learned inverse-dynamics prediction (known layer + residual network) allocates nothing
//! after set-up.

use neuromotor_invdyn::*;
use neuromotor_robot::models;
use neuromotor_testkit::allocations;

#[test]
fn a_learned_inverse_dynamics_prediction_allocates_nothing() {
    for (m, tying) in [
        (models::sm2(), Tying::Free),
        (models::seven_dof(), Tying::Base),
        (models::seven_dof(), Tying::Consistent),
    ] {
        let n = m.chain.dof();
        // Torques of the model at random states, plus a small extra term for the residual.
        let mut data = Samples::random_states(&m.chain, &m.gravity, 600, 1.5, 1).unwrap();
        for r in 0..data.len() {
            let extra: Vec<f64> = (0..n).map(|i| 0.1 * (data.row(r)[i] * 2.0).sin()).collect();
            data.y[r * n..(r + 1) * n].iter_mut().zip(extra).for_each(|(v, e)| *v += e);
        }
        let spec =
            TrainSpec { iterations: 3, stopping: Stopping::Iterations, ..TrainSpec::default() };
        let residual =
            ResidualSpec { hidden: vec![8], activation: neuromotor_nn::Activation::Tanh };
        let layer = KnownLayer::new(LayerSpec {
            source: LayerSource::RigidBody {
                chain: Box::new(m.chain.clone()),
                gravity: [m.gravity.x, m.gravity.y, m.gravity.z],
            },
            terms: Terms::NONE,
            tying,
            seed: 1,
            prune_zero: false,
        })
        .unwrap();
        let model = Preorganized::fit(Some(layer), Some(&residual), &data, None, &spec).unwrap();
        let mut pws = model.workspace();
        let mut out = vec![0.0; n];
        model.predict_into(&mut pws, data.row(0), &mut out).unwrap();
        let count = allocations(|| {
            for r in 0..50 {
                model.predict_into(&mut pws, data.row(r), &mut out).unwrap();
            }
        });
        assert_eq!(count, 0, "{} {tying:?}", m.name);
        assert!(out.iter().all(|v| v.is_finite()));
    }
}
