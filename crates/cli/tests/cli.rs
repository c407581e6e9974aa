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
fn an_inertia_no_body_has_needs_the_inertia_option_on_every_command_that_loads_a_urdf() {
    let dir = tmpdir("inertia");
    let urdf = export(&dir, "sm2");
    // The last link's izz made negative: what published files with placeholder links carry.
    let text = std::fs::read_to_string(&urdf).unwrap();
    let (at, end) = text
        .match_indices("izz=\"")
        .map(|(i, m)| (i + m.len(), i + m.len() + text[i + m.len()..].find('"').unwrap()))
        .filter(|&(a, e)| &text[a..e] != "0")
        .last()
        .unwrap();
    let bad = dir.join("bad.urdf");
    std::fs::write(&bad, format!("{}-0.05{}", &text[..at], &text[end..])).unwrap();
    let b = bad.to_str().unwrap();
    let csv = dir.join("states.csv");
    std::fs::write(&csv, "a,b,c,d,e,f,g,h,i\n0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9\n").unwrap();
    let o = rnea_of(b, &csv, &[]);
    assert!(!o.status.success() && stderr(&o).contains("--inertia as-is"), "{}", stderr(&o));
    let o = rnea_of(b, &csv, &["--inertia", "as-is"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("inertia kept as the file gives it"), "{}", stderr(&o));
    let o = rnea_of(b, &csv, &["--inertia", "balance"]);
    assert!(o.status.success() && stderr(&o).contains("inertia balanced"), "{}", stderr(&o));
    // learn and serve take it too (a short learn run; serve refuses before binding).
    let o = neuromotor(&["learn", "--urdf", b, "--train", "1"]);
    assert!(!o.status.success() && stderr(&o).contains("--inertia balance"), "{}", stderr(&o));
    let o = neuromotor(&["serve", "--urdf", b, "--duration", "0.1"]);
    assert!(!o.status.success() && stderr(&o).contains("--inertia as-is"), "{}", stderr(&o));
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
    // Each row equals the library's mass matrix of the same (exported, reloaded) arm.
    let arm = neuromotor_robot::load_urdf(&urdf).unwrap();
    let mut ws = Workspace::new(&arm);
    for (line, q) in stdout(&o).lines().skip(1).zip([[0.1, 0.2, 0.3], [-1.0, 0.5, 2.0]]) {
        let got: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        let mut m = nalgebra::DMatrix::zeros(3, 3);
        neuromotor_robot::mass_matrix(&arm, &mut ws, &q, &mut m).unwrap();
        assert_eq!(got.len(), 9);
        for r in 0..3 {
            for c in 0..3 {
                let want = m[(r, c)];
                assert!((got[3 * r + c] - want).abs() <= 1e-12 * want.abs().max(1.0), "M[{r},{c}]");
            }
        }
    }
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

#[test]
fn reproduce_side_by_side_or_one_at_a_time_gives_the_same_report_in_order() {
    // Two experiments: run side by side (the default) and with --sequential, their reports
    // printed in the order asked for either way (the quick one would finish first), and the
    // same numbers.
    let (a, b) = (tmpdir("side-by-side"), tmpdir("sequential"));
    let run = |dir: &Path, extra: &[&str]| {
        let mut args =
            vec!["reproduce", "tsuji-table1", "dynamics", "--out", dir.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = neuromotor(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        String::from_utf8(o.stdout).unwrap()
    };
    for (dir, extra) in [(&a, &[][..]), (&b, &["--sequential"][..])] {
        let text = run(dir, extra);
        let t = text.find("== Tsuji & Ito, Table 1").unwrap();
        let d = text.find("== Rigid-body dynamics").unwrap();
        assert!(t < d, "Table 1's report first, as asked:\n{text}");
    }
    for e in ["dynamics", "tsuji-table1"] {
        let read = |dir: &Path| std::fs::read_to_string(dir.join(e).join("results.json")).unwrap();
        if e == "dynamics" {
            assert_eq!(read(&a), read(&b), "{e}");
        } else {
            // Table 1's results hold wall times: compare the rest.
            let strip = |t: String| -> serde_json::Value {
                let mut v: serde_json::Value = serde_json::from_str(&t).unwrap();
                drop_timings(&mut v);
                v
            };
            assert_eq!(strip(read(&a)), strip(read(&b)), "{e}");
        }
    }
}

/// Removes the fields that measure the machine (`*seconds*`, `*wall*`, `*_ms`).
fn drop_timings(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            m.retain(|k, _| !(k.contains("seconds") || k.contains("wall") || k.ends_with("_ms")));
            m.values_mut().for_each(drop_timings);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(drop_timings),
        _ => {}
    }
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

/// The table row of `method` in `fit`'s output, and its held-out nMSE per output (between
/// `|` and the choices in brackets).
fn nmse_of(out: &str, method: &str) -> (String, Vec<f64>) {
    let line = out.lines().find(|l| l.starts_with(&format!("{method} "))).unwrap().to_string();
    let held = line.split('|').nth(1).unwrap().split('[').next().unwrap();
    let nmse = held.split_whitespace().map(|v| v.parse().unwrap()).collect();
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
        cmp.starts_with(
            "method,saved_outputs,loses_to_linear_on_validation,fit_s,predict_us_per_sample,mse,\
             validation_nmse_1,validation_nmse_2,nmse_1,nmse_2,heldout_outside_range_share,\
             heldout_beyond_distance_share,choices,fold_validation_nmse\nmean,,false,"
        ),
        "{cmp}"
    );
    assert!(cmp.lines().any(|l| l.starts_with("rigid-body,1 2,false,")), "saved: {cmp}");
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
    // predict reads the log as fit did — the user's column names, q̈ derived by the same
    // filter within each trajectory — with no flag repeated.
    let o = neuromotor(&[
        "predict",
        "--model",
        model.to_str().unwrap(),
        "--data",
        data.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("derived qdd from qd (Savitzky–Golay, window 7, order 3)"),
        "{}",
        stderr(&o)
    );
    let text = std::fs::read_to_string(&data).unwrap();
    let truth: Vec<[f64; 2]> = text
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            [c[6], c[7]]
        })
        .collect();
    let pred: Vec<[f64; 2]> = stdout(&o)
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            [c[0], c[1]]
        })
        .collect();
    assert_eq!(pred.len(), truth.len());
    for k in 0..2 {
        let mean = truth.iter().map(|t| t[k]).sum::<f64>() / truth.len() as f64;
        let var = truth.iter().map(|t| (t[k] - mean).powi(2)).sum::<f64>();
        let err = truth.iter().zip(&pred).map(|(t, p)| (t[k] - p[k]).powi(2)).sum::<f64>();
        assert!(err / var < 1e-3, "output {k}: nMSE {}", err / var);
    }
}

