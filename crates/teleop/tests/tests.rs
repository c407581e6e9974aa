//! The session, the beam task, the simulated operator, record and replay, and the server
//! (HTTP, token, WebSocket checks, rate limits, roles, weights files) over real sockets.

use std::time::Duration;

use nalgebra::Vector3;
use neuromotor_teleop::server::{self, parse_message, Bucket, ServerConfig, ServerLimits};
use neuromotor_teleop::*;

fn sm2() -> Session {
    Session::new(Arm::builtin("sm2").unwrap(), SessionConfig::default()).unwrap()
}

fn run(s: &mut Session, ticks: usize) {
    for _ in 0..ticks {
        s.tick().unwrap();
    }
}

fn mark(s: &Session, k: usize) -> Vector3<f64> {
    Vector3::from(s.beam().marks[k])
}

fn target(p: Vector3<f64>) -> Input {
    Input::Target { x: p.x, y: p.y, z: p.z }
}

// ---------- the session ----------

#[test]
fn the_target_moves_the_arm_there_through_inverse_kinematics() {
    let mut s = sm2();
    let m = mark(&s, 2);
    assert!((s.tool() - m).norm() > 0.2, "the tool starts away from the mark");
    s.apply(&target(m)).unwrap();
    run(&mut s, 250); // 10 s
    let e = (s.tool() - m).norm();
    assert!(e < 0.01, "the tool settles within 1 cm of the target, is {e} m off");
    let mut t = Session::blank_telemetry();
    s.telemetry(&mut t);
    assert!(t.reachable);
    assert!(
        (Vector3::from(t.tool_ref) - m).norm() < 1e-6,
        "the reference posture's tool is the target"
    );
    assert_eq!(Vector3::from(t.points[3]), s.tool());
}

#[test]
fn a_transmission_delay_holds_each_target_back_by_whole_ticks() {
    let delayed = |d: f64| {
        Session::new(
            Arm::builtin("sm2").unwrap(),
            SessionConfig { delay: d, ..SessionConfig::default() },
        )
        .unwrap()
    };
    // 0.2 s at 25 Hz: five ticks. The reference does not move until the target arrives, then
    // follows exactly as the undelayed session's did five ticks earlier.
    let (mut now, mut late) = (sm2(), delayed(0.2));
    assert_eq!(late.config().delay_ticks(), 5);
    let m = mark(&now, 2);
    now.apply(&target(m)).unwrap();
    late.apply(&target(m)).unwrap();
    let (mut a, mut b) = (Session::blank_telemetry(), Session::blank_telemetry());
    late.telemetry(&mut b);
    let home = b.q_ref;
    let mut refs = Vec::new();
    for k in 0..40 {
        now.tick().unwrap();
        late.tick().unwrap();
        now.telemetry(&mut a);
        late.telemetry(&mut b);
        refs.push(a.q_ref);
        if k < 5 {
            assert_eq!(b.q_ref, home, "tick {k}: the target has not arrived");
        } else {
            // Equal up to rounding: the smoothing's ring sums in another order five ticks on.
            let d =
                b.q_ref.iter().zip(&refs[k - 5]).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
            assert!(d < 1e-12, "tick {k}: {d}");
        }
    }
    // The operator's own target is shown at once.
    assert_eq!(Vector3::from(b.target), m);
    // Out of range, named.
    let e = Session::new(
        Arm::builtin("sm2").unwrap(),
        SessionConfig { delay: -0.1, ..SessionConfig::default() },
    )
    .err()
    .unwrap();
    assert!(e.to_string().contains("session.delay"), "{e}");
}

#[test]
fn an_unreachable_target_is_reported_and_leaves_the_reference() {
    let mut s = sm2();
    let m = mark(&s, 1);
    s.apply(&target(m)).unwrap();
    run(&mut s, 50);
    s.apply(&Input::Target { x: 3.0, y: 0.0, z: 0.3 }).unwrap();
    run(&mut s, 100);
    let mut t = Session::blank_telemetry();
    s.telemetry(&mut t);
    assert!(!t.reachable);
    assert_eq!(t.target, [3.0, 0.0, 0.3]);
    assert!(
        (Vector3::from(t.tool_ref) - m).norm() < 1e-6,
        "the reference stays on the last reachable target"
    );
}

