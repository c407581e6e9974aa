//! A simulated robot behind ROS 2's topics — the stand-in for ros2_control's hardware: it
//! publishes the plant's joint states on `/joint_states` at a fixed rate and applies the latest
//! effort command from `/effort_controller/commands` (held between commands, refused when its
//! length is not the arm's or a value is not finite), with the sensor noise and actuation
//! latency a real arm has ([`SimOptions`]).

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use neuromotor_robot::Plant;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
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
    /// Steps, after the first command, that no new command reached in time (the robot's view
    /// of the controller's missed deadlines).
    pub stale: usize,
}

/// A real arm's imperfections.
#[derive(Debug, Clone, PartialEq)]
pub struct SimOptions {
    /// Standard deviation of the position noise, rad (or m).
    pub position_noise: f64,
    /// Standard deviation of the velocity noise, rad/s (or m/s).
    pub velocity_noise: f64,
    /// From a command's arrival to its torque on the joints, s.
    pub latency: f64,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions { position_noise: 0.0, velocity_noise: 0.0, latency: 0.0, seed: 1 }
    }
}

type Endpoints = (
    ros2_client::Node,
    ros2_client::Publisher<JointState>,
    ros2_client::Subscription<Float64MultiArray>,
);

/// The robot's node: its joint states' writer (best effort) and commands' reader (reliable).
fn open(cfg: &NodeConfig) -> Result<Endpoints, Error> {
    // Before the participant: its threads inherit the policy.
    if let Some(rt) = &cfg.realtime {
        crate::realtime::apply(rt)?;
    }
    let ctx = cfg.transport.context()?;
    let dds = |e: &dyn std::fmt::Debug| Error::Dds(format!("{e:?}"));
    let name = NodeName::new("/", &format!("{}_sim", cfg.name)).map_err(|e| dds(&e))?;
    let mut node = ctx.new_node(name, NodeOptions::new()).map_err(|e| dds(&e))?;
    let sub_qos = ros2_client::DEFAULT_SUBSCRIPTION_QOS;
    let pub_qos = ros2_client::DEFAULT_PUBLISHER_QOS;
    let topic = |name: &str, t, q| {
        node.create_topic(&crate::node::topic_name(name)?, t, q).map_err(|e| dds(&e))
    };
    let states = topic(&cfg.joint_states, JointState::type_name(), &sub_qos)?;
    let command = topic(&cfg.command, Float64MultiArray::type_name(), &pub_qos)?;
    let writer = node.create_publisher(&states, Some(sub_qos)).map_err(|e| dds(&e))?;
    let reader = node.create_subscription(&command, Some(pub_qos)).map_err(|e| dds(&e))?;
    Ok((node, writer, reader))
}

/// Runs `plant` behind the topics of `cfg` (its `rate_hz` is the state rate; the plant steps
/// at it with the last command held) until `until` says stop.
///
/// # Errors
/// DDS refusing the participant, a topic, the reader or the writer; the plant's own error.
pub fn run(
    cfg: &NodeConfig,
    plant: &mut dyn Plant,
    opt: &SimOptions,
    mut until: impl FnMut(f64) -> bool,
) -> Result<SimStats, Error> {
    let normal = |sd: f64, what: &str| {
        Normal::new(0.0, sd).map_err(|_| Error::Dds(format!("{what} noise {sd}: must be ≥ 0")))
    };
    let (nq, nqd) =
        (normal(opt.position_noise, "position")?, normal(opt.velocity_noise, "velocity")?);
    if !(opt.latency >= 0.0 && opt.latency.is_finite()) {
        return Err(Error::Dds(format!("latency {} s: must be finite and ≥ 0", opt.latency)));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(opt.seed);
    let mut pending: VecDeque<(f64, Vec<f64>)> = VecDeque::new();
    let (_node, writer, reader) = open(cfg)?;
    let dds = |e: &dyn std::fmt::Debug| Error::Dds(format!("{e:?}"));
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
        let mut fresh = false;
        while let Some((m, _)) = reader.take().map_err(|e| dds(&e))? {
            if m.data.len() == n && m.data.iter().all(|v| v.is_finite()) {
                pending.push_back((now + opt.latency, m.data));
                stats.commands += 1;
                fresh = true;
            } else {
                stats.refused += 1;
            }
        }
        stats.stale += usize::from(!fresh && stats.commands > 0);
        while pending.front().is_some_and(|(at, _)| *at <= now) {
            let (_, c) = pending.pop_front().expect("checked");
            tau.copy_from_slice(&c);
        }
        plant.step(&tau, dt).map_err(|e| Error::Dds(format!("plant: {e}")))?;
        let msg = JointState {
            header: Header { stamp: Time::from_secs_f64(plant.time()), frame_id: String::new() },
            name: names.clone(),
            position: plant.q().iter().map(|q| q + nq.sample(&mut rng)).collect(),
            velocity: plant.qd().iter().map(|v| v + nqd.sample(&mut rng)).collect(),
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
