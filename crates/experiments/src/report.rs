//! The data of a report: sections of text, tables and figures. Rendering (Markdown, HTML,
//! plots, CSV) lives in the CLI; experiments only fill these.

use serde::{Deserialize, Serialize};

/// One experiment's report.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Report {
    /// Registry name (also the output directory).
    pub name: String,
    /// Title.
    pub title: String,
    /// What the experiment shows, and where ours differs from the paper.
    pub summary: String,
    /// Sections in order.
    pub sections: Vec<Section>,
    /// The papers' headline claims this experiment tests, each set against our run (the
    /// report's front page gathers them).
    #[serde(default)]
    pub claims: Vec<Claim>,
    /// The figure that stands for the experiment on the front page (its thumbnail); `None`:
    /// the first figure.
    #[serde(default)]
    pub key_figure: Option<String>,
}

impl Report {
    /// The name of the figure the front page shows: [`Report::key_figure`] where the report
    /// has a figure of that name, else its first figure.
    pub fn thumbnail(&self) -> Option<&str> {
        let mut figures = self.sections.iter().flat_map(|s| &s.blocks).filter_map(|b| match b {
            Block::Figure(f) => Some(f.name.as_str()),
            _ => None,
        });
        match &self.key_figure {
            Some(k) if figures.clone().any(|f| f == k) => Some(k),
            _ => figures.next(),
        }
    }
}

/// Which way a claim's number is better.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Better {
    /// Lower is better (an error): ours at or below the paper's reproduces it, and up to
    /// [`FACTOR`] times above.
    Lower,
    /// Higher is better (an improvement, a speed-up): ours at or above the paper's, and down
    /// to a [`FACTOR`]th of it.
    Higher,
    /// Neither: ours within a [`FACTOR`] either way.
    Near,
}

/// How far ours may sit from the paper's number, as a ratio, and still reproduce it.
pub const FACTOR: f64 = 2.0;

/// The rule that turns a claim into a verdict, stated once (the front page prints it).
pub const VERDICT_RULE: &str = "A claim **reproduces** when what it states holds on our run \
    and, where the paper gives a number, ours is within a factor of two of it (or beyond it in \
    the claim's favour); **partly** when what it states holds but our number is more than a \
    factor of two from the paper's; **does not** when what it states fails on our run.";

/// The verdict on a claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The claim holds, and its number within [`FACTOR`].
    Reproduces,
    /// The claim holds but its number is further off.
    Partly,
    /// The claim fails on our run.
    DoesNot,
}

impl Verdict {
    /// How the verdict reads.
    pub fn label(self) -> &'static str {
        match self {
            Verdict::Reproduces => "reproduces",
            Verdict::Partly => "partly",
            Verdict::DoesNot => "does not",
        }
    }
}

/// A paper's headline claim set against our run: every field computed from the results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Claim {
    /// The paper (and where in it), e.g. "Newton & Xu, Table 2".
    pub paper: String,
    /// What the paper claims, in a line, e.g. "PID + NN cuts PID's test error by 85 %".
    pub claim: String,
    /// The paper's number as shown (or what it reports without one).
    pub paper_shows: String,
    /// Ours as shown.
    pub ours_shows: String,
    /// Whether what the claim states holds on our run.
    pub holds: bool,
    /// The paper's number and ours, in the same unit, where the claim has one.
    pub numbers: Option<(f64, f64)>,
    /// Which way the number is better.
    pub better: Better,
    /// The heading of the report's section that shows it.
    pub section: String,
    /// Why it does not reproduce, or what differs, as the experiment measured it (empty when
    /// nothing does).
    pub reason: String,
}

impl Claim {
    /// A claim without a number: it holds or not.
    pub fn stated(
        paper: &str,
        claim: impl Into<String>,
        paper_shows: impl Into<String>,
        ours_shows: impl Into<String>,
        holds: bool,
        section: &str,
    ) -> Claim {
        Claim {
            paper: paper.into(),
            claim: claim.into(),
            paper_shows: paper_shows.into(),
            ours_shows: ours_shows.into(),
            holds,
            numbers: None,
            better: Better::Near,
            section: section.into(),
            reason: String::new(),
        }
    }

