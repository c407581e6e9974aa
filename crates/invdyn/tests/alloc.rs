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

/// Every model `fit` saves, predicting through [`Predictor`] (what a controller's feedforward
/// runs each tick), and LWPR learning on-line after `reserve`, allocate nothing.
#[test]
fn every_models_row_predictor_and_lwprs_update_allocate_nothing() {
    use neuromotor_invdyn::compare::{evaluate, Method, Settings};
    let m = models::tsuji_ito();
    let data = Samples::random_states(&m.chain, &m.gravity, 300, 1.5, 2).unwrap();
    let (fit, val, test) = (
        data.select(&(0..200).collect::<Vec<_>>()),
        data.select(&(200..250).collect::<Vec<_>>()),
        data.select(&(250..300).collect::<Vec<_>>()),
    );
    let settings = Settings {
        layer: None,
        terms: Terms::NONE,
        generic_basis: None,
        residual: ResidualSpec { hidden: vec![6], activation: neuromotor_nn::Activation::Tanh },
        train: TrainSpec { iterations: 5, stopping: Stopping::Iterations, ..TrainSpec::default() },
        features: FeatureSpec { features: 20, length_scale: 0.0, ridge: 1e-3, seed: 1 },
        gp: GpSpec { iterations: 3, optimize_rows: 60, ..GpSpec::default() },
        lwpr: LwprSpec { init_d: 16.0, passes: 1, max_fields: 40, ..LwprSpec::default() },
        lagrangian: LagrangianSpec { hidden: 6, epochs: 2, every: 1, ..LagrangianSpec::default() },
    };
    let mut parts = Vec::new();
    for method in Method::ALL {
        let o = evaluate(method, &settings, &fit, Some(&val), &test).unwrap();
        parts.push((method.name(false).to_string(), o.model));
    }
    let per = PerOutput::new(parts[..2].to_vec(), vec![1, 0]).unwrap();
    parts.push(("per-output".into(), Model::PerOutput(Box::new(per))));
    for (name, model) in &parts {
        let mut p = Predictor::new(model);
        let mut out = vec![0.0; 2];
        p.predict_row(test.row(0), &mut out).unwrap();
        let count = allocations(|| {
            for r in 0..20 {
                p.predict_row(test.row(r), &mut out).unwrap();
            }
        });
        assert_eq!(count, 0, "{name}");
        let want = model.predict(test.row(19)).unwrap();
        assert_eq!(out, want, "{name}: the row predictor is the model's prediction");
    }
    let (mut lwpr, _) = Lwpr::fit(settings.lwpr, &fit, None).unwrap();
    lwpr.reserve();
    let mut s = lwpr.scratch();
    let count = allocations(|| {
        for r in 0..test.len() {
            // Far rows too, so that fields are added from the reserve.
            let mut x = [0.0; 6];
            x.copy_from_slice(test.row(r));
            x[0] += 5.0 * (r % 3) as f64;
            lwpr.update_row(&x, test.target(r), &mut s);
        }
    });
    assert_eq!(count, 0, "LWPR's update after reserve");
}
