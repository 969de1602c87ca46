//! End to end: `tracked.fmu` driven by `trrex` through the scenario scripts of
//! `scripts/tracked/`, outcomes read from the CSV and checked against the driving theory that
//! `trrex tracked --csv` reads from the same FMU:
//!
//! - `trrex tracked` prints the paper's limit angles (69.7°, 65.3°, 42.0°, 55.65°) and Tables
//!   1-3; a bad vehicle file is refused naming the field;
//! - straight driving at 3.6 km/h and climbing 25°: the sprocket torque within 10 % of the
//!   driving-theory estimate (steady, and peak while accelerating for straight driving);
//! - 25° climb, descent and cross slope: no tip-over, both tracks keep ground load;
//! - turning in place to the left: right torque forward, left torque backward, the more
//!   loaded right track needing more, and the vehicle yawing left;
//! - the 300 mm step and the 300 mm gully crossed.

use std::collections::HashMap;
use std::path::PathBuf;

use trrex_e2e::{output, packaged_fmu, root, scratch, text, trrex, Table};

/// `target/fmu/tracked.fmu`, repackaged when older than its sources (a stale FMU is never
/// tested; see `trrex_e2e::packaged_fmu`).
fn tracked_fmu() -> PathBuf {
    packaged_fmu("tracked", "fmu/tracked")
}

fn vehicle() -> PathBuf {
    root().join("models/params/tracked/support_equipment.toml")
}

/// `trrex tracked --csv` as a map quantity → value.
fn theory() -> HashMap<String, f64> {
    let out = output(
        trrex()
            .arg("tracked")
            .arg(vehicle())
            .arg("--csv")
            .arg("--fmu")
            .arg(tracked_fmu()),
    );
    assert!(out.status.success(), "{}", text(&out));
    let csv = String::from_utf8(out.stdout).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("quantity,value,unit"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 3, "{l}");
            (f[0].to_string(), f[1].parse().unwrap())
        })
        .collect()
}

/// Runs `scripts/tracked/<name>.rhai` to `stop` s; returns the table and the log.
fn scenario(name: &str, stop: f64, params: &[&str]) -> (Table, String) {
    let dir = scratch(&format!("tracked_{name}"));
    let csv = dir.join(format!("{name}.csv"));
    let mut cmd = trrex();
    cmd.arg("run")
        .arg(root().join(format!("scripts/tracked/{name}.rhai")))
        .arg("--fmu")
        .arg(tracked_fmu())
        .args(["--stop-time", &stop.to_string(), "--step", "0.01"])
        .arg("--out")
        .arg(&csv);
    for p in params {
        cmd.args(["--param", p]);
    }
    let out = output(&mut cmd);
    assert!(out.status.success(), "{name}: {}", text(&out));
    let log = String::from_utf8_lossy(&out.stderr).into_owned();
    (Table::read(&csv).unwrap(), log)
}

/// Mean sprocket torque of the two tracks per row, N m (the theory's per-wheel torque is half
/// the total; the right track carries more of the load, e toward it).
fn mean_torque(t: &Table, keep: impl Fn(usize) -> bool) -> f64 {
    0.5 * (mean_where(t, "left.torque", &keep) + mean_where(t, "right.torque", &keep))
}

/// Mean of column `col` over the rows where `keep(row)`.
fn mean_where(t: &Table, col: &str, keep: impl Fn(usize) -> bool) -> f64 {
    let v = t.col(col);
    let sel: Vec<f64> = (0..v.len()).filter(|&i| keep(i)).map(|i| v[i]).collect();
    assert!(!sel.is_empty(), "no rows selected for {col}");
    sel.iter().sum::<f64>() / sel.len() as f64
}

fn within(got: f64, want: f64, rel: f64, what: &str) {
    assert!(
        (got / want - 1.0).abs() <= rel,
        "{what}: {got:.2} vs {want:.2} (more than {:.0} % apart)",
        rel * 100.0
    );
}