/// The columns of a comparison CSV that do not depend on the held-out targets or timing:
/// method, saved, the flag, validation nMSE, choices.
fn choices_of(cmp: &str) -> Vec<String> {
    let header: Vec<&str> = cmp.lines().next().unwrap().split(',').collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| {
            let h = header[i];
            ["method", "saved_outputs", "loses_to_linear_on_validation", "choices"].contains(&h)
                || h.starts_with("validation_nmse")
        })
        .collect();
    cmp.lines()
        .skip(1)
        .map(|l| {
            // The choices and every fold's scores are the quoted last columns; the others have
            // no commas.
            let (head, choices) = l.split_once(",\"").unwrap();
            let cells: Vec<&str> = head.split(',').collect();
            let mut v: Vec<String> =
                keep.iter().filter(|&&i| i < cells.len()).map(|&i| cells[i].to_string()).collect();
            v.push(choices.to_string());
            v.join(",")
        })
        .collect()
}

#[test]
fn poisoned_held_out_targets_leave_the_saved_model_and_every_choice_unchanged() {
    let dir = tmpdir("poison");
    let log = tsuji_log(&dir, true);
    let text = std::fs::read_to_string(&log).unwrap();
    // The held-out block (blocks:0.7: rows 281–400) gets garbage targets.
    let poisoned: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i > 280 {
                let mut c: Vec<String> = l.split(',').map(str::to_string).collect();
                c[8] = format!("{}", 1e3 + i as f64);
                c[9] = format!("{}", -7.0 * i as f64);
                c.join(",") + "\n"
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let bad = dir.join("poisoned.csv");
    std::fs::write(&bad, poisoned).unwrap();
    let fit = |data: &Path, out: &Path| {
        let o = neuromotor(&[
            "fit",
            "--data",
            data.to_str().unwrap(),
            "--method",
            "all",
            "--iterations",
            "40",
            "--patience",
            "10",
            "--hidden",
            "4",
            "--features",
            "30",
            "--gp-optimize-rows",
            "40",
            "--gp-iterations",
            "5",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        stdout(&o)
    };
    let (a, b) = (dir.join("a.json"), dir.join("b.json"));
    let (out_a, out_b) = (fit(&log, &a), fit(&bad, &b));
    assert_eq!(
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        "the saved model read held-out rows"
    );
    let (ca, cb) = (
        std::fs::read_to_string(a.with_extension("comparison.csv")).unwrap(),
        std::fs::read_to_string(b.with_extension("comparison.csv")).unwrap(),
    );
    assert_eq!(choices_of(&ca), choices_of(&cb));
    assert_eq!(choices_of(&ca).len(), 9, "every method of all and both baselines: {ca}");
    assert_ne!(
        nmse_of(&out_a, "linear").1,
        nmse_of(&out_b, "linear").1,
        "held-out scores do change"
    );
}

#[test]
fn every_bad_size_field_of_a_model_file_is_an_error_not_a_panic() {
    let dir = tmpdir("badmodel");
    let urdf = export(&dir, "tsuji-ito");
    let log = tsuji_log(&dir, true);
    let mut files = Vec::new();
    for (name, extra) in [
        ("rigid", vec!["--urdf", urdf.to_str().unwrap(), "--method", "rigid-body"]),
        ("linear", vec!["--method", "linear"]),
        ("gp", vec!["--method", "gp", "--gp-optimize-rows", "40", "--gp-iterations", "3"]),
        ("features", vec!["--method", "features", "--features", "20", "--save", "features"]),
        ("mlp", vec!["--method", "mlp", "--iterations", "20", "--hidden", "3", "--stop", "none"]),
        ("lwpr", vec!["--method", "lwpr", "--save", "lwpr"]),
        ("lagrangian", vec!["--method", "lagrangian", "--save", "lagrangian"]),
    ] {
        let m = dir.join(format!("{name}.json"));
        let mut args = vec!["fit", "--data", log.to_str().unwrap(), "--out", m.to_str().unwrap()];
        args.extend(extra);
        let o = neuromotor(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        files.push(m);
    }
    let mut variants: Vec<(String, serde_json::Value)> = Vec::new();
    for f in &files {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(f).unwrap()).unwrap();
        for (field, value) in
            [("outputs", 0), ("outputs", 3), ("dof", 0), ("dof", 3), ("version", 2)]
        {
            let mut w = v.clone();
            w[field] = value.into();
            variants.push((format!("{}: {field} = {value}", f.display()), w));
        }
        // Every numeric array of the range and the model, one element short.
        let mut paths = Vec::new();
        arrays(&v, &mut Vec::new(), &mut paths);
        for p in paths.iter().filter(|p| p[0] == "model" || p[0] == "range") {
            let mut w = v.clone();
            let mut at = &mut w;
            for k in p {
                at = if let Ok(i) = k.parse::<usize>() { &mut at[i] } else { &mut at[k.as_str()] };
            }
            at.as_array_mut().unwrap().pop();
            variants.push((format!("{}: {} one short", f.display(), p.join(".")), w));
        }
    }
    assert!(variants.len() > 40, "{}", variants.len());
    let bad = dir.join("bad.json");
    for (what, v) in variants {
        std::fs::write(&bad, serde_json::to_string(&v).unwrap()).unwrap();
        let o = neuromotor(&[
            "predict",
            "--model",
            bad.to_str().unwrap(),
            "--data",
            log.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(1), "{what}: {}", stderr(&o));
        assert!(stderr(&o).contains("bad.json"), "{what}: {}", stderr(&o));
        assert!(stdout(&o).is_empty(), "{what}: predictions written");
    }
}

/// Paths (keys and indices) of every array of numbers longer than one in `v`.
fn arrays(v: &serde_json::Value, at: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match v {
        serde_json::Value::Array(a) if a.len() > 1 && a.iter().all(|x| x.is_number()) => {
            out.push(at.clone())
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                at.push(i.to_string());
                arrays(x, at, out);
                at.pop();
            }
        }
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                at.push(k.clone());
                arrays(x, at, out);
                at.pop();
            }
        }
        _ => {}
    }
}

#[test]
fn a_new_result_set_replaces_the_old_one_whole() {
    let dir = tmpdir("resultset");
    let urdf = export(&dir, "tsuji-ito");
    let log = tsuji_log(&dir, true);
    let m = dir.join("m.json");
    let run = |extra: &[&str]| {
        let mut args = vec!["fit", "--data", log.to_str().unwrap(), "--out", m.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = neuromotor(&args);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    run(&["--urdf", urdf.to_str().unwrap(), "--method", "rigid-body"]);
    assert!(dir.join("m.parameters.csv").exists());
    run(&["--method", "linear"]);
    assert!(!dir.join("m.parameters.csv").exists(), "a stale parameters file was left");
    // Derivatives within trajectories under a block split, and one trajectory column only.
    let text = std::fs::read_to_string(&log).unwrap();
    let no_qdd: String = text
        .lines()
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            [&c[..6], &c[8..]].concat().join(",") + "\n"
        })
        .collect();
    let log2 = dir.join("no_qdd.csv");
    std::fs::write(&log2, no_qdd).unwrap();
    let o = neuromotor(&[
        "fit",
        "--data",
        log2.to_str().unwrap(),
        "--out",
        m.to_str().unwrap(),
        "--method",
        "linear",
        "--trajectory",
        "traj",
        "--dt",
        "0.01",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("derived qdd from qd (central differences)"), "{}", stderr(&o));
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&m).unwrap()).unwrap();
    assert_eq!(file["read"]["group"], "traj", "the model records the trajectory column");
    assert_eq!(file["read"]["dt"], 0.01);
    let o = neuromotor(&[
        "fit",
        "--data",
        log.to_str().unwrap(),
        "--out",
        m.to_str().unwrap(),
        "--split",
        "trajectory-column:traj",
        "--trajectory",
        "t",
    ]);
    assert!(stderr(&o).contains("name different trajectory columns"), "{}", stderr(&o));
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
        (&["--method", "magic"][..], "possible values: mean, linear, rigid-body, mlp"),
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

#[test]
fn reach_trains_a_reacher_runs_it_and_refuses_bad_input_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("reacher.json");
    let m = model.to_str().unwrap();
    let o = neuromotor(&[
        "reach", "train", "--outer", "3,3,2", "--inner", "2,2", "--trials", "40", "--seed", "3",
        "--out", m,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("40 trials"));
    let o = neuromotor(&["reach", "run", "--model", m, "--targets", "4", "--noise", "0.1"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(
        lines[0],
        "target,x,y,z,coarse_mm,final_mm,coarse_deg,final_deg,movements,lost_views,path_touches"
    );
    assert_eq!(lines.len(), 5, "{out}");
    for l in &lines[1..] {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f.len(), 11);
        let (coarse_mm, final_mm): (f64, f64) = (f[4].parse().unwrap(), f[5].parse().unwrap());
        // The corrective moves through the maps' Jacobians close most of the coarse lookup's
        // error (measured: 40–54 mm → 0.1–0.9 mm after 40 trials); a reacher whose Jacobians
        // learned nothing would not.
        assert!(final_mm >= 0.0 && final_mm < 0.1 * coarse_mm, "{l}");
    }
    // The same seed gives the same reaches.
    let again = neuromotor(&["reach", "run", "--model", m, "--targets", "4", "--noise", "0.1"]);
    assert_eq!(again.stdout, o.stdout);
    // Bad input: named, no panic, nothing written.
    let bad = neuromotor(&[
        "reach",
        "train",
        "--outer",
        "3,0,2",
        "--out",
        dir.path().join("x.json").to_str().unwrap(),
    ]);
    assert!(!bad.status.success());
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("--outer"),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
    assert!(!dir.path().join("x.json").exists());
    let junk = dir.path().join("junk.json");
    std::fs::write(&junk, "{\"format\":\"neuromotor-reacher\",\"version\":1,\"reacher\":{}}")
        .unwrap();
    let e = neuromotor(&["reach", "run", "--model", junk.to_str().unwrap()]);
    assert!(!e.status.success());
    let msg = String::from_utf8_lossy(&e.stderr);
    assert!(msg.contains("junk.json") && msg.contains("reacher"), "{msg}");
    assert!(!msg.contains("panicked"));
    let neg = neuromotor(&["reach", "run", "--model", m, "--noise=-1"]);
    assert!(String::from_utf8_lossy(&neg.stderr).contains("--noise"));
}

#[test]
fn serve_records_a_session_that_replay_reproduces() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("run.json");
    let data = dir.path().join("data");
    let o = neuromotor(&[
        "serve",
        "--bind",
        "127.0.0.1:0",
        "--duration",
        "1.5",
        "--data-dir",
        data.to_str().unwrap(),
        "--record",
        rec.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("serving the teleoperation page at http://127.0.0.1:"), "{err}");
    assert!(err.contains("missed deadlines"), "{err}");
    assert!(data.join("weights").is_dir());
    let o = neuromotor(&["replay", rec.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("checkpoints equal bit for bit"), "{out}");
    // Damaged: named, and a failing exit code.
    let text = std::fs::read_to_string(&rec).unwrap();
    std::fs::write(&rec, &text[..text.len() / 2]).unwrap();
    let o = neuromotor(&["replay", rec.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("run.json") && err.contains("line 1"), "{err}");
}

#[test]
fn serve_refuses_an_open_address_without_a_token_and_a_bad_arm() {
    let o = neuromotor(&["serve", "--bind", "0.0.0.0:0", "--duration", "0.1"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("--token"), "{err}");
    let o = neuromotor(&["serve", "--arm", "no-such-arm", "--duration", "0.1"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no-such-arm"));
    let o = neuromotor(&["serve", "--urdf", "/no/such.urdf", "--duration", "0.1"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("/no/such.urdf"));
}

#[test]
fn a_sweep_runs_resumes_gathers_and_emits_a_slurm_array() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("sweep.toml");
    std::fs::write(
        &cfg,
        "command = \"reproduce\"\nexperiment = \"dynamics\"\nseeds = [1, 2]\nout = \"out\"\n",
    )
    .unwrap();
    let c = cfg.to_str().unwrap();
    let o = neuromotor(&["sweep", c]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("2 cells, 0 done, 2 to run"), "{}", stderr(&o));
    let out = dir.path().join("out");
    let table = std::fs::read_to_string(out.join("tables").join("checks.csv")).unwrap();
    let mut lines = table.lines();
    assert!(lines.next().unwrap().starts_with("cell,seed,"));
    let rows: Vec<&str> = lines.collect();
    assert!(
        rows.iter().any(|r| r.starts_with("0,1,")) && rows.iter().any(|r| r.starts_with("1,2,"))
    );
    // Resumable: nothing to run again; one cell unmarked runs alone.
    let o = neuromotor(&["sweep", c]);
    assert!(stderr(&o).contains("2 cells, 2 done, 0 to run"), "{}", stderr(&o));
    std::fs::remove_file(out.join("cells").join("1").join("done.json")).unwrap();
    let o = neuromotor(&["sweep", c, "--list"]);
    assert!(
        stdout(&o).contains("0,1,\"\",true") && stdout(&o).contains("1,2,\"\",false"),
        "{}",
        stdout(&o)
    );
    let o = neuromotor(&["sweep", c]);
    assert!(stderr(&o).contains("2 cells, 1 done, 1 to run"), "{}", stderr(&o));
    // The Slurm array: valid bash, and its task 0 run by hand (a dry run without Slurm)
    // completes cell 0 of a fresh sweep.
    let cfg2 = dir.path().join("fresh.toml");
    std::fs::write(
        &cfg2,
        "command = \"reproduce\"\nexperiment = \"dynamics\"\nseeds = [3, 4, 5]\nout = \"fresh\"\n",
    )
    .unwrap();
    let o = neuromotor(&["sweep", cfg2.to_str().unwrap(), "--emit", "slurm"]);
    let script = stdout(&o);
    assert!(script.contains("#SBATCH --array=0-2"), "{script}");
    // Every value of the job script is checked: a newline in a field would be a command.
    let base = "command = \"reproduce\"\nexperiment = \"dynamics\"\nseeds = [3]\nout = \"x\"\n";
    for (table, field) in [
        ("[slurm]\ntime = \"01:00:00\\ntouch pwned\"\n", "slurm.time"),
        ("[slurm]\nmem = \"4G; touch pwned\"\n", "slurm.mem"),
        ("[slurm]\npartition = \"gpu\\ntouch pwned\"\n", "slurm.partition"),
        ("[slurm]\ncpus = 0\n", "slurm.cpus"),
    ] {
        let bad = dir.path().join("bad.toml");
        std::fs::write(&bad, format!("{base}{table}")).unwrap();
        let o = neuromotor(&["sweep", bad.to_str().unwrap(), "--emit", "slurm"]);
        assert!(!o.status.success() && stderr(&o).contains(field), "{field}: {}", stderr(&o));
        assert!(stdout(&o).is_empty(), "no script written");
    }
    // Slurm's time formats are taken, and a path with a quote is quoted.
    let quoted = dir.path().join("it's.toml");
    std::fs::write(
        &quoted,
        format!("{base}[slurm]\ntime = \"2-12:30\"\npartition = \"gpu,cpu\"\n"),
    )
    .unwrap();
    let o = neuromotor(&["sweep", quoted.to_str().unwrap(), "--emit", "slurm"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let q = dir.path().join("quoted.sh");
    std::fs::write(&q, stdout(&o)).unwrap();
    assert!(Command::new("bash").arg("-n").arg(&q).status().unwrap().success());
    assert!(stdout(&o).contains("it'\\''s.toml"), "{}", stdout(&o));
    let path = dir.path().join("job.sh");
    std::fs::write(&path, &script).unwrap();
    let check = Command::new("bash").arg("-n").arg(&path).status().unwrap();
    assert!(check.success());
    let run = Command::new("bash")
        .arg(&path)
        .current_dir(dir.path())
        .env("SLURM_ARRAY_TASK_ID", "0")
        .env("NEUROMOTOR", env!("CARGO_BIN_EXE_neuromotor"))
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(dir.path().join("fresh").join("cells").join("0").join("done.json").exists());
    assert!(!dir.path().join("fresh").join("cells").join("1").exists());
    let o = neuromotor(&["sweep", cfg2.to_str().unwrap(), "--gather"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let cells = std::fs::read_to_string(dir.path().join("fresh").join("cells.csv")).unwrap();
    assert_eq!(cells, "cell,seed,done\n0,3,true\n1,4,false\n2,5,false\n");
}

#[test]
fn a_fit_sweep_crosses_options_with_seeds() {
    let dir = tempfile::tempdir().unwrap();
    let log = tsuji_log(dir.path(), false);
    let cfg = dir.path().join("fit.toml");
    std::fs::write(
        &cfg,
        format!(
            "command = \"fit\"\nseeds = [1]\nout = \"out\"\n[options]\ndata = \"{}\"\nmethod = [\"linear\", \"known-functions\"]\nsplit = \"trajectory-column:traj\"\n",
            log.display()
        ),
    )
    .unwrap();
    let o = neuromotor(&["sweep", cfg.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = std::fs::read_to_string(dir.path().join("out").join("tables").join("comparison.csv"))
        .unwrap();
    let head = t.lines().next().unwrap();
    assert!(head.starts_with("cell,seed,data,method,split,"), "{head}");
    assert!(t.lines().any(|l| l.starts_with("0,1,") && l.contains(",linear,")), "{t}");
    assert!(t.lines().any(|l| l.starts_with("1,1,") && l.contains(",known-functions,")), "{t}");
}

#[test]
fn bad_sweep_files_are_refused_naming_the_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("command = \"reproduce\"\nseeds = [1]\nout = \"o\"\n", "needs `experiment`"),
        (
            "command = \"reproduce\"\nexperiment = \"nope\"\nseeds = [1]\nout = \"o\"\n",
            "no experiment named 'nope'",
        ),
        ("command = \"fit\"\nseeds = [1]\nout = \"o\"\n", "options.data"),
        ("command = \"fit\"\nseeds = []\nout = \"o\"\n[options]\ndata = \"x\"\n", "seeds"),
        (
            "command = \"fit\"\nseeds = [1]\nout = \"o\"\n[options]\ndata = \"x\"\nmethod = []\n",
            "options.method",
        ),
        ("command = \"fit\"\nseeds = [1]\nout = \"o\"\ncolour = 3\n", "unknown field `colour`"),
        ("command = \"fly\"\nseeds = [1]\nout = \"o\"\n", "unknown variant `fly`"),
    ];
    for (k, (text, want)) in cases.iter().enumerate() {
        let p = dir.path().join(format!("bad{k}.toml"));
        std::fs::write(&p, text).unwrap();
        let o = neuromotor(&["sweep", p.to_str().unwrap()]);
        assert!(!o.status.success());
        let e = stderr(&o);
        assert!(e.contains(&format!("bad{k}.toml")) && e.contains(want), "{want}: {e}");
    }
}

/// `name,value,model` rows of a parameters file, by name.
fn parameters(path: &Path) -> Vec<(String, f64, f64)> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].trim_matches('"').to_string(), f[1].parse().unwrap(), f[2].parse().unwrap())
        })
        .collect()
}

#[test]
fn fit_writes_the_identified_parameters_into_a_copy_of_the_urdf_and_refitting_it_agrees() {
    let dir = tmpdir("write-urdf");
    let log = tsuji_log(&dir, true);
    // The URDF of the model with wrong friction: what the fit corrects.
    let mut m = models::tsuji_ito();
    let truth: Vec<(f64, f64)> =
        m.chain.joints().iter().map(|j| (j.friction.viscous, j.friction.coulomb)).collect();
    let mut joints = m.chain.joints().to_vec();
    for j in &mut joints {
        j.friction.viscous *= 0.5;
        j.friction.coulomb *= 2.0;
    }
    m.chain = neuromotor_robot::Chain::new(
        m.chain.name(),
        m.chain.base_name(),
        joints,
        m.chain.links().to_vec(),
    )
    .unwrap()
    .with_tool(*m.chain.tool())
    .unwrap();
    let a = dir.join("a.urdf");
    std::fs::write(
        &a,
        neuromotor_robot::to_urdf(&m.chain).replace("<robot", "<!-- keep me -->\n<robot"),
    )
    .unwrap();
    let b = dir.join("b.urdf");
    let fit = |urdf: &Path, out: &str, write: Option<&Path>| {
        let mut args = vec![
            "fit".to_string(),
            "--data".into(),
            log.display().to_string(),
            "--urdf".into(),
            urdf.display().to_string(),
            "--method".into(),
            "rigid-body".into(),
            "--tying".into(),
            "physical".into(),
            "--split".into(),
            "trajectory-column:traj".into(),
            "--out".into(),
            dir.join(out).display().to_string(),
        ];
        if let Some(w) = write {
            args.extend(["--write-urdf".into(), w.display().to_string()]);
        }
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        neuromotor(&refs)
    };
    let o = fit(&a, "m1.json", Some(&b));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("identified parameters written to"), "{}", stdout(&o));
    let copy = std::fs::read_to_string(&b).unwrap();
    assert!(copy.contains("<!-- keep me -->"), "the rest of the file is kept");
    let changes = std::fs::read_to_string(b.with_extension("changes.csv")).unwrap();
    assert!(
        changes.starts_with("name,quantity,old,new\n") && changes.contains("\"shoulder\",viscous,")
    );
    let first = parameters(&dir.join("m1.parameters.csv"));
    // The friction found is the log's, not the URDF's.
    for (j, (v, c)) in truth.iter().enumerate() {
        let name = &m.chain.joints()[j].name;
        let got = |what: &str| first.iter().find(|p| p.0 == format!("{name}.{what}")).unwrap().1;
        assert!((got("viscous") - v).abs() < 1e-6 && (got("coulomb") - c).abs() < 1e-6, "{name}");
    }
    // B holds the identified values: loaded, its standard parameters are them …
    let loaded = neuromotor_robot::load_urdf(&b).unwrap();
    let names = loaded.standard_parameter_names();
    for (n, v) in names.iter().zip(loaded.standard_parameters()) {
        let id = first.iter().find(|p| &p.0 == n).unwrap().1;
        assert!((v - id).abs() < 1e-9 * (1.0 + id.abs()), "{n}: {v} against {id}");
    }
    // … and refitting from B recovers the same parameters, which are now also B's own.
    let o = fit(&b, "m2.json", None);
    assert!(o.status.success(), "{}", stderr(&o));
    let second = parameters(&dir.join("m2.parameters.csv"));
    for ((n1, v1, _), (n2, v2, nominal)) in first.iter().zip(&second) {
        assert_eq!(n1, n2);
        assert!((v1 - v2).abs() < 1e-9 * (1.0 + v1.abs()), "{n1}: {v1} against {v2}");
        assert!((v1 - nominal).abs() < 1e-9 * (1.0 + v1.abs()), "{n1}: B's own {nominal}");
    }
    // Without a physical tying there are no standard parameters to write.
    let o = neuromotor(&[
        "fit",
        "--data",
        log.to_str().unwrap(),
        "--urdf",
        a.to_str().unwrap(),
        "--method",
        "rigid-body",
        "--write-urdf",
        dir.join("c.urdf").to_str().unwrap(),
        "--out",
        dir.join("m3.json").to_str().unwrap(),
    ]);
    assert!(
        !o.status.success() && stderr(&o).contains("--tying physical or consistent"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("c.urdf").exists());
    let o = neuromotor(&[
        "fit",
        "--data",
        log.to_str().unwrap(),
        "--write-urdf",
        "x.urdf",
        "--out",
        "m.json",
    ]);
    assert!(!o.status.success() && stderr(&o).contains("--urdf"), "{}", stderr(&o));
}

#[test]
fn learn_runs_feedback_error_learning_on_a_urdf_arm_and_writes_json() {
    let d = tmpdir("learn");
    let urdf = d.join("reach5.urdf");
    let o = neuromotor(&["models", "export", "reach5"]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(&urdf, &o.stdout).unwrap();
    let out = d.join("learn.json");
    let o = neuromotor(&[
        "learn",
        "--urdf",
        urdf.to_str().unwrap(),
        "--train",
        "20",
        "--test-moves",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("joint,pid_rms_rad,pid_nn_rms_rad"), "{}", stdout(&o));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["dof"], 5);
    assert_eq!(v["pid_rms"].as_array().unwrap().len(), 5);
    // Learning lowers the total tracking error (measured: 98 % lower MSE after 20 s).
    let mse =
        |k: &str| v[k].as_array().unwrap().iter().map(|x| x.as_f64().unwrap().powi(2)).sum::<f64>();
    assert!(mse("fel_rms") < 0.2 * mse("pid_rms"), "{} vs {}", mse("fel_rms"), mse("pid_rms"));
}

/// The generic gains hold a light arm whose first joint carries a fraction of what it drives
/// at home (the shipped Kinova: `M₀₀` a fifth of `M₀₁` there): sized at home alone they lost
/// the joint as soon as the arm unfolded (1.7 rad RMS on it over these four moves, 18.9 over
/// `learn`'s default fifteen); sized by the largest inertia
/// over the motion box every joint stays within 0.5 rad. And a gripper held with `--lock`
/// leaves the arm's joints, a lock of a joint the file lacks named.
#[test]
fn learn_holds_a_light_coupled_arm_under_pid_and_locks_a_gripper() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../robot/tests/data/urdf/");
    let kinova = format!("{dir}kinova.urdf");
    let o = neuromotor(&["learn", "--urdf", &kinova, "--train", "0", "--test-moves", "4"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = csv_after(&stdout(&o), "joint,pid_rms_rad,pid_nn_rms_rad,train_rms_rad");
    assert_eq!(rows.len(), 6, "{}", stdout(&o));
    for r in &rows {
        assert!(r[1] < 0.5, "joint {}: PID RMS {} rad\n{}", r[0], r[1], stdout(&o));
    }
    let panda = format!("{dir}panda.urdf");
    let lock = ["--lock", "panda_finger_joint1=0.02", "--lock", "panda_finger_joint2=0.02"];
    let mut args = vec!["learn", "--urdf", &panda, "--train", "0", "--test-moves", "1"];
    args.extend(lock);
    let o = neuromotor(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).starts_with("panda (7 joints)"), "{}", stdout(&o));
    let o = neuromotor(&["learn", "--urdf", &panda, "--train", "0", "--lock", "gripper=0"]);
    assert!(!o.status.success() && stderr(&o).contains("gripper"), "{}", stderr(&o));
}

/// The CSV rows after `header` in `out`: the joints' columns as numbers.
fn csv_after(out: &str, header: &str) -> Vec<Vec<f64>> {
    out.lines()
        .skip_while(|l| !l.starts_with(header))
        .skip(1)
        .take_while(|l| l.split(',').count() == header.split(',').count())
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

#[test]
fn learn_drives_the_arm_with_a_fitted_feedforward_and_adapts_one_that_learns_on_line() {
    let d = tmpdir("learn-ff");
    let urdf = export(&d, "tsuji-ito");
    let log = tsuji_log(&d, true);
    let fitted = |method: &str| {
        let model = d.join(format!("{method}.json"));
        let o = neuromotor(&[
            "fit",
            "--data",
            log.to_str().unwrap(),
            "--urdf",
            urdf.to_str().unwrap(),
            "--method",
            method,
            "--save",
            method,
            "--out",
            model.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(stderr(&o).contains(&format!("saved the {method} model (as --save asks")));
        model
    };
    let learn = |model: &Path, extra: &[&str]| {
        let mut args = vec![
            "learn",
            "--urdf",
            urdf.to_str().unwrap(),
            "--feedforward",
            model.to_str().unwrap(),
            "--train",
            "10",
            "--test-moves",
            "3",
        ];
        args.extend_from_slice(extra);
        neuromotor(&args)
    };
    // The arm's own rigid-body model (fitted on its log) as feedforward: below PID alone on
    // every joint before any on-line learning.
    let rigid = fitted("rigid-body");
    let o = learn(&rigid, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("feedforward: the rigid-body model"), "{out}");
    let header = "joint,pid_rms_rad,model_pid_rms_rad,model_pid_nn_rms_rad,train_rms_rad";
    let rows = csv_after(&out, header);
    assert_eq!(rows.len(), 2, "{out}");
    assert!(rows.iter().all(|r| r[2] < r[1]), "model + PID below PID: {out}");
    // It does not learn on-line: adapting it is refused, saying why.
    let o = learn(&rigid, &["--adapt-every", "5"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("does not learn on-line"), "{}", stderr(&o));
    // A random-feature model adapts in the networks' place.
    let features = fitted("features");
    let o = learn(&features, &["--adapt-every", "5"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let header = "joint,pid_rms_rad,model_pid_rms_rad,model_adapted_pid_rms_rad,train_rms_rad";
    let rows = csv_after(&out, header);
    assert_eq!(rows.len(), 2, "{out}");
    assert!(rows.iter().flat_map(|r| &r[1..]).all(|v| v.is_finite() && *v > 0.0), "{out}");
    // A model of other joints is refused, naming them.
    let other = d.join("other.json");
    let text = std::fs::read_to_string(&rigid).unwrap().replace("\"shoulder\"", "\"upper_arm\"");
    std::fs::write(&other, text).unwrap();
    let o = learn(&other, &[]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("the arm has no upper_arm"), "{}", stderr(&o));
}

#[test]
fn learn_refuses_an_unknown_plant_a_missing_file_and_bad_settings() {
    let o = neuromotor(&["learn", "--plant", "bullet"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("ours, mujoco"), "{}", stderr(&o));
    let o = neuromotor(&["learn", "--urdf", "/nonexistent/arm.urdf"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("/nonexistent/arm.urdf"), "{}", stderr(&o));
    let o = neuromotor(&["learn", "--rate", "5000", "--train", "1"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("rate_hz"), "{}", stderr(&o));
    if !cfg!(feature = "mujoco") {
        let o = neuromotor(&["learn", "--plant", "mujoco", "--train", "1"]);
        assert!(!o.status.success());
        assert!(stderr(&o).contains("--features mujoco"), "{}", stderr(&o));
    }
}

#[test]
fn the_kernel_can_be_chosen_and_a_misspelt_choice_is_an_error() {
    let run = |v: &str| {
        Command::new(env!("CARGO_BIN_EXE_neuromotor"))
            .args(["models"])
            .env("NEUROMOTOR_KERNEL", v)
            .output()
            .expect("binary runs")
    };
    let o = run("avx3");
    assert!(!o.status.success());
    assert!(stderr(&o).contains("NEUROMOTOR_KERNEL: expected `portable` or `avx2`, got \"avx3\""));
    assert!(stdout(&o).is_empty());
    for ok in ["portable", "avx2"] {
        assert!(run(ok).status.success(), "{ok}");
    }
    // A command that runs the kernel (feedback-error learning's fused networks) gives the
    // same numbers under either.
    let d = tmpdir("kernel");
    let urdf = export(&d, "reach5");
    let learn = |k: &str| {
        Command::new(env!("CARGO_BIN_EXE_neuromotor"))
            .args(["learn", "--urdf", urdf.to_str().unwrap(), "--train", "5", "--test-moves", "1"])
            .env("NEUROMOTOR_KERNEL", k)
            .output()
            .expect("binary runs")
    };
    let (p, a) = (learn("portable"), learn("avx2"));
    assert!(p.status.success() && a.status.success(), "{}", stderr(&p));
    let rows = |o: &Output| {
        stdout(o).lines().filter(|l| !l.contains("wall")).map(str::to_string).collect::<Vec<_>>()
    };
    assert_eq!(rows(&p), rows(&a));
}

/// `models codegen --crate` on a shipped real tree (Panda with its hand: two prismatic
/// fingers, one mimicking the other): the crate it writes compiles, and its own test — the
/// generated code against the kernels on random states — passes. Built offline against this
/// workspace's lock file, in a target directory of its own under `target/`.
#[test]
fn models_codegen_writes_a_crate_for_a_tree_that_compiles_and_checks_itself() {
    let dir = tmpdir("codegen-crate").join("panda-dynamics");
    let panda = concat!(env!("CARGO_MANIFEST_DIR"), "/../robot/tests/data/urdf/panda.urdf");
    let o = neuromotor(&["models", "codegen", "--urdf", panda, "--crate", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("'panda-dynamics'") && stderr(&o).contains("a tree"));
    for f in ["Cargo.toml", "chain.json", "src/lib.rs", "src/dynamics.rs"] {
        assert!(dir.join(f).is_file(), "{f} written");
    }
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    std::fs::copy(format!("{root}/Cargo.lock"), dir.join("Cargo.lock")).unwrap();
    let o = std::process::Command::new(env!("CARGO"))
        .args(["test", "--offline", "--quiet", "--manifest-path"])
        .arg(dir.join("Cargo.toml"))
        .env("CARGO_TARGET_DIR", format!("{root}/target/codegen-crate"))
        .output()
        .unwrap();
    let out = format!("{}{}", stdout(&o), stderr(&o));
    assert!(o.status.success(), "the generated crate's tests: {out}");
    assert!(out.contains("test result: ok. 1 passed"), "{out}");
    // A crate name that is not one is refused before anything is written.
    let bad = tmpdir("codegen-crate").join("bad");
    let o = neuromotor(&[
        "models",
        "codegen",
        "--urdf",
        panda,
        "--crate",
        bad.to_str().unwrap(),
        "--name",
        "9 lives",
    ]);
    assert!(!o.status.success() && stderr(&o).contains("'9 lives'"), "{}", stderr(&o));
    assert!(!bad.exists());
}

#[test]
fn models_codegen_writes_the_shipped_modules_and_a_urdf_arms_own() {
    let dir = tmpdir("codegen");
    // A built-in arm's module is the one the robot crate ships.
    let o = neuromotor(&["models", "codegen", "sm2", "--built-in"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o) == include_str!("../../robot/src/generated/sm2.rs"), "shipped sm2 module");
    assert!(stderr(&o).contains("'sm2' already runs generated code"), "{}", stderr(&o));
    // A real arm's URDF, cut at its hand: a module naming the crate, written atomically.
    let panda = concat!(env!("CARGO_MANIFEST_DIR"), "/../robot/tests/data/urdf/panda.urdf");
    let out = dir.join("panda.rs");
    let o = neuromotor(&[
        "models",
        "codegen",
        "--urdf",
        panda,
        "--tip",
        "panda_hand",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("runs no generated code yet"), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("use neuromotor_robot::codegen::Generated;"));
    assert!(text.contains("fn crba(sc: &[f64], m: &mut [f64])") && text.contains("m[48] = "));
    // The module written for the shipped xArm 7 (its real, non-right angles) is the one the
    // robot crate's tests compile and check against the kernels: what a user's build gets.
    let xarm = concat!(env!("CARGO_MANIFEST_DIR"), "/../robot/tests/data/urdf/xarm7.urdf");
    let o = neuromotor(&["models", "codegen", "--urdf", xarm]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o) == include_str!("../../robot/tests/data/generated/xarm7.rs"),
        "crates/robot/tests/data/generated/xarm7.rs is stale: write it again with `neuromotor \
         models codegen --urdf crates/robot/tests/data/urdf/xarm7.urdf --out …`"
    );
    // Down to a finger, the chain has a prismatic joint: generated too (its slot holds the
    // displacement).
    let finger = dir.join("finger.rs");
    let o = neuromotor(&[
        "models",
        "codegen",
        "--urdf",
        panda,
        "--tip",
        "panda_leftfinger",
        "--out",
        finger.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read_to_string(&finger).unwrap().contains("qdd[7]"));
    // A name or a URDF, not both.
    let o = neuromotor(&["models", "codegen", "sm2", "--urdf", panda]);
    assert!(!o.status.success());
}
