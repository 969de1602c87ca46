//! Force elements: the pluggable parts that load a [`Tree`] — joint spring-dampers, two-sided
//! hard stops, joint actuators, and wheel–terrain contact. Each adds joint forces and body
//! forces in [`ForceElement::apply`] and reports the power it puts in and dissipates, so a model
//! can close its energy balance exactly (`∫P_in dt = ΔT + ΔV + ΔU + ∫P_diss dt`).
//!
//! Joint forces act along the joint's own coordinate, so each is applied to the child with the
//! equal and opposite reaction on the parent (reduced coordinates give action–reaction by
//! construction: a joint torque does no work on anything but the relative motion).

use super::tree::{Tree, Workspace};
use crate::contact::NormalLaw;
use crate::terrain::Terrain;
use nalgebra::Vector3;
use std::sync::Arc;

/// A pluggable load on a tree (see the module docs).
pub trait ForceElement: Send {
    /// Adds this element's joint forces (`ws.tau`) and body forces ([`Tree::add_world_force`])
    /// for the state `(q, v)` at time `t` (after [`Tree::kinematics`]).
    fn apply(&mut self, t: f64, tree: &Tree, q: &[f64], v: &[f64], ws: &mut Workspace);
    /// Energy stored in the element at `(q, ws)` (J).
    fn potential(&self, _tree: &Tree, _q: &[f64], _ws: &Workspace) -> f64 {
        0.0
    }
    /// Power put into the system at the last `apply` (W; actuators).
    fn power_in(&self) -> f64 {
        0.0
    }
    /// Power dissipated at the last `apply` (W, ≥ 0).
    fn dissipation(&self) -> f64 {
        0.0
    }
    /// Lets a model reach the concrete element (to set commands, read records).
    fn as_any_mut(&mut self) -> &mut dyn std::any::Any;
    /// Read-only access to the concrete element.
    fn as_any(&self) -> &dyn std::any::Any;
    /// A boxed copy (a model's state is cloned for FMU states and searches).
    fn box_clone(&self) -> Box<dyn ForceElement>;
}

impl Clone for Box<dyn ForceElement> {
    fn clone(&self) -> Self {
        self.box_clone()
    }
}

/// The `as_any`, `as_any_mut` and `box_clone` of a `Clone` element.
macro_rules! element_access {
    () => {
        fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
            self
        }
        fn as_any(&self) -> &dyn std::any::Any {
            self
        }
        fn box_clone(&self) -> Box<dyn ForceElement> {
            Box::new(self.clone())
        }
    };
}

/// Linear torsional (or translational) spring-damper on one 1-DOF joint:
/// `τ = −k (θ − θ₀) − c θ̇` (N m with k in N m/rad, c in N m s/rad).
#[derive(Clone, Debug)]
pub struct JointSpringDamper {
    /// Position coordinate index of the joint.
    pub q: usize,
    /// Velocity coordinate index of the joint.
    pub v: usize,
    /// Stiffness k.
    pub stiffness: f64,
    /// Damping c.
    pub damping: f64,
    /// Rest coordinate θ₀.
    pub rest: f64,
    last_diss: f64,
}

impl JointSpringDamper {
    /// On the joint of body `body` of `tree`.
    pub fn new(tree: &Tree, body: usize, stiffness: f64, damping: f64, rest: f64) -> Self {
        Self {
            q: tree.q_index(body),
            v: tree.v_index(body),
            stiffness,
            damping,
            rest,
            last_diss: 0.0,
        }
    }
}

impl ForceElement for JointSpringDamper {
    fn apply(&mut self, _t: f64, _tree: &Tree, q: &[f64], v: &[f64], ws: &mut Workspace) {
        let w = v[self.v];
        ws.tau[self.v] += -self.stiffness * (q[self.q] - self.rest) - self.damping * w;
        self.last_diss = self.damping * w * w;
    }
    fn potential(&self, _tree: &Tree, q: &[f64], _ws: &Workspace) -> f64 {
        0.5 * self.stiffness * (q[self.q] - self.rest).powi(2)
    }
    fn dissipation(&self) -> f64 {
        self.last_diss
    }
    element_access!();
}

/// Two-sided hard stop on a 1-DOF joint (the MSC Adams BISTOP): inside `[lower, upper]` no
/// force; beyond a limit by δ the IMPACT law `k δᵉ + c(δ) δ̇` (damping ramped in over a depth,
/// never pulling, [`NormalLaw`]) pushes the joint back.
#[derive(Clone, Debug)]
pub struct HardStop {
    /// Position coordinate index of the joint.
    pub q: usize,
    /// Velocity coordinate index of the joint.
    pub v: usize,
    /// Lower limit (rad or m).
    pub lower: f64,
    /// Upper limit (rad or m).
    pub upper: f64,
    /// The impact law (stiffness per unit of the joint coordinate).
    pub law: NormalLaw,
    last_diss: f64,
}

