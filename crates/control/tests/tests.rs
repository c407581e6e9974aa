//! Integration tests of neuromotor-control.

use neuromotor_control::*;
use neuromotor_robot::{models, Plant, PlantConfig, RigidArm, SensorConfig};

fn st<'a>(q: &'a [f64], qd: &'a [f64]) -> State<'a> {
    State { q, qd }
}

#[test]
fn pid_moving_sum_forgets_errors_older_than_its_window() {
    let g = PidGains {
        kp: vec![0.0],
        ki: vec![1.0],
        kd: vec![0.0],
        window: 5,
        integral_limit: vec![100.0],
        torque_limit: vec![f64::INFINITY],
    };
    let mut pid = Pid::new(g).unwrap();
    let mut tau = [0.0];
    let r = Reference { q: &[1.0], qd: &[0.0], qdd: &[0.0] };
    let mut seen = vec![];
    for k in 0..10 {
        let q = if k < 3 { [0.0] } else { [1.0] };
        pid.control(&st(&q, &[0.0]), &r, 0.1, &mut tau).unwrap();
        seen.push(tau[0]);
    }
    // Three ticks of unit error, then none: the sum holds 0.3 while all three are in the
    // five-tick window, then lets them go one by one.
    assert!((2..=4).all(|k| (seen[k] - 0.3).abs() < 1e-12), "{seen:?}");
    assert!((seen[5] - 0.2).abs() < 1e-12 && (seen[6] - 0.1).abs() < 1e-12, "{seen:?}");
    assert!(seen[7..].iter().all(|v| v.abs() < 1e-12), "forgotten after the window: {seen:?}");
}

#[test]
fn pid_anti_windup_clamps_the_integral_term() {
    let g = PidGains {
        kp: vec![1.0],
        ki: vec![10.0],
        kd: vec![0.5],
        window: 1000,
        integral_limit: vec![2.0],
        torque_limit: vec![5.0],
    };
    let mut pid = Pid::new(g).unwrap();
    let mut tau = [0.0];
    for _ in 0..100 {
        pid.control(
            &st(&[0.0], &[0.0]),
            &Reference { q: &[1.0], qd: &[0.0], qdd: &[0.0] },
            0.1,
            &mut tau,
        )
        .unwrap();
    }
    let t = pid.terms();
    assert_eq!(t.i[0], 2.0);
    assert_eq!(tau[0], 3.0);
    assert!(Pid::new(PidGains { window: 0, ..PidGains::pd(&[1.0], &[1.0]) }).is_err());
    assert!(Pid::new(PidGains::pd(&[-1.0], &[1.0])).unwrap_err().to_string().contains("pid.kp[0]"));
}

#[test]
fn cycloids_start_and_end_at_rest_and_respect_the_velocity_bound() {
    let c = Cycloid::between(&[0.0, 1.0], &[1.0, 0.5], &[0.5, 2.0]).unwrap();
    assert!((c.period - 4.0).abs() < 1e-12, "slowest joint sets the period: {}", c.period);
    let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    c.at(0.0, &mut q, &mut qd, &mut qdd);
    assert_eq!(q, [0.0, 1.0]);
    assert!(qd.iter().all(|v| v.abs() < 1e-12));
    c.at(4.0, &mut q, &mut qd, &mut qdd);
    assert!(
        (q[0] - 1.0).abs() < 1e-12
            && (q[1] - 0.5).abs() < 1e-12
            && qd.iter().all(|v| v.abs() < 1e-12)
    );
    let mut peak: f64 = 0.0;
    for k in 0..=400 {
        c.at(k as f64 * 0.01, &mut q, &mut qd, &mut qdd);
        peak = peak.max(qd[0].abs());
    }
    assert!((peak - 0.5).abs() < 1e-3, "peak velocity {peak}");
}

#[test]
fn stochastic_moves_pass_the_critical_difference_and_reach_the_workspace() {
    let m = models::sm2();
    let ws = PolarWorkspace {
        theta: (-1.0, 1.0),
        phi: (-0.5, 0.5),
        radius: (0.6, 1.25),
        center: [0.0, 0.0, 0.3],
    };
    let q0 = [0.0, -0.4, 0.9];
    let mut s = Stochastic::new(
        PolarEndpoints::new(&m.chain, ws, &[0.35; 3]).unwrap(),
        &[0.35, 0.35, 0.45],
        1.0,
        &q0,
        3,
    )
    .unwrap();
    let mut q = q0.to_vec();
    for _ in 0..50 {
        let mv = s.next_move(&q).unwrap();
        assert!(mv.dq.iter().any(|d| d.abs() > 0.35), "{:?}", mv.dq);
        q = mv.q0.iter().zip(&mv.dq).map(|(a, b)| a + b).collect();
        let lim = m.chain.position_limits();
        assert!(q.iter().zip(&lim).all(|(v, l)| *v >= l.0 - 1e-9 && *v <= l.1 + 1e-9));
    }
    let test_sequence = |seed| {
        let ends = PolarEndpoints::new(&m.chain, ws, &[0.35; 3]).unwrap();
        let s = Stochastic::new(ends, &[0.35, 0.35, 0.45], 1.0, &q0, seed).unwrap();
        s.test_sequence(&q0, 5, 9).unwrap()
    };
    let (a, b) = (test_sequence(3), test_sequence(4));
    assert_eq!(a.moves(), b.moves(), "the test sequence depends on its own seed only");
}

