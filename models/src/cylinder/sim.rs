//! The cylinder simulation driver: formulation + leg actuators + controller + monitors.
//!
//! # How a formulation plugs in
//!
//! A formulation (equations of motion on a state `SVector<f64, N>`) implements
//! [`RoverModel<N>`]. The driver owns everything else:
//!
//! 1. At `t` it asks the leg actuators for the prescribed [`LegMotion`] (γ, γ̇, γ̈ of the four
//!    legs; for the relaxed model these are the commanded hinge rest angles and rates) and calls
//!    [`RoverModel::rhs`] with it — the model never sees commands, controllers or events.
//! 2. It reads the chassis angle, rate and travel back through [`RoverModel::theta_omega_x`] to
//!    evaluate the controller's event functions `g_i = θ − θ_target,i` (located in time by the
//!    integrator on its dense output, never by sampling).
//! 3. After each accepted integration segment it calls [`RoverModel::ground_forces`] and
//!    [`RoverModel::energy`] for the outputs and monitors.
//! 4. The model chooses its integrator through [`RoverModel::stepper`] (Dopri5 for the no-slip
//!    model; fixed-step RK4 with a step chosen from the stiffness for a penalty model).
//! 5. The driver runs that integrator as a [`LookAhead`]: Dopri5 keeps its own steps across the
//!    times `advance_to` is called with and answers them from its dense output; the driver
//!    restarts it only where the system changes — a leg command that changed, the controller
//!    switched on or off, a handled event, an actuator breakpoint or stall deadline (its
//!    limits). An importer's 1 ms communication steps therefore cost about what a free run does.
//!
//! The whole `Simulation` (model, integrator with its dense-output state, actuators, controller,
//! monitors, counters) is `Clone + Serialize + Deserialize`, so a clone is a bit-exact snapshot.

use super::geometry::{Geometry, LegMotion};
use super::monitor::{self, Monitors};
use super::noslip::NoSlip;
use super::relaxed::{self, Relaxed};
use super::{ControllerMode, CylinderConfig, Formulation, Outputs, Parts, SimError, Simulation};
use crate::actuator::LegActuator;
use crate::controller::{Action, Controller};
/// The integrator a formulation runs on (defined with the integrators, re-exported here where
/// the formulations name it).
pub use crate::integrate::Stepper;
use crate::integrate::{
    Counters, Direction, EventFunctions, IntegrationError, LookAhead, OdeSystem, Reach,
};
use crate::terrain::Surface;
use nalgebra::SVector;
use serde::{Deserialize, Serialize};
use std::cell::Cell;

/// A formulation of the cylinder's equations of motion on an `N`-dimensional state.
pub trait RoverModel<const N: usize> {
    /// State for chassis angle `theta` (rad), rate `omega` (rad/s), centre travel `x` (m) and the
    /// legs' current motion (the model puts its bodies consistently with the constraints).
    fn initial_state(&self, theta: f64, omega: f64, x: f64, legs: &LegMotion) -> SVector<f64, N>;
    /// `dy/dt` at `(t, y)` for the legs' prescribed motion at `t`.
    fn rhs(&self, t: f64, y: &SVector<f64, N>, legs: &LegMotion, dy: &mut SVector<f64, N>);
    /// [`RoverModel::rhs`] that also returns the ground forces `(F_N, F_fr)` (N) when the
    /// formulation obtains them on the way (the no-slip model solves for them together with θ̈),
    /// equal bit for bit to [`RoverModel::ground_forces`] at the same point; `None` otherwise.
    fn rhs_with_forces(
        &self,
        t: f64,
        y: &SVector<f64, N>,
        legs: &LegMotion,
        dy: &mut SVector<f64, N>,
    ) -> Option<(f64, f64)> {
        self.rhs(t, y, legs, dy);
        None
    }
    /// Chassis angle θ (rad), rate θ̇ (rad/s) and travel of B along the ground x (m).
    fn theta_omega_x(&self, y: &SVector<f64, N>) -> (f64, f64, f64);
    /// Ground forces `(F_N, F_fr)` (N): normal (positive pushing the rover off the ground) and
    /// tangential friction along +x, at `(t, y)` for the legs' motion.
    fn ground_forces(&self, t: f64, y: &SVector<f64, N>, legs: &LegMotion) -> (f64, f64);
    /// Mechanical energy, kinetic + gravitational potential (J).
    fn energy(&self, y: &SVector<f64, N>, legs: &LegMotion) -> f64;
    /// The leg opening angles actually reached (rad); a rigid model returns the prescribed ones.
    fn leg_angles(&self, _y: &SVector<f64, N>, legs: &LegMotion) -> [f64; 4] {
        legs.gamma
    }
    /// The integrator this formulation wants, started at `(t0, y0)`.
    fn stepper(&self, t0: f64, y0: SVector<f64, N>) -> Stepper<N>;
}

