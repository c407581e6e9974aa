//! The neuromotor side of `bench/som/run.sh`: writes the shared data and initial weights,
//! trains on them with the peers' schedules, and prints JSON with the time.
//!
//! ```text
//! cargo run --release -p neuromotor-som --example peer_bench -- online DIR   # 20×20, 60,000 updates
//! cargo run --release -p neuromotor-som --example peer_bench -- batch DIR    # 50×50, 10 epochs
//! ```
//! One thread (rayon's pool is built with one), so wall time is CPU time.

use std::io::Write;
use std::time::Instant;

use neuromotor_robot::models;
use neuromotor_som::motion::MotionSampler;
use neuromotor_som::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn write_csv(path: &std::path::Path, rows: &[f64], dim: usize) {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).expect("writable"));
    for r in rows.chunks(dim) {
        writeln!(f, "{}", r.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(","))
            .expect("writable");
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map(String::as_str).unwrap_or("online").to_string();
    let dir =
        std::path::PathBuf::from(args.get(2).map(String::as_str).unwrap_or("bench/som/build"));
    std::fs::create_dir_all(&dir).expect("writable");
    rayon::ThreadPoolBuilder::new().num_threads(1).build_global().expect("one pool");
    let arm = models::sayers();
    let mut sampler = MotionSampler::new(&arm.chain).expect("2-link arm");
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let n = 60_000;
    let data: Vec<f64> = (0..n).flat_map(|_| sampler.sample(&mut rng)).collect();
    let side = if mode == "batch" { 50 } else { 20 };
    let lattice = Lattice::grid(side, side).expect("valid");
    let init: Vec<f64> = (0..side * side * 4).map(|_| rng.random_range(-0.1..0.1)).collect();
    write_csv(&dir.join("data.csv"), &data, 4);
    write_csv(&dir.join(format!("init_{mode}.csv")), &init, 4);
    let mut som = Som::new(lattice, 4, &Init::Given(init), None, 0).expect("valid");
    let reps = if mode == "batch" { 3 } else { 5 };
    let mut best = f64::INFINITY;
    let start = som.clone();
    for _ in 0..reps {
        som = start.clone();
        let t = Instant::now();
        if mode == "batch" {
            // somoclu's schedule: radius 25 → 1 linear, Gaussian σ = 0.5 · radius.
            let nb = Neighbourhood {
                shape: Shape::Gaussian,
                size: Schedule::Linear { from: 12.5, to: 0.5 },
            };
            som.train_batch(&data, 10, &nb).expect("valid");
        } else {
            // MiniSom's defaults: asymptotic decay of gain 0.5 and Gaussian σ 3, samples in order.
            let sched = TrainSchedule {
                gain: Schedule::InverseTime { from: 0.5 },
                neighbourhood: Neighbourhood {
                    shape: Shape::Gaussian,
                    size: Schedule::InverseTime { from: 3.0 },
                },
            };
            som.train(&data, n, &sched, Order::Cyclic).expect("valid");
        }
        best = best.min(t.elapsed().as_secs_f64());
    }
    write_csv(&dir.join(format!("ours_{mode}.csv")), som.weights(), 4);
    println!("{{\"lib\":\"neuromotor\",\"mode\":\"{mode}\",\"seconds\":{best:.6}}}");
}