fn tsuji_plant() -> RigidArm {
    let m = models::tsuji_ito();
    let mut p =
        RigidArm::new(m.chain, PlantConfig { gravity: m.gravity, ..PlantConfig::default() })
            .unwrap();
    p.reset(&[0.0, 0.5], &[0.0; 2]).unwrap();
    p
}

#[test]
fn random_joint_moves_stay_in_their_box_and_repeat_with_their_seed() {
    let limits = vec![(-1.0, 0.5), (0.2, 1.5)];
    let moves = |seed| {
        RandomMoves::new(JointBox { limits: limits.clone() }, &[1.0, 1.0], 0.2, &[0.0, 0.5], seed)
            .unwrap()
            .sequence(&[0.0, 0.5], 20)
            .unwrap()
    };
    let (a, b, c) = (moves(3), moves(3), moves(4));
    let ends = |s: &Sequence| -> Vec<Vec<f64>> {
        s.moves().iter().map(|m| m.q0.iter().zip(&m.dq).map(|(x, d)| x + d).collect()).collect()
    };
    assert_eq!(ends(&a), ends(&b), "same seed, same moves");
    assert_ne!(ends(&a), ends(&c), "another seed, other moves");
    for e in ends(&a) {
        for (v, (lo, hi)) in e.iter().zip(&limits) {
            assert!(v >= lo && v < hi, "{v} outside [{lo}, {hi})");
        }
    }
}

#[test]
fn computed_torque_with_the_true_model_tracks_closely() {
    let m = models::tsuji_ito();
    let mut ct =
        ComputedTorque::new(m.chain.clone(), m.gravity, &[2500.0, 2500.0], &[100.0, 100.0])
            .unwrap();
    let mut pd = Pid::new(PidGains::pd(&[60.0, 20.0], &[4.0, 1.5])).unwrap();
    let seq = || {
        Sequence::new(vec![Cycloid::between(&[0.0, 0.5], &[1.0, -0.5], &[2.0, 2.0]).unwrap()], 0.2)
    };
    let cfg = RunConfig { dt: 1e-3, duration: 2.0, sensors: SensorConfig::default(), log: false };
    let a = simulate(&mut tsuji_plant(), &mut ct, &mut seq(), &cfg).unwrap();
    let b = simulate(&mut tsuji_plant(), &mut pd, &mut seq(), &cfg).unwrap();
    // The unmodelled friction remains, so not zero; but at least five times below PD.
    assert!(a.mse[0] < 0.2 * b.mse[0] && a.mse[1] < 0.2 * b.mse[1], "{:?} vs {:?}", a.mse, b.mse);
}

fn tsuji_fel(lr: f64) -> Fel {
    tsuji_fel_with(
        lr,
        Architecture::Recurrent(neuromotor_nn::FilterKind::DiffMovingAverage { b: 12, scale: 1.0 }),
    )
}

fn tsuji_fel_with(lr: f64, architecture: Architecture) -> Fel {
    let pid = Pid::new(PidGains {
        kp: vec![60.0, 20.0],
        ki: vec![0.0; 2],
        kd: vec![4.0, 1.5],
        window: 1,
        integral_limit: vec![0.0; 2],
        torque_limit: vec![60.0, 20.0],
    })
    .unwrap();
    let cfg = FelConfig {
        architecture,
        hidden: [13, 20],
        init_limit: 0.05,
        learning_rate: lr,
        hidden_rate_ratio: 0.2,
        shock: (5.0, 1.0),
        teach: Teach::Pd,
        max_network_torque: vec![100.0, 40.0],
        torque_limit: vec![60.0, 20.0],
        seed: 1,
    };
    Fel::new(pid, FeatureEvaluator::new(two_link_features(), None).unwrap(), cfg).unwrap()
}

