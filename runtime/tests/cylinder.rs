//! The runtime on the project's real FMU, `trrex_cylinder.fmu` (packaged by `cargo xtask fmu`
//! if missing): its interface as the SPEC fixes it, a short actuated run, two independent
//! instances in one master, and a wrong GUID in an edited copy.

mod support;

use std::io::Read;

use support::*;
use trrex::fmi::instance::{Fmu, Instance};
use trrex::fmi::model_description::{Causality, VarType};
use trrex::master::{Experiment, Master, MasterOptions};
use trrex::results::Recording;

const PARAMETERS: [&str; 16] = [
    "Rw",
    "h1",
    "h2",
    "lx",
    "ly",
    "M",
    "mL",
    "IzB",
    "IzC",
    "g",
    "Crr",
    "mu_s",
    "beta",
    "controller",
    "OmegaL",
    "formulation",
];
const OUTPUTS: [&str; 13] = [
    "theta",
    "omega",
    "x",
    "leg[1].gamma",
    "leg[2].gamma",
    "leg[3].gamma",
    "leg[4].gamma",
    "F_N",
    "F_fr",
    "slip_ratio",
    "slipping",
    "interference",
    "stalled",
];

#[test]
fn interface_matches_the_spec() {
    let path = cylinder_fmu();
    let fmu = Fmu::open(&path).unwrap();
    let md = fmu.model_description();
    assert_eq!(md.co_simulation.model_identifier, "trrex_cylinder");
    for p in PARAMETERS {
        let v = md
            .variable(p)
            .unwrap_or_else(|| panic!("parameter {p} missing"));
        assert_eq!(v.causality, Causality::Parameter, "{p}");
    }
    for o in OUTPUTS {
        let v = md
            .variable(o)
            .unwrap_or_else(|| panic!("output {o} missing"));
        assert_eq!(v.causality, Causality::Output, "{o}");
    }
    for i in 1..=4 {
        let v = md.variable(&format!("leg[{i}].cmd")).unwrap();
        assert_eq!((v.causality, v.ty), (Causality::Input, VarType::Real));
    }
    assert_eq!(md.variable("actuate").unwrap().ty, VarType::Boolean);
    assert_eq!(md.variable("theta").unwrap().unit.as_deref(), Some("rad"));
    assert_eq!(md.variable("F_N").unwrap().unit.as_deref(), Some("N"));
}

fn run_cylinder(fmu: &Fmu, names: &[&str]) -> Recording {
    let exp = Experiment {
        start_time: 0.0,
        stop_time: 1.0,
        step: 0.01,
        tolerance: None,
    };
    let fmus = names.iter().map(|n| (n.to_string(), fmu.clone())).collect();
    let mut m = Master::new(fmus, exp, MasterOptions::default()).unwrap();
    for n in names {
        let q = |v: &str| {
            if names.len() == 1 {
                v.to_string()
            } else {
                format!("{n}.{v}")
            }
        };
        m.set_value(&q("controller"), "0").unwrap();
        m.set_value(&q("leg[1].cmd"), "1").unwrap();
    }
    let mut rec = Recording::default();
    let s = m.run(None, &mut rec, &mut |_| {}).unwrap();
    assert_eq!(s.end_time, 1.0);
    rec
}

#[test]
fn actuated_run_gives_finite_physical_outputs() {
    let path = cylinder_fmu();
    let fmu = Fmu::open(&path).unwrap();
    let rec = run_cylinder(&fmu, &["cyl"]);
    assert_eq!(rec.time.len(), 101);
    let col = |n: &str| &rec.values[rec.columns.iter().position(|c| c.name == n).unwrap()];
    for c in &rec.columns {
        let j = rec.columns.iter().position(|x| x.name == c.name).unwrap();
        assert!(
            rec.values[j].iter().all(|v| v.is_finite()),
            "{} not finite",
            c.name
        );
    }
    let md = fmu.model_description();
    let start = |n: &str| match md.variable(n).and_then(|v| v.start.clone()) {
        Some(trrex::fmi::model_description::Value::Real(x)) => x,
        other => panic!("no Real start value for {n}: {other:?}"),
    };
    // Leg 1 commanded open (cmd 1): it opens (γ ≥ 0 opens a leg) to the opening angle.
    let gamma1 = *col("leg[1].gamma").last().unwrap();
    let opening = start("opening_angle");
    assert!(
        (gamma1 - opening).abs() < 1e-6,
        "leg 1 at {gamma1} rad, commanded open to {opening} rad"
    );
    // The rover stands on the ground: the normal force pushes up (F_N > 0) and stays near the
    // weight while one leg opens and the rover rocks.
    let weight = (start("M") + 4.0 * start("mL")) * start("g");
    for f in col("F_N") {
        assert!(
            *f > 0.5 * weight && *f < 1.5 * weight,
            "F_N = {f} N, weight {weight} N"
        );
    }
}

#[test]
fn two_instances_are_independent_and_identical() {
    let path = cylinder_fmu();
    let fmu = Fmu::open(&path).unwrap();
    let rec = run_cylinder(&fmu, &["a", "b"]);
    let half = rec.columns.len() / 2;
    for j in 0..half {
        assert_eq!(
            rec.columns[j].name.replacen("a.", "b.", 1),
            rec.columns[j + half].name
        );
        assert_eq!(
            rec.values[j],
            rec.values[j + half],
            "{}",
            rec.columns[j].name
        );
    }
}

#[test]
fn edited_guid_is_refused() {
    let path = cylinder_fmu();
    let dir = tempfile::tempdir().unwrap();
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&path).unwrap()).unwrap();
    let mut entries = Vec::new();
    for i in 0..zip.len() {
        let mut e = zip.by_index(i).unwrap();
        if e.is_dir() {
            continue;
        }
        let name = e.name().unwrap().into_owned();
        let mut data = Vec::new();
        e.read_to_end(&mut data).unwrap();
        if name == "modelDescription.xml" {
            let xml = String::from_utf8(data).unwrap();
            let start = xml.find("guid=\"").unwrap() + 6;
            let end = start + xml[start..].find('"').unwrap();
            data = format!(
                "{}{{deadbeef-0000-0000-0000-000000000000}}{}",
                &xml[..start],
                &xml[end..]
            )
            .into_bytes();
        }
        entries.push(Entry::File(name, data));
    }
    let copy = dir.path().join("guid.fmu");
    write_zip(&copy, &entries);
    let fmu = Fmu::open(&copy).unwrap();
    let e = Instance::instantiate(&fmu, "cyl", false)
        .err()
        .expect("wrong GUID accepted");
    assert!(
        e.to_string().contains("fmi2Instantiate of 'cyl' failed"),
        "{e}"
    );
}
