//! `neuromotor readme`: the result tables of the README are the report's own tables, copied
//! between markers by this command and compared by it in CI, so that the README cannot drift
//! from a run.
//!
//! A block is
//!
//! ```text
//! <!-- table EXPERIMENT/NAME -->
//! | … the report's table NAME of EXPERIMENT, timing columns left out … |
//! <!-- /table -->
//! ```
//!
//! Timing columns (wall time, fit and prediction time, speed ratios) depend on the machine and
//! are left out; a marker ending in `unchecked` is regenerated but not compared by `--check`.
//!
//! `<!-- table bench/NAME -->` is the table NAME of `bench/results/report.md` beside the file
//! (written by `bench/all.sh` with the machine and date): recorded timings, so kept whole, and
//! checked against that record — the README cannot drift from the last benchmark run.

use std::path::Path;

use anyhow::{bail, Context as _};

use crate::args::ReadmeArgs;
use crate::output::write_atomic;

const OPEN: &str = "<!-- table ";
const CLOSE: &str = "<!-- /table -->";

/// Whether a column header names a timing (machine-dependent) quantity.
pub(crate) fn is_timing(header: &str) -> bool {
    let h = header.trim();
    h.ends_with("(s)")
        || h.contains("µs")
        || h.contains("wall")
        || h.contains("real time")
        || h.contains("ms)")
}

/// The Markdown table `name` of a report page: the `|` lines before its `([name.csv](…))`
/// link, timing columns left out unless `timings`.
fn report_table(page: &str, name: &str, file: &Path, timings: bool) -> anyhow::Result<Vec<String>> {
    let link = format!("([{name}.csv]({name}.csv))");
    let lines: Vec<&str> = page.lines().collect();
    let at = lines
        .iter()
        .position(|l| l.trim() == link)
        .with_context(|| format!("{}: no table named '{name}'", file.display()))?;
    let mut start = at;
    while start > 0 && lines[start - 1].trim().is_empty() {
        start -= 1;
    }
    let end = start;
    while start > 0 && lines[start - 1].starts_with('|') {
        start -= 1;
    }
    if start == end {
        bail!("{}: the table '{name}' has no rows", file.display());
    }
    let cells = |l: &str| -> Vec<String> {
        let inner = l.trim().trim_start_matches('|').trim_end_matches('|');
        inner.split('|').map(|c| c.trim().to_string()).collect()
    };
    let header = cells(lines[start]);
    let keep: Vec<usize> =
        (0..header.len()).filter(|&i| timings || !is_timing(&header[i])).collect();
    Ok(lines[start..end]
        .iter()
        .map(|l| {
            let c = cells(l);
            let kept: Vec<&str> =
                keep.iter().filter_map(|&i| c.get(i).map(String::as_str)).collect();
            format!("| {} |", kept.join(" | "))
        })
        .collect())
}

/// The file with every table block replaced from `report` (and `bench/NAME` blocks from
/// `bench`); and the blocks whose content changed and are checked.
fn regenerate(text: &str, report: &Path, bench: &Path) -> anyhow::Result<(String, Vec<String>)> {
    let mut out = String::with_capacity(text.len());
    let mut changed = Vec::new();
    let mut lines = text.lines().peekable();
    while let Some(line) = lines.next() {
        out.push_str(line);
        out.push('\n');
        let Some(spec) = line.trim().strip_prefix(OPEN).and_then(|r| r.strip_suffix("-->")) else {
            continue;
        };
        let mut words = spec.split_whitespace();
        let target = words.next().context("a table marker without EXPERIMENT/NAME")?;
        let checked = words.next() != Some("unchecked");
        let (experiment, name) = target
            .split_once('/')
            .with_context(|| format!("table marker '{target}' is not EXPERIMENT/NAME"))?;
        let recorded = experiment == "bench";
        let (page_path, how) = if recorded {
            (bench.join("report.md"), "bench/all.sh")
        } else {
            (report.join(experiment).join("report.md"), "neuromotor reproduce")
        };
        let page = std::fs::read_to_string(&page_path)
            .with_context(|| format!("{}: cannot read (run `{how}` first)", page_path.display()))?;
        let mut old = Vec::new();
        loop {
            match lines.next() {
                Some(l) if l.trim() == CLOSE => break,
                Some(l) => old.push(l.to_string()),
                None => bail!("the table block {target} has no closing {CLOSE}"),
            }
        }
        let table = match report_table(&page, name, &page_path, recorded) {
            Ok(t) => t,
            // An unchecked table may depend on data this run did not have (the report says
            // why): the block keeps what it holds.
            Err(e) if !checked => {
                eprintln!("note: {e}; {target} left as it is");
                old.clone()
            }
            Err(e) => return Err(e),
        };
        if checked && old != table {
            changed.push(target.to_string());
        }
        for l in &table {
            out.push_str(l);
            out.push('\n');
        }
        out.push_str(CLOSE);
        out.push('\n');
    }
    Ok((out, changed))
}

