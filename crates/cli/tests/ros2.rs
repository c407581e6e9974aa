//! `neuromotor ros2 control` and `neuromotor ros2 sim` as two processes on loopback DDS, and
//! `fit` on rosbag2 logs written by PyPI `rosbags` (when `NEUROMOTOR_ROSBAGS_PYTHON` names a
//! Python that has it; `.ci/run` provides one).

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// The tests that run a loop in real time take turns: side by side on a small machine they
/// would measure each other's load, not the node.
static REAL_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_neuromotor"))
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("neuromotor-ros2-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

fn seven_dof(dir: &Path) -> PathBuf {
    let urdf = dir.join("seven.urdf");
    let o = bin().args(["models", "export", "seven-dof", "--out"]).arg(&urdf).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    urdf
}

/// The robot and the node, each its own process; the node runs `args` for `secs`.
fn closed_loop(urdf: &Path, domain: u16, secs: &str, args: &[&str]) -> (Output, Output) {
    closed_loop_with(urdf, domain, secs, args, &[])
}

/// As [`closed_loop`], the robot with `sim_args`.
fn closed_loop_with(
    urdf: &Path,
    domain: u16,
    secs: &str,
    args: &[&str],
    sim_args: &[&str],
) -> (Output, Output) {
    let common = |c: &mut Command| {
        c.arg("--urdf").arg(urdf).args(["--only-loopback", "--domain", &domain.to_string()]);
    };
    let mut sim = bin();
    sim.args(["ros2", "sim", "--duration", "30"]).args(sim_args);
    common(&mut sim);
    let mut sim = sim.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let mut ctl = bin();
    ctl.args(["ros2", "control", "--duration", secs]).args(args);
    common(&mut ctl);
    let ctl = ctl.output().unwrap();
    let _ = sim.kill();
    (ctl, sim.wait_with_output().unwrap())
}

/// Feedback-error learning through two processes: the node pins the robot, answers its
/// states, keeps the arm on its moves, saves the networks' weights; a second run starts from
/// them, and a weights file of another arm is refused naming the file.
#[test]
fn ros2_control_drives_ros2_sim_and_its_weights_load_back() {
    let _one_at_a_time = REAL_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tmpdir("loop");
    let urdf = seven_dof(&dir);
    let domain = 180 + (std::process::id() % 50) as u16;
    let w = dir.join("weights.json");
    let (ctl, _) = closed_loop(
        &urdf,
        domain,
        "4",
        &["--controller", "fel", "--save-weights", w.to_str().unwrap()],
    );
    let out = text(&ctl);
    assert!(ctl.status.success(), "{out}");
    assert!(out.contains("pinned the publisher") && out.contains("controller: fel"), "{out}");
    assert!(out.contains("0 states refused, 0 from a second publisher"), "{out}");
    let rms: f64 = out
        .split("tracking RMS ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{out}"));
    assert!(rms < 0.05, "tracking RMS {rms} rad: {out}");
    let saved: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&w).unwrap()).unwrap();
    assert_eq!(saved["format"], "neuromotor-ros2-weights");
    assert_eq!(saved["weights"].as_array().unwrap().len(), 7);
    let (ctl, _) = closed_loop(
        &urdf,
        domain,
        "2",
        &["--controller", "fel", "--load-weights", w.to_str().unwrap(), "--learning-rate", "0"],
    );
    assert!(ctl.status.success(), "{}", text(&ctl));
    // As on a real arm: the node and the robot under SCHED_FIFO with their memory locked —
    // or, where the system does not permit it, refused before DDS, saying what to change.
    let rt = ["--realtime-priority", "20"];
    let (ctl, sim) = closed_loop_with(&urdf, domain, "2", &rt, &rt);
    let (out, sim_out) = (text(&ctl), text(&sim));
    if out.contains("real-time scheduling:") {
        assert!(!ctl.status.success() && out.contains("needs root, CAP_"), "{out}");
    } else {
        assert!(
            ctl.status.success() && out.contains("under SCHED_FIFO priority 20, memory locked"),
            "{out}"
        );
        assert!(!sim_out.contains("real-time scheduling:"), "{sim_out}");
        assert!(out.contains("pinned the publisher"), "{out}");
        assert!(sim_out.contains("under SCHED_FIFO priority 20, memory locked"), "{sim_out}");
    }
    // Another arm's file: refused before the node starts.
    let mut other = saved.clone();
    other["joints"][0] = "shoulder_of_another_arm".into();
    let bad = dir.join("other.json");
    std::fs::write(&bad, other.to_string()).unwrap();
    let o = bin()
        .args(["ros2", "control", "--controller", "fel", "--only-loopback", "--urdf"])
        .arg(&urdf)
        .arg("--load-weights")
        .arg(&bad)
        .output()
        .unwrap();
    let e = text(&o);
    assert!(!o.status.success() && e.contains("other.json") && e.contains("joints"), "{e}");
}

