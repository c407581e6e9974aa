//! `neuromotor learn`: feedback-error learning on any arm, on our plant or MuJoCo's.

use anyhow::Context as _;
use neuromotor_experiments::learn::{learn_with, Adaptation, LearnArm, LearnConfig, WithModel};
use neuromotor_invdyn::fit::ModelFile;
use neuromotor_robot::UrdfOptions;

use crate::args::LearnArgs;
use crate::output::write_atomic;

fn r_name(arm: &LearnArm) -> &str {
    &arm.name
}

pub(crate) fn run(a: LearnArgs) -> anyhow::Result<()> {
    let arm = match &a.urdf {
        Some(p) => {
            let opt = UrdfOptions {
                lock: a.lock.clone(),
                inertia: a.inertia.into(),
                ..UrdfOptions::default()
            };
            let (arm, notes) = LearnArm::from_urdf_options(p, &opt)?;
            for n in &notes {
                eprintln!("{}: {n}", p.display());
            }
            arm
        }
        None => LearnArm::builtin(a.arm.name())?,
    };
    let cfg = LearnConfig {
        plant: a.plant.into(),
        train_seconds: a.train,
        test_moves: a.test_moves as usize,
        rate_hz: a.rate,
        learning_rate: a.learning_rate,
        seed: a.seed,
    };
    let model = a.feedforward.as_ref().map(ModelFile::read).transpose()?;
    let adapt =
        a.adapt_every.map(|every| Adaptation { every: every as usize, forgetting: a.forgetting });
    let with = model.as_ref().map(|file| WithModel { file, adapt });
    let r = learn_with(&arm, &cfg, with).with_context(|| match &a.feedforward {
        Some(p) => format!("learning on {} with the feedforward of {}", r_name(&arm), p.display()),
        None => format!("learning on {}", r_name(&arm)),
    })?;
    println!(
        "{} ({} joints) on plant '{}': {} s of training at {} Hz, test {:.1} s of held-out moves",
        r.arm,
        r.dof,
        cfg.plant.name(),
        cfg.train_seconds,
        cfg.rate_hz,
        r.test_seconds
    );
    match &r.feedforward {
        Some((method, model_rms)) => {
            println!(
                "feedforward: the {method} model of {}",
                a.feedforward.as_ref().map_or(String::new(), |p| p.display().to_string())
            );
            let after =
                if adapt.is_some() { "model_adapted_pid_rms_rad" } else { "model_pid_nn_rms_rad" };
            println!("joint,pid_rms_rad,model_pid_rms_rad,{after},train_rms_rad");
            for j in 0..r.dof {
                println!(
                    "{j},{:.6e},{:.6e},{:.6e},{:.6e}",
                    r.pid_rms[j], model_rms[j], r.fel_rms[j], r.train_rms[j]
                );
            }
        }
        None => {
            println!("joint,pid_rms_rad,pid_nn_rms_rad,train_rms_rad");
            for j in 0..r.dof {
                println!("{j},{:.6e},{:.6e},{:.6e}", r.pid_rms[j], r.fel_rms[j], r.train_rms[j]);
            }
        }
    }
    println!(
        "improvement {:.1} % (total MSE), network share of the torque {:.2}, wall {:.1} s",
        r.improvement_percent, r.network_share, r.wall_seconds
    );
    if let Some((t, j)) = r.diverged {
        println!(
            "the divergence guard switched the networks off at {t:.2} s of training (joint {j})"
        );
    }
    if let Some(out) = &a.out {
        let json = serde_json::to_string_pretty(&r).context("serialising the results")?;
        write_atomic(out, json.as_bytes())?;
    }
    Ok(())
}