#[test]
fn report_prints_the_papers_limit_angles_and_tables() {
    let th = theory();
    let close = |k: &str, want: f64, tol: f64| {
        let v = th[k];
        assert!((v - want).abs() <= tol, "{k} = {v}, want {want}");
    };
    close("uphill_tipover_deg", 69.7, 0.05);
    close("downhill_tipover_deg", 65.3, 0.05);
    close("slip_limit_deg", 42.0, 0.05);
    close("cross_slope_tipover_deg", 55.65, 0.01);
    close("max_gully_m", 0.446, 1e-9);
    assert!(th["max_obstacle_m"] > 0.2 && th["max_obstacle_m"] < 0.3);
    close("straight_torque_Nm", 126.13, 0.005);
    close("straight_power_W", 1274.0, 1.0);
    close("climb_torque_Nm", 298.05, 0.01);
    close("climb_power_W", 2086.3, 0.5);
    close("steer_left_torque_Nm", 165.54, 0.005);
    close("steer_right_torque_Nm", 228.60, 0.005);
    // The table form names the file and prints the same rows.
    let out = output(
        trrex()
            .arg("tracked")
            .arg(vehicle())
            .arg("--fmu")
            .arg(tracked_fmu()),
    );
    assert!(out.status.success(), "{}", text(&out));
    let table = String::from_utf8(out.stdout).unwrap();
    assert!(table.contains("support_equipment.toml") && table.contains("uphill_tipover_deg"));

    // A bad vehicle file is refused with the field named.
    let dir = scratch("tracked_bad_vehicle");
    let bad = dir.join("bad.toml");
    let good = std::fs::read_to_string(vehicle()).unwrap();
    std::fs::write(&bad, good.replace("mass = 1300.0", "mass = -5.0")).unwrap();
    let out = output(
        trrex()
            .arg("tracked")
            .arg(&bad)
            .arg("--fmu")
            .arg(tracked_fmu()),
    );
    assert!(!out.status.success());
    let err = text(&out);
    assert!(
        err.contains("vehicle.mass") && err.contains("must be positive"),
        "{err}"
    );
}

#[test]
fn straight_driving_torque_matches_the_driving_theory() {
    let th = theory();
    let (t, log) = scenario("straight", 15.0, &[]);
    let time = t.col("time");
    // Steady: 3.6 km/h reached, torque per sprocket within 10 % of (F_f + F_n) r / 2.
    let speed = mean_where(&t, "forward_speed", |i| time[i] > 10.0);
    within(speed, 1.0, 0.05, "steady speed (m/s)");
    let steady = mean_torque(&t, |i| time[i] > 10.0);
    within(steady, th["steady_level_torque_Nm"], 0.10, "steady torque");
    // The tracks share it as they share the weight: (B/2 + e)/(B/2 - e) = 5/3.
    let ratio = mean_where(&t, "right.torque", |i| time[i] > 10.0)
        / mean_where(&t, "left.torque", |i| time[i] > 10.0);
    assert!(ratio > 1.3 && ratio < 1.8, "right/left torque {ratio}");
    // While accelerating at j g: within 10 % of Table 1's T1 (with the inertial allowance).
    let accel = mean_torque(&t, |i| time[i] > 2.0 && time[i] < 5.0);
    within(
        accel,
        th["straight_torque_Nm"],
        0.10,
        "torque while accelerating",
    );
    assert!(log.contains("steady torque"), "{log}");
}

