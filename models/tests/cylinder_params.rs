//! Parameter sets: built-ins load, bad files are rejected with the field named.

use trrex_models::cylinder::{CylinderConfig, Simulation};
use trrex_models::params::{ParamError, Rover};
use trrex_models::terrain::Surface;

const GOOD: &str = "[rover]\nRw = 0.3937\nh1 = 0.3364\nh2 = 0.1259\nlx = 0.1967\nly = 0.0364\nM = 24.0\nmL = 0.872\nIzB = 1.265\nIzC = 0.0082\n";

#[test]
fn builtin_sets_load_with_the_tabulated_values() {
    let a = Rover::builtin("A").unwrap();
    assert_eq!(
        (a.rw, a.m, a.ml, a.izb, a.izc),
        (0.3937, 24.0, 0.872, 1.265, 0.0082)
    );
    let c = Rover::builtin("C").unwrap();
    assert_eq!((c.lx, c.ly, c.ml, c.izc), (0.2624, 0.0529, 1.951, 0.0162));
    let c3 = Rover::builtin("candidate3").unwrap();
    assert_eq!((c3.m, c3.izb, c3.lx), (17.5, 2.0, 0.3));
    for name in ["B", "candidate1", "candidate2"] {
        Rover::builtin(name).unwrap();
    }
    let s2 = Surface::builtin("surface2").unwrap();
    assert_eq!((s2.g, s2.crr, s2.mu_s, s2.beta), (9.81, 0.0175, 0.75, 0.0));
    let m = Surface::builtin("mars_sand").unwrap();
    assert_eq!((m.g, m.crr, m.mu_s), (3.711, 0.1, 0.15));
    let slope = Surface::builtin("earth_moderate_3deg").unwrap();
    assert!((slope.beta - 3f64.to_radians()).abs() < 1e-15);
    for name in ["surface1", "earth_easy", "earth_sand"] {
        Surface::builtin(name).unwrap();
    }
    assert!(matches!(
        Rover::builtin("Z"),
        Err(ParamError::UnknownSet(_))
    ));
}

#[test]
fn text_round_trips() {
    let r = Rover::from_toml("good", GOOD).unwrap();
    assert_eq!(r, Rover::builtin("A").unwrap());
}

#[test]
fn negative_mass_is_rejected_naming_the_field() {
    let bad = GOOD.replace("mL = 0.872", "mL = -1");
    let e = Rover::from_toml("bad", &bad).unwrap_err();
    assert_eq!(e.to_string(), "rover.mL: must be positive, got -1");
    let bad = GOOD.replace("IzB = 1.265", "IzB = 0.0");
    assert!(Rover::from_toml("bad", &bad)
        .unwrap_err()
        .to_string()
        .starts_with("rover.IzB:"));
}

#[test]
fn missing_field_is_rejected_naming_the_field() {
    let bad = GOOD.replace("IzC = 0.0082\n", "");
    let e = Rover::from_toml("leg.toml", &bad).unwrap_err().to_string();
    assert!(e.contains("IzC") && e.contains("leg.toml"), "{e}");
}

#[test]
fn nan_and_infinity_are_rejected_naming_the_field() {
    let bad = GOOD.replace("lx = 0.1967", "lx = nan");
    let e = Rover::from_toml("bad", &bad).unwrap_err().to_string();
    assert_eq!(e, "rover.lx: must be finite, got NaN");
    let bad = GOOD.replace("M = 24.0", "M = inf");
    let e = Rover::from_toml("bad", &bad).unwrap_err().to_string();
    assert!(e.starts_with("rover.M: must be finite"), "{e}");
    let s = "[surface]\ng = 9.81\nCrr = nan\nmu_s = 0.5\nbeta = 0.0\n";
    assert!(Surface::from_toml("s", s)
        .unwrap_err()
        .to_string()
        .starts_with("surface.Crr:"));
}

#[test]
fn unknown_fields_are_rejected() {
    let bad = GOOD.replace("M = 24.0", "M = 24.0\nmass = 3.0");
    let e = Rover::from_toml("bad", &bad).unwrap_err().to_string();
    assert!(e.contains("mass"), "{e}");
}

#[test]
fn hinge_outside_the_rim_is_rejected() {
    let bad = GOOD.replace("h1 = 0.3364", "h1 = 0.5");
    assert!(Rover::from_toml("bad", &bad)
        .unwrap_err()
        .to_string()
        .starts_with("rover.h1:"));
}

#[test]
fn simulation_rejects_a_bad_config_and_bad_inputs() {
    let mut cfg = CylinderConfig::prototype("A", "surface1").unwrap();
    cfg.surface.mu_s = -0.1;
    let e = Simulation::new(cfg).unwrap_err().to_string();
    assert!(e.starts_with("surface.mu_s"), "{e}");

    let mut sim = Simulation::new(CylinderConfig::prototype("A", "surface1").unwrap()).unwrap();
    sim.advance_to(1.0).unwrap();
    let before = sim.clone();
    assert!(sim.set_leg_command(0, f64::NAN).is_err());
    assert!(sim.set_leg_command(4, 0.5).is_err());
    assert!(sim.advance_to(f64::NAN).is_err());
    assert!(sim.advance_to(0.5).is_err());
    // nothing was lost or changed by the rejected calls
    assert_eq!(sim.outputs(), before.outputs());
    assert_eq!(sim.time(), 1.0);
}

#[test]
fn config_round_trips_through_toml() {
    let cfg = CylinderConfig::prototype("B", "surface2").unwrap();
    let text = toml::to_string(&cfg).unwrap();
    let back: CylinderConfig = toml::from_str(&text).unwrap();
    assert_eq!(back, cfg);
}
