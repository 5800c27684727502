//! Figure, series and table specifications: plain data that a verification case or a run
//! produces and the output layer writes (tables as CSV, figures as PNG through
//! [`super::figures::render_png`]).

/// A data table (written as CSV at fixed significant figures).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// File stem, e.g. `tau_xy_vs_t`.
    pub name: String,
    /// Column names with units.
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// A line (references, theory).
    Line,
    /// Markers, with error bars when `yerr` is given (stochastic estimates).
    Points,
    /// Dashed line (fits, slope guides).
    Dashed,
}

/// One series of a figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// One standard error per point (drawn as ±2 SE bars), if stochastic.
    pub yerr: Option<Vec<f64>>,
    pub style: Style,
}

/// A figure specification, rendered to PNG by the report.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Figure {
    /// File stem.
    pub name: String,
    pub title: String,
    /// Axis labels with units.
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub log_y: bool,
    pub series: Vec<Series>,
}
