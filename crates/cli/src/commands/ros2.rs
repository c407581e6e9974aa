//! `neuromotor ros2 control` and `neuromotor ros2 sim`: the node that drives an arm through
//! ROS 2 (ros2_control's effort interface), and a simulated robot behind the same topics.

use std::net::{IpAddr, Ipv4Addr};

use anyhow::Context as _;
use nalgebra::Vector3;
use neuromotor_control::{
    motion_box, velocity_bounds, ArmSetup, ComputedTorque, FeatureEvaluator, Feedforward, Fel,
    FelConfig, JointBox, ModelFeedforward, Moves, Pid, RandomMoves, BANDWIDTH,
};
use neuromotor_experiments::learn::plant_of;
use neuromotor_invdyn::fit::ModelFile;
use neuromotor_robot::UrdfOptions;
use neuromotor_ros2::control_loop::{ControlLoop, LoopConfig};
use neuromotor_ros2::controller::{load, NodeController, Setting};
use neuromotor_ros2::node::{self, Event, NodeConfig};
use neuromotor_ros2::realtime::Realtime;
use neuromotor_ros2::reference::{CriticalBox, ReferenceSource, TopicReference};
use neuromotor_ros2::sim::{self, SimOptions};
use neuromotor_ros2::Transport;

use crate::args::{Ros2Command, Ros2Common, Ros2ControlArgs, Ros2SimArgs};
use crate::values::{Ros2Controller, Ros2Reference};

pub(crate) fn run(c: Ros2Command) -> anyhow::Result<()> {
    match c {
        Ros2Command::Control(a) => control(a),
        Ros2Command::Sim(a) => simulate(a),
    }
}

/// The arm's generic set-up (as `learn`'s) and the node's names and transport.
fn setup(c: &Ros2Common) -> anyhow::Result<(ArmSetup, Vector3<f64>, NodeConfig)> {
    let opt = UrdfOptions { inertia: c.inertia.into(), ..UrdfOptions::default() };
    let chain = super::load_arm(&c.urdf, &opt)?;
    let gravity = Vector3::new(0.0, 0.0, -9.81);
    let mut setup = ArmSetup::for_chain(chain, &gravity)?;
    setup.gains.window = (c.rate.round() as usize).max(1);
    let only =
        if c.only_loopback { vec![IpAddr::V4(Ipv4Addr::LOCALHOST)] } else { c.interface.clone() };
    let transport = Transport { domain: c.domain, only, security: c.security_enclave.clone() };
    let mut cfg = NodeConfig::new(transport, c.rate);
    cfg.joint_states = c.joint_states.clone();
    cfg.command = c.command.clone();
    cfg.realtime = c.realtime_priority.map(|priority| Realtime { priority, lock_memory: true });
    let nets = if cfg.transport.only.is_empty() {
        "every interface".to_string()
    } else {
        cfg.transport.only.iter().map(|a| a.to_string()).collect::<Vec<_>>().join(", ")
    };
    let sched = match c.realtime_priority {
        Some(p) => format!("to run under SCHED_FIFO priority {p}, memory locked"),
        None => "normal time sharing".into(),
    };
    eprintln!(
        "DDS domain {} on {nets}; joint states on {}, efforts on {} ({} joints, URDF order: {}); \
         {sched}",
        cfg.transport.domain,
        cfg.joint_states,
        cfg.command,
        setup.chain.dof(),
        setup.chain.joints().iter().map(|j| j.name.as_str()).collect::<Vec<_>>().join(", ")
    );
    Ok((setup, gravity, cfg))
}

/// The seed of the moves the networks' input scales are calibrated on.
const CALIBRATION_SEED: u64 = 0x5eed;

