use neuromotor_robot::*;

use crate::common::*;

fn frictionless(cfg_step: f64) -> PlantConfig {
    PlantConfig {
        friction: false,
        torque_limits: false,
        max_step: cfg_step,
        ..PlantConfig::default()
    }
}

#[test]
fn rigid_energy_drift_is_below_1e_6_over_10_s_with_rk4_at_1_khz() {
    for m in all_models() {
        let n = m.chain.dof();
        let cfg = PlantConfig { gravity: m.gravity, ..frictionless(1e-3) };
        let mut plant = RigidArm::new(m.chain.clone(), cfg).unwrap();
        let q0: Vec<f64> =
            m.chain.position_limits().iter().map(|l| 0.3f64.clamp(l.0, l.1)).collect();
        let qd0: Vec<f64> = (0..n).map(|i| 1.0 - 0.3 * i as f64).collect();
        plant.reset(&q0, &qd0).unwrap();
        let e0 = plant.energy();
        let mut ws = Workspace::new(&m.chain);
        let ke0 = kinetic_energy(&m.chain, &mut ws, &q0, &qd0).unwrap();
        let scale = e0.abs().max(ke0);
        let tau = vec![0.0; n];
        let mut worst: f64 = 0.0;
        for _ in 0..10_000 {
            plant.step(&tau, 1e-3).unwrap();
            worst = worst.max((plant.energy() - e0).abs() / scale);
        }
        assert!(worst < 1e-6, "{}: relative energy drift {worst:e}", m.name);
    }
}

#[test]
fn flexible_arm_conserves_energy_without_friction_or_damping() {
    let mut m = models::sm2();
    let joints: Vec<Joint> = m
        .chain
        .joints()
        .iter()
        .cloned()
        .map(|mut j| {
            j.flexibility.as_mut().unwrap().damping = 0.0;
            j
        })
        .collect();
    m.chain = Chain::new("sm2-undamped", "base", joints, m.chain.links().to_vec()).unwrap();
    let cfg = PlantConfig { gravity: m.gravity, ..frictionless(2.5e-4) };
    let mut plant = FlexibleArm::new(m.chain.clone(), cfg).unwrap();
    plant.reset(&[0.2, -0.3, 0.5], &[0.3, -0.2, 0.4]).unwrap();
    let e0 = plant.energy();
    let tau = [0.0; 3];
    let mut worst: f64 = 0.0;
    for _ in 0..250 {
        plant.step(&tau, 0.04).unwrap();
        worst = worst.max((plant.energy() - e0).abs() / e0);
    }
    assert!(worst < 1e-6, "relative drift {worst:e}");
    // The joints really are elastic: motor and link positions differ.
    let mut defl = [0.0; 3];
    plant.deflection(&mut defl);
    assert!(defl.iter().any(|d| d.abs() > 1e-4), "{defl:?}");
}

#[test]
fn friction_dissipates_and_torque_limits_clamp() {
    let m = models::tsuji_ito();
    let mut plant = RigidArm::new(
        m.chain.clone(),
        PlantConfig { gravity: m.gravity, ..PlantConfig::default() },
    )
    .unwrap();
    plant.reset(&[0.0, 0.0], &[2.0, -2.0]).unwrap();
    let e0 = plant.energy();
    for _ in 0..100 {
        plant.step(&[0.0, 0.0], 0.01).unwrap();
    }
    assert!(plant.energy() < 0.5 * e0, "friction should slow the arm: {} vs {e0}", plant.energy());
    plant.step(&[1e6, -1e6], 0.001).unwrap();
    let eff = m.chain.effort_limits();
    assert_eq!(plant.applied_torque(), &[eff[0], -eff[1]]);
    assert!(matches!(
        plant.step(&[f64::NAN, 0.0], 0.001),
        Err(RobotError::NonFiniteTorque { joint: 0, .. })
    ));
}

