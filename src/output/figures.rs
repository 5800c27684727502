//! PNG rendering of verification [`Figure`]s with plotters (bitmap backend, 900×600 px).
//!
//! * Text uses DejaVu Sans, embedded in the binary (`assets/fonts/DejaVuSans.ttf`, licence in
//!   `assets/fonts/LICENSE.txt`) and registered with plotters' ab_glyph font table, so no
//!   system fonts are needed.
//! * [`Style::Line`]: solid line (references, theory). [`Style::Dashed`]: dashed line (fits,
//!   slope guides, targets). [`Style::Points`]: markers, with vertical error bars of ±2·`yerr`
//!   when `yerr` is given; the legend label then ends in "(±2 SE)" unless it already says SE.
//! * Every series gets its own colour and (for points) its own marker shape, so series can be
//!   told apart in greyscale too.
//! * Log axes: non-positive (and non-finite) values are skipped. An error bar whose lower end is ≤ 0 on
//!   a log axis is drawn down to the axis. Log ranges are padded 5 % (in log space) and
//!   widened to contain a power of ten, so that there is always a labelled tick.
//! * The legend goes into the corner of the plot that covers the fewest data points.

use std::path::Path;
use std::sync::Once;

use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use thiserror::Error;

use crate::output::plot::{Figure, Series, Style};

/// Width and height of every figure in pixels.
pub const SIZE: (u32, u32) = (900, 600);

const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Why a figure could not be rendered.
#[derive(Debug, Error)]
pub enum FigureError {
    #[error("figure {name}: the embedded font could not be registered")]
    Font { name: String },
    #[error("figure {name}: no finite data points to plot{detail}")]
    NoData { name: String, detail: &'static str },
    #[error("figure {name}: series {series:?} has {x} x values but {y} y values")]
    Length {
        name: String,
        series: String,
        x: usize,
        y: usize,
    },
    #[error("figure {name}: drawing into {path} failed: {reason}")]
    Draw {
        name: String,
        path: String,
        reason: String,
    },
}

/// Distinct colours (Tableau 10), cycled.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

fn register_font() -> bool {
    let mut ok = true;
    REGISTER.call_once(|| {
        ok = plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok();
    });
    ok
}

/// Tick label: up to 4 significant digits, trailing zeros removed, scientific notation
/// outside 1e-3 ≤ |v| < 1e5.
pub fn tick_label(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a < 1e-12 {
        return "0".into();
    }
    if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.2e}");
        // 1.00e-4 → 1e-4, 2.50e3 → 2.5e3
        if let Some((m, e)) = s.split_once('e') {
            let m = if m.contains('.') {
                m.trim_end_matches('0').trim_end_matches('.')
            } else {
                m
            };
            return format!("{m}e{e}");
        }
        return s;
    }
    let digits = (3 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Log-axis tick label: only 1, 2 and 5 × 10^k are labelled (the other light ticks keep
/// their grid line), so labels do not crowd the top of a decade.
pub fn log_tick_label(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return String::new();
    }
    let m = v / 10f64.powf(v.log10().floor());
    if [1.0, 2.0, 5.0, 10.0]
        .iter()
        .any(|k| (m - k).abs() < 1e-6 * k)
    {
        tick_label(v)
    } else {
        String::new()
    }
}

/// A series reduced to the points that can be drawn on the figure's axes.
struct Prepared<'a> {
    s: &'a Series,
    pts: Vec<(f64, f64)>,
    /// (lower, upper) of the ±2 SE bar per point, if any.
    bars: Option<Vec<(f64, f64)>>,
    colour: RGBColor,
    marker: usize,
}

fn usable(v: f64, log: bool) -> bool {
    v.is_finite() && (!log || v > 0.0)
}

