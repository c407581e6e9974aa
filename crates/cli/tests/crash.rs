//! Crash safety: the `neuromotor` binary, killed with SIGKILL at many points while it writes a
//! model set (`fit`), a map (`som motion-map`) and a report (`reproduce`), always leaves each
//! file either as it was or as the finished run writes it — never torn — and the staging
//! files a killed run leaves are removed by the next write into the folder.
#![cfg(unix)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("neuromotor-crash-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every file under `dir` (relative path → bytes).
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, d: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.insert(p.strip_prefix(root).unwrap().to_path_buf(), std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

fn copy(from: &BTreeMap<PathBuf, Vec<u8>>, to: &Path) {
    let _ = std::fs::remove_dir_all(to);
    for (rel, bytes) in from {
        let p = to.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, bytes).unwrap();
    }
}

fn run(args: &[String]) -> Duration {
    let t = Instant::now();
    let o = Command::new(env!("CARGO_BIN_EXE_neuromotor")).args(args).output().unwrap();
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    t.elapsed()
}

/// `old(dir)` and `new(dir)` give the argument lists of a writer into `dir` (a different
/// result each); kills `new` at `kills` points spread over the last part of its run, where it
/// writes, and checks every file after each kill.
fn kill_while_writing(
    name: &str,
    old: impl Fn(&Path) -> Vec<String>,
    new: impl Fn(&Path) -> Vec<String>,
    kills: usize,
) {
    let base = tmpdir(name);
    let (a, b, work) = (base.join("old"), base.join("new"), base.join("work"));
    run(&old(&a));
    let took = run(&new(&b));
    let (old_files, new_files) = (snapshot(&a), snapshot(&b));
    assert!(!old_files.is_empty() && old_files != new_files, "{name}: the two runs differ");
    let (mut torn, mut finished, mut untouched, mut staged) = (0, 0, 0, 0);
    for k in 0..kills {
        copy(&old_files, &work);
        // Points from 20 % to 105 % of the finished run's time (it writes at the end).
        let at = took.mul_f64(0.2 + 0.85 * k as f64 / kills as f64);
        let mut child = Command::new(env!("CARGO_BIN_EXE_neuromotor"))
            .args(new(&work))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(at);
        let _ = child.kill(); // SIGKILL
        let _ = child.wait();
        let now = snapshot(&work);
        for (rel, bytes) in &now {
            let is_stage = rel.to_string_lossy().ends_with(".neuromotor-tmp");
            if is_stage {
                continue;
            }
            let was = old_files.get(rel).is_some_and(|o| whole(o, bytes));
            let is = new_files.get(rel).is_some_and(|n| whole(n, bytes));
            if !was && !is {
                torn += 1;
                eprintln!(
                    "{name}: kill {k}: {} is neither the old file nor the new",
                    rel.display()
                );
            }
        }
        let stage = |r: &PathBuf| r.to_string_lossy().ends_with(".neuromotor-tmp");
        staged += usize::from(now.keys().any(stage));
        let targets: BTreeMap<_, _> = now.iter().filter(|(r, _)| !stage(r)).collect();
        if targets.len() == new_files.len()
            && targets.iter().all(|(r, v)| new_files.get(*r).is_some_and(|n| whole(n, v)))
        {
            finished += 1;
        } else if targets.len() == old_files.len()
            && targets.iter().all(|(r, v)| old_files.get(*r) == Some(*v))
        {
            untouched += 1;
        }
    }
    assert_eq!(torn, 0, "{name}: torn files");
    eprintln!(
        "{name}: {kills} kills: {untouched} left the old files, {finished} the new, {} a mix of \
         whole old and new files; {staged} left a staging file",
        kills - untouched - finished
    );
    // The next complete write into the folder leaves exactly the new files: no staging file of
    // a killed run survives it.
    run(&new(&work));
    let after = snapshot(&work);
    let extra: Vec<_> = after.keys().filter(|k| !new_files.contains_key(*k)).collect();
    assert!(extra.iter().all(|k| old_files.contains_key(*k)), "{name}: left behind {extra:?}");
    assert!(
        new_files.iter().all(|(k, v)| after.get(k).is_some_and(|a| whole(v, a))),
        "{name}: the rerun's files"
    );
    let _ = std::fs::remove_dir_all(&base);
}

/// `got` is the file `want` is, whole: the same bytes, or — for files that hold timings (a
/// comparison table's fit seconds) — the same header line and number of lines, ending in a
/// newline. A torn file is cut short: it has fewer lines or no final newline.
fn whole(want: &[u8], got: &[u8]) -> bool {
    if want == got {
        return true;
    }
    let lines = |b: &[u8]| b.split(|&c| c == b'\n').count();
    let first = |b: &[u8]| b.split(|&c| c == b'\n').next().map(<[u8]>::to_vec);
    got.ends_with(b"\n") && lines(want) == lines(got) && first(want) == first(got)
}

fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

#[test]
fn a_killed_fit_leaves_the_old_model_or_the_new() {
    let base = tmpdir("fit-log");
    let log = base.join("log.csv");
    let mut text = String::from("q1,q2,qd1,qd2,qdd1,qdd2,tau1,tau2\n");
    for r in 0..400 {
        let t = r as f64 * 0.01;
        let (a, b) = (t.sin(), (0.7 * t).cos());
        text.push_str(&format!(
            "{a},{b},{},{},{},{},{},{}\n",
            t.cos(),
            -0.7 * (0.7 * t).sin(),
            -a,
            -0.49 * b,
            2.0 * a + b * b,
            0.3 * a - b
        ));
    }
    std::fs::write(&log, text).unwrap();
    let l = log.to_str().unwrap().to_string();
    let fit = |method: &'static str| {
        let l = l.clone();
        move |d: &Path| {
            let mut v = s(&["fit", "--data"]);
            v.extend([l.clone(), "--method".into(), method.into(), "--out".into()]);
            v.push(d.join("model.json").to_str().unwrap().into());
            v
        }
    };
    kill_while_writing("fit", fit("mean"), fit("linear,features"), 16);
}

#[test]
fn a_killed_map_training_leaves_the_old_map_or_the_new() {
    let map = |seed: &'static str| {
        move |d: &Path| {
            let mut v = s(&[
                "som",
                "motion-map",
                "--size",
                "8x8",
                "--trials",
                "3000",
                "--seed",
                seed,
                "--out",
            ]);
            v.push(d.join("map.json").to_str().unwrap().into());
            v
        }
    };
    kill_while_writing("map", map("1"), map("2"), 16);
}

#[test]
fn a_killed_report_leaves_each_file_old_or_new() {
    let rep = |seed: &'static str| {
        move |d: &Path| {
            let mut v = s(&["reproduce", "dynamics", "--quiet", "--seed", seed, "--out"]);
            v.push(d.to_str().unwrap().into());
            v
        }
    };
    kill_while_writing("report", rep("1"), rep("2"), 10);
}
