//! Parameter sets of the sphere: the dissertation's tables as transcribed, and bad values
//! refused with the field named.

use trrex_models::params::ParamError;
use trrex_models::sphere::params::{Chassis, Environment, Legs, SphereRover, DESIGNS, TERRAINS};
use trrex_models::sphere::{gait::GaitKind, SphereConfig};

#[test]
fn tables_are_transcribed() {
    // Table 4.1 is chassis B with leg design B2
    let r = SphereRover::table_4_1();
    assert_eq!(
        (r.chassis.ds, r.chassis.h1, r.chassis.h2),
        (1.0, 0.4705, 0.1275)
    );
    assert_eq!(
        (r.chassis.m, r.chassis.ixb, r.chassis.iyb, r.chassis.izb),
        (47.4224, 3.6273, 3.6273, 6.6036)
    );
    assert_eq!((r.legs.lx, r.legs.ly, r.legs.ml), (0.3317, 0.0690, 6.0341));
    assert_eq!(
        (r.legs.ixc, r.legs.iyc, r.legs.izc),
        (0.0773, 0.2385, 0.1836)
    );
    // Table 4.5
    let (a, c) = (
        Chassis::builtin("A").unwrap(),
        Chassis::builtin("C").unwrap(),
    );
    assert_eq!((a.ds, a.h1, a.m, a.izb), (0.75, 0.3393, 31.7883, 2.1377));
    assert_eq!((c.ds, c.h1, c.m, c.ixb), (1.25, 0.5991, 58.8744, 6.8847));
    // Table 4.6: total masses M + 8 mL as printed in the table
    let totals = [47.2, 57.4, 74.7, 78.4, 95.7, 124.4, 110.2, 134.2, 174.5];
    for (d, t) in DESIGNS.iter().zip(totals) {
        let r = SphereRover::design(d).unwrap();
        let m = r.chassis.m + 8.0 * r.legs.ml;
        // the table rounds (A1 47.19 → 47.2) or truncates (C3 174.57 → 174.5)
        assert!((m - t).abs() < 0.08, "{d}: {m} vs {t}");
    }
    let c3 = Legs::builtin("C3").unwrap();
    assert_eq!(
        (c3.lx, c3.ly, c3.ml, c3.ixc, c3.iyc, c3.izc),
        (0.5148, 0.0953, 14.462, 0.2260, 0.8942, 0.7347)
    );
    // Table 4.7: g 3.711, mu_k = 0.8 mu_s
    let crr = [0.005, 0.05, 0.1, 0.005, 0.05, 0.1];
    for (k, name) in TERRAINS.iter().enumerate() {
        let e = Environment::builtin(name).unwrap();
        assert_eq!((e.g, e.crr, e.beta), (3.711, crr[k], 0.0));
        assert_eq!(e.mu_s, if k < 3 { 0.15 } else { 0.3 });
        assert!((e.mu_k - 0.8 * e.mu_s).abs() < 1e-15);
    }
    let c3env = Environment::builtin("case3").unwrap();
    assert!((c3env.beta.to_degrees() + 5.0).abs() < 1e-12);
    assert_eq!(Environment::builtin("case1").unwrap().crr, 0.05);
}

fn field(e: ParamError) -> String {
    match e {
        ParamError::Invalid { field, .. } => field,
        other => format!("{other}"),
    }
}

#[test]
fn bad_values_are_refused_with_the_field_named() {
    let good = SphereRover::table_4_1();
    let mut r = good;
    r.chassis.ds = -1.0;
    assert_eq!(field(r.validate().unwrap_err()), "chassis.Ds");
    let mut r = good;
    r.chassis.h1 = 0.6;
    assert_eq!(field(r.validate().unwrap_err()), "chassis.h1");
    let mut r = good;
    r.chassis.izb = 8.0; // > IxB + IyB
    assert_eq!(field(r.validate().unwrap_err()), "chassis.IzB");
    let mut r = good;
    r.legs.ml = f64::NAN;
    assert_eq!(field(r.validate().unwrap_err()), "legs.mL");
    let mut e = Environment::builtin("I").unwrap();
    e.mu_k = 0.2;
    assert_eq!(field(e.validate().unwrap_err()), "terrain.mu_k");
    e.mu_k = 0.1;
    e.beta = 2.0;
    assert_eq!(field(e.validate().unwrap_err()), "terrain.beta");
    // the TOML layer names unknown and missing fields
    let err = Legs::from_toml(
        "x.toml",
        "[legs]\nlx = 0.3\nly = 0.0\nmL = 1.0\nIxC = 0.1\nIyC = 0.1\nIzC = 0.1\nIzz = 3\n",
    )
    .unwrap_err();
    assert!(format!("{err}").contains("Izz"), "{err}");
    let err = Chassis::from_toml("y.toml", "[chassis]\nDs = 1.0\n").unwrap_err();
    assert!(format!("{err}").contains("h1"), "{err}");
    assert!(matches!(
        SphereRover::design("D1"),
        Err(ParamError::UnknownSet(_))
    ));
    // a whole run configuration
    let mut cfg = SphereConfig::case_study("case1", GaitKind::EndOverEnd).unwrap();
    cfg.pose.roll = f64::INFINITY;
    assert_eq!(field(cfg.validate().unwrap_err()), "pose.roll");
    let mut cfg = SphereConfig::case_study("case1", GaitKind::EndOverEnd).unwrap();
    cfg.gait_setting.chassis.close = 4.0;
    assert_eq!(field(cfg.validate().unwrap_err()), "gait.chassis.close");
    assert!(trrex_models::sphere::Simulation::new(cfg).is_err());
}
