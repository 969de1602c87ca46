//! The values a study deals in: a case's inputs ([`CaseValue`], typed like FMI variables) and
//! the text of a result cell, written so that it reads back to the same value.

use crate::fmi::model_description::VarType;
use crate::results::format_real;

/// One value of a case: a parameter or start value of the FMU, or a study factor.
#[derive(Clone, Debug, PartialEq)]
pub enum CaseValue {
    /// A Real (f64).
    Real(f64),
    /// An Integer (or Enumeration).
    Integer(i64),
    /// A Boolean.
    Boolean(bool),
    /// A String (e.g. `parameterSet`).
    String(String),
}

impl CaseValue {
    /// The text `Master::set_value` parses: Reals in shortest round-trip form.
    pub fn to_fmi_text(&self) -> String {
        match self {
            CaseValue::Real(x) => format!("{x:?}"),
            CaseValue::Integer(i) => i.to_string(),
            CaseValue::Boolean(b) => b.to_string(),
            CaseValue::String(s) => s.clone(),
        }
    }

    /// The text of the value in a result cell (see [`real_cell`]).
    pub fn to_cell(&self) -> String {
        match self {
            CaseValue::Real(x) => real_cell(*x),
            CaseValue::Integer(i) => i.to_string(),
            CaseValue::Boolean(b) => b.to_string(),
            CaseValue::String(s) => s.clone(),
        }
    }

    /// A rhai value (for derive expressions, metrics and the mission's `case_values()`).
    pub fn to_dynamic(&self) -> rhai::Dynamic {
        match self {
            CaseValue::Real(x) => (*x).into(),
            CaseValue::Integer(i) => (*i).into(),
            CaseValue::Boolean(b) => (*b).into(),
            CaseValue::String(s) => s.clone().into(),
        }
    }

    /// A rhai literal of the value (for the `case_values()` function added to a mission script).
    pub fn to_rhai_literal(&self) -> String {
        match self {
            CaseValue::Real(x) if x.is_finite() => {
                let t = format!("{x:?}");
                if t.contains(['.', 'e']) {
                    t
                } else {
                    t + ".0"
                }
            }
            CaseValue::Real(x) => format!("parse_float(\"{x}\")"),
            CaseValue::Integer(i) => i.to_string(),
            CaseValue::Boolean(b) => b.to_string(),
            CaseValue::String(s) => format!("{s:?}"),
        }
    }

    /// The value as a number, if it is one (Booleans are not).
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            CaseValue::Real(x) => Some(*x),
            CaseValue::Integer(i) => Some(*i as f64),
            _ => None,
        }
    }

    /// Name of the kind of value, for messages.
    pub fn kind(&self) -> &'static str {
        match self {
            CaseValue::Real(_) => "a float",
            CaseValue::Integer(_) => "an integer",
            CaseValue::Boolean(_) => "a boolean",
            CaseValue::String(_) => "a string",
        }
    }

    /// A TOML value as a case value (no type known yet): integers stay integers.
    pub fn from_toml(v: &toml::Value) -> Result<Self, String> {
        match v {
            toml::Value::Float(x) => Ok(CaseValue::Real(*x)),
            toml::Value::Integer(i) => Ok(CaseValue::Integer(*i)),
            toml::Value::Boolean(b) => Ok(CaseValue::Boolean(*b)),
            toml::Value::String(s) => Ok(CaseValue::String(s.clone())),
            other => Err(format!(
                "expected a number, boolean or string, found {}",
                other.type_str()
            )),
        }
    }

    /// A cell of a CSV of cases: integer, float, `true`/`false`, else a string.
    pub fn from_csv_cell(text: &str) -> Self {
        let t = text.trim();
        if let Ok(i) = t.parse::<i64>() {
            CaseValue::Integer(i)
        } else if let Ok(x) = t.parse::<f64>() {
            CaseValue::Real(x)
        } else if t == "true" || t == "false" {
            CaseValue::Boolean(t == "true")
        } else {
            CaseValue::String(text.to_string())
        }
    }

    /// A rhai result as a case value.
    pub fn from_dynamic(d: &rhai::Dynamic) -> Result<Self, String> {
        if let Ok(x) = d.as_float() {
            Ok(CaseValue::Real(x))
        } else if let Ok(i) = d.as_int() {
            Ok(CaseValue::Integer(i))
        } else if let Ok(b) = d.as_bool() {
            Ok(CaseValue::Boolean(b))
        } else if d.is_string() {
            Ok(CaseValue::String(d.to_string()))
        } else {
            Err(format!(
                "expected a number, boolean or string, got {}",
                d.type_name()
            ))
        }
    }

    /// The value converted to the type of an FMU variable: a Real accepts integers, an
    /// Integer needs a whole number within 32 bits, a Boolean a boolean, a String a string.
    pub fn coerce(self, ty: VarType) -> Result<Self, String> {
        match (ty, self) {
            (VarType::Real, CaseValue::Real(x)) => Ok(CaseValue::Real(x)),
            (VarType::Real, CaseValue::Integer(i)) => Ok(CaseValue::Real(i as f64)),
            (VarType::Integer, CaseValue::Integer(i)) => {
                if i32::try_from(i).is_ok() {
                    Ok(CaseValue::Integer(i))
                } else {
                    Err(format!("{i} does not fit a 32-bit Integer"))
                }
            }
            (VarType::Integer, CaseValue::Real(x))
                if x.fract() == 0.0 && x.abs() < 2_147_483_648.0 =>
            {
                Ok(CaseValue::Integer(x as i64))
            }
            (VarType::Boolean, CaseValue::Boolean(b)) => Ok(CaseValue::Boolean(b)),
            (VarType::String, CaseValue::String(s)) => Ok(CaseValue::String(s)),
            (ty, v) => Err(format!(
                "the variable is {}, and {} is {}",
                ty.name(),
                v.to_cell(),
                v.kind()
            )),
        }
    }
}