#[test]
fn pressure_sets_the_learning_rate_and_no_pressure_learns_nothing() {
    let mut s = sm2();
    let w0 = s.controller().weights();
    // Moving without pressure: the networks act but do not learn.
    s.apply(&target(mark(&s, 0))).unwrap();
    run(&mut s, 100);
    assert_eq!(s.controller().weights(), w0, "no pressure, no learning");
    assert_eq!(s.controller().status().updates, 0);
    s.apply(&Input::Pressure { value: 0.5 }).unwrap();
    let mut t = Session::blank_telemetry();
    s.telemetry(&mut t);
    assert_eq!(t.learning_rate, 0.5 * s.config().max_learning_rate);
    assert_eq!(t.pressure, 0.5);
    s.apply(&target(mark(&s, 3))).unwrap();
    run(&mut s, 100);
    let w1 = s.controller().weights();
    assert_ne!(w1, w0, "pressure learns");
    assert_eq!(s.controller().status().updates, 100);
    // Released: the weights stay as they are.
    s.apply(&Input::Pressure { value: 0.0 }).unwrap();
    s.apply(&target(mark(&s, 1))).unwrap();
    run(&mut s, 100);
    assert_eq!(s.controller().weights(), w1);
    // The reset button.
    s.apply(&Input::Reset).unwrap();
    assert_eq!(s.controller().weights(), w0);
}

#[test]
fn without_the_networks_the_arm_is_under_pid_alone() {
    let mut s = sm2();
    s.apply(&Input::Network { on: false }).unwrap();
    s.apply(&Input::Pressure { value: 1.0 }).unwrap();
    s.apply(&target(mark(&s, 0))).unwrap();
    let w0 = s.controller().weights();
    let mut t = Session::blank_telemetry();
    for _ in 0..50 {
        s.tick().unwrap();
        s.telemetry(&mut t);
        assert_eq!(&t.network[..3], &[0.0; 3]);
        assert!(!t.network_on);
    }
    assert_eq!(s.controller().weights(), w0, "switched out, the networks do not learn");
    s.apply(&Input::Network { on: true }).unwrap();
    s.tick().unwrap();
    s.telemetry(&mut t);
    assert!(t.network.iter().any(|v| *v != 0.0));
}

#[test]
fn bad_inputs_are_refused_naming_the_field_and_change_nothing() {
    let mut s = sm2();
    let before = s.target();
    let cases = [
        (Input::Target { x: f64::NAN, y: 0.0, z: 0.0 }, "target.x"),
        (Input::Target { x: 0.0, y: f64::INFINITY, z: 0.0 }, "target.y"),
        (Input::Target { x: 0.0, y: 0.0, z: 1e6 }, "target"),
        (Input::Pressure { value: 1.5 }, "pressure.value"),
        (Input::Pressure { value: -0.1 }, "pressure.value"),
        (Input::Pressure { value: f64::NAN }, "pressure.value"),
        (Input::Weights { weights: vec![vec![0.0; 3]] }, "weights"),
        (Input::Weights { weights: vec![vec![0.0; 3]; 3] }, "weights[0]"),
    ];
    for (input, field) in cases {
        let e = s.apply(&input).unwrap_err().to_string();
        assert!(e.contains(&format!("'{field}'")), "{input:?}: {e}");
    }
    let mut w = s.controller().weights();
    w[1][5] = f64::NAN;
    let e = s.apply(&Input::Weights { weights: w }).unwrap_err().to_string();
    assert!(e.contains("weights[1][5]"), "{e}");
    assert_eq!(s.target(), before);
    let mut t = Session::blank_telemetry();
    s.telemetry(&mut t);
    assert_eq!(t.pressure, 0.0);
    assert_eq!(t.learning_rate, 0.0);
}

#[test]
fn saved_weights_load_back_exactly() {
    let mut s = sm2();
    s.apply(&Input::Pressure { value: 1.0 }).unwrap();
    s.apply(&target(mark(&s, 3))).unwrap();
    run(&mut s, 100);
    let learnt = s.controller().weights();
    s.apply(&Input::Reset).unwrap();
    assert_ne!(s.controller().weights(), learnt);
    s.apply(&Input::Weights { weights: learnt.clone() }).unwrap();
    assert_eq!(s.controller().weights(), learnt);
}

#[test]
fn a_urdf_arm_is_driven_by_damped_least_squares() {
    let arm = Arm::from_urdf(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../robot/tests/data/urdf/z1.urdf"
    )))
    .unwrap();
    assert!(matches!(arm.ik, Ik::Dls(_)));
    let n = arm.dof();
    let mut s = Session::new(arm, SessionConfig::default()).unwrap();
    let start = s.tool();
    let goal = start + Vector3::new(0.0, 0.05, 0.03);
    s.apply(&target(goal)).unwrap();
    let mut t = Session::blank_telemetry();
    s.telemetry(&mut t);
    assert!(t.reachable, "a target 6 cm from home is reachable");
    run(&mut s, 200);
    s.telemetry(&mut t);
    assert!((Vector3::from(t.tool_ref) - goal).norm() < 1e-3);
    // Low-gain PID against the URDF's Coulomb friction stops short (the lag the operator and
    // the networks make up): most of the way, not all of it.
    let e = (s.tool() - goal).norm();
    let d0 = (start - goal).norm();
    assert!(e < 0.5 * d0, "the {n}-joint arm's tool moves most of the {d0} m, is {e} m off");
}