pub(crate) fn run(a: ReadmeArgs) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(&a.file)
        .with_context(|| format!("{}: cannot read", a.file.display()))?;
    let bench = a.file.parent().unwrap_or(Path::new("")).join("bench/results");
    let (new, changed) = regenerate(&text, &a.report, &bench)?;
    if a.check {
        if !changed.is_empty() {
            bail!(
                "{}: {} differ from the report in {}: run `neuromotor readme --report {} {}`",
                a.file.display(),
                changed.join(", "),
                a.report.display(),
                a.report.display(),
                a.file.display()
            );
        }
        eprintln!("{}: every checked table agrees with {}", a.file.display(), a.report.display());
        return Ok(());
    }
    if new != text {
        write_atomic(&a.file, new.as_bytes())?;
        eprintln!("{}: tables regenerated from {}", a.file.display(), a.report.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{is_timing, regenerate};

    #[test]
    fn blocks_are_replaced_checked_or_not_and_timings_left_out() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(dir.path().join("exp")).unwrap();
        std::fs::write(
            dir.path().join("exp/report.md"),
            "text\n\n| a | fit (s) | b |\n|---|---|---|\n| 1 | 0.5 | 2 |\n\n([t.csv](t.csv))\n",
        )
        .unwrap();
        let readme = "x\n<!-- table exp/t -->\n| old |\n<!-- /table -->\ny\n<!-- table exp/t unchecked -->\n<!-- /table -->\n";
        let (out, changed) = regenerate(readme, dir.path(), dir.path()).unwrap();
        assert_eq!(changed, vec!["exp/t"], "only the checked block counts as changed");
        assert_eq!(
            out,
            "x\n<!-- table exp/t -->\n| a | b |\n| --- | --- |\n| 1 | 2 |\n<!-- /table -->\ny\n<!-- table exp/t unchecked -->\n| a | b |\n| --- | --- |\n| 1 | 2 |\n<!-- /table -->\n"
        );
        let (again, changed) = regenerate(&out, dir.path(), dir.path()).unwrap();
        assert!(changed.is_empty() && again == out, "regenerating is idempotent");
        assert!(regenerate("<!-- table exp/none -->\n<!-- /table -->\n", dir.path(), dir.path())
            .is_err());
        let kept = "<!-- table exp/none unchecked -->\n| kept |\n<!-- /table -->\n";
        let (out, changed) = regenerate(kept, dir.path(), dir.path()).unwrap();
        assert!(out == kept && changed.is_empty(), "missing and unchecked: kept as it is");
        assert!(
            regenerate("<!-- table exp/t -->\n| a |\n", dir.path(), dir.path()).is_err(),
            "unclosed"
        );
        // One changed number, same shape: changed.
        let edited = again.replacen("| 1 | 2 |", "| 1 | 3 |", 1);
        assert_ne!(edited, again);
        let (_, changed) = regenerate(&edited, dir.path(), dir.path()).unwrap();
        assert_eq!(changed, vec!["exp/t"], "a hand-edited number is caught");
        assert!(is_timing("predict (µs/row)") && is_timing("fit (s)") && !is_timing("held-out E"));
        // A bench block comes from the recorded run, its timing columns kept.
        let bench = dir.path().join("bench");
        std::fs::create_dir_all(&bench).unwrap();
        std::fs::write(
            bench.join("report.md"),
            "| work | ours (s) |\n|---|---|\n| rnea | 4e-7 |\n\n([peers.csv](peers.csv))\n",
        )
        .unwrap();
        let (out, changed) =
            regenerate("<!-- table bench/peers -->\n<!-- /table -->\n", dir.path(), &bench)
                .unwrap();
        assert_eq!(out, "<!-- table bench/peers -->\n| work | ours (s) |\n| --- | --- |\n| rnea | 4e-7 |\n<!-- /table -->\n");
        assert_eq!(changed, vec!["bench/peers"]);
    }
}
