//! Plain-text tables for the terminal.

use neuromotor_experiments::{Block, Report, Table};

pub(crate) fn table(t: &Table) -> String {
    let cells: Vec<Vec<String>> =
        t.rows.iter().map(|r| r.iter().map(|c| c.display()).collect()).collect();
    let widths: Vec<usize> = (0..t.columns.len())
        .map(|i| {
            cells
                .iter()
                .map(|r| r.get(i).map_or(0, |c| c.chars().count()))
                .chain([t.columns[i].chars().count()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |row: &[String]| {
        row.iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:>w$}", w = *w))
            .collect::<Vec<_>>()
            .join("  ")
    };
    let mut s = format!("{}\n{}\n", t.caption, line(&t.columns));
    for r in &cells {
        s.push_str(&line(r));
        s.push('\n');
    }
    s
}

pub(crate) fn report(r: &Report) -> String {
    let mut s = format!("\n== {} ==\n", r.title);
    for sec in &r.sections {
        for b in &sec.blocks {
            if let Block::Table(t) = b {
                s.push('\n');
                s.push_str(&table(t));
            }
        }
    }
    s
}
