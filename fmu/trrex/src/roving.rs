//! Mode 1, roving: the only module that touches `trrex_models::rover` — FMU parameters →
//! `RovingConfig`, inputs, stepping, outputs.
//!
//! The rover is the sphere's, opened: its masses and shell from `Ds M mL` and the inertias, the
//! terrain's `g mu_s mu_k`; the ground from `ground` (0 the plane of `beta`, 1 a bumpy track of
//! amplitude `ground_height` and wavelength `ground_length` from `ground_start`, 2 steps of
//! `ground_height` every `ground_length` from `ground_start`); the rest is the built-in set
//! `models/params/rover/roving.toml`. It starts at `x0 y0` heading `yaw0`, standing.
//!
//! Every-mode outputs while roving: `x y z vx vy vz` the whole rover's centre of mass, `q0..q3`,
//! `roll pitch yaw`, `wx wy wz` those of half 1 (the front half, the base), `F_N` the sum of the
//! wheel loads, `distance` the centre of mass's horizontal path, `heading` its direction of
//! travel, `energy` kinetic + gravitational + elastic, `half[i]` the halves' centres. The
//! sphere's contact outputs (`F_fr`, `slip_ratio`, `contact_speed`, `rolling_rate`,
//! `contact_azimuth`) and the legs' `gamma` read 0 while roving.

use crate::mode::{RoverOutputs, StepFailure};
use crate::params::Params;
use serde::{Deserialize, Serialize};
use trrex_models::rover::terrain::Extent;
use trrex_models::rover::{Commands, GroundShape, Roving as Sim, RovingConfig, RovingOutputs};
use trrex_models::sphere::params::SphereRover;

/// The configuration for `p`.
pub fn config(p: &Params) -> Result<RovingConfig, String> {
    let ground = match p.ground {
        0 => {
            if p.beta == 0.0 {
                GroundShape::Flat
            } else {
                GroundShape::Slope { grade: p.beta }
            }
        }
        1 => GroundShape::Bumps {
            start: p.ground_start,
            amplitude: p.ground_height,
            wavelength_x: p.ground_length,
            wavelength_y: 2.4,
            extent: Extent::default(),
        },
        2 => GroundShape::Steps {
            start: p.ground_start,
            height: p.ground_height,
            pitch: p.ground_length,
            ramp: 0.1f64.min(0.5 * p.ground_length),
            count: 20,
            extent: Extent::default(),
        },
        n => return Err(format!("`ground` must be 0, 1 or 2, got {n}")),
    };
    let mut cfg = RovingConfig::new(p.terrain(), ground);
    cfg.rover = SphereRover {
        chassis: p.chassis(),
        legs: p.legs(),
    };
    cfg.validate().map_err(|e| {
        format!(
            "invalid roving-mode parameters: {e} (chassis.*, legs.*, terrain.* are the FMU parameters of the same name; ground.* are ground_height, ground_length, ground_start)"
        )
    })?;
    Ok(cfg)
}

/// The roving rover and its outputs at the present state.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Roving {
    sim: Sim,
    out: RovingOutputs,
}

impl Roving {
    /// The rover of `p` standing at `x0 y0` heading `yaw0`, with `commands`.
    pub fn build(p: &Params, commands: Commands) -> Result<Self, String> {
        let mut sim = Sim::new(config(p)?, p.x0, p.y0, p.yaw0).map_err(|e| e.to_string())?;
        sim.set_commands(commands);
        let out = sim.outputs();
        Ok(Self { sim, out })
    }

    /// Model time (s).
    pub fn time(&self) -> f64 {
        self.sim.time()
    }

    /// Sets the commands (from the next control sample on).
    pub fn set_commands(&mut self, c: Commands) {
        self.sim.set_commands(c);
    }

    /// Integrates exactly to `t` (s).
    pub fn advance(&mut self, t: f64) -> Result<(), StepFailure> {
        let r = self.sim.advance(t);
        self.out = self.sim.outputs();
        r.map_err(|e| StepFailure::Discard {
            time: self.sim.time(),
            message: format!("roving: {e}"),
        })
    }

    /// The outputs.
    pub fn outputs(&self) -> RoverOutputs {
        let o = &self.out;
        RoverOutputs {
            position: o.position,
            velocity: o.velocity,
            quaternion: o.quaternion,
            euler: o.euler,
            omega: o.omega,
            f_n: o.wheel_load.iter().sum(),
            energy: o.energy,
            distance: o.distance,
            heading: o.heading(),
            speed: o.speed(),
            mode: crate::mode::Mode::Roving.code(),
            half: o.half,
            tether_length: crate::rolling::docked_length(),
            docked: true,
            wheel_load: o.wheel_load,
            hip: o.hip,
            ..RoverOutputs::default()
        }
    }

    /// Right-hand-side evaluations so far.
    pub fn rhs_evaluations(&self) -> u64 {
        self.sim.rhs_evaluations()
    }
}
