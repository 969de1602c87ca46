//! The cylindrical (planar) TRREx prototype — SPEC §1, paper §2-4, dissertation ch. 3.
//!
//! CONTRACT (fixed by the lead; the FMU crate codes against [`Simulation`], [`CylinderConfig`] and
//! [`Outputs`] — extend them freely, but do not rename or remove what is here without telling the
//! FMU owner):
//!
//! - [`CylinderConfig`]: everything that defines a run (rover, surface, actuator, controller,
//!   formulation, initial state). `serde` + `validate()` naming the offending field.
//! - [`Simulation`]: `new(config)`, `advance_to(t)` (integrates exactly to `t`, locating controller
//!   events inside), inputs (`set_leg_command`, `set_actuate`), `outputs()`, `counters()`.
//!   `Clone + Serialize + Deserialize`: a clone is a bit-exact snapshot (FMU get/set state).
//!
//! Submodules (to be written by the physics helpers):
//! - `geometry` — frames, hinge and leg kinematics, system centre of mass.
//! - `noslip` — the one-DOF Newton–Euler model (eq. 1-10 of the paper).
//! - `relaxed` — the 15-DOF constraint-relaxation model.
//! - `monitor` — slip, ground interference, stall.
//! - `sim` — the driver combining formulation, actuators, controller and monitors.

pub mod geometry;
pub mod noslip;
pub mod relaxed;
pub mod sim;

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

/// Everything that defines a cylinder run. STUB: fields to be filled by the physics helper
/// (rover geometry and masses, surface, actuator, controller settings, formulation, θ0, ω0).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CylinderConfig {}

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
    /// The no-slip condition is violated now.
    pub slipping: bool,
    /// The rover rolls over a leg that is not closed (latched once it happens).
    pub interference: bool,
    /// Rolling stopped while actuating (latched).
    pub stalled: bool,
}

/// A running simulation. STUB: to be written by the physics helper.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Simulation {}