fn prepare<'a>(fig: &'a Figure) -> Result<Vec<Prepared<'a>>, FigureError> {
    let mut out = Vec::new();
    for (i, s) in fig.series.iter().enumerate() {
        if s.x.len() != s.y.len() {
            return Err(FigureError::Length {
                name: fig.name.clone(),
                series: s.label.clone(),
                x: s.x.len(),
                y: s.y.len(),
            });
        }
        let mut pts = Vec::new();
        let mut bars = Vec::new();
        for k in 0..s.x.len() {
            let (x, y) = (s.x[k], s.y[k]);
            if !usable(x, fig.log_x) || !usable(y, fig.log_y) {
                continue;
            }
            pts.push((x, y));
            if let Some(e) = &s.yerr {
                let se = e.get(k).copied().unwrap_or(f64::NAN);
                if se.is_finite() && se > 0.0 {
                    bars.push((y - 2.0 * se, y + 2.0 * se));
                } else {
                    bars.push((y, y));
                }
            }
        }
        let has_bars = s.yerr.is_some() && s.style == Style::Points;
        out.push(Prepared {
            s,
            pts,
            bars: if has_bars { Some(bars) } else { None },
            colour: PALETTE[i % PALETTE.len()],
            marker: i,
        });
    }
    Ok(out)
}

/// Axis range from data values: padded 5 % (linear) or widened to whole decades (log).
fn axis_range(vals: &[f64], log: bool) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for &v in vals {
        if usable(v, log) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() || !hi.is_finite() {
        return None;
    }
    if log {
        // 5 % padding in log space; if no power of ten falls inside, widen down to one so
        // that the axis has a labelled tick.
        let (la, lb) = (lo.log10(), hi.log10());
        let pad = 0.05 * (lb - la).max(0.5);
        let (mut a, b) = (la - pad, lb + pad);
        if a.ceil() > b {
            a = a.floor();
        }
        Some((10f64.powf(a), 10f64.powf(b)))
    } else {
        if hi - lo <= 1e-300_f64.max(1e-12 * hi.abs().max(lo.abs())) {
            let d = (0.1 * hi.abs()).max(1.0);
            return Some((lo - d, hi + d));
        }
        let pad = 0.05 * (hi - lo);
        Some((lo - pad, hi + pad))
    }
}

fn legend_label(s: &Series) -> String {
    if s.style == Style::Points && s.yerr.is_some() && !s.label.contains("SE") {
        format!("{} (±2 SE)", s.label)
    } else {
        s.label.clone()
    }
}

fn draw_err<E: std::fmt::Debug>(fig: &Figure, path: &Path) -> impl Fn(E) -> FigureError {
    let name = fig.name.clone();
    let p = path.display().to_string();
    move |e| FigureError::Draw {
        name: name.clone(),
        path: p.clone(),
        reason: format!("{e:?}"),
    }
}

/// Render `fig` to a 900×600 PNG at `path`.
pub fn render_png(fig: &Figure, path: &Path) -> Result<(), FigureError> {
    if !register_font() {
        return Err(FigureError::Font {
            name: fig.name.clone(),
        });
    }
    let prepared = prepare(fig)?;
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for p in &prepared {
        for &(x, y) in &p.pts {
            xs.push(x);
            ys.push(y);
        }
        if let Some(b) = &p.bars {
            for &(lo, hi) in b {
                ys.push(lo);
                ys.push(hi);
            }
        }
    }
    let detail = if fig.log_x || fig.log_y {
        " (log axes skip values ≤ 0)"
    } else {
        ""
    };
    let (Some(xr), Some(yr)) = (axis_range(&xs, fig.log_x), axis_range(&ys, fig.log_y)) else {
        return Err(FigureError::NoData {
            name: fig.name.clone(),
            detail,
        });
    };
    let err = draw_err(fig, path);
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    match (fig.log_x, fig.log_y) {
        (false, false) => {
            let chart = builder(&root, fig)
                .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
                .map_err(&err)?;
            draw_chart(chart, fig, &prepared, (xr, yr), path)?;
        }
        (true, false) => {
            let chart = builder(&root, fig)
                .build_cartesian_2d((xr.0..xr.1).log_scale(), yr.0..yr.1)
                .map_err(&err)?;
            draw_chart(chart, fig, &prepared, (xr, yr), path)?;
        }
        (false, true) => {
            let chart = builder(&root, fig)
                .build_cartesian_2d(xr.0..xr.1, (yr.0..yr.1).log_scale())
                .map_err(&err)?;
            draw_chart(chart, fig, &prepared, (xr, yr), path)?;
        }
        (true, true) => {
            let chart = builder(&root, fig)
                .build_cartesian_2d((xr.0..xr.1).log_scale(), (yr.0..yr.1).log_scale())
                .map_err(&err)?;
            draw_chart(chart, fig, &prepared, (xr, yr), path)?;
        }
    }
    root.present().map_err(&err)?;
    Ok(())
}