impl HardStop {
    /// On the joint of body `body` of `tree`.
    pub fn new(tree: &Tree, body: usize, lower: f64, upper: f64, law: NormalLaw) -> Self {
        Self {
            q: tree.q_index(body),
            v: tree.v_index(body),
            lower,
            upper,
            law,
            last_diss: 0.0,
        }
    }

    /// Penetration beyond a limit (≥ 0) and the sign of the restoring force.
    fn penetration(&self, theta: f64) -> (f64, f64) {
        if theta < self.lower {
            (self.lower - theta, 1.0)
        } else if theta > self.upper {
            (theta - self.upper, -1.0)
        } else {
            (0.0, 0.0)
        }
    }
}

impl ForceElement for HardStop {
    fn apply(&mut self, _t: f64, _tree: &Tree, q: &[f64], v: &[f64], ws: &mut Workspace) {
        let (delta, sign) = self.penetration(q[self.q]);
        self.last_diss = 0.0;
        if delta > 0.0 {
            let rate = -sign * v[self.v]; // δ̇
            let f = self.law.force(delta, rate);
            ws.tau[self.v] += sign * f;
            // Dissipation = F δ̇ − (elastic rate k δᵉ δ̇).
            let elastic = self.law.force(delta, 0.0);
            self.last_diss = (f - elastic) * rate;
        }
    }
    fn potential(&self, _tree: &Tree, q: &[f64], _ws: &Workspace) -> f64 {
        self.law.potential(self.penetration(q[self.q]).0)
    }
    fn dissipation(&self) -> f64 {
        self.last_diss
    }
    element_access!();
}

/// A joint actuator: `τ = clamp(τ_ff + k_p (θ* − θ) + k_d (θ̇* − θ̇), ±τ_max)` on a 1-DOF joint,
/// applied to the child with the reaction on the parent. Set `kp = kd = 0` for a pure torque
/// command. Power in: `τ θ̇` (signed).
#[derive(Clone, Debug)]
pub struct JointActuator {
    /// Position coordinate index of the joint.
    pub q: usize,
    /// Velocity coordinate index of the joint.
    pub v: usize,
    /// Feed-forward torque (N m).
    pub feedforward: f64,
    /// Proportional gain (N m/rad).
    pub kp: f64,
    /// Derivative gain (N m s/rad).
    pub kd: f64,
    /// Target position (rad).
    pub target: f64,
    /// Target rate (rad/s).
    pub target_rate: f64,
    /// Torque limit (N m, > 0).
    pub max_torque: f64,
    /// Torque of the last evaluation (N m).
    pub torque: f64,
    /// Joint rate of the last evaluation (rad/s).
    pub rate: f64,
}

impl JointActuator {
    /// A torque-commanded actuator (zero command) on the joint of body `body`.
    pub fn new(tree: &Tree, body: usize, max_torque: f64) -> Self {
        Self {
            q: tree.q_index(body),
            v: tree.v_index(body),
            feedforward: 0.0,
            kp: 0.0,
            kd: 0.0,
            target: 0.0,
            target_rate: 0.0,
            max_torque,
            torque: 0.0,
            rate: 0.0,
        }
    }
}

impl ForceElement for JointActuator {
    fn apply(&mut self, _t: f64, _tree: &Tree, q: &[f64], v: &[f64], ws: &mut Workspace) {
        let (th, w) = (q[self.q], v[self.v]);
        let raw =
            self.feedforward + self.kp * (self.target - th) + self.kd * (self.target_rate - w);
        self.torque = raw.clamp(-self.max_torque, self.max_torque);
        self.rate = w;
        ws.tau[self.v] += self.torque;
    }
    fn power_in(&self) -> f64 {
        self.torque * self.rate
    }
    element_access!();
}

/// One contact point of a wheel slice with the terrain.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactPoint {
    /// Point on the rim (m, world).
    pub point: Vector3<f64>,
    /// Outward terrain normal (-).
    pub normal: Vector3<f64>,
    /// Penetration (m, > 0).
    pub depth: f64,
    /// Normal force (N).
    pub normal_force: f64,
    /// Tangential slip speed of the rim point (m/s).
    pub slip: f64,
}

/// Rim sampling of the edge search: half-angle (rad) and number of samples.
const RIM_HALF_ANGLE: f64 = 1.92; // 110°
const RIM_SAMPLES: usize = 23;
/// Iteration limit of the smooth-ground deepest-point search.
const RIM_FIXED_POINT_ITERATIONS: usize = 60;
/// Bisections refining an edge contact's rim angle (20° / 2^20 ≈ 3e-7 rad).
const RIM_BISECTIONS: usize = 20;

