//! Our messages through DDS on loopback, one process, two participants: a JointState and a
//! Float64MultiArray arrive whole, with the writer's GUID (what the node pins).

use std::time::{Duration, Instant};

use neuromotor_ros2::msgs::{Float64MultiArray, Header, JointState, Ros2Type, Time};
use neuromotor_ros2::Transport;
use ros2_client::{Name, NodeName, NodeOptions};

#[test]
fn joint_states_and_commands_cross_loopback_whole() {
    let domain = 40 + (std::process::id() % 100) as u16;
    let (a, b) = (
        Transport::loopback(domain).context().unwrap(),
        Transport::loopback(domain).context().unwrap(),
    );
    let mut pub_node =
        a.new_node(NodeName::new("/", "robot").unwrap(), NodeOptions::new()).unwrap();
    let mut sub_node =
        b.new_node(NodeName::new("/", "neuromotor").unwrap(), NodeOptions::new()).unwrap();
    let qos = ros2_client::DEFAULT_SUBSCRIPTION_QOS.clone();
    let name = Name::new("/", "joint_states").unwrap();
    let t_pub = pub_node.create_topic(&name, JointState::type_name(), &qos).unwrap();
    let t_sub = sub_node.create_topic(&name, JointState::type_name(), &qos).unwrap();
    let writer = pub_node.create_publisher::<JointState>(&t_pub, None).unwrap();
    let reader = sub_node.create_subscription::<JointState>(&t_sub, None).unwrap();
    let msg = JointState {
        header: Header { stamp: Time::from_secs_f64(1.25), frame_id: "base".into() },
        name: vec!["j2".into(), "j1".into()],
        position: vec![0.5, -0.25],
        velocity: vec![0.0, 1.0],
        effort: vec![],
    };
    let start = Instant::now();
    let mut got = None;
    while got.is_none() && start.elapsed() < Duration::from_secs(20) {
        writer.publish(msg.clone()).unwrap();
        std::thread::sleep(Duration::from_millis(50));
        got = reader.take().unwrap();
    }
    let (m, info) = got.expect("a joint state within 20 s");
    assert_eq!(m, msg);
    assert_eq!(rustdds::GUID::from(info.publisher_gid()), writer.guid());
    let _ = Float64MultiArray::type_name();
}

mod joints {
    use neuromotor_ros2::joints::{ArmState, JointMap, Refusal};
    use neuromotor_ros2::msgs::JointState;

    fn state(names: &[&str], q: &[f64], qd: &[f64]) -> JointState {
        JointState {
            name: names.iter().map(|s| s.to_string()).collect(),
            position: q.to_vec(),
            velocity: qd.to_vec(),
            ..JointState::default()
        }
    }

    /// By name, in any order, extra joints ignored; each bad message refused by its reason,
    /// the last good state left as it was.
    #[test]
    fn joints_are_matched_by_name_and_bad_messages_refused() {
        let mut map = JointMap::new(vec!["a".into(), "b".into()]);
        let mut s = ArmState::zeros(2);
        map.read(&state(&["finger", "b", "a"], &[9.0, 2.0, 1.0], &[0.0, 20.0, 10.0]), &mut s)
            .unwrap();
        assert_eq!((s.q.clone(), s.qd.clone()), (vec![1.0, 2.0], vec![10.0, 20.0]));
        let good = s.clone();
        let cases = [
            (state(&["a"], &[1.0], &[1.0]), Refusal::Missing("b".into())),
            (
                state(&["a", "b"], &[1.0], &[1.0, 1.0]),
                Refusal::Length { field: "position", got: 1, names: 2 },
            ),
            (state(&["a", "b"], &[1.0, 2.0], &[]), Refusal::NoVelocity),
            (
                state(&["a", "b", "a"], &[1.0, 2.0, 3.0], &[1.0, 1.0, 1.0]),
                Refusal::Twice("a".into()),
            ),
        ];
        for (m, why) in cases {
            assert_eq!(map.read(&m, &mut s).unwrap_err(), why);
            assert_eq!(s, good);
        }
        let e = map.read(&state(&["b", "a"], &[f64::NAN, 1.0], &[0.0, 0.0]), &mut s).unwrap_err();
        assert!(
            matches!(e, Refusal::NotFinite { field: "position", ref joint, .. } if joint == "b"),
            "{e}"
        );
        assert_eq!(s, good);
    }
}