fn builder<'a, 'b>(
    root: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    fig: &Figure,
) -> ChartBuilder<'a, 'b, BitMapBackend<'b>> {
    let mut b = ChartBuilder::on(root);
    // Long titles get a smaller font so they fit the 900 px width.
    let n = fig.title.chars().count();
    let size = if n <= 70 {
        22
    } else if n <= 95 {
        17
    } else {
        14
    };
    b.caption(&fig.title, (FONT, size))
        .margin(14)
        .margin_right(24)
        .x_label_area_size(52)
        .y_label_area_size(78);
    b
}

/// Fraction of the plotting area (0 = left/bottom, 1 = right/top) of a value on an axis.
fn frac(v: f64, r: (f64, f64), log: bool) -> f64 {
    if log {
        (v.log10() - r.0.log10()) / (r.1.log10() - r.0.log10())
    } else {
        (v - r.0) / (r.1 - r.0)
    }
}

/// The legend position covering the fewest points (ties: upper right first).
fn legend_position(
    fig: &Figure,
    prepared: &[Prepared],
    ranges: ((f64, f64), (f64, f64)),
    area: (u32, u32),
) -> SeriesLabelPosition {
    let labels: Vec<String> = prepared.iter().map(|p| legend_label(p.s)).collect();
    let longest = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0) as f64;
    let (w, h) = (area.0.max(1) as f64, area.1.max(1) as f64);
    let bw = ((longest * 8.0 + 50.0) / w).min(1.0);
    let bh = ((labels.len() as f64 * 21.0 + 14.0) / h).min(1.0);
    let candidates = [
        (SeriesLabelPosition::UpperRight, 1.0 - bw, 1.0 - bh),
        (SeriesLabelPosition::UpperLeft, 0.0, 1.0 - bh),
        (SeriesLabelPosition::LowerRight, 1.0 - bw, 0.0),
        (SeriesLabelPosition::LowerLeft, 0.0, 0.0),
        (SeriesLabelPosition::UpperMiddle, 0.5 - 0.5 * bw, 1.0 - bh),
        (SeriesLabelPosition::LowerMiddle, 0.5 - 0.5 * bw, 0.0),
        (SeriesLabelPosition::MiddleRight, 1.0 - bw, 0.5 - 0.5 * bh),
        (SeriesLabelPosition::MiddleLeft, 0.0, 0.5 - 0.5 * bh),
    ];
    let mut best = 0usize;
    let mut best_count = usize::MAX;
    for (ci, (_, x0, y0)) in candidates.iter().enumerate() {
        let mut count = 0usize;
        for p in prepared {
            // lines: also sample midpoints so a line through the box counts
            let mut check = |x: f64, y: f64| {
                let fx = frac(x, ranges.0, fig.log_x);
                let fy = frac(y, ranges.1, fig.log_y);
                if fx >= *x0 - 0.02
                    && fx <= x0 + bw + 0.02
                    && fy >= *y0 - 0.02
                    && fy <= y0 + bh + 0.02
                {
                    count += 1;
                }
            };
            for (k, &(x, y)) in p.pts.iter().enumerate() {
                check(x, y);
                if let Some(b) = p.bars.as_ref().and_then(|b| b.get(k)) {
                    for v in [b.0, b.1, 0.5 * (b.0 + y), 0.5 * (b.1 + y)] {
                        if usable(v, fig.log_y) {
                            check(x, v);
                        }
                    }
                }
                if p.s.style != Style::Points && k + 1 < p.pts.len() {
                    let (x1, y1) = p.pts[k + 1];
                    for j in 1..8 {
                        let a = j as f64 / 8.0;
                        let xm = if fig.log_x {
                            (x.ln() * (1.0 - a) + x1.ln() * a).exp()
                        } else {
                            x * (1.0 - a) + x1 * a
                        };
                        let ym = if fig.log_y {
                            (y.ln() * (1.0 - a) + y1.ln() * a).exp()
                        } else {
                            y * (1.0 - a) + y1 * a
                        };
                        check(xm, ym);
                    }
                }
            }
        }
        if count < best_count {
            best_count = count;
            best = ci;
        }
    }
    match candidates[best].0 {
        SeriesLabelPosition::UpperRight => SeriesLabelPosition::UpperRight,
        SeriesLabelPosition::UpperLeft => SeriesLabelPosition::UpperLeft,
        SeriesLabelPosition::LowerRight => SeriesLabelPosition::LowerRight,
        SeriesLabelPosition::LowerLeft => SeriesLabelPosition::LowerLeft,
        SeriesLabelPosition::UpperMiddle => SeriesLabelPosition::UpperMiddle,
        SeriesLabelPosition::LowerMiddle => SeriesLabelPosition::LowerMiddle,
        SeriesLabelPosition::MiddleRight => SeriesLabelPosition::MiddleRight,
        _ => SeriesLabelPosition::MiddleLeft,
    }
}