/// The controller `a` asks for, on the arm's generic set-up.
fn controller(
    a: &Ros2ControlArgs,
    setup: &ArmSetup,
    gravity: Vector3<f64>,
    moves: &dyn Fn(u64) -> anyhow::Result<RandomMoves>,
) -> anyhow::Result<NodeController> {
    let dt = 1.0 / a.common.rate;
    let names: Vec<String> = setup.chain.joints().iter().map(|j| j.name.clone()).collect();
    let pid = || Pid::new(setup.gains.clone());
    let fel = || -> anyhow::Result<Fel> {
        let cfg = FelConfig::newton_xu(setup.gains.torque_limit.clone(), a.learning_rate, a.seed);
        let eval = FeatureEvaluator::new(setup.features.clone(), Some((&setup.chain, gravity)))?;
        let mut fel = Fel::new(pid()?, eval, cfg)?;
        // The networks' input scales from the arm's own moves, the same whatever --seed (so
        // that saved weights meet the scales they were learnt with).
        fel.calibrate_along(&mut moves(CALIBRATION_SEED)?, dt, 3000);
        if let Some(p) = &a.load_weights {
            let w = load(p, &names, &fel.weight_counts()).map_err(anyhow::Error::msg)?;
            fel.set_weights(&w).with_context(|| format!("the weights of {}", p.display()))?;
        }
        Ok(fel)
    };
    if a.controller == Ros2Controller::ComputedTorque && a.feedforward.is_some() {
        anyhow::bail!(
            "--feedforward goes under --controller pid or fel (computed torque is a model itself)"
        );
    }
    let model = match &a.feedforward {
        Some(p) => {
            let file = ModelFile::read(p)?;
            Some(
                ModelFeedforward::new(&file, &names)
                    .with_context(|| format!("the feedforward of {}", p.display()))?,
            )
        }
        None => None,
    };
    let w = BANDWIDTH;
    Ok(match (a.controller, model) {
        (Ros2Controller::Pid, None) => NodeController::Pid(Box::new(pid()?)),
        (Ros2Controller::Fel, None) => NodeController::Fel(Box::new(fel()?)),
        (Ros2Controller::Pid, Some(m)) => {
            NodeController::Feedforward(Box::new(Feedforward::with_pid(m, pid()?)?))
        }
        (Ros2Controller::Fel, Some(m)) => {
            NodeController::Feedforward(Box::new(Feedforward::with_fel(m, fel()?)?))
        }
        // A model beside it was refused above.
        (Ros2Controller::ComputedTorque, _) => {
            let n = setup.chain.dof();
            NodeController::ComputedTorque(Box::new(ComputedTorque::new(
                setup.chain.clone(),
                gravity,
                &vec![w * w; n],
                &vec![2.0 * w; n],
            )?))
        }
    })
}

fn hex(id: &[u8; 16]) -> String {
    id.iter().map(|b| format!("{b:02x}")).collect()
}

fn report(e: Event) {
    match e {
        Event::Pinned(id) => eprintln!("joint states: pinned the publisher {}", hex(&id)),
        Event::Foreign(id) => {
            eprintln!("joint states: a second publisher {} refused (counted from now)", hex(&id))
        }
        Event::Refused { topic, reason } => eprintln!("{topic}: refused: {reason}"),
        Event::Diverged { at } => eprintln!(
            "learning diverged at {at:.3} s: the guard froze the networks, the arm goes on under \
             feedback alone (set the parameter `reset` to start them again)"
        ),
        Event::Setting { setting, result: Ok(()) } => eprintln!("parameter: {setting:?} applied"),
        Event::Setting { setting, result: Err(r) } => {
            eprintln!("parameter: {setting:?} refused: {r}")
        }
    }
}

