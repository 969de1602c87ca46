//! [`LunarRoverFmu`]: a lunar rover of `trrex_models::lunar` behind the FMI variable table.
//!
//! Life cycle: parameters and inputs are stored as they are set. At
//! `fmi2EnterInitializationMode` the rover of `architecture` is built from its shipped
//! description on the `terrain`, placed at rest with its lowest wheel touching the ground at
//! `(x0, y0)` heading `yaw0` (all joints at zero), so outputs can be read in Initialization
//! Mode; it is built again at `fmi2ExitInitializationMode` (exact parameters may still change
//! in between). From then on the inputs go straight to the rover's controller (a drive command,
//! `trrex_models::lunar::drive`) and `fmi2DoStep` integrates with fixed-step RK4 at
//! `trrex_models::lunar::STEP` (2.5 ms; a communication step that is not a multiple of it is
//! divided into equal steps no longer than that). The rover starts standing with its traction
//! motors braking: a run that wants the thesis's settled start holds `speed` at 0 for a second.
//!
//! Outputs belong to the state at the communication point: the model is evaluated there once
//! after every step (one right-hand side more per step, against four per RK4 step).
//!
//! The FMU state: a clone for `fmi2GetFMUstate`; for serialization the parameters, the inputs
//! and the integrator (time, state vector, counters) as postcard bytes, the rover rebuilt from
//! them on the way back (a rover holds no state besides the state vector and its drive
//! command, so the restored one continues bit for bit).

use crate::variables::{self, index, vr, JOINTS, MOTORS, WHEELS};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use trrex_fmi2::glue::Built;
use trrex_fmi2::{DefaultExperiment, FmuModel, ModelInfo, StepOutcome, Variable};
use trrex_models::integrate::dynamic::Rk4Dyn;
use trrex_models::lunar::drive::Drive;
use trrex_models::lunar::merit::{MARKER_HEIGHT, TIP_LIMIT};
use trrex_models::lunar::{builtin, drm, Rover, ARCHITECTURES, STEP};

/// The fixed parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct Params {
    x0: f64,
    y0: f64,
    yaw0: f64,
    architecture: i32,
    terrain: i32,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            x0: 0.0,
            y0: 0.0,
            yaw0: 0.0,
            architecture: 1,
            terrain: 3,
        }
    }
}

/// The inputs: a drive command.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct Inputs {
    speed: f64,
    curvature: f64,
    chi: f64,
    height: f64,
    pose: bool,
}

impl Default for Inputs {
    fn default() -> Self {
        Self {
            speed: 0.0,
            curvature: 0.0,
            chi: 0.3,
            height: 0.0,
            pose: true,
        }
    }
}

impl Inputs {
    fn drive(&self) -> Drive {
        Drive {
            speed: self.speed,
            curvature: self.curvature,
            chi: self.chi,
            height: self.height,
            pose: self.pose,
        }
    }
}

/// The outputs at the current communication point.
#[derive(Clone, Debug, Default)]
struct Outputs {
    position: [f64; 3],
    attitude: [f64; 3],
    velocity: [f64; 3],
    omega: [f64; 3],
    forward_speed: f64,
    marker_acceleration: f64,
    power: f64,
    motor_work: f64,
    dissipated: f64,
    energy: f64,
    wheel_load: [f64; WHEELS],
    motor_torque: [f64; MOTORS],
    motor_power: [f64; MOTORS],
    joint_angle: [f64; JOINTS],
}

/// A rover being integrated.
#[derive(Clone)]
struct Sim {
    rover: Rover,
    rk: Rk4Dyn,
    /// Position-coordinate index of each one-degree-of-freedom joint, bodies in order.
    joints: Vec<usize>,
    /// The acceleration marker in the core's frame (m).
    marker: Vector3<f64>,
    outputs: Outputs,
}

