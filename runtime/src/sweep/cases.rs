//! The cases of a study, from the `[cases]` table: a Cartesian `grid`, a `zip` of equal-length
//! lists, a `csv` file of cases, and `random` samples from stated distributions with a seed.
//! Blocks combine as a product, `csv` outermost, then `zip`, `grid`, `random` innermost (so
//! every grid point sees the same random samples: common random numbers between designs).
//! Within a grid the first key varies slowest, as in nested loops written in file order.

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;

use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, LogNormal, Normal, Triangular};
use toml::Spanned;

use super::location::Source;
use super::value::CaseValue;
use crate::error::MasterError;

/// A TOML table whose entries keep their spans.
pub type SpannedTable = BTreeMap<Spanned<String>, Spanned<toml::Value>>;

/// The entries of a spanned table in file order (toml's deserializer sorts them by key).
pub fn in_file_order<V>(table: &BTreeMap<Spanned<String>, V>) -> Vec<(&Spanned<String>, &V)> {
    let mut entries: Vec<_> = table.iter().collect();
    entries.sort_by_key(|(k, _)| k.span().start);
    entries
}

/// The raw `[cases]` table.
#[derive(serde::Deserialize, Default, Debug)]
#[serde(deny_unknown_fields)]
pub struct RawCases {
    /// Cartesian product of lists.
    #[serde(default)]
    pub grid: SpannedTable,
    /// Lists of one length, taken element by element.
    #[serde(default)]
    pub zip: SpannedTable,
    /// A CSV file (header: names), one case per row; relative to the study file.
    pub csv: Option<Spanned<String>>,
    /// `samples`, `seed` and one distribution per name.
    #[serde(default)]
    pub random: SpannedTable,
}

/// Generated cases: column names (with the span that defined each) and one row per case.
#[derive(Debug, Default)]
pub struct CaseTable {
    /// Names of the case columns, in order.
    pub names: Vec<String>,
    /// Where each name was defined (for messages), as (span, dotted key).
    pub origins: Vec<(Range<usize>, String)>,
    /// The cases, each with one value per name.
    pub rows: Vec<Vec<CaseValue>>,
}

impl CaseTable {
    /// One case with no values.
    fn unit() -> Self {
        Self {
            rows: vec![Vec::new()],
            ..Default::default()
        }
    }

    /// The product of two tables: `self` varies slowest.
    fn product(self, inner: CaseTable, src: &Source) -> Result<CaseTable, MasterError> {
        for (i, n) in inner.names.iter().enumerate() {
            if let Some(j) = self.names.iter().position(|m| m == n) {
                let (span, key) = &inner.origins[i];
                return Err(src.key_error(
                    span.clone(),
                    key,
                    format!("'{n}' is already set by `{}`", self.origins[j].1),
                ));
            }
        }
        let mut rows = Vec::with_capacity(self.rows.len() * inner.rows.len());
        for a in &self.rows {
            for b in &inner.rows {
                rows.push(a.iter().chain(b).cloned().collect());
            }
        }
        let mut names = self.names;
        names.extend(inner.names);
        let mut origins = self.origins;
        origins.extend(inner.origins);
        Ok(CaseTable {
            names,
            origins,
            rows,
        })
    }
}

/// Builds every case of the study (values still untyped: checked against the FMU later).
pub fn generate(raw: &RawCases, src: &Source, dir: &Path) -> Result<CaseTable, MasterError> {
    let mut table = CaseTable::unit();
    if let Some(csv) = &raw.csv {
        table = table.product(from_csv(csv, src, dir)?, src)?;
    }
    if !raw.zip.is_empty() {
        table = table.product(zipped(&raw.zip, src)?, src)?;
    }
    if !raw.grid.is_empty() {
        table = table.product(grid(&raw.grid, src)?, src)?;
    }
    if !raw.random.is_empty() {
        table = table.product(random(&raw.random, src)?, src)?;
    }
    Ok(table)
}

/// The list of values of a `grid` or `zip` entry.
fn list(
    key: &Spanned<String>,
    value: &Spanned<toml::Value>,
    block: &str,
    src: &Source,
) -> Result<Vec<CaseValue>, MasterError> {
    let dotted = format!("cases.{block}.{}", key.get_ref());
    let err = |m: String| src.key_error(value.span(), &dotted, m);
    let toml::Value::Array(items) = value.get_ref() else {
        return Err(err(format!(
            "expected a list of values, found {}",
            value.get_ref().type_str()
        )));
    };
    if items.is_empty() {
        return Err(err("the list is empty".into()));
    }
    items
        .iter()
        .enumerate()
        .map(|(i, v)| CaseValue::from_toml(v).map_err(|e| err(format!("element {}: {e}", i + 1))))
        .collect()
}

