//! `trrex sweep --plot`: the study's results as an SVG chart, with the plotters setup the
//! time-series plots use. The x axis is the swept parameter (`[plot] x`, else the first case
//! column that takes more than one value); every other case column that varies makes the
//! series (one per combination); one panel per result column (`[plot] y`, else every result
//! column that holds numbers: the search result and the metrics). A numeric x gives lines
//! with markers, a categorical one (design "A", "B", "C") grouped bars. Failed cases are left
//! out of the chart (their rows say why).

use std::path::Path;

use plotters::prelude::*;

use super::output::Row;
use super::study::Study;
use crate::error::MasterError;

/// Pixel width of the figure.
const WIDTH: u32 = 1000;
/// Pixel height of one panel.
const PANEL_HEIGHT: u32 = 300;

/// What to draw, from the study and its rows.
#[derive(Debug, PartialEq)]
pub struct Chart {
    /// Name of the x column.
    pub x: String,
    /// The x values in order of first appearance (categories, or numbers as text).
    pub categories: Vec<String>,
    /// Numeric x (lines) or categorical (bars).
    pub numeric: bool,
    /// Series labels ("surface=2"; empty when only one series).
    pub series: Vec<String>,
    /// Panels: the column and its points.
    pub panels: Vec<(String, Vec<Point>)>,
}

/// One plotted value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    /// x value, or the category's index.
    pub x: f64,
    /// Index into [`Chart::series`].
    pub series: usize,
    /// The result.
    pub y: f64,
}

/// Chooses the axes and collects the points of `rows` (see the module docs).
pub fn chart(study: &Study, header: &[String], rows: &[Row]) -> Result<Chart, MasterError> {
    let col = |name: &str| header.iter().position(|h| h == name);
    let case_cols: Vec<usize> = (1..=study.columns.len()).collect();
    let varies = |j: usize| rows.iter().any(|r| cell(r, j) != cell(&rows[0], j));
    let x = match &study.plot.x {
        Some(name) => col(name).ok_or_else(|| {
            MasterError::Config(format!(
                "[plot] x = '{name}' is not a column of the results"
            ))
        })?,
        None => case_cols
            .iter()
            .copied()
            .find(|&j| varies(j))
            .or(case_cols.first().copied())
            .ok_or_else(|| {
                MasterError::Config("the study has no case column to plot against".into())
            })?,
    };
    // The search result and the metrics (not the search's bookkeeping columns).
    let mut results: Vec<String> = Vec::new();
    if let Some(s) = &study.search {
        results.push(s.column());
        results.extend(s.at_failure.iter().map(|m| m.name.clone()));
    }
    results.extend(study.metrics.iter().map(|m| m.name.clone()));
    let y_cols: Vec<usize> = match &study.plot.y {
        Some(names) => names
            .iter()
            .map(|n| {
                col(n).ok_or_else(|| {
                    MasterError::Config(format!("[plot] y: '{n}' is not a column of the results"))
                })
            })
            .collect::<Result<_, _>>()?,
        None => results
            .iter()
            .filter_map(|n| col(n))
            .filter(|&j| rows.iter().any(|r| cell(r, j).parse::<f64>().is_ok()))
            .collect(),
    };
    if y_cols.is_empty() {
        return Err(MasterError::Config(
            "nothing numeric to plot: the study has no metric with numbers".into(),
        ));
    }
    let series_cols: Vec<usize> = case_cols
        .iter()
        .copied()
        .filter(|&j| j != x && varies(j))
        .collect();
    let ok: Vec<&Row> = rows.iter().filter(|r| r.error().is_empty()).collect();
    let mut categories: Vec<String> = Vec::new();
    let mut series: Vec<String> = Vec::new();
    let index = |list: &mut Vec<String>, v: String| match list.iter().position(|c| *c == v) {
        Some(i) => i,
        None => {
            list.push(v);
            list.len() - 1
        }
    };
    let numeric = ok.iter().all(|r| cell(r, x).parse::<f64>().is_ok());
    let mut keyed = Vec::new();
    for r in &ok {
        let c = index(&mut categories, cell(r, x).to_string());
        let label: Vec<String> = series_cols
            .iter()
            .map(|&j| format!("{}={}", header[j], cell(r, j)))
            .collect();
        let s = index(&mut series, label.join(", "));
        let xv = if numeric {
            cell(r, x).parse().expect("numeric")
        } else {
            c as f64
        };
        keyed.push((xv, s, *r));
    }
    let panels = y_cols
        .iter()
        .map(|&j| {
            let pts = keyed
                .iter()
                .filter_map(|(xv, s, r)| {
                    let y = cell(r, j).parse::<f64>().ok()?;
                    Some(Point {
                        x: *xv,
                        series: *s,
                        y,
                    })
                })
                .filter(|p| p.y.is_finite())
                .collect();
            (header[j].clone(), pts)
        })
        .collect();
    Ok(Chart {
        x: header[x].clone(),
        categories,
        numeric,
        series,
        panels,
    })
}

