//! A counting global allocator shows that the dynamics and a plant step allocate nothing after
//! set-up. Counts only the allocations of the thread that asks, so parallel tests don't
//! disturb it.

use nalgebra::DMatrix;
use neuromotor_robot::*;
use neuromotor_testkit::allocations;

#[test]
fn dynamics_and_plant_steps_allocate_nothing() {
    // The built-in chains, and a tree: the Panda with both fingers.
    let panda = models::Model {
        name: "panda (tree)",
        description: "",
        chain: load_urdf(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/urdf/panda.urdf"))
            .unwrap(),
        gravity: nalgebra::Vector3::new(0.0, 0.0, -9.81),
    };
    for m in models::all().into_iter().chain([panda]) {
        let chain = &m.chain;
        let n = chain.dof();
        let mut ws = Workspace::new(chain);
        let (q, qd, qdd) = (vec![0.3; n], vec![0.2; n], vec![0.1; n]);
        let mut tau = vec![0.0; n];
        let mut out = vec![0.0; n];
        let mut mm = DMatrix::zeros(n, n);
        let mut y = DMatrix::zeros(n, 10 * n);
        let mut jac = DMatrix::zeros(6, n);
        let mut rigid = RigidArm::new(
            chain.clone(),
            PlantConfig { gravity: m.gravity, ..PlantConfig::default() },
        )
        .unwrap();
        let mut flexible = chain.joints().iter().all(|j| j.flexibility.is_some()).then(|| {
            FlexibleArm::new(
                chain.clone(),
                PlantConfig { gravity: m.gravity, max_step: 2.5e-4, ..PlantConfig::default() },
            )
            .unwrap()
        });
        let mut imex = chain.joints().iter().all(|j| j.flexibility.is_some()).then(|| {
            let cfg = PlantConfig {
                gravity: m.gravity,
                max_step: 2e-2,
                integrator: Integrator::ImexEuler,
                ..PlantConfig::default()
            };
            FlexibleArm::new(chain.clone(), cfg).unwrap()
        });
        let mut sensors = Sensors::new(
            SensorConfig {
                position_noise: 1e-3,
                lowpass_cutoff_hz: Some(5.0),
                encoder_resolution: Some(1e-4),
                ..SensorConfig::default()
            },
            n,
        )
        .unwrap();
        let (mut mq, mut mqd) = (vec![0.0; n], vec![0.0; n]);
        // Nine states for the batched RNEA: two full lane groups and a partial one.
        let (bq, bqd, bqdd) = (q.repeat(9), qd.repeat(9), qdd.repeat(9));
        let mut btau = vec![0.0; 9 * n];
        let count = allocations(|| {
            for _ in 0..100 {
                rnea(chain, &mut ws, &q, &qd, &qdd, &m.gravity, &mut tau).unwrap();
                rnea_batch(chain, &mut ws, &bq, &bqd, &bqdd, &m.gravity, &mut btau).unwrap();
                aba(chain, &mut ws, &q, &qd, &tau, &m.gravity, &mut out).unwrap();
                mass_matrix(chain, &mut ws, &q, &mut mm).unwrap();
                bias_forces(chain, &mut ws, &q, &qd, &m.gravity, &mut out).unwrap();
                gravity_torque(chain, &mut ws, &q, &m.gravity, &mut out).unwrap();
                regressor(chain, &mut ws, &q, &qd, &qdd, &m.gravity, &mut y).unwrap();
                tool_jacobian(chain, &mut ws, &q, &mut jac).unwrap();
                let _ = tool_position(chain, &mut ws, &q).unwrap();
                frame_jacobian(chain, &mut ws, &q, &chain.links()[n - 1].name, &mut jac).unwrap();
                rigid.step(&tau, 0.04).unwrap();
                if let Some(f) = flexible.as_mut() {
                    f.step(&[0.1; 3][..n], 0.04).unwrap();
                }
                if let Some(f) = imex.as_mut() {
                    f.step(&[0.1; 3][..n], 0.04).unwrap();
                }
                sensors.measure(rigid.q(), rigid.qd(), 0.04, &mut mq, &mut mqd);
            }
        });
        assert_eq!(count, 0, "{}: {count} allocations in the loop", m.name);
        assert!(rigid.q().iter().all(|v| v.is_finite()), "{}: the plant stays finite", m.name);
    }
}
