//! The 3-D tracked vehicle: one rigid body on a terrain with distributed track-ground contact
//! along each track, driven by two sprockets (the model behind `tracked.fmu`).
//!
//! # Model
//! - Body: a free rigid body ([`crate::multibody::FreeBody`], 13 states) of the vehicle's mass
//!   and principal inertias; frames as in [`super::track`] (x forward, y left, z up, origin at
//!   the centre of mass); gravity (0, 0, −g).
//! - Sprockets: one speed state ω per track (rad/s, positive drives forward). With
//!   `speed_control` the motor is a speed servo, ω̇ = (ω_cmd − ω)/τ_s (τ_s = 50 ms), and the
//!   sprocket torque is what that takes: T = J_s ω̇ + T_load + T_int. Otherwise the input is the
//!   torque and J_s ω̇ = T − T_load − T_int. J_s is the sprocket plus the track's mass at the
//!   sprocket radius; T_load = r Σ F_k·t_k is the ground's pull on the track along the envelope
//!   (the traction the track transmits); T_int = ½ c_n m g r tanh(ω/0.05 rad/s) is the internal
//!   resistance of one track (paper eq. 4, c_n = 0.03).
//! - Contact: [`NODES`] nodes per track along its ground-facing envelope ([`super::track`]).
//!   At a node p with the terrain's signed distance d(p) < 0 and outward normal n, the ground
//!   pushes with N = max(0, k_s Δs (−d) + c_s Δs ḋ⁻) (k_s, c_s the contact stiffness and
//!   damping per metre of track: `[contact]` values over 2 L), so the ground pressure follows
//!   the load distribution (assumption 5). Tangentially each node carries the shear
//!   displacement j (2 states: along the track, across it) of the track element passing it,
//!   the slip the element has accumulated since it met the ground (assumption 1):
//!   ∂j/∂t + (ds/dt) ∂j/∂s = v_slip with ds/dt = −r ω, upwind differences between nodes and
//!   j = 0 for an element arriving from the free run; off the ground j relaxes within 20 ms.
//!   The shear force follows Janosi-Hanamoto, F = −φ N (1 − e^{−|j|/K}) ĵ, plus a small viscous
//!   part −φ N β v_slip (β = 3 s/m, damping the stick vibration), the sum capped at φ N. In
//!   steady driving at slip s this gives j = s ξ along the contact (ξ from its front), the
//!   classical result. Rolling resistance f N opposes the node's motion along the track.
//!   φ and f are the terrain material's `mu_s` and `crr`.
//! - Integrated with fixed-step RK4 (2 ms default: the stiffest modes, bounce at about 70 rad/s
//!   and the shear damping at about 30 1/s, stay far inside its stability limit).

use nalgebra::{SVector, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::integrate::{FixedStep, IntegrationError, NoEvents, OdeSystem};
use crate::multibody::{BodyState, FreeBody, Pose, Wrench};
use crate::terrain::blocks::{Block, Blocks};
use crate::terrain::heightfield::HeightField;
use crate::terrain::profile::Profile;
use crate::terrain::{Material, PlaneTerrain, Terrain};
use crate::tracked::track::{Envelope, NODES};
use crate::tracked::vehicle::VehicleFile;

/// States: body 13, sprocket speeds 2, shear displacements 2 per node per track.
pub const STATES: usize = 13 + 2 + 4 * NODES;
/// Index of the left sprocket speed; the right one follows.
const OMEGA: usize = 13;
/// Index of the first shear displacement (left track, node 0, along; then across).
const SHEAR: usize = 15;

/// Speed-servo time constant τ_s, s.
pub const SERVO_TIME: f64 = 0.05;
/// Viscous shear coefficient β, s/m.
pub const SHEAR_DAMPING: f64 = 3.0;
/// Relaxation time of the shear displacement of a node off the ground, s.
pub const FREE_RELAXATION: f64 = 0.02;
/// Speed scale of the internal resistance's sign, rad/s.
pub const INTERNAL_SPEED: f64 = 0.05;
/// Speed scale of the rolling resistance's sign, m/s.
pub const ROLLING_SPEED: f64 = 0.01;

/// The ground the vehicle drives on: one of the multibody terrains.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Ground {
    /// Flat or a uniform slope.
    Plane(PlaneTerrain),
    /// A filleted longitudinal profile (climb, descent, gully).
    Profile(Profile),
    /// A step (a block with filleted edges) on flat ground.
    Step(Blocks<PlaneTerrain>),
    /// A measured or generated height field.
    Field(HeightField),
}

