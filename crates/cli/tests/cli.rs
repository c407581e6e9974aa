//! End-to-end tests of the `neuromotor` binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use neuromotor_robot::{models, rnea, Workspace};

fn neuromotor(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_neuromotor")).args(args).output().expect("binary runs")
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("neuromotor-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn models_lists_every_built_in_arm() {
    let o = neuromotor(&["models"]);
    assert!(o.status.success());
    for name in models::NAMES {
        assert!(stdout(&o).contains(name), "{name} missing from {}", stdout(&o));
    }
    let o = neuromotor(&["models", "export", "nope"]);
    assert!(!o.status.success() && stderr(&o).contains("no built-in model named 'nope'"));
}

/// `neuromotor dynamics --urdf URDF --quantity rnea --input INPUT EXTRA…`.
fn rnea_of(urdf: &str, input: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["dynamics", "--urdf", urdf, "--quantity", "rnea"];
    args.extend(["--input", input.to_str().unwrap()]);
    args.extend_from_slice(extra);
    neuromotor(&args)
}

fn export(dir: &Path, name: &str) -> PathBuf {
    let path = dir.join(format!("{name}.urdf"));
    let o = neuromotor(&["models", "export", name, "--out", path.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    path
}

#[test]
fn dynamics_command_matches_the_library_at_full_precision() {
    let dir = tmpdir("dyn");
    let urdf = export(&dir, "sm2");
    let csv = dir.join("states.csv");
    std::fs::write(
        &csv,
        "a,b,c,d,e,f,g,h,i\n0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9\n-1,0.5,2,0,0,0,1,1,1\n",
    )
    .unwrap();
    let o = rnea_of(urdf.to_str().unwrap(), &csv, &["--gravity", "0,0,-9.81"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let mut lines = out.lines();
    assert_eq!(lines.next().unwrap(), "tau_j0_yaw,tau_j1_pitch,tau_j2_pitch");
    let m = models::sm2();
    let mut ws = Workspace::new(&m.chain);
    let g = nalgebra::Vector3::new(0.0, 0.0, -9.81);
    for (line, row) in lines.zip([
        [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9],
        [-1.0, 0.5, 2.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
    ]) {
        let mut tau = [0.0; 3];
        rnea(&m.chain, &mut ws, &row[..3], &row[3..6], &row[6..], &g, &mut tau).unwrap();
        let got: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(got, tau, "printed values must round-trip exactly");
    }
    // The mass matrix, row-major.
    let o = neuromotor(&[
        "dynamics",
        "--urdf",
        urdf.to_str().unwrap(),
        "--quantity",
        "mass",
        "--input",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert!(stdout(&o).starts_with("M_0_0,M_0_1,M_0_2,M_1_0,"));
    let row: Vec<f64> =
        stdout(&o).lines().nth(1).unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!(row.len(), 9);
    assert_eq!(row[1], row[3], "symmetric");
}

#[test]
fn dynamics_command_names_the_bad_line_and_writes_nothing() {
    let dir = tmpdir("bad");
    let urdf = export(&dir, "tsuji-ito");
    let csv = dir.join("bad.csv");
    let dynamics = |urdf: &Path, quantity: &str| {
        let (u, c) = (urdf.to_str().unwrap(), csv.to_str().unwrap());
        neuromotor(&["dynamics", "--urdf", u, "--quantity", quantity, "--input", c])
    };
    std::fs::write(&csv, "q1,q2,qd1,qd2,qdd1,qdd2\n0,0,0,0,0,0\n0,0,x,0,0,0\n").unwrap();
    let o = dynamics(&urdf, "rnea");
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("bad.csv:3") && stderr(&o).contains("'x' is not a number"),
        "{}",
        stderr(&o)
    );
    assert!(stdout(&o).is_empty(), "nothing written on error");
    std::fs::write(&csv, "q1,q2,qd1,qd2\n0,0,0,0\n").unwrap();
    let o = dynamics(&urdf, "rnea");
    assert!(stderr(&o).contains("header has 4 columns; expected 6"), "{}", stderr(&o));
    std::fs::write(&csv, "q1,q2,qd1,qd2,qdd1,qdd2\n0,0,0,0,0,0\n0,0,0,0,0\n").unwrap();
    let o = dynamics(&urdf, "aba");
    assert!(stderr(&o).contains("bad.csv:3: 5 columns"), "{}", stderr(&o));
    std::fs::write(&csv, "q1,q2,qd1,qd2,qdd1,qdd2\nNaN,0,0,0,0,0\n").unwrap();
    let o = dynamics(&urdf, "rnea");
    assert!(
        stderr(&o).contains("bad.csv:2") && stderr(&o).contains("not finite"),
        "{}",
        stderr(&o)
    );
    let bad_urdf = dir.join("broken.urdf");
    std::fs::write(&bad_urdf, "<robot name='x'><link name='a'>").unwrap();
    let o = dynamics(&bad_urdf, "rnea");
    assert!(!o.status.success() && stderr(&o).contains("broken.urdf"), "{}", stderr(&o));
}

#[test]
fn reproduce_writes_the_whole_report() {
    let dir = tmpdir("report");
    let o = neuromotor(&["reproduce", "dynamics", "--quiet", "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "index.md",
        "index.html",
        "dynamics/results.json",
        "dynamics/report.md",
        "dynamics/report.html",
        "dynamics/energy.csv",
        "dynamics/round_trips.csv",
        "dynamics/energy_drift.png",
        "dynamics/energy_drift.svg",
        "dynamics/energy_drift.csv",
    ] {
        let p = dir.join(f);
        assert!(p.metadata().map(|m| m.len() > 0).unwrap_or(false), "{f} missing or empty");
    }
    let png = std::fs::read(dir.join("dynamics/energy_drift.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let results: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("dynamics/results.json")).unwrap()).unwrap();
    assert!(results["closed_form"]["max_abs_error"].as_f64().unwrap() < 1e-12);
    let o = neuromotor(&["reproduce", "nope", "--out", dir.to_str().unwrap()]);
    assert!(!o.status.success() && stderr(&o).contains("no experiment named 'nope'"));
}

fn tsuji_log(dir: &Path, friction: bool) -> PathBuf {
    // A log of the Tsuji–Ito arm: rigid-body torques (plus the model's friction if asked).
    let m = models::tsuji_ito();
    let mut ws = Workspace::new(&m.chain);
    let mut s = String::from("t,traj,q1,q2,qd1,qd2,qdd1,qdd2,tau1,tau2\n");
    for k in 0..400 {
        let t = k as f64 * 0.01;
        let q = [0.8 * (0.7 * t).sin(), 0.6 * (1.3 * t + 0.4).cos()];
        let qd = [0.56 * (0.7 * t).cos(), -0.78 * (1.3 * t + 0.4).sin()];
        let qdd = [-0.392 * (0.7 * t).sin(), -1.014 * (1.3 * t + 0.4).cos()];
        let mut tau = [0.0; 2];
        rnea(&m.chain, &mut ws, &q, &qd, &qdd, &m.gravity, &mut tau).unwrap();
        if friction {
            for j in 0..2 {
                tau[j] +=
                    neuromotor_robot::friction_torque(&m.chain.joints()[j].friction, qd[j], 0.01);
            }
        }
        s.push_str(&format!(
            "{t},{},{},{},{},{},{},{},{},{}\n",
            k / 100,
            q[0],
            q[1],
            qd[0],
            qd[1],
            qdd[0],
            qdd[1],
            tau[0],
            tau[1]
        ));
    }
    let p = dir.join("log.csv");
    std::fs::write(&p, s).unwrap();
    p
}

/// The comparison row of `method` in `fit`'s output, and its two per-output nMSE (the last
/// two columns).
fn nmse_of(out: &str, method: &str) -> (String, Vec<f64>) {
    let line = out.lines().find(|l| l.starts_with(method)).unwrap().to_string();
    let nmse = line.split_whitespace().rev().take(2).map(|v| v.parse().unwrap()).collect();
    (line, nmse)
}

#[test]
fn fit_identifies_a_urdf_arm_and_predict_reproduces_it() {
    let dir = tmpdir("fit");
    let urdf = export(&dir, "tsuji-ito");
    let log = tsuji_log(&dir, true);
    let model = dir.join("model.json");
    let o = neuromotor(&[
        "fit",
        "--data",
        log.to_str().unwrap(),
        "--urdf",
        urdf.to_str().unwrap(),
        "--method",
        "rigid-body",
        "--split",
        "trajectory-column:traj",
        "--out",
        model.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (line, nmse) = nmse_of(&stdout(&o), "rigid-body");
    assert!(nmse.iter().all(|v| *v < 1e-6), "rigid body + friction columns fit the log: {line}");
    let o = neuromotor(&[
        "predict",
        "--model",
        model.to_str().unwrap(),
        "--data",
        log.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout(&o).lines().next().unwrap(), "tau1_pred,tau2_pred");
    assert_eq!(stdout(&o).lines().count(), 401);
    let cmp = std::fs::read_to_string(dir.join("model.comparison.csv")).unwrap();
    assert!(
        cmp.starts_with("method,fit_s,predict_us_per_sample,mse,nmse_1,nmse_2\nrigid-body,"),
        "{cmp}"
    );
}

#[test]
fn fit_reads_renamed_columns_derives_accelerations_and_reports_physical_parameters() {
    let dir = tmpdir("fitphys");
    let urdf = export(&dir, "tsuji-ito");
    let log = tsuji_log(&dir, true);
    // The user's names, and no acceleration columns: q̈ comes from q̇ by a Savitzky–Golay filter.
    let text = std::fs::read_to_string(&log).unwrap();
    let renamed: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            let c: Vec<&str> = l.split(',').collect();
            let keep = [c[0], c[1], c[2], c[3], c[4], c[5], c[8], c[9]].join(",");
            if i == 0 {
                "t,run,pos1,pos2,vel1,vel2,effort_a,effort_b\n".to_string()
            } else {
                keep + "\n"
            }
        })
        .collect();
    let data = dir.join("renamed.csv");
    std::fs::write(&data, renamed).unwrap();
    let model = dir.join("m.json");
    let o = neuromotor(&[
        "fit",
        "--data",
        data.to_str().unwrap(),
        "--columns",
        "q=pos*;qd=vel*;tau=effort_a,effort_b",
        "--dt",
        "0.01",
        "--filter",
        "savgol:7:3",
        "--urdf",
        urdf.to_str().unwrap(),
        "--tying",
        "physical",
        "--method",
        "rigid-body,preorganized,features-online",
        "--iterations",
        "40",
        "--hidden",
        "8",
        "--stop",
        "g-index",
        "--features",
        "40",
        "--split",
        "trajectory-column:run",
        "--out",
        model.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("derived qdd from qd (Savitzky–Golay, window 7, order 3)"));
    let out = stdout(&o);
    for m in ["rigid-body", "preorganized", "features-online"] {
        assert!(out.lines().any(|l| l.starts_with(m)), "{m}: {out}");
    }
    let (line, nmse) = nmse_of(&out, "rigid-body");
    assert!(nmse.iter().all(|v| *v < 1e-4), "{line}");
    // The identified standard parameters beside the URDF's: the friction is recovered.
    let params = std::fs::read_to_string(dir.join("m.parameters.csv")).unwrap();
    assert!(params.starts_with("name,value,model\n"), "{params}");
    let row = params.lines().find(|l| l.starts_with("\"shoulder.viscous\"")).unwrap();
    let v: Vec<f64> = row.split(',').skip(1).map(|x| x.parse().unwrap()).collect();
    assert!((v[0] - v[1]).abs() < 0.02 * v[1].abs(), "{row}");
}

#[test]
fn fit_rejects_bad_logs_with_the_line_or_column() {
    let dir = tmpdir("fitbad");
    let log = tsuji_log(&dir, false);
    let model = dir.join("m.json");
    let text = std::fs::read_to_string(&log).unwrap();
    let bad = dir.join("bad.csv");
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = lines[2].split(',').map(str::to_string).collect();
    cells[2] = "abc".into();
    lines[2] = cells.join(",");
    std::fs::write(&bad, lines.join("\n")).unwrap();
    let o = neuromotor(&["fit", "--data", bad.to_str().unwrap(), "--out", model.to_str().unwrap()]);
    assert!(
        !o.status.success() && stderr(&o).contains("bad.csv:3: column 'q1': 'abc' is not a number"),
        "{}",
        stderr(&o)
    );
    std::fs::write(&bad, text.replace("tau1,tau2", "f1,f2")).unwrap();
    let o = neuromotor(&["fit", "--data", bad.to_str().unwrap(), "--out", model.to_str().unwrap()]);
    assert!(stderr(&o).contains("no target columns (tau1, tau2, …)"), "{}", stderr(&o));
    for (args, want) in [
        (&["--tying", "base"][..], "needs --urdf"),
        (&["--columns", "x=foo*"][..], "unknown role 'x'"),
        (&["--method", "magic"][..], "possible values: rigid-body, mlp"),
        (&["--stop", "never"][..], "possible values: g-index, held-out, none"),
        (&["--coulomb", "tanh:-1"][..], "must be > 0"),
        (&["--hidden", "32,0"][..], "whole number ≥ 1"),
        (&["--filter", "savgol:4"][..], "odd WINDOW"),
    ] {
        let mut all =
            vec!["fit", "--data", log.to_str().unwrap(), "--out", model.to_str().unwrap()];
        all.extend_from_slice(args);
        let o = neuromotor(&all);
        assert!(!o.status.success() && stderr(&o).contains(want), "{args:?}: {}", stderr(&o));
    }
    let urdf = export(&dir, "sm2");
    let o = neuromotor(&[
        "fit",
        "--data",
        log.to_str().unwrap(),
        "--urdf",
        urdf.to_str().unwrap(),
        "--out",
        model.to_str().unwrap(),
    ]);
    assert!(stderr(&o).contains("the arm has 3 joints"), "{}", stderr(&o));
    assert!(!model.exists(), "nothing written on error");
}

#[test]
fn dynamics_of_an_arm_with_a_gripper_loads_the_tree_and_locks_on_request() {
    let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../robot/tests/data/urdf/panda.urdf");
    let dir = tempfile::tempdir().unwrap();
    let states = dir.path().join("s.csv");
    // One state row of `n` joints (q, q̇, q̈), then rnea with `extra` options.
    let run = |n: usize, extra: &[&str]| {
        let header: Vec<String> = (0..3 * n).map(|k| format!("c{k}")).collect();
        let row: Vec<String> = (0..3 * n).map(|k| format!("{}", 0.01 * k as f64)).collect();
        std::fs::write(&states, format!("{}\n{}\n", header.join(","), row.join(","))).unwrap();
        let o = rnea_of(urdf, &states, extra);
        assert!(o.status.success(), "{}", stderr(&o));
        o
    };
    let o = run(9, &[]);
    assert_eq!(stdout(&o).lines().next().unwrap().split(',').count(), 9, "all nine joints");
    assert!(stderr(&o).contains("mimics 'panda_finger_joint1'"), "{}", stderr(&o));
    // Fingers locked: seven joints, the lumping reported.
    let o = run(7, &["--lock", "panda_finger_joint1=0.01", "--lock", "panda_finger_joint2=0.01"]);
    assert_eq!(stdout(&o).lines().next().unwrap().split(',').count(), 7);
    assert!(stderr(&o).contains("'panda_finger_joint1' locked at 0.01"), "{}", stderr(&o));
}

#[test]
fn issue_14_dynamics_that_overflow_are_an_error_naming_the_row_not_inf() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = export(dir.path(), "tsuji-ito");
    let states = dir.path().join("s.csv");
    std::fs::write(&states, "q1,q2,qd1,qd2,qdd1,qdd2\n0.1,0.2,0,0,0,0\n0.1,0.2,1e308,1e308,0,0\n")
        .unwrap();
    let o = rnea_of(urdf.to_str().unwrap(), &states, &[]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("data row 2 gives a non-finite"), "{}", stderr(&o));
    assert!(stdout(&o).is_empty(), "nothing written on error");
}
