//! The roving simulation: the [`Multibody`] of [`super::build`] with the sampled controller
//! (suspension, steering, wheel speeds, hip actuators), integrated by fixed-step RK4; commands,
//! outputs, and a serde snapshot that continues bit for bit.
//!
//! # Sampling
//!
//! The controller runs at every integration step boundary `t_k = k h`: it evaluates the model
//! at `(t_k, y_k)` (the sensed wheel loads, the hip spring torques), sets the actuators' targets
//! and holds them over the step. A call to [`Roving::advance`] ending between two boundaries
//! stops there and the next call continues to the boundary, so the samples do not depend on
//! the communication step (the RK steps do, at the partial steps).

use super::build::{self, Indices, Role, WHEELS, WHEEL_LAYOUT};
use super::hip::SeriesElasticJoint;
use super::motor::WheelMotor;
use super::params::RovingConfig;
use crate::integrate::dynamic::{DynSystem, Rk4Dyn};
use crate::multibody::elements::{JointActuator, WheelContact};
use crate::multibody::pose::{from_roll_pitch_yaw, roll_pitch_yaw_of};
use crate::multibody::system::Multibody;
use crate::params::ParamError;
use serde::{Deserialize, Serialize};

/// What the rover is told to do (the FMU's roving inputs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Commands {
    /// Forward speed of the wheels' rims (m/s), along the crab direction.
    pub drive_speed: f64,
    /// Crab angle of every adapter (rad, + toward the left).
    pub crab_angle: f64,
    /// Hip yaw (rad, + turns left when driving forward).
    pub hip_yaw: f64,
    /// Hip pitch (rad, + raises half 2's far end).
    pub hip_pitch: f64,
    /// Load-equalising suspension on.
    pub suspension: bool,
}

/// The controller's state (held between samples; part of the snapshot).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
struct Control {
    /// Index of the next sample.
    next: u64,
    leg_target: [f64; WHEELS],
    steer_target: [f64; WHEELS],
    wheel_rate: [f64; WHEELS],
    /// Wheel servo reference angles at the last sample (rad).
    wheel_ref: [f64; WHEELS],
    /// Hip actuator angle at the last sample, rate (yaw, pitch), and that sample's time (also
    /// the wheel servos').
    hip_rest: [f64; 2],
    hip_rate: [f64; 2],
    hip_t0: f64,
}

/// The outputs at the present state (SI, world frame z up).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RovingOutputs {
    /// Model time (s).
    pub time: f64,
    /// Centre of mass of the whole rover (m).
    pub position: [f64; 3],
    /// Its velocity (m/s).
    pub velocity: [f64; 3],
    /// Orientation of half 1 (w, x, y, z).
    pub quaternion: [f64; 4],
    /// Roll, pitch, yaw of half 1 (rad, REP-103).
    pub euler: [f64; 3],
    /// Angular velocity of half 1, its own axes (rad/s).
    pub omega: [f64; 3],
    /// Normal load of each wheel (N).
    pub wheel_load: [f64; WHEELS],
    /// Leg angle of each wheeled leg (rad, + lowers the wheel).
    pub leg_angle: [f64; WHEELS],
    /// Adapter (steering) angle of each wheel (rad).
    pub steer_angle: [f64; WHEELS],
    /// Spin rate of each wheel (rad/s, + rolls forward).
    pub wheel_rate: [f64; WHEELS],
    /// Hip yaw and pitch (rad).
    pub hip: [f64; 2],
    /// Centres of the halves (m).
    pub half: [[f64; 3]; 2],
    /// Kinetic + gravitational + stored elastic energy (J).
    pub energy: f64,
    /// Work put in by the actuators (J) and energy dissipated (J) since the start.
    pub work_in: f64,
    /// Dissipated (J).
    pub dissipated: f64,
    /// Horizontal path length of the centre of mass (m).
    pub distance: f64,
    /// Linear momentum (kg m/s) and angular momentum about the world origin (kg m²/s).
    pub momentum: [f64; 3],
    /// Angular momentum about the world origin (kg m²/s).
    pub angular_momentum: [f64; 3],
}

impl RovingOutputs {
    /// Horizontal speed (m/s).
    pub fn speed(&self) -> f64 {
        self.velocity[0].hypot(self.velocity[1])
    }
    /// Direction of horizontal travel from +x toward +y (rad); the yaw when (nearly) still.
    pub fn heading(&self) -> f64 {
        if self.speed() > 1e-3 {
            self.velocity[1].atan2(self.velocity[0])
        } else {
            self.euler[2]
        }
    }
}

/// The ODE: the multibody plus the path length of the centre of mass.
#[derive(Clone)]
struct System {
    mb: Multibody,
    mass: f64,
}