#[test]
fn semi_implicit_euler_and_rk4_agree_at_fine_steps() {
    let m = models::sayers();
    let mk = |integrator| {
        let cfg = PlantConfig { integrator, gravity: m.gravity, ..frictionless(1e-5) };
        let mut p = RigidArm::new(m.chain.clone(), cfg).unwrap();
        p.reset(&[0.1, 0.2], &[1.0, -0.5]).unwrap();
        for _ in 0..100 {
            p.step(&[0.5, 0.1], 0.01).unwrap();
        }
        p.q().to_vec()
    };
    let a = mk(Integrator::Rk4);
    let b = mk(Integrator::SemiImplicitEuler);
    assert!(max_abs_diff(&a, &b) < 1e-4, "{a:?} vs {b:?}");
}

#[test]
fn plant_step_is_independent_of_the_control_step() {
    // One 40 ms call equals forty 1 ms calls (same substeps).
    let m = models::tsuji_ito();
    let cfg = PlantConfig { gravity: m.gravity, max_step: 1e-3, ..PlantConfig::default() };
    let mut a = RigidArm::new(m.chain.clone(), cfg).unwrap();
    let mut b = RigidArm::new(m.chain.clone(), cfg).unwrap();
    a.reset(&[0.1, 0.2], &[0.5, 0.5]).unwrap();
    b.reset(&[0.1, 0.2], &[0.5, 0.5]).unwrap();
    a.step(&[1.0, 0.5], 0.04).unwrap();
    for _ in 0..40 {
        b.step(&[1.0, 0.5], 0.001).unwrap();
    }
    assert!(max_abs_diff(a.q(), b.q()) < 1e-12 && max_abs_diff(a.qd(), b.qd()) < 1e-12);
}

#[test]
fn sensors_quantize_filter_and_are_seeded() {
    let cfg = SensorConfig {
        position_noise: 0.01,
        velocity_noise: 0.0,
        encoder_resolution: Some(0.001),
        lowpass_cutoff_hz: Some(2.0),
        seed: 5,
    };
    let run = || {
        let mut s = Sensors::new(cfg, 1).unwrap();
        let (mut q, mut qd) = ([0.0], [0.0]);
        let mut out = Vec::new();
        for k in 0..200 {
            let x = if k < 1 { 0.0 } else { 1.0 };
            s.measure(&[x], &[0.0], 0.01, &mut q, &mut qd);
            out.push(q[0]);
        }
        out
    };
    let a = run();
    assert_eq!(a, run(), "same seed, same measurements");
    // First-order low-pass: after one time constant (1/(2π·2 Hz) ≈ 8 samples) about 63 %.
    assert!(a[8] > 0.5 && a[8] < 0.75, "{}", a[8]);
    assert!((a[199] - 1.0).abs() < 0.02);
    // Without noise and filter, quantization alone rounds to the resolution.
    let mut s =
        Sensors::new(SensorConfig { encoder_resolution: Some(0.01), ..SensorConfig::default() }, 1)
            .unwrap();
    let (mut q, mut qd) = ([0.0], [0.0]);
    s.measure(&[0.12345], &[0.0], 0.01, &mut q, &mut qd);
    assert!((q[0] - 0.12).abs() < 1e-12);
    assert!(Sensors::new(
        SensorConfig { lowpass_cutoff_hz: Some(-1.0), ..SensorConfig::default() },
        1
    )
    .is_err());
}

#[test]
fn flexible_plant_refuses_rigid_joints() {
    let m = models::tsuji_ito();
    let err = FlexibleArm::new(m.chain, PlantConfig::default()).unwrap_err();
    assert!(err.to_string().contains("shoulder"), "{err}");
}

