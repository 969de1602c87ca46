//! What the checks need to know from `modelDescription.xml`: identity (GUID, model
//! identifier), capability flags, and the variable table with causality, variability, initial
//! and start values, plus the ModelStructure indices.
//!
//! Read independently of the `trrex` importer on purpose: the conformance suite judges the
//! FMU's XML, so it must not inherit an importer's leniency (defaults filled in, unknown
//! attributes skipped). Defaults for omitted attributes follow FMI 2.0 §2.2.7.

use anyhow::Context;
use serde::Deserialize;

/// FMI base type of a scalar variable, as the C functions access it (an `<Enumeration>` is an
/// Integer): the workspace's one type enum.
pub use trrex_fmi2::types::VarType;

/// One `ScalarVariable`, with the standard's defaults applied.
#[derive(Clone, Debug)]
pub struct Variable {
    /// Structured name.
    pub name: String,
    /// Value reference.
    pub vr: u32,
    /// Base type.
    pub ty: VarType,
    /// `parameter`, `calculatedParameter`, `input`, `output`, `local`, `independent`.
    pub causality: String,
    /// `constant`, `fixed`, `tunable`, `discrete`, `continuous`.
    pub variability: String,
    /// `exact`, `approx`, `calculated`, or "" when the standard allows none.
    pub initial: String,
    /// Start value as written in the XML.
    pub start: Option<String>,
    /// `min` and `max` of a Real or Integer, when declared.
    pub min: Option<f64>,
    /// Upper bound, when declared.
    pub max: Option<f64>,
}

impl Variable {
    /// Start value as f64 (Real, Integer; Boolean as 0/1).
    pub fn start_f64(&self) -> Option<f64> {
        let s = self.start.as_deref()?;
        match s {
            "true" => Some(1.0),
            "false" => Some(0.0),
            _ => s.parse().ok(),
        }
    }
}

/// The parts of a model description the checks use.
#[derive(Clone, Debug)]
pub struct Model {
    /// `guid`.
    pub guid: String,
    /// `CoSimulation/@modelIdentifier`.
    pub model_identifier: String,
    /// `canGetAndSetFMUstate`.
    pub can_get_set_state: bool,
    /// `canSerializeFMUstate`.
    pub can_serialize_state: bool,
    /// `canNotUseMemoryManagementFunctions`.
    pub cannot_use_memory_functions: bool,
    /// `canHandleVariableCommunicationStepSize`.
    pub variable_step: bool,
    /// Whether a `ModelExchange` element exists.
    pub has_model_exchange: bool,
    /// `LogCategories/Category/@name`.
    pub log_categories: Vec<String>,
    /// Variables in document order (index i is ModelStructure index i + 1).
    pub variables: Vec<Variable>,
    /// `ModelStructure/Outputs/Unknown/@index` (1-based).
    pub outputs: Vec<usize>,
    /// `ModelStructure/InitialUnknowns/Unknown/@index` (1-based).
    pub initial_unknowns: Vec<usize>,
}

impl Model {
    /// Parses a `modelDescription.xml` text.
    pub fn parse(xml: &str) -> anyhow::Result<Self> {
        let doc: XmlDoc = quick_xml::de::from_str(xml).context("modelDescription.xml")?;
        let cs = doc
            .co_simulation
            .context("no CoSimulation element: not a co-simulation FMU")?;
        let variables = doc
            .model_variables
            .map(|mv| mv.vars)
            .unwrap_or_default()
            .into_iter()
            .map(Variable::from_xml)
            .collect::<anyhow::Result<Vec<_>>>()?;
        let structure = doc.model_structure.unwrap_or_default();
        let indices = |l: Option<XmlUnknowns>| {
            l.map(|u| u.unknowns.iter().map(|u| u.index).collect())
                .unwrap_or_default()
        };
        Ok(Self {
            guid: doc.guid,
            model_identifier: cs.model_identifier,
            can_get_set_state: cs.can_get_and_set_fmu_state.unwrap_or(false),
            can_serialize_state: cs.can_serialize_fmu_state.unwrap_or(false),
            cannot_use_memory_functions: cs
                .can_not_use_memory_management_functions
                .unwrap_or(false),
            variable_step: cs
                .can_handle_variable_communication_step_size
                .unwrap_or(false),
            has_model_exchange: doc.model_exchange.is_some(),
            log_categories: doc
                .log_categories
                .map(|c| c.categories.into_iter().map(|c| c.name).collect())
                .unwrap_or_default(),
            variables,
            outputs: indices(structure.outputs),
            initial_unknowns: indices(structure.initial_unknowns),
        })
    }

    /// The variable of that name.
    pub fn var(&self, name: &str) -> anyhow::Result<&Variable> {
        self.variables
            .iter()
            .find(|v| v.name == name)
            .with_context(|| format!("no variable `{name}` in modelDescription.xml"))
    }

    /// A value reference no variable of type `ty` uses (for "unknown reference" checks).
    pub fn unused_vr(&self, ty: VarType) -> u32 {
        let max = self
            .variables
            .iter()
            .filter(|v| v.ty == ty)
            .map(|v| v.vr)
            .max()
            .unwrap_or(0);
        max.saturating_add(1000)
    }
}

