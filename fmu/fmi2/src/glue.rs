//! Glue every model crate writes around its simulation, in one place: builders for the rows of
//! a variable table ([`real_param`], [`real_input`], [`real_output`], [`int_param`],
//! [`bool_output`], [`int_output`], [`leak`]) with the signatures the cylinder, trrex and
//! tracked FMUs each wrote for themselves, and [`Built`], the simulation an FMU builds at
//! `fmi2EnterInitializationMode` or the reason it could not, which answers a read of an output
//! with the right message in either case.

use crate::variable::{Causality as C, Start, VarType as T, Variability as V, Variable};

/// A fixed Real parameter with start value, unit, display unit, bounds and description.
#[allow(clippy::too_many_arguments)]
pub fn real_param(
    name: &'static str,
    vr: u32,
    start: f64,
    unit: &'static str,
    display: Option<&'static str>,
    min: Option<f64>,
    max: Option<f64>,
    description: &'static str,
) -> Variable {
    Variable {
        variability: V::Fixed,
        start: Start::Real(start),
        unit: Some(unit),
        display_unit: display,
        min,
        max,
        description,
        ..Variable::new(name, vr, T::Real, C::Parameter)
    }
}

/// A continuous Real input with start value, unit, display unit, bounds and description.
#[allow(clippy::too_many_arguments)]
pub fn real_input(
    name: &'static str,
    vr: u32,
    start: f64,
    unit: &'static str,
    display: Option<&'static str>,
    min: Option<f64>,
    max: Option<f64>,
    description: &'static str,
) -> Variable {
    Variable {
        start: Start::Real(start),
        unit: Some(unit),
        display_unit: display,
        min,
        max,
        description,
        ..Variable::new(name, vr, T::Real, C::Input)
    }
}

/// A continuous Real output with unit, display unit and description.
pub fn real_output(
    name: &'static str,
    vr: u32,
    unit: &'static str,
    display: Option<&'static str>,
    description: &'static str,
) -> Variable {
    Variable {
        unit: Some(unit),
        display_unit: display,
        description,
        ..Variable::new(name, vr, T::Real, C::Output)
    }
}

/// A fixed Integer parameter with start value, inclusive bounds and description.
pub fn int_param(
    name: &'static str,
    vr: u32,
    start: i32,
    min: i32,
    max: i32,
    description: &'static str,
) -> Variable {
    Variable {
        variability: V::Fixed,
        start: Start::Integer(start),
        min: Some(f64::from(min)),
        max: Some(f64::from(max)),
        description,
        ..Variable::new(name, vr, T::Integer, C::Parameter)
    }
}

/// A discrete Integer output.
pub fn int_output(name: &'static str, vr: u32, description: &'static str) -> Variable {
    Variable {
        description,
        ..Variable::new(name, vr, T::Integer, C::Output)
    }
}

/// A discrete Boolean output.
pub fn bool_output(name: &'static str, vr: u32, description: &'static str) -> Variable {
    Variable {
        description,
        ..Variable::new(name, vr, T::Boolean, C::Output)
    }
}

/// A name or description made at run time (`wheel[3].load`), kept for the life of the
/// process: variable tables are built once ([`std::sync::OnceLock`]) and hold `&'static str`.
pub fn leak(s: String) -> &'static str {
    Box::leak(s.into_boxed_str())
}

/// The simulation of an FMU, or why the current parameters could not build one.
#[derive(Clone, Debug, Default)]
pub enum Built<S> {
    /// Nothing built yet (before `fmi2EnterInitializationMode`).
    #[default]
    NotYet,
    /// The simulation.
    Ready(S),
    /// The reason the last build failed.
    Failed(String),
}

impl<S> Built<S> {
    /// Keeps the outcome of a build; returns the error again (for `fmi2ExitInitializationMode`,
    /// which must fail with it).
    pub fn set(&mut self, built: Result<S, String>) -> Result<(), String> {
        match built {
            Ok(s) => {
                *self = Self::Ready(s);
                Ok(())
            }
            Err(e) => {
                *self = Self::Failed(e.clone());
                Err(e)
            }
        }
    }

    /// The simulation, if built.
    pub fn get(&self) -> Option<&S> {
        match self {
            Self::Ready(s) => Some(s),
            _ => None,
        }
    }

    /// The simulation mutably, if built.
    pub fn get_mut(&mut self) -> Option<&mut S> {
        match self {
            Self::Ready(s) => Some(s),
            _ => None,
        }
    }

    /// The simulation, for reading `var`; otherwise the message the importer sees: the build
    /// error, or that outputs exist from `fmi2EnterInitializationMode` on.
    pub fn for_read(&self, var: &Variable) -> Result<&S, String> {
        match self {
            Self::Ready(s) => Ok(s),
            Self::Failed(e) => Err(format!("`{}` is not available: {e}", var.name)),
            Self::NotYet => Err(format!(
                "`{}` is available from fmi2EnterInitializationMode on",
                var.name
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builders_fill_the_rows_they_name() {
        let p = real_param("k", 3, 2.0, "N/m", None, Some(0.0), None, "stiffness");
        assert_eq!(
            (p.variability, p.causality, p.start, p.unit, p.min),
            (
                V::Fixed,
                C::Parameter,
                Start::Real(2.0),
                Some("N/m"),
                Some(0.0)
            )
        );
        let i = real_input("v", 4, 0.5, "m/s", None, Some(-2.0), Some(2.0), "speed");
        assert_eq!(
            (i.variability, i.causality, i.max),
            (V::Continuous, C::Input, Some(2.0))
        );
        let n = int_param("a", 5, 1, 1, 4, "architecture");
        assert_eq!(
            (n.ty, n.start, n.max),
            (T::Integer, Start::Integer(1), Some(4.0))
        );
        assert_eq!(real_output("x", 6, "m", None, "").causality, C::Output);
        assert_eq!(int_output("n", 7, "").ty, T::Integer);
        assert_eq!(bool_output("b", 8, "").ty, T::Boolean);
        assert_eq!(leak(format!("wheel[{}].load", 3)), "wheel[3].load");
    }

    #[test]
    fn a_read_before_or_after_a_failed_build_says_why() {
        let var = real_output("x", 1, "m", None, "");
        let mut b: Built<f64> = Built::default();
        assert!(b
            .for_read(&var)
            .unwrap_err()
            .contains("fmi2EnterInitializationMode"));
        assert_eq!(b.set(Err("bad mass".into())), Err("bad mass".into()));
        assert_eq!(
            b.for_read(&var).unwrap_err(),
            "`x` is not available: bad mass"
        );
        assert!(b.get().is_none());
        b.set(Ok(2.5)).unwrap();
        assert_eq!(*b.for_read(&var).unwrap(), 2.5);
        *b.get_mut().unwrap() = 3.0;
        assert_eq!(b.get(), Some(&3.0));
    }
}
