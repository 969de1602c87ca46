//! The variable table itself (requirement 19), checked natively next to `fmpy validate`:
//! unique names, at most one independent variable, only legal (causality, variability,
//! initial) triples, and a ModelStructure that lists exactly the outputs and the initial
//! unknowns by 1-based index into ModelVariables.

use std::collections::{BTreeSet, HashSet};

use anyhow::ensure;

use super::model::{Model, Variable};
use super::Report;

/// Whether FMI 2.0 §2.2.7 allows the triple: the (causality, variability) table with its
/// cases A-F and the `initial` values each case permits ("" = attribute not allowed).
pub fn legal_triple(v: &Variable) -> bool {
    let (c, var, i) = (
        v.causality.as_str(),
        v.variability.as_str(),
        v.initial.as_str(),
    );
    let initials: &[&str] = match (c, var) {
        ("output" | "local", "constant") => &["exact"],
        ("parameter", "fixed" | "tunable") => &["exact"],
        ("calculatedParameter" | "local", "fixed" | "tunable") => &["calculated", "approx"],
        ("input", "discrete" | "continuous") => &[""],
        ("output" | "local", "discrete" | "continuous") => &["calculated", "exact", "approx"],
        ("independent", "continuous") => &[""],
        _ => return false,
    };
    initials.contains(&i)
}

/// The structure checks.
pub fn checks(report: &mut Report, model: &Model) {
    let vars = &model.variables;
    report.check("xml.unique_names", || {
        let mut seen = HashSet::new();
        let dup: Vec<_> = vars
            .iter()
            .filter(|v| !seen.insert(&v.name))
            .map(|v| &v.name)
            .collect();
        ensure!(dup.is_empty(), "duplicate names: {dup:?}");
        Ok(format!("{} variables", vars.len()))
    });
    report.check("xml.legal_triples", || {
        let bad: Vec<_> = vars
            .iter()
            .filter(|v| !legal_triple(v))
            .map(|v| {
                format!(
                    "{} ({}, {}, {:?})",
                    v.name, v.causality, v.variability, v.initial
                )
            })
            .collect();
        let independents = vars.iter().filter(|v| v.causality == "independent").count();
        ensure!(bad.is_empty(), "illegal triples: {}", bad.join(", "));
        ensure!(independents <= 1, "{independents} independent variables");
        Ok(String::new())
    });
    report.check("xml.model_structure", || {
        let index_of = |pred: &dyn Fn(&Variable) -> bool| -> BTreeSet<usize> {
            vars.iter()
                .enumerate()
                .filter(|(_, v)| pred(v))
                .map(|(i, _)| i + 1)
                .collect()
        };
        let outputs = index_of(&|v| v.causality == "output");
        let initial = index_of(&|v| {
            (v.causality == "output" && v.initial != "exact")
                || v.causality == "calculatedParameter"
        });
        let got_out: BTreeSet<usize> = model.outputs.iter().copied().collect();
        let got_init: BTreeSet<usize> = model.initial_unknowns.iter().copied().collect();
        ensure!(
            got_out == outputs && model.outputs.len() == outputs.len(),
            "Outputs lists {:?}, the outputs are at {outputs:?}",
            model.outputs
        );
        ensure!(
            got_init == initial && model.initial_unknowns.len() == initial.len(),
            "InitialUnknowns lists {:?}, expected {initial:?}",
            model.initial_unknowns
        );
        ensure!(
            model.outputs.windows(2).all(|w| w[0] < w[1])
                && model.initial_unknowns.windows(2).all(|w| w[0] < w[1]),
            "indices not in ascending order"
        );
        Ok(format!(
            "{} outputs, {} initial unknowns",
            outputs.len(),
            initial.len()
        ))
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::conformance::model::test_real as var;

    #[test]
    fn triples_follow_the_standard_table() {
        assert!(legal_triple(&var("parameter", "fixed", "exact")));
        assert!(!legal_triple(&var("parameter", "fixed", "calculated")));
        assert!(!legal_triple(&var("parameter", "continuous", "exact")));
        assert!(legal_triple(&var("input", "discrete", "")));
        assert!(!legal_triple(&var("input", "discrete", "exact")));
        assert!(legal_triple(&var("output", "continuous", "calculated")));
        assert!(!legal_triple(&var("output", "fixed", "calculated")));
        assert!(legal_triple(&var(
            "calculatedParameter",
            "tunable",
            "approx"
        )));
        assert!(!legal_triple(&var("independent", "discrete", "")));
        assert!(legal_triple(&var("local", "constant", "exact")));
    }
}