/// The text of a Real in a result cell: as in the FMPy-format results (shortest text that
/// reads back to the same f64), so that two runs of a study give byte-identical files.
pub fn real_cell(x: f64) -> String {
    format_real(x)
}

/// The text of a rhai value in a result cell: `()` is an empty cell; arrays and maps are
/// refused (a cell holds one value).
pub fn dynamic_cell(d: &rhai::Dynamic) -> Result<String, String> {
    if d.is_unit() {
        return Ok(String::new());
    }
    let v = CaseValue::from_dynamic(d)?;
    Ok(one_line(&v.to_cell()))
}

/// Text on one line (messages in cells keep the file one row per line).
pub fn one_line(text: &str) -> String {
    if text.contains(['\n', '\r']) {
        text.split(['\n', '\r'])
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect::<Vec<_>>()
            .join(" ")
    } else {
        text.to_string()
    }
}

/// 64-bit FNV-1a: the study hash and row keys (stable across platforms and versions, unlike
/// `std`'s hasher; collisions between versions of one study are not a concern at 64 bits).
#[derive(Clone, Copy, Debug)]
pub struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    /// Adds bytes.
    pub fn write(&mut self, bytes: &[u8]) -> &mut Self {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
        self
    }

    /// Adds a text and a separator that no text contains, so ("ab","c") ≠ ("a","bc").
    pub fn field(&mut self, text: &str) -> &mut Self {
        self.write(text.as_bytes()).write(&[0xff])
    }

    /// The hash as 16 hex digits.
    pub fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coercion_follows_the_variable_type() {
        let real = CaseValue::Integer(3).coerce(VarType::Real).unwrap();
        assert_eq!(real, CaseValue::Real(3.0));
        assert!(CaseValue::Real(1.5).coerce(VarType::Integer).is_err());
        assert_eq!(
            CaseValue::Real(2.0).coerce(VarType::Integer).unwrap(),
            CaseValue::Integer(2)
        );
        assert!(CaseValue::Integer(1 << 40)
            .coerce(VarType::Integer)
            .is_err());
        let e = CaseValue::String("x".into())
            .coerce(VarType::Boolean)
            .unwrap_err();
        assert!(e.contains("Boolean") && e.contains("a string"), "{e}");
        assert!(CaseValue::Boolean(true).coerce(VarType::Real).is_err());
    }

    #[test]
    fn reals_round_trip_through_every_text_form() {
        for x in [0.1, 1.0 / 3.0, -2.5e-9, 6.02e23, 0.0, 1.0] {
            let v = CaseValue::Real(x);
            assert_eq!(v.to_fmi_text().parse::<f64>().unwrap(), x);
            assert_eq!(v.to_cell().parse::<f64>().unwrap(), x);
            assert!(v.to_rhai_literal().contains(['.', 'e']));
        }
        assert_eq!(CaseValue::from_csv_cell("7"), CaseValue::Integer(7));
        assert_eq!(CaseValue::from_csv_cell("7.5"), CaseValue::Real(7.5));
        assert_eq!(CaseValue::from_csv_cell("true"), CaseValue::Boolean(true));
        assert_eq!(
            CaseValue::from_csv_cell("a.toml"),
            CaseValue::String("a.toml".into())
        );
    }

    #[test]
    fn hash_fields_are_separated() {
        let a = Fnv::default().field("ab").field("c").hex();
        let b = Fnv::default().field("a").field("bc").hex();
        assert_ne!(a, b);
        assert_eq!(a.len(), 16);
        // FNV-1a test vector: "a" → af63dc4c8601ec8c.
        assert_eq!(Fnv::default().write(b"a").hex(), "af63dc4c8601ec8c");
    }

    #[test]
    fn messages_become_one_line() {
        assert_eq!(one_line("a\n  b\r\nc"), "a b c");
        assert_eq!(one_line("plain"), "plain");
    }
}
