//! Mission engine tests against an in-memory simulation (no FMU needed).

use std::collections::HashMap;
use std::f64::consts::PI;
use std::path::Path;
use std::time::Duration;

use super::*;
use crate::master::{VarRef, VarType};

/// A toy simulation: named variables of each type, a clock, and the log.
struct MockSim {
    t: f64,
    dt: f64,
    vars: Vec<(String, VarType, Dynamic)>,
    log: Vec<String>,
    reads: usize,
}

impl MockSim {
    fn new() -> Self {
        Self::with(&[
            ("theta", VarType::Real, Dynamic::from_float(0.0)),
            ("omega", VarType::Real, Dynamic::from_float(0.0)),
            ("leg[1].cmd", VarType::Real, Dynamic::from_float(0.0)),
            ("controller", VarType::Integer, Dynamic::from_int(2)),
            ("actuate", VarType::Boolean, Dynamic::from_bool(false)),
            ("label", VarType::String, Dynamic::from("none")),
        ])
    }

    /// The variables of the cylinder FMU the mission script uses, built-in controller off.
    fn cylinder() -> Self {
        let real = |n: &str| (n.to_owned(), VarType::Real, Dynamic::from_float(0.0));
        let boolean = |n: &str| (n.to_owned(), VarType::Boolean, Dynamic::from_bool(false));
        let mut vars = vec![real("theta"), real("omega"), real("x")];
        vars.extend((1..=4).map(|j| real(&format!("leg[{j}].cmd"))));
        vars.extend(["interference", "slipping", "stalled"].map(boolean));
        vars.push(("controller".into(), VarType::Integer, Dynamic::from_int(0)));
        vars.push(("direction".into(), VarType::Integer, Dynamic::from_int(1)));
        // The FMU's controller setting (its defaults: models/src/cylinder PROTOTYPE_CONTROLLER).
        for (n, v) in [("open_angle", -2.0), ("range", 1.25), ("OmegaL", 4.0 * PI)] {
            vars.push((n.into(), VarType::Real, Dynamic::from_float(v)));
        }
        Self {
            t: 0.0,
            dt: 0.001,
            vars,
            log: Vec::new(),
            reads: 0,
        }
    }

    fn with(vars: &[(&str, VarType, Dynamic)]) -> Self {
        Self {
            t: 0.0,
            dt: 0.01,
            vars: vars
                .iter()
                .map(|(n, t, v)| ((*n).to_owned(), *t, v.clone()))
                .collect(),
            log: Vec::new(),
            reads: 0,
        }
    }
    fn value(&self, name: &str) -> Dynamic {
        self.vars.iter().find(|v| v.0 == name).unwrap().2.clone()
    }
    fn put(&mut self, name: &str, x: Dynamic) {
        self.vars.iter_mut().find(|v| v.0 == name).unwrap().2 = x;
    }
    fn names(&self) -> Vec<String> {
        self.vars.iter().map(|v| v.0.clone()).collect()
    }
    fn slot(&mut self, v: VarRef) -> &mut Dynamic {
        &mut self.vars[v.index].2
    }
}

impl SimAccess for MockSim {
    fn time(&self) -> f64 {
        self.t
    }
    fn step_size(&self) -> f64 {
        self.dt
    }
    fn stop_time(&self) -> f64 {
        10.0
    }
    fn resolve(&self, name: &str) -> Result<VarRef, MasterError> {
        let index = self
            .vars
            .iter()
            .position(|v| v.0 == name)
            .ok_or_else(|| MasterError::UnknownVariable(name.to_owned()))?;
        Ok(VarRef {
            fmu: 0,
            vr: index as u32,
            ty: self.vars[index].1,
            index,
        })
    }
    fn get_real(&mut self, v: VarRef) -> Result<f64, MasterError> {
        self.reads += 1;
        Ok(self.slot(v).as_float().unwrap())
    }
    fn set_real(&mut self, v: VarRef, x: f64) -> Result<(), MasterError> {
        *self.slot(v) = Dynamic::from_float(x);
        Ok(())
    }
    fn get_integer(&mut self, v: VarRef) -> Result<i32, MasterError> {
        Ok(self.slot(v).as_int().unwrap() as i32)
    }
    fn set_integer(&mut self, v: VarRef, x: i32) -> Result<(), MasterError> {
        *self.slot(v) = Dynamic::from_int(x.into());
        Ok(())
    }
    fn get_boolean(&mut self, v: VarRef) -> Result<bool, MasterError> {
        Ok(self.slot(v).as_bool().unwrap())
    }
    fn set_boolean(&mut self, v: VarRef, x: bool) -> Result<(), MasterError> {
        *self.slot(v) = Dynamic::from_bool(x);
        Ok(())
    }
    fn get_string(&mut self, v: VarRef) -> Result<String, MasterError> {
        Ok(self.slot(v).to_string())
    }
    fn set_string(&mut self, v: VarRef, x: &str) -> Result<(), MasterError> {
        *self.slot(v) = Dynamic::from(x.to_owned());
        Ok(())
    }
    fn name_of(&self, v: VarRef) -> String {
        self.vars[v.index].0.clone()
    }
    fn log(&mut self, msg: &str) {
        self.log.push(format!("t={}: {msg}", self.t));
    }
}