/// The earliest time after `t` (s) the integrator must stop at: an actuator breakpoint (a leg
/// profile switches phase, γ̈ jumps) or the stall deadline (the progress event's reference
/// moves there); `f64::INFINITY` when there is none.
fn next_limit(actuators: &[LegActuator; 4], monitors: &Monitors, t: f64) -> f64 {
    let mut limit = f64::INFINITY;
    for a in actuators {
        if let Some(b) = a.next_breakpoint(t) {
            limit = limit.min(b);
        }
    }
    if let Some(d) = monitors.stall_deadline() {
        if d > t {
            limit = limit.min(d);
        }
    }
    limit
}

/// The legs' motion at `t` from the four actuators.
pub fn leg_motion(actuators: &[LegActuator; 4], t: f64) -> LegMotion {
    let mut m = LegMotion::default();
    for (j, a) in actuators.iter().enumerate() {
        (m.gamma[j], m.gamma_dot[j], m.gamma_ddot[j]) = a.motion(t);
    }
    m
}

/// The ground forces of the last right-hand-side evaluation, at `(t, y)`.
///
/// Dopri5 evaluates its last stage at the new point of every step (FSAL), where the slip event
/// then needs the same forces again; remembering them halves the work of the event check.
#[derive(Clone, Copy)]
struct Forces<const N: usize> {
    t: f64,
    y: SVector<f64, N>,
    f_n: f64,
    f_fr: f64,
}

/// The last forces, shared by the ODE system (writer) and the event functions (reader).
type ForceCache<const N: usize> = Cell<Option<Forces<N>>>;

/// The legs' motion at the last time asked for, shared like [`ForceCache`]: RK4's two midpoint
/// stages share a time, and each step's first stage is at the time of the previous step's event
/// check, so about half of the actuator evaluations repeat one just made.
type LegCache = Cell<Option<(f64, LegMotion)>>;

/// [`leg_motion`] at `t`, from `cache` when it holds that very time.
fn legs_at(actuators: &[LegActuator; 4], cache: &LegCache, t: f64) -> LegMotion {
    match cache.get() {
        Some((tc, legs)) if tc.to_bits() == t.to_bits() => legs,
        _ => {
            let legs = leg_motion(actuators, t);
            cache.set(Some((t, legs)));
            legs
        }
    }
}

/// The model driven by the actuators, as an ODE system.
struct Driven<'a, M, const N: usize> {
    model: &'a M,
    actuators: &'a [LegActuator; 4],
    forces: &'a ForceCache<N>,
    legs: &'a LegCache,
}

impl<const N: usize, M: RoverModel<N>> OdeSystem<N> for Driven<'_, M, N> {
    fn rhs(&mut self, t: f64, y: &SVector<f64, N>, dy: &mut SVector<f64, N>) {
        let legs = legs_at(self.actuators, self.legs, t);
        if let Some((f_n, f_fr)) = self.model.rhs_with_forces(t, y, &legs, dy) {
            self.forces.set(Some(Forces {
                t,
                y: *y,
                f_n,
                f_fr,
            }));
        }
    }
}

