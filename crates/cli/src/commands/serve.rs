//! `neuromotor serve` and `neuromotor replay`: teleoperated learning in the browser.

use anyhow::Context as _;
use neuromotor_teleop::server::{self, ServerConfig};
use neuromotor_teleop::{replay as replay_recording, Arm, Recording, Session, SessionConfig};

use crate::args::{ReplayArgs, ServeArgs};

pub(crate) fn serve(a: ServeArgs) -> anyhow::Result<()> {
    let arm = match &a.urdf {
        Some(path) => {
            let (arm, notes) = Arm::from_urdf_with(path, a.inertia.into())?;
            for n in &notes {
                eprintln!("{}: {n}", path.display());
            }
            arm
        }
        None => Arm::builtin(a.arm.name())?,
    };
    let cfg = SessionConfig {
        max_learning_rate: a.max_learning_rate,
        seed: a.seed,
        delay: a.delay_ms / 1000.0,
        ..SessionConfig::default()
    };
    let mut session = Session::new(arm, cfg)?;
    if let Some(path) = &a.feedforward {
        let file = neuromotor_invdyn::fit::ModelFile::read(path)?;
        session = session
            .with_feedforward(file)
            .with_context(|| format!("the feedforward of {}", path.display()))?;
        eprintln!(
            "feedforward: the {} model of {}",
            session.feedforward().map_or("", |f| f.method()),
            path.display()
        );
    }
    let running = server::start(
        session,
        ServerConfig {
            bind: a.bind,
            token: a.token.clone(),
            data_dir: a.data_dir.clone(),
            record: a.record.clone(),
            ..ServerConfig::default()
        },
    )?;
    eprintln!("serving the teleoperation page at {}", running.url());
    eprintln!(
        "(Ctrl-C stops the server{})",
        if a.record.is_some() { " and writes the recording" } else { "" }
    );
    running.wait(a.duration.map(std::time::Duration::from_secs_f64));
    if let Some(why) = running.failure() {
        eprintln!("{why}");
    }
    let f = running.frame();
    let rec = running.shutdown()?;
    let s = f.stats;
    eprintln!(
        "{} ticks, {} missed deadlines (worst {:.2} ms late), start jitter rms {:.3} ms (max {:.2}), tick work mean {:.3} ms (max {:.2}), {} inputs, {} timed runs",
        s.ticks, s.missed, s.worst_lateness_ms, s.jitter_rms_ms, s.jitter_max_ms, s.work_mean_ms, s.work_max_ms, s.inputs, rec.tasks.len()
    );
    if let Some(p) = &a.record {
        eprintln!("recording written to {}", p.display());
    }
    Ok(())
}

pub(crate) fn replay(a: ReplayArgs) -> anyhow::Result<()> {
    let rec = Recording::load(&a.file)?;
    let r = replay_recording(&rec).with_context(|| format!("replaying {}", a.file.display()))?;
    println!(
        "{}: {} ticks ({:.1} s), {} inputs, {} checkpoints equal bit for bit, {} timed runs as recorded",
        a.file.display(),
        r.ticks,
        r.ticks as f64 * rec.config.dt,
        r.events,
        r.checkpoints,
        r.tasks.len()
    );
    for (tick, t) in &r.tasks {
        println!(
            "  run at tick {tick}: {:?}, {:.2} s, mean settling pause {:.3} s",
            t.mode,
            t.time,
            t.mean_pause()
        );
    }
    Ok(())
}
