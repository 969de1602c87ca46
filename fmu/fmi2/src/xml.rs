//! modelDescription.xml, generated from a model's [`ModelInfo`] and variable table — the
//! one source of truth; no hand-written XML exists.
//!
//! Element order follows the FMI 2.0 schema (`fmi2ModelDescription.xsd`): CoSimulation,
//! UnitDefinitions, LogCategories, DefaultExperiment, ModelVariables, ModelStructure.
//! The GUID is a 128-bit FNV-1a hash of everything else in the document (so any change to a
//! variable, unit or flag changes it, and an unchanged model keeps it across builds).

use crate::logger::CATEGORIES;
use crate::model::{FmuModel, ModelInfo};
use crate::units::{self, Unit};
use crate::variable::{Causality, Initial, Start, VarType, Variability, Variable};
use std::fmt::Write;

/// The capability flags this layer implements (written into `<CoSimulation>`).
const CAPABILITIES: &[(&str, bool)] = &[
    ("needsExecutionTool", false),
    ("canHandleVariableCommunicationStepSize", true),
    ("canInterpolateInputs", false),
    ("canRunAsynchronuously", false),
    ("canBeInstantiatedOnlyOncePerProcess", false),
    ("canNotUseMemoryManagementFunctions", true),
    ("canGetAndSetFMUstate", true),
    ("canSerializeFMUstate", true),
    ("providesDirectionalDerivative", false),
];

/// The GUID of model `M`, `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}`.
pub fn guid<M: FmuModel>() -> String {
    guid_of(&M::INFO, M::variables())
}

/// modelDescription.xml of model `M`.
pub fn model_description_xml<M: FmuModel>() -> String {
    document(&M::INFO, M::variables())
}

/// The GUID for an info + table pair (see [`guid`]).
pub fn guid_of(info: &ModelInfo, vars: &[Variable]) -> String {
    let body = body(info, vars);
    let lo = fnv1a64(0xcbf2_9ce4_8422_2325, body.as_bytes());
    let hi = fnv1a64(lo ^ 0x9e37_79b9_7f4a_7c15, body.as_bytes());
    let h = (u128::from(hi) << 64) | u128::from(lo);
    let s = format!("{h:032x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &s[0..8],
        &s[8..12],
        &s[12..16],
        &s[16..20],
        &s[20..32]
    )
}

/// The whole document for an info + table pair.
pub fn document(info: &ModelInfo, vars: &[Variable]) -> String {
    let guid = guid_of(info, vars);
    body(info, vars).replacen("guid=\"\"", &format!("guid=\"{guid}\""), 1)
}