impl Ground {
    /// Signed distance of `p` (m) and the outward normal, for a ball of radius `radius` (m).
    /// Blocks and planes give their exact distance. On profiles and height fields the
    /// terrain's first-order distance `(p_z − h) n_z` is exact only near a gently curved
    /// surface: next to a steep wall (a gully's) it can read a ball a few centimetres above the
    /// edge as deep inside. Where the surface below `p` is steeper than 37° the distance is
    /// instead the nearest of 17 surface points sampled along the steepest direction within
    /// ±2 radii, the normal from that point to `p`.
    fn distance(&self, p: &Vector3<f64>, radius: f64) -> (f64, Vector3<f64>) {
        let t = self.terrain();
        let (d, n) = t.distance(&nalgebra::Point3::from(*p));
        if matches!(self, Ground::Plane(_) | Ground::Step(_)) || n.z > 0.8 {
            return (d, n);
        }
        let dir = Vector3::new(n.x, n.y, 0.0).normalize();
        let inside = p.z < t.height(p.x, p.y);
        let mut best = (f64::INFINITY, n);
        for k in 0..=16 {
            let u = (k as f64 / 8.0 - 1.0) * 2.0 * radius;
            let (x, y) = (p.x + u * dir.x, p.y + u * dir.y);
            let q = Vector3::new(x, y, t.height(x, y));
            let r = p - q;
            let dist = r.norm();
            if dist < best.0 && dist > 0.0 {
                best = (dist, if inside { -r / dist } else { r / dist });
            }
        }
        if best.0.is_finite() {
            (if inside { -best.0 } else { best.0 }, best.1)
        } else {
            (d, n)
        }
    }

    fn terrain(&self) -> &dyn Terrain {
        match self {
            Ground::Plane(t) => t,
            Ground::Profile(t) => t,
            Ground::Step(t) => t,
            Ground::Field(t) => t,
        }
    }
}

/// What terrain to build (the FMU's terrain parameters).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum TerrainKind {
    /// A plane with `slope` (toward +x) and `bank` (toward +y).
    Plane,
    /// Flat, then a ramp of `slope` over `feature_length` from `feature_x`, then flat again
    /// (negative slope: a descent).
    Ramp,
    /// A step of `feature_height` at `feature_x`.
    Step,
    /// A gully `feature_width` wide and `feature_height` deep from `feature_x`.
    Gully,
}

/// Terrain parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TerrainSpec {
    /// Which terrain.
    pub kind: TerrainKind,
    /// Slope rising toward +x, rad.
    pub slope: f64,
    /// Slope rising toward +y (plane only), rad.
    pub bank: f64,
    /// Where the feature starts, m.
    pub feature_x: f64,
    /// Step height or gully depth, m.
    pub feature_height: f64,
    /// Gully width, m.
    pub feature_width: f64,
    /// Ramp length along the slope, m.
    pub feature_length: f64,
    /// Adhesion φ of the surface, –.
    pub adhesion: f64,
    /// Rolling-resistance coefficient f of the surface, –.
    pub rolling_resistance: f64,
}