/// Newton & Xu's dual rate: the loop at 40 Hz, the networks at 25 Hz — they compute and learn
/// at the first tick at or after each of theirs (25 updates a second), their torque held
/// between; a period that is not positive is refused by name.
#[test]
fn networks_on_their_own_period_update_at_that_rate_and_hold_between() {
    let mut f = tsuji_fel(0.01);
    assert!(f
        .set_network_period(Some(0.0))
        .unwrap_err()
        .to_string()
        .contains("fel.network_period"));
    assert!(f.set_network_period(Some(f64::NAN)).is_err());
    f.set_network_period(Some(0.04)).unwrap();
    let mut seq =
        Sequence::new(vec![Cycloid::between(&[0.0, 0.5], &[1.0, -0.5], &[2.0, 2.0]).unwrap()], 0.2);
    let cfg = RunConfig { dt: 0.025, duration: 2.0, sensors: SensorConfig::default(), log: true };
    let r = simulate(&mut tsuji_plant(), &mut f, &mut seq, &cfg).unwrap();
    // Ticks 0, 2, 4, 5, 7, 9, 10, … (t = 0, 0.05, 0.1, 0.125, …): the first at or after each
    // 0.04 s; between them the network torque is the last one, held.
    let slot = |k: usize| ((k as f64 * 0.025 + 1e-9) / 0.04).floor();
    let due_ticks = 1 + (1..r.ticks).filter(|&k| slot(k) != slot(k - 1)).count();
    assert!(r.ticks > 40 && due_ticks < r.ticks * 2 / 3, "{} ticks", r.ticks);
    assert_eq!(f.status().updates as usize, due_ticks, "25 network updates a second");
    let net = |k: usize| r.log.network[2 * k];
    let mut changed = 0;
    for k in 1..r.ticks {
        let due = slot(k) != slot(k - 1);
        if !due {
            assert_eq!(net(k), net(k - 1), "tick {k}: held");
        } else if net(k) != net(k - 1) {
            changed += 1;
        }
    }
    assert!(changed + 5 > due_ticks, "{changed} of {due_ticks} network ticks changed the torque");
    // Every tick runs the networks again once the period is cleared.
    f.set_network_period(None).unwrap();
    let before = f.status().updates;
    let again = simulate(&mut tsuji_plant(), &mut f, &mut seq, &cfg).unwrap();
    assert_eq!((f.status().updates - before) as usize, again.ticks);
}

#[test]
fn a_run_with_learning_off_changes_no_weight() {
    let mut f = tsuji_fel(0.01);
    let mut seq =
        Sequence::new(vec![Cycloid::between(&[0.0, 0.5], &[1.0, -0.5], &[2.0, 2.0]).unwrap()], 0.2);
    let cfg = RunConfig { dt: 1e-3, duration: 1.0, sensors: SensorConfig::default(), log: true };
    simulate(&mut tsuji_plant(), &mut f, &mut seq.clone(), &cfg).unwrap();
    let learned: Vec<Vec<f64>> = f.networks().iter().map(|n| n.params().to_vec()).collect();
    f.freeze(true);
    let r = simulate(&mut tsuji_plant(), &mut f, &mut seq, &cfg).unwrap();
    for (n, w) in f.networks().iter().zip(&learned) {
        assert_eq!(n.params(), &w[..]);
    }
    // Every term was logged: total = network + feedback (no saturation here).
    for k in 0..r.log.t.len() * 2 {
        assert!((r.log.total[k] - r.log.network[k] - r.log.feedback[k]).abs() < 1e-9);
    }
}

/// An arm held far from its reference (a blocked joint, a collision): the PD part is ten
/// times the torque limit for 20 s, yet the networks are taught no torque beyond the limit —
/// they settle at it rather than growing to the guard's level (2.5 × the limit here once
/// they chase the whole PD part) and switching themselves off.
#[test]
fn a_saturated_arm_teaches_its_networks_no_torque_beyond_the_limit() {
    let limits = [60.0, 20.0];
    let mut f = tsuji_fel_with(1e-3, Architecture::Standard);
    // 60 N·m/rad × 10 rad and 20 × 10 against limits of 60 and 20: ten times each.
    let (q, qd) = ([0.0, 0.0], [0.0, 0.0]);
    let (qr, qdr, qddr) = ([10.0, 10.0], [0.0, 0.0], [0.0, 0.0]);
    let r = Reference { q: &qr, qd: &qdr, qdd: &qddr };
    let mut tau = [0.0; 2];
    let mut peak = [0.0f64; 2];
    for _ in 0..20_000 {
        f.control(&st(&q, &qd), &r, 1e-3, &mut tau).unwrap();
        for (p, n) in peak.iter_mut().zip(f.terms().network) {
            *p = p.max(n.abs());
        }
    }
    assert_eq!(f.status().diverged, None, "{:?}", f.status());
    for j in 0..2 {
        let net = f.terms().network[j];
        assert!(peak[j] <= 1.05 * limits[j], "joint {j}: network reached {}", peak[j]);
        // It did learn: the torque toward the reference, near the limit.
        assert!(net > 0.8 * limits[j], "joint {j}: network {net}");
        assert_eq!(tau[j], limits[j]);
    }
}

#[test]
fn the_divergence_guard_freezes_learning_and_never_sends_nan() {
    let mut f = tsuji_fel(1e6);
    let mut seq =
        Sequence::new(vec![Cycloid::between(&[0.0, 0.5], &[1.0, -0.5], &[2.0, 2.0]).unwrap()], 0.2);
    let cfg = RunConfig { dt: 1e-3, duration: 1.5, sensors: SensorConfig::default(), log: true };
    let r = simulate(&mut tsuji_plant(), &mut f, &mut seq, &cfg).unwrap();
    let s = f.status();
    assert!(s.diverged.is_some() && s.frozen, "{s:?}");
    let (at, _) = s.diverged.unwrap();
    let limits = [60.0, 20.0];
    let mut after = 0;
    for (k, &t) in r.log.t.iter().enumerate() {
        for j in 0..2 {
            let (total, net, fb) =
                (r.log.total[2 * k + j], r.log.network[2 * k + j], r.log.feedback[2 * k + j]);
            // (Within the limit holds by the clamp; what is tested is what reaches it.) From
            // the tick that tripped the guard on, the network is off and the arm is under PID
            // alone.
            if t > at + 1e-9 {
                assert_eq!(net, 0.0, "tick {k} joint {j}: network still on");
                assert_eq!(total, fb.clamp(-limits[j], limits[j]), "tick {k} joint {j}");
                after += 1;
            }
        }
    }
    assert!(after > 100, "the run went on under PID after the trip ({after} joint-ticks)");
    f.reset_weights();
    assert_eq!(f.status().diverged, None);
}

