//! `trrex trade`: the lunar rover architecture trade of the thesis (ch. 7-8) — raw figures of
//! merit per design reference mission, row normalisation, the AHP complexity matrices, the
//! final ranking — written as CSV tables, a Markdown report and an SVG ranking.
//!
//! This is decision analysis on numbers: the runtime never links the physics. The raw values
//! come from the thesis's own tables (`--thesis-data`, shipped as
//! `models/params/lunar/thesis_tables.toml`) — the figures of merit computed from
//! `lunar_rover.fmu` runs are the other source the command is meant to have (not built yet:
//! without `--thesis-data` the command says so and stops).
//!
//! Output in `<out>/<name>/` (default `target/trade/<name>/`): `raw.csv`, `normalised.csv`,
//! `complexity.csv`, `final.csv` (each with the header `criterion,RB,2BG,4WA,HBD`; `final.csv`
//! ends with the row `score`, 0-10), `report.md` and `ranking.svg`.

pub mod ahp;
pub mod report;
pub mod spec;

use ahp::{normalise, pairwise, Normalised, Pairwise, Polarity};
use spec::TradeSpec;
use std::path::{Path, PathBuf};

/// Raw values of one criterion.
#[derive(Clone, Debug, PartialEq)]
pub struct RawRow {
    /// DRM name (`mass` for the mass row).
    pub drm: String,
    /// Criterion name.
    pub criterion: String,
    /// Label for tables.
    pub label: String,
    /// Polarity.
    pub polarity: Polarity,
    /// One value per architecture.
    pub values: Vec<f64>,
}

/// Everything the trade computes.
#[derive(Clone, Debug)]
pub struct TradeResult {
    /// Architectures, in column order.
    pub architectures: Vec<String>,
    /// Raw rows, DRM by DRM, then mass.
    pub raw: Vec<RawRow>,
    /// Per DRM: name and normalised table.
    pub drms: Vec<(String, Normalised)>,
    /// Per complexity matrix: name, label and AHP.
    pub complexity: Vec<(String, String, Pairwise)>,
    /// Total complexity per architecture (sum of the matrices' row sums; higher: simpler).
    pub complexity_total: Vec<f64>,
    /// The final level's rows (Table 8.1): name, values.
    pub final_raw: Vec<(String, Vec<f64>)>,
    /// The final level normalised (Table 8.2).
    pub final_table: Normalised,
    /// Final-level row names in order.
    pub final_names: Vec<String>,
}

/// Runs the decision analysis of `spec` with raw values from `data` (the thesis tables, or a
/// table of simulated figures of merit in the same schema).
pub fn analyse(spec: &TradeSpec, data: &TradeSpec) -> Result<TradeResult, String> {
    if spec.architectures != data.architectures {
        return Err(format!(
            "architectures differ: trade {:?}, data {:?}",
            spec.architectures, data.architectures
        ));
    }
    let mut raw = Vec::new();
    let mut drms = Vec::new();
    for d in &spec.drm {
        let mut rows = Vec::new();
        for c in &d.criteria {
            let values = c
                .values
                .clone()
                .or_else(|| data.value(&d.name, &c.name).cloned())
                .ok_or_else(|| format!("no values for {}.{} in the data", d.name, c.name))?;
            rows.push(RawRow {
                drm: d.name.clone(),
                criterion: c.name.clone(),
                label: c.label.clone().unwrap_or_else(|| c.name.clone()),
                polarity: c.polarity,
                values,
            });
        }
        let table: Vec<(&str, &[f64], Polarity, f64)> = rows
            .iter()
            .map(|r| (r.criterion.as_str(), r.values.as_slice(), r.polarity, 1.0))
            .collect();
        let n = normalise(&table).map_err(|e| format!("{}: {e}", d.name))?;
        drms.push((d.name.clone(), n));
        raw.extend(rows);
    }
    let mass = spec
        .mass
        .values
        .clone()
        .or_else(|| data.mass.values.clone())
        .ok_or("no mass values in the data")?;
    raw.push(RawRow {
        drm: "mass".into(),
        criterion: "mass".into(),
        label: "MASS [kg]".into(),
        polarity: spec.mass.polarity,
        values: mass.clone(),
    });
    let mut complexity = Vec::new();
    let mut complexity_total = vec![0.0; spec.architectures.len()];
    for m in &spec.complexity {
        let p = pairwise(&m.values()).map_err(|e| format!("complexity {}: {e}", m.name))?;
        for (t, s) in complexity_total.iter_mut().zip(&p.row_sums) {
            *t += s;
        }
        complexity.push((
            m.name.clone(),
            m.label.clone().unwrap_or_else(|| m.name.clone()),
            p,
        ));
    }
    // Table 8.1: each DRM's totals (higher is better), mass (its polarity), complexity (higher).
    let mut level: Vec<(String, Vec<f64>, Polarity)> = drms
        .iter()
        .map(|(n, t)| (n.clone(), t.totals.clone(), Polarity::Higher))
        .collect();
    level.push(("mass".into(), mass, spec.mass.polarity));
    level.push((
        "complexity".into(),
        complexity_total.clone(),
        Polarity::Higher,
    ));
    let (final_raw, final_table) = final_level(&level, &spec.weights)?;
    let final_names = level.iter().map(|r| r.0.clone()).collect();
    Ok(TradeResult {
        architectures: spec.architectures.clone(),
        raw,
        drms,
        complexity,
        complexity_total,
        final_raw,
        final_table,
        final_names,
    })
}

