//! The node's loop closed on a simulated arm in one process (no DDS): it waits for a state of
//! every joint, tracks its reference, keeps every effort within the URDF's limits, refuses bad
//! and foreign states, and the watchdog brakes then stops the arm when the states stop.

use nalgebra::Vector3;
use neuromotor_control::{
    motion_box, velocity_bounds, ArmSetup, Controller, JointBox, Pid, PidGains, RandomMoves,
};
use neuromotor_robot::{models, Plant, PlantConfig, RigidArm};
use neuromotor_ros2::control_loop::{ControlLoop, LoopConfig, Output, StopReason};
use neuromotor_ros2::controller::NodeController;
use neuromotor_ros2::joints::Refusal;
use neuromotor_ros2::msgs::{Header, JointState, Time};
use neuromotor_ros2::reference::ReferenceSource;

/// The tests that run a loop in real time take turns: side by side on a small machine they
/// would measure each other's load, not the node.
static REAL_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

const ROBOT: [u8; 16] = [7; 16];

fn arm() -> (ArmSetup, Vector3<f64>) {
    let m = models::by_name("seven-dof").unwrap();
    (ArmSetup::for_chain(m.chain, &m.gravity).unwrap(), m.gravity)
}

fn message(names: &[String], p: &dyn Plant, t: f64) -> JointState {
    // Reversed, with an extra joint: the loop matches by name.
    let mut name: Vec<String> = names.iter().rev().cloned().collect();
    let mut position: Vec<f64> = p.q().iter().rev().copied().collect();
    let mut velocity: Vec<f64> = p.qd().iter().rev().copied().collect();
    name.push("gripper".into());
    position.push(0.0);
    velocity.push(0.0);
    JointState {
        header: Header { stamp: Time::from_secs_f64(t), frame_id: String::new() },
        name,
        position,
        velocity,
        effort: vec![],
    }
}

/// The built-in random moves of the arm's motion box, seed 3.
fn moves(setup: &ArmSetup) -> RandomMoves {
    RandomMoves::new(
        JointBox { limits: motion_box(&setup.chain, &setup.home) },
        &velocity_bounds(&setup.chain, 0.6),
        0.5,
        &setup.home,
        3,
    )
    .unwrap()
}

fn builtin(moves: RandomMoves) -> ReferenceSource {
    ReferenceSource::Builtin(Box::new(moves))
}

fn config(setup: &ArmSetup) -> LoopConfig {
    LoopConfig {
        state_timeout: 0.05,
        brake_damping: setup.gains.kd.clone(),
        brake_time: 0.1,
        torque_limit: setup.gains.torque_limit.clone(),
    }
}