#[test]
fn the_fused_plans_learn_as_the_engine_does_and_keep_the_guard() {
    // The standard architecture runs on fused plans; the same run on the engine's passes.
    let seq = Sequence::new(
        vec![
            Cycloid::between(&[0.0, 0.5], &[1.0, -0.5], &[2.0, 2.0]).unwrap(),
            Cycloid::between(&[1.0, -0.5], &[-0.5, 0.8], &[2.0, 2.0]).unwrap(),
        ],
        0.2,
    );
    let cfg = RunConfig { dt: 1e-3, duration: 3.0, sensors: SensorConfig::default(), log: true };
    let mut fused = tsuji_fel_with(0.01, Architecture::Standard);
    let mut engine = tsuji_fel_with(0.01, Architecture::Standard);
    engine.set_fused(false);
    let a = simulate(&mut tsuji_plant(), &mut fused, &mut seq.clone(), &cfg).unwrap();
    let b = simulate(&mut tsuji_plant(), &mut engine, &mut seq.clone(), &cfg).unwrap();
    let worst =
        a.log.total.iter().zip(&b.log.total).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    let wa = fused.weights();
    let wb = engine.weights();
    let wworst = wa
        .iter()
        .flatten()
        .zip(wb.iter().flatten())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    eprintln!("fused vs engine over 3 s: torque {worst:.2e} N·m, weights {wworst:.2e}");
    assert!(worst < 1e-9 && wworst < 1e-9, "{worst} {wworst}");
    assert!(a.log.network.iter().any(|v| v.abs() > 1e-3), "the networks learnt something");
    // The networks read back equal the weights; switching carries them over.
    let params: Vec<Vec<f64>> = fused.networks().iter().map(|n| n.params().to_vec()).collect();
    assert_eq!(params, wa);
    fused.set_fused(false);
    assert_eq!(fused.weights(), wa);
    fused.set_fused(true);
    assert_eq!(fused.weights(), wa);
    // Learning off changes nothing on the plans either.
    fused.freeze(true);
    simulate(&mut tsuji_plant(), &mut fused, &mut seq.clone(), &cfg).unwrap();
    assert_eq!(fused.weights(), wa);
    // The guard trips on the plans too and restores finite weights.
    let mut wild = tsuji_fel_with(1e6, Architecture::Standard);
    let r = simulate(&mut tsuji_plant(), &mut wild, &mut seq.clone(), &cfg).unwrap();
    assert!(wild.status().diverged.is_some());
    assert!(r.log.total.iter().all(|v| v.is_finite()));
    assert!(wild.weights().iter().flatten().all(|v| v.is_finite()));
    wild.reset_weights();
    assert_eq!(wild.status().diverged, None);
}

#[test]
fn the_learning_rate_can_change_at_any_tick() {
    let mut f = tsuji_fel(0.01);
    f.set_learning_rate(0.5).unwrap();
    assert_eq!(f.learning_rate(), 0.5);
    // A bad rate is an error and changes nothing.
    for bad in [f64::NAN, -0.1, f64::INFINITY] {
        assert!(f.set_learning_rate(bad).unwrap_err().to_string().contains("learning_rate"));
        assert_eq!(f.learning_rate(), 0.5);
    }
    f.set_learning_rate(0.0).unwrap();
}

#[test]
fn regressor_features_exist_for_any_chain() {
    let m = models::reach5();
    let f = regressor_features(&m.chain, &m.gravity);
    assert_eq!(f.len(), 5);
    assert!(f.iter().all(|l| l.len() > 3));
    let mut ev = FeatureEvaluator::new(f.clone(), Some((&m.chain, m.gravity))).unwrap();
    // Weighted by the arm's own base parameters, joint j's regressor features give back its
    // RNEA torque: the features hold every column the joint's torque depends on, with the
    // right values. The first three are q̈ⱼ, q̇ⱼ and sgn q̇ⱼ.
    let base = neuromotor_robot::BaseParameters::compute(&m.chain, &m.gravity, 7);
    let pi_b = base.from_standard(&m.chain.standard_parameters());
    let mut ws = neuromotor_robot::Workspace::new(&m.chain);
    let mut tau = [0.0; 5];
    for s in 0..5 {
        let x = s as f64;
        let q: Vec<f64> = (0..5).map(|i| 0.3 * (x + i as f64).sin()).collect();
        let qd: Vec<f64> = (0..5).map(|i| (0.7 * x - i as f64).cos()).collect();
        let qdd: Vec<f64> = (0..5).map(|i| 1.5 * (1.3 * x + 2.0 * i as f64).sin()).collect();
        ev.prepare(&q, &qd, &qdd);
        neuromotor_robot::rnea(&m.chain, &mut ws, &q, &qd, &qdd, &m.gravity, &mut tau).unwrap();
        for (j, list) in f.iter().enumerate() {
            assert_eq!(ev.value(j, 0, &q, &qd, &qdd), qdd[j]);
            assert_eq!(ev.value(j, 1, &q, &qd, &qdd), qd[j]);
            assert_eq!(ev.value(j, 2, &q, &qd, &qdd), qd[j].signum());
            let sum: f64 = (3..list.len())
                .map(|k| match list[k] {
                    Feature::Regressor(_, c) => ev.value(j, k, &q, &qd, &qdd) * pi_b[c],
                    _ => panic!("feature {k} of joint {j} is not a regressor column"),
                })
                .sum();
            assert!(
                (sum - tau[j]).abs() < 1e-9 * (1.0 + tau[j].abs()),
                "joint {j}: {sum} vs {}",
                tau[j]
            );
        }
    }
    assert!(FeatureEvaluator::new(regressor_features(&m.chain, &m.gravity), None).is_err());
}