/// What the node cannot run is refused before it touches DDS, each by its reason.
#[test]
fn ros2_control_refuses_what_it_cannot_run() {
    let dir = tmpdir("refuse");
    let urdf = seven_dof(&dir);
    let model = dir.join("no-such-model.json");
    let o = bin()
        .args(["ros2", "control", "--controller", "computed-torque", "--only-loopback", "--urdf"])
        .arg(&urdf)
        .arg("--feedforward")
        .arg(&model)
        .output()
        .unwrap();
    let e = text(&o);
    assert!(!o.status.success() && e.contains("computed torque is a model itself"), "{e}");
    let o = bin()
        .args(["ros2", "control", "--controller", "pid", "--only-loopback", "--urdf"])
        .arg(&urdf)
        .arg("--feedforward")
        .arg(&model)
        .output()
        .unwrap();
    assert!(!o.status.success() && text(&o).contains("no-such-model.json"), "{}", text(&o));
    let o = bin()
        .args(["ros2", "sim", "--only-loopback", "--position-noise=-1", "--urdf"])
        .arg(&urdf)
        .output()
        .unwrap();
    assert!(!o.status.success() && text(&o).contains("--position-noise"), "{}", text(&o));
}

/// Bags from both of ROS 2's storages, written by `rosbags`, with irregular stamps, shuffled
/// and extra joints and a gap: `fit` on each gives the same model file as `fit` on the same
/// rows as a CSV with its time column; several bags fit together; `predict` reads a bag.
#[test]
fn fit_on_rosbag2_logs_equals_fit_on_their_rows_as_csv() {
    let _one_at_a_time = REAL_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let Ok(python) = std::env::var("NEUROMOTOR_ROSBAGS_PYTHON") else {
        eprintln!("NEUROMOTOR_ROSBAGS_PYTHON not set: not run");
        return;
    };
    let dir = tmpdir("bags");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../ros2/tests/peer/write_bag.py");
    for (name, storage) in [("run", "mcap"), ("run_db3", "sqlite3")] {
        let o = Command::new(&python)
            .arg(script)
            .arg(dir.join(name))
            .args([storage, "1500"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", text(&o));
    }
    let fit = |data: &[&str], extra: &[&str], out: &str| {
        let mut c = bin();
        c.current_dir(&dir).arg("fit").arg("--data").args(data);
        c.args(["--method", "linear,features", "--out", out]).args(extra);
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", text(&o));
        (std::fs::read(dir.join(out)).unwrap(), text(&o))
    };
    let (csv, _) = fit(&["run.csv"], &["--time", "t"], "m_csv.json");
    let (mcap, said) = fit(&["run"], &["--joints", "a,b"], "m_mcap.json");
    assert!(said.contains("1 gap splitting the log"), "{said}");
    let (file, _) = fit(&["run/run.mcap"], &["--joints", "a,b"], "m_file.json");
    let (db3, _) = fit(&["run_db3"], &["--joints", "a,b"], "m_db3.json");
    assert!(csv == mcap && mcap == file && file == db3, "the model files differ");
    let (_, said) = fit(&["run", "run_db3"], &["--joints", "a,b"], "m_both.json");
    assert!(said.contains("3000 rows"), "{said}");
    let o = bin()
        .current_dir(&dir)
        .args(["predict", "--model", "m_mcap.json", "--data", "run"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 1501);
    // The gripper without effort, a missing joint: named.
    let mut c = bin();
    c.current_dir(&dir).args(["fit", "--data", "run", "--joints", "a,elbow", "--out", "x.json"]);
    let e = text(&c.output().unwrap());
    assert!(e.contains("elbow") && e.contains("run"), "{e}");
}

/// The node against a robot played by Eclipse Cyclone DDS (the DDS of ROS 2's
/// `rmw_cyclonedds_cpp`, not ours), `tests/peer/robot.py`: two pendulums with friction,
/// joints shuffled with an extra one, a NaN or short state after every 100th. Each run ends
/// when the robot goes quiet: the watchdog stops the arm and the node says why. After 20 s of
/// on-line learning the networks, frozen, track held-out moves better than PID alone.
/// Runs when `NEUROMOTOR_CYCLONE_PEER` names a Python with `cyclonedds`.
#[test]
fn the_node_learns_on_a_cyclone_dds_robot() {
    let _one_at_a_time = REAL_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let Ok(python) = std::env::var("NEUROMOTOR_CYCLONE_PEER") else {
        eprintln!("NEUROMOTOR_CYCLONE_PEER not set: not run");
        return;
    };
    let dir = tmpdir("cyclone");
    let peer = concat!(env!("CARGO_MANIFEST_DIR"), "/../ros2/tests/peer/");
    let urdf = format!("{peer}pendulums.urdf");
    let domain = 100 + (std::process::id() % 30) as u16;
    let run = |secs: u32, args: &[&str]| -> (String, serde_json::Value) {
        let mut robot = Command::new(&python)
            .arg(format!("{peer}robot.py"))
            .args([domain.to_string(), secs.to_string()])
            .env("CYCLONEDDS_URI", format!("file://{peer}cyclone-loopback.xml"))
            .stdout(Stdio::piped())
            .spawn()
            .unwrap();
        let o = bin()
            .args(["ros2", "control", "--urdf", &urdf, "--only-loopback"])
            .args(["--domain", &domain.to_string(), "--duration", &(secs + 5).to_string()])
            .args(args)
            .output()
            .unwrap();
        let out = text(&o);
        robot.wait().unwrap();
        let mut said = String::new();
        std::io::Read::read_to_string(&mut robot.stdout.take().unwrap(), &mut said).unwrap();
        // The robot went quiet first: the watchdog stopped the node.
        assert!(!o.status.success() && out.contains("stopped the arm: no joint state"), "{out}");
        (out, serde_json::from_str(said.trim()).unwrap_or_else(|_| panic!("{said}")))
    };
    let rms = |out: &str| -> f64 {
        let v = out.split("tracking RMS ").nth(1).and_then(|s| s.split_whitespace().next());
        v.and_then(|v| v.parse().ok()).unwrap_or_else(|| panic!("{out}"))
    };
    let w = dir.join("w.json");
    let w = w.to_str().unwrap();
    let (train, robot) =
        run(20, &["--controller", "fel", "--learning-rate", "0.01", "--save-weights", w]);
    assert!(train.contains("pinned the publisher"), "{train}");
    // Every state went through the name map; every bad one was refused, none acted on.
    let refused: usize = train
        .split(" states refused")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{train}"));
    let states = robot["states"].as_u64().unwrap() as usize;
    assert!(refused >= states / 100 - 2 && refused <= states / 100, "{refused} of {states}");
    assert!(robot["commands"].as_u64().unwrap() as usize > states * 9 / 10, "{robot}");
    assert_eq!(robot["bad_commands"], 0);
    let test = ["--seed", "2"];
    let (pid, _) = run(8, &[&["--controller", "pid"][..], &test].concat());
    let (fel, _) = run(
        8,
        &[&["--controller", "fel", "--learning-rate", "0", "--load-weights", w][..], &test]
            .concat(),
    );
    let (p, f) = (rms(&pid), rms(&fel));
    eprintln!("held-out tracking RMS: PID {p:.4} rad, PID + trained networks {f:.4} rad");
    assert!(f < 0.7 * p, "the trained networks {f} against PID alone {p}");
}
