//! The report's front page (`index.html`, `index.md`): a scoreboard of the papers' claims, each
//! experiment's verdicts computed from its results ([`neuromotor_experiments::Claim`]); a
//! thumbnail of each experiment's key figure; the machine, date, commit, command and seed; each
//! experiment's wall time; and the claims that do not reproduce, with the experiment's reason.
//!
//! Each experiment's directory keeps what the page needs in `summary.json`
//! ([`ExperimentSummary`]), so that the page lists every experiment present, whichever run
//! wrote it.

use std::path::Path;

use anyhow::Context as _;
use neuromotor_experiments::{Claim, Outcome, Verdict, EXPERIMENTS, VERDICT_RULE};
use serde::{Deserialize, Serialize};

use super::html::{self, escape};
use crate::output::write_atomic;

/// How and where a run was made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct RunInfo {
    /// The command line.
    pub(crate) command: String,
    /// The base seed.
    pub(crate) seed: u64,
    /// When (HTTP date, UTC).
    pub(crate) date: String,
    /// The commit of the checkout the binary was built from (`git describe --always --dirty`),
    /// or why none.
    pub(crate) commit: String,
    /// CPU model, cores, operating system.
    pub(crate) machine: String,
}

impl RunInfo {
    /// This process's run: its command line, the clock, the checkout and the machine.
    pub(crate) fn here(seed: u64) -> RunInfo {
        let command = std::env::args()
            .enumerate()
            .map(|(i, a)| if i == 0 { "neuromotor".to_string() } else { a })
            .collect::<Vec<_>>()
            .join(" ");
        // The checkout the binary was built from, not the directory it runs in (a user's own
        // project may be a git checkout too).
        let commit = std::process::Command::new("git")
            .args([
                "-C",
                env!("CARGO_MANIFEST_DIR"),
                "describe",
                "--always",
                "--dirty",
                "--abbrev=12",
            ])
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
            .filter(|s| !s.is_empty())
            .unwrap_or_else(|| "unknown (the binary's source checkout is not at hand)".into());
        RunInfo {
            command,
            seed,
            date: httpdate::fmt_http_date(std::time::SystemTime::now()),
            commit,
            machine: machine(),
        }
    }
}

/// "AMD EPYC …, 2 cores, linux x86_64".
fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{cpu}, {cores} cores, {} {}", std::env::consts::OS, std::env::consts::ARCH)
}

/// What the front page reads of one experiment: written beside its report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ExperimentSummary {
    /// Registry name.
    pub(crate) name: String,
    /// Title.
    pub(crate) title: String,
    /// Its claims.
    pub(crate) claims: Vec<Claim>,
    /// The key figure's name (its `.png` is the thumbnail).
    pub(crate) thumbnail: Option<String>,
    /// Wall-clock seconds of the experiment.
    pub(crate) wall_seconds: f64,
    /// The run that wrote it.
    pub(crate) run: RunInfo,
}

impl ExperimentSummary {
    /// The summary of `o`, run in `wall_seconds` by `run`.
    pub(crate) fn of(o: &Outcome, wall_seconds: f64, run: &RunInfo) -> ExperimentSummary {
        ExperimentSummary {
            name: o.report.name.clone(),
            title: o.report.title.clone(),
            claims: o.report.claims.clone(),
            thumbnail: o.report.thumbnail().map(String::from),
            wall_seconds,
            run: run.clone(),
        }
    }
}

/// What a key figure's thumbnail file adds to its name (`NAME.thumb.png`).
pub(crate) const THUMB_SUFFIX: &str = ".thumb.png";

/// The file name of a summary in an experiment's directory.
pub(crate) const SUMMARY: &str = "summary.json";

/// A heading's anchor as GitHub and our HTML pages make it: lower case, letters, digits, `-`
/// and `_` kept, spaces to `-`, everything else dropped.
pub(crate) fn anchor(heading: &str) -> String {
    heading
        .chars()
        .flat_map(char::to_lowercase)
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

/// The summaries of every experiment present under `out`, in the registry's order.
///
/// # Errors
/// A summary that cannot be read or parsed (named).
pub(crate) fn read_summaries(out: &Path) -> anyhow::Result<Vec<ExperimentSummary>> {
    let mut v = Vec::new();
    for e in EXPERIMENTS {
        let p = out.join(e.name).join(SUMMARY);
        if p.exists() {
            let text =
                std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
            v.push(
                serde_json::from_str(&text).with_context(|| format!("parsing {}", p.display()))?,
            );
        }
    }
    Ok(v)
}

fn verdict_class(v: Verdict) -> &'static str {
    match v {
        Verdict::Reproduces => "yes",
        Verdict::Partly => "partly",
        Verdict::DoesNot => "no",
    }
}