fn grid(table: &SpannedTable, src: &Source) -> Result<CaseTable, MasterError> {
    let mut out = CaseTable::unit();
    for (key, value) in in_file_order(table) {
        let values = list(key, value, "grid", src)?;
        let axis = CaseTable {
            names: vec![key.get_ref().clone()],
            origins: vec![(key.span(), format!("cases.grid.{}", key.get_ref()))],
            rows: values.into_iter().map(|v| vec![v]).collect(),
        };
        out = out.product(axis, src)?;
    }
    Ok(out)
}

fn zipped(table: &SpannedTable, src: &Source) -> Result<CaseTable, MasterError> {
    let mut out = CaseTable::default();
    let mut first: Option<(String, usize)> = None;
    for (key, value) in in_file_order(table) {
        let values = list(key, value, "zip", src)?;
        match &first {
            None => {
                first = Some((key.get_ref().clone(), values.len()));
                out.rows = vec![Vec::new(); values.len()];
            }
            Some((name, n)) if *n != values.len() => {
                return Err(src.key_error(
                    value.span(),
                    &format!("cases.zip.{}", key.get_ref()),
                    format!(
                        "{} values, but `cases.zip.{name}` has {n}: zipped lists must be of one length",
                        values.len()
                    ),
                ));
            }
            Some(_) => {}
        }
        out.names.push(key.get_ref().clone());
        out.origins
            .push((key.span(), format!("cases.zip.{}", key.get_ref())));
        for (row, v) in out.rows.iter_mut().zip(values) {
            row.push(v);
        }
    }
    Ok(out)
}

fn from_csv(path: &Spanned<String>, src: &Source, dir: &Path) -> Result<CaseTable, MasterError> {
    let file = dir.join(path.get_ref());
    let err = |m: String| src.key_error(path.span(), "cases.csv", m);
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_path(&file)
        .map_err(|e| err(format!("cannot read {}: {e}", file.display())))?;
    let names: Vec<String> = reader
        .headers()
        .map_err(|e| err(format!("{}: {e}", file.display())))?
        .iter()
        .map(str::to_string)
        .collect();
    if names.is_empty() || names.iter().any(String::is_empty) {
        return Err(err(format!(
            "{}: the header must name every column",
            file.display()
        )));
    }
    let mut rows = Vec::new();
    for (i, record) in reader.records().enumerate() {
        let record = record.map_err(|e| err(format!("{}: {e}", file.display())))?;
        if record.len() != names.len() {
            return Err(err(format!(
                "{} row {}: {} cells for {} columns",
                file.display(),
                i + 2,
                record.len(),
                names.len()
            )));
        }
        rows.push(record.iter().map(CaseValue::from_csv_cell).collect());
    }
    if rows.is_empty() {
        return Err(err(format!("{}: no cases", file.display())));
    }
    let origins = names
        .iter()
        .map(|n| (path.span(), format!("cases.csv ({n})")))
        .collect();
    Ok(CaseTable {
        names,
        origins,
        rows,
    })
}

/// One distribution of a `random` block.
#[derive(Debug)]
enum Dist {
    Uniform(f64, f64),
    Normal(Normal<f64>),
    LogNormal(LogNormal<f64>),
    Triangular(Triangular<f64>),
    Integer(i64, i64),
    Choice(Vec<CaseValue>),
}

impl Dist {
    fn sample(&self, rng: &mut rand_chacha::ChaCha8Rng) -> CaseValue {
        match self {
            Dist::Uniform(a, b) => CaseValue::Real(rng.random_range(*a..*b)),
            Dist::Normal(d) => CaseValue::Real(d.sample(rng)),
            Dist::LogNormal(d) => CaseValue::Real(d.sample(rng)),
            Dist::Triangular(d) => CaseValue::Real(d.sample(rng)),
            Dist::Integer(a, b) => CaseValue::Integer(rng.random_range(*a..=*b)),
            Dist::Choice(v) => v[rng.random_range(0..v.len())].clone(),
        }
    }
}

const DISTRIBUTIONS: &str =
    "uniform = [lo, hi], normal = [mean, sd], lognormal = [mean, sd] (of the log), \
     triangular = [min, mode, max], integer = [lo, hi] (inclusive) or choice = [values]";

