//! The variable table: one static description per model variable, the single source of truth
//! for modelDescription.xml ([`crate::xml`]), value-reference lookup and the checks of every
//! `fmi2Set*`/`fmi2Get*` call ([`crate::instance`]).
//!
//! The legal (causality, variability, initial) combinations are those of the FMI 2.0 standard,
//! §2.2.7 (the table of allowed combinations and the defaults of `initial`).

use crate::types::fmi2ValueReference;

pub use crate::types::VarType;

/// `causality` attribute.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// Set by the user before or (tunable) during the run.
    Parameter,
    /// Computed from parameters during initialization.
    CalculatedParameter,
    /// Set by the importer at every communication point.
    Input,
    /// Read by the importer.
    Output,
    /// Internal, exposed for inspection.
    Local,
    /// The independent variable (time).
    Independent,
}

/// `variability` attribute.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    /// Never changes.
    Constant,
    /// Fixed after initialization.
    Fixed,
    /// May change between communication points (event-like).
    Tunable,
    /// Changes only at discrete instants.
    Discrete,
    /// Changes continuously (Real only).
    Continuous,
}

/// `initial` attribute (`None` in [`Variable::initial`] means: not given).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    /// The start value is the initial value.
    Exact,
    /// The start value is a guess for an iteration.
    Approx,
    /// Computed during initialization.
    Calculated,
}

/// Start value (`start` attribute); its variant must match [`Variable::ty`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    /// No start value.
    None,
    /// Real start value (SI, in the variable's `unit`).
    Real(f64),
    /// Integer start value.
    Integer(i32),
    /// Boolean start value.
    Boolean(bool),
    /// String start value.
    String(&'static str),
}

/// One model variable.
#[derive(Clone, Copy, Debug)]
pub struct Variable {
    /// Structured name (`leg[1].gamma`).
    pub name: &'static str,
    /// Value reference, unique in the table.
    pub vr: fmi2ValueReference,
    /// Base type.
    pub ty: VarType,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// `initial`, or `None` where the standard forbids or defaults it.
    pub initial: Option<Initial>,
    /// Start value.
    pub start: Start,
    /// Unit name (Real only), one of [`crate::units::UNITS`].
    pub unit: Option<&'static str>,
    /// Display unit (Real only), declared under [`Variable::unit`].
    pub display_unit: Option<&'static str>,
    /// Description, one line.
    pub description: &'static str,
    /// Minimum (Real and Integer), inclusive, in the variable's unit.
    pub min: Option<f64>,
    /// Maximum (Real and Integer), inclusive, in the variable's unit.
    pub max: Option<f64>,
}

impl Variable {
    /// A variable with everything but name, vr, type and causality defaulted (continuous
    /// local, no start, no unit); tables fill the rest with struct-update syntax.
    pub const fn new(
        name: &'static str,
        vr: fmi2ValueReference,
        ty: VarType,
        causality: Causality,
    ) -> Self {
        Self {
            name,
            vr,
            ty,
            causality,
            variability: match ty {
                VarType::Real => Variability::Continuous,
                _ => Variability::Discrete,
            },
            initial: None,
            start: Start::None,
            unit: None,
            display_unit: None,
            description: "",
            min: None,
            max: None,
        }
    }

    /// The `initial` in force: the given one, or the standard's default for the pair.
    pub fn effective_initial(&self) -> Option<Initial> {
        self.initial
            .or_else(|| default_initial(self.causality, self.variability))
    }

    /// Whether the standard lets `fmi2Set*` change this variable in `phase`.
    pub fn settable_in(&self, phase: SetPhase) -> bool {
        if self.variability == Variability::Constant {
            return false;
        }
        let initial = self.effective_initial();
        match phase {
            // Inputs are accepted here too: their start value is their initial value, and
            // importers (FMI 3 made it explicit) set it before initialization.
            SetPhase::Instantiated => {
                matches!(initial, Some(Initial::Exact | Initial::Approx))
                    || self.causality == Causality::Input
            }
            SetPhase::Initialization => {
                initial == Some(Initial::Exact) || self.causality == Causality::Input
            }
            SetPhase::Stepping => {
                self.causality == Causality::Input
                    || (self.causality == Causality::Parameter
                        && self.variability == Variability::Tunable)
            }
        }
    }
}

/// The phases of an instance that differ in which variables may be set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SetPhase {
    /// After `fmi2Instantiate`, before `fmi2EnterInitializationMode`.
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    Initialization,
    /// After initialization, between steps.
    Stepping,
}