// ---------- the task ----------

#[test]
fn the_timer_runs_from_the_first_touch_to_the_last_with_each_pause() {
    let s = sm2();
    let beam = *s.beam();
    let mut run = TaskRun::new(Mode::Pid);
    let dt = 0.04;
    let (mut t, mut result) = (0.0, None);
    // For each mark of the sequence: the target arrives at once, the tool 0.4 s later (on
    // the mark for 0.2 s, past the hold), then both leave toward the next.
    let away = Vector3::new(0.5, 0.0, 0.5);
    for (i, &k) in SEQUENCE.iter().enumerate() {
        let m = Vector3::from(beam.marks[k]);
        for step in 0..15 {
            t += dt;
            let tool = if step >= 10 { m } else { away };
            if let Some(r) = run.update(&beam, t, dt, &tool, &m) {
                assert_eq!(i, SEQUENCE.len() - 1);
                result = Some(r);
            }
        }
    }
    let r = result.expect("finished");
    assert_eq!(r.mode, Mode::Pid);
    for mv in &r.moves {
        assert!((mv.duration - 0.6).abs() < 1e-9, "each move 15 ticks: {}", mv.duration);
        assert!(
            (mv.pause - 0.4).abs() < 1e-9,
            "target on the mark 10 ticks before the tool: {}",
            mv.pause
        );
    }
    assert!((r.time - 0.6 * MOVES as f64).abs() < 1e-9);
    assert!((r.mean_pause() - 0.4).abs() < 1e-9);
}

#[test]
fn a_brush_shorter_than_the_hold_is_not_a_touch() {
    let s = sm2();
    let beam = *s.beam();
    let mut run = TaskRun::new(Mode::Pid);
    let m = Vector3::from(beam.marks[0]);
    // Two ticks on the mark (0.08 s < 0.12 s hold), then off.
    for (k, tool) in [m, m, Vector3::zeros(), Vector3::zeros()].iter().enumerate() {
        assert!(run.update(&beam, 0.04 * (k + 1) as f64, 0.04, tool, &m).is_none());
    }
    assert_eq!(run.next, 0);
    assert!(!beam.on_mark(0, &(m + Vector3::new(0.026, 0.0, 0.0))));
    assert!(beam.on_mark(0, &(m + Vector3::new(0.024, -0.024, 0.02))));
}

#[test]
fn the_beam_lies_within_the_arms_reach() {
    for name in ["sm2", "tsuji-ito", "reach5"] {
        let arm = Arm::builtin(name).unwrap();
        let beam = Beam::for_arm(&arm).unwrap();
        let spacing = (Vector3::from(beam.marks[1]) - Vector3::from(beam.marks[0])).norm();
        assert!(spacing > 0.05 && spacing <= 0.25 + 1e-12, "{name}: {spacing}");
    }
}

// ---------- the simulated operator ----------

#[test]
fn simulated_subjects_finish_the_protocol_and_the_same_seed_gives_the_same_times() {
    let p = Protocol { runs_per_block: 1, training: 20.0, timeout: 90.0, rest: 0.5 };
    let sub = &subjects(2, 5)[1];
    let a = run_subject(Arm::builtin("sm2").unwrap(), SessionConfig::default(), sub, &p).unwrap();
    assert_eq!(a.abandoned, 0);
    assert_eq!(a.runs.len(), 4);
    assert_eq!(
        a.runs.iter().map(|r| r.mode).collect::<Vec<_>>(),
        [Mode::Pid, Mode::PidNn, Mode::PidNn, Mode::Pid]
    );
    for r in &a.runs {
        // Eight moves, each longer than the reaction time and a hand movement.
        assert!(r.time > 8.0 * (sub.reaction + sub.fitts_a) && r.time < 90.0, "{}", r.time);
        assert!(r.moves.iter().all(|m| m.pause >= 0.0 && m.pause < m.duration));
    }
    assert_eq!(a.training_error.len(), 2);
    assert!(a.network_share.iter().all(|s| *s > 0.0 && *s < 1.0));
    let b = run_subject(Arm::builtin("sm2").unwrap(), SessionConfig::default(), sub, &p).unwrap();
    assert_eq!(a, b);
    let c =
        run_subject(Arm::builtin("sm2").unwrap(), SessionConfig::default(), &subjects(2, 6)[1], &p)
            .unwrap();
    assert_ne!(a.runs, c.runs, "another subject, other times");
}

