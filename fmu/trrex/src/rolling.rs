//! Mode 3, rolling: the only module that touches `trrex_models::sphere` — FMU parameters →
//! `SphereConfig`, inputs, stepping, outputs, latched events.
//!
//! The base configuration is the physics crate's case-study run
//! (`SphereConfig::case_study`: the prototype's leg actuator, the one gait setting, monitor
//! thresholds, integrator tolerances); FMU parameters replace the parts they name.

use crate::mode::{RoverOutputs, StepFailure};
use crate::params::Params;
use serde::{Deserialize, Serialize};
use trrex_models::sphere::gait::GaitKind;
use trrex_models::sphere::params::SphereRover;
use trrex_models::sphere::{Pose, Simulation, SphereConfig, SphereError};

/// The rolling sphere.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Rolling {
    sim: Simulation,
}

/// The configuration for `p`.
pub fn config(p: &Params) -> Result<SphereConfig, String> {
    let gait = GaitKind::from_code(p.gait)
        .ok_or_else(|| format!("`gait` must be 0, 1 or 2, got {}", p.gait))?;
    let mut cfg = SphereConfig::case_study("case1", gait).map_err(|e| e.to_string())?;
    cfg.rover = SphereRover {
        chassis: p.chassis(),
        legs: p.legs(),
    };
    cfg.env = p.terrain();
    cfg.actuator.opening_angle = p.opening_angle;
    cfg.pose = match p.pose {
        1 => Pose::case_study(gait),
        0 => Pose {
            roll: p.roll0,
            pitch: p.pitch0,
            yaw: p.yaw0,
            ..Pose::default()
        },
        n => return Err(format!("`pose` must be 0 or 1, got {n}")),
    };
    (cfg.pose.x, cfg.pose.y) = (p.x0, p.y0);
    Ok(cfg)
}

/// Error text naming the FMU variable where the physics crate names a config field.
fn describe(e: &SphereError) -> String {
    format!(
        "invalid parameters: {e} (chassis.*, legs.* and terrain.* are the FMU parameters of the same name; pose.* are x0 y0 roll0 pitch0 yaw0)"
    )
}

impl Rolling {
    /// A simulation of `p` with the inputs given so far.
    pub fn build(p: &Params, leg_cmd: [f64; 8], actuate: bool, steer: i32) -> Result<Self, String> {
        let mut sim = Simulation::new(config(p)?).map_err(|e| describe(&e))?;
        for (j, cmd) in leg_cmd.into_iter().enumerate() {
            sim.set_leg_command(j, cmd).map_err(|e| describe(&e))?;
        }
        sim.set_steer(steer);
        sim.set_actuate(actuate);
        Ok(Self { sim })
    }

    /// The simulation.
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }

    /// Model time (s).
    pub fn time(&self) -> f64 {
        self.sim.time()
    }

    /// Integrates exactly to `t` (s).
    pub fn advance(&mut self, t: f64) -> Result<(), StepFailure> {
        self.sim.advance_to(t).map_err(|e| match e {
            SphereError::Integration(_) => StepFailure::Discard {
                time: self.sim.time(),
                message: e.to_string(),
            },
            other => StepFailure::Error(other.to_string()),
        })
    }

    /// Commands leg `j` (0-based).
    pub fn set_leg_command(&mut self, j: usize, cmd: f64) -> Result<(), String> {
        self.sim.set_leg_command(j, cmd).map_err(|e| e.to_string())
    }

    /// Sets the gait's steering side.
    pub fn set_steer(&mut self, side: i32) {
        self.sim.set_steer(side);
    }

    /// Starts or stops the built-in gait.
    pub fn set_actuate(&mut self, on: bool) {
        self.sim.set_actuate(on);
    }

    /// The outputs.
    pub fn outputs(&self) -> RoverOutputs {
        let o = self.sim.outputs();
        RoverOutputs {
            position: o.position,
            velocity: o.velocity,
            quaternion: o.quaternion,
            euler: o.euler,
            omega: o.omega,
            gamma: o.gamma,
            gamma_dot: o.gamma_dot,
            f_n: o.f_n,
            f_fr: o.f_fr,
            slip_ratio: o.slip_ratio,
            contact_speed: o.contact_speed,
            energy: o.energy,
            distance: o.distance,
            heading: o.heading,
            speed: o.speed,
            rolling_rate: o.rolling_rate,
            contact_azimuth: o.contact_azimuth,
            slipping: o.slipping,
            interference: o.interference,
            stalled: o.stalled,
            lifted: o.lifted,
            interference_leg: o.interference_leg.map_or(0, |j| j as i32),
            mode: crate::mode::Mode::Rolling.code(),
        }
    }

    /// Right-hand-side evaluations so far.
    pub fn rhs_evaluations(&self) -> u64 {
        self.sim.counters().rhs_evals
    }

    /// The latched monitors, with the time each first happened (s).
    pub fn latched_events(&self) -> Vec<(&'static str, f64)> {
        let o = self.sim.outputs();
        [
            (
                o.slip_time,
                "slip: the friction needed to roll reached mu_s F_N; the slip equations take over",
            ),
            (
                o.interference_time,
                "ground interference: an open leg touched the terrain",
            ),
            (
                o.stall_time,
                "stall: rolling stopped while the gait actuated",
            ),
            (
                o.lift_time,
                "lift-off: the normal force reached zero; the single-contact model no longer holds",
            ),
        ]
        .into_iter()
        .filter_map(|(t, what)| t.map(|t| (what, t)))
        .collect()
    }
}
