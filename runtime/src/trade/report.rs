//! The trade's output files: CSV tables (header `criterion,<architectures>`), the Markdown
//! report and the SVG ranking.

use super::ahp::Polarity;
use super::spec::TradeSpec;
use super::TradeResult;
use plotters::prelude::*;
use std::fmt::Write;
use std::path::Path;

fn header(r: &TradeResult) -> String {
    format!("criterion,{}\n", r.architectures.join(","))
}

fn row(name: &str, v: &[f64]) -> String {
    let cells: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
    format!("{name},{}\n", cells.join(","))
}

/// `raw.csv`: every raw figure of merit (`DRM.criterion`), then `mass`.
pub fn raw_csv(r: &TradeResult) -> String {
    let mut s = header(r);
    for x in &r.raw {
        let name = if x.drm == "mass" {
            "mass".to_string()
        } else {
            format!("{}.{}", x.drm, x.criterion)
        };
        s += &row(&name, &x.values);
    }
    s
}

/// `normalised.csv`: the row-normalised values, each DRM's `total` and 0-10 `score`.
pub fn normalised_csv(r: &TradeResult) -> String {
    let mut s = header(r);
    for (drm, t) in &r.drms {
        let rows = r.raw.iter().filter(|x| &x.drm == drm);
        for (x, v) in rows.zip(&t.rows) {
            s += &row(&format!("{drm}.{}", x.criterion), v);
        }
        s += &row(&format!("{drm}.total"), &t.totals);
        s += &row(&format!("{drm}.score"), &t.scores);
    }
    s
}

/// `complexity.csv`: each matrix's row sums and 0-10 scores, then the `total`.
pub fn complexity_csv(r: &TradeResult) -> String {
    let mut s = header(r);
    for (name, _, p) in &r.complexity {
        s += &row(name, &p.row_sums);
        s += &row(&format!("{name}.score"), &p.scores);
    }
    s += &row("total", &r.complexity_total);
    s
}

/// `final.csv`: the normalised final level, `total`, and last the 0-10 `score`.
pub fn final_csv(r: &TradeResult) -> String {
    let mut s = header(r);
    for (name, v) in r.final_names.iter().zip(&r.final_table.rows) {
        s += &row(name, v);
    }
    s += &row("total", &r.final_table.totals);
    s += &row("score", &r.final_table.scores);
    s
}

fn md_table(
    out: &mut String,
    r: &TradeResult,
    first: &str,
    rows: &[(String, Vec<f64>)],
    decimals: usize,
) {
    let _ = writeln!(out, "| {first} | {} |", r.architectures.join(" | "));
    let _ = writeln!(out, "|---|{}", "---:|".repeat(r.architectures.len()));
    for (name, v) in rows {
        let cells: Vec<String> = v.iter().map(|x| format!("{x:.decimals$}")).collect();
        let _ = writeln!(out, "| {name} | {} |", cells.join(" | "));
    }
    out.push('\n');
}

/// The Markdown report: every table at the thesis's printed precision, the AHP consistency of
/// each matrix, and the ranking.
pub fn markdown(spec: &TradeSpec, r: &TradeResult, source: &str) -> String {
    let mut s = String::new();
    let name = spec.name.clone().unwrap_or_else(|| "trade".into());
    let _ = writeln!(s, "# Lunar rover architecture trade `{name}`\n");
    let _ = writeln!(s, "Raw figures of merit: {source}. Method: the lunar rover thesis's ch. 7-8 (row normalisation with every criterion turned higher-is-better, column totals scaled to 10; AHP column normalisation of the pairwise matrices; a final row-normalised level).\n");
    for (drm, t) in &r.drms {
        let raws: Vec<(String, Vec<f64>)> = r
            .raw
            .iter()
            .filter(|x| &x.drm == drm)
            .map(|x| {
                (
                    format!(
                        "{} ({})",
                        x.label,
                        if x.polarity == Polarity::Lower {
                            "lower is better"
                        } else {
                            "higher is better"
                        }
                    ),
                    x.values.clone(),
                )
            })
            .collect();
        let _ = writeln!(s, "## {drm}\n\nRaw:\n");
        md_table(&mut s, r, "criterion", &raws, 3);
        let mut norm: Vec<(String, Vec<f64>)> = raws
            .iter()
            .zip(&t.rows)
            .map(|((n, _), v)| (n.clone(), v.clone()))
            .collect();
        norm.push(("Total".into(), t.totals.clone()));
        norm.push(("Score (0-10)".into(), t.scores.clone()));
        let _ = writeln!(s, "Normalised:\n");
        md_table(&mut s, r, "criterion", &norm, 3);
    }
    let _ = writeln!(s, "## Complexity (AHP)\n");
    for (name, label, p) in &r.complexity {
        let _ = writeln!(s, "### {label} (`{name}`)\n");
        let rows: Vec<(String, Vec<f64>)> = r
            .architectures
            .iter()
            .zip(&p.normalised)
            .map(|(a, v)| (a.clone(), v.clone()))
            .collect();
        md_table(&mut s, r, "normalised", &rows, 2);
        md_table(
            &mut s,
            r,
            "",
            &[
                ("sum row".into(), p.row_sums.clone()),
                ("norm/10".into(), p.scores.clone()),
            ],
            4,
        );
        let _ = writeln!(
            s,
            "λ_max = {:.4}, consistency ratio CR = {:.3} ({}).",
            p.lambda_max,
            p.consistency_ratio,
            if p.consistency_ratio <= 0.1 {
                "acceptable, ≤ 0.10"
            } else {
                "above Saaty's 0.10: the judgements are not consistent"
            }
        );
        for &(i, j) in &p.not_reciprocal {
            let _ = writeln!(
                s,
                "Entry ({}, {}) is not the reciprocal of ({}, {}): the matrix is used as given.",
                r.architectures[i], r.architectures[j], r.architectures[j], r.architectures[i]
            );
        }
        s.push('\n');
    }
    md_table(
        &mut s,
        r,
        "total complexity",
        &[("sum".into(), r.complexity_total.clone())],
        4,
    );
    let _ = writeln!(s, "## Final ranking\n\nArchitecture comparison (each DRM's totals, reciprocal mass, total complexity):\n");
    md_table(&mut s, r, "criterion", &r.final_raw, 3);
    let mut fin: Vec<(String, Vec<f64>)> = r
        .final_names
        .iter()
        .cloned()
        .zip(r.final_table.rows.iter().cloned())
        .collect();
    fin.push(("Total".into(), r.final_table.totals.clone()));
    fin.push(("Score (0-10)".into(), r.final_table.scores.clone()));
    md_table(&mut s, r, "criterion", &fin, 2);
    let mut order: Vec<usize> = (0..r.architectures.len()).collect();
    order.sort_by(|&a, &b| r.final_table.scores[b].total_cmp(&r.final_table.scores[a]));
    let ranking: Vec<String> = order
        .iter()
        .map(|&i| format!("{} ({:.2})", r.architectures[i], r.final_table.scores[i]))
        .collect();
    let _ = writeln!(s, "Ranking: {}.", ranking.join(" > "));
    s
}