impl TerrainSpec {
    /// The surface material: φ as `mu_s` (= `mu_d`), f as `crr`; the penalty fields are unused
    /// here (the track contact has its own law).
    pub fn material(&self) -> Material {
        Material {
            name: "roadway floor".into(),
            mu_s: self.adhesion,
            mu_d: self.adhesion,
            v_s: 0.01,
            v_d: 0.05,
            crr: self.rolling_resistance,
            ..Material::lunar_regolith()
        }
    }

    /// Builds the terrain; errors name the offending parameter.
    pub fn build(&self) -> Result<Ground, String> {
        let m = self.material();
        let far = 1000.0;
        Ok(match self.kind {
            TerrainKind::Plane => Ground::Plane(PlaneTerrain::slope(0.0, self.slope, self.bank, m)),
            TerrainKind::Ramp => {
                let (x0, l) = (self.feature_x, self.feature_length);
                let (x1, z1) = (x0 + l * self.slope.cos(), l * self.slope.sin());
                let v = [(-far, 0.0), (x0, 0.0), (x1, z1), (x1 + far, z1)];
                Ground::Profile(Profile::new(&v, 0.5, m).map_err(|e| format!("ramp: {e}"))?)
            }
            TerrainKind::Gully => {
                let (x0, w, d) = (self.feature_x, self.feature_width, self.feature_height);
                let wall = 0.01;
                let v = [
                    (-far, 0.0),
                    (x0, 0.0),
                    (x0 + wall, -d),
                    (x0 + w - wall, -d),
                    (x0 + w, 0.0),
                    (far, 0.0),
                ];
                Ground::Profile(Profile::new(&v, 0.004, m).map_err(|e| format!("gully: {e}"))?)
            }
            TerrainKind::Step => {
                let block = Block {
                    cx: self.feature_x + 0.5 * far,
                    cy: 0.0,
                    length: far,
                    width: far,
                    top: self.feature_height,
                    depth: self.feature_height + 1.0,
                    yaw: 0.0,
                    fillet: 0.02_f64.min(0.5 * self.feature_height),
                    material: 0,
                };
                let base = PlaneTerrain::flat(0.0, m.clone());
                Ground::Step(
                    Blocks::new(base, vec![block], vec![m]).map_err(|e| format!("step: {e}"))?,
                )
            }
        })
    }
}

/// Everything the simulation needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Config {
    /// The vehicle.
    pub vehicle: VehicleFile,
    /// The ground.
    pub terrain: TerrainSpec,
    /// Sprocket inputs are speeds (rad/s) when true, torques (N m) when false.
    pub speed_control: bool,
    /// Initial position of the centre of mass in plan (x, y), m, and heading, rad.
    pub start: (f64, f64, f64),
    /// RK4 step, s.
    pub solver_step: f64,
    /// Sprocket plus track inertia J_s about the sprocket axle, kg m².
    pub sprocket_inertia: f64,
}

/// The right-hand side and everything derived from a state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Dynamics {
    body: FreeBody,
    ground: Ground,
    envelope: Envelope,
    /// Track centre lines y (left, right), m.
    track_y: [f64; 2],
    radius: f64,
    mass: f64,
    g: f64,
    /// Contact stiffness and damping per metre of track, N/m² and N s/m².
    k_metre: f64,
    c_metre: f64,
    shear_modulus: f64,
    internal_torque: f64,
    sprocket_inertia: f64,
    speed_control: bool,
    /// Inputs (left, right): rad/s or N m.
    pub inputs: [f64; 2],
}

/// Per-track results of one evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrackOutputs {
    /// Sprocket speed, rad/s.
    pub speed: f64,
    /// Sprocket (motor) torque, N m.
    pub torque: f64,
    /// Sprocket power T ω, W.
    pub power: f64,
    /// Total normal ground force, N.
    pub normal_force: f64,
    /// Traction: the ground's pull on the track along its envelope, N (positive forward).
    pub traction: f64,
    /// Ground force on the track along the body's y axis, N.
    pub lateral_force: f64,
    /// Nodes touching the ground.
    pub contacts: u32,
}