/// Controller and monitor events watched during integration.
struct Watch<'a, M, const N: usize> {
    model: &'a M,
    actuators: &'a [LegActuator; 4],
    controller: &'a Controller,
    monitors: &'a Monitors,
    mu_s: f64,
    forces: &'a ForceCache<N>,
    legs: &'a LegCache,
}

impl<const N: usize, M: RoverModel<N>> Watch<'_, M, N> {
    /// `(F_N, F_fr)` at `(t, y)`: from the last right-hand side if it was at this very point.
    fn ground_forces(&self, t: f64, y: &SVector<f64, N>) -> (f64, f64) {
        match self.forces.get() {
            Some(f) if f.t == t && f.y == *y => (f.f_n, f.f_fr),
            _ => {
                let legs = legs_at(self.actuators, self.legs, t);
                self.model.ground_forces(t, y, &legs)
            }
        }
    }

    /// The monitor event values, with the forces only when `need_forces` (0 otherwise: only
    /// the slip event reads them).
    fn monitor_values(&self, t: f64, y: &SVector<f64, N>, need_forces: bool, g: &mut [f64]) {
        let (theta, omega, _) = self.model.theta_omega_x(y);
        let (f_n, f_fr) = if need_forces {
            self.ground_forces(t, y)
        } else {
            (0.0, 0.0)
        };
        let (u, du) = (
            self.controller.progress(theta),
            self.controller.progress(omega),
        );
        self.monitors
            .event_values(u, du, theta, f_n, f_fr, self.mu_s, g);
    }
}

impl<const N: usize, M: RoverModel<N>> EventFunctions<N> for Watch<'_, M, N> {
    fn count(&self) -> usize {
        Controller::EVENTS + monitor::COUNT
    }

    fn eval(&self, t: f64, y: &SVector<f64, N>, g: &mut [f64]) {
        let (theta, _, _) = self.model.theta_omega_x(y);
        self.controller
            .event_values(theta, &mut g[..Controller::EVENTS]);
        self.monitor_values(t, y, true, &mut g[Controller::EVENTS..]);
    }

    fn eval_one(&self, t: f64, y: &SVector<f64, N>, i: usize) -> f64 {
        if i < Controller::EVENTS {
            let mut g = [0.0; Controller::EVENTS];
            let (theta, _, _) = self.model.theta_omega_x(y);
            self.controller.event_values(theta, &mut g);
            g[i]
        } else {
            let mut g = [0.0; monitor::COUNT];
            self.monitor_values(t, y, i == monitor::SLIP_EVENT, &mut g);
            g[i - Controller::EVENTS]
        }
    }

    fn direction(&self, i: usize) -> Direction {
        if i < Controller::EVENTS {
            self.controller.event_direction(i)
        } else {
            Monitors::event_direction(i - Controller::EVENTS)
        }
    }
}

/// One formulation with everything that drives it (generic over the state size).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound(
    serialize = "M: Serialize",
    deserialize = "M: serde::de::DeserializeOwned"
))]
pub struct Runner<M, const N: usize> {
    model: M,
    /// The integrator, stepping across communication points (its public point is the
    /// simulation's current time and state).
    integrator: LookAhead<N>,
    actuators: [LegActuator; 4],
    controller: Controller,
    monitors: Monitors,
    mode: ControllerMode,
    surface: Surface,
    commands: [f64; 4],
    actuate: bool,
    events: u64,
}

impl<const N: usize, M: RoverModel<N>> Runner<M, N> {
    /// A runner for `model` from the configuration's initial state.
    pub fn new(model: M, cfg: &CylinderConfig, geom: &Geometry) -> Self {
        let actuators = std::array::from_fn(|_| LegActuator::new(cfg.actuator, cfg.t0, 0.0));
        let legs = leg_motion(&actuators, cfg.t0);
        let y0 = model.initial_state(cfg.theta0, cfg.omega0, cfg.x0, &legs);
        let integrator = LookAhead::new(model.stepper(cfg.t0, y0));
        Self {
            model,
            integrator,
            actuators,
            controller: Controller::new(cfg.controller, geom.sigma),
            monitors: Monitors::new(cfg.monitor, geom),
            mode: cfg.controller_mode,
            surface: cfg.surface,
            commands: [0.0; 4],
            actuate: false,
            events: 0,
        }
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.integrator.state().0
    }

