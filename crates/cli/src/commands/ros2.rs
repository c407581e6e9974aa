//! `neuromotor ros2 control` and `neuromotor ros2 sim`: the node that drives an arm through
//! ROS 2 (ros2_control's effort interface), and a simulated robot behind the same topics.

use std::net::{IpAddr, Ipv4Addr};

use anyhow::Context as _;
use nalgebra::Vector3;
use neuromotor_control::{
    motion_box, velocity_bounds, ArmSetup, Controller, FeatureEvaluator, Fel, FelConfig, JointBox,
    Pid, RandomMoves,
};
use neuromotor_robot::{Plant, PlantConfig, RigidArm, UrdfOptions};
use neuromotor_ros2::control_loop::{ControlLoop, LoopConfig};
use neuromotor_ros2::node::{self, NodeConfig};
use neuromotor_ros2::{sim, Transport};

use crate::args::{Ros2Command, Ros2Common, Ros2ControlArgs, Ros2SimArgs};
use crate::values::Ros2Controller;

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
    let mut cfg = NodeConfig::new(Transport { domain: c.domain, only }, c.rate);
    cfg.joint_states = c.joint_states.clone();
    cfg.command = c.command.clone();
    let nets = if cfg.transport.only.is_empty() {
        "every interface".to_string()
    } else {
        cfg.transport.only.iter().map(|a| a.to_string()).collect::<Vec<_>>().join(", ")
    };
    eprintln!(
        "DDS domain {} on {nets}; joint states on {}, efforts on {} ({} joints, URDF order: {})",
        cfg.transport.domain,
        cfg.joint_states,
        cfg.command,
        setup.chain.dof(),
        setup.chain.joints().iter().map(|j| j.name.as_str()).collect::<Vec<_>>().join(", ")
    );
    Ok((setup, gravity, cfg))
}

fn control(a: Ros2ControlArgs) -> anyhow::Result<()> {
    let (setup, gravity, cfg) = setup(&a.common)?;
    let dt = 1.0 / a.common.rate;
    let moves = |seed: u64| {
        RandomMoves::new(
            JointBox { limits: motion_box(&setup.chain, &setup.home) },
            &velocity_bounds(&setup.chain, 0.6),
            0.5,
            &setup.home,
            seed,
        )
    };
    let controller: Box<dyn Controller> = match a.controller {
        Ros2Controller::Pid => Box::new(Pid::new(setup.gains.clone())?),
        Ros2Controller::Fel => {
            let fcfg = FelConfig::newton_xu(setup.gains.torque_limit.clone(), 0.01, a.seed);
            let eval =
                FeatureEvaluator::new(setup.features.clone(), Some((&setup.chain, gravity)))?;
            let mut fel = Fel::new(Pid::new(setup.gains.clone())?, eval, fcfg)?;
            fel.calibrate_along(&mut moves(a.seed ^ 0x5eed)?, dt, 3000);
            Box::new(fel)
        }
    };
    let names: Vec<String> = setup.chain.joints().iter().map(|j| j.name.clone()).collect();
    let lcfg = LoopConfig {
        state_timeout: a.state_timeout_ms * 1e-3,
        brake_damping: setup.gains.kd.clone(),
        brake_time: 0.1,
        torque_limit: setup.gains.torque_limit.clone(),
    };
    let mut lp = ControlLoop::new(names, controller, Box::new(moves(a.seed)?), lcfg)?;
    let end = a.common.duration.unwrap_or(f64::INFINITY);
    let stats = node::run(&cfg, &mut lp, |t| t >= end).context("the ROS 2 node")?;
    let mut l = stats.latency.clone();
    l.sort_by(f64::total_cmp);
    let pct = |p: usize| l.get(l.len() * p / 100).map_or(f64::NAN, |v| v * 1e6);
    let c = lp.counters();
    println!(
        "{} ticks at {} Hz, {} missed deadlines; {} commands ({} cut to a limit); {} states refused, {} from a second publisher; state → command p50 {:.0} µs, p99 {:.0} µs",
        stats.ticks, a.common.rate, stats.missed, c.commands, c.clamped, c.refused, c.foreign, pct(50), pct(99)
    );
    match stats.stopped {
        Some(r) => anyhow::bail!("stopped the arm: {r}"),
        None => Ok(()),
    }
}

fn simulate(a: Ros2SimArgs) -> anyhow::Result<()> {
    let (setup, gravity, cfg) = setup(&a.common)?;
    let n = setup.chain.dof();
    let pc = PlantConfig { gravity, max_step: 1e-3, ..PlantConfig::default() };
    let mut plant = RigidArm::new(setup.chain.clone(), pc)?;
    plant.reset(&setup.home, &vec![0.0; n])?;
    let end = a.common.duration.unwrap_or(f64::INFINITY);
    let s = sim::run(&cfg, &mut plant, |t| t >= end).context("the simulated robot")?;
    println!(
        "{} states published, {} commands applied, {} refused",
        s.states, s.commands, s.refused
    );
    Ok(())
}