impl Sim {
    fn new(p: &Params, inputs: &Inputs) -> Result<Self, String> {
        let name = usize::try_from(p.architecture - 1)
            .ok()
            .and_then(|i| ARCHITECTURES.get(i))
            .ok_or_else(|| format!("architecture = {} is not 1-4", p.architecture))?;
        let terrain = match p.terrain {
            1 => drm::drm1(),
            2 => drm::drm2(),
            3 => drm::drm3(),
            t => return Err(format!("terrain = {t} is not 1-3")),
        };
        let description = builtin(name)
            .expect("every architecture has a description")
            .map_err(|e| e.to_string())?;
        let mut rover = Rover::new(description, terrain).map_err(|e| e.to_string())?;
        let tree = &rover.system.tree;
        let joints: Vec<usize> = (1..tree.bodies().len())
            .filter(|&i| tree.bodies()[i].joint.nq() == 1)
            .map(|i| tree.q_index(i))
            .collect();
        // Every architecture must fit the fixed arrays of the variable table.
        let counts = (
            rover.wheels.len(),
            rover.controller().motors.len(),
            joints.len(),
        );
        if counts.0 > WHEELS || counts.1 > MOTORS || counts.2 > JOINTS {
            return Err(format!(
                "{name} has {counts:?} wheels, motors, joints: more than the table holds"
            ));
        }
        let marker = tree.bodies()[0].inertia.com + Vector3::z() * MARKER_HEIGHT;
        let y0 = rover.state_on_ground(p.x0, p.y0, 0.0, 0.0, p.yaw0);
        rover.set_drive(&inputs.drive());
        let mut sim = Self {
            rover,
            rk: Rk4Dyn::new(STEP, 0.0, y0),
            joints,
            marker,
            outputs: Outputs::default(),
        };
        sim.refresh();
        Ok(sim)
    }

    /// Evaluates the model at the integrator's state and fills the outputs.
    fn refresh(&mut self) {
        let (t, y) = self.rk.state();
        let y = y.to_vec();
        let (kinetic, potential, stored) = self.rover.system.energies(t, &y);
        let (roll, pitch, yaw) = self.rover.attitude();
        let r = &self.rover;
        let sys = &r.system;
        let core = Vector3::new(y[0], y[1], y[2]);
        let (omega, velocity) = sys.tree.point_velocity(&sys.ws, 0, &core);
        let marker = sys.tree.point_position(&sys.ws, 0, &self.marker);
        let o = &mut self.outputs;
        o.position = core.into();
        o.attitude = [roll, pitch, yaw];
        o.velocity = velocity.into();
        o.omega = omega.into();
        o.forward_speed = velocity.x * yaw.cos() + velocity.y * yaw.sin();
        o.marker_acceleration = sys.tree.point_acceleration(&sys.ws, 0, &marker).norm();
        o.power = r.controller().electrical_power();
        let n = y.len();
        (o.motor_work, o.dissipated) = (y[n - 2], y[n - 1]);
        o.energy = kinetic + potential + stored;
        o.wheel_load = [0.0; WHEELS];
        for (slot, load) in o.wheel_load.iter_mut().zip(r.wheel_loads()) {
            *slot = load;
        }
        o.motor_torque = [0.0; MOTORS];
        o.motor_power = [0.0; MOTORS];
        for (k, m) in r.controller().motors.iter().enumerate() {
            o.motor_torque[k] = m.torque;
            o.motor_power[k] = m.electrical_power();
        }
        o.joint_angle = [0.0; JOINTS];
        for (slot, &q) in o.joint_angle.iter_mut().zip(&self.joints) {
            *slot = y[q];
        }
    }

    fn advance_to(&mut self, t: f64) -> Result<(), String> {
        self.rk
            .advance(&mut self.rover.system, t)
            .map_err(|e| e.to_string())?;
        if let Some(k) = self.rk.state().1.iter().position(|v| !v.is_finite()) {
            return Err(format!("state {k} is not finite at t = {t} s"));
        }
        self.refresh();
        Ok(())
    }

    fn tipped(&self) -> bool {
        let [roll, pitch, _] = self.outputs.attitude;
        roll.abs() > TIP_LIMIT || pitch.abs() > TIP_LIMIT
    }
}

/// What a serialized FMU state holds (the rover is rebuilt from the parameters).
#[derive(Serialize, Deserialize)]
struct Saved {
    params: Params,
    inputs: Inputs,
    start_time: f64,
    rk: Option<Rk4Dyn>,
    build_error: Option<String>,
    reported_tip: bool,
}

/// The exported model.
#[derive(Clone)]
pub struct LunarRoverFmu {
    /// The resources folder (unused: the descriptions are built in).
    _resources: Option<PathBuf>,
    params: Params,
    inputs: Inputs,
    sim: Built<Sim>,
    /// Experiment start time, s: the simulation's own clock starts at 0 there.
    start_time: f64,
    reported_tip: bool,
}

impl LunarRoverFmu {
    fn rebuild(&mut self) -> Result<(), String> {
        self.sim.set(Sim::new(&self.params, &self.inputs))
    }

    fn outputs(&self, var: &Variable) -> Result<&Outputs, String> {
        self.sim.for_read(var).map(|s| &s.outputs)
    }

    fn no_such(var: &Variable, ty: &str) -> String {
        format!("`{}` is not a{ty} of lunar_rover", var.name)
    }

