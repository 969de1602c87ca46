//! The unit catalogue shared by every TRREx FMU: SI units as `<UnitDefinitions>` entries
//! (exponents of the SI base units) with the display units rover engineers think in.
//! modelDescription.xml declares only the units its variables use.

/// Exponents of the SI base units (and rad, which FMI 2.0 treats as a base unit).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BaseUnit {
    /// Exponent of kg.
    pub kg: i32,
    /// Exponent of m.
    pub m: i32,
    /// Exponent of s.
    pub s: i32,
    /// Exponent of rad.
    pub rad: i32,
}

/// A display unit: `display = factor * value + offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisplayUnit {
    /// Name (`deg`).
    pub name: &'static str,
    /// Factor from the SI unit to the display unit.
    pub factor: f64,
}

/// One `<Unit>`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    /// Name as used in the `unit` attribute.
    pub name: &'static str,
    /// SI base-unit exponents.
    pub base: BaseUnit,
    /// Display units.
    pub display_units: &'static [DisplayUnit],
}

const fn base(kg: i32, m: i32, s: i32, rad: i32) -> BaseUnit {
    BaseUnit { kg, m, s, rad }
}

/// Degrees per radian (180/π).
pub const DEG_PER_RAD: f64 = 57.29577951308232;

/// Every unit an FMU of this project may use.
pub const UNITS: &[Unit] = &[
    Unit {
        name: "rad",
        base: base(0, 0, 0, 1),
        display_units: &[DisplayUnit {
            name: "deg",
            factor: DEG_PER_RAD,
        }],
    },
    Unit {
        name: "rad/s",
        base: base(0, 0, -1, 1),
        display_units: &[
            DisplayUnit {
                name: "deg/s",
                factor: DEG_PER_RAD,
            },
            DisplayUnit {
                name: "rpm",
                factor: 60.0 / std::f64::consts::TAU,
            },
        ],
    },
    Unit {
        name: "rad/s2",
        base: base(0, 0, -2, 1),
        display_units: &[DisplayUnit {
            name: "deg/s2",
            factor: DEG_PER_RAD,
        }],
    },
    Unit {
        name: "m",
        base: base(0, 1, 0, 0),
        display_units: &[DisplayUnit {
            name: "mm",
            factor: 1000.0,
        }],
    },
    Unit {
        name: "1/m",
        base: base(0, -1, 0, 0),
        display_units: &[],
    },
    Unit {
        name: "m/s",
        base: base(0, 1, -1, 0),
        display_units: &[DisplayUnit {
            name: "km/h",
            factor: 3.6,
        }],
    },
    Unit {
        name: "m/s2",
        base: base(0, 1, -2, 0),
        display_units: &[],
    },
    Unit {
        name: "s",
        base: base(0, 0, 1, 0),
        display_units: &[],
    },
    Unit {
        name: "kg",
        base: base(1, 0, 0, 0),
        display_units: &[],
    },
    Unit {
        name: "kg.m2",
        base: base(1, 2, 0, 0),
        display_units: &[],
    },
    Unit {
        name: "N",
        base: base(1, 1, -2, 0),
        display_units: &[],
    },
    Unit {
        name: "N.m",
        base: base(1, 2, -2, 0),
        display_units: &[],
    },
    Unit {
        name: "J",
        base: base(1, 2, -2, 0),
        display_units: &[],
    },
    Unit {
        name: "W",
        base: base(1, 2, -3, 0),
        display_units: &[],
    },
    Unit {
        name: "1",
        base: base(0, 0, 0, 0),
        display_units: &[DisplayUnit {
            name: "%",
            factor: 100.0,
        }],
    },
];

/// The catalogue entry named `name`.
pub fn find(name: &str) -> Option<&'static Unit> {
    UNITS.iter().find(|u| u.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_deg_factor_is_180_over_pi() {
        for (i, u) in UNITS.iter().enumerate() {
            assert!(UNITS[..i].iter().all(|w| w.name != u.name), "{}", u.name);
        }
        let deg = find("rad").unwrap().display_units[0];
        assert_eq!(deg.factor, 180.0 / std::f64::consts::PI);
    }
}