/// A distribution from `{ normal = [0.5, 0.05] }`.
fn dist(value: &toml::Value) -> Result<Dist, String> {
    let toml::Value::Table(t) = value else {
        return Err(format!("expected one of {DISTRIBUTIONS}"));
    };
    let [(kind, args)] = t.iter().collect::<Vec<_>>()[..] else {
        return Err(format!("expected exactly one of {DISTRIBUTIONS}"));
    };
    let toml::Value::Array(args) = args else {
        return Err(format!("`{kind}` takes a list"));
    };
    let nums = |n: usize| -> Result<Vec<f64>, String> {
        let v: Option<Vec<f64>> = args
            .iter()
            .map(|a| a.as_float().or_else(|| a.as_integer().map(|i| i as f64)))
            .collect();
        match v {
            Some(v) if v.len() == n && v.iter().all(|x| x.is_finite()) => Ok(v),
            _ => Err(format!("`{kind}` takes {n} finite numbers")),
        }
    };
    let bad = |e: &dyn std::fmt::Display| format!("`{kind}`: {e}");
    Ok(match kind.as_str() {
        "uniform" => {
            let v = nums(2)?;
            if v[0] >= v[1] {
                return Err(format!(
                    "`uniform` needs lo < hi, got {} and {}",
                    v[0], v[1]
                ));
            }
            Dist::Uniform(v[0], v[1])
        }
        "normal" => {
            let v = positive_sd(kind, nums(2)?)?;
            Dist::Normal(Normal::new(v[0], v[1]).map_err(|e| bad(&e))?)
        }
        "lognormal" => {
            let v = positive_sd(kind, nums(2)?)?;
            Dist::LogNormal(LogNormal::new(v[0], v[1]).map_err(|e| bad(&e))?)
        }
        "triangular" => {
            let v = nums(3)?;
            Dist::Triangular(Triangular::new(v[0], v[2], v[1]).map_err(|e| bad(&e))?)
        }
        "integer" => {
            let v: Option<Vec<i64>> = args.iter().map(toml::Value::as_integer).collect();
            match v.as_deref() {
                Some([a, b]) if a <= b => Dist::Integer(*a, *b),
                _ => return Err("`integer` takes two integers lo ≤ hi".into()),
            }
        }
        "choice" => {
            if args.is_empty() {
                return Err("`choice` needs at least one value".into());
            }
            let v: Result<Vec<CaseValue>, String> = args.iter().map(CaseValue::from_toml).collect();
            Dist::Choice(v?)
        }
        other => {
            return Err(format!(
                "unknown distribution `{other}`: use {DISTRIBUTIONS}"
            ))
        }
    })
}

/// `[mean, sd]` with sd > 0 (rand_distr takes a negative sd and mirrors the samples, which
/// hides a typo; a zero sd is a constant, which belongs in `[parameters]`).
fn positive_sd(kind: &str, v: Vec<f64>) -> Result<Vec<f64>, String> {
    if v[1] > 0.0 {
        Ok(v)
    } else {
        Err(format!("`{kind}` needs sd > 0, got {}", v[1]))
    }
}

