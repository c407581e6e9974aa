//! Rendering a report: Markdown, HTML, PNG/SVG plots, CSV of every table and series, JSON of
//! the typed results. Every file is written atomically.

use std::path::Path;

use anyhow::Context as _;
use neuromotor_experiments::{Block, Figure, Outcome, Table};

use crate::output::write_atomic;

pub(crate) mod front;
pub(crate) mod html;
pub(crate) mod markdown;
pub(crate) mod plot;
pub(crate) mod text;

/// CSV of a table: header row, full precision.
pub(crate) fn table_csv(t: &Table) -> anyhow::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&t.columns)?;
    for r in &t.rows {
        w.write_record(r.iter().map(|c| c.csv()))?;
    }
    Ok(w.into_inner()?)
}

/// CSV of a figure's series, long form: `series,x,y`.
pub(crate) fn figure_csv(f: &Figure) -> anyhow::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["series", f.x_label.as_str(), f.y_label.as_str()])?;
    for s in &f.series {
        for (x, y) in &s.points {
            w.write_record([s.label.clone(), format!("{x:?}"), format!("{y:?}")])?;
        }
    }
    Ok(w.into_inner()?)
}

/// Writes one experiment's directory: `results.json`, tables and series as CSV, plots as PNG
/// and SVG, `report.md`, `report.html`, and what the front page reads of it (`summary.json`:
/// its claims, key figure, wall time and run).
pub(crate) fn write_experiment(
    out: &Path,
    o: &Outcome,
    wall_seconds: f64,
    run: &front::RunInfo,
) -> anyhow::Result<()> {
    let dir = out.join(&o.report.name);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    write_atomic(&dir.join("results.json"), serde_json::to_string_pretty(&o.results)?.as_bytes())?;
    for (name, text) in &o.artifacts {
        write_atomic(&dir.join(name), text.as_bytes())?;
    }
    for s in &o.report.sections {
        for b in &s.blocks {
            match b {
                Block::Table(t) => {
                    write_atomic(&dir.join(format!("{}.csv", t.name)), &table_csv(t)?)?
                }
                Block::Figure(f) => {
                    write_atomic(&dir.join(format!("{}.csv", f.name)), &figure_csv(f)?)?;
                    plot::write_svg(&dir.join(format!("{}.svg", f.name)), f)?;
                    plot::write_png(&dir.join(format!("{}.png", f.name)), f, plot::FULL)?;
                    if o.report.thumbnail() == Some(f.name.as_str()) {
                        let thumb = dir.join(format!("{}{}", f.name, front::THUMB_SUFFIX));
                        plot::write_png(&thumb, f, plot::THUMB)?;
                    }
                }
                Block::Text(_) => {}
            }
        }
    }
    write_atomic(&dir.join("report.md"), markdown::report(&o.report).as_bytes())?;
    write_atomic(&dir.join("report.html"), html::report(&o.report).as_bytes())?;
    let summary = front::ExperimentSummary::of(o, wall_seconds, run);
    let summary = serde_json::to_string_pretty(&summary)? + "\n";
    write_atomic(&dir.join(front::SUMMARY), summary.as_bytes())?;
    Ok(())
}

/// Rewrites `index.md` and `index.html`: the front page over every experiment present.
pub(crate) fn write_index(out: &Path, run: &front::RunInfo) -> anyhow::Result<()> {
    front::write(out, run)
}
