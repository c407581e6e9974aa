//! DDS Security as SROS2 configures it, with a keystore made here by OpenSSL's command line
//! (`tests/peer/make_keystore.sh`): the node and the simulated robot, both in the enclave,
//! close the loop; a participant without credentials on the same domain is not heard — its
//! joint states never reach the node, and it never reads the node's commands. Without
//! security, the same intruder is heard (and refused only by the pinning).
#![cfg(feature = "security")]

use std::cell::Cell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use neuromotor_control::{motion_box, velocity_bounds, ArmSetup, JointBox, Pid, RandomMoves};
use neuromotor_robot::{models, Plant, PlantConfig, RigidArm};
use neuromotor_ros2::control_loop::{ControlLoop, LoopConfig};
use neuromotor_ros2::controller::NodeController;
use neuromotor_ros2::msgs::{Float64MultiArray, JointState, Ros2Type};
use neuromotor_ros2::node::{self, NodeConfig};
use neuromotor_ros2::reference::ReferenceSource;
use neuromotor_ros2::{sim, Transport};
use ros2_client::{Name, NodeName, NodeOptions};

struct Run {
    commands: usize,
    foreign: usize,
    intruder_heard: usize,
}

/// The robot and the node on `domain` (in the enclave when `enclave` is given) for 3 s after the
/// node pinned its publisher of joint states (the secure handshakes take seconds on a loaded
/// machine; 20 s at most without a pin), an intruder without credentials publishing joint
/// states and reading commands beside them until the node is done.
fn run(domain: u16, enclave: Option<std::path::PathBuf>) -> Run {
    let m = models::by_name("seven-dof").unwrap();
    let setup = ArmSetup::for_chain(m.chain, &m.gravity).unwrap();
    let n = setup.chain.dof();
    let names: Vec<String> = setup.chain.joints().iter().map(|j| j.name.clone()).collect();
    let mut transport = Transport::loopback(domain);
    transport.security = enclave;
    let cfg = NodeConfig::new(transport, 250.0);
    let mut plant = RigidArm::new(
        setup.chain.clone(),
        PlantConfig { gravity: m.gravity, max_step: 1e-3, ..PlantConfig::default() },
    )
    .unwrap();
    plant.reset(&setup.home, &vec![0.0; n]).unwrap();
    let sim_cfg = cfg.clone();
    let done = Arc::new(AtomicBool::new(false));
    let robot_done = done.clone();
    let robot = std::thread::spawn(move || {
        sim::run(&sim_cfg, &mut plant, &Default::default(), |_| robot_done.load(Ordering::Relaxed))
            .unwrap()
    });
    // The intruder: plain DDS, loopback, the ROS 2 names.
    let intruder_names = names.clone();
    let intruder_done = done.clone();
    let intruder = std::thread::spawn(move || {
        let ctx = Transport::loopback(domain).context().unwrap();
        let mut node =
            ctx.new_node(NodeName::new("/", "intruder").unwrap(), NodeOptions::new()).unwrap();
        let sq = ros2_client::DEFAULT_SUBSCRIPTION_QOS;
        let pq = ros2_client::DEFAULT_PUBLISHER_QOS;
        let st = node
            .create_topic(&Name::new("/", "joint_states").unwrap(), JointState::type_name(), &sq)
            .unwrap();
        let ct = node
            .create_topic(
                &Name::new("/effort_controller", "commands").unwrap(),
                Float64MultiArray::type_name(),
                &pq,
            )
            .unwrap();
        let w = node.create_publisher::<JointState>(&st, Some(sq.clone())).unwrap();
        let r = node.create_subscription::<Float64MultiArray>(&ct, Some(pq)).unwrap();
        let mut heard = 0;
        while !intruder_done.load(Ordering::Relaxed) {
            let forged = JointState {
                name: intruder_names.clone(),
                position: vec![1.0; intruder_names.len()],
                velocity: vec![0.0; intruder_names.len()],
                ..Default::default()
            };
            w.publish(forged).unwrap();
            while let Ok(Some(_)) = r.take() {
                heard += 1;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        heard
    });
    let moves = RandomMoves::new(
        JointBox { limits: motion_box(&setup.chain, &setup.home) },
        &velocity_bounds(&setup.chain, 0.6),
        0.5,
        &setup.home,
        3,
    )
    .unwrap();
    let mut gains = setup.gains.clone();
    gains.window = 250;
    let lcfg = LoopConfig {
        state_timeout: 0.05,
        brake_damping: setup.gains.kd.clone(),
        brake_time: 0.1,
        torque_limit: setup.gains.torque_limit.clone(),
    };
    let mut lp = ControlLoop::new(
        names,
        NodeController::Pid(Box::new(Pid::new(gains).unwrap())),
        ReferenceSource::Builtin(Box::new(moves)),
        lcfg,
    )
    .unwrap();
    let started = Instant::now();
    let pinned_at = Cell::new(None::<f64>);
    let stats = node::run(
        &cfg,
        &mut lp,
        |t| pinned_at.get().map_or(t > 20.0, |p| t > p + 3.0),
        |e| {
            if matches!(e, node::Event::Pinned(_)) && pinned_at.get().is_none() {
                pinned_at.set(Some(started.elapsed().as_secs_f64()));
            }
            eprintln!("{e:?}");
        },
    )
    .unwrap();
    done.store(true, Ordering::Relaxed);
    robot.join().unwrap();
    let intruder_heard = intruder.join().unwrap();
    Run { commands: stats.commands, foreign: lp.counters().foreign, intruder_heard }
}

#[test]
fn only_the_enclave_is_heard_under_dds_security() {
    let dir = tempfile::tempdir().unwrap();
    let o = std::process::Command::new("bash")
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/peer/make_keystore.sh"))
        .arg(dir.path().join("keystore"))
        .arg("neuromotor")
        .output()
        .expect("bash runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let enclave = dir.path().join("keystore/enclaves/neuromotor");
    let domain = 200 + (std::process::id() % 30) as u16;
    // Plain DDS: the intruder is heard both ways.
    let plain = run(domain, None);
    assert!(plain.commands > 300, "{}", plain.commands);
    assert!(plain.foreign > 0 || plain.intruder_heard > 0, "the intruder was heard");
    let secure = run(domain, Some(enclave.clone()));
    assert!(secure.commands > 300, "the loop closes under security: {}", secure.commands);
    assert_eq!((secure.foreign, secure.intruder_heard), (0, 0), "nothing of the intruder");
    // An enclave that lacks a file is named.
    std::fs::remove_file(enclave.join("permissions.p7s")).unwrap();
    let mut t = Transport::loopback(domain);
    t.security = Some(enclave);
    let e = t.context().err().expect("refused").to_string();
    assert!(e.contains("permissions.p7s"), "{e}");
}