/// The SM² under a 25 Hz PD loop over 10 s (two moves and rests, torques held over each
/// 40 ms tick): link positions after every tick.
fn sm2_ten_seconds(integrator: Integrator, h: f64, smoothing: f64) -> Vec<[f64; 3]> {
    let m = models::sm2();
    let cfg = PlantConfig {
        gravity: m.gravity,
        max_step: h,
        integrator,
        friction_smoothing: smoothing,
        ..PlantConfig::default()
    };
    let mut p = FlexibleArm::new(m.chain, cfg).unwrap();
    let q0 = [0.0, -0.4, 0.9];
    p.reset(&q0, &[0.0; 3]).unwrap();
    let (kp, kd) = ([40.0, 40.0, 20.0], [15.0, 15.0, 6.0]);
    let mut out = Vec::with_capacity(250);
    for k in 0..250 {
        let t = k as f64 * 0.04;
        let s = |a: f64, b: f64| {
            let u = ((t - a) / (b - a)).clamp(0.0, 1.0);
            u - (2.0 * std::f64::consts::PI * u).sin() / (2.0 * std::f64::consts::PI)
        };
        let w = s(0.0, 3.0) - s(5.0, 8.0);
        let g = [q0[0] + 0.8 * w, q0[1] + 0.5 * w, q0[2] - 0.6 * w];
        let tau: Vec<f64> = (0..3).map(|i| kp[i] * (g[i] - p.q()[i]) - kd[i] * p.qd()[i]).collect();
        if p.step(&tau, 0.04).is_err() {
            out.push([f64::NAN; 3]);
            continue;
        }
        out.push([p.q()[0], p.q()[1], p.q()[2]]);
    }
    out
}

fn max_gap(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| (0..3).map(move |i| (x[i] - y[i]).abs()))
        .map(|d| if d.is_nan() { f64::INFINITY } else { d })
        .fold(0.0, f64::max)
}

#[test]
fn the_imex_integrator_tracks_fine_rk4_at_coarse_steps_to_first_order() {
    let reference = sm2_ten_seconds(Integrator::Rk4, 1e-4, 0.01);
    let e2 = max_gap(&sm2_ten_seconds(Integrator::ImexEuler, 2e-3, 0.01), &reference);
    let e20 = max_gap(&sm2_ten_seconds(Integrator::ImexEuler, 2e-2, 0.01), &reference);
    let e40 = max_gap(&sm2_ten_seconds(Integrator::ImexEuler, 4e-2, 0.01), &reference);
    eprintln!("ImexEuler over 10 s: {e2:.2e} rad at 2 ms, {e20:.2e} at 20 ms, {e40:.2e} at 40 ms");
    // The stated bounds (docs of Integrator::ImexEuler) with a margin for rounding only.
    assert!(e2 < 6e-4 && e20 < 6e-3 && e40 < 1.2e-2, "{e2} {e20} {e40}");
    // First order: ten times the step, about ten times the error.
    assert!((5.0..20.0).contains(&(e20 / e2)), "{}", e20 / e2);
    // Explicit RK4 at the coarse step: the friction's stiffness ruins it.
    let rk20 = max_gap(&sm2_ten_seconds(Integrator::Rk4, 2e-2, 0.01), &reference);
    eprintln!("RK4 at 20 ms: {rk20:.2e} rad");
    assert!(!(rk20 < 10.0 * e20), "RK4 at 20 ms: {rk20}");
}

#[test]
fn the_imex_integrator_takes_discontinuous_coulomb_friction_and_the_rigid_plant_refuses_it() {
    // ε = 0: the sign function itself; the bracketed solve still finds the motors' velocity.
    let q = sm2_ten_seconds(Integrator::ImexEuler, 1e-2, 0.0);
    assert!(q.iter().flatten().all(|v| v.is_finite()));
    let smooth = sm2_ten_seconds(Integrator::ImexEuler, 1e-2, 0.01);
    assert!(max_gap(&q, &smooth) < 0.05, "{}", max_gap(&q, &smooth));
    let m = models::tsuji_ito();
    let cfg = PlantConfig { integrator: Integrator::ImexEuler, ..PlantConfig::default() };
    let e = RigidArm::new(m.chain, cfg).unwrap_err().to_string();
    assert!(e.contains("integrator") && e.contains("flexible"), "{e}");
}