impl DynSystem for System {
    fn len(&self) -> usize {
        self.mb.state_len() + 1
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let n = self.mb.state_len();
        self.mb.rhs(t, &y[..n], &mut dy[..n]);
        let (p, _) = self.mb.tree.momentum(&self.mb.ws);
        dy[n] = p.x.hypot(p.y) / self.mass;
    }
    fn project(&self, y: &mut [f64]) {
        let n = self.mb.state_len();
        self.mb.project(&mut y[..n]);
    }
}

/// A roving TRREx (see the module docs of [`super`]).
#[derive(Clone, Serialize, Deserialize)]
#[serde(into = "Snapshot", try_from = "Snapshot")]
pub struct Roving {
    config: RovingConfig,
    commands: Commands,
    control: Control,
    rk: Rk4Dyn,
    sys: System,
    idx: Indices,
}

/// What a serialized [`Roving`] holds (the multibody is rebuilt from the configuration).
#[derive(Serialize, Deserialize)]
struct Snapshot {
    config: RovingConfig,
    commands: Commands,
    control: Control,
    rk: Rk4Dyn,
}

impl From<Roving> for Snapshot {
    fn from(r: Roving) -> Self {
        Snapshot {
            config: r.config,
            commands: r.commands,
            control: r.control,
            rk: r.rk,
        }
    }
}

impl TryFrom<Snapshot> for Roving {
    type Error = String;
    fn try_from(s: Snapshot) -> Result<Self, String> {
        let (mb, idx) = build::build(
            &s.config,
            s.config
                .ground
                .build(build::material(&s.config))
                .map_err(|e| e.to_string())?,
        )
        .map_err(|e| e.to_string())?;
        let mass = s.config.mass();
        if s.rk.state().1.len() != mb.state_len() + 1 {
            return Err("roving snapshot: state length does not match the rover".into());
        }
        let mut r = Roving {
            config: s.config,
            commands: s.commands,
            control: s.control,
            rk: s.rk,
            sys: System { mb, mass },
            idx,
        };
        r.apply_control();
        Ok(r)
    }
}

impl std::fmt::Debug for Roving {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Roving")
            .field("time", &self.time())
            .field("commands", &self.commands)
            .finish_non_exhaustive()
    }
}

impl Roving {
    /// The rover of `cfg` standing at `(x, y)` heading `yaw` (rad), its body tilted to the
    /// ground there, every joint at zero, lowered until its lowest wheel touches, at rest.
    pub fn new(cfg: RovingConfig, x: f64, y: f64, yaw: f64) -> Result<Self, ParamError> {
        let terrain = cfg.ground.build(build::material(&cfg))?;
        let (mut mb, idx) = build::build(&cfg, terrain.clone())?;
        let mut q = mb.tree.zero_q();
        let (hx, hy) = terrain.gradient(x, y);
        let (c, s) = (yaw.cos(), yaw.sin());
        let pitch = -(hx * c + hy * s).atan();
        let roll = (-hx * s + hy * c).atan();
        let r = from_roll_pitch_yaw(roll, pitch, yaw);
        q[3..7].copy_from_slice(&[r.w, r.i, r.j, r.k]);
        (q[0], q[1]) = (x, y);
        let g = &cfg.set.geometry;
        q[2] = terrain.height(x, y) + g.leg_length + cfg.set.wheel.radius - g.side_z.min(g.end_z);
        let v = vec![0.0; mb.tree.nv()];
        for _ in 0..3 {
            let y0 = mb.state(&q, &v);
            mb.evaluate(0.0, &y0);
            let mut gap = f64::INFINITY;
            for &e in &idx.contact {
                let w: &WheelContact = mb.element(e).expect("wheel contact");
                let centre = mb.tree.point_position(&mb.ws, w.body, &w.centre);
                gap = gap.min(terrain.distance(&centre.into()).0 - w.radius);
            }
            q[2] -= gap;
        }
        let mut y0 = mb.state(&q, &v);
        y0.push(0.0);
        let h = cfg.set.integration.step;
        let mass = cfg.mass();
        let mut r = Self {
            config: cfg,
            commands: Commands::default(),
            control: Control::default(),
            rk: Rk4Dyn::new(h, 0.0, y0),
            sys: System { mb, mass },
            idx,
        };
        r.sample();
        Ok(r)
    }

    /// The configuration.
    pub fn config(&self) -> &RovingConfig {
        &self.config
    }

    /// Model time (s).
    pub fn time(&self) -> f64 {
        self.rk.state().0
    }

    /// The commands in force.
    pub fn commands(&self) -> Commands {
        self.commands
    }

