//! The control node on DDS: joint states in on `/joint_states` (ROS 2's sensor-data QoS: best
//! effort), efforts out on `/effort_controller/commands` (reliable, as ros2_control's
//! `forward_command_controller` subscribes), a reference on `/neuromotor/reference`, telemetry
//! on `/neuromotor/telemetry`, and the operator's settings as the node's ROS 2 parameters.
//!
//! The loop is driven by the robot: each joint state that arrives is answered at once by its
//! command (what ros2_control's read → update → write does in one cycle), so the latency it adds
//! is the controller's compute and one publication, not a wait for a timer. When the states
//! stop, the loop still wakes every period so that the watchdog brakes the arm.

use std::sync::mpsc;
use std::time::{Duration, Instant, SystemTime};

use mio::{Events, Interest, Poll, Token};
use ros2_client::{Name, NodeName, NodeOptions, ParameterValue};

use crate::control_loop::{ControlLoop, Output, StopReason, TELEMETRY_ROWS, TELEMETRY_SCALARS};
use crate::controller::Setting;
use crate::msgs::{
    Float64MultiArray, JointState, JointTrajectory, MultiArrayDimension, MultiArrayLayout, Ros2Type,
};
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
    /// The reference trajectories' topic.
    pub reference: String,
    /// The telemetry's topic.
    pub telemetry: String,
    /// Telemetry every this many commands (0: none).
    pub telemetry_every: usize,
    /// The robot's state rate, Hz: the controller's time step, and the watchdog's wake-up.
    pub rate_hz: f64,
    /// Real-time scheduling, applied to the calling thread before the DDS participant starts
    /// (its threads inherit it); `None`: Linux's normal time sharing.
    pub realtime: Option<crate::realtime::Realtime>,
}

impl NodeConfig {
    /// ROS 2's usual names on `transport` at `rate_hz`; telemetry at about 50 Hz.
    pub fn new(transport: Transport, rate_hz: f64) -> NodeConfig {
        NodeConfig {
            transport,
            name: "neuromotor".into(),
            joint_states: "/joint_states".into(),
            command: "/effort_controller/commands".into(),
            reference: "/neuromotor/reference".into(),
            telemetry: "/neuromotor/telemetry".into(),
            telemetry_every: (rate_hz / 50.0).round().max(1.0) as usize,
            rate_hz,
            realtime: None,
        }
    }
}

/// What a run measured.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunStats {
    /// Control ticks run (commands, brakes and waits).
    pub ticks: usize,
    /// Missed deadlines: a command published more than one period after its state arrived,
    /// or a state that was overtaken by the next before the loop acted on it.
    pub missed: usize,
    /// Commands published.
    pub commands: usize,
    /// From a state's arrival (the loop's wake-up) to its command's publication, s.
    pub latency: Vec<f64>,
    /// From a state's DDS source timestamp (the robot's clock) to its command's publication,
    /// s: the transport's delivery too (meaningful when both run on one clock).
    pub delivery: Vec<f64>,
    /// Why the loop stopped the arm, if it did.
    pub stopped: Option<StopReason>,
}

/// What the node reports as it runs.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// The publisher of joint states the loop pinned (its DDS GUID).
    Pinned([u8; 16]),
    /// A second publisher of joint states, refused (reported once each).
    Foreign([u8; 16]),
    /// A message refused (the first few of each topic are reported; all are counted).
    Refused {
        /// The topic.
        topic: String,
        /// Why.
        reason: String,
    },
    /// The learning's divergence guard tripped: the arm goes on under feedback alone.
    Diverged {
        /// The loop's time, s.
        at: f64,
    },
    /// An operator's setting applied, or refused with its reason.
    Setting {
        /// What was asked.
        setting: Setting,
        /// `Err` with the reason when it was not applied.
        result: Result<(), String>,
    },
}

/// Splits `/a/b/c` into ROS 2's namespace `/a/b` and base name `c`.
pub(crate) fn topic_name(full: &str) -> Result<Name, Error> {
    let full = if full.starts_with('/') { full.to_string() } else { format!("/{full}") };
    let (ns, base) = full.rsplit_once('/').unwrap_or(("", &full));
    let ns = if ns.is_empty() { "/" } else { ns };
    Name::new(ns, base).map_err(|e| Error::Dds(format!("topic '{full}': {e:?}")))
}

