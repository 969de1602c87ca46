//! What the FMU must answer: the FMI 2.0 co-simulation state table (§4.2.4), the rules of
//! which variable may be set when (§3.2.3/§4.2.4, with the default `initial` of §2.2.7), and
//! the guarantees the project's FMUs document on top of the standard (FMI2-CONFORMANCE items
//! 8-12): a call refused for its state or its arguments returns `fmi2Error` and changes
//! nothing, NaN/±∞ and values outside [min, max] are refused, `h ≤ 0` or a communication point
//! off the current time is refused, no call returns `fmi2Fatal`.
//!
//! Written from the standard, not from the FMUs' own masks (`trrex_fmi2::instance::mask`), so
//! a wrong mask there is caught here.

use trrex::fmi::model_description::{Causality, Initial, VarType, Variability, Variable};

/// The states of a synchronous co-simulation slave the fuzzer can drive it into.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum St {
    /// After `fmi2Instantiate` or `fmi2Reset`.
    Instantiated,
    /// Between enter and exit of initialization mode.
    Init,
    /// slaveInitialized / stepComplete.
    StepComplete,
    /// A step returned `fmi2Discard`.
    StepFailed,
    /// After `fmi2Terminate`.
    Terminated,
    /// A call failed for a model reason (or a panic): only reading, reset, FMU states, free.
    Error,
}

/// The functions whose permission the state table gives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Func {
    /// `fmi2SetDebugLogging`.
    SetDebugLogging,
    /// `fmi2SetupExperiment`.
    SetupExperiment,
    /// `fmi2EnterInitializationMode`.
    EnterInit,
    /// `fmi2ExitInitializationMode`.
    ExitInit,
    /// `fmi2Terminate`.
    Terminate,
    /// `fmi2Reset`.
    Reset,
    /// `fmi2Get{Real,Integer,Boolean,String}`.
    Get,
    /// `fmi2Set{Real,Integer,Boolean,String}`.
    Set,
    /// The six FMU-state functions.
    FmuState,
    /// `fmi2GetDirectionalDerivative`.
    DirectionalDerivative,
    /// `fmi2SetRealInputDerivatives`.
    SetInputDerivatives,
    /// `fmi2GetRealOutputDerivatives`.
    GetOutputDerivatives,
    /// `fmi2DoStep`.
    DoStep,
    /// `fmi2CancelStep` (only while an asynchronous step runs: never here).
    CancelStep,
    /// `fmi2Get*Status`.
    Status,
}

/// Whether the standard allows `f` in state `s`.
pub fn allowed(f: Func, s: St) -> bool {
    use St::*;
    match f {
        Func::SetDebugLogging | Func::Reset | Func::FmuState => true,
        Func::SetupExperiment | Func::EnterInit => s == Instantiated,
        Func::ExitInit => s == Init,
        Func::Terminate => matches!(s, StepComplete | StepFailed),
        Func::Get | Func::DirectionalDerivative => s != Instantiated,
        Func::Set | Func::SetInputDerivatives => matches!(s, Instantiated | Init | StepComplete),
        Func::GetOutputDerivatives => matches!(s, StepComplete | StepFailed | Terminated | Error),
        Func::DoStep => s == StepComplete,
        Func::CancelStep => false,
        Func::Status => matches!(s, StepComplete | StepFailed | Terminated),
    }
}

/// The default `initial` of FMI 2.0 §2.2.7 when the attribute is absent (`None`: the
/// standard allows none, for inputs and the independent variable).
pub fn effective_initial(v: &Variable) -> Option<Initial> {
    if let Some(i) = v.initial {
        return Some(i);
    }
    match (v.causality, v.variability) {
        (Causality::Input | Causality::Independent, _) => None,
        (Causality::Parameter, _) => Some(Initial::Exact),
        (Causality::CalculatedParameter, _) => Some(Initial::Calculated),
        (_, Variability::Constant) => Some(Initial::Exact),
        _ => Some(Initial::Calculated),
    }
}

/// Whether `v` may be set in state `s`: FMI 2.0 §4.2.4 — before initialization variables with
/// initial exact or approx, in initialization mode exact ones and inputs, while stepping inputs
/// and tunable parameters; never constants. Inputs are also accepted before initialization (the
/// project's FMUs document it; FMI 3 made it explicit).
pub fn settable(v: &Variable, s: St) -> bool {
    if v.variability == Variability::Constant {
        return false;
    }
    let initial = effective_initial(v);
    let input = v.causality == Causality::Input;
    match s {
        St::Instantiated => input || matches!(initial, Some(Initial::Exact | Initial::Approx)),
        St::Init => input || initial == Some(Initial::Exact),
        St::StepComplete => {
            input || (v.causality == Causality::Parameter && v.variability == Variability::Tunable)
        }
        _ => false,
    }
}