#[test]
fn after_the_protocols_training_a_subject_is_faster_under_pid_and_nn_than_under_pid() {
    // The default protocol (300 s of pressing before each PID + NN block): the report's five
    // subjects are all faster under PID + NN (11 % on average) and their settling pause falls
    // from 0.53 to 0.07 s. One subject here; a network that learned nothing would tie.
    let sub = &subjects(5, 1)[0];
    let r = run_subject(
        Arm::builtin("sm2").unwrap(),
        SessionConfig::default(),
        sub,
        &Protocol::default(),
    )
    .unwrap();
    assert_eq!(r.abandoned, 0);
    let (pid, nn) = (r.mean_time(Mode::Pid), r.mean_time(Mode::PidNn));
    assert!(nn < 0.97 * pid, "PID + NN {nn} s vs PID {pid} s");
    let (pp, pn) = (r.mean_pause(Mode::Pid), r.mean_pause(Mode::PidNn));
    assert!(pn < 0.5 * pp, "pause under PID + NN {pn} s vs PID {pp} s");
    assert!(!r.diverged);
}

#[test]
fn subjects_differ_within_their_stated_ranges() {
    let s = subjects(5, 1);
    assert_eq!(s.len(), 5);
    for x in &s {
        assert!((0.2..0.3).contains(&x.reaction));
        assert!((0.8..1.2).contains(&x.fitts_a));
        assert!((0.3..0.5).contains(&x.fitts_b));
    }
    assert!(s.windows(2).all(|w| w[0].reaction != w[1].reaction));
}

// ---------- record and replay ----------

fn recorded_session(ticks: usize) -> Recording {
    recorded(sm2(), ticks)
}

fn recorded(mut s: Session, ticks: usize) -> Recording {
    let mut rec = Recorder::new(&s.arm().source, *s.config(), 50).with_feedforward(s.feedforward());
    let mut op = SimulatedOperator::new(subjects(1, 3).remove(0), s.tool());
    op.begin(0.0);
    let mut out = Vec::new();
    let start_task = Input::StartTask { mode: Mode::PidNn };
    for k in 0..ticks {
        out.clear();
        let activity = if k < 500 { Activity::Training } else { Activity::Task };
        if k == 500 {
            out.push(start_task.clone());
            op.begin(s.time());
        }
        op.act(&s, activity, &mut out);
        for i in &out {
            s.apply(i).unwrap();
            rec.input(&s, k as f64 * 40.0, i);
        }
        s.tick().unwrap();
        let f = s.take_finished();
        rec.ticked(&s, f.as_ref());
    }
    rec.snapshot(&s)
}

#[test]
fn a_recording_replays_bit_for_bit() {
    let rec = recorded_session(1500);
    assert!(rec.events.len() > 100);
    assert!(rec
        .events
        .iter()
        .any(|e| matches!(e.input, Input::Pressure { value } if value == 1.0)));
    assert_eq!(rec.checkpoints.len(), 30);
    let r = replay(&rec).unwrap();
    assert_eq!(r.ticks, 1500);
    assert_eq!(r.events, rec.events.len());
    assert_eq!(r.checkpoints, 30);
    assert_eq!(r.tasks, rec.tasks);
    // Through the file, too.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.json");
    rec.save(&path).unwrap();
    let back = Recording::load(&path).unwrap();
    assert_eq!(back, rec);
    assert_eq!(replay(&back).unwrap(), r);
}

/// A linear model of the SM²'s rigid-body torques at random states, naming its joints.
fn sm2_model() -> neuromotor_invdyn::fit::ModelFile {
    use neuromotor_invdyn::compare::{evaluate, Method, Settings};
    use neuromotor_invdyn::*;
    let arm = Arm::builtin("sm2").unwrap();
    let g = Vector3::new(0.0, 0.0, -9.81);
    let data = Samples::random_states(&arm.chain, &g, 300, 1.0, 3).unwrap();
    let pick = |a: usize, b: usize| data.select(&(a..b).collect::<Vec<_>>());
    let settings = Settings::default();
    let o =
        evaluate(Method::Linear, &settings, &pick(0, 200), Some(&pick(200, 250)), &pick(250, 300))
            .unwrap();
    let names = arm.chain.joints().iter().map(|j| j.name.clone()).collect();
    fit::ModelFile::new(
        "linear",
        o.model,
        &log::ReadOptions::default(),
        TrainingRange::of(&data).unwrap(),
    )
    .unwrap()
    .with_joints(Some(names))
    .unwrap()
}

#[test]
fn a_session_with_a_fitted_feedforward_acts_on_the_arm_and_its_recording_replays_with_it() {
    let file = sm2_model();
    let with = Session::new(Arm::builtin("sm2").unwrap(), SessionConfig::default())
        .unwrap()
        .with_feedforward(file.clone())
        .unwrap();
    assert_eq!(with.feedforward().map(|f| f.method()), Some("linear"));
    let rec = recorded(with, 600);
    let plain = recorded_session(600);
    let (a, b) = (rec.checkpoints.last().unwrap(), plain.checkpoints.last().unwrap());
    assert_ne!(a.q, b.q, "the model's torque moved the arm");
    assert!(rec.feedforward.is_some());
    // The recording keeps the model: the replay runs it and matches bit for bit; without it
    // the replay differs.
    assert_eq!(replay(&rec).unwrap().ticks, 600);
    let mut without = rec.clone();
    without.feedforward = None;
    assert!(replay(&without).is_err());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.json");
    rec.save(&path).unwrap();
    assert_eq!(replay(&Recording::load(&path).unwrap()).unwrap().ticks, 600);
    // A model of other joints is refused, naming them.
    let other = file.with_joints(Some(vec!["a".into(), "b".into(), "c".into()])).unwrap();
    let e = Session::new(Arm::builtin("sm2").unwrap(), SessionConfig::default())
        .unwrap()
        .with_feedforward(other)
        .unwrap_err()
        .to_string();
    assert!(e.contains("the arm has no a, b, c"), "{e}");
}

