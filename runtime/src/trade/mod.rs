//! `trrex trade`: the lunar rover architecture trade of the thesis (ch. 7-8) — raw figures of
//! merit per design reference mission, row normalisation, the AHP complexity matrices, the
//! final ranking — written as CSV tables, a Markdown report and an SVG ranking.
//!
//! The raw values come from one of two sources:
//! - simulations (the default): every design reference mission and search of
//!   [`campaign`] run through `lunar_rover.fmu` (`--fmu`, default
//!   `target/fmu/lunar_rover.fmu`) by the master, the FMU driven through its C API as any
//!   importer would (the runtime never links the physics); [`simulate`] holds the drivers,
//!   failure criteria and figures of merit;
//! - the thesis's own tables (`--thesis-data`, shipped as
//!   `models/params/lunar/thesis_tables.toml`).
//!
//! Output in `<out>/<name>/` (default `target/trade/<name>/`): `raw.csv`, `normalised.csv`,
//! `complexity.csv`, `final.csv` (each with the header `criterion,RB,2BG,4WA,HBD`; `final.csv`
//! ends with the row `score`, 0-10), `report.md` and `ranking.svg`; from simulations also
//! `runs.csv` (every run and how it ended), and `report.md` then sets our figures beside the
//! thesis's and says why they differ ([`compare`]).

pub mod ahp;
pub mod campaign;
pub mod compare;
pub mod report;
pub mod simulate;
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
    /// The lunar rover FMU for the simulations (default [`default_fmu`]).
    pub fmu: Option<PathBuf>,
    /// Coarse searches (a quick look, not the trade).
    pub quick: bool,
    /// Threads for the simulations (default: every core).
    pub jobs: Option<usize>,
    /// Show progress on stderr.
    pub progress: bool,
}

impl TradeOptions {
    /// The trade `spec` on the thesis data (`thesis_data`) or simulations, written under
    /// `out_dir`, everything else by default.
    pub fn new(spec: PathBuf, thesis_data: bool, out_dir: PathBuf) -> Self {
        Self {
            spec,
            thesis_data,
            out_dir,
            fmu: None,
            quick: false,
            jobs: None,
            progress: false,
        }
    }
}

/// `target/fmu/lunar_rover.fmu` of the workspace this binary was built in, if it exists there,
/// else the same path relative to the current directory.
pub fn default_fmu() -> PathBuf {
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/fmu/lunar_rover.fmu");
    if built.exists() {
        built
    } else {
        PathBuf::from("target/fmu/lunar_rover.fmu")
    }
}

/// Runs `trrex trade`; returns the output folder.
pub fn run(opts: &TradeOptions) -> Result<PathBuf, String> {
    let spec = TradeSpec::load(&opts.spec)?;
    let name = spec.name.clone().unwrap_or_else(|| "trade".into());
    let dir = opts.out_dir.join(&name);
    if opts.thesis_data {
        let result = analyse(&spec, &TradeSpec::thesis())?;
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        write_all(
            &dir,
            &spec,
            &result,
            "the thesis's raw tables (--thesis-data)",
        )?;
        return Ok(dir);
    }
    let started = std::time::Instant::now();
    let fmu_path = opts.fmu.clone().unwrap_or_else(default_fmu);
    let fmu = crate::fmi::instance::Fmu::open(&fmu_path).map_err(|e| {
        format!("{e} (the simulations need lunar_rover.fmu: `cargo xtask fmu` builds it; --thesis-data runs on the thesis's tables)")
    })?;
    let settings = campaign::Settings::new(opts.quick);
    let jobs = opts
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let show = opts.progress;
    let progress = move |done: usize, total: usize| {
        if show {
            eprintln!(
                "trrex trade: {done}/{total} searches done, {:.0} s",
                started.elapsed().as_secs_f64()
            );
        }
    };
    let sims = campaign::run(&fmu, &spec.architectures, &settings, jobs, &progress)?;
    let data = simulated_data(
        spec.architectures.clone(),
        sims.iter().map(|s| s.mass).collect(),
        |k, drm, criterion| sims[k].figure(drm, criterion),
    )?;
    let result = analyse(&spec, &data)?;
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let source = format!(
        "our own simulations through {} ({} searches)",
        fmu_path.display(),
        if opts.quick { "quick" } else { "full" }
    );
    write_all(&dir, &spec, &result, &source)?;
    let w = |file: &str, text: String| {
        std::fs::write(dir.join(file), text)
            .map_err(|e| format!("{}: {e}", dir.join(file).display()))
    };
    let mut report = std::fs::read_to_string(dir.join("report.md"))
        .map_err(|e| format!("{}: {e}", dir.join("report.md").display()))?;
    let thesis = analyse(&spec, &TradeSpec::thesis())?;
    let summaries: Vec<compare::Summary> = sims.iter().map(|x| x.summary(&settings)).collect();
    let nominal = compare::Nominal {
        drm1: settings.drm1.0,
        drm2: settings.drm2.0,
        radius: settings.target_radius,
        drm3: settings.drm3_speed,
    };
    let footer = campaign::footer(&sims, &settings, opts.quick, started);
    report.push_str(&compare::comparison(
        &spec, &data, &result, &thesis, &summaries, nominal, &footer,
    ));
    w("report.md", report)?;
    w("runs.csv", campaign::runs_csv(&sims))?;
    Ok(dir)
}

/// The simulated figures in the schema of the thesis tables, for [`analyse`]: every criterion
/// of the thesis's DRMs from `figure(architecture index, drm, criterion)`, and the masses (kg),
/// one per architecture. Used by `trrex trade` and by `cargo xtask trade` (in process).
pub fn simulated_data(
    architectures: Vec<String>,
    masses: Vec<f64>,
    figure: impl Fn(usize, &str, &str) -> Option<f64>,
) -> Result<TradeSpec, String> {
    let mut data = TradeSpec::thesis();
    for d in &mut data.drm {
        for c in &mut d.criteria {
            let values = (0..architectures.len())
                .map(|k| figure(k, &d.name, &c.name))
                .collect::<Option<Vec<f64>>>()
                .ok_or_else(|| format!("no simulated figure {}.{}", d.name, c.name))?;
            c.values = Some(values);
        }
    }
    data.architectures = architectures;
    data.mass.values = Some(masses);
    Ok(data)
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