/// `ranking.svg`: the final 0-10 scores as bars.
pub fn ranking_svg(path: &Path, r: &TradeResult) -> Result<(), String> {
    let err = |e: String| format!("{}: {e}", path.display());
    let root = SVGBackend::new(path, (640, 400)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let n = r.architectures.len();
    let mut chart = ChartBuilder::on(&root)
        .caption("Final score (0-10)", ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d((0..n).into_segmented(), 0.0..10.5)
        .map_err(|e| err(e.to_string()))?;
    let names = r.architectures.clone();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_label_formatter(&|v| match v {
            SegmentValue::CenterOf(i) => names.get(*i).cloned().unwrap_or_default(),
            _ => String::new(),
        })
        .y_desc("score")
        .draw()
        .map_err(|e| err(e.to_string()))?;
    chart
        .draw_series(r.final_table.scores.iter().enumerate().map(|(i, s)| {
            let mut bar = Rectangle::new(
                [
                    (SegmentValue::Exact(i), 0.0),
                    (SegmentValue::Exact(i + 1), *s),
                ],
                BLUE.mix(0.6).filled(),
            );
            bar.set_margin(0, 0, 12, 12);
            bar
        }))
        .map_err(|e| err(e.to_string()))?;
    root.present().map_err(|e| err(e.to_string()))
}

/// A line plot of several named series `(x, y)` against time (s), one colour each: the
/// per-DRM traces of a simulated trade (acceleration, pitch or roll, power).
pub fn trace_svg(
    path: &Path,
    title: &str,
    y_label: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<(), String> {
    let err = |e: String| format!("{}: {e}", path.display());
    let points = series.iter().flat_map(|(_, p)| p.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in points.filter(|(x, y)| x.is_finite() && y.is_finite()) {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 >= x1 {
        (x0, x1) = (0.0, 1.0);
    }
    if y0 >= y1 {
        (y0, y1) = (y0.min(0.0) - 1.0, y1.max(0.0) + 1.0);
    }
    let pad = 0.05 * (y1 - y0);
    let root = SVGBackend::new(path, (800, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(35)
        .y_label_area_size(55)
        .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("time since the drive command [s]")
        .y_desc(y_label)
        .draw()
        .map_err(|e| err(e.to_string()))?;
    for (k, (name, pts)) in series.iter().enumerate() {
        let colour = Palette99::pick(k).to_rgba();
        chart
            .draw_series(LineSeries::new(
                pts.iter()
                    .copied()
                    .filter(|(x, y)| x.is_finite() && y.is_finite()),
                colour.stroke_width(1),
            ))
            .map_err(|e| err(e.to_string()))?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(e.to_string()))?;
    root.present().map_err(|e| err(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each series is drawn as one more polyline (and a legend line) with its name in the
    /// legend; points that are not finite are left out rather than breaking the plot.
    #[test]
    fn trace_svg_draws_each_series_with_its_name() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("power.svg");
        let hbd = ("HBD".to_string(), vec![(0.0, 3.0), (2.0, 4.0)]);
        // Inside HBD's ranges, so both plots have the same axes and grid.
        let rb = (
            "RB".to_string(),
            vec![(0.5, 3.2), (1.0, 3.5), (1.5, f64::NAN)],
        );
        let polylines = |series: &[(String, Vec<(f64, f64)>)]| {
            trace_svg(&path, "DRM1: power", "power [W]", series).unwrap();
            let svg = std::fs::read_to_string(&path).unwrap();
            (svg.matches("<polyline").count(), svg)
        };
        let (one, _) = polylines(std::slice::from_ref(&hbd));
        let (two, svg) = polylines(&[hbd.clone(), rb]);
        assert_eq!(two, one + 2, "a line and a legend line per series");
        for text in ["DRM1: power", "power [W]", "RB\n</text>", "HBD\n</text>"] {
            assert!(svg.contains(text), "{text} missing");
        }
        // Nothing finite at all: an empty frame, not an error.
        let empty = vec![("RB".to_string(), vec![(f64::NAN, f64::NAN)])];
        trace_svg(&path, "empty", "y", &empty).unwrap();
    }
}
