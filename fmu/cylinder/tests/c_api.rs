//! trrex_cylinder through its exported C functions, called from Rust as an importer would
//! (the packaged .so is tested by `cargo xtask conformance`): parameters and precedence,
//! bad values, rolling, FMU state and reset bit-identical, threads, equality with driving
//! `Simulation` directly.
//!
//! Every `unsafe` block calls the FMU's C functions under the FMI 2.0 contract: handles from
//! `fmi2Instantiate`/`fmi2GetFMUstate`, pointers to locals that outlive the call, sizes that
//! match.

#![deny(clippy::undocumented_unsafe_blocks)]

use std::ffi::{CStr, CString};
use std::ptr::null_mut;
use trrex_cylinder::variables::vr;
use trrex_cylinder::*;
use trrex_fmi2::types::*;

use trrex_fmi2::capture::LogCapture as Log;

fn resources_uri() -> CString {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../models/params")
        .canonicalize()
        .unwrap();
    CString::new(format!("file://{}", dir.display())).unwrap()
}

fn instantiate(log: &Log) -> fmi2Component {
    let cb = log.callbacks();
    let guid = CString::new(guid()).unwrap();
    // SAFETY: the FMI 2.0 contract (see the module docs).
    let c = unsafe {
        fmi2Instantiate(
            c"cyl".as_ptr(),
            Fmi2Type::CO_SIMULATION,
            guid.as_ptr(),
            resources_uri().as_ptr(),
            &cb,
            FMI2_FALSE,
            FMI2_FALSE,
        )
    };
    assert!(!c.is_null(), "{:?}", log.entries());
    c
}

fn real(c: fmi2Component, r: u32) -> f64 {
    let mut v = f64::NAN;
    // SAFETY: the FMI 2.0 contract (see the module docs).
    assert_eq!(unsafe { fmi2GetReal(c, &r, 1, &mut v) }, Fmi2Status::OK);
    v
}

fn set_real(c: fmi2Component, r: u32, v: f64) -> Fmi2Status {
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe { fmi2SetReal(c, &r, 1, &v) }
}

fn set_int(c: fmi2Component, r: u32, v: i32) -> Fmi2Status {
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe { fmi2SetInteger(c, &r, 1, &v) }
}

fn boolean(c: fmi2Component, r: u32) -> bool {
    let mut v = FMI2_FALSE;
    // SAFETY: the FMI 2.0 contract (see the module docs).
    assert_eq!(unsafe { fmi2GetBoolean(c, &r, 1, &mut v) }, Fmi2Status::OK);
    v != FMI2_FALSE
}

fn init(c: fmi2Component, stop: f64) {
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, stop), Fmi2Status::OK);
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::OK);
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::OK);
    }
}

/// Steps `n` × `h` from `t0` with the controller actuating; returns (θ, ω, γ1) bit patterns.
fn roll(c: fmi2Component, t0: f64, n: usize, h: f64) -> Vec<[u64; 3]> {
    assert_eq!(
        // SAFETY: the FMI 2.0 contract (see the module docs).
        unsafe { fmi2SetBoolean(c, &vr::ACTUATE, 1, &FMI2_TRUE) },
        Fmi2Status::OK
    );
    let mut t = t0;
    (0..n)
        .map(|_| {
            // SAFETY: the FMI 2.0 contract (see the module docs).
            assert_eq!(unsafe { fmi2DoStep(c, t, h, 0) }, Fmi2Status::OK);
            t += h;
            [
                real(c, vr::THETA).to_bits(),
                real(c, vr::OMEGA).to_bits(),
                real(c, vr::LEG_GAMMA).to_bits(),
            ]
        })
        .collect()
}

#[test]
fn model_description_matches_the_table() {
    let xml = model_description_xml();
    assert!(xml.contains(&format!("guid=\"{}\"", guid())));
    assert!(xml.contains("modelIdentifier=\"trrex_cylinder\""));
    assert!(xml.contains("canGetAndSetFMUstate=\"true\""));
    assert!(xml.contains("<DisplayUnit name=\"deg\" factor=\"57.29577951308232\"/>"));
    let outputs = variables::table()
        .iter()
        .filter(|v| v.causality == trrex_fmi2::Causality::Output)
        .count();
    let section = xml
        .split("<Outputs>")
        .nth(1)
        .unwrap()
        .split("</Outputs>")
        .next()
        .unwrap();
    assert_eq!(section.matches("<Unknown").count(), outputs);
}