#[test]
fn the_loop_tracks_waits_clamps_refuses_and_stops_when_the_states_stop() {
    let (setup, gravity) = arm();
    let n = setup.chain.dof();
    let names: Vec<String> = setup.chain.joints().iter().map(|j| j.name.clone()).collect();
    let moves = moves(&setup);
    let mut gains = setup.gains.clone();
    gains.window = 250;
    let pid = Pid::new(gains).unwrap();
    let mut lp = ControlLoop::new(
        names.clone(),
        NodeController::Pid(Box::new(pid)),
        builtin(moves),
        config(&setup),
    )
    .unwrap();
    let mut plant = RigidArm::new(
        setup.chain.clone(),
        PlantConfig { gravity, max_step: 1e-3, ..PlantConfig::default() },
    )
    .unwrap();
    plant.reset(&setup.home, &vec![0.0; n]).unwrap();
    let dt = 0.004;
    // Nothing is commanded before a state of every joint.
    assert_eq!(lp.tick(0.0, dt).unwrap(), Output::Wait);
    let mut partial = message(&names, &plant, 0.0);
    partial.name.remove(0);
    partial.position.remove(0);
    partial.velocity.remove(0);
    assert!(matches!(lp.on_state(&partial, ROBOT, 0.0), Err(Refusal::Missing(_))));
    assert_eq!(lp.tick(0.0, dt).unwrap(), Output::Wait);

    let (mut sq, mut ticks) = (0.0, 0);
    let mut t = 0.0;
    let mut tau = vec![0.0; n];
    let mut stopped = None;
    let mut braked = 0;
    for k in 0..2000 {
        t = k as f64 * dt;
        // The states stop after 6 s.
        if t < 6.0 {
            lp.on_state(&message(&names, &plant, t), ROBOT, t).unwrap();
            if k % 100 == 50 {
                // A foreign publisher and a NaN are refused; the loop goes on.
                assert_eq!(
                    lp.on_state(&message(&names, &plant, t), [9; 16], t),
                    Err(Refusal::Foreign)
                );
                let mut bad = message(&names, &plant, t);
                bad.position[1] = f64::NAN;
                assert!(matches!(lp.on_state(&bad, ROBOT, t), Err(Refusal::NotFinite { .. })));
            }
        } else if k == 1520 {
            // One late state while the brake acts (t = 6.08 s): it does not call the stop
            // off, and the reason names the gap that tripped the watchdog, not this state.
            assert!(braked > 0, "braking at {t}");
            lp.on_state(&message(&names, &plant, t), ROBOT, t).unwrap();
        }
        match lp.tick(t, dt).unwrap() {
            Output::Command(c) => {
                for (j, (&c, l)) in c.iter().zip(&setup.gains.torque_limit).enumerate() {
                    assert!(c.abs() <= *l, "joint {j}: {c} beyond {l}");
                }
                tau.copy_from_slice(c);
            }
            Output::Braking(c) => {
                braked += 1;
                tau.copy_from_slice(c);
            }
            Output::Stopped(r) => {
                stopped = Some(r.clone());
                tau.fill(0.0);
                break;
            }
            Output::Wait => panic!("waiting after a state"),
        }
        plant.step(&tau, dt).unwrap();
        if (1.0..6.0).contains(&t) && braked == 0 {
            // The tracking error, read back from the PID's proportional term.
            let terms = lp.controller().terms();
            for j in 0..n {
                sq += (terms.p[j] / setup.gains.kp[j]).powi(2);
            }
            ticks += 1;
        }
    }
    let c = lp.counters().clone();
    // One foreign and one NaN state every 100 ticks over 6 s, and the partial one.
    assert_eq!(c.foreign, 15, "{c:?}");
    assert_eq!(c.refused, 16, "{c:?}");
    let rms = (sq / (ticks * n) as f64).sqrt();
    assert!(rms < 0.1, "tracking RMS {rms} rad under PID through the loop");
    let r = stopped.expect("the watchdog stopped the arm");
    let StopReason::StateTimeout { last, at } = r.clone();
    assert!(last < 6.0 && at - last > 0.05 && at - last < 0.06, "{r:?}");
    assert!(braked > 0 && braked <= 26, "{braked} braking ticks");
    assert!(t < 6.2, "stopped at {t}");
    assert!(r.to_string().contains("no joint state for"), "{r}");
    assert!(ticks > 1000);
}

#[test]
fn limits_and_sizes_are_checked() {
    let (setup, _) = arm();
    let names: Vec<String> = setup.chain.joints().iter().map(|j| j.name.clone()).collect();
    let pid =
        || NodeController::Pid(Box::new(Pid::new(PidGains::pd(&[1.0; 7], &[1.0; 7])).unwrap()));
    let moves = || builtin(moves(&setup));
    let mut cfg = config(&setup);
    cfg.torque_limit[2] = f64::NAN;
    let e = ControlLoop::new(names.clone(), pid(), moves(), cfg).unwrap_err();
    assert_eq!(e.field, "torque_limit");
    let mut cfg = config(&setup);
    cfg.state_timeout = 0.0;
    assert_eq!(
        ControlLoop::new(names.clone(), pid(), moves(), cfg).unwrap_err().field,
        "state_timeout"
    );
    assert_eq!(
        ControlLoop::new(names[..6].to_vec(), pid(), moves(), config(&setup)).unwrap_err().field,
        "controller"
    );
}

