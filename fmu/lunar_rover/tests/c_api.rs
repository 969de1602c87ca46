//! lunar_rover.fmu through its exported C functions, called from Rust as an importer would (the
//! packaged .so is tested by `cargo xtask conformance`): every architecture stands on its
//! wheels with its weight, a drive through the FMU equals driving the model directly bit for
//! bit, a serialized FMU state continues bit for bit, out-of-range parameters are refused.
//! (The message of an output read before initialization is `trrex_fmi2::glue::Built`'s,
//! tested there: the FMI layer refuses such a read before the model sees it.)
//!
//! CI cost: about 15 s of simulated time in all (a second or two of CPU in release).

use lunar_rover::variables::vr;
use lunar_rover::*;
use trrex_fmi2::capture::LogCapture as Log;
use trrex_fmi2::types::*;
use trrex_models::integrate::dynamic::Rk4Dyn;
use trrex_models::lunar::drive::Drive;
use trrex_models::lunar::{builtin, drm, Rover, ARCHITECTURES, STEP};

trrex_fmi2::fmi2_test_helpers!();

const H: f64 = 0.02;

/// A new instance of `architecture` (1-4) on `terrain` (1-3), initialized.
fn rover(log: &Log, architecture: i32, terrain: i32) -> fmi2Component {
    let c = instantiate(log, None);
    assert_eq!(set_int(c, vr::ARCHITECTURE, architecture), Fmi2Status::OK);
    assert_eq!(set_int(c, vr::TERRAIN, terrain), Fmi2Status::OK);
    init(c, 100.0);
    c
}

/// Steps from `*t` for `seconds`.
fn run(c: fmi2Component, t: &mut f64, seconds: f64) {
    let n = (seconds / H).round() as usize;
    for _ in 0..n {
        assert_eq!(step(c, *t, H), Fmi2Status::OK, "step at {t}");
        *t += H;
    }
}

#[test]
fn every_architecture_stands_with_its_weight_on_its_wheels() {
    // (wheels, motors, one-DOF joints) of RB, 2BG, 4WA, HBD.
    let counts = [(6, 10), (4, 4), (4, 8), (4, 20)];
    for (k, name) in ARCHITECTURES.iter().enumerate() {
        let log = Log::default();
        let c = rover(&log, k as i32 + 1, 3);
        assert_eq!(
            (int(c, vr::WHEELS), int(c, vr::MOTORS)),
            counts[k],
            "{name}"
        );
        let mut t = 0.0;
        run(c, &mut t, 2.0);
        let wheels = int(c, vr::WHEELS) as u32;
        let loads: Vec<f64> = (0..wheels).map(|i| real(c, vr::WHEEL_LOAD + i)).collect();
        let unused = real(c, vr::WHEEL_LOAD + wheels.min(5));
        let d = builtin(name).unwrap().unwrap();
        let mass = d.tree().unwrap().mass();
        assert_eq!(
            real(c, vr::MASS),
            mass,
            "{name}: the mass output is the description's"
        );
        let steers = ["RB", "HBD"].contains(name);
        assert_eq!(
            boolean(c, vr::STEERED),
            steers,
            "{name}: steered or skid-steered"
        );
        let weight = mass * d.rover.gravity;
        let sum: f64 = loads.iter().sum();
        eprintln!("{name}: loads {loads:.1?} N, sum {sum:.2} N, weight {weight:.2} N");
        assert!(
            (sum / weight - 1.0).abs() < 0.02,
            "{name}: {sum} N for {weight} N"
        );
        assert!(
            loads.iter().all(|&l| l > 0.1 * weight / wheels as f64),
            "{name}"
        );
        if wheels < 6 {
            assert_eq!(unused, 0.0, "{name}: wheel[6] beyond the architecture");
        }
        assert!(!boolean(c, vr::TIPPED));
        assert!(real(c, vr::FORWARD_SPEED).abs() < 0.01, "{name} stands");
        unsafe { fmi2FreeInstance(c) };
    }
}