    /// The same claim with the paper's number and ours.
    pub fn with_numbers(mut self, paper: f64, ours: f64, better: Better) -> Claim {
        self.numbers = Some((paper, ours));
        self.better = better;
        self
    }

    /// The same claim with the reason it does not reproduce.
    pub fn because(mut self, reason: impl Into<String>) -> Claim {
        self.reason = reason.into();
        self
    }

    /// The verdict by [`VERDICT_RULE`]; a number that is not finite (a row that did not
    /// converge) counts as off.
    pub fn verdict(&self) -> Verdict {
        if !self.holds {
            return Verdict::DoesNot;
        }
        let Some((paper, ours)) = self.numbers else {
            return Verdict::Reproduces;
        };
        let r = ours / paper;
        let within = match self.better {
            Better::Lower => r <= FACTOR,
            Better::Higher => r >= 1.0 / FACTOR,
            Better::Near => (1.0 / FACTOR..=FACTOR).contains(&r),
        };
        if r.is_finite() && within {
            Verdict::Reproduces
        } else {
            Verdict::Partly
        }
    }
}

/// A headed section.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Section {
    /// Heading.
    pub heading: String,
    /// Content in order.
    pub blocks: Vec<Block>,
}

/// A piece of a section.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum Block {
    /// A paragraph (Markdown inline syntax allowed).
    Text(String),
    /// A table.
    Table(Table),
    /// A plot.
    Figure(Figure),
}

/// A table; written as CSV too, one file per table (`name.csv`).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Table {
    /// File-safe name, unique in the report.
    pub name: String,
    /// Caption.
    pub caption: String,
    /// Column headers.
    pub columns: Vec<String>,
    /// Rows of cells.
    pub rows: Vec<Vec<Cell>>,
}

/// A table cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Cell {
    /// Text.
    Text(String),
    /// A number shown with the given significant digits (CSV keeps full precision).
    Num(f64, usize),
    /// An integer.
    Int(i64),
    /// Nothing (the paper gives no number, say).
    Empty,
}

impl Cell {
    /// Text cell.
    pub fn text(s: impl Into<String>) -> Cell {
        Cell::Text(s.into())
    }

    /// Number with 4 significant digits.
    pub fn num(v: f64) -> Cell {
        Cell::Num(v, 4)
    }

    /// How the cell reads in a rendered table.
    pub fn display(&self) -> String {
        match self {
            Cell::Text(s) => s.clone(),
            Cell::Int(i) => i.to_string(),
            Cell::Empty => "–".into(),
            Cell::Num(v, digits) => format_sig(*v, *digits),
        }
    }

    /// How the cell is written to CSV (full precision).
    pub fn csv(&self) -> String {
        match self {
            Cell::Text(s) => s.clone(),
            Cell::Int(i) => i.to_string(),
            Cell::Empty => String::new(),
            Cell::Num(v, _) => format!("{v:?}"),
        }
    }
}

/// `v` with `digits` significant digits, in scientific notation when very small or large.
pub fn format_sig(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return v.to_string();
    }
    if v == 0.0 {
        return "0".into();
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-3..6).contains(&mag) {
        format!("{:.*e}", digits.saturating_sub(1), v)
    } else {
        let decimals = (digits as i32 - 1 - mag).max(0) as usize;
        format!("{v:.decimals$}")
    }
}

/// A 2-D plot of one or more series; its data is written as CSV too (`name.csv`).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Figure {
    /// File-safe name, unique in the report.
    pub name: String,
    /// Caption.
    pub caption: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// Equal scales on both axes (arm drawings).
    pub equal_axes: bool,
    /// The series.
    pub series: Vec<Series>,
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Style {
    /// Joined by lines.
    #[default]
    Line,
    /// Dashed line.
    Dashed,
    /// Separate points.
    Points,
    /// A thin dark line without a legend entry (map meshes, arm drawings).
    Mesh,
    /// A thick red line without a legend entry (obstacles).
    Obstacle,
}

/// One named series of `(x, y)` points.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Drawing style.
    pub style: Style,
    /// Points.
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// A line series.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series { label: label.into(), style: Style::Line, points }
    }
}
