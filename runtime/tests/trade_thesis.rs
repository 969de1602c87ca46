//! `trrex trade --thesis-data`: the normalisation and AHP reproduce the thesis's Tables 7.2,
//! 7.4, 7.6, 7.9-7.13, 8.1 and 8.2 to their printed precision. The few printed values that
//! cannot be reproduced from the printed raw data are listed with the reason; the test fails
//! if any other value differs, or if a listed one starts to agree (then the list is stale).

use trrex::trade::ahp::Polarity;
use trrex::trade::spec::TradeSpec;
use trrex::trade::{analyse, final_level, TradeResult};

/// A printed table: (row label, printed values), all with `decimals` decimals.
struct Printed {
    table: &'static str,
    decimals: i32,
    rows: Vec<(&'static str, [f64; 4])>,
}

fn printed() -> Vec<Printed> {
    vec![
        Printed {
            table: "7.2",
            decimals: 2,
            rows: vec![
                ("DRM1.speed", [0.19, 0.28, 0.28, 0.26]),
                ("DRM1.a_rms", [0.27, 0.25, 0.28, 0.20]),
                ("DRM1.pitch_rms", [0.05, 0.06, 0.38, 0.51]),
                ("DRM1.peak_power", [0.27, 0.31, 0.19, 0.23]),
                ("DRM1.mean_power", [0.32, 0.38, 0.14, 0.16]),
                ("DRM1.total", [1.11, 1.27, 1.26, 1.36]),
                ("DRM1.score", [8.16, 9.35, 9.29, 10.00]),
            ],
        },
        Printed {
            table: "7.4",
            decimals: 3,
            rows: vec![
                ("DRM2.speed", [0.053, 0.211, 0.395, 0.342]),
                ("DRM2.a_rms", [0.332, 0.093, 0.284, 0.291]),
                ("DRM2.roll_rms", [0.028, 0.028, 0.706, 0.238]),
                ("DRM2.mean_power", [0.316, 0.614, 0.035, 0.034]),
                ("DRM2.peak_power", [0.329, 0.554, 0.072, 0.046]),
            ],
        },
        Printed {
            table: "7.4",
            decimals: 2,
            rows: vec![
                ("DRM2.total", [1.06, 1.50, 1.49, 0.95]),
                ("DRM2.score", [7.05, 10.00, 9.94, 6.34]),
            ],
        },
        Printed {
            table: "7.6",
            decimals: 4,
            rows: vec![
                ("DRM3.min_steering_radius", [0.1985, 0.1134, 0.1588, 0.5293]),
                ("DRM3.position_error", [0.9702, 0.0045, 0.0017, 0.0237]),
                ("DRM3.slip_stability", [0.3448, 0.1724, 0.2241, 0.2586]),
            ],
        },
        Printed {
            table: "7.6",
            decimals: 2,
            rows: vec![
                ("DRM3.total", [1.51, 0.29, 0.38, 0.81]),
                ("DRM3.score", [10.00, 1.92, 2.54, 5.36]),
            ],
        },
        Printed {
            table: "7.9-7.12",
            decimals: 2,
            rows: vec![
                ("failure.colsum", [6.33, 3.58, 2.50, 10.00]),
                ("failure.N", [0.16, 0.09, 0.20, 0.30]),
                ("failure.O", [0.47, 0.28, 0.20, 0.40]),
                ("failure.R", [0.32, 0.56, 0.40, 0.20]),
                ("failure.M", [0.05, 0.07, 0.20, 0.10]),
                ("failure.sumrow", [0.75, 1.35, 1.47, 0.42]),
                ("failure.score", [5.09, 9.18, 10.00, 2.87]),
                ("struct.colsum", [10.00, 3.67, 2.00, 8.50]),
                ("struct.N", [0.10, 0.09, 0.13, 0.06]),
                ("struct.O", [0.30, 0.27, 0.25, 0.35]),
                ("struct.R", [0.40, 0.55, 0.50, 0.47]),
                ("struct.M", [0.20, 0.09, 0.13, 0.12]),
                ("struct.sumrow", [0.37, 1.18, 1.92, 0.53]),
                ("struct.score", [1.96, 6.14, 10.00, 2.78]),
                ("actuators.colsum", [6.33, 2.00, 4.75, 13.00]),
                ("actuators.N", [0.16, 0.17, 0.11, 0.23]),
                ("actuators.O", [0.47, 0.50, 0.63, 0.38]),
                ("actuators.R", [0.32, 0.17, 0.21, 0.31]),
                ("actuators.M", [0.05, 0.17, 0.05, 0.08]),
                ("actuators.sumrow", [0.66, 1.99, 1.00, 0.35]),
                ("actuators.score", [3.32, 10.00, 5.03, 1.75]),
                ("control.colsum", [2.25, 6.33, 6.33, 11.00]),
                ("control.N", [0.44, 0.32, 0.32, 0.36]),
                ("control.O", [0.22, 0.16, 0.47, 0.27]),
                ("control.R", [0.22, 0.05, 0.16, 0.27]),
                ("control.M", [0.11, 0.47, 0.05, 0.09]),
                ("control.sumrow", [1.44, 1.13, 0.71, 0.73]),
                ("control.score", [10.00, 7.82, 4.90, 5.06]),
            ],
        },
        Printed {
            table: "7.13",
            decimals: 4,
            rows: vec![
                ("failure.sumrow", [0.7509, 1.3528, 1.4739, 0.4224]),
                ("struct.sumrow", [0.3747, 1.1757, 1.9160, 0.5336]),
                ("actuators.sumrow", [0.6606, 1.9899, 1.0007, 0.3489]),
                ("control.sumrow", [1.4397, 1.1265, 0.7055, 0.7283]),
                ("complexity.total", [3.2259, 5.6448, 5.0961, 2.0331]),
            ],
        },
    ]
}

/// The computed value of a printed row.
fn computed(r: &TradeResult, row: &str) -> Vec<f64> {
    let (head, tail) = row.split_once('.').unwrap();
    let arch = |k: usize| k;
    if let Some((_, t)) = r.drms.iter().find(|(n, _)| n == head) {
        return match tail {
            "total" => t.totals.clone(),
            "score" => t.scores.clone(),
            crit => {
                let k = r
                    .raw
                    .iter()
                    .filter(|x| x.drm == head)
                    .position(|x| x.criterion == crit)
                    .unwrap();
                t.rows[k].clone()
            }
        };
    }
    if let Some((_, _, p)) = r.complexity.iter().find(|(n, _, _)| n == head) {
        return match tail {
            "colsum" => p.column_sums.clone(),
            "sumrow" => p.row_sums.clone(),
            "score" => p.scores.clone(),
            letter => {
                let i = arch("NORM".find(letter).unwrap());
                p.normalised[i].clone()
            }
        };
    }
    match head {
        "complexity" => r.complexity_total.clone(),
        "final_raw" => r
            .final_raw
            .iter()
            .find(|(n, _)| n == tail)
            .unwrap()
            .1
            .clone(),
        "final" => match tail {
            "total" => r.final_table.totals.clone(),
            "score" => r.final_table.scores.clone(),
            name => {
                let k = r.final_names.iter().position(|n| n == name).unwrap();
                r.final_table.rows[k].clone()
            }
        },
        _ => panic!("no row {row}"),
    }
}

/// Printed values that the printed raw data cannot give: (table, row, architecture column
/// 0 = RB … 3 = HBD, printed value, why).
const NOT_REPRODUCIBLE: &[(&str, &str, usize, f64, &str)] = &[
    // The raw tables print two or three significant digits; the thesis normalised unrounded
    // values, and where a value sits near a rounding edge the printed raw data cannot give it.
    ("7.2", "DRM1.score", 0, 8.16, "totals from unrounded Table 7.1 data: Table 8.1 prints RB 1.108 and HBD 1.358 (8.159), the printed raw data give 1.1086 and 1.3591 (8.152)"),
    ("7.4", "DRM2.a_rms", 0, 0.332, "Table 7.3 prints the accelerations to 2 digits (0.23 0.82 0.27 0.26): 1/x of the rounded values gives 0.3315"),
    ("7.4", "DRM2.a_rms", 2, 0.284, "as above: 0.2824 from 0.27 (0.284 needs ≈ 0.2685)"),
    ("7.4", "DRM2.a_rms", 3, 0.291, "as above: 0.2932 from 0.26 (0.291 needs ≈ 0.262)"),
    ("7.4", "DRM2.roll_rms", 3, 0.238, "Table 7.3's 2.80° gives 0.2372; 0.238 needs ≈ 2.79°"),
    ("7.4", "DRM2.score", 3, 6.34, "follows from the rows above: 0.9523/1.4998 = 6.350; Table 8.1's 0.951/1.500 gives 6.34"),
    ("7.6", "DRM3.position_error", 0, 0.9702, "Table 7.5 prints RB's error as 0.006 m; the printed row needs ≈ 0.0055 m (1/x dominates the row)"),
    ("7.6", "DRM3.position_error", 1, 0.0045, "same cause: with 0.006 m the row sum is 172.2 instead of ≈ 186.7"),
    ("7.6", "DRM3.position_error", 2, 0.0017, "same cause"),
    ("7.6", "DRM3.position_error", 3, 0.0237, "same cause"),
    ("7.6", "DRM3.score", 2, 2.54, "follows from the position-error row (2.547 from the printed raw data)"),
    ("7.6", "DRM3.score", 3, 5.36, "follows from the position-error row (5.385 from the printed raw data)"),
    ("8.2", "final.score", 1, 9.24, "from the printed Table 8.1 the score is 9.246 (the totals 1.2702/1.3738), printed 9.24: the thesis truncated or used unrounded Table 8.1 values"),
];

/// Table 8.1 as printed, the thesis's own first-level results, with Table 7.7's masses (the
/// printed reciprocal masses 0.007/0.008 are too rounded to normalise).
fn printed_table_8_1() -> Vec<(String, Vec<f64>, Polarity)> {
    let h = Polarity::Higher;
    vec![
        ("DRM1".into(), vec![1.108, 1.271, 1.262, 1.358], h),
        ("DRM2".into(), vec![1.058, 1.500, 1.491, 0.951], h),
        ("DRM3".into(), vec![1.513, 0.290, 0.385, 0.812], h),
        (
            "mass".into(),
            vec![146.0, 128.6, 127.2, 149.2],
            Polarity::Lower,
        ),
        ("complexity".into(), vec![3.226, 5.645, 5.096, 2.033], h),
    ]
}

/// Table 8.2 as printed (2 decimals).
fn printed_table_8_2() -> Vec<(&'static str, [f64; 4])> {
    vec![
        ("DRM1", [0.22, 0.25, 0.25, 0.27]),
        ("DRM2", [0.21, 0.30, 0.30, 0.19]),
        ("DRM3", [0.50, 0.10, 0.13, 0.27]),
        ("mass", [0.23, 0.27, 0.27, 0.23]),
        ("complexity", [0.20, 0.35, 0.32, 0.13]),
        ("total", [1.37, 1.27, 1.27, 1.09]),
        ("score", [10.00, 9.24, 9.22, 7.93]),
    ]
}

#[test]
fn thesis_tables_are_reproduced_to_printed_precision() {
    let spec = TradeSpec::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scripts/lunar/trade.toml"
    )))
    .unwrap();
    let r = analyse(&spec, &TradeSpec::thesis()).unwrap();
    let mut mismatches = Vec::new();
    let mut checked = 0;
    for p in printed() {
        let half = 0.5 * 10f64.powi(-p.decimals) + 1e-12;
        for (row, values) in &p.rows {
            let c = computed(&r, row);
            for (k, (&pv, &cv)) in values.iter().zip(&c).enumerate() {
                checked += 1;
                if (pv - cv).abs() > half {
                    mismatches.push((p.table, *row, k, pv, cv));
                }
            }
        }
    }
    // Table 8.2 from the thesis's own Table 8.1 (each stage from its printed inputs).
    let (_, fin) = final_level(&printed_table_8_1(), &Default::default()).unwrap();
    for (k, (row, values)) in printed_table_8_2().iter().enumerate() {
        let c = match *row {
            "total" => fin.totals.clone(),
            "score" => fin.scores.clone(),
            _ => fin.rows[k].clone(),
        };
        for (col, (&pv, &cv)) in values.iter().zip(&c).enumerate() {
            checked += 1;
            if (pv - cv).abs() > 0.005 + 1e-12 {
                mismatches.push((
                    "8.2",
                    if *row == "score" { "final.score" } else { row },
                    col,
                    pv,
                    cv,
                ));
            }
        }
    }
    // Table 8.1 computed from the printed raw data agrees with the printed one within the raw
    // data's rounding (0.003).
    for (name, printed, _) in printed_table_8_1().iter().filter(|r| r.0 != "mass") {
        let ours = computed(&r, &format!("final_raw.{name}"));
        for (a, b) in printed.iter().zip(&ours) {
            assert!(
                (a - b).abs() < 3e-3,
                "Table 8.1 {name}: printed {a}, computed {b}"
            );
        }
    }
    for m in &mismatches {
        eprintln!(
            "table {} row {} column {}: printed {} computed {}",
            m.0, m.1, m.2, m.3, m.4
        );
    }
    let listed: Vec<(&str, &str, usize, f64)> = NOT_REPRODUCIBLE
        .iter()
        .map(|x| (x.0, x.1, x.2, x.3))
        .collect();
    let found: Vec<(&str, &str, usize, f64)> =
        mismatches.iter().map(|x| (x.0, x.1, x.2, x.3)).collect();
    assert_eq!(
        found, listed,
        "the values that differ from the printed tables ({checked} checked)"
    );
    assert!(checked > 200);
}