/// The node's parameters and what each sets: `learning_rate` (double), `frozen` (bool),
/// `reset` (bool: true resets the networks), `save_weights` and `load_weights` (a file path).
pub const PARAMETERS: [&str; 5] =
    ["learning_rate", "frozen", "reset", "save_weights", "load_weights"];

fn setting(name: &str, v: &ParameterValue) -> Result<Option<Setting>, String> {
    match (name, v) {
        ("learning_rate", ParameterValue::Double(x)) if x.is_finite() && *x >= 0.0 => {
            Ok(Some(Setting::LearningRate(*x)))
        }
        ("learning_rate", _) => Err("learning_rate: a double, finite and ≥ 0".into()),
        ("frozen", ParameterValue::Boolean(b)) => Ok(Some(Setting::Freeze(*b))),
        ("reset", ParameterValue::Boolean(b)) => Ok(b.then_some(Setting::Reset)),
        ("save_weights" | "load_weights", ParameterValue::String(p)) if p.is_empty() => Ok(None),
        ("save_weights", ParameterValue::String(p)) => Ok(Some(Setting::Save(p.into()))),
        ("load_weights", ParameterValue::String(p)) => Ok(Some(Setting::Load(p.into()))),
        ("frozen" | "reset", _) => Err(format!("{name}: a bool")),
        ("save_weights" | "load_weights", _) => Err(format!("{name}: a string (a file path)")),
        _ => Err(format!("no parameter '{name}' (the node's: {})", PARAMETERS.join(", "))),
    }
}

fn node_options(lp: &ControlLoop, tx: mpsc::Sender<Setting>) -> NodeOptions {
    let lr = lp.controller().fel().map_or(0.0, |f| f.learning_rate());
    NodeOptions::new()
        .declare_parameter("learning_rate", ParameterValue::Double(lr))
        .declare_parameter("frozen", ParameterValue::Boolean(false))
        .declare_parameter("reset", ParameterValue::Boolean(false))
        .declare_parameter("save_weights", ParameterValue::String(String::new()))
        .declare_parameter("load_weights", ParameterValue::String(String::new()))
        .parameter_validator(Box::new(|n: &str, v: &ParameterValue| setting(n, v).map(|_| ())))
        .parameter_set_action(Box::new(move |n: &str, v: &ParameterValue| {
            if let Some(s) = setting(n, v)? {
                tx.send(s).map_err(|_| "the control loop has ended".to_string())?;
            }
            Ok(())
        }))
}

fn telemetry_layout(n: usize) -> MultiArrayLayout {
    let rows = TELEMETRY_ROWS.len() as u32;
    let n = n as u32;
    MultiArrayLayout {
        dim: vec![
            MultiArrayDimension { label: TELEMETRY_ROWS.join(","), size: rows, stride: rows * n },
            MultiArrayDimension { label: "joint".into(), size: n, stride: n },
        ],
        data_offset: TELEMETRY_SCALARS.len() as u32,
    }
}

const STATES: Token = Token(0);
const REFERENCE: Token = Token(1);
/// Refusals reported per topic (all are counted).
const REPORTED: usize = 5;

fn wall_nanos() -> i64 {
    SystemTime::now().duration_since(SystemTime::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as i64)
}

/// The node's DDS side: its readers and writers, the parameter channel, the spinner serving
/// the parameter services.
struct Endpoints {
    node: ros2_client::Node,
    states: ros2_client::Subscription<JointState>,
    refs: ros2_client::Subscription<JointTrajectory>,
    command: ros2_client::Publisher<Float64MultiArray>,
    telemetry: ros2_client::Publisher<Float64MultiArray>,
    settings: mpsc::Receiver<Setting>,
    spin: std::thread::JoinHandle<ros2_client::CreateResult<()>>,
    /// Wakes the loop when a state or a reference arrives.
    poll: Poll,
}

fn dds(e: &dyn std::fmt::Debug) -> Error {
    Error::Dds(format!("{e:?}"))
}

fn poll_error(e: std::io::Error) -> Error {
    Error::Dds(format!("poll: {e}"))
}

