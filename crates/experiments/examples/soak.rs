//! Soak: on-line feedback-error learning (Experiment I on the SM²-like arm, stochastic
//! training trajectories) for HOURS of simulated time (default 10), probed every 10 simulated
//! minutes on the fixed test sequence. Prints one line per probe and a summary: any non-finite
//! torque or state, the resident memory from the first probe to the last, and the test MSE's
//! drift (mean over the first and the last hour).
//!
//!     cargo run --release -p neuromotor-experiments --example soak -- [HOURS] [OUT.csv]
use neuromotor_experiments::newton_xu::{soak, Sm2Setup};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let hours: f64 = std::env::args().nth(1).map_or(Ok(10.0), |h| h.parse())?;
    let out = std::env::args().nth(2);
    let wall = std::time::Instant::now();
    let probes = soak::soak(&Sm2Setup::default(), 1, hours, 600.0, |p| {
        eprintln!(
            "t {:>7.0} s  test MSE {:.3e} {:.3e} {:.3e}  RSS {:.1} MiB{}",
            p.t,
            p.mse[0],
            p.mse[1],
            p.mse[2],
            p.rss as f64 / 1048576.0,
            if p.finite { "" } else { "  NON-FINITE" }
        )
    })?;
    if let Some(path) = out {
        let mut csv = String::from("t,mse0,mse1,mse2,rss,finite,diverged\n");
        for p in &probes {
            csv.push_str(&format!(
                "{},{},{},{},{},{},{}\n",
                p.t, p.mse[0], p.mse[1], p.mse[2], p.rss, p.finite, p.diverged
            ));
        }
        std::fs::write(path, csv)?;
    }
    let total = |p: &soak::Probe| p.mse.iter().sum::<f64>();
    let per_hour = (3600.0 / 600.0) as usize;
    let mean = |ps: &[soak::Probe]| ps.iter().map(total).sum::<f64>() / ps.len().max(1) as f64;
    let (first, last) =
        (&probes[..per_hour.min(probes.len())], &probes[probes.len().saturating_sub(per_hour)..]);
    let rss: Vec<u64> = probes.iter().map(|p| p.rss).collect();
    println!("simulated {hours} h in {:.0} s of wall time", wall.elapsed().as_secs_f64());
    println!(
        "non-finite torque or state: {}",
        if probes.iter().all(|p| p.finite) { "none" } else { "YES" }
    );
    println!(
        "divergence guard tripped: {}",
        if probes.iter().any(|p| p.diverged) { "yes" } else { "no" }
    );
    println!(
        "resident memory: first probe {:.2} MiB, last {:.2} MiB, largest {:.2} MiB",
        rss[0] as f64 / 1048576.0,
        rss[rss.len() - 1] as f64 / 1048576.0,
        *rss.iter().max().unwrap_or(&0) as f64 / 1048576.0
    );
    println!(
        "test MSE (sum over joints): first hour mean {:.4e}, last hour mean {:.4e} ({:+.1} %)",
        mean(first),
        mean(last),
        100.0 * (mean(last) / mean(first) - 1.0)
    );
    Ok(())
}