#[test]
fn trade_writes_the_tables_report_and_ranking() {
    let out = tempfile::tempdir().unwrap();
    let spec = std::path::PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scripts/lunar/trade.toml"
    ));
    let opts = trrex::trade::TradeOptions::new(spec.clone(), true, out.path().to_path_buf());
    let dir = trrex::trade::run(&opts).unwrap();
    assert_eq!(dir, out.path().join("thesis"));
    for f in ["raw.csv", "normalised.csv", "complexity.csv", "final.csv"] {
        let text = std::fs::read_to_string(dir.join(f)).unwrap();
        assert!(
            text.starts_with("criterion,RB,2BG,4WA,HBD\n"),
            "{f}: {text}"
        );
        assert!(text.lines().count() > 4, "{f}");
    }
    let fin = std::fs::read_to_string(dir.join("final.csv")).unwrap();
    let last = fin.lines().last().unwrap();
    assert!(last.starts_with("score,10,"), "{last}");
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(
        report.contains("Ranking: RB (10.00) > 2BG") && report.contains("not the reciprocal"),
        "{report}"
    );
    assert!(std::fs::read_to_string(dir.join("ranking.svg"))
        .unwrap()
        .contains("<svg"));
    // Without --thesis-data the simulations need the FMU: a missing one is named.
    let err = trrex::trade::run(&trrex::trade::TradeOptions {
        thesis_data: false,
        fmu: Some(out.path().join("no_such.fmu")),
        ..opts
    })
    .unwrap_err();
    assert!(
        err.contains("no_such.fmu") && err.contains("cargo xtask fmu"),
        "{err}"
    );
}

#[test]
fn a_bad_trade_file_is_refused_with_file_line_and_field() {
    let text = "name = \"x\"\n[[drm]]\nname = \"DRM1\"\ncriteria = [{ name = \"speed\", polarity = \"upward\" }]\n[mass]\npolarity = \"lower\"\ncomplexity = []\n";
    let err = TradeSpec::parse("bad.toml", text).unwrap_err();
    assert!(
        err.starts_with("bad.toml:4:") && err.contains("upward"),
        "{err}"
    );
    let text = "[[drm]]\nname = \"DRM1\"\ncriteria = []\n[mass]\npolarity = \"lower\"\n[[complexity]]\nname = \"c\"\nmatrix = [[1, \"1/0\"], [1, 1]]\n";
    let err = TradeSpec::parse("bad.toml", text).unwrap_err();
    assert!(err.contains("bad.toml:8:") && err.contains("1/0"), "{err}");
}
