//! The simulated subjects' protocol, printed: `cargo run --release -p neuromotor-teleop --example subjects [RATE] [TRAINING_S]`.
use neuromotor_teleop::{run_subject, subjects, Arm, Mode, Protocol, SessionConfig};

fn main() {
    let args: Vec<f64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let mut cfg = SessionConfig::default();
    if let Some(r) = args.first() {
        cfg.max_learning_rate = *r;
    }
    let mut p = Protocol::default();
    if let Some(t) = args.get(1) {
        p.training = *t;
    }
    // Seed 99: not the report's subjects (seed 1).
    for s in subjects(5, 99) {
        let r = run_subject(Arm::builtin("sm2").unwrap(), cfg, &s, &p).unwrap();
        println!(
            "{}: PID {:.2} s (pause {:.3}), PID+NN {:.2} s (pause {:.3}), abandoned {}, training rms error {:?} share {:?} diverged {}",
            s.name,
            r.mean_time(Mode::Pid),
            r.mean_pause(Mode::Pid),
            r.mean_time(Mode::PidNn),
            r.mean_pause(Mode::PidNn),
            r.abandoned,
            r.training_error,
            r.network_share,
            r.diverged
        );
    }
}