impl Dynamics {
    /// From a configuration (the terrain built, the envelope computed).
    pub fn new(cfg: &Config) -> Result<Self, String> {
        cfg.vehicle.validate().map_err(|e| e.to_string())?;
        let v = &cfg.vehicle.vehicle;
        let b = cfg.vehicle.body();
        let c = cfg.vehicle.contact();
        let tensor = nalgebra::Matrix3::from_diagonal(&Vector3::new(b.ixx, b.iyy, b.izz));
        let body = FreeBody::new(v.mass, tensor).ok_or("singular inertia")?;
        let envelope = Envelope::new(v, &b);
        let per_metre = 1.0 / (2.0 * v.support_length);
        let e = v.cg_eccentricity;
        Ok(Self {
            body,
            ground: cfg.terrain.build()?,
            track_y: [0.5 * v.track_gauge + e, -(0.5 * v.track_gauge - e)],
            radius: v.sprocket_radius,
            mass: v.mass,
            g: v.g,
            k_metre: c.stiffness * per_metre,
            c_metre: c.damping * per_metre,
            shear_modulus: c.shear_modulus,
            internal_torque: 0.5 * v.internal_resistance * v.weight() * v.sprocket_radius,
            sprocket_inertia: cfg.sprocket_inertia,
            speed_control: cfg.speed_control,
            envelope,
            inputs: [0.0; 2],
        })
    }

    /// The terrain.
    pub fn terrain(&self) -> &dyn Terrain {
        self.ground.terrain()
    }

