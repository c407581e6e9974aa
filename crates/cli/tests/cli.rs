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
    let o = neuromotor(&[
        "dynamics",
        "--urdf",
        urdf.to_str().unwrap(),
        "--quantity",
        "rnea",
        "--input",
        csv.to_str().unwrap(),
        "--gravity",
        "0,0,-9.81",
    ]);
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
    std::fs::write(&csv, "q1,q2,qd1,qd2,qdd1,qdd2\n0,0,0,0,0,0\n0,0,x,0,0,0\n").unwrap();
    let o = neuromotor(&[
        "dynamics",
        "--urdf",
        urdf.to_str().unwrap(),
        "--quantity",
        "rnea",
        "--input",
        csv.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("bad.csv:3") && stderr(&o).contains("'x' is not a number"),
        "{}",
        stderr(&o)
    );
    assert!(stdout(&o).is_empty(), "nothing written on error");
    std::fs::write(&csv, "q1,q2,qd1,qd2\n0,0,0,0\n").unwrap();
    let o = neuromotor(&[
        "dynamics",
        "--urdf",
        urdf.to_str().unwrap(),
        "--quantity",
        "rnea",
        "--input",
        csv.to_str().unwrap(),
    ]);
    assert!(stderr(&o).contains("header has 4 columns; expected 6"), "{}", stderr(&o));
    std::fs::write(&csv, "q1,q2,qd1,qd2,qdd1,qdd2\n0,0,0,0,0,0\n0,0,0,0,0\n").unwrap();
    let o = neuromotor(&[
        "dynamics",
        "--urdf",
        urdf.to_str().unwrap(),
        "--quantity",
        "aba",
        "--input",
        csv.to_str().unwrap(),
    ]);
    assert!(stderr(&o).contains("bad.csv:3: 5 columns"), "{}", stderr(&o));
    std::fs::write(&csv, "q1,q2,qd1,qd2,qdd1,qdd2\nNaN,0,0,0,0,0\n").unwrap();
    let o = neuromotor(&[
        "dynamics",
        "--urdf",
        urdf.to_str().unwrap(),
        "--quantity",
        "rnea",
        "--input",
        csv.to_str().unwrap(),
    ]);
    assert!(
        stderr(&o).contains("bad.csv:2") && stderr(&o).contains("not finite"),
        "{}",
        stderr(&o)
    );
    let bad_urdf = dir.join("broken.urdf");
    std::fs::write(&bad_urdf, "<robot name='x'><link name='a'>").unwrap();
    let o = neuromotor(&[
        "dynamics",
        "--urdf",
        bad_urdf.to_str().unwrap(),
        "--quantity",
        "rnea",
        "--input",
        csv.to_str().unwrap(),
    ]);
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
