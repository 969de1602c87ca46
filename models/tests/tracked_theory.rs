//! Driving theory of the tracked vehicle against the paper: limit angles from its geometry,
//! Tables 1-3 from the inputs each implies (and that no single set of inputs gives all three),
//! the traction and adhesion figures, and the vehicle file's validation.

use trrex_models::tracked::driving::{self, Resistances};
use trrex_models::tracked::report::{self, QUANTITIES};
use trrex_models::tracked::stability;
use trrex_models::tracked::VehicleFile;

fn close(got: f64, want: f64, tol: f64, what: &str) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, want {want} ± {tol}"
    );
}

/// The report value named `name` (report units).
fn row(file: &VehicleFile, name: &str) -> f64 {
    report::rows(file)
        .into_iter()
        .find(|(n, _, _)| n == name)
        .unwrap_or_else(|| panic!("no report row {name}"))
        .1
}

#[test]
fn limit_angles_from_the_papers_geometry() {
    // h 205 mm, L1 554 mm, L 1000 mm, B 800 mm, phi 0.9 (paper §2.3). The paper prints
    // 69.68, 65.31 and 41.98 deg: its last digits are truncated (69.694, 65.315, 41.987; 65.31 is rounded down).
    close(
        stability::uphill_tipover(0.554, 0.205).to_degrees(),
        69.694,
        0.0005,
        "uphill",
    );
    close(
        stability::downhill_tipover(1.0, 0.554, 0.205).to_degrees(),
        65.315,
        0.0005,
        "downhill",
    );
    close(
        stability::slip_limit(0.9).to_degrees(),
        41.987,
        0.0005,
        "slip",
    );
    // The eccentricity inferred from the printed 55.65 deg, and the angle back from it.
    let e = stability::eccentricity_from_cross_slope(0.8, 0.205, 55.65f64.to_radians());
    close(e, 0.100, 0.0005, "eccentricity e");
    close(
        stability::cross_slope_tipover(0.8, 0.100, 0.205).to_degrees(),
        55.65,
        0.005,
        "cross",
    );

    let f = VehicleFile::support_equipment();
    close(row(&f, "uphill_tipover_deg"), 69.7, 0.05, "report uphill");
    close(
        row(&f, "downhill_tipover_deg"),
        65.3,
        0.05,
        "report downhill",
    );
    close(row(&f, "slip_limit_deg"), 42.0, 0.05, "report slip");
    close(
        row(&f, "cross_slope_tipover_deg"),
        55.65,
        0.01,
        "report cross slope",
    );
}

#[test]
fn obstacle_and_gully_criteria() {
    let f = VehicleFile::support_equipment();
    // Step: (L1 - h tan g) sin g, tilt limited by the slip angle (42 deg < the optimum ~43 deg).
    let h = row(&f, "max_obstacle_m");
    let tilt = row(&f, "max_obstacle_tilt_deg");
    let at_slip = stability::step_height_at_tilt(0.554, 0.205, 0.9f64.atan());
    close(h, at_slip, 1e-9, "max step at the slip limit");
    close(h, 0.2472, 0.0005, "max step");
    close(tilt, 41.99, 0.01, "tilt");
    // Without the slip limit the optimum lies a little higher and is only slightly larger.
    let (free, g) = stability::max_step_height(0.554, 0.205, 1.5);
    assert!(
        free > h && free < h + 0.001 && g.to_degrees() > 42.0,
        "{free} {g}"
    );
    // Gully: min(L1, L - L1) = 446 mm, above the paper's required 300 mm.
    close(row(&f, "max_gully_m"), 0.446, 1e-12, "max gully");
}

#[test]
fn tables_1_to_3_from_the_inputs_each_implies() {
    let f = VehicleFile::support_equipment();
    // Table 1: 126.13 N m, 1.27 kW.
    close(row(&f, "straight_torque_Nm"), 126.13, 0.005, "T1");
    close(row(&f, "straight_power_W") / 1000.0, 1.27, 0.005, "P1");
    // Table 2: 298.05 N m, 2.09 kW.
    close(row(&f, "climb_torque_Nm"), 298.05, 0.01, "T3");
    close(row(&f, "climb_power_W") / 1000.0, 2.09, 0.005, "P3");
    // Table 3 and its forces: 1672.13 / 2309.13 N, 165.54 / 228.60 N m, 1.2 / 1.6 kW.
    close(row(&f, "steer_left_force_N"), 1672.13, 0.01, "F_l");
    close(row(&f, "steer_right_force_N"), 2309.13, 0.01, "F_r");
    close(row(&f, "steer_left_torque_Nm"), 165.54, 0.005, "T_l");
    close(row(&f, "steer_right_torque_Nm"), 228.60, 0.005, "T_r");
    close(
        row(&f, "steer_left_power_W") / 1000.0,
        1.2,
        0.05,
        "P_l (printed rounded)",
    );
    close(row(&f, "steer_left_power_W") / 1000.0, 1.159, 0.0005, "P_l");
    close(row(&f, "steer_right_power_W") / 1000.0, 1.60, 0.005, "P_r");

    // The implied inputs are what the docs say: f + j = 0.17 for Table 1, no rolling term
    // for Table 2, f = 0.3125 and mu = 0.08 for Table 3 (m = 1300 kg, g = 9.8).
    let v = &f.vehicle;
    assert_eq!((v.mass, v.g), (1300.0, 9.8));
    let s = &f.scenario;
    assert_eq!(s.straight.rolling_resistance, None);
    assert_eq!((v.rolling_resistance, v.inertial_resistance), (0.15, 0.02));
    assert_eq!(
        (s.climb.rolling_resistance, s.climb.slope_deg),
        (Some(0.0), Some(25.0))
    );
    assert_eq!(s.steer.rolling_resistance, Some(0.3125));
    assert_eq!(v.steering_resistance, 0.08);
}

