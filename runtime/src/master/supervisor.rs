//! The contract between the master and a supervisor (a mission script or any other mission
//! logic): handles to variables, what a supervisor can do at a communication point, and what
//! it answers.

use crate::error::MasterError;
use crate::master::VarType;

/// Handle to a variable of an FMU in the master, resolved once by name (cheap to use every step).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct VarRef {
    /// Index of the FMU instance in the master.
    pub fmu: usize,
    /// Value reference inside that FMU.
    pub vr: u32,
    /// Base type of the variable.
    pub ty: VarType,
    /// Index of the variable in its FMU's model description (ModelVariables order, 0-based).
    pub index: usize,
}

/// What a supervisor wants after looking at a communication point.
#[derive(Clone, Debug, PartialEq)]
pub enum Control {
    /// Keep simulating.
    Continue,
    /// End the run now (results so far are kept), with the reason shown to the user.
    Stop {
        /// Why the run ends.
        reason: String,
    },
}

/// The simulation as a supervisor sees it at a communication point.
pub trait SimAccess {
    /// Current communication time, s.
    fn time(&self) -> f64;
    /// Communication step size, s.
    fn step_size(&self) -> f64;
    /// Stop time of the run, s.
    fn stop_time(&self) -> f64;
    /// Resolves `"theta"` (unique among the FMUs) or `"fmu.theta"` (instance-qualified).
    fn resolve(&self, name: &str) -> Result<VarRef, MasterError>;
    /// Reads a Real variable.
    fn get_real(&mut self, v: VarRef) -> Result<f64, MasterError>;
    /// Writes a Real input or tunable parameter.
    fn set_real(&mut self, v: VarRef, x: f64) -> Result<(), MasterError>;
    /// Reads an Integer (or Enumeration) variable.
    fn get_integer(&mut self, v: VarRef) -> Result<i32, MasterError>;
    /// Writes an Integer input or tunable parameter.
    fn set_integer(&mut self, v: VarRef, x: i32) -> Result<(), MasterError>;
    /// Reads a Boolean variable.
    fn get_boolean(&mut self, v: VarRef) -> Result<bool, MasterError>;
    /// Writes a Boolean input or tunable parameter.
    fn set_boolean(&mut self, v: VarRef, x: bool) -> Result<(), MasterError>;
    /// Reads a String variable.
    fn get_string(&mut self, v: VarRef) -> Result<String, MasterError>;
    /// Writes a String input or tunable parameter.
    fn set_string(&mut self, v: VarRef, x: &str) -> Result<(), MasterError>;
    /// The variable's full name `fmu.var` (for messages).
    fn name_of(&self, v: VarRef) -> String;
    /// Logs a message of the supervisor (shown on stderr, prefixed with the time).
    fn log(&mut self, msg: &str);
}

/// Mission logic driving a simulation (e.g. a rhai script).
pub trait Supervisor {
    /// Called once after initialization, at the start time, before the first step.
    fn start(&mut self, sim: &mut dyn SimAccess) -> Result<Control, MasterError>;
    /// Called at each communication point before stepping (not at the stop time).
    fn step(&mut self, sim: &mut dyn SimAccess) -> Result<Control, MasterError>;
    /// Called once at the end of the run (stop time reached, stopped, or interrupted).
    fn finish(&mut self, sim: &mut dyn SimAccess) -> Result<(), MasterError>;
}
