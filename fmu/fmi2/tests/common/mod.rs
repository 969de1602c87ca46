//! A small test model exported through `export_fmi2!`: a first-order lag
//! `dy/dt = (k·u − y)/tau`, integrated exactly over each step, with one variable of each kind
//! the layer must handle (fixed and tunable parameters, Integer/Boolean/String, inputs,
//! outputs, a calculated parameter) and switches that make a step discard or panic.

use std::path::Path;
use trrex_fmi2::{
    Causality, DefaultExperiment, FmuModel, ModelInfo, Start, StepOutcome, VarType, Variability,
    Variable,
};

pub const TAU: u32 = 0;
pub const K: u32 = 1;
pub const U: u32 = 2;
pub const Y: u32 = 3;
pub const MODE: u32 = 4;
pub const DISCARD: u32 = 5;
pub const PANIC: u32 = 6;
pub const LABEL: u32 = 7;
pub const STEPS: u32 = 8;
pub const RATE: u32 = 9;
pub const DONE: u32 = 10;

pub static VARIABLES: [Variable; 11] = [
    Variable {
        variability: Variability::Fixed,
        start: Start::Real(0.5),
        unit: Some("s"),
        min: Some(1e-6),
        description: "time constant",
        ..Variable::new("tau", TAU, VarType::Real, Causality::Parameter)
    },
    Variable {
        variability: Variability::Tunable,
        start: Start::Real(2.0),
        description: "gain",
        ..Variable::new("k", K, VarType::Real, Causality::Parameter)
    },
    Variable {
        start: Start::Real(1.0),
        min: Some(-10.0),
        max: Some(10.0),
        ..Variable::new("u", U, VarType::Real, Causality::Input)
    },
    Variable {
        description: "lag output",
        ..Variable::new("y", Y, VarType::Real, Causality::Output)
    },
    Variable {
        variability: Variability::Fixed,
        start: Start::Integer(1),
        min: Some(0.0),
        max: Some(2.0),
        ..Variable::new("mode", MODE, VarType::Integer, Causality::Parameter)
    },
    Variable {
        start: Start::Boolean(false),
        ..Variable::new("discard", DISCARD, VarType::Boolean, Causality::Input)
    },
    Variable {
        start: Start::Boolean(false),
        ..Variable::new("panic", PANIC, VarType::Boolean, Causality::Input)
    },
    Variable {
        variability: Variability::Fixed,
        start: Start::String("none"),
        ..Variable::new("label", LABEL, VarType::String, Causality::Parameter)
    },
    Variable::new("steps", STEPS, VarType::Integer, Causality::Output),
    Variable {
        variability: Variability::Fixed,
        unit: Some("1"),
        ..Variable::new("rate", RATE, VarType::Real, Causality::CalculatedParameter)
    },
    Variable {
        start: Start::Real(1e9),
        ..Variable::new("terminate_after", DONE, VarType::Real, Causality::Input)
    },
];

#[derive(Clone, Debug)]
pub struct Lag {
    tau: f64,
    k: f64,
    u: f64,
    y: f64,
    mode: i32,
    discard: bool,
    panic: bool,
    label: String,
    steps: i32,
    terminate_after: f64,
    /// Model events not yet taken (one: "third step").
    events: Vec<String>,
}