/// Counts of each verdict over `all`.
fn counts<'a>(all: impl IntoIterator<Item = &'a Claim>) -> (usize, usize, usize) {
    all.into_iter().fold((0, 0, 0), |(y, p, n), c| match c.verdict() {
        Verdict::Reproduces => (y + 1, p, n),
        Verdict::Partly => (y, p + 1, n),
        Verdict::DoesNot => (y, p, n + 1),
    })
}

/// The front page as Markdown.
pub(crate) fn markdown(s: &[ExperimentSummary], run: &RunInfo) -> String {
    let mut m = String::from("# neuromotor report\n\n");
    m.push_str(&format!(
        "Written by `{}` (seed {}) on {}, {}, commit `{}`.\n\n",
        run.command, run.seed, run.machine, run.date, run.commit
    ));
    let all: Vec<&Claim> = s.iter().flat_map(|e| &e.claims).collect();
    let (y, p, n) = counts(all.iter().copied());
    m.push_str(&format!(
        "## The papers' claims\n\nOf {} claims, {y} reproduce, {p} partly, {n} do not. {VERDICT_RULE}\n\n",
        all.len()
    ));
    m.push_str("| paper | claim | paper's | ours | verdict | where |\n|---|---|---|---|---|---|\n");
    let cell = |t: &str| t.replace('|', "\\|").replace('\n', " ");
    for e in s {
        for c in &e.claims {
            m.push_str(&format!(
                "| {} | {} | {} | {} | {} | [{}]({}/report.md#{}) |\n",
                cell(&c.paper),
                cell(&c.claim),
                cell(&c.paper_shows),
                cell(&c.ours_shows),
                c.verdict().label(),
                cell(&c.section),
                e.name,
                anchor(&c.section)
            ));
        }
    }
    m.push_str("\n## Does not reproduce\n\n");
    let not: Vec<(&ExperimentSummary, &Claim)> = s
        .iter()
        .flat_map(|e| e.claims.iter().map(move |c| (e, c)))
        .filter(|(_, c)| c.verdict() == Verdict::DoesNot)
        .collect();
    if not.is_empty() {
        m.push_str("Every claim reproduces at least partly.\n");
    }
    for (e, c) in &not {
        m.push_str(&format!(
            "- **{}: {}** — paper {}, ours {}. {} ([{}]({}/report.md#{}))\n",
            c.paper,
            c.claim,
            c.paper_shows,
            c.ours_shows,
            c.reason,
            c.section,
            e.name,
            anchor(&c.section)
        ));
    }
    m.push_str("\n## Experiments\n\n| experiment | key figure | claims | wall time | seed | commit |\n|---|---|---|---|---|---|\n");
    for e in s {
        let (y, p, n) = counts(&e.claims);
        let thumb = e.thumbnail.as_ref().map_or(String::new(), |f| {
            format!("[![{f}]({0}/{f}{THUMB_SUFFIX})]({0}/report.md)", e.name)
        });
        m.push_str(&format!(
            "| [{}]({}/report.md): {} | {thumb} | {} | {:.1} s | {} | `{}` |\n",
            e.name,
            e.name,
            cell(&e.title),
            if e.claims.is_empty() {
                "none (our own checks)".to_string()
            } else {
                format!("{y} reproduce, {p} partly, {n} not")
            },
            e.wall_seconds,
            e.run.seed,
            e.run.commit
        ));
    }
    m
}

/// The front page as HTML.
pub(crate) fn html_page(s: &[ExperimentSummary], run: &RunInfo) -> String {
    let mut b = String::from("<h1>neuromotor report</h1>\n");
    b.push_str(&format!(
        "<p class=\"run\">Written by <code>{}</code> (seed {}) on {}, {}, commit <code>{}</code>.</p>\n",
        escape(&run.command),
        run.seed,
        escape(&run.machine),
        escape(&run.date),
        escape(&run.commit)
    ));
    let all: Vec<&Claim> = s.iter().flat_map(|e| &e.claims).collect();
    let (y, p, n) = counts(all.iter().copied());
    b.push_str(&format!(
        "<h2 id=\"claims\">The papers' claims</h2>\n<p class=\"tally\">Of {} claims, \
         <span class=\"yes\">{y} reproduce</span>, <span class=\"partly\">{p} partly</span>, \
         <span class=\"no\">{n} do not</span>.</p>\n<p>{}</p>\n",
        all.len(),
        html::inline(VERDICT_RULE)
    ));
    b.push_str(&claims_table(s));
    b.push_str(&not_list(s));
    b.push_str(&cards(s));
    html::page("neuromotor report", &b)
}