#[test]
fn no_single_rolling_coefficient_reproduces_all_three_tables() {
    let r = 0.099;
    let base = Resistances {
        mass: 1300.0,
        g: 9.8,
        rolling: 0.0,
        inertial: 0.02,
        internal: 0.03,
        slope: 0.0,
    };
    // The f each table needs, with m = 1300 kg and j = 0.02.
    let f_table1 = (2.0 * 126.13 / r / (1300.0 * 9.8)) - 0.05;
    let climb = |f: f64| {
        driving::sprocket_torque(
            Resistances {
                rolling: f,
                slope: 25f64.to_radians(),
                ..base
            }
            .total(),
            r,
        )
    };
    let f_table2 = (298.05 - climb(0.0)) / (climb(1.0) - climb(0.0));
    let f_table3 = (165.54 + 228.60) / r / (1300.0 * 9.8);
    close(f_table1, 0.15, 0.0005, "Table 1's f");
    close(f_table2, 0.0, 0.0005, "Table 2's f");
    close(f_table3, 0.3125, 0.0005, "Table 3's f");
    // Table 1's coefficient in Table 2 overshoots the printed torque by 29 %.
    close(climb(0.15), 383.8, 0.05, "Table 2 with f = 0.15");
}

#[test]
fn traction_and_adhesion_figures() {
    let f = VehicleFile::support_equipment();
    close(row(&f, "traction_per_track_N"), 4374.0, 0.5, "F_K1");
    close(row(&f, "traction_N"), 8748.0, 1.0, "F_K");
    close(row(&f, "adhesion_N"), 11466.0, 0.5, "F_phi");
    // F1 <= F_K <= F_phi holds.
    assert_eq!(row(&f, "traction_condition"), 1.0);
    // Eq. 9 per track: P eta_t eta_Lv / v.
    close(
        driving::traction_per_track(6000.0, 0.9, 0.81, 1.0),
        4374.0,
        1e-9,
        "eq. 9",
    );
    // Steering resistance at R = B/2: mu m g L/(4R) = 0.08 * 12740 / 1.6.
    close(row(&f, "steering_resistance_N"), 637.0, 1e-6, "F_z");
}

#[test]
fn report_names_units_and_order_are_fixed() {
    let names: Vec<String> = QUANTITIES.iter().map(|q| q.report_name()).collect();
    for required in [
        "uphill_tipover_deg",
        "downhill_tipover_deg",
        "cross_slope_tipover_deg",
        "slip_limit_deg",
        "max_obstacle_m",
        "max_gully_m",
        "straight_torque_Nm",
        "straight_power_W",
        "climb_torque_Nm",
        "climb_power_W",
        "steer_left_torque_Nm",
        "steer_right_torque_Nm",
        "steer_left_power_W",
        "steer_right_power_W",
    ] {
        assert!(names.iter().any(|n| n == required), "missing {required}");
    }
    for (i, n) in names.iter().enumerate() {
        assert!(!names[..i].contains(n), "duplicate {n}");
    }
    let f = VehicleFile::support_equipment();
    assert_eq!(report::compute(&f).len(), QUANTITIES.len());
    assert!(report::compute(&f).iter().all(|v| v.is_finite()));
}

#[test]
fn bad_vehicle_files_are_rejected_naming_the_field() {
    let good = include_str!("../params/tracked/support_equipment.toml");
    let bad = good.replace("mass = 1300.0", "mass = -1.0");
    let e = VehicleFile::from_toml("v.toml", &bad)
        .unwrap_err()
        .to_string();
    assert_eq!(e, "vehicle.mass: must be positive, got -1");
    let bad = good.replace("cg_to_rear = 0.554", "cg_to_rear = 1.2");
    let e = VehicleFile::from_toml("v.toml", &bad)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("vehicle.cg_to_rear:"), "{e}");
    let bad = good.replace("slope_deg = 25.0", "slope_deg = 95.0");
    let e = VehicleFile::from_toml("v.toml", &bad)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("scenario.climb.slope_deg:"), "{e}");
    let bad = good.replace("ke = 2.0e7", "ke = -2.0e7");
    let e = VehicleFile::from_toml("v.toml", &bad)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("drivetrain.ke:"), "{e}");
    let bad = good.replace("adhesion = 0.9", "adhesion = 0.9\ncolour = 1");
    let e = VehicleFile::from_toml("v.toml", &bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("colour") && e.contains("v.toml"), "{e}");
    let bad = good.replace("g = 9.8\n", "");
    let e = VehicleFile::from_toml("v.toml", &bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`g`"), "{e}");
    // A minimal file ([vehicle] only) is complete: the rest has defaults.
    let start = good.find("[vehicle]").unwrap();
    let end = good.find("[scenario.straight]").unwrap();
    let minimal = VehicleFile::from_toml("min.toml", &good[start..end]).unwrap();
    assert!(report::compute(&minimal).iter().all(|v| v.is_finite()));
    assert!(minimal.body().ixx > 0.0 && minimal.contact().stiffness > 0.0);
}