/// Marker `m` (circle, triangle, square, diamond, cross cycle) at pixel `c`.
fn marker<DB: DrawingBackend>(
    m: usize,
    c: (i32, i32),
    colour: RGBColor,
) -> DynElement<'static, DB, (i32, i32)> {
    let st = colour.filled();
    let r = 5;
    match m % 5 {
        0 => Circle::new(c, r, st).into_dyn(),
        1 => Polygon::new(
            vec![
                (c.0, c.1 - r - 1),
                (c.0 - r - 1, c.1 + r),
                (c.0 + r + 1, c.1 + r),
            ],
            st,
        )
        .into_dyn(),
        2 => {
            Rectangle::new([(c.0 - r + 1, c.1 - r + 1), (c.0 + r - 1, c.1 + r - 1)], st).into_dyn()
        }
        3 => Polygon::new(
            vec![
                (c.0, c.1 - r - 1),
                (c.0 - r - 1, c.1),
                (c.0, c.1 + r + 1),
                (c.0 + r + 1, c.1),
            ],
            st,
        )
        .into_dyn(),
        _ => PathElement::new(
            vec![
                (c.0 - r, c.1 - r),
                (c.0 + r, c.1 + r),
                (c.0, c.1),
                (c.0 - r, c.1 + r),
                (c.0 + r, c.1 - r),
            ],
            colour.stroke_width(3),
        )
        .into_dyn(),
    }
}