/// Wheel–terrain contact: a rigid wheel (a cylinder of `radius` and `width` about `axle`
/// through `centre` of body `body`) cut into `slices` discs across its width, each disc
/// touching the terrain at its deepest rim points.
///
/// Per contact point: penetration `p = −d(P)` (the terrain's signed distance of the rim point
/// P), normal n; the material's IMPACT law gives `F_N = (k pᵉ + c(p) ṗ)/slices` with
/// `ṗ = −n·v_P` (never pulling), the stiction-transition friction law gives
/// `F_t = −μ(|v_t|) F_N v_t/|v_t|` with `v_t` the tangential velocity of the material rim point,
/// and rolling resistance `C_rr F_N` opposes the wheel's travel. The deepest point is found on
/// smooth ground as the fixed point of "rim point in the direction of −n projected on the wheel
/// plane" (exact in one step on a plane); near edges ([`Terrain::has_edges_near`]) the lower rim is sampled every 10°
/// and every local minimum of the distance refined by bisection on its derivative, so a wheel against a block
/// touches the ground and the block's edge or face at once.
///
/// Friction stiffness. Below the stiction velocity the law is a steep viscous one
/// (`dF/dv = 1.5 μ_s F_N / v_s` at zero slip), and its rate on the light wheel and leg
/// coordinates sets the stable explicit step (`lunar` module docs). Above the
/// [`WheelContact::stiction_load`] the transition speeds are widened in proportion to the
/// load, so a load peak (a wheel taking its neighbour's share on a block) cannot push that rate
/// past the step: `μ(v) = μ_law(v·min(1, F_s/F_N))`.
#[derive(Clone)]
pub struct WheelContact {
    /// Wheel body index.
    pub body: usize,
    /// Wheel centre in body frame (m).
    pub centre: Vector3<f64>,
    /// Axle direction in body frame (unit).
    pub axle: Vector3<f64>,
    /// Wheel radius (m).
    pub radius: f64,
    /// Wheel width (m).
    pub width: f64,
    /// Number of discs across the width (≥ 1).
    pub slices: usize,
    terrain: Arc<dyn Terrain>,
    /// Contact points of the last evaluation.
    pub contacts: Vec<ContactPoint>,
    /// Sum of the normal forces of the last evaluation (N).
    pub load: f64,
    last_diss: f64,
    /// Normal load of the whole wheel (N) above which the stiction law's slope stops growing
    /// (see the module docs); `f64::INFINITY` for none.
    pub stiction_load: f64,
    /// Scratch of the contact search (kept: no allocation per evaluation).
    found: Vec<(Vector3<f64>, f64, Vector3<f64>)>,
}

impl WheelContact {
    /// A wheel on `terrain`.
    pub fn new(
        body: usize,
        centre: Vector3<f64>,
        axle: Vector3<f64>,
        radius: f64,
        width: f64,
        slices: usize,
        terrain: Arc<dyn Terrain>,
    ) -> Self {
        Self {
            body,
            centre,
            axle: axle.normalize(),
            radius,
            width,
            slices: slices.max(1),
            terrain,
            contacts: Vec::new(),
            load: 0.0,
            last_diss: 0.0,
            stiction_load: f64::INFINITY,
            found: Vec::with_capacity(8),
        }
    }

    /// The terrain.
    pub fn terrain(&self) -> &Arc<dyn Terrain> {
        &self.terrain
    }