#[test]
fn climbing_25_degrees_torque_matches_and_no_tipover() {
    let th = theory();
    let (t, log) = scenario("climb", 16.0, &[]);
    assert!(!log.contains("tipped over"), "{log}");
    assert!(t.col("tipped").iter().all(|&v| v == 0.0));
    let x = t.col("x");
    let slope = 25f64.to_radians();
    let on_ramp = |i: usize| {
        let along = (x[i] - 3.0) / slope.cos();
        along > 1.2 && along < 6.0 - 1.2
    };
    let torque = mean_torque(&t, on_ramp);
    within(
        torque,
        th["steady_climb_torque_Nm"],
        0.10,
        "climbing torque",
    );
    // The body pitches with the slope (nose up: negative pitch about +y).
    let pitch = mean_where(&t, "pitch", on_ramp);
    within(-pitch, slope, 0.05, "pitch on the ramp");
    assert!(
        *x.last().unwrap() > 3.0 + 6.0 * slope.cos(),
        "reached the plateau"
    );
    for g in ["0.2618", "0.3491"] {
        let (t, log) = scenario("climb", 16.0, &[&format!("slope={g}")]);
        assert!(!log.contains("tipped over") && t.col("tipped").iter().all(|&v| v == 0.0));
    }
}

#[test]
fn descent_and_cross_slope_without_tipover() {
    let (t, log) = scenario("descend", 16.0, &[]);
    assert!(!log.contains("tipped over"), "{log}");
    let slope = 25f64.to_radians();
    assert!(
        *t.col("z").last().unwrap() < -6.0 * slope.sin() + 0.3,
        "went down"
    );
    assert!(
        t.col("left.torque").iter().any(|&v| v < 0.0),
        "brakes on the slope"
    );
    let (t, log) = scenario("cross_slope", 10.0, &[]);
    assert!(!log.contains("tipped over"), "{log}");
    let time = t.col("time");
    let min_load = |col: &str| {
        t.col(col)
            .iter()
            .zip(&time)
            .filter(|(_, s)| **s > 1.0)
            .map(|(v, _)| *v)
            .fold(f64::INFINITY, f64::min)
    };
    assert!(
        min_load("left.normal_force") > 1000.0,
        "the high track keeps load"
    );
    // The roll follows the slope (left side up: positive roll).
    let roll = mean_where(&t, "roll", |i| time[i] > 3.0);
    within(roll, slope, 0.05, "roll on the cross slope");
    assert!(*t.col("x").last().unwrap() > 4.0, "drove across");
}

#[test]
fn turning_in_place_left_has_the_right_torque_signs() {
    let (t, _) = scenario("turn_in_place", 6.0, &[]);
    let time = t.col("time");
    let steady = |i: usize| time[i] > 2.0;
    let left = mean_where(&t, "left.torque", steady);
    let right = mean_where(&t, "right.torque", steady);
    assert!(
        right > 0.0 && left < 0.0,
        "right {right} drives forward, left {left} backward"
    );
    assert!(
        right > -left,
        "the more loaded right track needs more torque: {right} vs {left}"
    );
    let yaw_rate = mean_where(&t, "wz", steady);
    assert!(yaw_rate > 0.5, "turns left ({yaw_rate} rad/s)");
    // On the spot: the centre moves little compared with the track travel (about 3.5 m).
    let (x, y) = (t.col("x"), t.col("y"));
    let drift = x.last().unwrap().hypot(*y.last().unwrap());
    assert!(drift < 0.5, "drifted {drift} m");
}

#[test]
fn the_300_mm_step_and_gully_are_crossed() {
    let (t, log) = scenario("step", 15.0, &[]);
    assert!(log.contains("crossed: true"), "{log}");
    assert!(t.col("tipped").iter().all(|&v| v == 0.0));
    let (t, log) = scenario("gully", 15.0, &[]);
    assert!(!log.contains("tipped over"), "{log}");
    assert!(
        *t.col("x").last().unwrap() > 2.0 + 0.3 + 1.5,
        "past the gully"
    );
    let time = t.col("time");
    let z: Vec<f64> = t
        .col("z")
        .into_iter()
        .zip(&time)
        .filter(|(_, s)| **s > 1.5)
        .map(|(v, _)| v)
        .collect();
    let excursion =
        z.iter().cloned().fold(f64::MIN, f64::max) - z.iter().cloned().fold(f64::MAX, f64::min);
    assert!(excursion < 0.1, "the centre of mass dipped {excursion} m");
}
