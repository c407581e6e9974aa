//! A simulated robot behind ROS 2's topics — the stand-in for ros2_control's hardware: it
//! publishes the plant's joint states on `/joint_states` at a fixed rate and applies the latest
//! effort command from `/effort_controller/commands` (held between commands, refused when its
//! length is not the arm's or a value is not finite).

use std::time::{Duration, Instant};

use neuromotor_robot::Plant;
use ros2_client::{NodeName, NodeOptions};

use crate::msgs::{Float64MultiArray, Header, JointState, Ros2Type, Time};
use crate::node::NodeConfig;
use crate::Error;

/// What the simulated robot counted.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SimStats {
    /// States published.
    pub states: usize,
    /// Commands applied.
    pub commands: usize,
    /// Commands refused (wrong length, not finite).
    pub refused: usize,
}

/// Runs `plant` behind the topics of `cfg` (its `rate_hz` is the state rate; the plant steps
/// at it with the last command held) until `until` says stop.
///
/// # Errors
/// DDS refusing the participant, a topic, the reader or the writer; the plant's own error.
pub fn run(
    cfg: &NodeConfig,
    plant: &mut dyn Plant,
    mut until: impl FnMut(f64) -> bool,
) -> Result<SimStats, Error> {
    let ctx = cfg.transport.context()?;
    let dds = |e: &dyn std::fmt::Debug| Error::Dds(format!("{e:?}"));
    let mut node = ctx
        .new_node(
            NodeName::new("/", &format!("{}_sim", cfg.name)).map_err(|e| dds(&e))?,
            NodeOptions::new(),
        )
        .map_err(|e| dds(&e))?;
    let sub_qos = ros2_client::DEFAULT_SUBSCRIPTION_QOS;
    let pub_qos = ros2_client::DEFAULT_PUBLISHER_QOS;
    let states = node
        .create_topic(
            &crate::node::topic_name(&cfg.joint_states)?,
            JointState::type_name(),
            &sub_qos,
        )
        .map_err(|e| dds(&e))?;
    let command = node
        .create_topic(
            &crate::node::topic_name(&cfg.command)?,
            Float64MultiArray::type_name(),
            &pub_qos,
        )
        .map_err(|e| dds(&e))?;
    let writer =
        node.create_publisher::<JointState>(&states, Some(sub_qos)).map_err(|e| dds(&e))?;
    let reader = node
        .create_subscription::<Float64MultiArray>(&command, Some(pub_qos))
        .map_err(|e| dds(&e))?;
    let n = plant.dof();
    let names: Vec<String> = plant.chain().joints().iter().map(|j| j.name.clone()).collect();
    let dt = 1.0 / cfg.rate_hz;
    let period = Duration::from_secs_f64(dt);
    let mut tau = vec![0.0; n];
    let mut stats = SimStats::default();
    let start = Instant::now();
    let mut k: u32 = 0;
    loop {
        let now = start.elapsed().as_secs_f64();
        if until(now) {
            break;
        }
        while let Some((m, _)) = reader.take().map_err(|e| dds(&e))? {
            if m.data.len() == n && m.data.iter().all(|v| v.is_finite()) {
                tau.copy_from_slice(&m.data);
                stats.commands += 1;
            } else {
                stats.refused += 1;
            }
        }
        plant.step(&tau, dt).map_err(|e| Error::Dds(format!("plant: {e}")))?;
        let msg = JointState {
            header: Header { stamp: Time::from_secs_f64(plant.time()), frame_id: String::new() },
            name: names.clone(),
            position: plant.q().to_vec(),
            velocity: plant.qd().to_vec(),
            effort: plant.applied_torque().to_vec(),
        };
        writer.publish(msg).map_err(|e| dds(&e))?;
        stats.states += 1;
        k += 1;
        let deadline = period * k;
        let elapsed = start.elapsed();
        if elapsed < deadline {
            std::thread::sleep(deadline - elapsed);
        }
    }
    Ok(stats)
}
