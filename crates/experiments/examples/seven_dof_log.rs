//! Writes the simulated 7-joint arm's log (the inverse-dynamics experiment's third data set)
//! as a CSV that `neuromotor fit` reads: `q1…q7, qd1…, qdd1…, tau1…`.
//!
//! `cargo run --release -p neuromotor-experiments --example seven_dof_log -- OUT.csv [SEED]
//! [ROWS]`: 3,000 rows by default (the experiment's log); with `ROWS` the drift spans them all
//! (44,000 is SARCOS's training size).

use std::fmt::Write as _;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = args.next().ok_or("usage: seven_dof_log OUT.csv [SEED] [ROWS]")?;
    let seed: u64 = args.next().map_or(Ok(1), |s| s.parse())?;
    let s = match args.next() {
        None => neuromotor_experiments::inverse_dynamics::seven_dof_log(seed * 7 + 3)?,
        Some(rows) => neuromotor_experiments::inverse_dynamics::seven_dof_log_rows(
            seed * 7 + 3,
            rows.parse()?,
        )?,
    };
    let n = s.dof;
    let mut text = String::new();
    let names: Vec<String> = ["q", "qd", "qdd", "tau"]
        .iter()
        .flat_map(|r| (1..=n).map(move |j| format!("{r}{j}")))
        .collect();
    writeln!(text, "{}", names.join(","))?;
    for r in 0..s.len() {
        let row: Vec<String> =
            s.row(r).iter().chain(s.target(r)).map(|v| format!("{v:?}")).collect();
        writeln!(text, "{}", row.join(","))?;
    }
    std::fs::write(&out, text)?;
    eprintln!("wrote {} rows to {out}", s.len());
    Ok(())
}