/// The get/set type a variable answers to (Enumeration through the Integer functions).
pub fn access_type(v: &Variable) -> super::ops::Ty {
    use super::ops::Ty;
    match v.ty {
        VarType::Real => Ty::Real,
        VarType::Integer => Ty::Integer,
        VarType::Boolean => Ty::Boolean,
        VarType::String => Ty::String,
    }
}

/// Relative tolerance of communication points (FMI2-CONFORMANCE item 10).
pub const TIME_TOLERANCE: f64 = 1e-9;

/// Whether two times agree: `Some(true)` clearly within half the tolerance, `Some(false)`
/// clearly beyond twice it, `None` in between (either answer is right there).
pub fn same_time(a: f64, b: f64) -> Option<bool> {
    if !(a.is_finite() && b.is_finite()) {
        return Some(false);
    }
    let scale = TIME_TOLERANCE * b.abs().max(1.0);
    let d = (a - b).abs();
    if d <= 0.5 * scale {
        Some(true)
    } else if d > 2.0 * scale {
        Some(false)
    } else {
        None
    }
}

/// Whether a step ending at `end` stays within the stop time, with the same three answers.
pub fn within_stop(end: f64, stop: Option<f64>) -> Option<bool> {
    let Some(stop) = stop else {
        return Some(true);
    };
    if end.is_nan() {
        return Some(false);
    }
    let scale = TIME_TOLERANCE * stop.abs().max(1.0);
    if end <= stop + 0.5 * scale {
        Some(true)
    } else if end > stop + 2.0 * scale {
        Some(false)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use trrex::fmi::model_description::ModelDescription;

    fn var(causality: &str, variability: &str, initial: Option<&str>) -> Variable {
        let init = initial.map_or(String::new(), |i| format!(" initial=\"{i}\""));
        let start = if causality == "output" && initial.is_none() {
            ""
        } else {
            " start=\"1\""
        };
        let xml = format!(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g">
  <CoSimulation modelIdentifier="m"/>
  <ModelVariables><ScalarVariable name="v" valueReference="0" causality="{causality}"
    variability="{variability}"{init}><Real{start}/></ScalarVariable></ModelVariables>
</fmiModelDescription>"#
        );
        ModelDescription::parse(&xml).unwrap().variables[0].clone()
    }

    #[test]
    fn the_setting_rules_follow_the_standard() {
        let fixed = var("parameter", "fixed", None);
        let tunable = var("parameter", "tunable", None);
        let input = var("input", "continuous", None);
        let output = var("output", "continuous", None);
        let approx_local = var("local", "continuous", Some("approx"));
        let constant = var("output", "constant", None);
        assert!(settable(&fixed, St::Instantiated) && settable(&fixed, St::Init));
        assert!(!settable(&fixed, St::StepComplete));
        assert!(settable(&tunable, St::StepComplete));
        assert!(settable(&input, St::Init) && settable(&input, St::StepComplete));
        assert!(!settable(&output, St::Instantiated) && !settable(&output, St::StepComplete));
        assert!(settable(&approx_local, St::Instantiated));
        assert!(
            !settable(&approx_local, St::Init),
            "approx only before initialization"
        );
        assert!(!settable(&constant, St::Instantiated));
        for s in [St::StepFailed, St::Terminated, St::Error] {
            assert!(!settable(&input, s));
        }
    }

    #[test]
    fn the_state_table_allows_what_the_standard_allows() {
        assert!(allowed(Func::DoStep, St::StepComplete));
        assert!(!allowed(Func::DoStep, St::StepFailed));
        assert!(!allowed(Func::Get, St::Instantiated));
        assert!(allowed(Func::Get, St::Error));
        assert!(allowed(Func::Terminate, St::StepFailed));
        assert!(!allowed(Func::Terminate, St::Init));
        assert!(!allowed(Func::Status, St::Init));
        assert!((0..6).all(|_| !allowed(Func::CancelStep, St::StepComplete)));
    }

    #[test]
    fn times_have_a_band_where_either_answer_is_right() {
        assert_eq!(same_time(1.0, 1.0), Some(true));
        assert_eq!(same_time(1.0 + 3e-9, 1.0), Some(false));
        assert_eq!(same_time(1.0 + 1e-9, 1.0), None);
        assert_eq!(same_time(f64::NAN, 1.0), Some(false));
        assert_eq!(within_stop(2.0, None), Some(true));
        assert_eq!(within_stop(1.0 + 1e-6, Some(1.0)), Some(false));
        assert_eq!(within_stop(f64::NAN, Some(1.0)), Some(false));
    }
}