fn fnv1a64(seed: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(seed, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The document with an empty `guid` attribute.
fn body(info: &ModelInfo, vars: &[Variable]) -> String {
    let mut x = String::with_capacity(16 * 1024);
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{}\" guid=\"\" description=\"{}\" \
         author=\"{}\" version=\"{}\" license=\"{}\" generationTool=\"trrex-fmi2 {}\" \
         variableNamingConvention=\"structured\" numberOfEventIndicators=\"0\">",
        esc(info.model_name),
        esc(info.description),
        esc(info.author),
        esc(info.version),
        esc(info.license),
        env!("CARGO_PKG_VERSION"),
    );
    co_simulation(&mut x, info);
    unit_definitions(&mut x, vars);
    log_categories(&mut x);
    default_experiment(&mut x, info);
    model_variables(&mut x, vars);
    model_structure(&mut x, vars);
    x.push_str("</fmiModelDescription>\n");
    x
}

fn co_simulation(x: &mut String, info: &ModelInfo) {
    let _ = write!(
        x,
        "  <CoSimulation modelIdentifier=\"{}\"",
        esc(info.model_identifier)
    );
    for (name, value) in CAPABILITIES {
        let _ = write!(x, " {name}=\"{value}\"");
    }
    x.push_str("/>\n");
}

fn unit_definitions(x: &mut String, vars: &[Variable]) {
    let used: Vec<&Unit> = units::UNITS
        .iter()
        .filter(|u| vars.iter().any(|v| v.unit == Some(u.name)))
        .collect();
    if used.is_empty() {
        return;
    }
    x.push_str("  <UnitDefinitions>\n");
    for u in used {
        let _ = writeln!(x, "    <Unit name=\"{}\">", esc(u.name));
        x.push_str("      <BaseUnit");
        for (name, e) in [
            ("kg", u.base.kg),
            ("m", u.base.m),
            ("s", u.base.s),
            ("rad", u.base.rad),
        ] {
            if e != 0 {
                let _ = write!(x, " {name}=\"{e}\"");
            }
        }
        x.push_str("/>\n");
        for d in u.display_units {
            let _ = writeln!(
                x,
                "      <DisplayUnit name=\"{}\" factor=\"{}\"/>",
                esc(d.name),
                real(d.factor)
            );
        }
        x.push_str("    </Unit>\n");
    }
    x.push_str("  </UnitDefinitions>\n");
}

fn log_categories(x: &mut String) {
    x.push_str("  <LogCategories>\n");
    for (name, description) in CATEGORIES {
        let _ = writeln!(
            x,
            "    <Category name=\"{name}\" description=\"{}\"/>",
            esc(description)
        );
    }
    x.push_str("  </LogCategories>\n");
}

fn default_experiment(x: &mut String, info: &ModelInfo) {
    let d = info.default_experiment;
    let _ = write!(
        x,
        "  <DefaultExperiment startTime=\"{}\" stopTime=\"{}\" stepSize=\"{}\"",
        real(d.start_time),
        real(d.stop_time),
        real(d.step_size)
    );
    if let Some(tol) = d.tolerance {
        let _ = write!(x, " tolerance=\"{}\"", real(tol));
    }
    x.push_str("/>\n");
}

fn model_variables(x: &mut String, vars: &[Variable]) {
    x.push_str("  <ModelVariables>\n");
    for (i, v) in vars.iter().enumerate() {
        let _ = writeln!(x, "    <!-- index {} -->", i + 1);
        let _ = write!(
            x,
            "    <ScalarVariable name=\"{}\" valueReference=\"{}\"",
            esc(v.name),
            v.vr
        );
        if !v.description.is_empty() {
            let _ = write!(x, " description=\"{}\"", esc(v.description));
        }
        let _ = write!(
            x,
            " causality=\"{}\" variability=\"{}\"",
            causality(v.causality),
            variability(v.variability)
        );
        if let Some(i) = v.initial {
            let _ = write!(x, " initial=\"{}\"", initial(i));
        }
        x.push_str(">\n      ");
        type_element(x, v);
        x.push_str("\n    </ScalarVariable>\n");
    }
    x.push_str("  </ModelVariables>\n");
}

fn type_element(x: &mut String, v: &Variable) {
    let tag = v.ty.name();
    let _ = write!(x, "<{tag}");
    if let Some(u) = v.unit {
        let _ = write!(x, " unit=\"{}\"", esc(u));
    }
    if let Some(d) = v.display_unit {
        let _ = write!(x, " displayUnit=\"{}\"", esc(d));
    }
    let bound = |b: f64| match v.ty {
        VarType::Integer => format!("{}", b as i64),
        _ => real(b),
    };
    if let Some(m) = v.min {
        let _ = write!(x, " min=\"{}\"", bound(m));
    }
    if let Some(m) = v.max {
        let _ = write!(x, " max=\"{}\"", bound(m));
    }
    match v.start {
        Start::None => {}
        Start::Real(s) => {
            let _ = write!(x, " start=\"{}\"", real(s));
        }
        Start::Integer(s) => {
            let _ = write!(x, " start=\"{s}\"");
        }
        Start::Boolean(s) => {
            let _ = write!(x, " start=\"{s}\"");
        }
        Start::String(s) => {
            let _ = write!(x, " start=\"{}\"", esc(s));
        }
    }
    x.push_str("/>");
}

fn model_structure(x: &mut String, vars: &[Variable]) {
    let outputs: Vec<usize> = positions(vars, |v| v.causality == Causality::Output);
    let initial_unknowns: Vec<usize> = positions(vars, |v| {
        (v.causality == Causality::Output
            && matches!(
                v.effective_initial(),
                Some(Initial::Approx | Initial::Calculated)
            ))
            || v.causality == Causality::CalculatedParameter
    });
    x.push_str("  <ModelStructure>\n");
    unknowns(x, "Outputs", &outputs);
    unknowns(x, "InitialUnknowns", &initial_unknowns);
    x.push_str("  </ModelStructure>\n");
}

/// 1-based positions in ModelVariables (not value references) of the matching variables.
fn positions(vars: &[Variable], pick: impl Fn(&Variable) -> bool) -> Vec<usize> {
    vars.iter()
        .enumerate()
        .filter(|(_, v)| pick(v))
        .map(|(i, _)| i + 1)
        .collect()
}

fn unknowns(x: &mut String, element: &str, indices: &[usize]) {
    if indices.is_empty() {
        return;
    }
    let _ = writeln!(x, "    <{element}>");
    for i in indices {
        let _ = writeln!(x, "      <Unknown index=\"{i}\"/>");
    }
    let _ = writeln!(x, "    </{element}>");
}

fn causality(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
    }
}