/// The node and the simulated robot over DDS on loopback, each on its own thread: the node
/// waits for the robot's states, tracks its moves under PID, and when the robot stops
/// publishing the watchdog stops the arm and the node says why.
#[test]
fn the_node_drives_the_simulated_robot_over_dds_and_stops_when_it_goes_quiet() {
    let _one_at_a_time = REAL_TIME.lock().unwrap_or_else(|e| e.into_inner());
    use neuromotor_ros2::node::{self, NodeConfig};
    use neuromotor_ros2::{sim, Transport};
    let (setup, gravity) = arm();
    let n = setup.chain.dof();
    let names: Vec<String> = setup.chain.joints().iter().map(|j| j.name.clone()).collect();
    let domain = 60 + (std::process::id() % 60) as u16;
    let cfg = NodeConfig::new(Transport::loopback(domain), 250.0);
    let mut plant = RigidArm::new(
        setup.chain.clone(),
        PlantConfig { gravity, max_step: 1e-3, ..PlantConfig::default() },
    )
    .unwrap();
    plant.reset(&setup.home, &vec![0.0; n]).unwrap();
    let sim_cfg = cfg.clone();
    // The robot publishes for 4 s, then goes quiet.
    let robot = std::thread::spawn(move || {
        sim::run(&sim_cfg, &mut plant, &Default::default(), |t| t > 4.0).unwrap()
    });
    let moves = moves(&setup);
    let mut gains = setup.gains.clone();
    gains.window = 250;
    let mut lp = ControlLoop::new(
        names,
        NodeController::Pid(Box::new(Pid::new(gains).unwrap())),
        builtin(moves),
        config(&setup),
    )
    .unwrap();
    let stats = node::run(&cfg, &mut lp, |t| t > 20.0, |e| eprintln!("{e:?}")).unwrap();
    let sim = robot.join().unwrap();
    eprintln!(
        "{stats:?}\n{sim:?}",
        stats = (stats.ticks, stats.missed, stats.commands, &stats.stopped)
    );
    let r = stats.stopped.clone().expect("the watchdog stopped the arm");
    assert!(r.to_string().contains("no joint state"), "{r}");
    assert!(stats.commands > 500, "{} commands", stats.commands);
    assert!(sim.commands > 500 && sim.refused == 0, "{sim:?}");
    let mut l = stats.latency.clone();
    l.sort_by(f64::total_cmp);
    eprintln!(
        "latency p50 {:.1} µs, p99 {:.1} µs",
        1e6 * l[l.len() / 2],
        1e6 * l[l.len() * 99 / 100]
    );
}