    /// Sets the commands; they act from the next sample on.
    pub fn set_commands(&mut self, c: Commands) {
        self.commands = c;
    }

    /// The multibody (for tests and reports).
    pub fn multibody(&self) -> &Multibody {
        &self.sys.mb
    }

    /// Right-hand-side evaluations so far.
    pub fn rhs_evaluations(&self) -> u64 {
        self.rk.counters().rhs_evals
    }

    /// Total weight (N).
    pub fn weight(&self) -> f64 {
        self.config.mass() * self.config.env.g
    }

    /// Integrates to `t_end` (s), sampling the controller at every step boundary.
    pub fn advance(&mut self, t_end: f64) -> Result<(), String> {
        let h = self.config.set.integration.step;
        while self.time() < t_end {
            let boundary = self.control.next as f64 * h;
            let target = boundary.min(t_end);
            self.rk
                .advance(&mut self.sys, target)
                .map_err(|e| e.to_string())?;
            if let Some(k) = self.rk.state().1.iter().position(|v| !v.is_finite()) {
                return Err(format!("roving state {k} is not finite at t = {target} s"));
            }
            if target == boundary {
                self.sample();
            }
        }
        Ok(())
    }

    /// The controller at the present state (a step boundary): reads the loads, sets targets.
    fn sample(&mut self) {
        let (t, y) = self.rk.state();
        let y = y.to_vec();
        let n = self.sys.mb.state_len();
        self.sys.mb.evaluate(t, &y[..n]);
        let set = &self.config.set;
        let h = set.integration.step;
        let loads = self.loads();
        // Suspension: shed load from a wheel that carries more than the mean.
        let leg_step = set.leg.max_rate * h;
        if self.commands.suspension {
            let mean = loads.iter().sum::<f64>() / WHEELS as f64;
            for (k, target) in self.control.leg_target.iter_mut().enumerate() {
                let d = (-set.suspension.gain * (loads[k] - mean) * h).clamp(-leg_step, leg_step);
                *target = (*target + d).clamp(-set.leg.travel, set.leg.travel);
            }
        } else {
            for target in &mut self.control.leg_target {
                *target -= target.clamp(-leg_step, leg_step);
            }
        }
        // Steering: crab on every adapter, plus the end wheels' turn with the hip.
        let c = self.commands;
        let hip_yaw_cmd = c.hip_yaw.clamp(-set.hip.range, set.hip.range);
        let (turn, ratio) = self.turn_geometry(hip_yaw_cmd);
        let steer_step = set.leg.steer_max_rate * h;
        for k in 0..WHEELS {
            let want = c.crab_angle + turn[k];
            let now = self.control.steer_target[k];
            self.control.steer_target[k] = now + (want - now).clamp(-steer_step, steer_step);
            let w = c.drive_speed * ratio[k] / set.wheel.radius;
            // The servo's reference carries on from where it was, within the angle error the
            // torque limit can hold (no wind-up while a wheel slips or stalls).
            let m: &WheelMotor = self.sys.mb.element(self.idx.motor[k]).expect("motor");
            let theta = y[m.q];
            let e_max = set.wheel.max_torque / set.wheel.angle_gain;
            self.control.wheel_ref[k] = m.reference_at(t).clamp(theta - e_max, theta + e_max);
            self.control.wheel_rate[k] = w.clamp(-set.wheel.max_speed, set.wheel.max_speed);
        }
        // Hip: the actuators move toward the commands, rate- and torque-limited.
        let cmd = [
            hip_yaw_cmd,
            c.hip_pitch.clamp(-set.hip.range, set.hip.range),
        ];
        for (a, &e) in self.idx.hip_joint.iter().enumerate() {
            let j: &SeriesElasticJoint = self.sys.mb.element(e).expect("hip element");
            let theta_a = j.actuator_angle(t);
            let theta = y[j.q];
            let held = j.stiffness * (theta - theta_a);
            let mut rate = ((cmd[a] - theta_a) / h).clamp(-set.hip.max_rate, set.hip.max_rate);
            // At the torque limit the actuator cannot pull the spring further.
            if held.abs() >= set.hip.max_torque && rate * (theta_a - theta) > 0.0 {
                rate = 0.0;
            }
            self.control.hip_rest[a] = theta_a;
            self.control.hip_rate[a] = rate;
        }
        self.control.hip_t0 = t;
        self.control.next += 1;
        self.apply_control();
    }

