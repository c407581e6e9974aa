//! `neuromotor reproduce`: run experiments, write the report.

use std::path::Path;
use std::time::Instant;

use indicatif::MultiProgress;
use neuromotor_experiments::{Context, Entry, EXPERIMENTS};
use rayon::prelude::*;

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
    let multi = MultiProgress::new();
    // Each experiment is seeded on its own and its numbers do not depend on the threads
    // (`same_seed_same_results`), so independent experiments share the pool: a thread that
    // waits inside one experiment's parallel part works on another's.
    let one = |e: &Entry| -> anyhow::Result<String> {
        let start = Instant::now();
        let bars = Bars::new(&multi, a.quiet);
        let outcome = (e.run)(&Context { data_dirs: &a.data_dirs, ..Context::new(&bars, a.seed) });
        bars.finish();
        let outcome = outcome.map_err(|err| anyhow::anyhow!("experiment '{}': {err}", e.name))?;
        render::write_experiment(&a.out, &outcome)?;
        let line = format!(
            "{}: done in {:.1} s, written to {}",
            e.name,
            start.elapsed().as_secs_f64(),
            a.out.join(e.name).display()
        );
        multi.suspend(|| eprintln!("{line}"));
        Ok(render::text::report(&outcome.report))
    };
    let texts: Vec<anyhow::Result<String>> = if a.sequential {
        entries.iter().map(|e| one(e)).collect()
    } else {
        entries.par_iter().with_max_len(1).map(|e| one(e)).collect()
    };
    // Reports to stdout in report order, whatever order the runs ended in.
    for text in texts {
        let text = text?;
        if !a.quiet {
            print!("{text}");
        }
    }
    render::write_index(&a.out)?;
    eprintln!("report: {}", Path::new(&a.out).join("index.html").display());
    Ok(())
}