    /// The formulation.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The controller.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The monitors.
    pub fn monitors(&self) -> &Monitors {
        &self.monitors
    }

    fn theta_omega_x(&self) -> (f64, f64, f64) {
        self.model.theta_omega_x(self.integrator.state().1)
    }

    /// Sets leg j's command (used directly in `Inputs` mode; stored otherwise).
    pub fn set_leg_command(&mut self, j: usize, cmd: f64) {
        self.commands[j] = cmd;
        if self.mode == ControllerMode::Inputs {
            self.command_leg(j, cmd);
        }
    }

    fn command_leg(&mut self, j: usize, cmd: f64) {
        let t = self.time();
        let before = self.actuators[j].command();
        if cmd == before {
            return; // an unchanged input keeps the integrator's step and FSAL state
        }
        self.actuators[j].set_command(t, cmd);
        if cmd > before {
            let (theta, _, _) = self.theta_omega_x();
            self.monitors.on_leg_opened(j, t, theta);
        }
        self.integrator.restart();
        self.check_slip_now();
    }

    /// Starts or stops the built-in controller (ignored in `Inputs` mode).
    pub fn set_actuate(&mut self, on: bool) {
        if on == self.actuate || self.mode == ControllerMode::Inputs {
            self.actuate = on;
            return;
        }
        self.actuate = on;
        let t = self.time();
        let (theta, omega, _) = self.theta_omega_x();
        let open = if on {
            self.controller.start(theta, omega)
        } else {
            self.controller.stop();
            [false; 4]
        };
        self.monitors
            .watch_progress(on, self.controller.progress(theta), t);
        for (j, o) in open.iter().enumerate() {
            self.command_leg(j, if *o { 1.0 } else { 0.0 });
        }
    }

    /// Latches slip if the no-slip condition fails right now: the leg accelerations (and so the
    /// contact forces) jump when a profile switches, which no event function can see coming.
    fn check_slip_now(&mut self) {
        let (t, y) = self.integrator.state();
        let legs = leg_motion(&self.actuators, t);
        let (f_n, f_fr) = self.model.ground_forces(t, y, &legs);
        if Monitors::slip_ratio(f_n, f_fr, self.surface.mu_s) >= 1.0 {
            self.monitors.slip.raise(t);
        }
    }

    fn apply(&mut self, actions: Vec<Action>) {
        for a in actions {
            match a {
                Action::Open(j) => self.command_leg(j, 1.0),
                Action::Close(j) => self.command_leg(j, 0.0),
            }
        }
    }

    /// Brings the simulation to `t_end` exactly, handling events, actuator breakpoints and stall
    /// deadlines; the integrator keeps its own steps across `t_end` (see [`LookAhead`]).
    pub fn advance_to(&mut self, t_end: f64) -> Result<(), IntegrationError> {
        loop {
            let reach = if let Some(r) = self.integrator.answer(t_end)? {
                r // at t_end already, or inside the integrator's last step: nothing to build
            } else {
                let (forces, legs) = (Cell::new(None), Cell::new(None));
                let mut sys = Driven {
                    model: &self.model,
                    actuators: &self.actuators,
                    forces: &forces,
                    legs: &legs,
                };
                let watch = Watch {
                    model: &self.model,
                    actuators: &self.actuators,
                    controller: &self.controller,
                    monitors: &self.monitors,
                    mu_s: self.surface.mu_s,
                    forces: &forces,
                    legs: &legs,
                };
                let (actuators, monitors) = (&self.actuators, &self.monitors);
                self.integrator.advance(&mut sys, &watch, t_end, |t| {
                    next_limit(actuators, monitors, t)
                })?
            };
            match reach {
                Reach::Target => break,
                Reach::Limit => {
                    // a leg profile switched phase (γ̈ jumps) or a stall deadline came
                    self.monitors.check_stall(self.time());
                    self.integrator.restart();
                    self.check_slip_now();
                }
                Reach::Event { index, t } => {
                    self.events += 1;
                    self.on_event(index, t);
                    self.integrator.restart();
                    self.check_slip_now();
                }
            }
        }
        self.monitors.check_stall(self.time());
        Ok(())
    }