fn control(a: Ros2ControlArgs) -> anyhow::Result<()> {
    let (setup, gravity, mut cfg) = setup(&a.common)?;
    cfg.reference = a.reference_topic.clone();
    cfg.telemetry = a.telemetry.clone();
    let moves = |seed: u64| -> anyhow::Result<RandomMoves> {
        Ok(RandomMoves::new(
            JointBox { limits: motion_box(&setup.chain, &setup.home) },
            &velocity_bounds(&setup.chain, 0.6),
            0.5,
            &setup.home,
            seed,
        )?)
    };
    let controller = controller(&a, &setup, gravity, &moves)?;
    let names: Vec<String> = setup.chain.joints().iter().map(|j| j.name.clone()).collect();
    let reference = match a.reference {
        Ros2Reference::Random => ReferenceSource::Builtin(Box::new(moves(a.seed)?)),
        Ros2Reference::Stochastic => {
            let n = setup.chain.dof();
            let ends = CriticalBox {
                joints: JointBox { limits: motion_box(&setup.chain, &setup.home) },
                critical: vec![0.35; n],
            };
            let v = velocity_bounds(&setup.chain, 0.6);
            ReferenceSource::Builtin(Box::new(Moves::new(ends, &v, 1.5, &setup.home, a.seed)?))
        }
        Ros2Reference::Topic => ReferenceSource::Topic(TopicReference::new(names.clone())),
    };
    eprintln!(
        "controller: {}; reference: {}; telemetry on {}; parameters: {}",
        controller.name(),
        match a.reference {
            Ros2Reference::Topic => cfg.reference.clone(),
            Ros2Reference::Random => "built-in random moves".into(),
            Ros2Reference::Stochastic => "built-in stochastic moves (Newton & Xu)".into(),
        },
        cfg.telemetry,
        node::PARAMETERS.join(", ")
    );
    let lcfg = LoopConfig {
        state_timeout: a.state_timeout_ms * 1e-3,
        brake_damping: setup.gains.kd.clone(),
        brake_time: 0.1,
        torque_limit: setup.gains.torque_limit.clone(),
    };
    let mut lp = ControlLoop::new(names, controller, reference, lcfg)?;
    let end = a.common.duration.unwrap_or(f64::INFINITY);
    let stats = node::run(&cfg, &mut lp, |t| t >= end, report).context("the ROS 2 node")?;
    print_stats(&stats, &lp, a.common.rate);
    if let Some(p) = &a.save_weights {
        lp.apply(&Setting::Save(p.clone())).map_err(anyhow::Error::msg)?;
        eprintln!("weights saved to {}", p.display());
    }
    match stats.stopped {
        Some(r) => anyhow::bail!("stopped the arm: {r}"),
        None => Ok(()),
    }
}

fn print_stats(stats: &node::RunStats, lp: &ControlLoop, rate: f64) {
    let pct = |v: &[f64], p: usize| {
        let mut l = v.to_vec();
        l.sort_by(f64::total_cmp);
        l.get((l.len() * p / 100).min(l.len().saturating_sub(1))).map_or(f64::NAN, |v| v * 1e6)
    };
    let c = lp.counters();
    println!(
        "{} ticks at {rate} Hz, {} missed deadlines; {} commands ({} cut to a limit); {} states \
         refused, {} from a second publisher; {} references taken, {} refused; state arrival → \
         command p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs (from the state's DDS source \
         timestamp: p50 {:.0} µs, p99 {:.0} µs); tracking RMS {:.4} rad",
        stats.ticks,
        stats.missed,
        c.commands,
        c.clamped,
        c.refused,
        c.foreign,
        c.references,
        c.refused_references,
        pct(&stats.latency, 50),
        pct(&stats.latency, 99),
        pct(&stats.latency, 100),
        pct(&stats.delivery, 50),
        pct(&stats.delivery, 99),
        c.tracking_rms(lp.dof()),
    );
}

fn simulate(a: Ros2SimArgs) -> anyhow::Result<()> {
    let (setup, gravity, cfg) = setup(&a.common)?;
    let mut plant = plant_of(a.plant.into(), &setup, &gravity)?;
    let opt = SimOptions {
        position_noise: a.position_noise,
        velocity_noise: a.velocity_noise,
        latency: a.latency_ms * 1e-3,
        seed: a.seed,
    };
    let end = a.common.duration.unwrap_or(f64::INFINITY);
    let s = sim::run(&cfg, &mut *plant, &opt, |t| t >= end).context("the simulated robot")?;
    println!(
        "{} states published, {} commands applied, {} refused, {} steps without a fresh command",
        s.states, s.commands, s.refused, s.stale
    );
    Ok(())
}