/// An operator's side over DDS, against the node and the simulated robot on loopback: a
/// reference trajectory on `/neuromotor/reference` (one with a joint the arm lacks refused, one
/// by name followed to its end), the node's telemetry read back, and the learning rate set
/// through the node's ROS 2 `set_parameters` service.
#[test]
fn the_reference_telemetry_and_parameters_work_over_dds() {
    let _one_at_a_time = REAL_TIME.lock().unwrap_or_else(|e| e.into_inner());
    use neuromotor_control::{FeatureEvaluator, Fel, FelConfig};
    use neuromotor_ros2::control_loop::{TELEMETRY_ROWS, TELEMETRY_SCALARS};
    use neuromotor_ros2::msgs::{
        Duration, Float64MultiArray, JointTrajectory, JointTrajectoryPoint, Ros2Type,
    };
    use neuromotor_ros2::node::{self, NodeConfig};
    use neuromotor_ros2::reference::TopicReference;
    use neuromotor_ros2::{sim, Transport};
    use ros2_client::rcl_interfaces::{SetParametersRequest, SetParametersResponse};
    use ros2_client::{
        Name, NodeName, NodeOptions, Parameter, ParameterValue, ServiceMapping, ServiceTypeName,
    };
    let (setup, gravity) = arm();
    let n = setup.chain.dof();
    let names: Vec<String> = setup.chain.joints().iter().map(|j| j.name.clone()).collect();
    let domain = 120 + (std::process::id() % 60) as u16;
    let cfg = NodeConfig::new(Transport::loopback(domain), 250.0);
    let mut plant = RigidArm::new(
        setup.chain.clone(),
        PlantConfig { gravity, max_step: 1e-3, ..PlantConfig::default() },
    )
    .unwrap();
    plant.reset(&setup.home, &vec![0.0; n]).unwrap();
    let sim_cfg = cfg.clone();
    let robot = std::thread::spawn(move || {
        sim::run(&sim_cfg, &mut plant, &Default::default(), |t| t > 7.0).unwrap()
    });
    let mut gains = setup.gains.clone();
    gains.window = 250;
    let fcfg = FelConfig::newton_xu(setup.gains.torque_limit.clone(), 0.01, 1);
    let eval =
        FeatureEvaluator::new(setup.features.clone(), Some((&setup.chain, gravity))).unwrap();
    let fel = Fel::new(Pid::new(gains).unwrap(), eval, fcfg).unwrap();
    let lp = ControlLoop::new(
        names.clone(),
        NodeController::Fel(Box::new(fel)),
        ReferenceSource::Topic(TopicReference::new(names.clone())),
        config(&setup),
    )
    .unwrap();
    let node_cfg = cfg.clone();
    let driver = std::thread::spawn(move || {
        let mut lp = lp;
        let stats = node::run(&node_cfg, &mut lp, |t| t > 6.5, |e| eprintln!("{e:?}")).unwrap();
        (stats, lp)
    });

    // The operator.
    let ctx = cfg.transport.context().unwrap();
    let mut op = ctx
        .new_node(NodeName::new("/", "operator").unwrap(), NodeOptions::new().enable_rosout(false))
        .unwrap();
    let qos = ros2_client::DEFAULT_PUBLISHER_QOS;
    let rt = op
        .create_topic(
            &Name::new("/neuromotor", "reference").unwrap(),
            JointTrajectory::type_name(),
            &qos,
        )
        .unwrap();
    let tt = op
        .create_topic(
            &Name::new("/neuromotor", "telemetry").unwrap(),
            Float64MultiArray::type_name(),
            &ros2_client::DEFAULT_SUBSCRIPTION_QOS,
        )
        .unwrap();
    let refs = op.create_publisher::<JointTrajectory>(&rt, None).unwrap();
    let tele = op.create_subscription::<Float64MultiArray>(&tt, None).unwrap();
    let client = op
        .create_client::<SetParametersRequest, SetParametersResponse>(
            ServiceMapping::Enhanced,
            &Name::new("/neuromotor", "set_parameters").unwrap(),
            &ServiceTypeName::new("rcl_interfaces", "SetParameters"),
            qos.clone(),
            qos.clone(),
        )
        .unwrap();
    let spinner = op.spinner().unwrap();
    std::thread::spawn(move || futures::executor::block_on(spinner.spin()));
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let target: Vec<f64> = setup.home.iter().map(|h| h + 0.3).collect();
    let point = |q: &[f64], t: i32| JointTrajectoryPoint {
        positions: q.to_vec(),
        time_from_start: Duration { sec: t, nanosec: 0 },
        ..Default::default()
    };
    let mut bad_names = names.clone();
    bad_names[3] = "elbow_of_another_arm".into();
    refs.publish(JointTrajectory {
        joint_names: bad_names,
        points: vec![point(&target, 2)],
        ..Default::default()
    })
    .unwrap();
    // By name, in reverse order.
    refs.publish(JointTrajectory {
        joint_names: names.iter().rev().cloned().collect(),
        points: vec![point(&target.iter().rev().copied().collect::<Vec<_>>(), 2)],
        ..Default::default()
    })
    .unwrap();
    let set = SetParametersRequest {
        parameter: vec![Parameter {
            name: "learning_rate".into(),
            value: ParameterValue::Double(0.0025),
        }
        .into()],
    };
    let mut answered = None;
    let t0 = std::time::Instant::now();
    client.send_request(set).unwrap();
    let mut last = None;
    while t0.elapsed() < std::time::Duration::from_secs(4) {
        if let Ok(Some((_, r))) = client.receive_response() {
            answered = Some(r.results.iter().all(|r| r.successful));
        }
        while let Ok(Some((m, _))) = tele.take() {
            last = Some(m);
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let (stats, lp) = driver.join().unwrap();
    robot.join().unwrap();
    assert_eq!(answered, Some(true), "the set_parameters service answered");
    let c = lp.counters();
    assert_eq!((c.references, c.refused_references), (1, 1), "{c:?}");
    assert!(stats.stopped.is_none() && stats.commands > 1000, "{stats:?}");
    let m = last.expect("telemetry arrived");
    let s = TELEMETRY_SCALARS.len();
    assert_eq!(m.layout.data_offset as usize, s);
    assert_eq!(m.layout.dim[0].label, TELEMETRY_ROWS.join(","));
    assert_eq!(m.data.len(), s + TELEMETRY_ROWS.len() * n);
    assert_eq!(m.data[1], 0.0025, "the learning rate set over DDS");
    let row = |name: &str| {
        let r = TELEMETRY_ROWS.iter().position(|x| *x == name).unwrap();
        &m.data[s + r * n..s + (r + 1) * n]
    };
    for j in 0..n {
        assert!((row("q_ref")[j] - target[j]).abs() < 1e-9, "the reference ends on the target");
        assert!(
            (row("q")[j] - target[j]).abs() < 0.05,
            "joint {j}: {} vs {}",
            row("q")[j],
            target[j]
        );
    }
}

/// After set-up, taking a state, a control tick (PID + feedback-error learning, its networks
/// learning) and the telemetry allocate nothing — on the built-in reference and on one from the
/// topic.
#[test]
fn the_loop_allocates_nothing_per_state_and_tick() {
    use neuromotor_control::{FeatureEvaluator, Fel, FelConfig};
    use neuromotor_ros2::msgs::{Duration, JointTrajectory, JointTrajectoryPoint};
    use neuromotor_ros2::reference::TopicReference;
    let (setup, gravity) = arm();
    let names: Vec<String> = setup.chain.joints().iter().map(|j| j.name.clone()).collect();
    let moves = moves(&setup);
    let fel = || {
        let cfg = FelConfig::newton_xu(setup.gains.torque_limit.clone(), 0.01, 1);
        let eval =
            FeatureEvaluator::new(setup.features.clone(), Some((&setup.chain, gravity))).unwrap();
        NodeController::Fel(Box::new(
            Fel::new(Pid::new(setup.gains.clone()).unwrap(), eval, cfg).unwrap(),
        ))
    };
    let mut plant = RigidArm::new(
        setup.chain.clone(),
        PlantConfig { gravity, max_step: 1e-3, ..PlantConfig::default() },
    )
    .unwrap();
    plant.reset(&setup.home, &vec![0.0; names.len()]).unwrap();
    let mut msgs: Vec<JointState> =
        (0..400).map(|k| message(&names, &plant, k as f64 * 0.004)).collect();
    for m in &mut msgs {
        m.effort = vec![0.5; m.name.len()];
    }
    let topic = {
        let mut r = TopicReference::new(names.clone());
        let target: Vec<f64> = setup.home.iter().map(|h| h + 0.2).collect();
        r.take(
            &JointTrajectory {
                joint_names: names.clone(),
                points: vec![JointTrajectoryPoint {
                    positions: target,
                    time_from_start: Duration { sec: 1, nanosec: 0 },
                    ..Default::default()
                }],
                ..Default::default()
            },
            0.0,
            &setup.home,
            &vec![0.0; names.len()],
        )
        .unwrap();
        ReferenceSource::Topic(r)
    };
    for reference in [builtin(moves), topic] {
        let mut lp = ControlLoop::new(names.clone(), fel(), reference, config(&setup)).unwrap();
        let mut tele = Vec::new();
        for (k, m) in msgs[..100].iter().enumerate() {
            let t = k as f64 * 0.004;
            lp.on_state(m, ROBOT, t).unwrap();
            lp.tick(t, 0.004).unwrap();
            lp.telemetry(t, &mut tele);
        }
        let n = neuromotor_testkit::allocations(|| {
            for (k, m) in msgs[100..].iter().enumerate() {
                let t = (k + 100) as f64 * 0.004;
                lp.on_state(m, ROBOT, t).unwrap();
                assert!(matches!(lp.tick(t, 0.004).unwrap(), Output::Command(_)));
                lp.telemetry(t, &mut tele);
            }
        });
        assert_eq!(n, 0, "allocations in 300 states and ticks");
        assert!(lp.controller().fel().unwrap().status().updates > 0, "the networks learnt");
    }
}

/// Learning that diverges trips the networks' guard: from then on the arm goes on under
/// feedback alone — the networks' share zero, every command finite and within the limits, the
/// telemetry saying so — and holds its moves as PID does.
#[test]
fn a_diverging_learner_trips_its_guard_and_the_arm_goes_on_under_feedback() {
    use neuromotor_control::{FeatureEvaluator, Fel, FelConfig};
    use neuromotor_ros2::control_loop::{TELEMETRY_ROWS, TELEMETRY_SCALARS};
    let (setup, gravity) = arm();
    let n = setup.chain.dof();
    let names: Vec<String> = setup.chain.joints().iter().map(|j| j.name.clone()).collect();
    let moves = moves(&setup);
    let mut gains = setup.gains.clone();
    gains.window = 250;
    // A learning rate ten thousand times Newton & Xu's.
    let cfg = FelConfig::newton_xu(setup.gains.torque_limit.clone(), 100.0, 1);
    let eval =
        FeatureEvaluator::new(setup.features.clone(), Some((&setup.chain, gravity))).unwrap();
    let fel = Fel::new(Pid::new(gains).unwrap(), eval, cfg).unwrap();
    let mut lp = ControlLoop::new(
        names.clone(),
        NodeController::Fel(Box::new(fel)),
        builtin(moves),
        config(&setup),
    )
    .unwrap();
    let mut plant = RigidArm::new(
        setup.chain.clone(),
        PlantConfig { gravity, max_step: 1e-3, ..PlantConfig::default() },
    )
    .unwrap();
    plant.reset(&setup.home, &vec![0.0; n]).unwrap();
    let (dt, mut tripped_at, mut after, mut sq) = (0.004, None, 0usize, 0.0);
    let mut tele = Vec::new();
    for k in 0..2500 {
        let t = k as f64 * dt;
        lp.on_state(&message(&names, &plant, t), ROBOT, t).unwrap();
        let Output::Command(c) = lp.tick(t, dt).unwrap() else { panic!("a command") };
        for (j, (&c, l)) in c.iter().zip(&setup.gains.torque_limit).enumerate() {
            assert!(c.is_finite() && c.abs() <= *l, "joint {j}: {c}");
        }
        let tau = c.to_vec();
        plant.step(&tau, dt).unwrap();
        let st = lp.controller().fel().unwrap().status();
        if st.diverged.is_some() {
            let first = tripped_at.is_none();
            tripped_at.get_or_insert(t);
            after += 1;
            let terms = lp.controller().terms();
            // From the tick after the trip (joints before the tripping one ran that tick).
            assert!(first || terms.network.iter().all(|v| *v == 0.0), "the networks' share is off");
            if tripped_at.is_some_and(|t0| t > t0 + 1.0) {
                sq += (0..n).map(|j| (terms.p[j] / setup.gains.kp[j]).powi(2)).sum::<f64>();
            }
        }
    }
    let t0 = tripped_at.expect("the guard tripped");
    assert!(t0 < 5.0 && after > 1000, "tripped at {t0} s, {after} ticks after");
    lp.telemetry(10.0, &mut tele);
    let i = TELEMETRY_SCALARS.iter().position(|s| *s == "diverged").unwrap();
    assert_eq!(tele[i], 1.0);
    assert_eq!(tele.len(), TELEMETRY_SCALARS.len() + TELEMETRY_ROWS.len() * n);
    let ticks = after.saturating_sub(250).max(1);
    let rms = (sq / (ticks * n) as f64).sqrt();
    assert!(rms < 0.1, "tracking RMS {rms} rad under feedback alone after the trip");
}