#[test]
fn a_tampered_recording_is_caught_at_the_first_checkpoint_after_the_change() {
    let mut rec = recorded_session(600);
    // Nudge one target input a micrometre.
    let k = rec
        .events
        .iter()
        .position(|e| e.tick > 120 && matches!(e.input, Input::Target { .. }))
        .unwrap();
    let tick = rec.events[k].tick;
    if let Input::Target { x, .. } = &mut rec.events[k].input {
        *x += 1e-6;
    }
    let e = replay(&rec).unwrap_err();
    match e {
        TeleopError::Replay { tick: at, .. } => {
            assert_eq!(at, (tick / 50 + 1) * 50, "caught at the next checkpoint")
        }
        other => panic!("{other}"),
    }
}

#[test]
fn bad_recording_files_are_refused_naming_the_file_and_field() {
    let rec = recorded_session(60);
    let good = rec.to_json().unwrap();
    let cases: Vec<(String, &str)> = vec![
        ("{not json".into(), "line 1"),
        (good.replace(FORMAT, "something-else"), "'format'"),
        (good.replace("\"version\":1", "\"version\":9"), "'version'"),
        (good.replace("\"dt\":0.04", "\"dt\":-1.0"), "session.dt"),
        (good.replace("\"ticks\":60", "\"ticks\":3"), "events["),
    ];
    for (text, want) in cases {
        let e = Recording::from_json(&text, "x.json").unwrap_err().to_string();
        assert!(e.starts_with("x.json") && e.contains(want), "{want}: {e}");
    }
    let mut r = rec.clone();
    r.events.push(Event { tick: 59, wall_ms: 0.0, input: Input::Pressure { value: 3.0 } });
    let e = replay(&r).unwrap_err().to_string();
    assert!(e.contains("tick 59") && e.contains("pressure.value"), "{e}");
    let e = Recording::load(std::path::Path::new("/no/such/rec.json")).unwrap_err().to_string();
    assert!(e.contains("/no/such/rec.json"), "{e}");
}

// ---------- the server ----------