#[test]
fn realtime_and_callback_runners_run_their_ticks() {
    let mut pd = Pid::new(PidGains::pd(&[60.0, 20.0], &[4.0, 1.5])).unwrap();
    let mut seq =
        Sequence::new(vec![Cycloid::between(&[0.0, 0.5], &[0.2, 0.4], &[2.0, 2.0]).unwrap()], 1.0);
    let cfg = RunConfig { dt: 0.01, duration: 0.2, sensors: SensorConfig::default(), log: false };
    let s = run_realtime(&mut tsuji_plant(), &mut pd, &mut seq, &cfg).unwrap();
    assert_eq!(s.ticks, 20);
    // Pacing, on a simulated clock: the controller's work takes 2 ms per 10 ms tick, and
    // 27 ms at tick 5 (a stall). Tick 5 ends at 77 ms (deadline 60: 17 ms late), tick 6 at 79
    // (9 late), tick 7 at 81 (1 late); tick 8 ends at 83, before its deadline 90, and the
    // loop sleeps again.
    use std::sync::atomic::{AtomicU64, Ordering};
    use std::sync::Arc;
    use std::time::Duration;
    /// Simulated time, shared by the clock and the controller's work (ns).
    #[derive(Debug, Clone, Default)]
    struct Shared(Arc<AtomicU64>);
    impl Shared {
        fn get(&self) -> Duration {
            Duration::from_nanos(self.0.load(Ordering::Relaxed))
        }
        fn set(&self, d: Duration) {
            self.0.store(d.as_nanos() as u64, Ordering::Relaxed);
        }
    }
    struct Simulated {
        t: Shared,
        slept: Vec<Duration>,
    }
    impl Clock for Simulated {
        fn elapsed(&mut self) -> Duration {
            self.t.get()
        }
        fn sleep(&mut self, d: Duration) {
            self.slept.push(d);
            self.t.set(self.t.get() + d);
        }
    }
    /// A controller whose work advances the simulated clock.
    #[derive(Debug)]
    struct Slow<'a> {
        inner: &'a mut Pid,
        t: Shared,
        tick: usize,
        stall: (usize, u64),
    }
    impl Controller for Slow<'_> {
        fn dof(&self) -> usize {
            self.inner.dof()
        }
        fn control(
            &mut self,
            m: &State<'_>,
            r: &Reference<'_>,
            dt: f64,
            tau: &mut [f64],
        ) -> neuromotor_control::Result<()> {
            let ms = if self.tick == self.stall.0 { self.stall.1 } else { 2 };
            self.tick += 1;
            self.t.set(self.t.get() + Duration::from_millis(ms));
            self.inner.control(m, r, dt, tau)
        }
        fn reset(&mut self) {}
        fn terms(&self) -> Terms<'_> {
            self.inner.terms()
        }
    }
    let seq0 =
        Sequence::new(vec![Cycloid::between(&[0.0, 0.5], &[0.2, 0.4], &[2.0, 2.0]).unwrap()], 1.0);
    let t = Shared::default();
    let mut clock = Simulated { t: t.clone(), slept: vec![] };
    let mut slow = Slow { inner: &mut pd, t: t.clone(), tick: 0, stall: (5, 27) };
    let s = run_realtime_with(&mut tsuji_plant(), &mut slow, &mut seq0.clone(), &cfg, &mut clock)
        .unwrap();
    assert_eq!((s.ticks, s.missed), (20, 3), "{s:?}");
    assert!((s.worst_lateness - 0.017).abs() < 1e-9, "{s:?}");
    assert_eq!(clock.slept.len(), 17, "every tick on time sleeps to its deadline");
    assert_eq!(clock.slept[0], Duration::from_millis(8));
    assert_eq!(clock.slept[5], Duration::from_millis(7), "tick 8: 83 → 90 ms");
    assert_eq!(t.get(), Duration::from_millis(200), "the run ends on the grid");
    // Ticks 6 and 7 start 17 and 9 ms into their slots, tick 8 1 ms: the start jitter.
    assert!((s.start_jitter_max - 0.017).abs() < 1e-9, "{s:?}");
    let rms = ((0.017f64.powi(2) + 0.009f64.powi(2) + 0.001f64.powi(2)) / 20.0).sqrt();
    assert!((s.start_jitter_rms - rms).abs() < 1e-9, "{s:?}");
    assert_eq!(s.watchdog, None);
    // With a watchdog of 10 ms the 17 ms overrun at tick 5 trips it: the controller is not
    // called again, and the brake stops the arm (it was moving) within 2 s of ticks.
    let t = Shared::default();
    let mut clock = Simulated { t: t.clone(), slept: vec![] };
    let mut slow = Slow { inner: &mut pd, t: t.clone(), tick: 0, stall: (5, 27) };
    let mut plant = tsuji_plant();
    plant.reset(&[0.0, 0.5], &[1.5, -1.0]).unwrap();
    let long = RunConfig { duration: 5.0, ..cfg };
    let brake = Watchdog {
        bound: Duration::from_millis(10),
        stop: SafeStop::Brake { damping: vec![5.0, 2.0] },
    };
    let s = run_realtime_watched(
        &mut plant,
        &mut slow,
        &mut seq0.clone(),
        &long,
        &mut clock,
        Some(&brake),
    )
    .unwrap();
    assert_eq!(s.watchdog, Some(5), "{s:?}");
    assert_eq!(slow.tick, 6, "no controller call after the tripping tick");
    assert!(s.stop_ticks > 1 && s.stop_ticks <= 200, "{s:?}");
    assert!(
        plant.qd().iter().all(|v| v.abs() < 0.01),
        "the brake stopped the arm: {:?}",
        plant.qd()
    );
    // Zero torque: one stop tick, then the run returns.
    let t = Shared::default();
    let mut clock = Simulated { t: t.clone(), slept: vec![] };
    let mut slow = Slow { inner: &mut pd, t: t.clone(), tick: 0, stall: (3, 40) };
    let zero = Watchdog { bound: Duration::from_millis(10), stop: SafeStop::ZeroTorque };
    let s = run_realtime_watched(
        &mut tsuji_plant(),
        &mut slow,
        &mut seq0.clone(),
        &long,
        &mut clock,
        Some(&zero),
    )
    .unwrap();
    assert_eq!((s.watchdog, s.stop_ticks, s.ticks), (Some(3), 1, 4), "{s:?}");
    let bad =
        Watchdog { bound: Duration::from_millis(10), stop: SafeStop::Brake { damping: vec![1.0] } };
    let e = run_realtime_watched(
        &mut tsuji_plant(),
        &mut pd,
        &mut seq0.clone(),
        &long,
        &mut clock,
        Some(&bad),
    );
    assert!(e.unwrap_err().to_string().contains("watchdog.damping"));
    let mut plant = tsuji_plant();
    let mut times = vec![];
    let n = run_callback(&mut plant, &cfg, |state, dt| {
        times.push((state.time, dt));
        Torques::new(&[20.0 * (0.3 - state.q[0]), 20.0 * (0.5 - state.q[1])])
    })
    .unwrap();
    assert_eq!(n, 20);
    // The callback saw every tick's time and step, and the plant moved exactly as the same
    // law stepped by hand moves it (ideal sensors).
    assert!(times.iter().enumerate().all(|(k, &(t, dt))| t == k as f64 * 0.01 && dt == 0.01));
    let mut by_hand = tsuji_plant();
    for _ in 0..20 {
        let tau = [20.0 * (0.3 - by_hand.q()[0]), 20.0 * (0.5 - by_hand.q()[1])];
        by_hand.step(&tau, 0.01).unwrap();
    }
    assert_eq!(plant.q(), by_hand.q());
    assert_eq!(plant.qd(), by_hand.qd());
    assert!(plant.q()[0] > 1e-3, "the law moved the arm: {:?}", plant.q());
    let e = run_callback(&mut tsuji_plant(), &cfg, |_, _| Torques::new(&[0.0])).unwrap_err();
    assert!(e.to_string().contains("1 torques for 2 joints"), "{e}");
}