/// The claims' table.
fn claims_table(s: &[ExperimentSummary]) -> String {
    let mut b = String::from(
        "<table class=\"claims\">\n<tr><th>paper</th><th>claim</th><th>paper's</th><th>ours</th>\
         <th>verdict</th><th>where</th></tr>\n",
    );
    for e in s {
        for c in &e.claims {
            let v = c.verdict();
            b.push_str(&format!(
                "<tr class=\"{}\"><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"verdict\">{}</td>\
                 <td><a href=\"{}/report.html#{}\">{}</a></td></tr>\n",
                verdict_class(v),
                escape(&c.paper),
                escape(&c.claim),
                escape(&c.paper_shows),
                escape(&c.ours_shows),
                v.label(),
                e.name,
                anchor(&c.section),
                escape(&c.section)
            ));
        }
    }
    b.push_str("</table>\n");
    b
}

/// The claims that do not reproduce, each with the experiment's reason.
fn not_list(s: &[ExperimentSummary]) -> String {
    let mut b =
        String::from("<h2 id=\"does-not-reproduce\">Does not reproduce</h2>\n<ul class=\"not\">\n");
    let mut none = true;
    for e in s {
        for c in e.claims.iter().filter(|c| c.verdict() == Verdict::DoesNot) {
            none = false;
            b.push_str(&format!(
                "<li><strong>{}: {}</strong> — paper {}, ours {}. {} \
                 (<a href=\"{}/report.html#{}\">{}</a>)</li>\n",
                escape(&c.paper),
                escape(&c.claim),
                escape(&c.paper_shows),
                escape(&c.ours_shows),
                html::inline(&c.reason),
                e.name,
                anchor(&c.section),
                escape(&c.section)
            ));
        }
    }
    if none {
        b.push_str("<li>Every claim reproduces at least partly.</li>\n");
    }
    b.push_str("</ul>\n");
    b
}

/// One card per experiment: its key figure, title, verdicts, wall time, seed and commit.
fn cards(s: &[ExperimentSummary]) -> String {
    let mut b = String::from("<h2 id=\"experiments\">Experiments</h2>\n<div class=\"cards\">\n");
    for e in s {
        let (y, p, n) = counts(&e.claims);
        let thumb = e.thumbnail.as_ref().map_or(String::new(), |f| {
            format!(
                "<a href=\"{0}/report.html\"><img src=\"{0}/{1}{THUMB_SUFFIX}\" alt=\"{0}: {1}\" width=\"400\"></a>",
                e.name,
                escape(f)
            )
        });
        let claims = if e.claims.is_empty() {
            "no paper claim: our own checks".to_string()
        } else {
            format!("{y} reproduce, {p} partly, {n} not")
        };
        b.push_str(&format!(
            "<div class=\"card\">{thumb}<h3><a href=\"{0}/report.html\">{0}</a></h3><p>{1}</p>\
             <p class=\"meta\">{claims} · {2:.1} s · seed {3} · <code>{4}</code></p></div>\n",
            e.name,
            escape(&e.title),
            e.wall_seconds,
            e.run.seed,
            escape(&e.run.commit)
        ));
    }
    b.push_str("</div>\n");
    b
}

