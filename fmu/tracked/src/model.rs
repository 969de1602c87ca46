//! [`TrackedFmu`]: the tracked-vehicle simulation behind the FMI variable table.
//!
//! Life cycle: parameters and inputs are stored as they are set; the
//! `trrex_models::tracked::sim::Simulation` is built at `fmi2EnterInitializationMode` (so
//! outputs can be read in Initialization Mode) and again at `fmi2ExitInitializationMode`. The
//! calculated parameters `theory.*` are the driving-theory report of the current vehicle file,
//! recomputed whenever `parameterSet` changes. From initialization on, inputs go straight to
//! the simulation and `fmi2DoStep` is `advance_to(t + h)`.
//!
//! The FMU state is the whole struct: a clone for `fmi2GetFMUstate`, postcard bytes for
//! serialization.

use serde::{Deserialize, Serialize};
use std::cell::Cell;
use std::path::{Path, PathBuf};
use trrex_fmi2::{DefaultExperiment, FmuModel, ModelInfo, StepOutcome, Variable};
use trrex_models::tracked::report;
use trrex_models::tracked::sim::{Config, Outputs, Simulation};
use trrex_models::tracked::VehicleFile;

use crate::params::{read_vehicle, RunParams};
use crate::variables::{self, vr, TRACK_FIELDS};

/// The exported model.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TrackedFmu {
    /// The resources folder (a deserialized state takes the restoring instance's).
    #[serde(skip)]
    resources: Option<PathBuf>,
    parameter_set: String,
    vehicle: VehicleFile,
    /// The report of `vehicle`, SI, in `QUANTITIES` order.
    theory: Vec<f64>,
    run: RunParams,
    inputs: [f64; 2],
    speed_control: bool,
    sim: Option<Simulation>,
    start_time: f64,
    build_error: Option<String>,
    #[serde(skip)]
    cache: Cell<Option<Outputs>>,
    reported_tip: bool,
}

impl TrackedFmu {
    /// The running simulation (after initialization).
    pub fn simulation(&self) -> Option<&Simulation> {
        self.sim.as_ref()
    }

    fn config(&self) -> Result<Config, String> {
        Ok(Config {
            vehicle: self.vehicle.clone(),
            terrain: self.run.terrain_spec(&self.vehicle)?,
            speed_control: self.speed_control,
            start: self.run.start,
            solver_step: self.run.solver_step,
            sprocket_inertia: self.run.sprocket_inertia,
        })
    }

    fn rebuild(&mut self) -> Result<(), String> {
        self.cache.set(None);
        match self.config().and_then(|c| Simulation::new(&c)) {
            Ok(mut sim) => {
                sim.set_inputs(self.inputs);
                sim.set_speed_control(self.speed_control);
                self.sim = Some(sim);
                self.build_error = None;
                Ok(())
            }
            Err(e) => {
                self.sim = None;
                self.build_error = Some(e.clone());
                Err(e)
            }
        }
    }

    fn outputs(&self, var: &Variable) -> Result<Outputs, String> {
        match (&self.sim, &self.build_error) {
            (Some(sim), _) => Ok(self.cache.get().unwrap_or_else(|| {
                let o = sim.outputs();
                self.cache.set(Some(o));
                o
            })),
            (None, Some(e)) => Err(format!("`{}` is not available: {e}", var.name)),
            (None, None) => Err(format!(
                "`{}` is available from fmi2EnterInitializationMode on",
                var.name
            )),
        }
    }

    fn run_real(&mut self, r: u32) -> Option<&mut f64> {
        let p = &mut self.run;
        Some(match r {
            vr::SLOPE => &mut p.slope,
            vr::BANK => &mut p.bank,
            vr::FEATURE_X => &mut p.feature_x,
            vr::FEATURE_HEIGHT => &mut p.feature_height,
            vr::FEATURE_WIDTH => &mut p.feature_width,
            vr::FEATURE_LENGTH => &mut p.feature_length,
            vr::X0 => &mut p.start.0,
            vr::Y0 => &mut p.start.1,
            vr::YAW0 => &mut p.start.2,
            vr::SOLVER_STEP => &mut p.solver_step,
            vr::SPROCKET_INERTIA => &mut p.sprocket_inertia,
            _ => return None,
        })
    }

