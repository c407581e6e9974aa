//! The session's control tick — reference filter, sensors, PID + three learning networks,
//! the flexible plant, forward kinematics, the task timer — and its telemetry and the SM²'s
//! target input (closed-form IK) allocate nothing after set-up.

use neuromotor_teleop::{Arm, Input, Mode, Session, SessionConfig};
use neuromotor_testkit::allocations;

#[test]
fn a_tick_its_telemetry_and_a_target_allocate_nothing() {
    let mut s = Session::new(Arm::builtin("sm2").unwrap(), SessionConfig::default()).unwrap();
    s.apply(&Input::Pressure { value: 1.0 }).unwrap();
    s.apply(&Input::StartTask { mode: Mode::PidNn }).unwrap();
    let marks = s.beam().marks;
    let mut t = Session::blank_telemetry();
    // Warm-up: every path taken once.
    for k in 0..50 {
        let m = marks[k % 4];
        s.apply(&Input::Target { x: m[0], y: m[1], z: m[2] }).unwrap();
        s.tick().unwrap();
        s.telemetry(&mut t);
    }
    let n = allocations(|| {
        for k in 0..500 {
            let m = marks[(k / 100) % 4];
            s.apply(&Input::Target { x: m[0], y: m[1] + 1e-4 * k as f64, z: m[2] }).unwrap();
            s.apply(&Input::Pressure { value: if k % 50 < 25 { 1.0 } else { 0.3 } }).unwrap();
            s.tick().unwrap();
            s.telemetry(&mut t);
        }
    });
    assert_eq!(n, 0, "{n} allocations in 500 ticks");
    assert!(s.controller().status().updates > 500, "the networks learnt all along");
    assert!(s.task().is_some() || s.take_finished().is_some());
}