/// The standard's default `initial` for a (causality, variability) pair; `None` where
/// `initial` must not be given (inputs, independent).
pub fn default_initial(c: Causality, v: Variability) -> Option<Initial> {
    use Causality as C;
    use Variability as V;
    match (c, v) {
        (C::Parameter, _) => Some(Initial::Exact),
        (C::CalculatedParameter, _) => Some(Initial::Calculated),
        (C::Output | C::Local, V::Constant) => Some(Initial::Exact),
        (C::Output | C::Local, _) => Some(Initial::Calculated),
        (C::Input | C::Independent, _) => None,
    }
}

/// Whether (causality, variability) is a legal pair (FMI 2.0 table of §2.2.7).
fn legal_pair(c: Causality, v: Variability) -> bool {
    use Causality as C;
    use Variability as V;
    match c {
        C::Parameter | C::CalculatedParameter => matches!(v, V::Fixed | V::Tunable),
        C::Input => matches!(v, V::Discrete | V::Continuous),
        C::Output => matches!(v, V::Constant | V::Discrete | V::Continuous),
        C::Local => true,
        C::Independent => v == V::Continuous,
    }
}

/// The `initial` values allowed for a legal pair (the first is the default).
fn legal_initials(c: Causality, v: Variability) -> &'static [Initial] {
    use Causality as C;
    use Initial as I;
    use Variability as V;
    match (c, v) {
        (C::Parameter, _) => &[I::Exact],
        (C::CalculatedParameter, _) => &[I::Calculated, I::Approx],
        (C::Output | C::Local, V::Constant) => &[I::Exact],
        (C::Local, V::Fixed | V::Tunable) => &[I::Calculated, I::Approx],
        (C::Output | C::Local, _) => &[I::Calculated, I::Exact, I::Approx],
        (C::Input | C::Independent, _) => &[],
    }
}

/// Checks a variable table: unique names and value references, legal triples, start values
/// present exactly where the standard requires them and of the right type, start within
/// min/max, structured names, declared units. Returns every problem found, one per line.
pub fn check_table(vars: &[Variable]) -> Result<(), String> {
    let mut problems = Vec::new();
    for (i, v) in vars.iter().enumerate() {
        let mut bad = |what: String| problems.push(format!("`{}`: {what}", v.name));
        if vars[..i].iter().any(|w| w.name == v.name) {
            bad("duplicate name".into());
        }
        if vars[..i].iter().any(|w| w.vr == v.vr) {
            bad(format!("duplicate value reference {}", v.vr));
        }
        if !is_structured_name(v.name) {
            bad("not a structured name (identifier, `.`, `[n]`)".into());
        }
        check_triple(v, &mut bad);
        check_start(v, &mut bad);
        check_units(v, &mut bad);
    }
    let independents = vars
        .iter()
        .filter(|v| v.causality == Causality::Independent)
        .count();
    if independents > 1 {
        problems.push(format!(
            "{independents} independent variables (at most one)"
        ));
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(problems.join("\n"))
    }
}

fn check_triple(v: &Variable, bad: &mut impl FnMut(String)) {
    if !legal_pair(v.causality, v.variability) {
        bad(format!(
            "illegal causality {:?} with variability {:?}",
            v.causality, v.variability
        ));
        return;
    }
    if v.ty != VarType::Real && v.variability == Variability::Continuous {
        bad("only Real variables may be continuous".into());
    }
    if let Some(i) = v.initial {
        if !legal_initials(v.causality, v.variability).contains(&i) {
            bad(format!(
                "initial {i:?} not allowed for {:?}/{:?}",
                v.causality, v.variability
            ));
        }
    }
}

fn check_start(v: &Variable, bad: &mut impl FnMut(String)) {
    let needs_start = v.causality == Causality::Input
        || matches!(
            v.effective_initial(),
            Some(Initial::Exact | Initial::Approx)
        );
    let forbids_start =
        v.causality == Causality::Independent || v.effective_initial() == Some(Initial::Calculated);
    let has_start = v.start != Start::None;
    if needs_start && !has_start {
        bad("needs a start value".into());
    }
    if forbids_start && has_start {
        bad("must not have a start value (calculated or independent)".into());
    }
    let type_ok = matches!(
        (v.ty, v.start),
        (_, Start::None)
            | (VarType::Real, Start::Real(_))
            | (VarType::Integer, Start::Integer(_))
            | (VarType::Boolean, Start::Boolean(_))
            | (VarType::String, Start::String(_))
    );
    if !type_ok {
        bad(format!(
            "start {:?} does not match type {:?}",
            v.start, v.ty
        ));
    }
    let numeric_start = match v.start {
        Start::Real(x) => Some(x),
        Start::Integer(n) => Some(f64::from(n)),
        _ => None,
    };
    if let Some(x) = numeric_start {
        if !x.is_finite() {
            bad("start value is not finite".into());
        }
        if v.min.is_some_and(|m| x < m) || v.max.is_some_and(|m| x > m) {
            bad(format!("start {x} outside [{:?}, {:?}]", v.min, v.max));
        }
    }
    if (v.min.is_some() || v.max.is_some()) && !matches!(v.ty, VarType::Real | VarType::Integer) {
        bad("min/max only on Real or Integer".into());
    }
}