impl Endpoints {
    fn open(cfg: &NodeConfig, lp: &ControlLoop) -> Result<Endpoints, Error> {
        // Before the participant: its threads inherit the policy.
        if let Some(rt) = &cfg.realtime {
            crate::realtime::apply(rt)?;
        }
        let ctx = cfg.transport.context()?;
        let (tx, settings) = mpsc::channel();
        let name = NodeName::new("/", &cfg.name).map_err(|e| dds(&e))?;
        let mut node = ctx.new_node(name, node_options(lp, tx)).map_err(|e| dds(&e))?;
        // Declaring the parameters sets each to its present value: nothing to apply.
        while settings.try_recv().is_ok() {}
        let sub_qos = ros2_client::DEFAULT_SUBSCRIPTION_QOS;
        let pub_qos = ros2_client::DEFAULT_PUBLISHER_QOS;
        let topic =
            |name: &str, t, q| node.create_topic(&topic_name(name)?, t, q).map_err(|e| dds(&e));
        let states = topic(&cfg.joint_states, JointState::type_name(), &sub_qos)?;
        let command = topic(&cfg.command, Float64MultiArray::type_name(), &pub_qos)?;
        let reference = topic(&cfg.reference, JointTrajectory::type_name(), &pub_qos)?;
        let telemetry = topic(&cfg.telemetry, Float64MultiArray::type_name(), &sub_qos)?;
        let mut states =
            node.create_subscription(&states, Some(sub_qos.clone())).map_err(|e| dds(&e))?;
        let mut refs =
            node.create_subscription(&reference, Some(pub_qos.clone())).map_err(|e| dds(&e))?;
        let poll = Poll::new().map_err(poll_error)?;
        poll.registry().register(&mut states, STATES, Interest::READABLE).map_err(poll_error)?;
        poll.registry().register(&mut refs, REFERENCE, Interest::READABLE).map_err(poll_error)?;
        let command = node.create_publisher(&command, Some(pub_qos)).map_err(|e| dds(&e))?;
        let telemetry = node.create_publisher(&telemetry, Some(sub_qos)).map_err(|e| dds(&e))?;
        let spinner = node.spinner().map_err(|e| dds(&e))?;
        let spin = std::thread::spawn(move || futures::executor::block_on(spinner.spin()));
        Ok(Endpoints { node, states, refs, command, telemetry, settings, spin, poll })
    }

    fn close(self) {
        self.node.stop_spinner();
        let _ = self.spin.join();
    }
}

/// What the loop has reported once (refusals per topic, second publishers).
#[derive(Default)]
struct Reported {
    states: usize,
    references: usize,
    foreign: Vec<[u8; 16]>,
    diverged: bool,
}

/// Takes every joint state that arrived; how many were accepted, and the last one's DDS
/// source timestamp (ns).
fn take_states(
    cfg: &NodeConfig,
    ep: &Endpoints,
    lp: &mut ControlLoop,
    now: f64,
    rep: &mut Reported,
    on_event: &mut impl FnMut(Event),
) -> Result<(usize, Option<i64>), Error> {
    let (mut fresh, mut source) = (0usize, None);
    while let Some((m, info)) = ep.states.take().map_err(|e| dds(&e))? {
        let id = rustdds::GUID::from(info.publisher_gid()).to_bytes();
        let was = lp.pinned();
        match lp.on_state(&m, id, now) {
            Ok(()) => {
                fresh += 1;
                source = info.source_timestamp().map(|t| t.to_nanos());
                if was.is_none() {
                    on_event(Event::Pinned(id));
                }
            }
            Err(crate::joints::Refusal::Foreign) => {
                if !rep.foreign.contains(&id) {
                    rep.foreign.push(id);
                    on_event(Event::Foreign(id));
                }
            }
            Err(e) if rep.states < REPORTED => {
                rep.states += 1;
                let reason = e.to_string();
                on_event(Event::Refused { topic: cfg.joint_states.clone(), reason });
            }
            Err(_) => {}
        }
    }
    Ok((fresh, source))
}

