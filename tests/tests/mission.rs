//! End to end: the packaged cylinder FMU driven by `trrex`, outcomes read from the CSV.
//!
//! - the mission script (SPEC §1 case 4: leg B on Surface 1, dynamic ranges written in rhai,
//!   actuation 5 s → 15 s) rolls without ground interference, slip or stall, opens the legs in
//!   the rolling order 1 → 4 → 3 → 2 → 1, and coasts after 15 s with every leg closed;
//! - `trrex simulate` of case 1 (leg A on Surface 1, built-in controller with static ranges)
//!   rolls continuously.

use trrex_e2e::{cylinder_fmu, opening_sequence, output, root, scratch, text, trrex, Table};

/// Leg angle (rad) above which a leg counts as open (the legs open to 1.4 rad).
const OPEN: f64 = 0.1;

fn rows_from(t: &Table, col: &str, t0: f64) -> Vec<f64> {
    let time = t.col("time");
    t.col(col)
        .into_iter()
        .zip(time)
        .filter(|(_, s)| *s >= t0)
        .map(|(v, _)| v)
        .collect()
}

#[test]
fn scripted_dynamic_ranges_roll_without_interference_then_coast() {
    let fmu = cylinder_fmu();
    let dir = scratch("mission_case4");
    let csv = dir.join("case4.csv");
    let out = output(
        trrex()
            .arg("run")
            .arg(root().join("scripts/cylinder_actuated_rolling.rhai"))
            .arg("--fmu")
            .arg(&fmu)
            .args(["--stop-time", "25", "--step", "0.001"])
            .arg("--out")
            .arg(&csv),
    );
    assert!(out.status.success(), "{}", text(&out));
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(log.contains("mode REST -> ACTUATE"), "{log}");
    assert!(log.contains("mode ACTUATE -> COAST"), "{log}");
    assert!(
        log.contains("mission: interference false, slipping false, stalled false"),
        "{log}"
    );

    let t = Table::read(&csv).unwrap();
    let time = t.col("time");
    assert!((time.last().unwrap() - 25.0).abs() < 1e-9, "ran to 25 s");
    for flag in ["interference", "slipping", "stalled"] {
        assert!(t.col(flag).iter().all(|&v| v == 0.0), "{flag} raised");
    }
    let worst_slip = t.col("slip_ratio").into_iter().fold(0.0, f64::max);
    assert!(worst_slip < 1.0, "slip ratio reached {worst_slip}");

    // Legs take turns in the rolling order, and often enough to be actuated rolling.
    let seq = opening_sequence(&t, OPEN);
    assert!(seq.len() >= 8, "only {} leg openings: {seq:?}", seq.len());
    for w in seq.windows(2) {
        let next = if w[0] == 1 { 4 } else { w[0] - 1 };
        assert_eq!(
            w[1], next,
            "leg order 1 -> 4 -> 3 -> 2 -> 1 broken: {seq:?}"
        );
    }
    // Nothing moves before 5 s; no leg opens after 15 s.
    let x = t.col("x");
    let at = |s: f64| time.iter().position(|&ti| ti >= s - 1e-9).unwrap();
    assert!(
        x[at(4.9)].abs() < 1e-6,
        "rolled before actuation: x = {}",
        x[at(4.9)]
    );
    for j in 1..=4 {
        let g = rows_from(&t, &format!("leg[{j}].gamma"), 16.0);
        assert!(g.iter().all(|&v| v < OPEN), "leg {j} open while coasting");
    }
    // Coasting: still rolling forward at 15 s, slowing down, distance growing.
    let omega = rows_from(&t, "omega", 16.0);
    assert!(omega[0] > 0.5, "coasting speed {} rad/s", omega[0]);
    assert!(
        omega.windows(2).all(|w| w[1] <= w[0] + 1e-9),
        "speeds up while coasting"
    );
    assert!(x[at(25.0)] > x[at(16.0)] + 1.0, "coasted less than 1 m");
    // Coasting with every leg closed, only rolling resistance acts, at a constant magnitude
    // (C_rr |F_N|, saturated tanh at these speeds): the speed falls linearly in time. (Not
    // x = Rw·θ, which the no-slip model defines x by; slip is checked by the flags above.)
    let (time16, omega16) = (rows_from(&t, "time", 16.0), rows_from(&t, "omega", 16.0));
    let (t0, w0) = (time16[0], omega16[0]);
    let (t1, w1) = (*time16.last().unwrap(), *omega16.last().unwrap());
    let decel = (w0 - w1) / (t1 - t0);
    assert!(
        decel > 0.0,
        "coasting does not slow down: {w0} -> {w1} rad/s"
    );
    let worst = time16
        .iter()
        .zip(&omega16)
        .map(|(ti, wi)| (wi - (w0 - decel * (ti - t0))).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-6 * w0,
        "coast-down is not linear in time: {worst} rad/s off the line of {decel} rad/s²"
    );
}