fn random(table: &SpannedTable, src: &Source) -> Result<CaseTable, MasterError> {
    let setting = |name: &str| -> Result<Option<u64>, MasterError> {
        match table.get(name) {
            None => Ok(None),
            Some(v) => v
                .get_ref()
                .as_integer()
                .and_then(|i| u64::try_from(i).ok())
                .map(Some)
                .ok_or_else(|| {
                    src.key_error(
                        v.span(),
                        &format!("cases.random.{name}"),
                        "expected a non-negative integer",
                    )
                }),
        }
    };
    let first = table.keys().map(|k| k.span()).min_by_key(|s| s.start);
    let missing = |what: &str| {
        src.key_error(
            first.clone().unwrap_or(0..0),
            "cases.random",
            format!("`{what}` is required (number of samples and the random seed)"),
        )
    };
    let samples = setting("samples")?.ok_or_else(|| missing("samples"))?;
    let seed = setting("seed")?.ok_or_else(|| missing("seed"))?;
    if samples == 0 || samples > 10_000_000 {
        return Err(missing("samples between 1 and 10 000 000"));
    }
    let mut out = CaseTable::default();
    let mut dists = Vec::new();
    for (key, value) in in_file_order(table) {
        if matches!(key.get_ref().as_str(), "samples" | "seed") {
            continue;
        }
        let dotted = format!("cases.random.{}", key.get_ref());
        let d = dist(value.get_ref()).map_err(|e| src.key_error(value.span(), &dotted, e))?;
        dists.push(d);
        out.names.push(key.get_ref().clone());
        out.origins.push((key.span(), dotted));
    }
    if dists.is_empty() {
        return Err(missing("at least one distribution"));
    }
    // ChaCha8 is value-stable (the same seed gives the same stream on every platform and
    // version of rand_chacha); samples are drawn case by case, names in file order.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    out.rows = (0..samples)
        .map(|_| dists.iter().map(|d| d.sample(&mut rng)).collect())
        .collect();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cases(text: &str) -> Result<CaseTable, MasterError> {
        #[derive(serde::Deserialize)]
        struct F {
            cases: RawCases,
        }
        let src = Source {
            name: "s.toml".into(),
            text: text.into(),
        };
        let f: F = toml::from_str(text).map_err(|e| src.toml_error(&e))?;
        generate(&f.cases, &src, Path::new("."))
    }

    #[test]
    fn grids_follow_file_order_first_key_slowest() {
        let t = cases("[cases.grid]\nzeta = [1, 2]\nalpha = [\"a\", \"b\", \"c\"]\n").unwrap();
        assert_eq!(t.names, ["zeta", "alpha"]);
        assert_eq!(t.rows.len(), 6);
        assert_eq!(
            t.rows[1],
            [CaseValue::Integer(1), CaseValue::String("b".into())]
        );
        assert_eq!(t.rows[3][0], CaseValue::Integer(2));
    }

    #[test]
    fn zip_then_grid_then_random_combine_as_a_product() {
        let text =
            "[cases]\nzip = { lx = [0.1, 0.2], mL = [1.0, 2.0] }\ngrid = { Crr = [0.01, 0.02] }\n\
                    [cases.random]\nsamples = 3\nseed = 5\nmu_s = { uniform = [0.4, 0.6] }\n";
        let t = cases(text).unwrap();
        assert_eq!(t.names, ["lx", "mL", "Crr", "mu_s"]);
        assert_eq!(t.rows.len(), 2 * 2 * 3);
        // The same samples for every design and surface (common random numbers).
        assert_eq!(t.rows[0][3], t.rows[9][3]);
        assert_ne!(t.rows[0][3], t.rows[1][3]);
        assert!(t
            .rows
            .iter()
            .all(|r| (0.4..0.6).contains(&r[3].as_f64().unwrap())));
        // Same seed, same samples.
        assert_eq!(cases(text).unwrap().rows, t.rows);
    }

    #[test]
    fn every_distribution_samples_in_its_support() {
        let text = "[cases.random]\nsamples = 200\nseed = 1\nn = { normal = [10, 1] }\n\
                    l = { lognormal = [0, 0.5] }\ntr = { triangular = [1, 2, 4] }\n\
                    i = { integer = [1, 3] }\nc = { choice = [\"a\", \"b\"] }\n";
        let t = cases(text).unwrap();
        let col = |j: usize| t.rows.iter().map(move |r| r[j].clone());
        let mean: f64 = col(0).map(|v| v.as_f64().unwrap()).sum::<f64>() / 200.0;
        assert!((mean - 10.0).abs() < 0.3, "{mean}");
        assert!(col(1).all(|v| v.as_f64().unwrap() > 0.0));
        assert!(col(2).all(|v| (1.0..=4.0).contains(&v.as_f64().unwrap())));
        let ints: Vec<i64> = col(3)
            .map(|v| match v {
                CaseValue::Integer(i) => i,
                other => panic!("{other:?}"),
            })
            .collect();
        assert!(ints.contains(&1) && ints.contains(&3) && ints.iter().all(|i| (1..=3).contains(i)));
        assert!(col(4).any(|v| v == CaseValue::String("b".into())));
    }

    #[test]
    fn bad_blocks_name_the_key_and_line() {
        let e = cases("[cases.zip]\na = [1, 2]\nb = [1]\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("s.toml:3:5: key `cases.zip.b`: 1 values"),
            "{e}"
        );
        let e = cases("[cases.grid]\na = 3\n").unwrap_err().to_string();
        assert!(
            e.contains("s.toml:2:5: key `cases.grid.a`: expected a list"),
            "{e}"
        );
        let e = cases("[cases.random]\nseed = 1\nx = { uniform = [1, 0] }\nsamples = 2\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(":3:5: key `cases.random.x`: `uniform` needs lo < hi"),
            "{e}"
        );
        let e = cases("[cases.random]\nseed = 1\nx = { gauss = [1, 0] }\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("`samples` is required"), "{e}");
        for (dist, why) in [
            ("normal = [0.5, -0.05]", "`normal` needs sd > 0, got -0.05"),
            ("lognormal = [0.0, 0]", "`lognormal` needs sd > 0, got 0"),
            ("triangular = [0.0, 2.0, 1.0]", "`triangular`:"),
        ] {
            let e = cases(&format!(
                "[cases.random]\nsamples = 2\nseed = 1\nx = {{ {dist} }}\n"
            ))
            .unwrap_err()
            .to_string();
            assert!(
                e.contains(&format!(":4:5: key `cases.random.x`: {why}")),
                "{e}"
            );
        }
        let e = cases("[cases]\nzip = { a = [1] }\ngrid = { a = [2] }\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("'a' is already set by `cases.zip.a`"), "{e}");
        let e = cases("[cases]\ngrdi = { a = [2] }\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("s.toml:2:1: key `cases.grdi`: unknown field `grdi`"),
            "{e}"
        );
    }
}