#[test]
fn parameter_set_and_explicit_values_follow_the_documented_precedence() {
    let log = Log::default();
    let c = instantiate(&log);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        assert_eq!(set_real(c, vr::ML, 1.5), Fmi2Status::OK);
        let set = CString::new("prototype_b.toml,surface2.toml").unwrap();
        assert_eq!(
            fmi2SetString(c, &vr::PARAMETER_SET, 1, &set.as_ptr()),
            Fmi2Status::OK
        );
        let missing = CString::new("no_such.toml").unwrap();
        assert_eq!(
            fmi2SetString(c, &vr::PARAMETER_SET, 1, &missing.as_ptr()),
            Fmi2Status::ERROR
        );
        assert!(log.last_error().contains("no_such.toml"));
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::OK);
        assert_eq!(real(c, vr::LX), 0.2419, "leg B from the file");
        assert_eq!(real(c, vr::CRR), 0.0175, "surface 2 from the file");
        assert_eq!(real(c, vr::ML), 1.5, "explicit value wins");
        let mut s: fmi2String = std::ptr::null();
        assert_eq!(
            fmi2GetString(c, &vr::PARAMETER_SET, 1, &mut s),
            Fmi2Status::OK
        );
        assert_eq!(
            CStr::from_ptr(s).to_str().unwrap(),
            "prototype_b.toml,surface2.toml"
        );
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::OK);
        fmi2FreeInstance(c);
    }
}

#[test]
fn bad_values_are_refused_with_the_variable_named() {
    let log = Log::default();
    let c = instantiate(&log);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        assert_eq!(set_real(c, vr::LEG_CMD, f64::NAN), Fmi2Status::ERROR);
        assert!(log.last_error().contains("`leg[1].cmd` = NaN"));
        assert_eq!(set_real(c, vr::LEG_CMD + 2, 1.5), Fmi2Status::ERROR);
        assert!(log.last_error().contains("leg[3].cmd"));
        assert_eq!(set_real(c, vr::M, -1.0), Fmi2Status::ERROR);
        assert!(log.last_error().contains("`M`"));
        assert_eq!(set_real(c, vr::THETA, 0.0), Fmi2Status::ERROR);
        assert_eq!(set_int(c, vr::CONTROLLER, 3), Fmi2Status::ERROR);
        assert_eq!(set_int(c, vr::DIRECTION, 0), Fmi2Status::ERROR);
        assert_eq!(set_real(c, 12345, 0.0), Fmi2Status::ERROR);
        // Hinge outside the rolling radius: refused at initialization, naming the field.
        assert_eq!(set_real(c, vr::H1, 0.5), Fmi2Status::OK);
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::OK);
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::ERROR);
        assert!(log.last_error().contains("h1"), "{}", log.last_error());
        // Corrected in Initialization Mode, it initializes.
        assert_eq!(set_real(c, vr::H1, 0.3364), Fmi2Status::OK);
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::OK);
        assert_eq!(
            set_real(c, vr::RW, 0.4),
            Fmi2Status::ERROR,
            "fixed after init"
        );
        assert_eq!(set_real(c, vr::LEG_CMD, 0.5), Fmi2Status::OK);
        fmi2FreeInstance(c);
    }
}

#[test]
fn actuated_rolling_moves_the_rover_without_slip() {
    let log = Log::default();
    let c = instantiate(&log);
    init(c, 10.0);
    let n = 300;
    roll(c, 0.0, n, 0.01);
    let theta = real(c, vr::THETA);
    let x = real(c, vr::X);
    assert!(
        theta > 0.05,
        "the controller should start rolling the rover: θ = {theta}"
    );
    assert!(
        (x - 0.3937 * theta).abs() < 1e-9,
        "no slip: x = Rw θ ({x} vs {theta})"
    );
    assert!(!boolean(c, vr::SLIPPING));
    assert!(real(c, vr::F_N) > 0.0);
    let mut evals = 0;
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        assert_eq!(
            fmi2GetInteger(c, &vr::RHS_EVALUATIONS, 1, &mut evals),
            Fmi2Status::OK
        );
        fmi2FreeInstance(c);
    }
    assert!(evals > 0);
}

#[test]
fn fmu_state_and_serialization_continue_bit_for_bit() {
    let log = Log::default();
    let c = instantiate(&log);
    init(c, 10.0);
    roll(c, 0.0, 100, 0.01);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        let mut state: fmi2FMUstate = null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut state), Fmi2Status::OK);
        let first = roll(c, 1.0, 100, 0.01);
        assert_eq!(fmi2SetFMUstate(c, state), Fmi2Status::OK);
        let again = roll(c, 1.0, 100, 0.01);
        assert_eq!(first, again);

        let mut size = 0;
        assert_eq!(
            fmi2SerializedFMUstateSize(c, state, &mut size),
            Fmi2Status::OK
        );
        let mut bytes = vec![0 as fmi2Byte; size];
        assert_eq!(
            fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr(), size),
            Fmi2Status::OK
        );
        let fresh = instantiate(&log);
        let mut restored: fmi2FMUstate = null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(fresh, bytes.as_ptr(), size, &mut restored),
            Fmi2Status::OK
        );
        assert_eq!(fmi2SetFMUstate(fresh, restored), Fmi2Status::OK);
        assert_eq!(roll(fresh, 1.0, 100, 0.01), first);
        fmi2FreeFMUstate(c, &mut state);
        fmi2FreeFMUstate(fresh, &mut restored);
        fmi2FreeInstance(fresh);
        fmi2FreeInstance(c);
    }
}

