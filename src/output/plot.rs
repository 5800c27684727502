//! Figure, series and table specifications: plain data that a verification case or a run
//! produces and the output layer writes (tables as CSV, figures as PNG through
//! [`super::figures::render_png`]).

/// A data table (written as CSV at fixed significant figures).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Table {
    /// File stem, e.g. `tau_xy_vs_t`.
    pub name: String,
    /// Column names with units.
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Style {
    /// A line (references, theory).
    Line,
    /// Markers, with error bars when `yerr` is given (stochastic estimates).
    Points,
    /// Dashed line (fits, slope guides).
    Dashed,
}

/// One series of a figure.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Series {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// One standard error per point (drawn as ±2 SE bars), if stochastic.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yerr: Option<Vec<f64>>,
    pub style: Style,
}

/// A figure specification, rendered to PNG by the report.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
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

/// A points series with error bars of ±2 SE when `se` (one standard error per point) is given.
pub fn points_opt(
    label: impl Into<String>,
    x: Vec<f64>,
    y: Vec<f64>,
    se: Option<Vec<f64>>,
) -> Series {
    Series {
        label: label.into(),
        x,
        y,
        yerr: se,
        style: Style::Points,
    }
}

/// A points-with-error-bars series (`se` = 1 SE per point; drawn as ±2 SE).
pub fn points(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, se: Vec<f64>) -> Series {
    points_opt(label, x, y, Some(se))
}

fn plain(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, style: Style) -> Series {
    Series {
        label: label.into(),
        x,
        y,
        yerr: None,
        style,
    }
}

/// A reference line.
pub fn line(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Series {
    plain(label, x, y, Style::Line)
}

/// A dashed line (fits, slope guides).
pub fn dashed(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Series {
    plain(label, x, y, Style::Dashed)
}

/// A figure (linear axes unless `log`, then both axes logarithmic).
pub fn figure(
    name: impl Into<String>,
    title: impl Into<String>,
    x_label: &str,
    y_label: &str,
    log: bool,
    series: Vec<Series>,
) -> Figure {
    Figure {
        name: name.into(),
        title: title.into(),
        x_label: x_label.into(),
        y_label: y_label.into(),
        log_x: log,
        log_y: log,
        series,
    }
}

/// A table from named columns; rows run to the longest column, shorter ones padded with NaN.
pub fn table<S: Into<String>>(name: impl Into<String>, cols: Vec<(S, Vec<f64>)>) -> Table {
    let n = cols.iter().map(|c| c.1.len()).max().unwrap_or(0);
    let rows = (0..n)
        .map(|i| {
            cols.iter()
                .map(|c| c.1.get(i).copied().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    Table {
        name: name.into(),
        header: cols.into_iter().map(|c| c.0.into()).collect(),
        rows,
    }
}
