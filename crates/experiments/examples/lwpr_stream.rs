//! LWPR on the iCub stream, the protocol of incremental learning: fitted on the training file
//! (its last 30 % choosing the metric and the passes), then over the test file each row
//! predicted, then learned from. Prints the nMSE per output of those predictions, beside the
//! same protocol's `features-online` figures in the inverse-dynamics report, and the mean time
//! of an update and of a prediction.
//!
//! `cargo run --release -p neuromotor-experiments --example lwpr_stream -- DIR` (`DIR` holding
//! `icubdyn_train.dat` and `icubdyn_test.dat`, e.g. `../shared/data/icub-arm-dynamics`).

use std::time::Instant;

use neuromotor_experiments::inverse_dynamics::read_icub;
use neuromotor_invdyn::{Lwpr, LwprSpec};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::path::PathBuf::from(
        std::env::args().nth(1).ok_or("usage: lwpr_stream DIR (the iCub files' folder)")?,
    );
    let train = read_icub(&dir.join("icubdyn_train.dat"))?;
    let test = read_icub(&dir.join("icubdyn_test.dat"))?;
    let cut = train.len() * 7 / 10;
    let rows = |a: usize, b: usize| train.select(&(a..b).collect::<Vec<_>>());
    let t0 = Instant::now();
    let (mut m, passes) =
        Lwpr::fit(LwprSpec::default(), &rows(0, cut), Some(&rows(cut, train.len())))?;
    let fit_s = t0.elapsed().as_secs_f64();
    // The validation rows are training rows too: learned once before the stream.
    m.reserve();
    let mut s = m.scratch();
    for r in cut..train.len() {
        m.update_row(train.row(r), train.target(r), &mut s);
    }
    let no = test.outputs;
    let mut pred = vec![0.0; test.len() * no];
    let (mut t_pred, mut t_upd) = (0.0, 0.0);
    for r in 0..test.len() {
        let t = Instant::now();
        m.predict_row(test.row(r), &mut s, &mut pred[r * no..(r + 1) * no]);
        t_pred += t.elapsed().as_secs_f64();
        let t = Instant::now();
        m.update_row(test.row(r), test.target(r), &mut s);
        t_upd += t.elapsed().as_secs_f64();
    }
    let nmse = neuromotor_invdyn::nmse(&test.y, &pred, no);
    let n = test.len() as f64;
    println!(
        "lwpr on the iCub stream: fit {fit_s:.1} s ({} passes, {} fields at the end)",
        passes.len(),
        m.fields()
    );
    println!(
        "nMSE per output {} (mean {:.4}, worst {:.4})",
        nmse.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>().join(" "),
        nmse.iter().sum::<f64>() / no as f64,
        nmse.iter().copied().fold(0.0, f64::max)
    );
    println!(
        "update {:.2} µs, prediction {:.2} µs (mean over {} rows)",
        1e6 * t_upd / n,
        1e6 * t_pred / n,
        test.len()
    );
    Ok(())
}
