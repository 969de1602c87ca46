//! The trade description (`trade.toml`) and the thesis's raw tables (the same schema with
//! values filled in, `models/params/lunar/thesis_tables.toml`).
//!
//! ```toml
//! name = "lunar"                         # results go to target/trade/<name>/
//! architectures = ["RB", "2BG", "4WA", "HBD"]
//! [[drm]]
//! name = "DRM1"
//! criteria = [{ name = "speed", polarity = "higher" }, { name = "a_rms", polarity = "lower" }]
//! [mass]
//! polarity = "lower"
//! [[complexity]]
//! name = "failure"
//! matrix = [[1, "1/3", 0.5, 3], [3, 1, 0.5, 4], [2, 2, 1, 2], ["1/3", 0.25, 0.5, 1]]
//! [weights]                              # optional, final level; default 1 each
//! DRM1 = 1.0
//! ```
//!
//! A pairwise entry is a number or a fraction written as a string (`"1/3"`). Unknown fields
//! are refused; errors name the file, the line and the field.

use super::ahp::Polarity;
use serde::de::{self, Deserializer};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// One criterion of a DRM.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Criterion {
    /// Name (the figure of merit), e.g. `a_rms`.
    pub name: String,
    /// Label for tables (default: the name).
    #[serde(default)]
    pub label: Option<String>,
    /// Which way is better.
    pub polarity: Polarity,
    /// Raw values, one per architecture (the thesis tables; simulations fill them otherwise).
    #[serde(default)]
    pub values: Option<Vec<f64>>,
}

/// One design reference mission's criteria.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Drm {
    /// Name, e.g. `DRM1`.
    pub name: String,
    /// Source table in the thesis, for reports.
    #[serde(default)]
    pub table: Option<String>,
    /// Its criteria.
    pub criteria: Vec<Criterion>,
}

/// The mass criterion.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Mass {
    /// Source table, for reports.
    #[serde(default)]
    pub table: Option<String>,
    /// Which way is better (lower).
    pub polarity: Polarity,
    /// Masses (kg), one per architecture.
    #[serde(default)]
    pub values: Option<Vec<f64>>,
}

/// A pairwise entry: a number or a fraction `"a/b"`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Entry(pub f64);

impl<'de> Deserialize<'de> for Entry {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Num(f64),
            Int(i64),
            Text(String),
        }
        match Raw::deserialize(d)? {
            Raw::Num(v) => Ok(Entry(v)),
            Raw::Int(v) => Ok(Entry(v as f64)),
            Raw::Text(s) => parse_fraction(&s).map(Entry).ok_or_else(|| {
                de::Error::custom(format!("`{s}` is not a number or a fraction a/b"))
            }),
        }
    }
}

/// `"a/b"` or `"a"` as a number.
pub fn parse_fraction(s: &str) -> Option<f64> {
    match s.split_once('/') {
        Some((a, b)) => {
            let (a, b): (f64, f64) = (a.trim().parse().ok()?, b.trim().parse().ok()?);
            (b != 0.0).then_some(a / b)
        }
        None => s.trim().parse().ok(),
    }
}

/// One pairwise comparison matrix of the complexity figure of merit.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Matrix {
    /// Name, e.g. `failure`.
    pub name: String,
    /// Label for tables.
    #[serde(default)]
    pub label: Option<String>,
    /// Source table, for reports.
    #[serde(default)]
    pub table: Option<String>,
    /// Row i compared with column j.
    pub matrix: Vec<Vec<Entry>>,
}

impl Matrix {
    /// The entries as numbers.
    pub fn values(&self) -> Vec<Vec<f64>> {
        self.matrix
            .iter()
            .map(|r| r.iter().map(|e| e.0).collect())
            .collect()
    }
}

/// A trade description (see the module docs).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TradeSpec {
    /// Name of the study (output folder); the thesis tables have none.
    #[serde(default)]
    pub name: Option<String>,
    /// Architectures, in column order.
    #[serde(default = "default_architectures")]
    pub architectures: Vec<String>,
    /// The DRMs.
    pub drm: Vec<Drm>,
    /// The mass criterion.
    pub mass: Mass,
    /// The complexity matrices.
    pub complexity: Vec<Matrix>,
    /// Final-level weights by row name (`DRM1`…, `mass`, `complexity`); default 1.
    #[serde(default)]
    pub weights: BTreeMap<String, f64>,
}

fn default_architectures() -> Vec<String> {
    ["RB", "2BG", "4WA", "HBD"].map(String::from).to_vec()
}

/// The thesis's raw tables, as shipped with the models.
pub const THESIS_TABLES: &str = include_str!("../../../models/params/lunar/thesis_tables.toml");

impl TradeSpec {
    /// Parses `text` read from `file`; errors name the file, line and column, and the field.
    pub fn parse(file: &str, text: &str) -> Result<Self, String> {
        let spec: TradeSpec = toml::from_str(text).map_err(|e| {
            let at = e
                .span()
                .map(|s| {
                    let line = text[..s.start].matches('\n').count() + 1;
                    let col = s.start - text[..s.start].rfind('\n').map_or(0, |i| i + 1) + 1;
                    format!(":{line}:{col}")
                })
                .unwrap_or_default();
            format!("{file}{at}: {}", e.message())
        })?;
        spec.check(file)?;
        Ok(spec)
    }

    /// Reads and parses a file.
    pub fn load(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        Self::parse(&path.display().to_string(), &text)
    }

    /// The thesis's tables.
    pub fn thesis() -> Self {
        Self::parse("models/params/lunar/thesis_tables.toml", THESIS_TABLES)
            .expect("the shipped thesis tables parse")
    }

    fn check(&self, file: &str) -> Result<(), String> {
        let n = self.architectures.len();
        let bad = |what: String| Err(format!("{file}: {what}"));
        if n < 2 {
            return bad("architectures: need at least two".into());
        }
        for d in &self.drm {
            for c in &d.criteria {
                if let Some(v) = &c.values {
                    if v.len() != n {
                        return bad(format!(
                            "drm {}.criteria {}.values: {} values for {n} architectures",
                            d.name,
                            c.name,
                            v.len()
                        ));
                    }
                }
            }
        }
        if let Some(v) = &self.mass.values {
            if v.len() != n {
                return bad(format!(
                    "mass.values: {} values for {n} architectures",
                    v.len()
                ));
            }
        }
        for m in &self.complexity {
            if m.matrix.len() != n || m.matrix.iter().any(|r| r.len() != n) {
                return bad(format!("complexity {}.matrix: must be {n} x {n}", m.name));
            }
        }
        for k in self.weights.keys() {
            if !(k == "mass" || k == "complexity" || self.drm.iter().any(|d| &d.name == k)) {
                return bad(format!("weights.{k}: names no DRM, `mass` or `complexity`"));
            }
        }
        Ok(())
    }

    /// The raw value of `drm.criterion` from these tables.
    pub fn value(&self, drm: &str, criterion: &str) -> Option<&Vec<f64>> {
        self.drm
            .iter()
            .find(|d| d.name == drm)?
            .criteria
            .iter()
            .find(|c| c.name == criterion)?
            .values
            .as_ref()
    }
}