fn variability(v: Variability) -> &'static str {
    match v {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

fn initial(i: Initial) -> &'static str {
    match i {
        Initial::Exact => "exact",
        Initial::Approx => "approx",
        Initial::Calculated => "calculated",
    }
}

/// A Real as XML text that parses back to the same f64 (Rust's shortest round-trip form).
fn real(v: f64) -> String {
    if v.is_finite() {
        format!("{v:?}")
    } else if v.is_nan() {
        "NaN".into()
    } else if v > 0.0 {
        "INF".into()
    } else {
        "-INF".into()
    }
}

/// Escapes text for an XML attribute.
fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' => out.push_str("&#10;"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::DefaultExperiment;

    const INFO: ModelInfo = ModelInfo {
        model_name: "t",
        model_identifier: "t",
        description: "a <test> & \"quotes\"",
        version: "1",
        author: "",
        license: "",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 1.0,
            step_size: 1e-3,
            tolerance: None,
        },
    };

    fn vars() -> Vec<Variable> {
        vec![
            Variable {
                variability: Variability::Fixed,
                start: Start::Real(0.1),
                unit: Some("rad"),
                display_unit: Some("deg"),
                ..Variable::new("beta", 7, VarType::Real, Causality::Parameter)
            },
            Variable {
                unit: Some("rad"),
                ..Variable::new("theta", 3, VarType::Real, Causality::Output)
            },
            Variable {
                start: Start::Boolean(false),
                ..Variable::new("actuate", 9, VarType::Boolean, Causality::Input)
            },
        ]
    }

    #[test]
    fn structure_uses_positions_and_guid_tracks_content() {
        let xml = document(&INFO, &vars());
        assert!(xml.contains("<Outputs>\n      <Unknown index=\"2\"/>\n    </Outputs>"));
        assert!(xml.contains("<InitialUnknowns>\n      <Unknown index=\"2\"/>"));
        assert!(xml.contains("description=\"a &lt;test&gt; &amp; &quot;quotes&quot;\""));
        assert!(xml.contains("<DisplayUnit name=\"deg\" factor=\"57.29577951308232\"/>"));
        assert!(xml.contains("<Boolean start=\"false\"/>"));
        let g = guid_of(&INFO, &vars());
        assert_eq!(g.len(), 38);
        assert!(xml.contains(&format!("guid=\"{g}\"")));
        let mut changed = vars();
        changed[0].start = Start::Real(0.2);
        assert_ne!(guid_of(&INFO, &changed), g);
        assert_eq!(guid_of(&INFO, &vars()), g);
    }

    #[test]
    fn reals_round_trip() {
        for v in [0.0, 1e-3, 57.29577951308232, -0.3937, 1e300] {
            assert_eq!(real(v).parse::<f64>().unwrap(), v);
        }
    }
}