    /// The steering angle of each wheel for a hip yaw `gamma` (the end wheels' axles through
    /// the turn centre of the two side axles) and each wheel's rim speed over the hip point's.
    fn turn_geometry(&self, gamma: f64) -> ([f64; WHEELS], [f64; WHEELS]) {
        let g = &self.config.set.geometry;
        let t = (0.5 * gamma).tan();
        let a = g.hip_offset + g.side_x;
        let (mut steer, mut ratio) = ([0.0; WHEELS], [1.0; WHEELS]);
        // In each half's frame about the hip, the centre is at (±a, a/t): scaled by t,
        // (±a t, a) — finite at t = 0.
        let hip_to_centre = (a * a * t * t + a * a).sqrt();
        for (k, &(h, role)) in WHEEL_LAYOUT.iter().enumerate() {
            let at = self.idx.adapter_at[k];
            let outward = build::outward(h, role) * (g.leg_length * g.splay.sin());
            let p = at + outward; // wheel footprint about the half's centre (m)
                                  // Distance from the hip along the half's axis toward its far end.
            let along = g.hip_offset + p.x.abs();
            let lateral = p.y;
            let dx = along - a;
            if role == Role::End {
                // The axle through the centre: tan δ = (x − a) t / a, toward the turn for
                // half 1's nose and away from it for half 2's tail.
                let d = (dx * t / a).atan();
                steer[k] = if h == 0 { d } else { -d };
            }
            let scaled = ((dx * t).powi(2) + (a - lateral * t).powi(2)).sqrt();
            ratio[k] = scaled / hip_to_centre;
        }
        (steer, ratio)
    }

    /// Pushes the controller state into the elements.
    fn apply_control(&mut self) {
        let c = self.control;
        let idx = self.idx.clone();
        let mb = &mut self.sys.mb;
        for k in 0..WHEELS {
            let a: &mut JointActuator = mb.element_mut(idx.leg_actuator[k]).expect("leg");
            a.target = c.leg_target[k];
            let a: &mut JointActuator = mb.element_mut(idx.steer_actuator[k]).expect("steer");
            a.target = c.steer_target[k];
            let m: &mut WheelMotor = mb.element_mut(idx.motor[k]).expect("motor");
            m.reference = c.wheel_ref[k];
            m.rate = c.wheel_rate[k];
            m.t0 = c.hip_t0;
        }
        for a in 0..2 {
            let j: &mut SeriesElasticJoint = mb.element_mut(idx.hip_joint[a]).expect("hip");
            j.rest = c.hip_rest[a];
            j.rate = c.hip_rate[a];
            j.t0 = c.hip_t0;
        }
    }

    fn loads(&self) -> [f64; WHEELS] {
        std::array::from_fn(|k| {
            self.sys
                .mb
                .element::<WheelContact>(self.idx.contact[k])
                .expect("wheel contact")
                .load
        })
    }

    /// The outputs at the present state (evaluates the model there).
    pub fn outputs(&mut self) -> RovingOutputs {
        let (t, y) = self.rk.state();
        let y = y.to_vec();
        let n = self.sys.mb.state_len();
        let (kin, pot, stored) = self.sys.mb.energies(t, &y[..n]);
        let mb = &self.sys.mb;
        let tree = &mb.tree;
        let ws = &mb.ws;
        let com = tree.centre_of_mass(ws);
        let (p, l) = tree.momentum(ws);
        let mass = self.sys.mass;
        let (rot, _) = tree.body_pose(ws, self.idx.half1);
        let q = &y[3..7];
        let w = crate::multibody::spatial::ang(&ws.vel[self.idx.half1]);
        let qv = |b: usize| y[tree.q_index(b)];
        let vv = |b: usize| y[tree.nq() + tree.v_index(b)];
        let half = [0, 1].map(|h| {
            let body = if h == 0 {
                self.idx.half1
            } else {
                self.idx.half2
            };
            let c = tree.point_position(ws, body, &self.idx.centre[h]);
            [c.x, c.y, c.z]
        });
        let (roll, pitch, yaw) = roll_pitch_yaw_of(&rot);
        RovingOutputs {
            time: t,
            position: [com.x, com.y, com.z],
            velocity: [p.x / mass, p.y / mass, p.z / mass],
            quaternion: [q[0], q[1], q[2], q[3]],
            euler: [roll, pitch, yaw],
            omega: [w.x, w.y, w.z],
            wheel_load: self.loads(),
            leg_angle: std::array::from_fn(|k| qv(self.idx.leg[k])),
            steer_angle: std::array::from_fn(|k| qv(self.idx.adapter[k])),
            wheel_rate: std::array::from_fn(|k| vv(self.idx.wheel[k])),
            hip: [qv(self.idx.hip), qv(self.idx.half2)],
            half,
            energy: kin + pot + stored,
            work_in: y[n - 2],
            dissipated: y[n - 1],
            distance: y[n],
            momentum: [p.x, p.y, p.z],
            angular_momentum: [l.x, l.y, l.z],
        }
    }
}