impl Variable {
    fn from_xml(x: XmlVar) -> anyhow::Result<Self> {
        let (ty, t) = match (x.real, x.integer, x.boolean, x.string, x.enumeration) {
            (Some(t), ..) => (VarType::Real, t),
            (_, Some(t), ..) => (VarType::Integer, t),
            (_, _, Some(t), ..) => (VarType::Boolean, t),
            (_, _, _, Some(t), _) => (VarType::String, t),
            (_, _, _, _, Some(t)) => (VarType::Integer, t),
            _ => anyhow::bail!("variable `{}` has no type element", x.name),
        };
        let causality = x.causality.unwrap_or_else(|| "local".into());
        let variability = x.variability.unwrap_or_else(|| {
            if ty == VarType::Real {
                "continuous".into()
            } else {
                "discrete".into()
            }
        });
        let initial = x
            .initial
            .unwrap_or_else(|| default_initial(&causality, &variability).into());
        Ok(Self {
            name: x.name,
            vr: x.value_reference,
            ty,
            causality,
            variability,
            initial,
            start: t.start,
            min: t.min,
            max: t.max,
        })
    }
}

/// FMI 2.0 §2.2.7 table of the default `initial` per (causality, variability).
fn default_initial(causality: &str, variability: &str) -> &'static str {
    match (causality, variability) {
        ("parameter", _) => "exact",
        ("calculatedParameter", _) => "calculated",
        ("input" | "independent", _) => "",
        (_, "constant") => "exact",
        _ => "calculated",
    }
}

#[derive(Deserialize)]
struct XmlDoc {
    #[serde(rename = "@guid")]
    guid: String,
    #[serde(rename = "CoSimulation")]
    co_simulation: Option<XmlCs>,
    #[serde(rename = "ModelExchange")]
    model_exchange: Option<serde::de::IgnoredAny>,
    #[serde(rename = "LogCategories")]
    log_categories: Option<XmlCategories>,
    #[serde(rename = "ModelVariables")]
    model_variables: Option<XmlVars>,
    #[serde(rename = "ModelStructure")]
    model_structure: Option<XmlStructure>,
}

#[derive(Deserialize)]
struct XmlCs {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: String,
    #[serde(rename = "@canGetAndSetFMUstate")]
    can_get_and_set_fmu_state: Option<bool>,
    #[serde(rename = "@canSerializeFMUstate")]
    can_serialize_fmu_state: Option<bool>,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    can_not_use_memory_management_functions: Option<bool>,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    can_handle_variable_communication_step_size: Option<bool>,
}

#[derive(Deserialize)]
struct XmlCategories {
    #[serde(rename = "Category", default)]
    categories: Vec<XmlCategory>,
}

#[derive(Deserialize)]
struct XmlCategory {
    #[serde(rename = "@name")]
    name: String,
}

#[derive(Deserialize)]
struct XmlVars {
    #[serde(rename = "ScalarVariable", default)]
    vars: Vec<XmlVar>,
}

#[derive(Deserialize)]
struct XmlVar {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@valueReference")]
    value_reference: u32,
    #[serde(rename = "@causality")]
    causality: Option<String>,
    #[serde(rename = "@variability")]
    variability: Option<String>,
    #[serde(rename = "@initial")]
    initial: Option<String>,
    #[serde(rename = "Real")]
    real: Option<XmlType>,
    #[serde(rename = "Integer")]
    integer: Option<XmlType>,
    #[serde(rename = "Boolean")]
    boolean: Option<XmlType>,
    #[serde(rename = "String")]
    string: Option<XmlType>,
    #[serde(rename = "Enumeration")]
    enumeration: Option<XmlType>,
}

#[derive(Deserialize)]
struct XmlType {
    #[serde(rename = "@start")]
    start: Option<String>,
    #[serde(rename = "@min")]
    min: Option<f64>,
    #[serde(rename = "@max")]
    max: Option<f64>,
}

#[derive(Deserialize, Default)]
struct XmlStructure {
    #[serde(rename = "Outputs")]
    outputs: Option<XmlUnknowns>,
    #[serde(rename = "InitialUnknowns")]
    initial_unknowns: Option<XmlUnknowns>,
}

#[derive(Deserialize)]
struct XmlUnknowns {
    #[serde(rename = "Unknown", default)]
    unknowns: Vec<XmlUnknown>,
}

#[derive(Deserialize)]
struct XmlUnknown {
    #[serde(rename = "@index")]
    index: usize,
}

/// A Real variable named "v" with the given causality, variability and initial (unit tests of
/// the rule tables).
#[cfg(test)]
pub fn test_real(causality: &str, variability: &str, initial: &str) -> Variable {
    Variable {
        name: "v".into(),
        vr: 0,
        ty: VarType::Real,
        causality: causality.into(),
        variability: variability.into(),
        initial: initial.into(),
        start: None,
        min: None,
        max: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{g}">
  <CoSimulation modelIdentifier="m" canGetAndSetFMUstate="true"/>
  <LogCategories><Category name="logAll"/></LogCategories>
  <ModelVariables>
    <ScalarVariable name="k" valueReference="0" causality="parameter" variability="fixed">
      <Real start="2.5" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="on" valueReference="0" causality="input"><Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="3"/></Outputs>
    <InitialUnknowns><Unknown index="3"/></InitialUnknowns></ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn reads_variables_with_standard_defaults() {
        let m = Model::parse(XML).unwrap();
        assert_eq!(m.guid, "{g}");
        assert!(m.can_get_set_state && !m.can_serialize_state);
        assert_eq!(m.log_categories, ["logAll"]);
        let k = m.var("k").unwrap();
        assert_eq!(
            (k.ty, k.initial.as_str(), k.min),
            (VarType::Real, "exact", Some(0.0))
        );
        assert_eq!(m.var("on").unwrap().variability, "discrete");
        assert_eq!(m.var("on").unwrap().start_f64(), Some(0.0));
        let y = m.var("y").unwrap();
        assert_eq!(
            (y.initial.as_str(), y.variability.as_str()),
            ("calculated", "continuous")
        );
        assert_eq!(
            (m.outputs.clone(), m.initial_unknowns.clone()),
            (vec![3], vec![3])
        );
        assert_eq!(m.unused_vr(VarType::Real), 1001);
    }
}
