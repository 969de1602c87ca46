//! `modelDescription.xml` of an FMI 2.0 co-simulation FMU, read into typed Rust values.
//!
//! # Why our own serde structs and not `fmi-schema` / `fmi-rs`
//! `fmi-schema` (rust-fmi) reads FMI 2 XML through hard-xml derives and rejects unknown
//! attributes; real FMUs carry vendor attributes and annotations, so one strict reader breaks
//! on files every other tool opens. `fmi-rs` downloads sources at build time for its schema
//! feature, which an offline build cannot do. An importer needs a few dozen attributes, and
//! quick-xml's serde support reads them into plain structs while ignoring everything it does
//! not know, so we keep our own: two layers, the serde mirror of the XML (`raw`, tolerant) and
//! the checked model ([`ModelDescription`], [`Variable`]) that the rest of the runtime uses.
//!
//! What is refused, with a message naming the element or variable: `fmiVersion` other than
//! `"2.0"`, no `<CoSimulation>` element, an empty GUID or model identifier, a variable without
//! exactly one type element, duplicate variable names, start values that do not parse as the
//! variable's type, ModelStructure indices outside `ModelVariables`.

use std::collections::HashMap;
use std::path::Path;

use serde::Deserialize;

use crate::error::FmuError;

/// FMI 2.0 causality of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize, Default)]
#[serde(rename_all = "camelCase")]
pub enum Causality {
    /// Independent parameter, set before initialization.
    Parameter,
    /// Parameter computed from other parameters.
    CalculatedParameter,
    /// Input from outside the FMU.
    Input,
    /// Output to the outside.
    Output,
    /// Internal variable (the default).
    #[default]
    Local,
    /// The independent variable (time).
    Independent,
}

/// FMI 2.0 variability of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize, Default)]
#[serde(rename_all = "camelCase")]
pub enum Variability {
    /// Never changes.
    Constant,
    /// Fixed after initialization.
    Fixed,
    /// May change at event points (settable between steps for parameters).
    Tunable,
    /// Changes only at events.
    Discrete,
    /// Changes continuously (the default; Real only).
    #[default]
    Continuous,
}

/// FMI 2.0 `initial` attribute.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Initial {
    /// The start value is used as is.
    Exact,
    /// The start value is a guess the FMU may change during initialization.
    Approx,
    /// Computed during initialization.
    Calculated,
}

/// Base type of a variable as the FMI functions access it: the workspace's one type enum
/// (`trrex_fmi2::types`, shared with the exporter like the C types). An `<Enumeration>` is an
/// Integer ([`Variable::enumeration`] tells them apart).
pub use trrex_fmi2::types::VarType;

/// A typed value (start values, parameter values given by the user).
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// Real value.
    Real(f64),
    /// Integer or Enumeration value.
    Integer(i32),
    /// Boolean value.
    Boolean(bool),
    /// String value.
    String(String),
}

impl Value {
    /// Parses `text` as a value of type `ty` (Booleans: `true/false/1/0`).
    pub fn parse(ty: VarType, text: &str) -> Result<Value, String> {
        let t = text.trim();
        match ty {
            VarType::Real => t
                .parse::<f64>()
                .map(Value::Real)
                .map_err(|_| format!("'{text}' is not a Real number")),
            VarType::Integer => t
                .parse::<i32>()
                .map(Value::Integer)
                .map_err(|_| format!("'{text}' is not a 32-bit Integer")),
            VarType::Boolean => match t {
                "true" | "1" => Ok(Value::Boolean(true)),
                "false" | "0" => Ok(Value::Boolean(false)),
                _ => Err(format!("'{text}' is not a Boolean (true/false/1/0)")),
            },
            VarType::String => Ok(Value::String(text.to_string())),
        }
    }
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Real(x) => write!(f, "{x}"),
            Value::Integer(i) => write!(f, "{i}"),
            Value::Boolean(b) => write!(f, "{b}"),
            Value::String(s) => write!(f, "{s:?}"),
        }
    }
}