#[test]
fn simulate_case_1_rolls_continuously_with_the_built_in_controller() {
    let fmu = cylinder_fmu();
    let dir = scratch("simulate_case1");
    let csv = dir.join("case1.csv");
    // FMU defaults are leg design A on Surface 1; static ranges; actuated from t = 0.
    let out = output(
        trrex()
            .arg("simulate")
            .arg(&fmu)
            .args(["--stop-time", "20", "--step", "0.01"])
            .args(["--param", "controller=1", "--input", "actuate=true"])
            .arg("--out")
            .arg(&csv),
    );
    assert!(out.status.success(), "{}", text(&out));
    let t = Table::read(&csv).unwrap();
    for flag in ["interference", "stalled"] {
        assert!(t.col(flag).iter().all(|&v| v == 0.0), "{flag} raised");
    }
    // Continuous: after the first seconds the rover never stops nor rolls back, and every
    // 5 s window adds at least a quarter turn.
    let omega = rows_from(&t, "omega", 3.0);
    assert!(omega.iter().all(|&w| w > 0.0), "stopped or rolled back");
    let time = t.col("time");
    let theta = t.col("theta");
    for s in [5.0, 10.0, 15.0] {
        let i = time.iter().position(|&ti| ti >= s - 1e-9).unwrap();
        let j = time.iter().position(|&ti| ti >= s + 5.0 - 1e-9).unwrap();
        assert!(
            theta[j] - theta[i] > std::f64::consts::FRAC_PI_2,
            "only {} rad between {s} s and {} s",
            theta[j] - theta[i],
            s + 5.0
        );
    }
    assert!(opening_sequence(&t, OPEN).len() >= 8);
}

/// Runs a mission script to 25 s; returns its results.
fn run_mission(script: &str, name: &str) -> Table {
    let dir = scratch(name);
    let csv = dir.join("out.csv");
    let out = output(
        trrex()
            .arg("run")
            .arg(root().join("scripts").join(script))
            .arg("--fmu")
            .arg(cylinder_fmu())
            .args(["--stop-time", "25", "--step", "0.001"])
            .arg("--out")
            .arg(&csv),
    );
    assert!(out.status.success(), "{}", text(&out));
    Table::read(&csv).unwrap()
}

#[test]
fn script_controller_agrees_with_the_built_in_one() {
    // Same case, same setting: the leg events are found at communication steps (1 ms) by the
    // script and located in time inside the FMU by the built-in controller.
    let script = run_mission("cylinder_actuated_rolling.rhai", "agree_script");
    let builtin = run_mission("cylinder_builtin_controller.rhai", "agree_builtin");
    let (xs, xb) = (script.col("x"), builtin.col("x"));
    assert_eq!(xs.len(), xb.len());
    let (ds, db) = (*xs.last().unwrap(), *xb.last().unwrap());
    assert!(db > 10.0, "built-in controller rolled only {db} m");
    assert!(
        (ds - db).abs() < 0.01 * db,
        "script {ds} m vs built-in {db} m"
    );
    assert_eq!(
        opening_sequence(&script, OPEN),
        opening_sequence(&builtin, OPEN),
        "same legs in the same order"
    );
    for t in [&script, &builtin] {
        assert!(t.col("interference").iter().all(|&v| v == 0.0));
    }
}