fn draw_chart<'a, X, Y>(
    mut chart: ChartContext<'a, BitMapBackend<'a>, Cartesian2d<X, Y>>,
    fig: &Figure,
    prepared: &[Prepared],
    ranges: ((f64, f64), (f64, f64)),
    path: &Path,
) -> Result<(), FigureError>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let err = draw_err(fig, path);
    let fmt = |v: &f64| tick_label(*v);
    let fmt_log = |v: &f64| log_tick_label(*v);
    let fx: &dyn Fn(&f64) -> String = if fig.log_x { &fmt_log } else { &fmt };
    let fy: &dyn Fn(&f64) -> String = if fig.log_y { &fmt_log } else { &fmt };
    chart
        .configure_mesh()
        .x_desc(&fig.x_label)
        .y_desc(&fig.y_label)
        .x_label_formatter(fx)
        .y_label_formatter(fy)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 18))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(205, 205, 205))
        .x_labels(10)
        .y_labels(10)
        .draw()
        .map_err(&err)?;
    let y_floor = ranges.1 .0;
    let mut any_label = false;
    for p in prepared {
        let colour = p.colour;
        let label = legend_label(p.s);
        if p.pts.is_empty() {
            continue;
        }
        any_label = true;
        match p.s.style {
            Style::Line => {
                chart
                    .draw_series(LineSeries::new(
                        p.pts.iter().copied(),
                        colour.stroke_width(2),
                    ))
                    .map_err(&err)?
                    .label(label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(2))
                    });
            }
            Style::Dashed => {
                chart
                    .draw_series(DashedLineSeries::new(
                        p.pts.iter().copied(),
                        9,
                        6,
                        colour.stroke_width(2),
                    ))
                    .map_err(&err)?
                    .label(label)
                    .legend(move |(x, y)| {
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (9, 0)], colour.stroke_width(2))
                            + PathElement::new(vec![(15, 0), (24, 0)], colour.stroke_width(2))
                    });
            }
            Style::Points => {
                if let Some(bars) = &p.bars {
                    let st = colour.mix(0.8).stroke_width(1);
                    let segs: Vec<(f64, f64, f64)> = p
                        .pts
                        .iter()
                        .zip(bars)
                        .filter(|(_, b)| b.1 > b.0)
                        .map(|(&(x, _), &(lo, hi))| {
                            (x, if fig.log_y && lo <= 0.0 { y_floor } else { lo }, hi)
                        })
                        .collect();
                    chart
                        .draw_series(
                            segs.iter()
                                .map(|&(x, lo, hi)| PathElement::new(vec![(x, lo), (x, hi)], st)),
                        )
                        .map_err(&err)?;
                    chart
                        .draw_series(segs.iter().flat_map(|&(x, lo, hi)| {
                            [lo, hi].map(|v| {
                                EmptyElement::at((x, v))
                                    + PathElement::new(vec![(-4, 0), (4, 0)], st)
                            })
                        }))
                        .map_err(&err)?;
                }
                let m = p.marker;
                chart
                    .draw_series(
                        p.pts
                            .iter()
                            .map(|&c| EmptyElement::at(c) + marker(m, (0, 0), colour)),
                    )
                    .map_err(&err)?
                    .label(label)
                    .legend(move |(x, y)| {
                        EmptyElement::at((x + 12, y)) + marker(m, (0, 0), colour)
                    });
            }
        }
    }
    if any_label {
        let area = chart.plotting_area().dim_in_pixel();
        let pos = legend_position(fig, prepared, ranges, area);
        chart
            .configure_series_labels()
            .position(pos)
            .margin(8)
            .legend_area_size(30)
            .label_font((FONT, 15))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(120, 120, 120))
            .draw()
            .map_err(&err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(0.5), "0.5");
        assert_eq!(tick_label(1.0), "1");
        assert_eq!(tick_label(0.30000000000000004), "0.3");
        assert_eq!(tick_label(1e-4), "1e-4");
        assert_eq!(tick_label(250.0), "250");
        assert_eq!(tick_label(2.5e6), "2.5e6");
        assert_eq!(tick_label(0.0), "0");
        assert_eq!(log_tick_label(0.05), "0.05");
        assert_eq!(log_tick_label(0.07), "");
        assert_eq!(log_tick_label(2000.0), "2000");
    }

    #[test]
    fn log_ranges_contain_a_decade() {
        let (a, b) = axis_range(&[0.002, 0.008, -1.0], true).unwrap();
        assert!(a <= 1e-3 && b > 0.008 && b < 0.01, "{a} {b}");
        let (a, b) = axis_range(&[0.05, 20.0], true).unwrap();
        assert!(a < 0.05 && a > 0.01 && b > 20.0 && b < 100.0, "{a} {b}");
        let (a, b) = axis_range(&[0.0, 1.0], false).unwrap();
        assert!(a < 0.0 && b > 1.0);
    }
}
