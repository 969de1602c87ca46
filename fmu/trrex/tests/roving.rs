//! trrex.fmu mode 1 (roving) through the C API: a run that starts roving, its inputs and
//! outputs, the transitions it refuses, and an FMU state taken mid-roving.

use std::ffi::CString;
use std::ptr::null_mut;
use trrex_fmi2::capture::LogCapture as Log;
use trrex_fmi2::types::*;
use trrex_rover::variables::vr;
use trrex_rover::*;

fn instantiate(log: &Log) -> fmi2Component {
    let cb = log.callbacks();
    let guid = CString::new(guid()).unwrap();
    let c = unsafe {
        fmi2Instantiate(
            c"rover".as_ptr(),
            Fmi2Type::CO_SIMULATION,
            guid.as_ptr(),
            c"".as_ptr(),
            &cb,
            FMI2_FALSE,
            FMI2_TRUE,
        )
    };
    assert!(!c.is_null(), "{:?}", log.entries());
    c
}

fn real(c: fmi2Component, r: u32) -> f64 {
    let mut v = f64::NAN;
    assert_eq!(unsafe { fmi2GetReal(c, &r, 1, &mut v) }, Fmi2Status::OK);
    v
}

fn int(c: fmi2Component, r: u32) -> i32 {
    let mut v = -1;
    assert_eq!(unsafe { fmi2GetInteger(c, &r, 1, &mut v) }, Fmi2Status::OK);
    v
}

fn set_real(c: fmi2Component, r: u32, v: f64) {
    assert_eq!(unsafe { fmi2SetReal(c, &r, 1, &v) }, Fmi2Status::OK);
}

fn set_int(c: fmi2Component, r: u32, v: i32) {
    assert_eq!(unsafe { fmi2SetInteger(c, &r, 1, &v) }, Fmi2Status::OK);
}

fn set_bool(c: fmi2Component, r: u32, v: bool) {
    let b = if v { FMI2_TRUE } else { FMI2_FALSE };
    assert_eq!(unsafe { fmi2SetBoolean(c, &r, 1, &b) }, Fmi2Status::OK);
}

/// A roving instance on the bumpy track (ground 1), initialised at t = 0.
fn roving(log: &Log) -> fmi2Component {
    let c = instantiate(log);
    set_int(c, vr::INITIAL_MODE, 1);
    set_int(c, vr::GROUND, 1);
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Fmi2Status::OK);
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::OK);
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::OK);
    }
    c
}

/// Steps `n` × 10 ms from `t0` driving; returns (x, y, yaw, wheel 1 load, hip yaw) bits.
fn drive(c: fmi2Component, t0: f64, n: usize) -> Vec<[u64; 5]> {
    let mut t = t0;
    (0..n)
        .map(|k| {
            // The commands change along the way, so a restored state must hold them too.
            set_real(c, vr::HIP_YAW, if k > n / 2 { 0.2 } else { 0.0 });
            assert_eq!(unsafe { fmi2DoStep(c, t, 0.01, 0) }, Fmi2Status::OK);
            t += 0.01;
            [
                real(c, vr::X),
                real(c, vr::Y),
                real(c, vr::YAW),
                real(c, vr::WHEEL_LOAD),
                real(c, vr::HIP_YAW_MEASURED),
            ]
            .map(f64::to_bits)
        })
        .collect()
}

