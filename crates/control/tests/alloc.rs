//! The control step — PID + three learning networks (forward, backward, update) + plant
//! substeps — allocates nothing after set-up.

use neuromotor_control::*;
use neuromotor_robot::{models, FlexibleArm, Plant, PlantConfig, SensorConfig, Sensors};
use neuromotor_testkit::allocations;

#[test]
fn the_control_step_allocates_nothing() {
    // The recurrent architecture runs the engine's passes, the standard one the fused plans.
    the_control_step_allocates_nothing_with(Architecture::Recurrent(
        neuromotor_nn::FilterKind::DiffMovingAverage { b: 12, scale: 1.0 },
    ));
    the_control_step_allocates_nothing_with(Architecture::Standard);
}

fn the_control_step_allocates_nothing_with(architecture: Architecture) {
    let m = models::sm2();
    let mut plant = FlexibleArm::new(
        m.chain.clone(),
        PlantConfig { gravity: m.gravity, max_step: 1e-3, ..PlantConfig::default() },
    )
    .unwrap();
    plant.reset(&[0.0, -0.4, 0.9], &[0.0; 3]).unwrap();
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
        architecture,
        hidden: [13, 20],
        init_limit: 0.05,
        learning_rate: 0.01,
        hidden_rate_ratio: 0.2,
        shock: (5.0, 20.0),
        teach: Teach::Pd,
        max_network_torque: vec![100.0; 3],
        torque_limit: vec![60.0; 3],
        seed: 1,
    };
    let mut f =
        Fel::new(pid, FeatureEvaluator::new(newton_xu_features(), None).unwrap(), cfg).unwrap();
    let mut sensors = Sensors::new(
        SensorConfig {
            lowpass_cutoff_hz: Some(4.0),
            position_noise: 1e-4,
            ..SensorConfig::default()
        },
        3,
    )
    .unwrap();
    let c = Cycloid::between(&[0.0, -0.4, 0.9], &[0.5, 0.0, 0.4], &[0.35; 3]).unwrap();
    let (mut qr, mut qdr, mut qddr) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    let (mut qm, mut qdm, mut tau) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    let samples: Vec<([f64; 3], [f64; 3], [f64; 3])> = (0..200)
        .map(|k| {
            let (mut a, mut b, mut d) = ([0.0; 3], [0.0; 3], [0.0; 3]);
            c.at(k as f64 * 0.04, &mut a, &mut b, &mut d);
            (a, b, d)
        })
        .collect();
    f.calibrate(samples.iter().map(|(a, b, d)| (&a[..], &b[..], &d[..])));
    let count = allocations(|| {
        for k in 0..200 {
            c.at(k as f64 * 0.04, &mut qr, &mut qdr, &mut qddr);
            sensors.measure(plant.q(), plant.qd(), 0.04, &mut qm, &mut qdm);
            f.control(
                &State { q: &qm, qd: &qdm },
                &Reference { q: &qr, qd: &qdr, qdd: &qddr },
                0.04,
                &mut tau,
            )
            .unwrap();
            plant.step(&tau, 0.04).unwrap();
        }
    });
    assert_eq!(count, 0, "{count} allocations in 200 control steps");
    assert!(
        f.status().updates > 0 && f.status().diverged.is_none(),
        "{:?} {:?} {:?}",
        f.status(),
        f.terms().network,
        f.terms().feedback
    );
}

/// A fitted model (here a GP) as feedforward over a PID: the tick allocates nothing.
#[test]
fn the_feedforward_step_allocates_nothing() {
    use neuromotor_invdyn::compare::{evaluate, Method, Settings};
    use neuromotor_invdyn::*;
    let m = models::tsuji_ito();
    let data = Samples::random_states(&m.chain, &m.gravity, 200, 1.5, 3).unwrap();
    let pick = |a: usize, b: usize| data.select(&(a..b).collect::<Vec<_>>());
    let settings =
        Settings { gp: GpSpec { iterations: 5, ..GpSpec::default() }, ..Settings::default() };
    let o = evaluate(Method::Gp, &settings, &pick(0, 150), Some(&pick(150, 180)), &pick(180, 200))
        .unwrap();
    let file = fit::ModelFile::new(
        "gp",
        o.model,
        &log::ReadOptions::default(),
        TrainingRange::of(&data).unwrap(),
    )
    .unwrap();
    let names: Vec<String> = m.chain.joints().iter().map(|j| j.name.clone()).collect();
    let model = ModelFeedforward::new(&file, &names).unwrap();
    let mut c =
        Feedforward::with_pid(model, Pid::new(PidGains::pd(&[60.0, 20.0], &[4.0, 1.5])).unwrap())
            .unwrap();
    let (q, qd, qdd) = ([0.1, 0.4], [0.2, -0.1], [0.5, 0.3]);
    let mut tau = [0.0; 2];
    let st = State { q: &q, qd: &qd };
    let r = Reference { q: &q, qd: &qd, qdd: &qdd };
    c.control(&st, &r, 1e-3, &mut tau).unwrap();
    let count = allocations(|| {
        for _ in 0..100 {
            c.control(&st, &r, 1e-3, &mut tau).unwrap();
        }
    });
    assert_eq!(count, 0);
    assert!(c.terms().model.iter().all(|v| v.is_finite() && *v != 0.0));
    // Adapting on-line: the random features' recursive least squares and LWPR's updates
    // allocate nothing per tick either (their buffers made by `adapting`).
    for method in [Method::Features, Method::Lwpr] {
        let settings = Settings {
            features: FeatureSpec { features: 100, ..settings.features },
            ..settings.clone()
        };
        let o = evaluate(method, &settings, &pick(0, 150), Some(&pick(150, 180)), &pick(180, 200))
            .unwrap();
        let file = fit::ModelFile::new(
            method.name(false),
            o.model,
            &log::ReadOptions::default(),
            TrainingRange::of(&data).unwrap(),
        )
        .unwrap();
        let model = ModelFeedforward::new(&file, &names).unwrap();
        let mut c = Feedforward::with_pid(
            model,
            Pid::new(PidGains::pd(&[60.0, 20.0], &[4.0, 1.5])).unwrap(),
        )
        .unwrap()
        .adapting(Adaptation { every: 1, forgetting: 0.999 })
        .unwrap();
        c.control(&st, &r, 1e-3, &mut tau).unwrap();
        let mut k = 0.0;
        let count = allocations(|| {
            for _ in 0..100 {
                k += 1e-3;
                let moved = [q[0] + k, q[1] - k];
                c.control(&State { q: &moved, qd: &qd }, &r, 1e-3, &mut tau).unwrap();
            }
        });
        assert_eq!(count, 0, "{method:?}");
        assert_eq!(c.learned(), 100, "{method:?}");
    }
}