    fn param_real(&mut self, r: u32) -> Option<&mut f64> {
        Some(match r {
            vr::X0 => &mut self.params.x0,
            vr::Y0 => &mut self.params.y0,
            vr::YAW0 => &mut self.params.yaw0,
            _ => return None,
        })
    }

    fn input_real(&mut self, r: u32) -> Option<&mut f64> {
        Some(match r {
            vr::SPEED => &mut self.inputs.speed,
            vr::CURVATURE => &mut self.inputs.curvature,
            vr::CHI => &mut self.inputs.chi,
            vr::HEIGHT => &mut self.inputs.height,
            _ => return None,
        })
    }

    /// Hands changed inputs to a running rover and evaluates the outputs again: power, torques,
    /// wheel loads and the marker's acceleration depend on the drive command directly, so an
    /// output read after an input is set (before the next step) reflects the new input, as the
    /// ModelStructure implies (its outputs list no dependencies: each depends on every input).
    /// Only on a change, since a master sets every input at every communication point.
    fn drive(&mut self) {
        let drive = self.inputs.drive();
        if let Some(sim) = self.sim.get_mut() {
            sim.rover.set_drive(&drive);
            sim.refresh();
        }
    }
}

impl FmuModel for LunarRoverFmu {
    const INFO: ModelInfo = ModelInfo {
        model_name: "lunar_rover",
        model_identifier: "lunar_rover",
        description: "Lunar rover architectures of the lunar rover thesis (rocker-bogie, \
                      double-bogie, four-wheel active, hybrid) as 3-D multibody models with \
                      IMPACT wheel-terrain contact and the thesis's traction, steering and pose \
                      control laws, on the design reference mission terrains",
        version: "0.1.0",
        author: "TRREx co-simulation project",
        license: "MIT OR Apache-2.0",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 0.02,
            tolerance: None,
        },
    };

    fn variables() -> &'static [Variable] {
        variables::table()
    }

    fn instantiate(resources: Option<&Path>) -> Result<Self, String> {
        Ok(Self {
            _resources: resources.map(Path::to_path_buf),
            params: Params::default(),
            inputs: Inputs::default(),
            sim: Built::default(),
            start_time: 0.0,
            reported_tip: false,
        })
    }

    fn get_real(&self, var: &Variable) -> Result<f64, String> {
        let r = var.vr;
        if let Some(v) = self.settable_real(r) {
            return Ok(v);
        }
        let o = self.outputs(var)?;
        if let Some(i) = index(r, vr::WHEEL_LOAD, WHEELS) {
            return Ok(o.wheel_load[i]);
        }
        if let Some(i) = index(r, vr::MOTOR_TORQUE, MOTORS) {
            return Ok(o.motor_torque[i]);
        }
        if let Some(i) = index(r, vr::MOTOR_POWER, MOTORS) {
            return Ok(o.motor_power[i]);
        }
        if let Some(i) = index(r, vr::JOINT_ANGLE, JOINTS) {
            return Ok(o.joint_angle[i]);
        }
        Ok(match r {
            vr::X => o.position[0],
            vr::Y => o.position[1],
            vr::Z => o.position[2],
            vr::ROLL => o.attitude[0],
            vr::PITCH => o.attitude[1],
            vr::YAW => o.attitude[2],
            vr::VX => o.velocity[0],
            vr::VY => o.velocity[1],
            vr::VZ => o.velocity[2],
            vr::WX => o.omega[0],
            vr::WY => o.omega[1],
            vr::WZ => o.omega[2],
            vr::FORWARD_SPEED => o.forward_speed,
            vr::MARKER_ACCELERATION => o.marker_acceleration,
            vr::POWER => o.power,
            vr::MOTOR_WORK => o.motor_work,
            vr::DISSIPATED => o.dissipated,
            vr::ENERGY => o.energy,
            vr::MASS => self.sim.for_read(var)?.rover.system.tree.mass(),
            vr::MIN_WHEEL_LOAD => {
                let sim = self.sim.for_read(var)?;
                o.wheel_load[..sim.rover.wheels.len()]
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, f64::min)
            }
            _ => return Err(Self::no_such(var, " Real")),
        })
    }

    fn set_real(&mut self, var: &Variable, value: f64) -> Result<(), String> {
        let r = var.vr;
        if let Some(slot) = self.input_real(r) {
            // Bit patterns: a NaN set twice, or -0.0 after 0.0, still counts as a change.
            if slot.to_bits() != value.to_bits() {
                *slot = value;
                self.drive();
            }
            return Ok(());
        }
        let slot = self
            .param_real(r)
            .ok_or_else(|| format!("`{}` cannot be set", var.name))?;
        *slot = value;
        Ok(())
    }

    fn get_integer(&self, var: &Variable) -> Result<i32, String> {
        match var.vr {
            vr::ARCHITECTURE => return Ok(self.params.architecture),
            vr::TERRAIN => return Ok(self.params.terrain),
            _ => {}
        }
        let sim = self.sim.for_read(var)?;
        let count = |n: usize| i32::try_from(n).unwrap_or(i32::MAX);
        Ok(match var.vr {
            vr::WHEELS => count(sim.rover.wheels.len()),
            vr::MOTORS => count(sim.rover.controller().motors.len()),
            vr::JOINTS => count(sim.joints.len()),
            vr::RHS_EVALUATIONS => i32::try_from(sim.rk.counters().rhs_evals).unwrap_or(i32::MAX),
            _ => return Err(Self::no_such(var, "n Integer")),
        })
    }

    fn set_integer(&mut self, var: &Variable, value: i32) -> Result<(), String> {
        match var.vr {
            vr::ARCHITECTURE => self.params.architecture = value,
            vr::TERRAIN => self.params.terrain = value,
            _ => return Err(format!("`{}` cannot be set", var.name)),
        }
        Ok(())
    }

    fn get_boolean(&self, var: &Variable) -> Result<bool, String> {
        match var.vr {
            vr::POSE => Ok(self.inputs.pose),
            vr::TIPPED => Ok(self.sim.for_read(var)?.tipped()),
            vr::STEERED => Ok(self.sim.for_read(var)?.rover.steers()),
            _ => Err(Self::no_such(var, " Boolean")),
        }
    }

    fn set_boolean(&mut self, var: &Variable, value: bool) -> Result<(), String> {
        if var.vr != vr::POSE {
            return Err(format!("`{}` cannot be set", var.name));
        }
        if self.inputs.pose != value {
            self.inputs.pose = value;
            self.drive();
        }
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
        let start = self.start_time;
        let Some(sim) = self.sim.get_mut() else {
            return StepOutcome::Error("no simulation (not initialized)".into());
        };
        match sim.advance_to(t + h - start) {
            Ok(()) => StepOutcome::Complete,
            Err(message) => StepOutcome::Discard {
                last_successful_time: t,
                message,
            },
        }
    }

    fn take_events(&mut self) -> Vec<String> {
        match self.sim.get() {
            Some(sim) if !self.reported_tip && sim.tipped() => {
                self.reported_tip = true;
                let [roll, pitch, _] = sim.outputs.attitude;
                vec![format!(
                    "tip-over: roll {:.0} deg, pitch {:.0} deg at t = {:.3} s",
                    roll.to_degrees(),
                    pitch.to_degrees(),
                    sim.rk.state().0 + self.start_time
                )]
            }
            _ => Vec::new(),
        }
    }

    fn serialize(&self) -> Result<Vec<u8>, String> {
        let saved = Saved {
            params: self.params,
            inputs: self.inputs,
            start_time: self.start_time,
            rk: self.sim.get().map(|s| s.rk.clone()),
            build_error: match &self.sim {
                Built::Failed(e) => Some(e.clone()),
                _ => None,
            },
            reported_tip: self.reported_tip,
        };
        postcard::to_stdvec(&saved).map_err(|e| format!("serializing the FMU state: {e}"))
    }

    fn deserialize(bytes: &[u8], resources: Option<&Path>) -> Result<Self, String> {
        let saved: Saved =
            postcard::from_bytes(bytes).map_err(|e| format!("deserializing the FMU state: {e}"))?;
        let mut model = Self::instantiate(resources)?;
        model.params = saved.params;
        model.inputs = saved.inputs;
        model.start_time = saved.start_time;
        model.reported_tip = saved.reported_tip;
        match (saved.rk, saved.build_error) {
            (Some(rk), _) => {
                let mut sim = Sim::new(&model.params, &model.inputs)?;
                if rk.state().1.len() != sim.rk.state().1.len() {
                    return Err("the saved state does not fit the rover".into());
                }
                sim.rk = rk;
                sim.refresh();
                model.sim = Built::Ready(sim);
            }
            (None, Some(e)) => model.sim = Built::Failed(e),
            (None, None) => {}
        }
        Ok(model)
    }
}

impl LunarRoverFmu {
    /// Parameters and inputs, readable in every state.
    fn settable_real(&self, r: u32) -> Option<f64> {
        Some(match r {
            vr::X0 => self.params.x0,
            vr::Y0 => self.params.y0,
            vr::YAW0 => self.params.yaw0,
            vr::SPEED => self.inputs.speed,
            vr::CURVATURE => self.inputs.curvature,
            vr::CHI => self.inputs.chi,
            vr::HEIGHT => self.inputs.height,
            _ => return None,
        })
    }
}
