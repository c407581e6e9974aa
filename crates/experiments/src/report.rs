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