    /// Integrate each call exactly to its end (false) instead of across it (true, the default).
    pub fn set_look_ahead(&mut self, on: bool) {
        self.integrator.set_enabled(on);
    }

    /// How far the integrator is ahead of the current time (s): 0 when it is there.
    pub fn ahead(&self) -> f64 {
        self.integrator.ahead()
    }

    fn on_event(&mut self, index: usize, t: f64) {
        let (theta, omega, _) = self.theta_omega_x();
        if index < Controller::EVENTS {
            let mut actions = self.controller.on_event(index, theta, omega);
            actions.extend(self.controller.catch_up(theta, omega));
            self.apply(actions);
        } else {
            let legs = leg_motion(&self.actuators, t);
            let gamma = self.model.leg_angles(self.integrator.state().1, &legs);
            let u = self.controller.progress(theta);
            self.monitors
                .on_event(index - Controller::EVENTS, t, theta, omega, u, &gamma);
        }
    }

    /// Outputs at the current time.
    pub fn outputs(&self) -> Outputs {
        let mut o = Outputs::default();
        self.fill_outputs(Parts::ALL, &mut o);
        o
    }

    /// Writes the `parts` of the outputs at the current time into `o` (the latched monitor
    /// flags and times always).
    pub fn fill_outputs(&self, parts: Parts, o: &mut Outputs) {
        let (t, y) = self.integrator.state();
        if parts.contains(Parts::MOTION) {
            (o.theta, o.omega, o.x) = self.model.theta_omega_x(y);
        }
        let m = &self.monitors;
        if parts.intersects(Parts::LEGS | Parts::FORCES | Parts::ENERGY) {
            let legs = leg_motion(&self.actuators, t);
            if parts.contains(Parts::LEGS) {
                o.gamma = self.model.leg_angles(y, &legs);
                o.gamma_dot = legs.gamma_dot;
            }
            if parts.contains(Parts::FORCES) {
                (o.f_n, o.f_fr) = self.model.ground_forces(t, y, &legs);
                o.slip_ratio = Monitors::slip_ratio(o.f_n, o.f_fr, self.surface.mu_s);
                o.slipping = o.slip_ratio >= 1.0 || m.slip.on();
            }
            if parts.contains(Parts::ENERGY) {
                o.energy = self.model.energy(y, &legs);
            }
        }
        o.interference = m.interference.on();
        o.stalled = m.stall.on();
        o.slip_time = m.slip.first;
        o.interference_time = m.interference.first;
        o.stall_time = m.stall.first;
    }

    /// Work counters (rhs evaluations, steps, events).
    pub fn counters(&self) -> Counters {
        let mut c = self.integrator.counters();
        c.events = self.events;
        c
    }
}

/// The formulation-specific runner inside a [`Simulation`].
#[derive(Clone, Debug, Serialize, Deserialize)]
pub enum Engine {
    /// One-DOF no-slip model on Dopri5.
    NoSlip(Box<Runner<NoSlip, 2>>),
    /// 15-DOF constraint-relaxation model.
    Relaxed(Box<Runner<Relaxed, { relaxed::STATES }>>),
}

/// Runs `$body` with `$r` bound to the runner, whatever the formulation.
macro_rules! with_runner {
    ($engine:expr, $r:ident => $body:expr) => {
        match $engine {
            Engine::NoSlip($r) => $body,
            Engine::Relaxed($r) => $body,
        }
    };
}

