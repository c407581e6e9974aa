//! HTML rendering: one self-contained page per experiment (plots as linked SVG).

use neuromotor_experiments::{Block, Report};

pub(crate) fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Inline Markdown emphasis (`**bold**`, `` `code` ``) to HTML, after escaping.
pub(crate) fn inline(s: &str) -> String {
    let mut out = String::new();
    let e = escape(s);
    let mut bold = false;
    let mut code = false;
    let mut chars = e.chars().peekable();
    while let Some(c) = chars.next() {
        if c == '*' && chars.peek() == Some(&'*') {
            chars.next();
            out.push_str(if bold { "</strong>" } else { "<strong>" });
            bold = !bold;
        } else if c == '`' {
            out.push_str(if code { "</code>" } else { "<code>" });
            code = !code;
        } else {
            out.push(c);
        }
    }
    out
}

pub(crate) fn page(title: &str, body: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>\
         body{{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em;line-height:1.4}}\
         table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #bbb;padding:.25em .6em;text-align:right}}\
         th{{background:#eee}}td:first-child{{text-align:left}}img{{max-width:100%}}figcaption,caption{{font-style:italic}}\
         table.claims td,table.claims th{{text-align:left;vertical-align:top}}tr.yes td.verdict,span.yes{{color:#1a7f37;font-weight:bold}}\
         tr.partly td.verdict,span.partly{{color:#9a6700;font-weight:bold}}tr.no td.verdict,span.no{{color:#cf222e;font-weight:bold}}\
         .cards{{display:flex;flex-wrap:wrap;gap:1em}}.card{{width:400px;border:1px solid #ddd;padding:.5em}}\
         .card h3{{margin:.3em 0}}.card p{{margin:.3em 0}}.meta{{color:#555;font-size:90%}}\
         </style></head><body>\n{body}\n</body></html>\n",
        escape(title)
    )
}

pub(crate) fn report(r: &Report) -> String {
    let mut b = format!("<h1>{}</h1>\n<p>{}</p>\n", escape(&r.title), inline(&r.summary));
    for sec in &r.sections {
        b.push_str(&format!(
            "<h2 id=\"{}\">{}</h2>\n",
            super::front::anchor(&sec.heading),
            escape(&sec.heading)
        ));
        for blk in &sec.blocks {
            match blk {
                Block::Text(t) => b.push_str(&format!("<p>{}</p>\n", inline(t))),
                Block::Table(t) => {
                    b.push_str(&format!("<table>\n<caption>{} (<a href=\"{}.csv\">csv</a>)</caption>\n<tr>", inline(&t.caption), t.name));
                    for c in &t.columns {
                        b.push_str(&format!("<th>{}</th>", escape(c)));
                    }
                    b.push_str("</tr>\n");
                    for row in &t.rows {
                        b.push_str("<tr>");
                        for c in row {
                            b.push_str(&format!("<td>{}</td>", escape(&c.display())));
                        }
                        b.push_str("</tr>\n");
                    }
                    b.push_str("</table>\n");
                }
                Block::Figure(f) => b.push_str(&format!(
                    "<figure><img src=\"{0}.svg\" alt=\"{1}\"><figcaption>{1} (<a href=\"{0}.png\">png</a>, <a href=\"{0}.csv\">data</a>)</figcaption></figure>\n",
                    f.name,
                    escape(&f.caption)
                )),
            }
        }
    }
    page(&r.title, &b)
}