    /// Deepest rim points of the disc about `c` with axle `a` (world), each `(P, d, n)`.
    fn rim_contacts(
        &self,
        c: &Vector3<f64>,
        a: &Vector3<f64>,
        out: &mut Vec<(Vector3<f64>, f64, Vector3<f64>)>,
    ) {
        let t = &*self.terrain;
        let r = self.radius;
        let (d_centre, _) = t.distance(&(*c).into());
        if d_centre > 1.5 * r {
            return;
        }
        let rim_dir = |n: &Vector3<f64>| {
            let d = -n + a * n.dot(a);
            let len = d.norm();
            if len > 1e-12 {
                d / len
            } else {
                -Vector3::z()
            }
        };
        if !t.has_edges_near(c.x, c.y, r) {
            // Fixed point P = c + r·dir(n(P)): one step on a plane, a contraction of ratio
            // ≈ r/ρ on ground of curvature radius ρ > r. It must converge: the force is
            // conservative (and the energy balance closes) only at the true deepest point,
            // where the rim is tangent to the ground and the spin does no work on the normal.
            let mut n = t.normal(c.x, c.y);
            let mut p = c + rim_dir(&n) * r;
            for _ in 0..RIM_FIXED_POINT_ITERATIONS {
                n = t.normal(p.x, p.y);
                let next = c + rim_dir(&n) * r;
                let moved = (next - p).norm();
                p = next;
                if moved < 1e-12 * r {
                    break;
                }
            }
            let (d, n) = t.distance(&p.into());
            if d < 0.0 {
                out.push((p, d, n));
            }
            return;
        }
        let e1 = rim_dir(&Vector3::z());
        let e2 = a.cross(&e1);
        let at = |phi: f64| c + (e1 * phi.cos() + e2 * phi.sin()) * r;
        let step = 2.0 * RIM_HALF_ANGLE / (RIM_SAMPLES - 1) as f64;
        let mut d = [0.0; RIM_SAMPLES];
        for (j, dj) in d.iter_mut().enumerate() {
            *dj = t.distance(&at(-RIM_HALF_ANGLE + j as f64 * step).into()).0;
        }
        for j in 0..RIM_SAMPLES {
            let left = if j > 0 { d[j - 1] } else { f64::INFINITY };
            let right = if j + 1 < RIM_SAMPLES {
                d[j + 1]
            } else {
                f64::INFINITY
            };
            let is_min = d[j] <= left && d[j] < right;
            if !is_min || d[j] > 0.5 * step * r {
                continue;
            }
            // The distance along the rim is V-like near an edge (quadratic only within a few
            // degrees), so refine by bisection on the sign of its derivative
            // d'(φ) = n(P)·dP/dφ over the two neighbouring sample intervals.
            let phi_j = -RIM_HALF_ANGLE + j as f64 * step;
            let slope = |phi: f64| {
                let tangent = (-e1 * phi.sin() + e2 * phi.cos()) * r;
                t.distance(&at(phi).into()).1.dot(&tangent)
            };
            let (mut lo, mut hi) = (phi_j - step, phi_j + step);
            for _ in 0..RIM_BISECTIONS {
                let mid = 0.5 * (lo + hi);
                if slope(mid) > 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            let phi = 0.5 * (lo + hi);
            let p = at(phi);
            let (dist, n) = t.distance(&p.into());
            if dist < 0.0 {
                out.push((p, dist, n));
            }
        }
    }
}

impl ForceElement for WheelContact {
    fn apply(&mut self, _t: f64, tree: &Tree, _q: &[f64], _v: &[f64], ws: &mut Workspace) {
        self.contacts.clear();
        self.load = 0.0;
        self.last_diss = 0.0;
        let (rot, _) = tree.body_pose(ws, self.body);
        let c0 = tree.point_position(ws, self.body, &self.centre);
        let a = rot * self.axle;
        let ns = self.slices as f64;
        let mut found = std::mem::take(&mut self.found);
        for k in 0..self.slices {
            let offset = self.width * ((k as f64 + 0.5) / ns - 0.5);
            let c = c0 + a * offset;
            found.clear();
            self.rim_contacts(&c, &a, &mut found);
            for &(p, dist, n) in &found {
                let m = self.terrain.material(p.x, p.y);
                let law = m.normal_law();
                let depth = -dist;
                let (_, vp) = tree.point_velocity(ws, self.body, &p);
                let vn = n.dot(&vp);
                let rate = -vn;
                let (f_total, f_elastic) = law.force_and_elastic(depth, rate);
                let f_n = f_total / ns;
                let vt = vp - n * vn;
                let slip = vt.norm();
                let mut force = n * f_n;
                let mut ft_dot_v = 0.0;
                if slip > 1e-12 {
                    // Above the stiction load the transition speeds widen with the load, so
                    // the slope dF/dv stays that of the stiction load.
                    let widen = (f_n / (self.stiction_load / ns)).max(1.0);
                    let mu = m.friction_law().coefficient(slip / widen);
                    let ft = vt * (-mu * f_n / slip);
                    ft_dot_v += ft.dot(&vt);
                    force += ft;
                }
                if m.crr > 0.0 {
                    let fwd = a.cross(&n);
                    let v_fwd = fwd.dot(&vp);
                    let rr = fwd * (-m.crr * f_n * (v_fwd / 1e-3).tanh());
                    ft_dot_v += rr.dot(&vp);
                    force += rr;
                }
                tree.add_world_force(ws, self.body, &force, &p);
                self.last_diss += (f_n - f_elastic / ns) * rate - ft_dot_v;
                self.load += f_n;
                self.contacts.push(ContactPoint {
                    point: p,
                    normal: n,
                    depth,
                    normal_force: f_n,
                    slip,
                });
            }
        }
        self.found = found;
    }
    fn potential(&self, _tree: &Tree, _q: &[f64], _ws: &Workspace) -> f64 {
        // Elastic energy of the contacts of the last evaluation.
        let ns = self.slices as f64;
        self.contacts
            .iter()
            .map(|c| {
                self.terrain
                    .material(c.point.x, c.point.y)
                    .normal_law()
                    .potential(c.depth)
                    / ns
            })
            .sum()
    }
    fn dissipation(&self) -> f64 {
        self.last_diss
    }
    element_access!();
}
