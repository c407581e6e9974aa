//! Bags written by PyPI `rosbags` (not ours) read back whole: the joint states of `/joint_states`
//! with their stamps, equal to the CSV the writer made of the same rows. Runs when
//! `NEUROMOTOR_ROSBAGS_PYTHON` names a Python with `rosbags` (CI will provide it).

use neuromotor_ros2::bag;

#[test]
fn an_mcap_bag_written_by_rosbags_reads_back_as_its_rows() {
    let Ok(python) = std::env::var("NEUROMOTOR_ROSBAGS_PYTHON") else {
        eprintln!("NEUROMOTOR_ROSBAGS_PYTHON not set: not run");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = std::process::Command::new(python)
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/peer/write_bag.py"))
        .arg(&out)
        .args(["mcap", "200"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(dir.path().join("run.csv")).unwrap();
    let rows: Vec<Vec<f64>> =
        csv.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    for path in [out.clone(), out.join("run.mcap")] {
        let states = bag::joint_states(&path, "/joint_states").unwrap();
        assert_eq!(states.len(), 200);
        for (s, r) in states.iter().zip(&rows) {
            assert_eq!(s.stamp, r[0]);
            assert_eq!(s.state.name, ["b", "gripper", "a"]);
            assert_eq!((s.state.position[2], s.state.position[0]), (r[1], r[2]));
            assert_eq!((s.state.velocity[2], s.state.effort[0]), (r[3], r[6]));
        }
    }
    // The same rows as Humble's sqlite3 storage.
    let db = dir.path().join("run_db3");
    let o = std::process::Command::new(std::env::var("NEUROMOTOR_ROSBAGS_PYTHON").unwrap())
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/peer/write_bag.py"))
        .arg(&db)
        .args(["sqlite3", "200"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let from_db = bag::joint_states(&db, "/joint_states").unwrap();
    let from_mcap = bag::joint_states(&out, "/joint_states").unwrap();
    assert_eq!(from_db, from_mcap);
    // As the log `fit` reads: the arm's joints (a, b) by name, the gripper left out, the gap
    // at row 100 (0.5 s) a new segment.
    let log = bag::to_log_csv(&from_mcap, &["a".into(), "b".into()], 5.0).unwrap();
    let mut lines = log.lines();
    assert_eq!(lines.next().unwrap(), "t,segment,q_a,q_b,qd_a,qd_b,tau_a,tau_b");
    for (k, (l, r)) in lines.zip(&rows).enumerate() {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(v[1], if k < 100 { 0.0 } else { 1.0 }, "row {k}");
        assert_eq!(&v[2..], &r[1..], "row {k}");
        assert_eq!(v[0], r[0]);
    }
    let e = bag::joint_states(&out, "/nope").unwrap_err().to_string();
    assert!(e.contains("no messages on /nope"), "{e}");
    std::fs::write(dir.path().join("bad.mcap"), b"not an mcap").unwrap();
    let e =
        bag::joint_states(&dir.path().join("bad.mcap"), "/joint_states").unwrap_err().to_string();
    assert!(e.contains("bad.mcap") && e.contains("not a readable MCAP file"), "{e}");
}

/// A gap splits the stream; irregular steps within a run do not.
#[test]
fn gaps_split_the_stream_and_irregular_steps_do_not() {
    let t = [0.0, 0.004, 0.0085, 0.012, 0.6, 0.604, 0.609, 0.609, 0.613];
    assert_eq!(bag::segments(&t, 5.0), [0, 0, 0, 0, 1, 1, 1, 2, 2]);
}