fn check_units(v: &Variable, bad: &mut impl FnMut(String)) {
    if v.ty != VarType::Real && (v.unit.is_some() || v.display_unit.is_some()) {
        bad("units only on Real variables".into());
        return;
    }
    match (v.unit, v.display_unit) {
        (None, Some(_)) => bad("display unit without unit".into()),
        (Some(u), d) => match crate::units::find(u) {
            None => bad(format!("unit `{u}` is not in the unit catalogue")),
            Some(unit) => {
                if let Some(d) = d {
                    if !unit.display_units.iter().any(|du| du.name == d) {
                        bad(format!("display unit `{d}` is not declared for `{u}`"));
                    }
                }
            }
        },
        (None, None) => {}
    }
}

/// The standard's structured-name grammar, simplified to what tables here use:
/// `name := ident ('[' digits ']')? ('.' name)?`, `ident := [A-Za-z_][A-Za-z0-9_]*`.
pub fn is_structured_name(name: &str) -> bool {
    name.split('.').all(|part| {
        let (ident, index) = match part.find('[') {
            Some(i) => (&part[..i], Some(&part[i..])),
            None => (part, None),
        };
        let ident_ok = ident
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && ident.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        let index_ok = index.is_none_or(|s| {
            s.len() > 2 && s.ends_with(']') && s[1..s.len() - 1].chars().all(|c| c.is_ascii_digit())
        });
        ident_ok && index_ok
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn structured_names() {
        assert!(is_structured_name("leg[1].gamma"));
        assert!(is_structured_name("theta"));
        assert!(is_structured_name("a.b_c[12]"));
        assert!(!is_structured_name("leg[].gamma"));
        assert!(!is_structured_name("1leg"));
        assert!(!is_structured_name("leg[1"));
        assert!(!is_structured_name("a..b"));
        assert!(!is_structured_name(""));
    }

    #[test]
    fn table_problems_are_found() {
        let ok = Variable {
            start: Start::Real(1.0),
            variability: Variability::Fixed,
            unit: Some("rad"),
            display_unit: Some("deg"),
            ..Variable::new("beta", 0, VarType::Real, Causality::Parameter)
        };
        assert!(check_table(&[ok]).is_ok());
        let no_start = Variable {
            start: Start::None,
            ..ok
        };
        assert!(check_table(&[no_start]).is_err());
        let dup = Variable {
            name: "other",
            ..ok
        };
        assert!(check_table(&[ok, dup])
            .unwrap_err()
            .contains("duplicate value reference"));
        let continuous_param = Variable {
            variability: Variability::Continuous,
            ..ok
        };
        assert!(check_table(&[continuous_param]).is_err());
        let output_with_start = Variable {
            variability: Variability::Continuous,
            ..Variable {
                start: Start::Real(0.0),
                ..Variable::new("y", 1, VarType::Real, Causality::Output)
            }
        };
        assert!(check_table(&[output_with_start])
            .unwrap_err()
            .contains("must not have"));
        let bad_unit = Variable {
            unit: Some("furlong"),
            display_unit: None,
            ..ok
        };
        assert!(check_table(&[bad_unit]).is_err());
        let out_of_range = Variable {
            min: Some(2.0),
            ..ok
        };
        assert!(check_table(&[out_of_range]).is_err());
        let continuous_bool = Variable {
            variability: Variability::Continuous,
            ..Variable::new("b", 3, VarType::Boolean, Causality::Output)
        };
        assert!(check_table(&[continuous_bool]).is_err());
    }

    #[test]
    fn settable_phases_follow_the_standard() {
        let param = Variable {
            start: Start::Real(1.0),
            variability: Variability::Fixed,
            ..Variable::new("p", 0, VarType::Real, Causality::Parameter)
        };
        assert!(param.settable_in(SetPhase::Instantiated));
        assert!(param.settable_in(SetPhase::Initialization));
        assert!(!param.settable_in(SetPhase::Stepping));
        let tunable = Variable {
            variability: Variability::Tunable,
            ..param
        };
        assert!(tunable.settable_in(SetPhase::Stepping));
        let input = Variable {
            start: Start::Real(0.0),
            ..Variable::new("u", 1, VarType::Real, Causality::Input)
        };
        assert!(input.settable_in(SetPhase::Initialization));
        assert!(input.settable_in(SetPhase::Stepping));
        let output = Variable::new("y", 2, VarType::Real, Causality::Output);
        for phase in [
            SetPhase::Instantiated,
            SetPhase::Initialization,
            SetPhase::Stepping,
        ] {
            assert!(!output.settable_in(phase));
        }
    }
}
