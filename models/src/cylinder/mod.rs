//! The cylindrical (planar) TRREx prototype — SPEC §1, paper §2-4, dissertation ch. 3.
//!
//! The interface the FMU crate (and any other driver) codes against:
//!
//! - [`CylinderConfig`]: everything that defines a run (rover, surface, actuator, controller,
//!   formulation, initial state). `serde` + `validate()` naming the offending field.
//! - [`Simulation`]: `new(config)`, `advance_to(t)` (brings the simulation exactly to time `t`,
//!   locating controller events inside; the integrator keeps its own steps across `t` and
//!   answers from its dense output, see `integrate::LookAhead`; `set_look_ahead(false)` lands
//!   every call with a shortened step instead), inputs (`set_leg_command`, `set_actuate`),
//!   `outputs()` (or `fill_outputs(parts, ..)` for only some [`Parts`]), `counters()`.
//!   `Clone + Serialize + Deserialize`: a clone is a bit-exact snapshot (FMU get/set state),
//!   including what the integrator holds ahead.
//!
//! Submodules:
//! - `geometry` — frames, hinge and leg kinematics, system centre of mass.
//! - `noslip` — the one-DOF Newton–Euler model (eq. 1-10 of the paper).
//! - `relaxed` — the 15-DOF constraint-relaxation model.
//! - `monitor` — slip, ground interference, stall.
//! - `sim` — the driver combining formulation, actuators, controller and monitors.

pub mod geometry;
pub mod monitor;
pub mod noslip;
pub mod relaxed;
pub mod sim;

use crate::actuator::{ActuatorConfig, Linkage, Profile};
use crate::controller::ControllerConfig;
use crate::integrate::IntegrationError;
use crate::params::{check, ParamError, Rover, Rule};
use crate::terrain::Surface;
use geometry::Hand;
use monitor::MonitorConfig;
use relaxed::RelaxedSettings;
use serde::{Deserialize, Serialize};

/// Equations of motion used by a [`Simulation`] (FMU parameter `formulation`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Formulation {
    /// One-DOF no-slip Newton–Euler model (0).
    #[default]
    NoSlip,
    /// 15-DOF constraint-relaxation model (1).
    Relaxed,
}

/// How leg commands are produced (FMU parameter `controller`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum ControllerMode {
    /// Leg commands come from the inputs `leg[j].cmd` (0).
    Inputs,
    /// Built-in controller, static ranges (1).
    #[default]
    StaticRanges,
    /// Built-in controller, dynamic ranges with limiting speed Ω_L (2).
    DynamicRanges,
}

/// Everything that defines a cylinder run: rover, surface, actuator, controller, formulation,
/// monitors and initial state. `serde` with `deny_unknown_fields`; [`CylinderConfig::validate`]
/// names the offending field.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderConfig {
    /// Rover geometry and masses.
    pub rover: Rover,
    /// Ground surface.
    pub surface: Surface,
    /// Which way the legs are built (the prototype, or its mirror image).
    #[serde(default)]
    pub hand: Hand,
    /// Leg actuation profile and opening angle.
    pub actuator: ActuatorConfig,
    /// Where leg commands come from.
    pub controller_mode: ControllerMode,
    /// Built-in controller settings (ranges; `dynamic` is set from `controller_mode`).
    pub controller: ControllerConfig,
    /// Equations of motion.
    #[serde(default)]
    pub formulation: Formulation,
    /// Settings of the constraint-relaxation model.
    #[serde(default)]
    pub relaxed: RelaxedSettings,
    /// Monitor thresholds.
    #[serde(default)]
    pub monitor: MonitorConfig,
    /// Start time (s).
    #[serde(default)]
    pub t0: f64,
    /// Initial chassis angle θ0 (rad).
    #[serde(default)]
    pub theta0: f64,
    /// Initial chassis rate θ̇0 (rad/s).
    #[serde(default)]
    pub omega0: f64,
    /// Initial travel of B (m).
    #[serde(default)]
    pub x0: f64,
}