/// Applies the operator's settings and takes the reference trajectories that arrived.
fn take_inputs(
    cfg: &NodeConfig,
    ep: &Endpoints,
    lp: &mut ControlLoop,
    now: f64,
    rep: &mut Reported,
    on_event: &mut impl FnMut(Event),
) -> Result<(), Error> {
    while let Ok(s) = ep.settings.try_recv() {
        let result = lp.apply(&s);
        on_event(Event::Setting { setting: s, result });
    }
    while let Some((m, _)) = ep.refs.take().map_err(|e| dds(&e))? {
        if let Err(e) = lp.on_reference(&m, now) {
            if rep.references < REPORTED {
                rep.references += 1;
                let reason = e.to_string();
                on_event(Event::Refused { topic: cfg.reference.clone(), reason });
            }
        }
    }
    Ok(())
}

/// Runs `lp` on DDS until `until` says stop (checked at every wake-up) or the loop stops the
/// arm, telling `on_event` what happens.
///
/// # Errors
/// DDS refusing the participant, a topic, the reader or the writer; the controller's error.
pub fn run(
    cfg: &NodeConfig,
    lp: &mut ControlLoop,
    mut until: impl FnMut(f64) -> bool,
    mut on_event: impl FnMut(Event),
) -> Result<RunStats, Error> {
    if !(cfg.rate_hz > 0.0 && cfg.rate_hz.is_finite()) {
        return Err(Error::Dds(format!("rate {} Hz: must be positive", cfg.rate_hz)));
    }
    let mut ep = Endpoints::open(cfg, lp)?;
    let mut events = Events::with_capacity(8);
    let dt = 1.0 / cfg.rate_hz;
    let period = Duration::from_secs_f64(dt);
    let start = Instant::now();
    let mut stats = RunStats::default();
    let mut msg = Float64MultiArray::default();
    let mut tmsg = Float64MultiArray { layout: telemetry_layout(lp.dof()), data: Vec::new() };
    let mut rep = Reported::default();
    let mut last_tick = start;
    let result = loop {
        let wait = period.saturating_sub(last_tick.elapsed());
        ep.poll.poll(&mut events, Some(wait)).map_err(poll_error)?;
        let wake = Instant::now();
        let now = start.elapsed().as_secs_f64();
        if until(now) {
            break Ok(());
        }
        take_inputs(cfg, &ep, lp, now, &mut rep, &mut on_event)?;
        let (fresh, source) = take_states(cfg, &ep, lp, now, &mut rep, &mut on_event)?;
        // A state answers at once; without one the loop ticks once a period (the watchdog).
        if fresh == 0 && last_tick.elapsed() < period {
            continue;
        }
        last_tick = wake;
        stats.missed += fresh.saturating_sub(1);
        let out = match lp.tick(now, dt) {
            Ok(o) => o,
            Err(e) => break Err(Error::Dds(format!("controller: {e}"))),
        };
        stats.ticks += 1;
        match out {
            Output::Wait => continue,
            Output::Command(tau) | Output::Braking(tau) => {
                msg.data.clear();
                msg.data.extend_from_slice(tau);
                ep.command.publish(msg.clone()).map_err(|e| dds(&e))?;
                stats.commands += 1;
                if fresh > 0 {
                    let l = wake.elapsed();
                    stats.missed += usize::from(l > period);
                    stats.latency.push(l.as_secs_f64());
                    if let Some(s) = source {
                        stats.delivery.push((wall_nanos() - s) as f64 * 1e-9);
                    }
                }
            }
            Output::Stopped(r) => {
                stats.stopped = Some(r.clone());
                break Ok(());
            }
        }
        if !rep.diverged && lp.controller().fel().is_some_and(|f| f.status().diverged.is_some()) {
            rep.diverged = true;
            on_event(Event::Diverged { at: now });
        }
        if cfg.telemetry_every > 0 && stats.commands % cfg.telemetry_every == 0 {
            lp.telemetry(now, &mut tmsg.data);
            ep.telemetry.publish(tmsg.clone()).map_err(|e| dds(&e))?;
        }
    };
    if stats.stopped.is_some() || result.is_err() {
        // Zero torque on every joint: the drives off.
        let zero = Float64MultiArray { data: vec![0.0; lp.dof()], ..Default::default() };
        ep.command.publish(zero).map_err(|e| dds(&e))?;
    }
    ep.close();
    result.map(|()| stats)
}