impl Simulation {
    /// A simulation of `config` at its initial state (actuation off).
    pub fn new(mut config: CylinderConfig) -> Result<Self, SimError> {
        config.validate()?;
        config.controller.dynamic = config.controller_mode == ControllerMode::DynamicRanges;
        let geom = Geometry::new(&config.rover, config.hand);
        let engine = match config.formulation {
            Formulation::NoSlip => {
                let mut model = NoSlip::new(geom, config.surface);
                model.x_offset = config.x0 - geom.rw * config.theta0;
                Engine::NoSlip(Box::new(Runner::new(model, &config, &geom)))
            }
            Formulation::Relaxed => {
                let model = Relaxed::new(geom, config.surface, config.relaxed)
                    .map_err(|e| SimError::Relaxed(e.to_string()))?;
                Engine::Relaxed(Box::new(Runner::new(model, &config, &geom)))
            }
        };
        Ok(Self { config, engine })
    }

    /// The configuration this simulation runs.
    pub fn config(&self) -> &CylinderConfig {
        &self.config
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        with_runner!(&self.engine, r => r.time())
    }

    /// Integrates exactly to `t` (s), locating controller and monitor events inside. `t` must be
    /// finite and not before the current time; on an integration failure the error is returned.
    pub fn advance_to(&mut self, t: f64) -> Result<(), SimError> {
        with_runner!(&mut self.engine, r => {
            if !(t.is_finite() && t >= r.time()) {
                return Err(SimError::Input {
                    what: "advance_to".into(),
                    reason: "time must be finite and not before the current time",
                    value: t,
                });
            }
            r.advance_to(t)?
        });
        Ok(())
    }

    /// Commands leg `j` (0-based, 0..4) to `cmd` (0 closed … 1 fully open; finite values are
    /// clamped to [0, 1]). Acts in `ControllerMode::Inputs`; stored otherwise.
    pub fn set_leg_command(&mut self, j: usize, cmd: f64) -> Result<(), SimError> {
        if j >= 4 {
            return Err(SimError::Input {
                what: "leg index".into(),
                reason: "must be 0..=3",
                value: j as f64,
            });
        }
        if !cmd.is_finite() {
            return Err(SimError::Input {
                what: format!("leg[{}].cmd", j + 1),
                reason: "must be finite",
                value: cmd,
            });
        }
        with_runner!(&mut self.engine, r => r.set_leg_command(j, cmd.clamp(0.0, 1.0)));
        Ok(())
    }

    /// Starts (true) or stops (false) the built-in controller; stopping closes all legs.
    pub fn set_actuate(&mut self, on: bool) {
        with_runner!(&mut self.engine, r => r.set_actuate(on));
    }

    /// Outputs at the current time.
    pub fn outputs(&self) -> Outputs {
        with_runner!(&self.engine, r => r.outputs())
    }

    /// Writes only the `parts` of the current outputs into `o`, plus the latched monitor flags
    /// and times (an importer reading θ alone should not pay for forces and energy); the other
    /// fields of `o` are left as they are.
    pub fn fill_outputs(&self, parts: Parts, o: &mut Outputs) {
        with_runner!(&self.engine, r => r.fill_outputs(parts, o));
    }

    /// Whether the integrator steps across the times `advance_to` is called with (true, the
    /// default: answers come from its dense output, within its tolerance of a step ending
    /// there) or lands on each with a shortened step (false: more work at short communication
    /// steps). Switching restarts the integrator at the current point.
    pub fn set_look_ahead(&mut self, on: bool) {
        with_runner!(&mut self.engine, r => r.set_look_ahead(on));
    }

    /// How far the integrator is ahead of the current time (s): 0 when it is there (after a
    /// change of the system, or with the look-ahead off); part of every snapshot.
    pub fn ahead(&self) -> f64 {
        with_runner!(&self.engine, r => r.ahead())
    }

    /// Work counters (rhs evaluations, accepted/rejected steps, events).
    pub fn counters(&self) -> Counters {
        with_runner!(&self.engine, r => r.counters())
    }

    /// The controller (its current open/close angles), for diagnostics.
    pub fn controller(&self) -> &Controller {
        with_runner!(&self.engine, r => r.controller())
    }
}