#[test]
fn a_run_starts_roving_carries_its_weight_on_six_wheels_and_drives() {
    let log = Log::default();
    let c = roving(&log);
    assert_eq!(int(c, vr::MODE), 1);
    let mut t = 0.0;
    for _ in 0..200 {
        assert_eq!(unsafe { fmi2DoStep(c, t, 0.01, 0) }, Fmi2Status::OK);
        t += 0.01;
    }
    let loads: Vec<f64> = (0..6).map(|k| real(c, vr::WHEEL_LOAD + k)).collect();
    let weight = (real(c, vr::M) + 8.0 * real(c, vr::ML)) * real(c, vr::G);
    let sum: f64 = loads.iter().sum();
    assert!(
        (sum - weight).abs() < 1e-3 * weight,
        "{loads:?} sum {sum} N, weight {weight} N"
    );
    assert!((real(c, vr::F_N) - sum).abs() < 1e-9 * weight);
    set_real(c, vr::DRIVE_SPEED, 0.3);
    set_bool(c, vr::SUSPENSION, true);
    let x0 = real(c, vr::X);
    for _ in 0..400 {
        assert_eq!(unsafe { fmi2DoStep(c, t, 0.01, 0) }, Fmi2Status::OK);
        t += 0.01;
    }
    let dx = real(c, vr::X) - x0;
    assert!(dx > 0.8, "drove only {dx} m in 4 s at 0.3 m/s");
    assert!(real(c, vr::DISTANCE) >= dx);
    assert!(real(c, vr::SPEED) > 0.2);
    assert_eq!(int(c, vr::MODE), 1);
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn while_roving_every_other_mode_is_refused_saying_why() {
    let log = Log::default();
    let c = roving(&log);
    for (k, m) in [3, 0, 2, 0, 4].into_iter().enumerate() {
        set_int(c, vr::MODE_REQUEST, m);
        assert_eq!(
            unsafe { fmi2DoStep(c, k as f64 * 0.01, 0.01, 0) },
            Fmi2Status::OK
        );
    }
    assert_eq!(int(c, vr::MODE), 1);
    assert_eq!(int(c, vr::MODE_REFUSALS), 3);
    let text = format!("{:?}", log.entries());
    assert!(
        text.contains("roving -> rolling is not built yet"),
        "{text}"
    );
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn fmu_state_taken_mid_roving_continues_bit_for_bit() {
    let log = Log::default();
    let c = roving(&log);
    set_real(c, vr::DRIVE_SPEED, 0.3);
    set_real(c, vr::CRAB_ANGLE, 0.2);
    set_bool(c, vr::SUSPENSION, true);
    let warm = drive(c, 0.0, 150);
    assert_ne!(warm[0], warm[149], "the rover moves");
    let mut state = null_mut();
    assert_eq!(unsafe { fmi2GetFMUstate(c, &mut state) }, Fmi2Status::OK);
    let mut size = 0usize;
    assert_eq!(
        unsafe { fmi2SerializedFMUstateSize(c, state, &mut size) },
        Fmi2Status::OK
    );
    let mut bytes = vec![0 as fmi2Byte; size];
    assert_eq!(
        unsafe { fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr(), size) },
        Fmi2Status::OK
    );
    let first = drive(c, 1.5, 150);
    assert_eq!(unsafe { fmi2SetFMUstate(c, state) }, Fmi2Status::OK);
    // The hip command of the first continuation's end is still set: restore it as it was.
    set_real(c, vr::HIP_YAW, 0.0);
    assert_eq!(first, drive(c, 1.5, 150), "fmi2SetFMUstate");
    let mut restored = null_mut();
    assert_eq!(
        unsafe { fmi2DeSerializeFMUstate(c, bytes.as_ptr(), size, &mut restored) },
        Fmi2Status::OK
    );
    assert_eq!(unsafe { fmi2SetFMUstate(c, restored) }, Fmi2Status::OK);
    assert_eq!(first, drive(c, 1.5, 150), "deserialized state");
    unsafe {
        fmi2FreeFMUstate(c, &mut state);
        fmi2FreeFMUstate(c, &mut restored);
        fmi2FreeInstance(c);
    }
}

#[test]
fn the_table_has_the_roving_names_with_their_causality() {
    use trrex_fmi2::{Causality as C, VarType as T};
    let kind = |n: &str| {
        let v = variables::table()
            .iter()
            .find(|v| v.name == n)
            .unwrap_or_else(|| panic!("missing {n}"));
        (v.ty, v.causality)
    };
    for n in ["drive_speed", "crab_angle", "hip_yaw", "hip_pitch"] {
        assert_eq!(kind(n), (T::Real, C::Input), "{n}");
    }
    assert_eq!(kind("suspension"), (T::Boolean, C::Input));
    assert_eq!(kind("mode_request"), (T::Integer, C::Input));
    for k in 1..=6 {
        assert_eq!(kind(&format!("wheel[{k}].load")), (T::Real, C::Output));
    }
    for n in ["hip_yaw_measured", "hip_pitch_measured"] {
        assert_eq!(kind(n), (T::Real, C::Output), "{n}");
    }
    assert_eq!(kind("initial_mode"), (T::Integer, C::Parameter));
    assert_eq!(kind("ground"), (T::Integer, C::Parameter));
    // The default run still starts rolling (case studies I/II unchanged).
    let v = variables::table()
        .iter()
        .find(|v| v.name == "initial_mode")
        .unwrap();
    assert_eq!(v.start, trrex_fmi2::Start::Integer(3));
}