/// The controller setting chosen once for all five prototype cases (paper §4; see
/// `tests/cylinder_cases.rs`). Leg 1 opens at θ_O1 = −2.0 rad (+2πk), the others a quarter turn
/// apart (leg 4 at −0.43 rad, so leg 4 is the one that opens when actuation starts at θ = 0),
/// each staying open over R = 1.25 rad (72°) at rest; with dynamic ranges the range shrinks to
/// zero at Ω_L = 4π rad/s (paper case 4). Chosen from a sweep of θ_O1 × R × opening angle over
/// all five cases at once: the region that passes is wide (θ_O1 from −2.2 to −1.6 rad, R from
/// 1.1 to 1.5 rad at this opening); this point lies inside it. No physical parameter was tuned.
pub const PROTOTYPE_CONTROLLER: ControllerConfig = ControllerConfig {
    open_angle: -2.0,
    range: 1.25,
    dynamic: false,
    omega_limit: 4.0 * std::f64::consts::PI,
    direction: 1.0,
};

/// Opening angle of the prototype's legs (rad, 80°) with the piston linkage (64 mm stroke).
pub const PROTOTYPE_OPENING: f64 = 1.4;

/// The one separate setting used for the dissertation's §3.3 design candidates (which the
/// dissertation simulated with the rest-to-rest cubic and its own, unstated, settings): cubic leg
/// profile over [`CANDIDATE_ACTUATION_TIME`], opening [`CANDIDATE_OPENING`], dynamic ranges
/// with Ω_L = 4 rad/s (static ranges let candidate 1 on easy terrain build up speed until it
/// rolls over a leg, the difficulty the dissertation describes for low-resistance terrain),
/// leg 4 opening at θ = −0.43 rad with a range of 1.6 rad. Chosen from a sweep over the six
/// candidate runs together, like [`PROTOTYPE_CONTROLLER`].
pub const CANDIDATE_CONTROLLER: ControllerConfig = ControllerConfig {
    open_angle: -2.0,
    range: 1.6,
    dynamic: true,
    omega_limit: 4.0,
    direction: 1.0,
};

/// Rest-to-rest actuation time of the candidates' cubic leg profile (s).
pub const CANDIDATE_ACTUATION_TIME: f64 = 0.9;

/// Opening angle of the candidates' legs (rad, 74.5°).
pub const CANDIDATE_OPENING: f64 = 1.3;

impl CylinderConfig {
    /// A §3.3 design-candidate run: built-in rover `candidate1`…`candidate3` on a built-in
    /// surface (`earth_easy`, `earth_sand`, `earth_moderate_3deg`, `mars_sand`), cubic leg
    /// profile and the [`CANDIDATE_CONTROLLER`] (dynamic ranges), no-slip, at rest at θ = 0.
    pub fn candidate(rover: &str, surface: &str) -> Result<Self, ParamError> {
        let mut c = Self::prototype("A", "surface1")?;
        c.rover = Rover::builtin(rover)?;
        c.surface = Surface::builtin(surface)?;
        c.actuator = ActuatorConfig {
            profile: Profile::Cubic {
                duration: CANDIDATE_ACTUATION_TIME,
            },
            opening_angle: CANDIDATE_OPENING,
        };
        c.controller_mode = ControllerMode::DynamicRanges;
        c.controller = CANDIDATE_CONTROLLER;
        Ok(c)
    }

    /// A prototype run: leg design `leg` (`A`, `B`, `C`) on a built-in surface (`surface1`,
    /// `surface2`), piston actuators, the [`PROTOTYPE_CONTROLLER`] with static ranges, no-slip
    /// formulation, at rest at θ = 0.
    pub fn prototype(leg: &str, surface: &str) -> Result<Self, ParamError> {
        Ok(Self {
            rover: Rover::builtin(leg)?,
            surface: Surface::builtin(surface)?,
            hand: Hand::Right,
            actuator: ActuatorConfig {
                profile: Profile::Piston(Linkage::prototype()),
                opening_angle: PROTOTYPE_OPENING,
            },
            controller_mode: ControllerMode::StaticRanges,
            controller: PROTOTYPE_CONTROLLER,
            formulation: Formulation::NoSlip,
            relaxed: RelaxedSettings::default(),
            monitor: MonitorConfig::default(),
            t0: 0.0,
            theta0: 0.0,
            omega0: 0.0,
            x0: 0.0,
        })
    }