    /// The initial state: at rest on the terrain at plan position (x, y) with heading `yaw`,
    /// the body aligned with the terrain normal there and the bottom run on the surface.
    pub fn initial_state(&self, (x, y, yaw): (f64, f64, f64), h: f64) -> SVector<f64, STATES> {
        let t = self.terrain();
        let n = t.normal(x, y);
        let d = Vector3::new(yaw.cos(), yaw.sin(), 0.0);
        let xb = (d - n * d.dot(&n)).normalize();
        let yb = n.cross(&xb);
        let rot = nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[
            xb, yb, n,
        ]));
        let ground = Vector3::new(x, y, t.height(x, y));
        let pose = Pose::new(ground + n * h, UnitQuaternion::from_rotation_matrix(&rot));
        let mut s = SVector::<f64, STATES>::zeros();
        s.fixed_rows_mut::<13>(0)
            .copy_from_slice(&BodyState::at_rest(pose).to_array());
        s
    }

    /// Evaluates the model at state `y`: fills `dy` if given and returns the track outputs
    /// (left, right).
    pub fn evaluate(
        &self,
        y: &SVector<f64, STATES>,
        mut dy: Option<&mut SVector<f64, STATES>>,
    ) -> [TrackOutputs; 2] {
        let s = BodyState::from_slice(&y.as_slice()[..13]);
        let rot = s.pose.rotation();
        let com = s.pose.position;
        let terrain = self.terrain();
        let mut wrench = Wrench::default();
        wrench.force.z -= self.mass * self.g;
        let mut out = [TrackOutputs::default(); 2];
        for (side, o) in out.iter_mut().enumerate() {
            let omega = y[OMEGA + side];
            let v_track = self.radius * omega;
            let base = SHEAR + side * 2 * NODES;
            let mut load = 0.0;
            for (k, node) in self.envelope.nodes.iter().enumerate() {
                let mut local = node.position;
                local.y = self.track_y[side];
                let p = com + rot * local;
                let t_w = rot * node.tangent;
                let v_point = s.point_velocity(&p);
                let v_elem = v_point - t_w * v_track;
                let (jl, jt) = (y[base + 2 * k], y[base + 2 * k + 1]);
                // Upwind transport of the shear displacement (elements move at ds/dt = −v_t).
                let up = |i: isize| -> (f64, f64) {
                    if i < 0 || i >= NODES as isize {
                        (0.0, 0.0)
                    } else {
                        let i = i as usize;
                        (y[base + 2 * i], y[base + 2 * i + 1])
                    }
                };
                let ki = k as isize;
                let ui = if v_track >= 0.0 { ki + 1 } else { ki - 1 };
                let (ul, ut) = up(ui);
                let gap = self
                    .envelope
                    .nodes
                    .get(ui as usize)
                    .map_or(node.ds, |n| (n.s - node.s).abs());
                let rate = v_track.abs() / gap;
                let mut djl = rate * (ul - jl);
                let mut djt = rate * (ut - jt);
                let (centre_dist, n) = self.ground.distance(&p, self.envelope.radius);
                let dist = centre_dist - self.envelope.radius;
                if dist < 0.0 {
                    let pen_rate = -v_point.dot(&n);
                    let normal =
                        (node.ds * (self.k_metre * -dist + self.c_metre * pen_rate)).max(0.0);
                    let t_long = (t_w - n * t_w.dot(&n)).normalize();
                    let t_lat = n.cross(&t_long);
                    let (vl, vt) = (v_elem.dot(&t_long), v_elem.dot(&t_lat));
                    djl += vl;
                    djt += vt;
                    let mat = terrain.material(p.x, p.y);
                    let jn = jl.hypot(jt);
                    let janosi = if jn > 0.0 {
                        (1.0 - (-jn / self.shear_modulus).exp()) / jn
                    } else {
                        1.0 / self.shear_modulus
                    };
                    let mut sl = janosi * jl + SHEAR_DAMPING * vl;
                    let mut st = janosi * jt + SHEAR_DAMPING * vt;
                    let mag = sl.hypot(st);
                    if mag > 1.0 {
                        sl /= mag;
                        st /= mag;
                    }
                    let shear = -(t_long * sl + t_lat * st) * (mat.mu_s * normal);
                    let v_along = v_point.dot(&t_long);
                    let rolling = -t_long * (mat.crr * normal * (v_along / ROLLING_SPEED).tanh());
                    let f = n * normal + shear + rolling;
                    wrench.add_force_at(&f, &p, &com);
                    load += shear.dot(&t_w);
                    o.normal_force += normal;
                    o.traction += shear.dot(&t_w);
                    o.lateral_force += (shear + rolling).dot(&(rot * Vector3::y()));
                    o.contacts += 1;
                } else {
                    djl -= jl / FREE_RELAXATION;
                    djt -= jt / FREE_RELAXATION;
                }
                if let Some(dy) = dy.as_deref_mut() {
                    dy[base + 2 * k] = djl;
                    dy[base + 2 * k + 1] = djt;
                }
            }
            let t_load = self.radius * load;
            let t_int = self.internal_torque * (omega / INTERNAL_SPEED).tanh();
            let (domega, torque) = if self.speed_control {
                let a = (self.inputs[side] - omega) / SERVO_TIME;
                (a, self.sprocket_inertia * a + t_load + t_int)
            } else {
                let t = self.inputs[side];
                ((t - t_load - t_int) / self.sprocket_inertia, t)
            };
            o.speed = omega;
            o.torque = torque;
            o.power = torque * omega;
            if let Some(dy) = dy.as_deref_mut() {
                dy[OMEGA + side] = domega;
            }
        }
        if let Some(dy) = dy {
            self.body
                .derivative(&y.as_slice()[..13], &wrench, &mut dy.as_mut_slice()[..13]);
        }
        out
    }
}

impl OdeSystem<STATES> for Dynamics {
    fn rhs(&mut self, _t: f64, y: &SVector<f64, STATES>, dy: &mut SVector<f64, STATES>) {
        self.evaluate(y, Some(dy));
    }
}

