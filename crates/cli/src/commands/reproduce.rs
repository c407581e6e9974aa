//! `neuromotor reproduce`: run experiments, write the report.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use indicatif::MultiProgress;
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
    let run_info = render::front::RunInfo::here(a.seed);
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
        render::write_experiment(&a.out, &outcome, start.elapsed().as_secs_f64(), &run_info)?;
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
        // One runner per thread takes the next experiment, the longest first (so that a
        // long one does not start last); the reports are kept in their order.
        let mut order: Vec<usize> = (0..entries.len()).collect();
        order.sort_by_key(|&k| std::cmp::Reverse(entries[k].cost));
        let next = AtomicUsize::new(0);
        let slots: Vec<Mutex<Option<anyhow::Result<String>>>> =
            entries.iter().map(|_| Mutex::new(None)).collect();
        rayon::scope(|s| {
            for _ in 0..rayon::current_num_threads().min(entries.len()) {
                s.spawn(|_| {
                    while let Some(&k) = order.get(next.fetch_add(1, Ordering::Relaxed)) {
                        let r = one(entries[k]);
                        *slots[k].lock().expect("no runner panicked") = Some(r);
                    }
                });
            }
        });
        slots
            .into_iter()
            .map(|m| m.into_inner().expect("no runner panicked").expect("every experiment ran"))
            .collect()
    };
    // Reports to stdout in report order, whatever order the runs ended in.
    for text in texts {
        let text = text?;
        if !a.quiet {
            print!("{text}");
        }
    }
    render::write_index(&a.out, &run_info)?;
    eprintln!("report: {}", Path::new(&a.out).join("index.html").display());
    Ok(())
}