fn mission(src: &str) -> Mission {
    Mission::from_source("test.rhai", src, Limits::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn compile_error(src: &str) -> String {
    match Mission::from_source("test.rhai", src, Limits::default()) {
        Ok(_) => panic!("script compiled"),
        Err(e) => e.to_string(),
    }
}

/// Runs start, `steps` steps (advancing the clock), finish; returns the first error.
fn run(m: &mut Mission, sim: &mut MockSim, steps: usize) -> Result<Control, MasterError> {
    let mut c = m.start(sim)?;
    for _ in 0..steps {
        if c != Control::Continue {
            break;
        }
        c = m.step(sim)?;
        sim.t += sim.dt;
    }
    m.finish(sim)?;
    Ok(c)
}

#[test]
fn reads_writes_typed_variables_and_keeps_state_in_this() {
    let mut m = mission(
        r#"
        fn init(sim) { this.n = 0; sim.set("controller", 0); sim.set("label", "go"); }
        fn on_step(sim) {
            this.n += 1;
            sim.set("leg[1].cmd", sim.get("theta") * 2);
            sim.set("actuate", sim.get("controller") == 0);
            sim.set("omega", 3);           // an int into a Real is fine
        }
        fn finish(sim) { sim.log(`steps ${this.n}`); }
        "#,
    );
    let mut sim = MockSim::new();
    sim.put("theta", Dynamic::from_float(0.25));
    assert_eq!(run(&mut m, &mut sim, 5).unwrap(), Control::Continue);
    assert_eq!(sim.value("leg[1].cmd").as_float().unwrap(), 0.5);
    assert_eq!(sim.value("controller").as_int().unwrap(), 0);
    assert!(sim.value("actuate").as_bool().unwrap());
    assert_eq!(sim.value("omega").as_float().unwrap(), 3.0);
    assert_eq!(sim.value("label").to_string(), "go");
    assert_eq!(sim.log.last().unwrap(), "t=0.05: steps 5");
}

#[test]
fn stop_ends_the_run_with_the_reason() {
    let mut m = mission(r#"fn on_step(sim) { if sim.after(0.03) { sim.stop("done at 0.03"); } }"#);
    let mut sim = MockSim::new();
    let c = run(&mut m, &mut sim, 100).unwrap();
    assert_eq!(
        c,
        Control::Stop {
            reason: "done at 0.03".into()
        }
    );
    assert!(
        (sim.t - 0.04).abs() < 1e-12,
        "stopped after the 4th step, t = {}",
        sim.t
    );
}

#[test]
fn helpers_detect_edges_time_and_modes() {
    let mut m = mission(
        r#"
        fn init(sim) { this.rises = 0; this.falls = 0; sim.timer_start("run"); }
        fn on_step(sim) {
            let up = sim.get("theta") > 0.5;
            if sim.rising("up", up) { this.rises += 1; sim.enter("HIGH"); }
            if sim.falling("up", up) { this.falls += 1; sim.enter("LOW"); }
            this.mode = sim.mode;
            this.tim = sim.time_in_mode;
            this.el = sim.elapsed("run");
            this.w = wrap_2pi(-PI() / 2);
            this.d = deg(rad(90));
        }
        "#,
    );
    let mut sim = MockSim::new();
    m.start(&mut sim).unwrap();
    for (i, th) in [0.0, 1.0, 1.0, 0.0, 1.0, 1.0].into_iter().enumerate() {
        sim.t = i as f64 * 0.5;
        sim.put("theta", Dynamic::from_float(th));
        m.step(&mut sim).unwrap();
    }
    let s = m.state().read_lock::<Map>().unwrap().clone();
    assert_eq!(s["rises"].as_int().unwrap(), 2);
    assert_eq!(s["falls"].as_int().unwrap(), 1);
    assert_eq!(s["mode"].to_string(), "HIGH");
    assert_eq!(
        s["tim"].as_float().unwrap(),
        0.5,
        "entered HIGH at 2.0, now 2.5"
    );
    assert_eq!(s["el"].as_float().unwrap(), 2.5);
    assert!((s["w"].as_float().unwrap() - 1.5 * std::f64::consts::PI).abs() < 1e-12);
    assert!((s["d"].as_float().unwrap() - 90.0).abs() < 1e-12);
    assert!(sim.log.iter().any(|l| l.ends_with("mode HIGH -> LOW")));
}

/// A mission reading `n` literal names `v0`..`v{n-1}` (value i each) for `steps` steps; the
/// sum it computes, what the sum must be, and the name-map lookups made.
fn read_literal_names(n: i32, steps: usize) -> (f64, f64, u64) {
    let vars: Vec<(String, VarType, Dynamic)> = (0..n)
        .map(|i| {
            (
                format!("v{i}"),
                VarType::Real,
                Dynamic::from_float(f64::from(i)),
            )
        })
        .collect();
    let refs: Vec<(&str, VarType, Dynamic)> = vars
        .iter()
        .map(|(n, t, d)| (n.as_str(), *t, d.clone()))
        .collect();
    let reads: Vec<String> = (0..n)
        .map(|i| format!("sim.get(\"v{i}\") * {}.0", i + 1))
        .collect();
    let src = format!(
        "fn init(sim) {{ this.sum = 0.0; }}\nfn on_step(sim) {{ this.sum += {}; }}",
        reads.join(" + ")
    );
    let mut m = mission(&src);
    let mut sim = MockSim::with(&refs);
    run(&mut m, &mut sim, steps).unwrap();
    let expected: f64 = (0..n).map(|i| f64::from(i) * f64::from(i + 1)).sum::<f64>() * steps as f64;
    let sum = m.state().read_lock::<Map>().unwrap()["sum"]
        .as_float()
        .unwrap();
    let lookups = m.handle.lock().name_lookups;
    (sum, expected, lookups)
}

#[test]
fn literal_names_are_found_by_identity_and_built_names_by_the_map() {
    // As many literal names as the identity table holds: the map is asked once per name.
    let (sum, expected, lookups) = read_literal_names(32, 50);
    assert_eq!(sum, expected);
    assert_eq!(lookups, 32, "map lookups for 32 names read 50 times each");
    // More names than it holds: entries are replaced, and every value must still come from
    // its own variable.
    let (sum, expected, lookups) = read_literal_names(40, 50);
    assert_eq!(sum, expected);
    assert!(lookups >= 40, "{lookups}");

    // Two literal names, read 100 times each: the map is asked once per name.
    let mut m = mission(r#"fn on_step(sim) { sim.set("omega", sim.get("theta") + 1.0); }"#);
    run(&mut m, &mut MockSim::new(), 100).unwrap();
    assert_eq!(m.handle.lock().name_lookups, 2);
    // A name built at run time is a new string every time: the map answers. (Not
    // `"the" + "ta"`: the optimizer folds that into one literal.)
    let mut m = mission(r#"fn on_step(sim) { let n = "the"; n += "ta"; let a = sim.get(n); }"#);
    run(&mut m, &mut MockSim::new(), 100).unwrap();
    assert_eq!(m.handle.lock().name_lookups, 100);
}

#[test]
fn names_are_resolved_once() {
    let mut m = mission(r#"fn on_step(sim) { let a = sim.get("theta"); }"#);
    let mut sim = MockSim::new();
    run(&mut m, &mut sim, 3).unwrap();
    assert_eq!(m.handle.lock().vars.len(), 1);
    assert_eq!(sim.reads, 3, "one read per step");
}

#[test]
fn syntax_errors_name_file_line_and_column() {
    let e = compile_error("fn on_step(sim) {\n    let x = 1 +;\n}\n");
    assert!(e.contains("test.rhai:2:"), "{e}");
    let e = compile_error("fn on_step(sim) {\n    let a = thetta * 2;\n}\n");
    assert!(
        e.contains("test.rhai:2:13: unknown variable 'thetta'"),
        "{e}"
    );
}

#[test]
fn missing_or_malformed_callbacks_are_refused() {
    assert!(compile_error("fn step(sim) {}").contains("no 'fn on_step(sim)'"));
    assert!(compile_error("fn on_step() {}").contains("exactly one parameter"));
}

#[test]
fn sandbox_refuses_eval_and_imports() {
    // Whether rhai refuses these while compiling or when run, the script must not get far.
    for (src, line) in [
        ("fn on_step(sim) {\n    eval(\"1\");\n}", "test.rhai:2:"),
        ("import \"os\" as os;\nfn on_step(sim) {}", "test.rhai:1:"),
    ] {
        let e = match Mission::from_source("test.rhai", src, Limits::default()) {
            Err(e) => e.to_string(),
            Ok(mut m) => run(&mut m, &mut MockSim::new(), 1).unwrap_err().to_string(),
        };
        assert!(e.contains(line), "{e}");
    }
}

#[test]
fn unknown_fmu_variable_lists_close_matches_with_position() {
    let mut m = mission("fn on_step(sim) {\n    let a = sim.get(\"thetta\");\n}\n");
    let mut sim = MockSim::new();
    m.set_variable_names(sim.names());
    let e = run(&mut m, &mut sim, 1).unwrap_err().to_string();
    assert!(e.contains("test.rhai:2:"), "{e}");
    assert!(
        e.contains("unknown FMU variable 'thetta'; close matches: theta"),
        "{e}"
    );
    assert!(e.contains("on_step at t = 0 s"), "{e}");
}

#[test]
fn wrong_value_types_are_errors() {
    for (src, want) in [
        (r#"sim.set("actuate", 1)"#, "'actuate' is Boolean"),
        (r#"sim.set("controller", 0.5)"#, "'controller' is Integer"),
        (r#"sim.set("theta", true)"#, "'theta' is Real"),
    ] {
        let mut m = mission(&format!("fn on_step(sim) {{ {src}; }}"));
        let e = run(&mut m, &mut MockSim::new(), 1).unwrap_err().to_string();
        assert!(e.contains(want) && e.contains("test.rhai:1:"), "{e}");
    }
}

#[test]
fn runaway_script_is_stopped_by_the_operation_limit() {
    let limits = Limits {
        max_operations: 100_000,
        max_wall_time: Duration::from_secs(600), // only the operation count may stop it
        ..Limits::default()
    };
    let src = "fn on_step(sim) {\n    let n = 0;\n    loop { n += 1; }\n}\n";
    let mut m = Mission::from_source("test.rhai", src, limits).unwrap();
    let e = run(&mut m, &mut MockSim::new(), 1).unwrap_err().to_string();
    assert!(e.contains("operation limit"), "{e}");
    // rhai reports no position for this limit: the message points at the callback.
    assert!(e.contains("test.rhai:1:1:"), "{e}");
}

#[test]
fn runaway_script_is_stopped_by_the_wall_clock() {
    let limits = Limits {
        max_operations: 0, // unlimited: only the clock can stop it
        max_wall_time: Duration::from_millis(50),
        ..Limits::default()
    };
    let src = "// slow\n  fn on_step(sim) { let n = 0; while true { n += 1; } }";
    let mut m = Mission::from_source("slow.rhai", src, limits).unwrap();
    let e = run(&mut m, &mut MockSim::new(), 1).unwrap_err().to_string();
    assert!(e.contains("wall-time limit"), "{e}");
    assert!(e.contains("slow.rhai:2:3:"), "{e}");
}

#[test]
fn runtime_errors_inside_functions_give_the_inner_position_and_chain() {
    let mut m = mission("fn helper(x) {\n    x.nope()\n}\nfn on_step(sim) { helper(1); }\n");
    let e = run(&mut m, &mut MockSim::new(), 1).unwrap_err().to_string();
    assert!(e.contains("test.rhai:2:"), "{e}");
    assert!(e.contains("in fn helper"), "{e}");
}

#[test]
fn endless_recursion_hits_the_call_depth_limit() {
    let mut m = mission("fn f(n) { f(n + 1) }\nfn on_step(sim) { f(0); }");
    let e = run(&mut m, &mut MockSim::new(), 1).unwrap_err().to_string();
    assert!(e.contains("test.rhai:2:1: call depth limit"), "{e}");
}

#[test]
fn a_kept_sim_handle_is_refused_outside_callbacks() {
    // The handle itself stays valid (same context); what must never happen is a use of a
    // freed SimAccess. Between callbacks nothing is bound:
    let m = mission("fn on_step(sim) {}");
    let err = m.handle.lock().sim().err().unwrap().to_string();
    assert!(err.contains("outside a mission callback"), "{err}");
}

#[test]
fn print_goes_to_the_master_log() {
    let mut m = mission(r#"fn on_step(sim) { print("hello"); }"#);
    let mut sim = MockSim::new();
    run(&mut m, &mut sim, 1).unwrap();
    assert_eq!(sim.log, vec!["t=0: hello".to_owned()]);
}

/// The shipped mission script, run on a kinematic stand-in: θ is prescribed (constant speed),
/// so what is checked is the controller logic, not the physics.
mod cylinder_script {
    use super::*;

    fn script() -> Mission {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../scripts/cylinder_actuated_rolling.rhai"
        );
        Mission::from_file(Path::new(path)).unwrap_or_else(|e| panic!("{e}"))
    }

    /// Runs to `t_end` at constant `omega` from 5 s on; returns (opening order, open spans in
    /// rad of θ per opening, commands at the end).
    fn drive(m: &mut Mission, omega: f64, t_end: f64) -> (Vec<usize>, Vec<f64>, Vec<f64>) {
        let mut sim = MockSim::cylinder();
        m.start(&mut sim).unwrap();
        let (mut order, mut spans) = (Vec::new(), Vec::new());
        let mut opened_at = [f64::NAN; 4];
        let steps = (t_end / sim.dt).round() as usize;
        for k in 1..=steps {
            sim.t = k as f64 * sim.dt;
            let moving = (sim.t - 5.0).max(0.0);
            sim.put("theta", Dynamic::from_float(omega * moving));
            sim.put(
                "omega",
                Dynamic::from_float(if moving > 0.0 { omega } else { 0.0 }),
            );
            let before: Vec<f64> = (1..=4).map(|j| cmd(&sim, j)).collect();
            assert_eq!(m.step(&mut sim).unwrap(), Control::Continue);
            for j in 1..=4 {
                let (was, now) = (before[j - 1], cmd(&sim, j));
                let theta = omega * moving;
                if was == 0.0 && now == 1.0 {
                    order.push(j);
                    opened_at[j - 1] = theta;
                } else if was == 1.0 && now == 0.0 && sim.t < 15.0 {
                    // (the leg closed by the end of actuation at 15 s has a cut span)
                    spans.push(theta - opened_at[j - 1]);
                }
            }
        }
        m.finish(&mut sim).unwrap();
        let end = (1..=4).map(|j| cmd(&sim, j)).collect();
        (order, spans, end)
    }

    fn cmd(sim: &MockSim, j: usize) -> f64 {
        sim.value(&format!("leg[{j}].cmd")).as_float().unwrap()
    }

    #[test]
    fn asks_for_leg_b_on_surface_1_with_the_built_in_controller_off() {
        let p: HashMap<String, String> = script().parameters().unwrap().into_iter().collect();
        assert_eq!(p["controller"], "0");
        assert_eq!(p["lx"], "0.2419");
        assert_eq!(p["mL"], "1.424");
        assert_eq!(p["Crr"], "0.0035");
        assert_eq!(p["mu_s"], "0.5");
    }

    #[test]
    fn legs_open_in_rolling_order_with_shrinking_ranges_and_close_for_coasting() {
        let omega = 2.0 * PI; // half of Ω_L: ranges at half their static size
        let (order, spans, end) = drive(&mut script(), omega, 16.0);
        assert!(
            order.len() >= 36,
            "10 s at 1 rev/s opens about 40 legs: {order:?}"
        );
        for w in order.windows(2) {
            let next = if w[0] == 1 { 4 } else { w[0] - 1 };
            assert_eq!(w[1], next, "sequence 1 -> 4 -> 3 -> 2 -> 1: {order:?}");
        }
        // Range 1.25 rad at rest; at |θ̇| = Ω_L/2 the dynamic range is half (one step of slack).
        let slack = omega * 0.001 + 1e-9;
        for s in &spans[1..] {
            assert!((s - 0.625).abs() <= slack, "open span {s} rad");
        }
        assert_eq!(end, vec![0.0; 4], "all legs closed while coasting");
    }

    #[test]
    fn no_leg_opens_at_or_above_the_limiting_speed() {
        let (order, _, _) = drive(&mut script(), 4.0 * PI, 8.0);
        // Only legs whose window was entered at rest (range set at |θ̇| = 0) may open once.
        assert!(order.len() <= 1, "{order:?}");
    }
}