/// What the FMU reports at a communication point.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Outputs {
    /// Centre of mass, world, m.
    pub position: [f64; 3],
    /// Its velocity, world, m/s.
    pub velocity: [f64; 3],
    /// Roll, pitch, yaw (Z-Y-X), rad.
    pub rpy: [f64; 3],
    /// Angular velocity, body axes, rad/s.
    pub omega: [f64; 3],
    /// Speed along the body's x axis, m/s.
    pub forward_speed: f64,
    /// Tracks (left, right).
    pub tracks: [TrackOutputs; 2],
    /// Tilt of the body's z axis from the world's, rad.
    pub tilt: f64,
    /// The vehicle has tipped over (tilt beyond 80°, latched).
    pub tipped: bool,
}

/// Tilt (rad) beyond which the vehicle counts as tipped over.
pub const TIPPED_TILT: f64 = 80.0 * std::f64::consts::PI / 180.0;

/// A running simulation: the dynamics, the integrator and the monitors.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Simulation {
    dynamics: Dynamics,
    solver: FixedStep<STATES>,
    tipped: bool,
}

impl Simulation {
    /// Builds the simulation at rest at `cfg.start`.
    pub fn new(cfg: &Config) -> Result<Self, String> {
        if !(cfg.solver_step > 0.0 && cfg.solver_step <= 0.01) {
            return Err(format!(
                "solver_step must be in (0, 0.01] s, got {}",
                cfg.solver_step
            ));
        }
        if !(cfg.sprocket_inertia > 0.0 && cfg.sprocket_inertia.is_finite()) {
            return Err(format!(
                "sprocket_inertia must be positive, got {}",
                cfg.sprocket_inertia
            ));
        }
        let dynamics = Dynamics::new(cfg)?;
        let y0 = dynamics.initial_state(cfg.start, cfg.vehicle.vehicle.cg_height);
        Ok(Self {
            dynamics,
            solver: FixedStep::new(cfg.solver_step, 0.0, y0),
            tipped: false,
        })
    }

    /// Chooses speed (true) or torque (false) inputs.
    pub fn set_speed_control(&mut self, on: bool) {
        self.dynamics.speed_control = on;
    }

    /// Sets the sprocket inputs (left, right): rad/s or N m.
    pub fn set_inputs(&mut self, inputs: [f64; 2]) {
        self.dynamics.inputs = inputs;
    }

    /// Current time, s.
    pub fn time(&self) -> f64 {
        self.solver.state().0
    }

    /// Integrates exactly to `t` (s).
    pub fn advance_to(&mut self, t: f64) -> Result<(), IntegrationError> {
        self.solver.advance(&mut self.dynamics, &NoEvents, t)?;
        let (_, y) = self.solver.state();
        if y.iter().any(|v| !v.is_finite()) {
            return Err(IntegrationError::NonFinite { t });
        }
        if self.outputs().tilt > TIPPED_TILT {
            self.tipped = true;
        }
        Ok(())
    }

    /// Right-hand-side evaluations so far.
    pub fn rhs_evaluations(&self) -> u64 {
        self.solver.counters().rhs_evals
    }

    /// The outputs of the current state.
    pub fn outputs(&self) -> Outputs {
        let (_, y) = self.solver.state();
        let tracks = self.dynamics.evaluate(y, None);
        let s = BodyState::from_slice(&y.as_slice()[..13]);
        let (roll, pitch, yaw) = s.pose.orientation.euler_angles();
        let rot = s.pose.rotation();
        let up = rot * Vector3::z();
        Outputs {
            position: s.pose.position.into(),
            velocity: s.velocity.into(),
            rpy: [roll, pitch, yaw],
            omega: s.omega.into(),
            forward_speed: s.velocity.dot(&(rot * Vector3::x())),
            tracks,
            tilt: up.z.clamp(-1.0, 1.0).acos(),
            tipped: self.tipped || up.z.clamp(-1.0, 1.0).acos() > TIPPED_TILT,
        }
    }

    /// The dynamics (terrain, inputs).
    pub fn dynamics(&self) -> &Dynamics {
        &self.dynamics
    }
}