#[test]
fn messages_are_parsed_and_checked() {
    let ok = parse_message(r#"{"type":"target","x":0.9,"y":0.1,"z":0.2}"#, 1.5).unwrap();
    let server::ClientMessage::Input(ok) = ok else { panic!("{ok:?}") };
    assert_eq!(ok.input(), &Input::Target { x: 0.9, y: 0.1, z: 0.2 });
    assert!(parse_message(r#"{"type":"pressure","value":0.3}"#, 1.5).is_ok());
    assert!(parse_message(r#"{"type":"start_task","mode":"pid_nn"}"#, 1.5).is_ok());
    for (text, want) in [
        ("hello", "bad message"),
        (r#"{"type":"fly"}"#, "unknown variant"),
        (r#"{"type":"target","x":1,"y":2}"#, "missing field `z`"),
        (r#"{"type":"target","x":1,"y":2,"z":3,"w":4}"#, "unknown field `w`"),
        (r#"{"type":"target","x":"1","y":2,"z":3}"#, "invalid type"),
        (r#"{"type":"target","x":1e999,"y":2,"z":3}"#, "bad message"),
        (r#"{"type":"target","x":100,"y":0,"z":0}"#, "'target'"),
        (r#"{"type":"pressure","value":1.01}"#, "'pressure.value'"),
        (r#"{"type":"save","name":"../etc/passwd"}"#, "'name'"),
        (r#"{"type":"load","name":""}"#, "'name'"),
        (r#"{"type":"start_task","mode":"fast"}"#, "unknown variant"),
        (r#"{"type":"weights","weights":[[0.0]]}"#, "loaded by name"),
        (r#"{"type":"drive","x":1}"#, "unknown field `x`"),
    ] {
        let e = parse_message(text, 1.5).unwrap_err().to_string();
        assert!(e.contains(want), "{text}: {e}");
    }
}

#[test]
fn the_token_bucket_allows_its_burst_then_its_rate() {
    let t0 = std::time::Instant::now();
    let mut b = Bucket::new(10.0, 5.0);
    assert!((0..5).all(|_| b.take(t0)));
    assert!(!b.take(t0));
    assert!(b.take(t0 + Duration::from_millis(100)), "one token per 100 ms");
    assert!(!b.take(t0 + Duration::from_millis(100)));
    assert_eq!(
        (0..50).filter(|_| b.take(t0 + Duration::from_secs(60))).count(),
        5,
        "never above the burst"
    );
}

#[test]
fn serving_another_address_needs_a_good_token() {
    let cfg = |bind: &str, token: Option<&str>| ServerConfig {
        bind: bind.parse().unwrap(),
        token: token.map(String::from),
        data_dir: tempfile::tempdir().unwrap().keep(),
        ..ServerConfig::default()
    };
    let e = server::start(sm2(), cfg("0.0.0.0:0", None)).unwrap_err().to_string();
    assert!(e.contains("--token"), "{e}");
    let e = server::start(sm2(), cfg("127.0.0.1:0", Some("short"))).unwrap_err().to_string();
    assert!(e.contains("'token'"), "{e}");
    let e = server::start(sm2(), cfg("127.0.0.1:0", Some("has a space"))).unwrap_err().to_string();
    assert!(e.contains("'token'"), "{e}");
}

mod live {
    use super::*;
    use futures_util::{SinkExt, StreamExt};
    use tokio_tungstenite::tungstenite::Message;

    type Ws = tokio_tungstenite::WebSocketStream<
        tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>,
    >;

    fn serve(token: Option<&str>, limits: ServerLimits) -> (server::Running, tempfile::TempDir) {
        let dir = tempfile::tempdir().unwrap();
        let r = server::start(
            sm2(),
            ServerConfig {
                bind: "127.0.0.1:0".parse().unwrap(),
                token: token.map(String::from),
                data_dir: dir.path().to_path_buf(),
                record: Some(dir.path().join("rec.json")),
                limits,
                ..ServerConfig::default()
            },
        )
        .unwrap();
        (r, dir)
    }

    async fn http_get(addr: std::net::SocketAddr, path: &str) -> (u16, String) {
        use tokio::io::{AsyncReadExt, AsyncWriteExt};
        let mut s = tokio::net::TcpStream::connect(addr).await.unwrap();
        let req = format!("GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n");
        s.write_all(req.as_bytes()).await.unwrap();
        let mut buf = Vec::new();
        s.read_to_end(&mut buf).await.unwrap();
        let text = String::from_utf8_lossy(&buf).to_string();
        let code = text[9..12].parse().unwrap();
        (code, text)
    }

    async fn connect(addr: std::net::SocketAddr, query: &str) -> Ws {
        let (ws, _) =
            tokio_tungstenite::connect_async(format!("ws://{addr}/ws{query}")).await.unwrap();
        ws
    }

    /// The next message of `kind`, skipping telemetry unless asked for.
    async fn next(ws: &mut Ws, kind: &str) -> serde_json::Value {
        loop {
            let m = tokio::time::timeout(Duration::from_secs(10), ws.next())
                .await
                .expect("a message in 10 s");
            let Some(Ok(Message::Text(t))) = m else { panic!("closed: {m:?}") };
            let v: serde_json::Value = serde_json::from_str(&t).unwrap();
            if v["type"] == kind {
                return v;
            }
        }
    }

    async fn say(ws: &mut Ws, v: serde_json::Value) {
        ws.send(Message::Text(v.to_string().into())).await.unwrap();
    }

    fn rt() -> tokio::runtime::Runtime {
        tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap()
    }

    #[test]
    fn the_page_and_its_files_are_served_and_the_token_is_required() {
        let (r, _dir) = serve(Some("secret-token-1"), ServerLimits::default());
        let addr = r.addr();
        rt().block_on(async {
            assert_eq!(http_get(addr, "/").await.0, 401);
            assert_eq!(http_get(addr, "/?token=wrong-token-1").await.0, 401);
            assert_eq!(http_get(addr, "/api/arm").await.0, 401);
            let (code, page) = http_get(addr, "/?token=secret-token-1").await;
            assert_eq!(code, 200);
            assert!(page.contains("importmap") && page.contains("/app.js"));
            let (code, arm) = http_get(addr, "/api/arm?token=secret-token-1").await;
            assert_eq!(code, 200);
            assert!(arm.contains("\"j0_yaw\"") && arm.contains("<robot"));
            for f in [
                "/app.js",
                "/style.css",
                "/vendor/three/build/three.module.js",
                "/vendor/three/build/three.core.js",
                "/vendor/three/examples/jsm/controls/OrbitControls.js",
                "/vendor/urdf-loader/URDFLoader.js",
                "/vendor/uplot/uPlot.iife.min.js",
                "/vendor/three/LICENSE",
            ] {
                assert_eq!(http_get(addr, f).await.0, 200, "{f}");
            }
            assert_eq!(http_get(addr, "/vendor/../Cargo.toml").await.0, 404);
            assert!(tokio_tungstenite::connect_async(format!("ws://{addr}/ws")).await.is_err());
            let mut ws = connect(addr, "?token=secret-token-1").await;
            assert_eq!(next(&mut ws, "hello").await["role"], "operator");
        });
        r.shutdown().unwrap();
    }

    #[test]
    fn one_operator_drives_and_viewers_watch() {
        let (r, _dir) = serve(None, ServerLimits::default());
        let addr = r.addr();
        rt().block_on(async {
            let mut a = connect(addr, "").await;
            let mut b = connect(addr, "").await;
            assert_eq!(next(&mut a, "hello").await["role"], "operator");
            assert_eq!(next(&mut b, "hello").await["role"], "viewer");
            say(&mut b, serde_json::json!({"type": "pressure", "value": 1.0})).await;
            let e = next(&mut b, "error").await;
            assert!(e["message"].as_str().unwrap().contains("operator"));
            say(&mut b, serde_json::json!({"type": "drive"})).await;
            assert_eq!(next(&mut b, "role").await["role"], "viewer", "taken while a is connected");
            // The operator's pressure reaches the loop: the learning rate follows.
            say(&mut a, serde_json::json!({"type": "pressure", "value": 0.5})).await;
            let lr = loop {
                let t = next(&mut b, "telemetry").await;
                if t["pressure"] == 0.5 {
                    break t["learning_rate"].as_f64().unwrap();
                }
            };
            assert_eq!(lr, 0.5 * 0.01);
            // The operator leaves; the viewer may drive.
            a.close(None).await.unwrap();
            drop(a);
            let mut role = serde_json::Value::Null;
            for _ in 0..50 {
                say(&mut b, serde_json::json!({"type": "drive"})).await;
                role = next(&mut b, "role").await["role"].clone();
                if role == "operator" {
                    break;
                }
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
            assert_eq!(role, "operator");
        });
        r.shutdown().unwrap();
    }

    #[test]
    fn bad_messages_get_errors_and_the_session_goes_on() {
        let (r, _dir) =
            serve(None, ServerLimits { max_message_bytes: 1024, ..ServerLimits::default() });
        let addr = r.addr();
        rt().block_on(async {
            let mut a = connect(addr, "").await;
            next(&mut a, "hello").await;
            for (text, want) in [
                ("not json", "bad message"),
                (r#"{"type":"pressure","value":7}"#, "pressure.value"),
                (r#"{"type":"target","x":0,"y":0}"#, "missing field"),
                (r#"{"type":"load","name":"nothing-saved"}"#, "nothing-saved.json"),
            ] {
                a.send(Message::Text(text.into())).await.unwrap();
                let e = next(&mut a, "error").await;
                assert!(e["message"].as_str().unwrap().contains(want), "{text}: {e}");
            }
            a.send(Message::Binary(vec![1, 2, 3].into())).await.unwrap();
            assert!(next(&mut a, "error").await["message"].as_str().unwrap().contains("binary"));
            // Too large a message closes that connection, not the server.
            let big = format!(r#"{{"type":"save","name":"{}"}}"#, "a".repeat(4000));
            let _ = a.send(Message::Text(big.into())).await;
            let closed = tokio::time::timeout(Duration::from_secs(10), async {
                loop {
                    match a.next().await {
                        None | Some(Err(_)) | Some(Ok(Message::Close(_))) => break true,
                        _ => {}
                    }
                }
            })
            .await
            .unwrap();
            assert!(closed);
            let ticks = r.frame().stats.ticks;
            let mut b = connect(addr, "").await;
            next(&mut b, "hello").await;
            let t = next(&mut b, "telemetry").await;
            assert!(t["stats"]["ticks"].as_u64().unwrap() >= ticks);
        });
        assert!(r.rejected() >= 4, "{}", r.rejected());
        r.shutdown().unwrap();
    }

    #[test]
    fn a_flood_is_rate_limited_and_the_loop_applies_a_bounded_number_each_tick() {
        let limits = ServerLimits {
            messages_per_second: 50.0,
            burst: 100.0,
            inputs_per_tick: 8,
            ..ServerLimits::default()
        };
        let (r, _dir) = serve(None, limits);
        let addr = r.addr();
        let before = r.frame().stats;
        rt().block_on(async {
            let mut a = connect(addr, "").await;
            next(&mut a, "hello").await;
            for k in 0..5000 {
                let v = 0.9 + 1e-5 * k as f64;
                a.send(Message::Text(
                    format!(r#"{{"type":"target","x":{v},"y":0.0,"z":0.2}}"#).into(),
                ))
                .await
                .unwrap();
            }
            let e = next(&mut a, "error").await;
            assert!(e["message"].as_str().unwrap().contains("rate limit"), "{e}");
            tokio::time::sleep(Duration::from_millis(600)).await;
        });
        let after = r.frame().stats;
        eprintln!(
            "flood of 5000 messages: {} inputs applied, {} refused by the bucket, loop ticks {} → {}, missed deadlines {} → {} (worst {:.2} ms late), tick work max {:.3} ms",
            after.inputs,
            r.rejected(),
            before.ticks,
            after.ticks,
            before.missed,
            after.missed,
            after.worst_lateness_ms,
            after.work_max_ms
        );
        assert!(r.rejected() >= 4000, "the bucket refused the flood: {}", r.rejected());
        assert!(after.inputs >= 100 && after.inputs <= 5000 - r.rejected());
        assert!(
            after.max_inputs_in_a_tick <= 8,
            "at most 8 inputs a tick: {}",
            after.max_inputs_in_a_tick
        );
        assert!(after.ticks > before.ticks, "the loop went on");
        r.shutdown().unwrap();
    }

    #[test]
    fn weights_are_saved_and_loaded_through_the_page_and_the_run_replays() {
        let (r, dir) = serve(None, ServerLimits::default());
        let addr = r.addr();
        let initial = r.weights().unwrap();
        let rt = rt();
        let mut a = rt.block_on(async {
            let mut a = connect(addr, "").await;
            next(&mut a, "hello").await;
            say(&mut a, serde_json::json!({"type": "pressure", "value": 1.0})).await;
            say(&mut a, serde_json::json!({"type": "target", "x": 0.95, "y": 0.3, "z": 0.1})).await;
            tokio::time::sleep(Duration::from_millis(800)).await;
            say(&mut a, serde_json::json!({"type": "pressure", "value": 0.0})).await;
            say(&mut a, serde_json::json!({"type": "save", "name": "mine"})).await;
            let saved = next(&mut a, "saved").await;
            assert!(saved["what"].as_str().unwrap().ends_with("mine.json"));
            a
        });
        let learnt = r.weights().unwrap();
        assert_ne!(learnt, initial, "pressing learnt something");
        rt.block_on(async {
            say(&mut a, serde_json::json!({"type": "reset"})).await;
            tokio::time::sleep(Duration::from_millis(200)).await;
        });
        assert_eq!(r.weights().unwrap(), initial, "reset restores the initial weights");
        rt.block_on(async {
            say(&mut a, serde_json::json!({"type": "load", "name": "mine"})).await;
            next(&mut a, "loaded").await;
        });
        assert_eq!(r.weights().unwrap(), learnt, "loaded exactly");
        rt.block_on(async {
            // A damaged file is refused, naming it and the field.
            let path = dir.path().join("weights").join("mine.json");
            let text = std::fs::read_to_string(&path).unwrap().replace("\"sm2\"", "\"panda\"");
            std::fs::write(dir.path().join("weights").join("other.json"), text).unwrap();
            say(&mut a, serde_json::json!({"type": "load", "name": "other"})).await;
            let e = next(&mut a, "error").await;
            let m = e["message"].as_str().unwrap();
            assert!(m.contains("other.json") && m.contains("'arm'"), "{m}");
            let (code, list) = http_get(addr, "/api/weights").await;
            assert_eq!(code, 200);
            assert!(list.contains("\"mine\"") && list.contains("\"other\""), "{list}");
            say(&mut a, serde_json::json!({"type": "save_recording"})).await;
            next(&mut a, "recording_saved").await;
        });
        let rec = r.shutdown().unwrap();
        let file = Recording::load(&dir.path().join("rec.json")).unwrap();
        assert_eq!(file, rec);
        assert!(rec.events.iter().any(|e| matches!(e.input, Input::Weights { .. })));
        assert!(rec.events.iter().any(|e| matches!(e.input, Input::Reset)));
        let report = replay(&rec).unwrap();
        assert_eq!(report.ticks, rec.ticks);
        assert!(report.checkpoints >= 1);
    }
}

#[test]
fn an_input_checked_at_the_servers_door_is_applied_without_a_second_check_for_its_arm_only() {
    let mut s = sm2();
    let reach = s.arm().reach;
    let v = ValidInput::new(Input::Pressure { value: 0.5 }, reach).unwrap();
    s.apply_valid(&v).unwrap();
    let mut t = Session::blank_telemetry();
    s.telemetry(&mut t);
    assert_eq!(t.pressure, 0.5);
    // Checked for another arm's reach: refused, nothing changed.
    let other = ValidInput::new(Input::Pressure { value: 1.0 }, reach + 1.0).unwrap();
    let e = s.apply_valid(&other).unwrap_err().to_string();
    assert!(e.contains("reach"), "{e}");
    s.telemetry(&mut t);
    assert_eq!(t.pressure, 0.5);
    // Values out of range never become a ValidInput.
    assert!(ValidInput::new(Input::Pressure { value: 1.5 }, reach).is_err());
}