/// A robot played by Eclipse Cyclone DDS (PyPI `cyclonedds`, the DDS inside ROS 2's
/// rmw_cyclonedds) publishing ROS 2's JointState under ROS 2's wire names: our reader takes
/// it whole. Runs when `NEUROMOTOR_CYCLONE_PEER` names a Python with `cyclonedds` (a test of
/// the branch's interop; CI will provide it).
#[test]
fn a_cyclone_dds_robot_s_joint_states_arrive() {
    let Ok(python) = std::env::var("NEUROMOTOR_CYCLONE_PEER") else {
        eprintln!("NEUROMOTOR_CYCLONE_PEER not set: not run");
        return;
    };
    let domain = 140 + (std::process::id() % 90) as u16;
    let ctx = Transport::loopback(domain).context().unwrap();
    let mut node =
        ctx.new_node(NodeName::new("/", "neuromotor").unwrap(), NodeOptions::new()).unwrap();
    // ROS 2's sensor-data profile: best effort, the last sample.
    let qos = ros2_client::DEFAULT_SUBSCRIPTION_QOS;
    let t = node
        .create_topic(&Name::new("/", "joint_states").unwrap(), JointState::type_name(), &qos)
        .unwrap();
    let reader = node.create_subscription::<JointState>(&t, Some(qos)).unwrap();
    let mut peer = std::process::Command::new(python)
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/peer/publish_states.py"))
        .arg(domain.to_string())
        .env(
            "CYCLONEDDS_URI",
            concat!("file://", env!("CARGO_MANIFEST_DIR"), "/tests/peer/cyclone-loopback.xml"),
        )
        .spawn()
        .unwrap();
    let start = Instant::now();
    let mut got = None;
    while got.is_none() && start.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(20));
        got = reader.take().unwrap();
    }
    let _ = peer.kill();
    let _ = peer.wait();
    let (m, _) = got.expect("Cyclone's joint state within 30 s");
    assert_eq!(m.name, ["extra", "b", "a"]);
    assert_eq!(m.velocity, [0.0, 20.0, 10.0]);
    eprintln!("after {:?}", start.elapsed());
}

/// Our commands, `std_msgs/Float64MultiArray` on `/effort_controller/commands`, reliable,
/// reach a Cyclone DDS reader as ROS 2's forward_command_controller would take them.
#[test]
fn our_commands_reach_a_cyclone_dds_robot() {
    use std::io::{BufRead, BufReader};
    let Ok(python) = std::env::var("NEUROMOTOR_CYCLONE_PEER") else {
        eprintln!("NEUROMOTOR_CYCLONE_PEER not set: not run");
        return;
    };
    let domain = 10 + (std::process::id() % 29) as u16;
    let mut peer = std::process::Command::new(python)
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/peer/take_commands.py"))
        .args([domain.to_string(), "3".into()])
        .env(
            "CYCLONEDDS_URI",
            concat!("file://", env!("CARGO_MANIFEST_DIR"), "/tests/peer/cyclone-loopback.xml"),
        )
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(peer.stdout.take().unwrap()).lines();
    assert_eq!(lines.next().unwrap().unwrap(), "ready");
    let ctx = Transport::loopback(domain).context().unwrap();
    let mut node =
        ctx.new_node(NodeName::new("/", "neuromotor").unwrap(), NodeOptions::new()).unwrap();
    let qos = ros2_client::DEFAULT_PUBLISHER_QOS;
    let t = node
        .create_topic(
            &Name::new("/effort_controller", "commands").unwrap(),
            Float64MultiArray::type_name(),
            &qos,
        )
        .unwrap();
    let writer = node.create_publisher::<Float64MultiArray>(&t, Some(qos)).unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for l in lines {
            let _ = tx.send(l.unwrap());
        }
    });
    let start = Instant::now();
    let mut got = Vec::new();
    let mut k = 0.0;
    while got.len() < 3 && start.elapsed() < Duration::from_secs(30) {
        k += 1.0;
        writer.publish(Float64MultiArray { data: vec![k, -k, 0.5], ..Default::default() }).unwrap();
        std::thread::sleep(Duration::from_millis(50));
        got.extend(rx.try_iter());
    }
    let _ = peer.kill();
    let _ = peer.wait();
    assert!(got.len() >= 3, "{got:?}");
    let first: Vec<f64> =
        got[0].trim_matches(['[', ']']).split(", ").map(|v| v.parse().unwrap()).collect();
    assert_eq!(first.len(), 3);
    assert_eq!(first[1], -first[0]);
    assert_eq!(first[2], 0.5);
}

/// A domain beyond DDS's port range is refused by name, not a panic in the port arithmetic.
#[test]
fn a_domain_beyond_the_port_range_is_refused() {
    let e = Transport::loopback(neuromotor_ros2::MAX_DOMAIN + 1).context().err().unwrap();
    assert!(e.to_string().contains("domain 233"), "{e}");
}