#[test]
fn driving_through_the_fmu_equals_driving_the_model() {
    let log = Log::default();
    let c = rover(&log, 1, 3);
    let mut t = 0.0;
    run(c, &mut t, 1.0);
    assert_eq!(set_real(c, vr::SPEED, 1.0), Fmi2Status::OK);
    assert_eq!(set_real(c, vr::CURVATURE, 1.0 / 6.0), Fmi2Status::OK);
    run(c, &mut t, 2.0);
    let through_fmu = [vr::X, vr::Y, vr::YAW, vr::POWER].map(|r| real(c, r));

    let mut direct = Rover::new(builtin("RB").unwrap().unwrap(), drm::drm3()).unwrap();
    let y0 = direct.state_on_ground(0.0, 0.0, 0.0, 0.0, 0.0);
    let mut rk = Rk4Dyn::new(STEP, 0.0, y0);
    let mut td = 0.0;
    for k in 0..150 {
        if k == 50 {
            direct.set_drive(&Drive::turn(1.0, 6.0, 0.3));
        }
        rk.advance(&mut direct.system, td + H).unwrap();
        td += H;
    }
    let y = rk.state().1.to_vec();
    direct.system.evaluate(td, &y);
    let (_, _, yaw) = direct.attitude();
    let power = direct.controller().electrical_power();
    let directly = [y[0], y[1], yaw, power];
    eprintln!("after 2 s of driving: FMU {through_fmu:?}, direct {directly:?}");
    // From rest the soft speed loop takes a while: 0.84 m and 8° in these 2 s.
    assert!(
        through_fmu[0] > 0.6 && through_fmu[2] > 0.1,
        "it drove and turned left"
    );
    assert_eq!(through_fmu.map(f64::to_bits), directly.map(f64::to_bits));
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn outputs_read_after_an_input_is_set_reflect_it() {
    let log = Log::default();
    let c = rover(&log, 1, 3);
    let mut t = 0.0;
    run(c, &mut t, 1.0);
    let standing = real(c, vr::POWER);
    assert!(standing.abs() < 1.0, "RB stands: {standing} W");
    assert_eq!(set_real(c, vr::SPEED, 0.5), Fmi2Status::OK);
    let commanded = real(c, vr::POWER);
    assert!(
        commanded > 5.0,
        "the traction motors' power after the speed command, before a step: {commanded} W"
    );
    // The same command again changes nothing (and evaluates nothing).
    assert_eq!(set_real(c, vr::SPEED, 0.5), Fmi2Status::OK);
    assert_eq!(real(c, vr::POWER), commanded);
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn a_serialized_state_continues_bit_for_bit() {
    let log = Log::default();
    let c = rover(&log, 4, 1);
    assert_eq!(set_real(c, vr::SPEED, 0.5), Fmi2Status::OK);
    let mut t = 0.0;
    run(c, &mut t, 0.5);
    // Save, serialize, restore into a second instance.
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    let mut size = 0usize;
    unsafe {
        assert_eq!(fmi2GetFMUstate(c, &mut state), Fmi2Status::OK);
        assert_eq!(
            fmi2SerializedFMUstateSize(c, state, &mut size),
            Fmi2Status::OK
        );
    }
    let mut bytes = vec![0 as fmi2Byte; size];
    unsafe {
        assert_eq!(
            fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr(), size),
            Fmi2Status::OK
        );
    }
    let log2 = Log::default();
    let d = rover(&log2, 4, 1);
    let mut restored: fmi2FMUstate = std::ptr::null_mut();
    unsafe {
        assert_eq!(
            fmi2DeSerializeFMUstate(d, bytes.as_ptr(), size, &mut restored),
            Fmi2Status::OK,
            "{:?}",
            log2.entries()
        );
        assert_eq!(fmi2SetFMUstate(d, restored), Fmi2Status::OK);
    }
    let outputs = [vr::X, vr::Z, vr::PITCH, vr::POWER, vr::JOINT_ANGLE + 3];
    let (mut ta, mut tb) = (t, t);
    run(c, &mut ta, 0.5);
    run(d, &mut tb, 0.5);
    let a = outputs.map(|r| real(c, r).to_bits());
    let b = outputs.map(|r| real(d, r).to_bits());
    assert_eq!(a, b);
    assert_eq!(int(c, vr::RHS_EVALUATIONS), int(d, vr::RHS_EVALUATIONS));
    unsafe {
        fmi2FreeFMUstate(c, &mut state);
        fmi2FreeFMUstate(d, &mut restored);
        fmi2FreeInstance(c);
        fmi2FreeInstance(d);
    }
}

#[test]
fn out_of_range_parameters_are_refused() {
    let log = Log::default();
    let c = instantiate(&log, None);
    assert_eq!(set_int(c, vr::ARCHITECTURE, 5), Fmi2Status::ERROR);
    assert_eq!(set_int(c, vr::ARCHITECTURE, 0), Fmi2Status::ERROR);
    assert_eq!(set_int(c, vr::TERRAIN, 4), Fmi2Status::ERROR);
    assert_eq!(set_real(c, vr::SPEED, f64::NAN), Fmi2Status::ERROR);
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Fmi2Status::OK);
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::OK);
    }
    assert_eq!(int(c, vr::ARCHITECTURE), 1, "unchanged");
    assert_eq!(int(c, vr::TERRAIN), 3, "unchanged");
    assert_eq!(int(c, vr::WHEELS), 6, "the default rover, RB, was built");
    unsafe { fmi2FreeInstance(c) };
}