#[test]
fn a_reading_that_is_not_finite_is_held_and_teaches_nothing() {
    // PID: a NaN reading of joint 0 is replaced by its last finite one.
    let mut pid = Pid::new(PidGains::pd(&[10.0, 10.0], &[1.0, 1.0])).unwrap();
    let r = Reference { q: &[1.0, 1.0], qd: &[0.0, 0.0], qdd: &[0.0, 0.0] };
    let (mut good, mut held) = ([0.0; 2], [0.0; 2]);
    pid.control(&st(&[0.2, 0.3], &[0.1, 0.0]), &r, 0.01, &mut good).unwrap();
    assert!(!pid.holding());
    pid.control(&st(&[f64::NAN, 0.3], &[f64::INFINITY, 0.0]), &r, 0.01, &mut held).unwrap();
    assert!(pid.holding());
    assert_eq!(held, good, "the held reading gives the torque of the last finite one");
    // Feedback-error learning: the networks do not change on a held tick, and do on the next.
    let mut f = tsuji_fel(0.5);
    let (q, qd) = ([0.1, 0.6], [0.2, -0.1]);
    let mut tau = [0.0; 2];
    let r = Reference { q: &[0.3, 0.5], qd: &[0.5, -0.2], qdd: &[1.0, 0.5] };
    f.control(&st(&q, &qd), &r, 0.001, &mut tau).unwrap();
    let before: Vec<Vec<f64>> = f.networks().iter().map(|n| n.params().to_vec()).collect();
    f.control(&st(&[f64::NAN, 0.6], &qd), &r, 0.001, &mut tau).unwrap();
    assert!(tau.iter().all(|t| t.is_finite()), "{tau:?}");
    let held: Vec<Vec<f64>> = f.networks().iter().map(|n| n.params().to_vec()).collect();
    assert_eq!(held, before, "nothing learnt from a held reading");
    assert_eq!(f.status().diverged, None, "a sensor fault is not a divergence");
    f.control(&st(&q, &qd), &r, 0.001, &mut tau).unwrap();
    let after: Vec<Vec<f64>> = f.networks().iter().map(|n| n.params().to_vec()).collect();
    assert_ne!(after, before, "learning goes on with the next good reading");
}