fn cell(r: &Row, j: usize) -> &str {
    r.cells[j].as_str()
}

/// Draws the study's results to an SVG file.
pub fn plot_study(
    study: &Study,
    header: &[String],
    rows: &[Row],
    path: &Path,
) -> Result<(), MasterError> {
    let chart = chart(study, header, rows)?;
    let err = |e: &dyn std::fmt::Display| {
        MasterError::Results(format!("plotting {}: {e}", path.display()))
    };
    let height = PANEL_HEIGHT * chart.panels.len() as u32 + 40;
    let root = SVGBackend::new(path, (WIDTH, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root
        .titled(&format!("study {}", study.name), ("sans-serif", 22))
        .map_err(|e| err(&e))?;
    let areas = root.split_evenly((chart.panels.len(), 1));
    for ((name, points), area) in chart.panels.iter().zip(areas.iter()) {
        draw_panel(&chart, name, points, area).map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// The y axis of a panel: bars start at zero; room is left at the top for the legend.
fn y_range(points: &[Point], bars: bool) -> (f64, f64) {
    let (mut lo, mut hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
            (l.min(p.y), h.max(p.y))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if bars {
        (lo, hi) = (lo.min(0.0), hi.max(0.0));
    }
    let pad = if hi > lo {
        0.08 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1.0)
    };
    (
        if bars && lo == 0.0 { 0.0 } else { lo - pad },
        hi + 2.5 * pad,
    )
}

fn draw_panel<DB: DrawingBackend>(
    chart: &Chart,
    name: &str,
    points: &[Point],
    area: &DrawingArea<DB, plotters::coord::Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let bars = !chart.numeric;
    let (x0, x1) = if bars {
        (0.0, chart.categories.len() as f64)
    } else {
        let xs = points.iter().map(|p| p.x);
        let lo = xs.clone().fold(f64::INFINITY, f64::min);
        let hi = xs.fold(f64::NEG_INFINITY, f64::max);
        if hi > lo && lo.is_finite() {
            let pad = 0.04 * (hi - lo);
            (lo - pad, hi + pad)
        } else {
            (lo - 0.5, lo + 0.5)
        }
    };
    let (y0, y1) = y_range(points, bars);
    let mut ctx = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let categories = &chart.categories;
    let label = |v: &f64| {
        if bars {
            let i = v.floor() as usize;
            let centre = (v - v.floor() - 0.5).abs() < 1e-6;
            if centre && i < categories.len() {
                categories[i].clone()
            } else {
                String::new()
            }
        } else {
            format!("{v}")
        }
    };
    let mut mesh = ctx.configure_mesh();
    mesh.x_desc(chart.x.as_str())
        .y_desc(name)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .x_label_formatter(&label);
    if bars {
        mesh.x_labels(2 * categories.len() + 1).disable_x_mesh();
    }
    mesh.draw()?;
    let n = chart.series.len().max(1);
    for s in 0..n {
        let color = Palette99::pick(s).to_rgba();
        let mine: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| p.series == s)
            .map(|p| (p.x, p.y))
            .collect();
        if mine.is_empty() {
            continue;
        }
        let legend = chart.series.get(s).cloned().unwrap_or_default();
        let drawn = if bars {
            let width = 0.8 / n as f64;
            ctx.draw_series(mine.iter().map(|&(c, y)| {
                let left = c + 0.1 + width * s as f64;
                Rectangle::new([(left, 0.0_f64.max(y0)), (left + width, y)], color.filled())
            }))?
        } else {
            let mut line = mine.clone();
            line.sort_by(|a, b| a.0.total_cmp(&b.0));
            ctx.draw_series(LineSeries::new(line, color.stroke_width(2)))?;
            ctx.draw_series(
                mine.iter()
                    .map(|&(x, y)| Circle::new((x, y), 4, color.filled())),
            )?
        };
        if !legend.is_empty() {
            drawn.label(legend).legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 14, y + 5)], color.filled())
            });
        }
    }
    if !chart.series.iter().all(String::is_empty) {
        ctx.configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bar_ranges_include_zero_and_lines_pad() {
        let pt = |x, y| Point { x, series: 0, y };
        let pts = [pt(0.0, 2.0), pt(1.0, 4.0)];
        assert_eq!(y_range(&pts, true).0, 0.0);
        let (lo, hi) = y_range(&pts, false);
        assert!(lo < 2.0 && lo > 0.0 && hi > 4.0);
        assert_eq!(y_range(&[], false), (0.0, 1.0));
    }
}