/// One `<ScalarVariable>`, checked.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// Name (structured naming: `leg[1].gamma`).
    pub name: String,
    /// Value reference.
    pub vr: u32,
    /// Description, if any.
    pub description: Option<String>,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// `initial`, if given.
    pub initial: Option<Initial>,
    /// Base type.
    pub ty: VarType,
    /// Declared as `<Enumeration>` (an Integer to the FMI functions).
    pub enumeration: bool,
    /// Declared type name (`TypeDefinitions/SimpleType`), if any.
    pub declared_type: Option<String>,
    /// Start value, if any.
    pub start: Option<Value>,
    /// Unit (from the variable or its declared type), Real only.
    pub unit: Option<String>,
    /// Display unit (from the variable or its declared type), Real only.
    pub display_unit: Option<String>,
    /// Minimum, if given.
    pub min: Option<f64>,
    /// Maximum, if given.
    pub max: Option<f64>,
}

impl Variable {
    /// The type element's name: `Real`, `Integer`, `Boolean`, `String` or `Enumeration`.
    pub fn type_name(&self) -> &'static str {
        if self.enumeration {
            "Enumeration"
        } else {
            self.ty.name()
        }
    }

    /// Whether the master may write it after initialization (input or tunable parameter).
    pub fn settable_in_step_mode(&self) -> bool {
        self.causality == Causality::Input
            || (self.causality == Causality::Parameter && self.variability == Variability::Tunable)
    }

    /// Whether it may be given a value before initialization (FMI 2.0 §3.2.3 / §4.2.4: a
    /// variable with a start value and `initial` exact/approx, or an input).
    pub fn settable_before_init(&self) -> bool {
        self.variability != Variability::Constant
            && (self.causality == Causality::Input
                || (self.start.is_some()
                    && self.causality != Causality::CalculatedParameter
                    && self.causality != Causality::Independent))
    }
}