/// The Tsuji–Ito arm without friction (so that its inverse dynamics is the rigid-body model
/// plus armature), and `rows` samples of it at random states.
fn frictionless_tsuji() -> (neuromotor_robot::Chain, nalgebra::Vector3<f64>, RigidArm) {
    let m = models::tsuji_ito();
    let cfg = PlantConfig { gravity: m.gravity, friction: false, ..PlantConfig::default() };
    let mut p = RigidArm::new(m.chain.clone(), cfg).unwrap();
    p.reset(&[0.0, 0.5], &[0.0; 2]).unwrap();
    (m.chain, m.gravity, p)
}

fn fitted_file(method: neuromotor_invdyn::compare::Method) -> neuromotor_invdyn::fit::ModelFile {
    use neuromotor_invdyn::compare::{evaluate, Settings};
    use neuromotor_invdyn::*;
    let (chain, gravity, _) = frictionless_tsuji();
    let mut data = Samples::random_states(&chain, &gravity, 700, 2.0, 5).unwrap();
    for r in 0..data.len() {
        for j in 0..2 {
            let qdd = data.x[r * 6 + 4 + j];
            data.y[r * 2 + j] += chain.joints()[j].armature() * qdd;
        }
    }
    let pick = |a: usize, b: usize| data.select(&(a..b).collect::<Vec<_>>());
    let (fit, val, test) = (pick(0, 500), pick(500, 600), pick(600, 700));
    let settings = Settings::default();
    let o = evaluate(method, &settings, &fit, Some(&val), &test).unwrap();
    let range = TrainingRange::of(&fit).unwrap();
    let read = log::ReadOptions::default();
    fit::ModelFile::new(method.name(false), o.model, &read, range)
        .unwrap()
        .with_joints(Some(chain.joints().iter().map(|j| j.name.clone()).collect()))
        .unwrap()
}

#[test]
fn a_fitted_model_as_feedforward_tracks_as_computed_torque_does_and_far_better_than_pd() {
    use neuromotor_invdyn::compare::Method;
    let (chain, gravity, _) = frictionless_tsuji();
    let names: Vec<String> = chain.joints().iter().map(|j| j.name.clone()).collect();
    let (kp, kd) = ([60.0, 20.0], [4.0, 1.5]);
    let limits = vec![(-1.0, 1.0), (-0.5, 1.5)];
    let moves = || {
        RandomMoves::new(JointBox { limits: limits.clone() }, &[1.5, 1.5], 0.2, &[0.0, 0.5], 77)
            .unwrap()
            .sequence(&[0.0, 0.5], 8)
            .unwrap()
    };
    let d = moves().duration();
    let cfg = RunConfig { dt: 1e-3, duration: d, sensors: SensorConfig::default(), log: false };
    let run = |c: &mut dyn Controller| {
        let (_, _, mut p) = frictionless_tsuji();
        let r = simulate(&mut p, c, &mut moves(), &cfg).unwrap();
        r.mse.iter().sum::<f64>().sqrt()
    };
    let pd = run(&mut Pid::new(PidGains::pd(&kp, &kd)).unwrap());
    // Computed torque with the exact model at the PD's gains per unit of the inertia at home
    // (the same closed-loop stiffness).
    let mut ws = neuromotor_robot::Workspace::new(&chain);
    let mut mm = nalgebra::DMatrix::zeros(2, 2);
    neuromotor_robot::mass_matrix(&chain, &mut ws, &[0.0, 0.5], &mut mm).unwrap();
    let per = |g: [f64; 2]| [g[0] / mm[(0, 0)], g[1] / mm[(1, 1)]];
    let mut ct = ComputedTorque::new(chain.clone(), gravity, &per(kp), &per(kd)).unwrap();
    let exact = run(&mut ct);
    eprintln!("PD {pd:.3e} rad, computed torque {exact:.3e} rad");
    for method in [Method::Gp, Method::Known] {
        let file = fitted_file(method);
        let model = ModelFeedforward::new(&file, &names).unwrap();
        let mut ff =
            Feedforward::with_pid(model, Pid::new(PidGains::pd(&kp, &kd)).unwrap()).unwrap();
        let rms = run(&mut ff);
        eprintln!("{method:?} feedforward {rms:.3e} rad");
        // A mechanism check, not the experiment's goal: the same order as computed torque with
        // the exact model, and far below PD alone.
        assert!(rms * 50.0 < pd, "{method:?}: {rms:.2e} rad against PD's {pd:.2e}");
        assert!(rms < 2.0 * exact, "{method:?}: {rms:.2e} against computed torque's {exact:.2e}");
    }
}

