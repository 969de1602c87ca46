//! The only module that touches `trrex_models::cylinder`: FMU parameters →
//! `CylinderConfig`, inputs, stepping, outputs, counters.
//!
//! The base configuration is the physics crate's prototype run
//! (`CylinderConfig::prototype("A", "surface1")`: piston linkage, monitor thresholds,
//! relaxed-model settings, the controller setting chosen once for the five prototype cases);
//! FMU parameters replace the parts they name.

use crate::params::Params;
use trrex_models::actuator::Profile;
use trrex_models::cylinder::{
    ControllerMode, CylinderConfig, Formulation, Outputs, Parts, SimError, Simulation,
    CANDIDATE_ACTUATION_TIME, PROTOTYPE_CONTROLLER, PROTOTYPE_OPENING,
};

/// Controller and actuator defaults (layer 1 of [`crate::params`]).
#[derive(Clone, Copy, Debug)]
pub struct Setting {
    /// OmegaL, rad/s.
    pub omega_l: f64,
    /// open_angle, rad.
    pub open_angle: f64,
    /// range, rad.
    pub range: f64,
    /// opening_angle, rad.
    pub opening_angle: f64,
    /// actuation_time (cubic profile), s.
    pub actuation_time: f64,
    /// controller mode code.
    pub controller: i32,
    /// profile code.
    pub profile: i32,
    /// direction, ±1.
    pub direction: i32,
}

/// The physics crate's prototype setting.
pub fn default_setting() -> Setting {
    let c = PROTOTYPE_CONTROLLER;
    Setting {
        omega_l: c.omega_limit,
        open_angle: c.open_angle,
        range: c.range,
        opening_angle: PROTOTYPE_OPENING,
        // Used with profile 0 only: the cubic duration of the physics crate's §3.3 setting.
        actuation_time: CANDIDATE_ACTUATION_TIME,
        controller: 1,
        profile: 1,
        direction: if c.direction < 0.0 { -1 } else { 1 },
    }
}

/// The configuration for `p`.
pub fn config(p: &Params) -> Result<CylinderConfig, String> {
    let mut cfg = CylinderConfig::prototype("A", "surface1").map_err(|e| e.to_string())?;
    cfg.rover = p.rover();
    cfg.surface = p.surface();
    cfg.actuator.opening_angle = p.opening_angle;
    cfg.actuator.profile = match p.profile {
        0 => Profile::Cubic {
            duration: p.actuation_time,
        },
        1 => cfg.actuator.profile,
        n => return Err(format!("`profile` must be 0 or 1, got {n}")),
    };
    cfg.controller_mode = match p.controller {
        0 => ControllerMode::Inputs,
        1 => ControllerMode::StaticRanges,
        2 => ControllerMode::DynamicRanges,
        n => return Err(format!("`controller` must be 0, 1 or 2, got {n}")),
    };
    cfg.controller.open_angle = p.open_angle;
    cfg.controller.range = p.range;
    cfg.controller.omega_limit = p.omega_l;
    cfg.controller.direction = match p.direction {
        1 => 1.0,
        -1 => -1.0,
        n => return Err(format!("`direction` must be +1 or -1, got {n}")),
    };
    cfg.formulation = match p.formulation {
        0 => Formulation::NoSlip,
        1 => Formulation::Relaxed,
        n => return Err(format!("`formulation` must be 0 or 1, got {n}")),
    };
    cfg.theta0 = p.theta0;
    cfg.omega0 = p.omega0;
    cfg.x0 = p.rw * p.theta0;
    cfg.t0 = 0.0;
    Ok(cfg)
}

/// A simulation of `p` with the inputs given so far.
pub fn build(p: &Params, leg_cmd: [f64; 4], actuate: bool) -> Result<Simulation, String> {
    let mut sim = Simulation::new(config(p)?).map_err(|e| describe(&e))?;
    for (j, cmd) in leg_cmd.into_iter().enumerate() {
        sim.set_leg_command(j, cmd).map_err(|e| describe(&e))?;
    }
    sim.set_actuate(actuate);
    Ok(sim)
}

/// Error text naming the FMU variable where the physics crate names a config field.
fn describe(e: &SimError) -> String {
    format!(
        "invalid parameters: {e} (rover.* and surface.* are the FMU parameters of the same name)"
    )
}

/// Commands leg `j` (0-based).
pub fn set_leg_command(sim: &mut Simulation, j: usize, cmd: f64) -> Result<(), String> {
    sim.set_leg_command(j, cmd).map_err(|e| e.to_string())
}

/// Switches the built-in controller.
pub fn set_actuate(sim: &mut Simulation, on: bool) {
    sim.set_actuate(on);
}

/// Why a step did not complete.
#[derive(Debug)]
pub enum StepFailure {
    /// The integrator stopped at `time` (s, simulation clock) and cannot go on.
    Discard {
        /// Time the state belongs to (s, simulation clock).
        time: f64,
        /// Why.
        message: String,
    },
    /// The call itself was wrong.
    Error(String),
}

/// Integrates exactly to `t` (s, simulation clock).
pub fn advance(sim: &mut Simulation, t: f64) -> Result<(), StepFailure> {
    sim.advance_to(t).map_err(|e| match e {
        SimError::Integration(_) => StepFailure::Discard {
            time: sim.time(),
            message: e.to_string(),
        },
        other => StepFailure::Error(other.to_string()),
    })
}

/// Outputs now.
pub fn outputs(sim: &Simulation) -> Outputs {
    sim.outputs()
}

/// The `parts` of the outputs now, written into `o`.
pub fn fill_outputs(sim: &Simulation, parts: Parts, o: &mut Outputs) {
    sim.fill_outputs(parts, o);
}

/// Right-hand-side evaluations so far.
pub fn rhs_evaluations(sim: &Simulation) -> u64 {
    sim.counters().rhs_evals
}
