//! The control node on DDS: joint states in on `/joint_states` (ROS 2's sensor-data QoS: best
//! effort, the last sample), efforts out on `/effort_controller/commands` (reliable, as
//! ros2_control's `forward_command_controller` subscribes), the [`ControlLoop`] between them at
//! a fixed rate on a thread of its own.

use std::time::{Duration, Instant};

use ros2_client::{Name, NodeName, NodeOptions};

use crate::control_loop::{ControlLoop, Output, StopReason};
use crate::msgs::{Float64MultiArray, JointState, Ros2Type};
use crate::{Error, Transport};

/// Names, rate and transport of the node.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeConfig {
    /// The DDS domain and networks.
    pub transport: Transport,
    /// The node's name.
    pub name: String,
    /// The joint states' topic.
    pub joint_states: String,
    /// The effort commands' topic.
    pub command: String,
    /// Control rate, Hz.
    pub rate_hz: f64,
}

impl NodeConfig {
    /// ROS 2's usual names on `transport` at `rate_hz`.
    pub fn new(transport: Transport, rate_hz: f64) -> NodeConfig {
        NodeConfig {
            transport,
            name: "neuromotor".into(),
            joint_states: "/joint_states".into(),
            command: "/effort_controller/commands".into(),
            rate_hz,
        }
    }
}

/// What a run measured.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunStats {
    /// Ticks run.
    pub ticks: usize,
    /// Ticks that ended after their deadline.
    pub missed: usize,
    /// Commands published.
    pub commands: usize,
    /// From a state's take to its command's publication, s, per command.
    pub latency: Vec<f64>,
    /// Why the loop stopped the arm, if it did.
    pub stopped: Option<StopReason>,
}

/// Splits `/a/b/c` into ROS 2's namespace `/a/b` and base name `c`.
pub(crate) fn topic_name(full: &str) -> Result<Name, Error> {
    let full = if full.starts_with('/') { full.to_string() } else { format!("/{full}") };
    let (ns, base) = full.rsplit_once('/').unwrap_or(("", &full));
    let ns = if ns.is_empty() { "/" } else { ns };
    Name::new(ns, base).map_err(|e| Error::Dds(format!("topic '{full}': {e:?}")))
}

/// Runs `lp` on DDS until `until` says stop (checked every tick) or the loop stops the arm.
///
/// # Errors
/// DDS refusing the participant, a topic, the reader or the writer; the controller's error.
pub fn run(
    cfg: &NodeConfig,
    lp: &mut ControlLoop,
    mut until: impl FnMut(f64) -> bool,
) -> Result<RunStats, Error> {
    if !(cfg.rate_hz > 0.0 && cfg.rate_hz.is_finite()) {
        return Err(Error::Dds(format!("rate {} Hz: must be positive", cfg.rate_hz)));
    }
    let ctx = cfg.transport.context()?;
    let dds = |e: &dyn std::fmt::Debug| Error::Dds(format!("{e:?}"));
    let mut node = ctx
        .new_node(NodeName::new("/", &cfg.name).map_err(|e| dds(&e))?, NodeOptions::new())
        .map_err(|e| dds(&e))?;
    let sub_qos = ros2_client::DEFAULT_SUBSCRIPTION_QOS;
    let pub_qos = ros2_client::DEFAULT_PUBLISHER_QOS;
    let states = node
        .create_topic(&topic_name(&cfg.joint_states)?, JointState::type_name(), &sub_qos)
        .map_err(|e| dds(&e))?;
    let command = node
        .create_topic(&topic_name(&cfg.command)?, Float64MultiArray::type_name(), &pub_qos)
        .map_err(|e| dds(&e))?;
    let reader =
        node.create_subscription::<JointState>(&states, Some(sub_qos)).map_err(|e| dds(&e))?;
    let writer =
        node.create_publisher::<Float64MultiArray>(&command, Some(pub_qos)).map_err(|e| dds(&e))?;
    let dt = 1.0 / cfg.rate_hz;
    let period = Duration::from_secs_f64(dt);
    let start = Instant::now();
    let mut stats = RunStats::default();
    let mut msg = Float64MultiArray::default();
    loop {
        let now = start.elapsed().as_secs_f64();
        if until(now) {
            break;
        }
        // Every state that arrived since the last tick, in order; the last good one counts.
        let mut taken = None;
        while let Some((m, info)) = reader.take().map_err(|e| dds(&e))? {
            let id = rustdds::GUID::from(info.publisher_gid()).to_bytes();
            if lp.on_state(&m, id, now).is_ok() {
                taken = Some(Instant::now());
            }
        }
        let out = lp.tick(now, dt).map_err(|e| Error::Dds(format!("controller: {e}")))?;
        match out {
            Output::Wait => {}
            Output::Command(tau) | Output::Braking(tau) => {
                msg.data.clear();
                msg.data.extend_from_slice(tau);
                writer.publish(msg.clone()).map_err(|e| dds(&e))?;
                stats.commands += 1;
                if let Some(at) = taken {
                    stats.latency.push(at.elapsed().as_secs_f64());
                }
            }
            Output::Stopped(r) => {
                stats.stopped = Some(r.clone());
                break;
            }
        }
        stats.ticks += 1;
        let deadline = period * stats.ticks as u32;
        let elapsed = start.elapsed();
        if elapsed > deadline {
            stats.missed += 1;
        } else {
            std::thread::sleep(deadline - elapsed);
        }
    }
    if stats.stopped.is_some() {
        // Zero torque on every joint: the drives off.
        let zero = Float64MultiArray { data: vec![0.0; lp.dof()], ..Default::default() };
        writer.publish(zero).map_err(|e| dds(&e))?;
    }
    Ok(stats)
}