#[test]
fn a_feedforward_model_that_adapts_on_line_learns_the_friction_it_was_not_fitted_with() {
    use neuromotor_invdyn::compare::Method;
    // Fitted on the frictionless arm, run on the arm with its friction: frozen, the model
    // leaves the friction to the PD; adapting, it learns it from what the arm did.
    let m = models::tsuji_ito();
    let names: Vec<String> = m.chain.joints().iter().map(|j| j.name.clone()).collect();
    let (kp, kd) = ([60.0, 20.0], [4.0, 1.5]);
    let limits = vec![(-1.0, 1.0), (-0.5, 1.5)];
    let moves = || {
        RandomMoves::new(JointBox { limits: limits.clone() }, &[1.5, 1.5], 0.2, &[0.0, 0.5], 78)
            .unwrap()
            .sequence(&[0.0, 0.5], 8)
            .unwrap()
    };
    let cfg = RunConfig {
        dt: 1e-3,
        duration: moves().duration(),
        sensors: SensorConfig::default(),
        log: false,
    };
    let run = |c: &mut dyn Controller| {
        let pc = PlantConfig { gravity: m.gravity, ..PlantConfig::default() };
        let mut p = RigidArm::new(m.chain.clone(), pc).unwrap();
        p.reset(&[0.0, 0.5], &[0.0; 2]).unwrap();
        let r = simulate(&mut p, c, &mut moves(), &cfg).unwrap();
        r.mse.iter().sum::<f64>().sqrt()
    };
    for method in [Method::Features, Method::Lwpr] {
        let file = fitted_file(method);
        let pd = || Pid::new(PidGains::pd(&kp, &kd)).unwrap();
        let model = || ModelFeedforward::new(&file, &names).unwrap();
        let mut frozen = Feedforward::with_pid(model(), pd()).unwrap();
        let fixed = run(&mut frozen);
        let mut ff = Feedforward::with_pid(model(), pd())
            .unwrap()
            .adapting(Adaptation { every: 2, forgetting: 1.0 })
            .unwrap();
        let first = run(&mut ff);
        let second = run(&mut ff);
        eprintln!("{method:?}: frozen {fixed:.3e} rad; adapting {first:.3e}, then {second:.3e}");
        assert!(ff.learned() > 1000, "{}", ff.learned());
        assert!(
            second < 0.7 * fixed,
            "{method:?}: adapting {second:.2e} against frozen {fixed:.2e}"
        );
        // Frozen again, it keeps what it learned.
        ff.freeze(true);
        let n = ff.learned();
        let kept = run(&mut ff);
        assert_eq!(ff.learned(), n);
        assert!(kept < 0.7 * fixed, "{kept:.2e}");
    }
    // A model that does not learn on-line is refused, naming its method; so is adaptation under
    // feedback-error learning.
    let gp = ModelFeedforward::new(&fitted_file(Method::Linear), &names).unwrap();
    let e = Feedforward::with_pid(gp, Pid::new(PidGains::pd(&kp, &kd)).unwrap())
        .unwrap()
        .adapting(Adaptation::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("(linear) does not learn on-line"), "{e}");
    let lw = ModelFeedforward::new(&fitted_file(Method::Lwpr), &names).unwrap();
    let e = Feedforward::with_fel(lw, tsuji_fel(0.5)).unwrap().adapting(Adaptation::default());
    assert!(e.unwrap_err().to_string().contains("under a PID"));
}

#[test]
fn a_feedforward_model_maps_joints_by_name_and_names_those_that_do_not_match() {
    use neuromotor_invdyn::compare::Method;
    let file = fitted_file(Method::Linear);
    let names: Vec<String> = file.joints().unwrap().to_vec();
    // The arm lists its joints the other way round: the torques follow the names.
    let swapped = vec![names[1].clone(), names[0].clone()];
    let mut a = ModelFeedforward::new(&file, &names).unwrap();
    let mut b = ModelFeedforward::new(&file, &swapped).unwrap();
    let (q, qd, qdd) = ([0.3, -0.2], [0.1, 0.4], [1.0, -0.5]);
    let (mut ta, mut tb) = ([0.0; 2], [0.0; 2]);
    a.torque(&q, &qd, &qdd, &mut ta).unwrap();
    let rev = |v: [f64; 2]| [v[1], v[0]];
    b.torque(&rev(q), &rev(qd), &rev(qdd), &mut tb).unwrap();
    assert_eq!(ta, rev(tb));
    let other = vec![names[0].clone(), "elbow_2".to_string()];
    let e = ModelFeedforward::new(&file, &other).unwrap_err().to_string();
    assert!(
        e.contains(&format!("the arm has no {}", names[1]))
            && e.contains("the model has no elbow_2"),
        "{e}"
    );
    let e = ModelFeedforward::new(&file, &names[..1]).unwrap_err().to_string();
    assert!(e.contains("the arm has no"), "{e}");
}