/// The final level (Tables 8.1-8.2) from its rows (name, values, polarity) and the weights by
/// row name (default 1): the oriented rows (a lower-is-better row as reciprocals, as Table 8.1
/// prints the mass) and the normalised table.
pub fn final_level(
    rows: &[(String, Vec<f64>, Polarity)],
    weights: &std::collections::BTreeMap<String, f64>,
) -> Result<(Vec<NamedRow>, Normalised), String> {
    let weight = |name: &str| weights.get(name).copied().unwrap_or(1.0);
    let table: Vec<(&str, &[f64], Polarity, f64)> = rows
        .iter()
        .map(|(n, v, p)| (n.as_str(), v.as_slice(), *p, weight(n)))
        .collect();
    let normalised = normalise(&table)?;
    let oriented = rows
        .iter()
        .map(|(n, v, p)| match p {
            Polarity::Higher => (n.clone(), v.clone()),
            Polarity::Lower => (n.clone(), v.iter().map(|x| 1.0 / x).collect()),
        })
        .collect();
    Ok((oriented, normalised))
}

/// A named row of values, one per architecture.
pub type NamedRow = (String, Vec<f64>);

/// Options of `trrex trade`.
#[derive(Clone, Debug)]
pub struct TradeOptions {
    /// The trade description.
    pub spec: PathBuf,
    /// Use the thesis's raw tables instead of simulations.
    pub thesis_data: bool,
    /// Parent of the output folder (default `target/trade`).
    pub out_dir: PathBuf,
}

/// Runs `trrex trade`; returns the output folder.
pub fn run(opts: &TradeOptions) -> Result<PathBuf, String> {
    let spec = TradeSpec::load(&opts.spec)?;
    if !opts.thesis_data {
        return Err(
            "running the design reference missions through lunar_rover.fmu is not available in this build; \
             use --thesis-data to run the decision analysis on the thesis's own tables"
                .into(),
        );
    }
    let data = TradeSpec::thesis();
    let result = analyse(&spec, &data)?;
    let name = spec.name.clone().unwrap_or_else(|| "trade".into());
    let dir = opts.out_dir.join(&name);
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    write_all(
        &dir,
        &spec,
        &result,
        "the thesis's raw tables (--thesis-data)",
    )?;
    Ok(dir)
}

/// Writes every output file of a trade into `dir`.
pub fn write_all(
    dir: &Path,
    spec: &TradeSpec,
    r: &TradeResult,
    source: &str,
) -> Result<(), String> {
    let w = |file: &str, text: String| {
        std::fs::write(dir.join(file), text)
            .map_err(|e| format!("{}: {e}", dir.join(file).display()))
    };
    w("raw.csv", report::raw_csv(r))?;
    w("normalised.csv", report::normalised_csv(r))?;
    w("complexity.csv", report::complexity_csv(r))?;
    w("final.csv", report::final_csv(r))?;
    w("report.md", report::markdown(spec, r, source))?;
    report::ranking_svg(&dir.join("ranking.svg"), r)
}
