//! End to end: `trrex simulate --input-file` (FMPy's time-table format) drives paper case 1
//! of the cylinder — leg design A on Surface 1 (the FMU's defaults), static ranges, `actuate`
//! false until 5 s, true from 5 s to 25 s, false after — and the rover rolls continuously,
//! then coasts with its legs closed. Bad tables end with one clear error line.

use trrex_e2e::{cylinder_fmu, output, scratch, text, trrex, Table};

const CASE_1: &str = "\"time\",\"actuate\"\n0,0\n5,1\n25,0\n";

/// Values of column `name` at the rows whose time is within [from, to].
fn during(t: &Table, name: &str, from: f64, to: f64) -> Vec<f64> {
    t.col("time")
        .iter()
        .zip(t.col(name))
        .filter(|(time, _)| **time >= from - 1e-9 && **time <= to + 1e-9)
        .map(|(_, v)| v)
        .collect()
}

#[test]
fn case_1_from_an_input_file_rolls_then_coasts() {
    let dir = scratch("input_file_case1");
    let inputs = dir.join("inputs.csv");
    std::fs::write(&inputs, CASE_1).unwrap();
    let csv = dir.join("out.csv");
    let out = output(
        trrex()
            .arg("simulate")
            .arg(cylinder_fmu())
            .args(["--stop-time", "30", "--step", "0.01"])
            .arg("--input-file")
            .arg(&inputs)
            .arg("--out")
            .arg(&csv),
    );
    assert!(out.status.success(), "{}", text(&out));
    let t = Table::read(&csv).unwrap();
    assert_eq!(t.rows.len(), 3001);

    // Not actuated before 5 s: at rest.
    let still = during(&t, "theta", 0.0, 4.99);
    assert!(still.iter().all(|th| th.abs() < 1e-9), "moved before 5 s");
    // Actuated 5-25 s: continuous rolling, several revolutions, no fault flag ever.
    let theta_25 = during(&t, "theta", 25.0, 25.0)[0];
    let revolutions = theta_25 / std::f64::consts::TAU;
    assert!(
        revolutions > 3.0,
        "only {revolutions:.2} revolutions by 25 s"
    );
    // The first opening rocks the chassis back by a few mrad; from then on it only rolls on.
    let theta = t.col("theta");
    assert!(theta.iter().all(|&th| th > -0.05), "rolled backwards");
    let rolling = during(&t, "theta", 6.0, 25.0);
    assert!(
        rolling.windows(2).all(|w| w[1] >= w[0]),
        "theta went backwards after 6 s"
    );
    for flag in ["slipping", "interference", "stalled"] {
        assert!(t.col(flag).iter().all(|&f| f == 0.0), "{flag} set");
    }
    // After 25 s the legs close (within a leg's closing time) and the rover coasts: no leg
    // pushes any more, so the speed only decays (rolling resistance of Surface 1 is small).
    for j in 1..=4 {
        let gamma = during(&t, &format!("leg[{j}].gamma"), 26.0, 30.0);
        assert!(
            gamma.iter().all(|g| g.abs() < 1e-6),
            "leg {j} open after 26 s"
        );
    }
    let omega = during(&t, "omega", 26.0, 30.0);
    assert!(
        omega.windows(2).all(|w| w[1] <= w[0] + 1e-9),
        "omega grew while coasting"
    );
    assert!(
        omega[omega.len() - 1] < omega[0],
        "no deceleration while coasting"
    );
}

#[test]
fn a_bad_input_file_is_one_clear_error() {
    let dir = scratch("input_file_errors");
    for (name, table, needle) in [
        ("typo", "time,actuat\n0,1\n", "did you mean actuate"),
        ("output", "time,theta\n0,1\n", "it is not an input"),
        (
            "unsorted",
            "time,actuate\n1,0\n0,1\n",
            "times must not decrease",
        ),
        ("nan", "time,leg[1].cmd\n0,nan\n", "not a finite number"),
    ] {
        let inputs = dir.join(format!("{name}.csv"));
        std::fs::write(&inputs, table).unwrap();
        let out = output(
            trrex()
                .arg("simulate")
                .arg(cylinder_fmu())
                .args(["--stop-time", "0.1"])
                .arg("--input-file")
                .arg(&inputs)
                .arg("--out")
                .arg(dir.join("out.csv")),
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{name}: {}", text(&out));
        assert_eq!(err.lines().count(), 1, "{name}: one line: {err}");
        assert!(
            err.starts_with("trrex: error: input file") && err.contains(needle),
            "{name}: missing '{needle}' in: {err}"
        );
    }
}
