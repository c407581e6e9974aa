//! Times full-batch training of the inverse-dynamics MLP (`neuromotor fit --method mlp`: 3 dof
//! standardised inputs → 32 → 32 tanh → outputs, biases, Adam at 0.003, float64) on every row of
//! a log, the protocol of `bench/pytorch/batch_fit.py`: time per iteration (minimum over
//! repetitions), and the normalised training error after the iterations. Prints JSON.
//!
//! `cargo run --release -p neuromotor-invdyn --example time_fit -- [LOG.csv] [ITERATIONS] [REPS]`

use std::path::PathBuf;
use std::time::Instant;

use neuromotor_invdyn::log::{read_csv, ReadOptions};
use neuromotor_invdyn::*;
use neuromotor_nn::Activation;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = PathBuf::from(args.first().map_or("data/delan-character-2link.csv", |s| s));
    let iterations: usize = args.get(1).map_or(Ok(300), |s| s.parse())?;
    let reps: usize = args.get(2).map_or(Ok(3), |s| s.parse())?;
    let data = read_csv(&path, &ReadOptions::default())?.samples;
    let residual = ResidualSpec { hidden: vec![32, 32], activation: Activation::Tanh };
    let spec = TrainSpec {
        optimizer: OptimizerKind::Adam { lr: 3e-3 },
        iterations,
        stopping: Stopping::Iterations,
        train_known: true,
        seed: 1,
    };
    let mut best = f64::INFINITY;
    let mut last = f64::NAN;
    for _ in 0..reps {
        let t = Instant::now();
        let m = Preorganized::fit(None, Some(&residual), &data, None, &spec)?;
        best = best.min(t.elapsed().as_secs_f64() * 1e9 / iterations as f64);
        let p = m.predict(&data.x)?;
        last = nmse(&data.y, &p, data.outputs).iter().sum::<f64>() / data.outputs as f64;
    }
    println!(
        "{{\"lib\":\"neuromotor\",\"rows\":{},\"iterations\":{iterations},\"iteration_ns\":{best:.0},\"train_nmse\":{last:.6e}}}",
        data.len()
    );
    Ok(())
}