/// `<CoSimulation>`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct CoSimulation {
    /// `modelIdentifier`: stem of the binary.
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    /// `needsExecutionTool`.
    #[serde(rename = "@needsExecutionTool", default)]
    pub needs_execution_tool: bool,
    /// `canHandleVariableCommunicationStepSize`.
    #[serde(rename = "@canHandleVariableCommunicationStepSize", default)]
    pub can_handle_variable_communication_step_size: bool,
    /// `canInterpolateInputs`.
    #[serde(rename = "@canInterpolateInputs", default)]
    pub can_interpolate_inputs: bool,
    /// `maxOutputDerivativeOrder`.
    #[serde(rename = "@maxOutputDerivativeOrder", default)]
    pub max_output_derivative_order: u32,
    /// `canRunAsynchronuously` (sic, the standard's spelling).
    #[serde(rename = "@canRunAsynchronuously", default)]
    pub can_run_asynchronuously: bool,
    /// `canBeInstantiatedOnlyOncePerProcess`.
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess", default)]
    pub can_be_instantiated_only_once_per_process: bool,
    /// `canNotUseMemoryManagementFunctions`.
    #[serde(rename = "@canNotUseMemoryManagementFunctions", default)]
    pub can_not_use_memory_management_functions: bool,
    /// `canGetAndSetFMUstate`.
    #[serde(rename = "@canGetAndSetFMUstate", default)]
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUstate`.
    #[serde(rename = "@canSerializeFMUstate", default)]
    pub can_serialize_fmu_state: bool,
    /// `providesDirectionalDerivative`.
    #[serde(rename = "@providesDirectionalDerivative", default)]
    pub provides_directional_derivative: bool,
}

/// `<DisplayUnit>` of a unit: value_display = factor·value + offset.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct DisplayUnit {
    /// Name (e.g. `deg`).
    #[serde(rename = "@name")]
    pub name: String,
    /// Factor.
    #[serde(rename = "@factor", default = "one")]
    pub factor: f64,
    /// Offset.
    #[serde(rename = "@offset", default)]
    pub offset: f64,
}

fn one() -> f64 {
    1.0
}

/// `<Unit>` of `UnitDefinitions`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct Unit {
    /// Name (e.g. `rad/s`).
    #[serde(rename = "@name")]
    pub name: String,
    /// Display units.
    #[serde(rename = "DisplayUnit", default)]
    pub display_units: Vec<DisplayUnit>,
}

/// `<Category>` of `LogCategories`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct LogCategory {
    /// Name.
    #[serde(rename = "@name")]
    pub name: String,
    /// Description.
    #[serde(rename = "@description", default)]
    pub description: Option<String>,
}

/// `<DefaultExperiment>`.
#[derive(Clone, Debug, PartialEq, Deserialize, Default)]
pub struct DefaultExperiment {
    /// Start time, s.
    #[serde(rename = "@startTime", default)]
    pub start_time: Option<f64>,
    /// Stop time, s.
    #[serde(rename = "@stopTime", default)]
    pub stop_time: Option<f64>,
    /// Relative tolerance.
    #[serde(rename = "@tolerance", default)]
    pub tolerance: Option<f64>,
    /// Suggested communication step, s.
    #[serde(rename = "@stepSize", default)]
    pub step_size: Option<f64>,
}

/// One `<SimpleType>` of `TypeDefinitions`, reduced to what variables inherit.
#[derive(Clone, Debug, PartialEq)]
pub struct SimpleType {
    /// Name.
    pub name: String,
    /// Base type.
    pub ty: VarType,
    /// An `<Enumeration>` type.
    pub enumeration: bool,
    /// Unit, Real only.
    pub unit: Option<String>,
    /// Display unit, Real only.
    pub display_unit: Option<String>,
    /// Minimum.
    pub min: Option<f64>,
    /// Maximum.
    pub max: Option<f64>,
}

/// `<Unknown>` of ModelStructure: 1-based index into ModelVariables and its dependencies.
#[derive(Clone, Debug, PartialEq)]
pub struct Unknown {
    /// 1-based index of the variable in `ModelVariables`.
    pub index: usize,
    /// 1-based indices it depends on (`None`: dependencies not declared, i.e. all).
    pub dependencies: Option<Vec<usize>>,
}

/// `<ModelStructure>`.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ModelStructure {
    /// Outputs.
    pub outputs: Vec<Unknown>,
    /// Derivatives.
    pub derivatives: Vec<Unknown>,
    /// Initial unknowns.
    pub initial_unknowns: Vec<Unknown>,
}

/// A checked FMI 2.0 co-simulation model description.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelDescription {
    /// `fmiVersion` (always `"2.0"` once checked).
    pub fmi_version: String,
    /// `modelName`.
    pub model_name: String,
    /// `guid`.
    pub guid: String,
    /// `description`.
    pub description: Option<String>,
    /// `generationTool`.
    pub generation_tool: Option<String>,
    /// `variableNamingConvention` (`flat` when absent).
    pub variable_naming_convention: String,
    /// The co-simulation interface.
    pub co_simulation: CoSimulation,
    /// Whether a `<ModelExchange>` interface is declared too (not used by this importer).
    pub has_model_exchange: bool,
    /// Units.
    pub units: Vec<Unit>,
    /// Type definitions.
    pub types: Vec<SimpleType>,
    /// Log categories.
    pub log_categories: Vec<LogCategory>,
    /// Default experiment (all fields optional).
    pub default_experiment: DefaultExperiment,
    /// Variables in `ModelVariables` order.
    pub variables: Vec<Variable>,
    /// Model structure.
    pub model_structure: ModelStructure,
    by_name: HashMap<String, usize>,
}

impl ModelDescription {
    /// Reads and checks `modelDescription.xml` from a file.
    pub fn from_path(path: &Path) -> Result<Self, FmuError> {
        let bytes = std::fs::read(path).map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                FmuError::ModelDescription("missing from the FMU archive".into())
            } else {
                FmuError::ModelDescription(format!("cannot read {}: {e}", path.display()))
            }
        })?;
        let text = String::from_utf8(bytes)
            .map_err(|_| FmuError::ModelDescription("not valid UTF-8".into()))?;
        Self::parse(&text)
    }

    /// Parses and checks the XML text.
    pub fn parse(xml: &str) -> Result<Self, FmuError> {
        let err = FmuError::ModelDescription;
        let root = xml.trim_start_matches('\u{feff}');
        if !root.contains("<fmiModelDescription") {
            return Err(err("no <fmiModelDescription> root element".into()));
        }
        let raw: raw::Fmd =
            quick_xml::de::from_str(root).map_err(|e| err(format!("invalid XML: {e}")))?;
        convert(raw)
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.by_name.get(name).map(|&i| &self.variables[i])
    }

    /// Index (0-based, ModelVariables order) of the variable called `name`.
    pub fn variable_index(&self, name: &str) -> Option<usize> {
        self.by_name.get(name).copied()
    }

    /// The output variables, in ModelVariables order.
    pub fn outputs(&self) -> impl Iterator<Item = &Variable> {
        self.variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
    }

    /// The unit definition called `name`.
    pub fn unit(&self, name: &str) -> Option<&Unit> {
        self.units.iter().find(|u| u.name == name)
    }
}

fn convert(raw: raw::Fmd) -> Result<ModelDescription, FmuError> {
    let err = FmuError::ModelDescription;
    if raw.fmi_version.trim() != "2.0" {
        return Err(err(format!(
            "fmiVersion is '{}': only FMI 2.0 is supported",
            raw.fmi_version
        )));
    }
    let co_simulation = raw.co_simulation.ok_or_else(|| {
        err("no <CoSimulation> element: only co-simulation FMUs can be run".into())
    })?;
    if co_simulation.model_identifier.trim().is_empty() {
        return Err(err("CoSimulation has an empty modelIdentifier".into()));
    }
    if raw.guid.trim().is_empty() {
        return Err(err("empty guid".into()));
    }
    let types = raw
        .type_definitions
        .map(|t| t.simple_types)
        .unwrap_or_default()
        .into_iter()
        .map(convert_simple_type)
        .collect::<Result<Vec<_>, _>>()?;
    let mut variables = Vec::new();
    let mut by_name = HashMap::new();
    for (i, sv) in raw
        .model_variables
        .map(|m| m.variables)
        .unwrap_or_default()
        .into_iter()
        .enumerate()
    {
        let v = convert_variable(sv, &types)?;
        if by_name.insert(v.name.clone(), i).is_some() {
            return Err(err(format!("variable name '{}' is used twice", v.name)));
        }
        variables.push(v);
    }
    let n = variables.len();
    let model_structure = raw
        .model_structure
        .map(|s| convert_structure(s, n))
        .transpose()?
        .unwrap_or_default();
    Ok(ModelDescription {
        fmi_version: raw.fmi_version,
        model_name: raw.model_name,
        guid: raw.guid,
        description: raw.description,
        generation_tool: raw.generation_tool,
        variable_naming_convention: raw
            .variable_naming_convention
            .unwrap_or_else(|| "flat".into()),
        co_simulation,
        has_model_exchange: raw.model_exchange.is_some(),
        units: raw.unit_definitions.map(|u| u.units).unwrap_or_default(),
        types,
        log_categories: raw.log_categories.map(|c| c.categories).unwrap_or_default(),
        default_experiment: raw.default_experiment.unwrap_or_default(),
        variables,
        model_structure,
        by_name,
    })
}

fn convert_simple_type(st: raw::SimpleType) -> Result<SimpleType, FmuError> {
    let ((ty, enumeration), attrs) = single_type(
        &st.name,
        st.real,
        st.integer,
        st.boolean,
        st.string,
        st.enumeration,
    )?;
    let what = format!("type '{}'", st.name);
    Ok(SimpleType {
        name: st.name,
        ty,
        enumeration,
        unit: attrs.unit,
        display_unit: attrs.display_unit,
        min: parse_opt_f64(&what, "min", attrs.min.as_deref())?,
        max: parse_opt_f64(&what, "max", attrs.max.as_deref())?,
    })
}

fn convert_variable(sv: raw::ScalarVariable, types: &[SimpleType]) -> Result<Variable, FmuError> {
    let what = format!("variable '{}'", sv.name);
    let ((ty, enumeration), attrs) = single_type(
        &what,
        sv.real,
        sv.integer,
        sv.boolean,
        sv.string,
        sv.enumeration,
    )?;
    let declared = match &attrs.declared_type {
        Some(d) => Some(types.iter().find(|t| &t.name == d).ok_or_else(|| {
            FmuError::ModelDescription(format!("{what}: unknown declaredType '{d}'"))
        })?),
        None => None,
    };
    let start = attrs
        .start
        .as_deref()
        .map(|s| Value::parse(ty, s))
        .transpose()
        .map_err(|e| FmuError::ModelDescription(format!("{what}: start value {e}")))?;
    Ok(Variable {
        vr: sv.value_reference,
        description: sv.description,
        causality: sv.causality,
        variability: sv.variability,
        initial: sv.initial,
        ty,
        enumeration,
        start,
        unit: attrs.unit.or_else(|| declared.and_then(|d| d.unit.clone())),
        display_unit: attrs
            .display_unit
            .or_else(|| declared.and_then(|d| d.display_unit.clone())),
        min: parse_opt_f64(&what, "min", attrs.min.as_deref())?.or(declared.and_then(|d| d.min)),
        max: parse_opt_f64(&what, "max", attrs.max.as_deref())?.or(declared.and_then(|d| d.max)),
        declared_type: attrs.declared_type,
        name: sv.name,
    })
}

/// Exactly one of the five type elements must be present: its (type, is Enumeration).
fn single_type(
    what: &str,
    real: Option<raw::TypeAttrs>,
    integer: Option<raw::TypeAttrs>,
    boolean: Option<raw::TypeAttrs>,
    string: Option<raw::TypeAttrs>,
    enumeration: Option<raw::TypeAttrs>,
) -> Result<((VarType, bool), raw::TypeAttrs), FmuError> {
    let mut found: Vec<((VarType, bool), raw::TypeAttrs)> = [
        ((VarType::Real, false), real),
        ((VarType::Integer, false), integer),
        ((VarType::Boolean, false), boolean),
        ((VarType::String, false), string),
        ((VarType::Integer, true), enumeration),
    ]
    .into_iter()
    .filter_map(|(t, a)| a.map(|a| (t, a)))
    .collect();
    match found.len() {
        1 => Ok(found.remove(0)),
        0 => Err(FmuError::ModelDescription(format!(
            "{what} has no type element (Real, Integer, Boolean, String or Enumeration)"
        ))),
        _ => Err(FmuError::ModelDescription(format!(
            "{what} has more than one type element"
        ))),
    }
}

fn parse_opt_f64(what: &str, attr: &str, text: Option<&str>) -> Result<Option<f64>, FmuError> {
    text.map(|t| {
        t.trim().parse::<f64>().map_err(|_| {
            FmuError::ModelDescription(format!("{what}: {attr}='{t}' is not a number"))
        })
    })
    .transpose()
}

fn convert_structure(s: raw::ModelStructure, n: usize) -> Result<ModelStructure, FmuError> {
    let list = |section: &str, u: Option<raw::Unknowns>| -> Result<Vec<Unknown>, FmuError> {
        u.map(|u| u.unknowns)
            .unwrap_or_default()
            .into_iter()
            .map(|u| convert_unknown(section, u, n))
            .collect()
    };
    Ok(ModelStructure {
        outputs: list("Outputs", s.outputs)?,
        derivatives: list("Derivatives", s.derivatives)?,
        initial_unknowns: list("InitialUnknowns", s.initial_unknowns)?,
    })
}

fn convert_unknown(section: &str, u: raw::Unknown, n: usize) -> Result<Unknown, FmuError> {
    let check = |i: usize| {
        if (1..=n).contains(&i) {
            Ok(i)
        } else {
            Err(FmuError::ModelDescription(format!(
                "ModelStructure/{section}: index {i} is outside ModelVariables (1..={n})"
            )))
        }
    };
    let index = check(u.index)?;
    let dependencies = match u.dependencies {
        None => None,
        Some(text) => Some(
            text.split_whitespace()
                .map(|d| {
                    d.parse::<usize>()
                        .map_err(|_| {
                            FmuError::ModelDescription(format!(
                                "ModelStructure/{section}: dependency '{d}' is not an index"
                            ))
                        })
                        .and_then(check)
                })
                .collect::<Result<Vec<_>, _>>()?,
        ),
    };
    Ok(Unknown {
        index,
        dependencies,
    })
}

/// The serde mirror of the XML: every field optional where the schema allows, unknown
/// attributes and elements ignored.
mod raw {
    use serde::Deserialize;

    use super::{
        Causality, CoSimulation, DefaultExperiment, Initial, LogCategory, Unit, Variability,
    };

    #[derive(Deserialize)]
    pub struct Fmd {
        #[serde(rename = "@fmiVersion")]
        pub fmi_version: String,
        #[serde(rename = "@modelName")]
        pub model_name: String,
        #[serde(rename = "@guid")]
        pub guid: String,
        #[serde(rename = "@description", default)]
        pub description: Option<String>,
        #[serde(rename = "@generationTool", default)]
        pub generation_tool: Option<String>,
        #[serde(rename = "@variableNamingConvention", default)]
        pub variable_naming_convention: Option<String>,
        #[serde(rename = "CoSimulation", default)]
        pub co_simulation: Option<CoSimulation>,
        #[serde(rename = "ModelExchange", default)]
        pub model_exchange: Option<serde::de::IgnoredAny>,
        #[serde(rename = "UnitDefinitions", default)]
        pub unit_definitions: Option<UnitDefinitions>,
        #[serde(rename = "TypeDefinitions", default)]
        pub type_definitions: Option<TypeDefinitions>,
        #[serde(rename = "LogCategories", default)]
        pub log_categories: Option<LogCategories>,
        #[serde(rename = "DefaultExperiment", default)]
        pub default_experiment: Option<DefaultExperiment>,
        #[serde(rename = "ModelVariables", default)]
        pub model_variables: Option<ModelVariables>,
        #[serde(rename = "ModelStructure", default)]
        pub model_structure: Option<ModelStructure>,
    }

    #[derive(Deserialize)]
    pub struct UnitDefinitions {
        #[serde(rename = "Unit", default)]
        pub units: Vec<Unit>,
    }

    #[derive(Deserialize)]
    pub struct TypeDefinitions {
        #[serde(rename = "SimpleType", default)]
        pub simple_types: Vec<SimpleType>,
    }

    #[derive(Deserialize)]
    pub struct SimpleType {
        #[serde(rename = "@name")]
        pub name: String,
        #[serde(rename = "Real", default)]
        pub real: Option<TypeAttrs>,
        #[serde(rename = "Integer", default)]
        pub integer: Option<TypeAttrs>,
        #[serde(rename = "Boolean", default)]
        pub boolean: Option<TypeAttrs>,
        #[serde(rename = "String", default)]
        pub string: Option<TypeAttrs>,
        #[serde(rename = "Enumeration", default)]
        pub enumeration: Option<TypeAttrs>,
    }

    #[derive(Deserialize)]
    pub struct LogCategories {
        #[serde(rename = "Category", default)]
        pub categories: Vec<LogCategory>,
    }

    #[derive(Deserialize)]
    pub struct ModelVariables {
        #[serde(rename = "ScalarVariable", default)]
        pub variables: Vec<ScalarVariable>,
    }

    #[derive(Deserialize)]
    pub struct ScalarVariable {
        #[serde(rename = "@name")]
        pub name: String,
        #[serde(rename = "@valueReference")]
        pub value_reference: u32,
        #[serde(rename = "@description", default)]
        pub description: Option<String>,
        #[serde(rename = "@causality", default)]
        pub causality: Causality,
        #[serde(rename = "@variability", default)]
        pub variability: Variability,
        #[serde(rename = "@initial", default)]
        pub initial: Option<Initial>,
        #[serde(rename = "Real", default)]
        pub real: Option<TypeAttrs>,
        #[serde(rename = "Integer", default)]
        pub integer: Option<TypeAttrs>,
        #[serde(rename = "Boolean", default)]
        pub boolean: Option<TypeAttrs>,
        #[serde(rename = "String", default)]
        pub string: Option<TypeAttrs>,
        #[serde(rename = "Enumeration", default)]
        pub enumeration: Option<TypeAttrs>,
    }

    /// Attributes of any of the five type elements (as text: parsed per type afterwards, so
    /// a bad value gets a message naming the variable).
    #[derive(Deserialize, Default)]
    pub struct TypeAttrs {
        #[serde(rename = "@declaredType", default)]
        pub declared_type: Option<String>,
        #[serde(rename = "@unit", default)]
        pub unit: Option<String>,
        #[serde(rename = "@displayUnit", default)]
        pub display_unit: Option<String>,
        #[serde(rename = "@start", default)]
        pub start: Option<String>,
        #[serde(rename = "@min", default)]
        pub min: Option<String>,
        #[serde(rename = "@max", default)]
        pub max: Option<String>,
    }

    #[derive(Deserialize)]
    pub struct ModelStructure {
        #[serde(rename = "Outputs", default)]
        pub outputs: Option<Unknowns>,
        #[serde(rename = "Derivatives", default)]
        pub derivatives: Option<Unknowns>,
        #[serde(rename = "InitialUnknowns", default)]
        pub initial_unknowns: Option<Unknowns>,
    }

    #[derive(Deserialize)]
    pub struct Unknowns {
        #[serde(rename = "Unknown", default)]
        pub unknowns: Vec<Unknown>,
    }

    #[derive(Deserialize)]
    pub struct Unknown {
        #[serde(rename = "@index")]
        pub index: usize,
        #[serde(rename = "@dependencies", default)]
        pub dependencies: Option<String>,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A description in the style of other exporters: both interfaces, an Enumeration with
    /// its declared type, defaults left out, unknown elements and attributes.
    const OTHER: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" fmiVersion="2.0"
  modelName="BouncingBall" guid="{1AE5E10D-9521-4DE3-80B9-D0EAAA7D5AF1}" numberOfEventIndicators="1"
  copyright="x" license="y">
  <ModelExchange modelIdentifier="BouncingBall" canGetAndSetFMUstate="true"/>
  <CoSimulation modelIdentifier="BouncingBall" canGetAndSetFMUstate="true" canSerializeFMUstate="1"/>
  <TypeDefinitions>
    <SimpleType name="Mode"><Enumeration><Item name="a" value="1"/><Item name="b" value="2"/></Enumeration></SimpleType>
    <SimpleType name="Height"><Real quantity="Length" unit="m" min="0"/></SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent"><Real/></ScalarVariable>
    <ScalarVariable name="h" valueReference="1" initial="exact"><Real declaredType="Height" start="1"/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="2" causality="parameter" variability="fixed"><Enumeration declaredType="Mode" start="2"/></ScalarVariable>
    <ScalarVariable name="on" valueReference="3" causality="input" variability="discrete"><Boolean start="true"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Derivatives><Unknown index="2" dependencies="2 1"/></Derivatives></ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn other_exporters_descriptions_read_with_defaults() {
        let md = ModelDescription::parse(OTHER).unwrap();
        assert!(md.has_model_exchange);
        assert!(
            md.co_simulation.can_serialize_fmu_state,
            "'1' reads as true"
        );
        assert_eq!(md.variable_naming_convention, "flat");
        let h = md.variable("h").unwrap();
        assert_eq!(
            (h.causality, h.variability),
            (Causality::Local, Variability::Continuous)
        );
        assert_eq!(
            (h.unit.as_deref(), h.min),
            (Some("m"), Some(0.0)),
            "from the declared type"
        );
        let mode = md.variable("mode").unwrap();
        assert_eq!(
            (mode.ty, mode.type_name(), mode.start.clone()),
            (VarType::Integer, "Enumeration", Some(Value::Integer(2)))
        );
        assert_eq!(md.variable("on").unwrap().start, Some(Value::Boolean(true)));
        assert_eq!(
            md.variable("time").unwrap().causality,
            Causality::Independent
        );
        assert_eq!(
            md.model_structure.derivatives[0].dependencies,
            Some(vec![2, 1])
        );
        assert!(md.default_experiment.stop_time.is_none());
        assert!(md.variable("h").unwrap().settable_before_init());
        assert!(!md.variable("time").unwrap().settable_before_init());
        assert!(md.variable("on").unwrap().settable_in_step_mode());
        assert!(!md.variable("mode").unwrap().settable_in_step_mode());
    }

    #[test]
    fn unknown_declared_type_and_bad_enum_are_named() {
        let e = ModelDescription::parse(
            &OTHER.replace("declaredType=\"Height\"", "declaredType=\"Nope\""),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("variable 'h'") && e.contains("'Nope'"), "{e}");
        let e = ModelDescription::parse(
            &OTHER.replace("causality=\"input\"", "causality=\"sideways\""),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("invalid XML") && e.contains("sideways"), "{e}");
    }
}