impl FmuModel for Lag {
    const INFO: ModelInfo = ModelInfo {
        model_name: "Lag",
        model_identifier: "lag",
        description: "first-order lag test model",
        version: "1",
        author: "test",
        license: "MIT",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 1.0,
            step_size: 0.1,
            tolerance: None,
        },
    };

    fn variables() -> &'static [Variable] {
        &VARIABLES
    }

    fn instantiate(_resources: Option<&Path>) -> Result<Self, String> {
        Ok(Self {
            tau: 0.5,
            k: 2.0,
            u: 1.0,
            y: 0.0,
            mode: 1,
            discard: false,
            panic: false,
            label: "none".into(),
            steps: 0,
            terminate_after: 1e9,
            events: Vec::new(),
        })
    }

    fn get_real(&self, var: &Variable) -> Result<f64, String> {
        Ok(match var.vr {
            TAU => self.tau,
            K => self.k,
            U => self.u,
            Y => self.y,
            RATE => 1.0 / self.tau,
            DONE => self.terminate_after,
            _ => return Err(format!("no Real {}", var.name)),
        })
    }

    fn set_real(&mut self, var: &Variable, value: f64) -> Result<(), String> {
        match var.vr {
            TAU => self.tau = value,
            // A refusal only the model can make (the value is in range): the layer must
            // undo what a call setting several values wrote before it.
            K if value == 0.0 => return Err("a gain of 0 is refused by the model".into()),
            K => self.k = value,
            U => self.u = value,
            DONE => self.terminate_after = value,
            _ => return Err(format!("no settable Real {}", var.name)),
        }
        Ok(())
    }

    fn get_integer(&self, var: &Variable) -> Result<i32, String> {
        match var.vr {
            MODE => Ok(self.mode),
            STEPS => Ok(self.steps),
            _ => Err(format!("no Integer {}", var.name)),
        }
    }

    fn set_integer(&mut self, _var: &Variable, value: i32) -> Result<(), String> {
        self.mode = value;
        Ok(())
    }

    fn get_boolean(&self, var: &Variable) -> Result<bool, String> {
        Ok(if var.vr == DISCARD {
            self.discard
        } else {
            self.panic
        })
    }

    fn set_boolean(&mut self, var: &Variable, value: bool) -> Result<(), String> {
        if var.vr == DISCARD {
            self.discard = value;
        } else {
            self.panic = value;
        }
        Ok(())
    }

    fn get_string(&self, _var: &Variable) -> Result<String, String> {
        Ok(self.label.clone())
    }

    fn set_string(&mut self, _var: &Variable, value: &str) -> Result<(), String> {
        self.label = value.to_owned();
        Ok(())
    }

    fn exit_initialization(&mut self) -> Result<(), String> {
        if self.label == "reject" {
            return Err("label `reject` is rejected".into());
        }
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> StepOutcome {
        if self.panic {
            panic!("asked to panic");
        }
        if self.discard {
            return StepOutcome::Discard {
                last_successful_time: t,
                message: "asked to discard".into(),
            };
        }
        let target = self.k * self.u;
        self.y = target + (self.y - target) * (-h / self.tau).exp();
        self.steps += 1;
        if self.steps == 3 {
            self.events.push(format!("third step, y = {}", self.y));
        }
        if t + h >= self.terminate_after {
            return StepOutcome::Terminate {
                message: "done".into(),
            };
        }
        StepOutcome::Complete
    }

    fn take_events(&mut self) -> Vec<String> {
        std::mem::take(&mut self.events)
    }

    fn serialize(&self) -> Result<Vec<u8>, String> {
        let mut out = Vec::new();
        for v in [self.tau, self.k, self.u, self.y, self.terminate_after] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&self.mode.to_le_bytes());
        out.extend_from_slice(&self.steps.to_le_bytes());
        out.push(u8::from(self.discard));
        out.push(u8::from(self.panic));
        out.extend_from_slice(self.label.as_bytes());
        Ok(out)
    }

    fn deserialize(b: &[u8], _resources: Option<&Path>) -> Result<Self, String> {
        if b.len() < 50 {
            return Err("too short".into());
        }
        let f = |i: usize| f64::from_le_bytes(b[8 * i..8 * i + 8].try_into().unwrap());
        let n = |i: usize| i32::from_le_bytes(b[i..i + 4].try_into().unwrap());
        Ok(Self {
            tau: f(0),
            k: f(1),
            u: f(2),
            y: f(3),
            terminate_after: f(4),
            mode: n(40),
            steps: n(44),
            discard: b[48] != 0,
            panic: b[49] != 0,
            label: String::from_utf8(b[50..].to_vec()).map_err(|e| e.to_string())?,
            events: Vec::new(),
        })
    }
}

trrex_fmi2::export_fmi2!(crate::common::Lag);