    fn no_such(&self, var: &Variable, ty: &str) -> String {
        format!("`{}` is not a{ty} of tracked", var.name)
    }
}

fn track_value(o: &Outputs, side: usize, field: u32) -> Option<f64> {
    let t = &o.tracks[side];
    Some(match field {
        0 => t.speed,
        1 => t.torque,
        2 => t.power,
        3 => t.normal_force,
        4 => t.traction,
        5 => t.lateral_force,
        _ => return None,
    })
}

impl FmuModel for TrackedFmu {
    const INFO: ModelInfo = ModelInfo {
        model_name: "tracked",
        model_identifier: "tracked",
        description: "Tracked vehicle (tracked support-equipment paper): rigid body on a terrain \
                      with distributed shear-displacement (Janosi) track-ground contact, two \
                      sprockets driven by speed or torque, and the driving-theory report \
                      (resistances, limit angles, Tables 1-3) as calculated parameters",
        version: "0.1.0",
        author: "TRREx co-simulation project",
        license: "MIT OR Apache-2.0",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 0.01,
            tolerance: None,
        },
    };

    fn variables() -> &'static [Variable] {
        variables::table()
    }

    fn instantiate(resources: Option<&Path>) -> Result<Self, String> {
        let vehicle = VehicleFile::support_equipment();
        Ok(Self {
            resources: resources.map(Path::to_path_buf),
            parameter_set: String::new(),
            theory: report::compute(&vehicle),
            vehicle,
            run: RunParams::default(),
            inputs: [0.0; 2],
            speed_control: true,
            sim: None,
            start_time: 0.0,
            build_error: None,
            cache: Cell::new(None),
            reported_tip: false,
        })
    }

    fn get_real(&self, var: &Variable) -> Result<f64, String> {
        let r = var.vr;
        if r >= vr::THEORY {
            return self
                .theory
                .get((r - vr::THEORY) as usize)
                .copied()
                .ok_or_else(|| self.no_such(var, " Real"));
        }
        match r {
            vr::ADHESION => return Ok(self.run.adhesion.unwrap_or(self.vehicle.vehicle.adhesion)),
            vr::ROLLING_RESISTANCE => {
                return Ok(self
                    .run
                    .rolling_resistance
                    .unwrap_or(self.vehicle.vehicle.rolling_resistance))
            }
            vr::SPROCKET_LEFT => return Ok(self.inputs[0]),
            vr::SPROCKET_RIGHT => return Ok(self.inputs[1]),
            _ => {}
        }
        if r < vr::PARAMETER_SET {
            return self
                .clone()
                .run_real(r)
                .map(|v| *v)
                .ok_or_else(|| self.no_such(var, " Real"));
        }
        let o = self.outputs(var)?;
        for (side, base) in [(0, vr::LEFT), (1, vr::RIGHT)] {
            if (base..base + TRACK_FIELDS.len() as u32).contains(&r) {
                return track_value(&o, side, r - base).ok_or_else(|| self.no_such(var, " Real"));
            }
        }
        Ok(match r {
            vr::X => o.position[0],
            vr::Y => o.position[1],
            vr::Z => o.position[2],
            vr::VX => o.velocity[0],
            vr::VY => o.velocity[1],
            vr::VZ => o.velocity[2],
            vr::ROLL => o.rpy[0],
            vr::PITCH => o.rpy[1],
            vr::YAW => o.rpy[2],
            vr::WX => o.omega[0],
            vr::WY => o.omega[1],
            vr::WZ => o.omega[2],
            vr::FORWARD_SPEED => o.forward_speed,
            vr::TILT => o.tilt,
            _ => return Err(self.no_such(var, " Real")),
        })
    }

    fn set_real(&mut self, var: &Variable, value: f64) -> Result<(), String> {
        match var.vr {
            vr::SPROCKET_LEFT | vr::SPROCKET_RIGHT => {
                self.inputs[(var.vr - vr::SPROCKET_LEFT) as usize] = value;
                if let Some(sim) = &mut self.sim {
                    self.cache.set(None);
                    sim.set_inputs(self.inputs);
                }
                Ok(())
            }
            vr::ADHESION => {
                self.run.adhesion = Some(value);
                Ok(())
            }
            vr::ROLLING_RESISTANCE => {
                self.run.rolling_resistance = Some(value);
                Ok(())
            }
            r => {
                let slot = self
                    .run_real(r)
                    .ok_or_else(|| format!("`{}` cannot be set", var.name))?;
                *slot = value;
                Ok(())
            }
        }
    }

    fn get_integer(&self, var: &Variable) -> Result<i32, String> {
        match var.vr {
            vr::TERRAIN => Ok(self.run.terrain),
            vr::RHS_EVALUATIONS => {
                let sim = self
                    .sim
                    .as_ref()
                    .ok_or_else(|| self.outputs(var).unwrap_err())?;
                Ok(i32::try_from(sim.rhs_evaluations()).unwrap_or(i32::MAX))
            }
            _ => Err(self.no_such(var, "n Integer")),
        }
    }

    fn set_integer(&mut self, var: &Variable, value: i32) -> Result<(), String> {
        match var.vr {
            vr::TERRAIN => {
                self.run.terrain = value;
                Ok(())
            }
            _ => Err(format!("`{}` cannot be set", var.name)),
        }
    }

    fn get_boolean(&self, var: &Variable) -> Result<bool, String> {
        match var.vr {
            vr::SPEED_CONTROL => Ok(self.speed_control),
            vr::TIPPED => Ok(self.outputs(var)?.tipped),
            _ => Err(self.no_such(var, " Boolean")),
        }
    }

    fn set_boolean(&mut self, var: &Variable, value: bool) -> Result<(), String> {
        if var.vr != vr::SPEED_CONTROL {
            return Err(format!("`{}` cannot be set", var.name));
        }
        self.speed_control = value;
        if let Some(sim) = &mut self.sim {
            self.cache.set(None);
            sim.set_speed_control(value);
        }
        Ok(())
    }

    fn get_string(&self, var: &Variable) -> Result<String, String> {
        match var.vr {
            vr::PARAMETER_SET => Ok(self.parameter_set.clone()),
            _ => Err(self.no_such(var, " String")),
        }
    }

    fn set_string(&mut self, var: &Variable, value: &str) -> Result<(), String> {
        if var.vr != vr::PARAMETER_SET {
            return Err(self.no_such(var, " String"));
        }
        let vehicle = read_vehicle(value, self.resources.as_deref())?;
        self.theory = report::compute(&vehicle);
        self.vehicle = vehicle;
        self.parameter_set = value.to_owned();
        Ok(())
    }

    fn enter_initialization(&mut self, start_time: f64) -> Result<(), String> {
        self.start_time = start_time;
        let _ = self.rebuild();
        Ok(())
    }

    fn exit_initialization(&mut self) -> Result<(), String> {
        self.rebuild()
    }

    fn do_step(&mut self, t: f64, h: f64) -> StepOutcome {
        self.cache.set(None);
        let Some(sim) = &mut self.sim else {
            return StepOutcome::Error("no simulation (not initialized)".into());
        };
        match sim.advance_to(t + h - self.start_time) {
            Ok(()) => StepOutcome::Complete,
            Err(e) => StepOutcome::Discard {
                last_successful_time: sim.time() + self.start_time,
                message: e.to_string(),
            },
        }
    }

    fn take_events(&mut self) -> Vec<String> {
        match &self.sim {
            Some(sim) if !self.reported_tip && sim.outputs().tipped => {
                self.reported_tip = true;
                vec![format!(
                    "tip-over: body tilt beyond 80 degrees at t = {:.3} s",
                    sim.time() + self.start_time
                )]
            }
            _ => Vec::new(),
        }
    }

    fn serialize(&self) -> Result<Vec<u8>, String> {
        postcard::to_stdvec(self).map_err(|e| format!("serializing the FMU state: {e}"))
    }

    fn deserialize(bytes: &[u8], resources: Option<&Path>) -> Result<Self, String> {
        let mut model: Self =
            postcard::from_bytes(bytes).map_err(|e| format!("deserializing the FMU state: {e}"))?;
        model.resources = resources.map(Path::to_path_buf);
        Ok(model)
    }
}
