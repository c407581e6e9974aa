//! Markdown rendering.

use neuromotor_experiments::{Block, Report, Table};

pub(crate) fn table(t: &Table) -> String {
    let mut s = String::new();
    if !t.caption.is_empty() {
        s.push_str(&format!("*{}*\n\n", t.caption));
    }
    s.push_str(&format!("| {} |\n", t.columns.join(" | ")));
    s.push_str(&format!("|{}\n", "---|".repeat(t.columns.len())));
    for r in &t.rows {
        let cells: Vec<String> = r.iter().map(|c| c.display().replace('|', "\\|")).collect();
        s.push_str(&format!("| {} |\n", cells.join(" | ")));
    }
    s.push_str(&format!("\n([{0}.csv]({0}.csv))\n", t.name));
    s
}

pub(crate) fn report(r: &Report) -> String {
    let mut s = format!("# {}\n\n{}\n\n", r.title, r.summary);
    for sec in &r.sections {
        s.push_str(&format!("## {}\n\n", sec.heading));
        for b in &sec.blocks {
            match b {
                Block::Text(t) => s.push_str(&format!("{t}\n\n")),
                Block::Table(t) => s.push_str(&format!("{}\n", table(t))),
                Block::Figure(f) => s.push_str(&format!(
                    "![{0}]({1}.png)\n\n*{0}* ([svg]({1}.svg), [data]({1}.csv))\n\n",
                    f.caption, f.name
                )),
            }
        }
    }
    s
}