/// Rewrites `index.md` and `index.html` from every experiment present under `out`.
///
/// # Errors
/// A summary that cannot be read; a write that fails.
pub(crate) fn write(out: &Path, run: &RunInfo) -> anyhow::Result<()> {
    let s = read_summaries(out)?;
    write_atomic(&out.join("index.md"), markdown(&s, run).as_bytes())?;
    write_atomic(&out.join("index.html"), html_page(&s, run).as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use neuromotor_experiments::Better;

    fn run() -> RunInfo {
        RunInfo {
            command: "neuromotor reproduce".into(),
            seed: 7,
            date: "Thu, 24 Dec 2026 08:00:00 GMT".into(),
            commit: "abc123".into(),
            machine: "a CPU, 2 cores, linux x86_64".into(),
        }
    }

    fn summary(ours: f64, holds: bool) -> ExperimentSummary {
        ExperimentSummary {
            name: "newton-xu".into(),
            title: "Newton & Xu".into(),
            claims: vec![
                Claim::stated(
                    "Newton & Xu",
                    "PID + NN cuts PID's error",
                    "85 %",
                    format!("{ours:.0} %"),
                    holds,
                    "Table 2",
                )
                .with_numbers(85.0, ours, Better::Higher)
                .because(if holds { "" } else { "joint 0 sticks" }),
                Claim::stated(
                    "Newton & Xu",
                    "The pause shrinks",
                    "observed",
                    "5 of 5",
                    true,
                    "§5.2: the pause",
                ),
            ],
            thumbnail: Some("curves".into()),
            wall_seconds: 12.5,
            run: run(),
        }
    }

    /// The `<tr>` of the claim that starts with `claim`.
    fn row<'a>(page: &'a str, claim: &str) -> &'a str {
        let at = page.find(claim).unwrap_or_else(|| panic!("{claim} not on the page"));
        let start = page[..at].rfind("<tr").unwrap();
        let end = at + page[at..].find("</tr>").unwrap();
        &page[start..end]
    }

    /// The verdicts on the page follow the results: the same claim reproduces, partly
    /// reproduces or does not as its number and what it states change, the tallies and the
    /// "does not reproduce" section with it, and its link names the section's anchor.
    #[test]
    fn the_front_page_verdicts_follow_the_results() {
        let cases = [
            (80.0, true, "reproduces", "yes"),
            (30.0, true, "partly", "partly"),
            (-5.0, false, "does not", "no"),
        ];
        for (ours, holds, label, class) in cases {
            let s = [summary(ours, holds)];
            let page = html_page(&s, &run());
            let r = row(&page, "PID + NN cuts PID");
            assert!(r.contains(&format!("<tr class=\"{class}\">")), "{r}");
            assert!(r.contains(&format!("<td class=\"verdict\">{label}</td>")), "{r}");
            assert!(r.contains("href=\"newton-xu/report.html#table-2\""), "{r}");
            let not = &page[page.find("id=\"does-not-reproduce\"").unwrap()..];
            let not = &not[..not.find("</ul>").unwrap()];
            assert_eq!(not.contains("joint 0 sticks"), !holds, "{not}");
            let md = markdown(&s, &run());
            let n = usize::from(!holds);
            assert!(md.contains(&format!("{n} do not")), "{md}");
            assert!(
                md.contains(&format!("| {label} | [Table 2](newton-xu/report.md#table-2) |")),
                "{md}"
            );
        }
        let page = html_page(&[summary(80.0, true)], &run());
        for part in [
            "seed 7",
            "a CPU, 2 cores",
            "abc123",
            "Thu, 24 Dec 2026",
            "12.5 s",
            "newton-xu/curves.thumb.png",
            "Every claim reproduces at least partly",
        ] {
            assert!(page.contains(part), "{part}");
        }
        assert!(row(&page, "The pause shrinks").contains("#52-the-pause"));
    }

    #[test]
    fn anchors_are_githubs() {
        assert_eq!(anchor("Table 2"), "table-2");
        assert_eq!(
            anchor("Fig. 6 and Table 3: generalization"),
            "fig-6-and-table-3-generalization"
        );
        assert_eq!(anchor("§4.1: the feedback signal"), "41-the-feedback-signal");
    }

    /// The summaries round-trip through their files, in the registry's order, and a broken
    /// one is named.
    #[test]
    fn summaries_are_read_back_in_order_and_a_broken_one_is_named() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["sayers", "newton-xu"] {
            std::fs::create_dir_all(dir.path().join(name)).unwrap();
            let mut s = summary(80.0, true);
            s.name = name.into();
            std::fs::write(dir.path().join(name).join(SUMMARY), serde_json::to_string(&s).unwrap())
                .unwrap();
        }
        let back = read_summaries(dir.path()).unwrap();
        let names: Vec<&str> = back.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["newton-xu", "sayers"]);
        std::fs::write(dir.path().join("sayers").join(SUMMARY), "{").unwrap();
        let e = format!("{:#}", read_summaries(dir.path()).unwrap_err());
        assert!(e.contains("sayers/summary.json"), "{e}");
    }
}
