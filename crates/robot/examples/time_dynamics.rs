//! Times RNEA, ABA and CRBA of a URDF arm over a CSV of states (header row, then q, q̇, q̈ per
//! row), per call, minimum over repetitions: the protocol of `bench/pinocchio/pin_bench.cpp`,
//! so the two print comparable JSON — on the chain as loaded (generated code when its
//! constants are a built-in arm's) and on the kernels specialised at load time; and the
//! batched RNEA (every state in one call), per state. Also prints our results on the first state.
//!
//! `cargo run --release -p neuromotor-robot --example time_dynamics -- ARM.urdf STATES.csv REPS`
//! (`ARM.urdf --names`: the joints in the order of the states' columns)

use std::hint::black_box;
use std::time::Instant;

use neuromotor_robot::nalgebra::{DMatrix, Vector3};
use neuromotor_robot::{aba, load_urdf, mass_matrix, rnea, rnea_batch, Chain, Workspace};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    run(Ok)
}

/// What a failure of the timing program is.
type Error = Box<dyn std::error::Error>;

/// The timing on the URDF of the command line, loaded at run time, then given to `attach`
/// (`Ok` here; `bench/pinocchio/run.sh` builds this file with a crate of code generated for
/// the arm, whose `attach` it passes).
pub fn run(attach: impl Fn(Chain) -> Result<Chain, Error>) -> Result<(), Error> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() == 3 && args[2] == "--names" {
        // The joints in the chain's order (the states' columns), one a line.
        for j in load_urdf(&args[1])?.joints() {
            println!("{}", j.name);
        }
        return Ok(());
    }
    if args.len() < 4 {
        return Err("usage: time_dynamics ARM.urdf (STATES.csv REPS | --names)".into());
    }
    let chain = attach(load_urdf(&args[1])?)?;
    let n = chain.dof();
    let text = std::fs::read_to_string(&args[2])?;
    let mut states = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let row: Vec<f64> = line.split(',').map(|c| c.trim().parse()).collect::<Result<_, _>>()?;
        if row.len() != 3 * n {
            return Err(format!("{}:{}: expected {} columns", args[2], i + 1, 3 * n).into());
        }
        states.push(row);
    }
    let reps: usize = args[3].parse()?;
    let g = Vector3::new(0.0, 0.0, -9.81);
    let mut ws = Workspace::new(&chain);
    let mut out = vec![0.0; n];
    let mut m = DMatrix::zeros(n, n);
    let mut sink = 0.0;
    let mut time = |f: &mut dyn FnMut(&[f64]) -> f64| {
        let mut best = f64::INFINITY;
        for _ in 0..reps {
            let t0 = Instant::now();
            for s in &states {
                sink += f(black_box(s));
            }
            best = best.min(t0.elapsed().as_secs_f64() * 1e9 / states.len() as f64);
        }
        best
    };
    // The chain as loaded (the built-in arms' constants run their generated code), then the
    // same chain on the kernels specialised at load time (what any other URDF runs).
    let plain = chain.clone().without_generated();
    let mut times = [[0.0; 3]; 2];
    for (t, c) in times.iter_mut().zip([&chain, &plain]) {
        t[0] = time(&mut |s| {
            rnea(c, &mut ws, &s[..n], &s[n..2 * n], &s[2 * n..], &g, &mut out).unwrap();
            out[0]
        });
        t[1] = time(&mut |s| {
            aba(c, &mut ws, &s[..n], &s[n..2 * n], &s[2 * n..], &g, &mut out).unwrap();
            out[0]
        });
        t[2] = time(&mut |s| {
            mass_matrix(c, &mut ws, &s[..n], &mut m).unwrap();
            m[(0, n - 1)]
        });
    }
    let [[t_rnea, t_aba, t_crba], [s_rnea, s_aba, s_crba]] = times;
    // The batched call: the states as three row-major N × n arrays, one call per repetition.
    let column = |part: usize| -> Vec<f64> {
        states.iter().flat_map(|s| s[part * n..(part + 1) * n].to_vec()).collect()
    };
    let (bq, bqd, bqdd) = (column(0), column(1), column(2));
    let mut btau = vec![0.0; bq.len()];
    let mut t_batch = f64::INFINITY;
    for _ in 0..reps {
        let t0 = Instant::now();
        rnea_batch(&chain, &mut ws, black_box(&bq), &bqd, &bqdd, &g, &mut btau)?;
        t_batch = t_batch.min(t0.elapsed().as_secs_f64() * 1e9 / states.len() as f64);
        sink += btau[0];
    }
    println!(
        "{{\"lib\":\"neuromotor\",\"dof\":{n},\"specialised\":{},\"states\":{},\"generated\":{},\"rnea_ns\":{t_rnea:.2},\"aba_ns\":{t_aba:.2},\"crba_ns\":{t_crba:.2},\"specialised_rnea_ns\":{s_rnea:.2},\"specialised_aba_ns\":{s_aba:.2},\"specialised_crba_ns\":{s_crba:.2},\"rnea_batch_ns\":{t_batch:.2},\"sink\":{sink}}}",
        chain.is_specialised(),
        states.len(),
        chain.generated().is_some()
    );
    let s = &states[0];
    let fmt = |v: &[f64]| v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(",");
    let mut tau = vec![0.0; n];
    let mut qdd = vec![0.0; n];
    rnea(&chain, &mut ws, &s[..n], &s[n..2 * n], &s[2 * n..], &g, &mut tau)?;
    aba(&chain, &mut ws, &s[..n], &s[n..2 * n], &s[2 * n..], &g, &mut qdd)?;
    mass_matrix(&chain, &mut ws, &s[..n], &mut m)?;
    let mass: Vec<f64> = m.transpose().iter().copied().collect();
    println!(
        "{{\"check\":\"neuromotor\",\"rnea\":[{}],\"aba\":[{}],\"mass\":[{}]}}",
        fmt(&tau),
        fmt(&qdd),
        fmt(&mass)
    );
    Ok(())
}
