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
    let e = bag::joint_states(&out, "/nope").unwrap_err().to_string();
    assert!(e.contains("no messages on /nope"), "{e}");
    std::fs::write(dir.path().join("bad.mcap"), b"not an mcap").unwrap();
    let e =
        bag::joint_states(&dir.path().join("bad.mcap"), "/joint_states").unwrap_err().to_string();
    assert!(e.contains("bad.mcap") && e.contains("not a readable MCAP file"), "{e}");
}
