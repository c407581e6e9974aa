//! `neuromotor reproduce`: run experiments, write the report.

use std::path::Path;

use neuromotor_experiments::{Context, Entry, EXPERIMENTS};

use crate::args::ReproduceArgs;
use crate::progress::Bars;
use crate::render;
use crate::values::ExperimentArg;

pub(crate) fn run(a: ReproduceArgs) -> anyhow::Result<()> {
    if a.list {
        for e in EXPERIMENTS {
            println!("{:<16} {}", e.name, e.title);
        }
        return Ok(());
    }
    let entries: Vec<&Entry> =
        if a.names.is_empty() || a.names.iter().any(|n| matches!(n, ExperimentArg::All)) {
            EXPERIMENTS.iter().collect()
        } else {
            a.names
                .iter()
                .filter_map(|n| if let ExperimentArg::One(e) = n { Some(*e) } else { None })
                .collect()
        };
    let bars = Bars::new(a.quiet);
    for e in entries {
        let start = std::time::Instant::now();
        let outcome = (e.run)(&Context { data_dirs: &a.data_dirs, ..Context::new(&bars, a.seed) });
        bars.finish();
        let outcome = outcome.map_err(|err| anyhow::anyhow!("experiment '{}': {err}", e.name))?;
        render::write_experiment(&a.out, &outcome)?;
        if !a.quiet {
            print!("{}", render::text::report(&outcome.report));
        }
        eprintln!(
            "{}: done in {:.1} s, written to {}",
            e.name,
            start.elapsed().as_secs_f64(),
            a.out.join(e.name).display()
        );
    }
    render::write_index(&a.out)?;
    eprintln!("report: {}", Path::new(&a.out).join("index.html").display());
    Ok(())
}