    /// Validates every part, naming the offending field.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.rover.validate()?;
        self.surface.validate()?;
        self.actuator.validate()?;
        self.controller.validate()?;
        self.monitor.validate()?;
        for (name, v) in [
            ("t0", self.t0),
            ("theta0", self.theta0),
            ("omega0", self.omega0),
            ("x0", self.x0),
        ] {
            check(name, v, Rule::Finite)?;
        }
        Ok(())
    }
}

/// Why a simulation call failed.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SimError {
    /// Invalid configuration.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The integrator failed.
    #[error(transparent)]
    Integration(#[from] IntegrationError),
    /// The relaxed model rejected its settings.
    #[error("relaxed model: {0}")]
    Relaxed(String),
    /// An input was rejected (nothing changed).
    #[error("{what}: {reason}, got {value}")]
    Input {
        /// Which input.
        what: String,
        /// What is required.
        reason: &'static str,
        /// The offending value.
        value: f64,
    },
}

/// Outputs at the current time (SI units; see SPEC "Cylinder FMU interface").
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Outputs {
    /// Chassis angle θ (rad), positive in the rolling direction of +x.
    pub theta: f64,
    /// Chassis angular speed θ̇ (rad/s).
    pub omega: f64,
    /// Travel of the chassis centre B along the ground (m).
    pub x: f64,
    /// Leg angles γ_j (rad), 0 closed.
    pub gamma: [f64; 4],
    /// Leg rates γ̇_j (rad/s).
    pub gamma_dot: [f64; 4],
    /// Normal ground force (N), positive pushing the rover off the ground.
    pub f_n: f64,
    /// Tangential ground force (friction) along +x (N).
    pub f_fr: f64,
    /// |F_fr| / (mu_s |F_N|).
    pub slip_ratio: f64,
    /// Mechanical energy (kinetic + potential) (J).
    pub energy: f64,
    /// The no-slip condition has been violated (latched: the no-slip model is invalid for this
    /// run from `slip_time` on; `slip_ratio` gives the current value).
    pub slipping: bool,
    /// The rover rolls over a leg that is not closed (latched once it happens).
    pub interference: bool,
    /// Rolling stopped while actuating (latched).
    pub stalled: bool,
    /// Time slip was first detected (s).
    pub slip_time: Option<f64>,
    /// Time ground interference first happened (s).
    pub interference_time: Option<f64>,
    /// Time the stall was detected (s).
    pub stall_time: Option<f64>,
}

/// Groups of [`Outputs`] that cost different amounts to compute, for
/// [`Simulation::fill_outputs`]: θ, θ̇ and x come from the state alone; the legs need the four
/// actuators; the ground forces solve the dynamics; the energy evaluates the kinematics of every
/// body. The latched monitor flags and times are always included.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Parts(u8);

impl Parts {
    /// Nothing but the monitor latches.
    pub const NONE: Parts = Parts(0);
    /// `theta`, `omega`, `x`.
    pub const MOTION: Parts = Parts(1);
    /// `gamma`, `gamma_dot`.
    pub const LEGS: Parts = Parts(2);
    /// `f_n`, `f_fr`, `slip_ratio`, `slipping`.
    pub const FORCES: Parts = Parts(4);
    /// `energy`.
    pub const ENERGY: Parts = Parts(8);
    /// Every output.
    pub const ALL: Parts = Parts(15);

    /// Every group of `other` is in `self`.
    pub fn contains(self, other: Parts) -> bool {
        self.0 & other.0 == other.0
    }

    /// Some group of `other` is in `self`.
    pub fn intersects(self, other: Parts) -> bool {
        self.0 & other.0 != 0
    }
}

impl std::ops::BitOr for Parts {
    type Output = Parts;
    fn bitor(self, other: Parts) -> Parts {
        Parts(self.0 | other.0)
    }
}

/// A running simulation (see [`sim`] for the driver). A clone is a bit-exact snapshot.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Simulation {
    config: CylinderConfig,
    engine: sim::Engine,
}