#[test]
fn reset_gives_a_bit_identical_second_run() {
    let log = Log::default();
    let c = instantiate(&log);
    init(c, 10.0);
    let first = roll(c, 0.0, 150, 0.01);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe { assert_eq!(fmi2Reset(c), Fmi2Status::OK) };
    init(c, 10.0);
    assert_eq!(roll(c, 0.0, 150, 0.01), first);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn two_instances_on_two_threads_agree() {
    let runs: Vec<_> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..2)
            .map(|_| {
                s.spawn(|| {
                    let log = Log::default();
                    let c = instantiate(&log);
                    init(c, 10.0);
                    let r = roll(c, 0.0, 150, 0.01);
                    // SAFETY: the FMI 2.0 contract (see the module docs).
                    unsafe { fmi2FreeInstance(c) };
                    r
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(runs[0], runs[1]);
}

#[test]
fn the_fmu_adds_nothing_to_the_physics() {
    let log = Log::default();
    let c = instantiate(&log);
    init(c, 10.0);
    let via_fmu = roll(c, 0.0, 120, 0.01);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe { fmi2FreeInstance(c) };

    let p = params::Params::defaults();
    let mut sim = physics::build(&p, [0.0; 4], true).unwrap();
    let mut t = 0.0;
    let direct: Vec<[u64; 3]> = (0..120)
        .map(|_| {
            t += 0.01;
            sim.advance_to(t).unwrap();
            let o = sim.outputs();
            [o.theta.to_bits(), o.omega.to_bits(), o.gamma[0].to_bits()]
        })
        .collect();
    assert_eq!(via_fmu, direct);
}

#[test]
fn leg_commands_drive_the_legs_in_input_mode() {
    let log = Log::default();
    let c = instantiate(&log);
    assert_eq!(set_int(c, vr::CONTROLLER, 0), Fmi2Status::OK);
    init(c, 10.0);
    assert_eq!(set_real(c, vr::LEG_CMD + 1, 1.0), Fmi2Status::OK);
    let mut t = 0.0;
    for _ in 0..100 {
        // SAFETY: the FMI 2.0 contract (see the module docs).
        assert_eq!(unsafe { fmi2DoStep(c, t, 0.01, 1) }, Fmi2Status::OK);
        t += 0.01;
    }
    let gamma2 = real(c, vr::LEG_GAMMA + 1);
    let opening = real(c, vr::OPENING_ANGLE);
    assert!(
        (gamma2 - opening).abs() < 1e-6,
        "leg 2 fully open after 1 s: {gamma2} vs {opening}"
    );
    // The piston linkage's inverse (acos) leaves a closed leg at ~1e-16 rad.
    assert!(real(c, vr::LEG_GAMMA).abs() < 1e-12, "leg 1 stays closed");
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn start_values_in_the_table_are_what_an_instance_starts_from() {
    let log = Log::default();
    let c = instantiate(&log);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe { assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::OK) };
    for v in variables::table() {
        match v.start {
            trrex_fmi2::Start::Real(s) => assert_eq!(real(c, v.vr), s, "{}", v.name),
            trrex_fmi2::Start::Integer(s) => {
                let mut n = 0;
                assert_eq!(
                    // SAFETY: the FMI 2.0 contract (see the module docs).
                    unsafe { fmi2GetInteger(c, &v.vr, 1, &mut n) },
                    Fmi2Status::OK
                );
                assert_eq!(n, s, "{}", v.name);
            }
            trrex_fmi2::Start::Boolean(s) => assert_eq!(boolean(c, v.vr), s, "{}", v.name),
            _ => {}
        }
    }
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn cubic_profile_and_relaxed_formulation_run_through_the_fmu() {
    let log = Log::default();
    let c = instantiate(&log);
    assert_eq!(set_int(c, vr::CONTROLLER, 0), Fmi2Status::OK);
    assert_eq!(set_int(c, vr::PROFILE, 0), Fmi2Status::OK);
    assert_eq!(set_real(c, vr::ACTUATION_TIME, 0.4), Fmi2Status::OK);
    init(c, 10.0);
    assert_eq!(set_real(c, vr::LEG_CMD, 1.0), Fmi2Status::OK);
    let mut t = 0.0;
    for _ in 0..20 {
        // SAFETY: the FMI 2.0 contract (see the module docs).
        assert_eq!(unsafe { fmi2DoStep(c, t, 0.01, 1) }, Fmi2Status::OK);
        t += 0.01;
    }
    // Rest-to-rest cubic: half way through T the leg is at half the opening, at peak rate.
    let half = real(c, vr::OPENING_ANGLE) / 2.0;
    assert!(
        (real(c, vr::LEG_GAMMA) - half).abs() < 1e-9,
        "{}",
        real(c, vr::LEG_GAMMA)
    );
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe { fmi2FreeInstance(c) };

    // The constraint-relaxation formulation through the FMU tracks the no-slip one on the
    // same 2 s of controller-driven rolling (FMU defaults: leg A, Surface 1): angle, rate and
    // normal force at every communication point (the bounds of models/tests/relaxed_vs_noslip.rs:
    // the compliant contact rings at each leg actuation, within 5 % of the weight).
    let run = |formulation: i32| {
        let c = instantiate(&log);
        assert_eq!(set_int(c, vr::FORMULATION, formulation), Fmi2Status::OK);
        init(c, 10.0);
        let weight = (real(c, vr::M) + 4.0 * real(c, vr::ML)) * real(c, vr::G);
        let r = roll(c, 0.0, 1, 0.01);
        let mut samples = vec![(r[0], real(c, vr::F_N))];
        for k in 1..200 {
            let r = roll(c, k as f64 * 0.01, 1, 0.01);
            samples.push((r[0], real(c, vr::F_N)));
        }
        // SAFETY: the FMI 2.0 contract (see the module docs).
        unsafe { fmi2FreeInstance(c) };
        (samples, weight)
    };
    let ((noslip, weight), (relaxed, _)) = (run(0), run(1));
    let angle = |r: &[u64; 3], i: usize| f64::from_bits(r[i]);
    let theta_end = angle(&noslip.last().unwrap().0, 0);
    assert!(
        theta_end > 0.3,
        "the controller rolls the rover: θ = {theta_end}"
    );
    let (mut d_theta, mut d_omega, mut d_fn) = (0.0f64, 0.0f64, 0.0f64);
    for ((a, fa), (b, fb)) in noslip.iter().zip(&relaxed) {
        d_theta = d_theta.max((angle(a, 0) - angle(b, 0)).abs());
        d_omega = d_omega.max((angle(a, 1) - angle(b, 1)).abs());
        d_fn = d_fn.max((fa - fb).abs());
        assert!(*fb > 0.0, "penalty contact carries the rover: F_N = {fb} N");
    }
    println!(
        "relaxed vs no-slip through the FMU, 2 s: max |dθ| {d_theta:.2e} rad, max |dω| \
         {d_omega:.2e} rad/s, max |dF_N| {d_fn:.2e} N of {weight:.1} N"
    );
    assert!(d_theta < 3e-4, "θ differs by {d_theta} rad");
    assert!(d_omega < 5e-3, "ω differs by {d_omega} rad/s");
    assert!(
        d_fn < 0.05 * weight,
        "F_N differs by {d_fn} N of {weight} N"
    );
}

#[test]
fn a_stall_is_reported_as_output_and_logged_as_an_event() {
    // Paper case 2: leg A on Surface 2 starts, then stalls.
    let log = Log::default();
    let c = instantiate(&log);
    let set = CString::new("surface2.toml").unwrap();
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        assert_eq!(
            fmi2SetString(c, &vr::PARAMETER_SET, 1, &set.as_ptr()),
            Fmi2Status::OK
        );
        assert_eq!(
            fmi2SetDebugLogging(c, FMI2_TRUE, 0, std::ptr::null()),
            Fmi2Status::OK
        );
    }
    init(c, 30.0);
    let mut t = 0.0;
    assert_eq!(
        // SAFETY: the FMI 2.0 contract (see the module docs).
        unsafe { fmi2SetBoolean(c, &vr::ACTUATE, 1, &FMI2_TRUE) },
        Fmi2Status::OK
    );
    while t < 20.0 && !boolean(c, vr::STALLED) {
        // SAFETY: the FMI 2.0 contract (see the module docs).
        assert_eq!(unsafe { fmi2DoStep(c, t, 0.05, 1) }, Fmi2Status::OK);
        t += 0.05;
    }
    assert!(
        boolean(c, vr::STALLED),
        "case 2 stalls within 20 s of actuation"
    );
    let stalls = log
        .entries()
        .iter()
        .filter(|(_, _, m)| m.starts_with("stall:"))
        .count();
    assert_eq!(stalls, 1, "reported once: {:?}", log.entries());
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe { fmi2FreeInstance(c) };
}
