//! A kinematic tree of rigid bodies in reduced (joint) coordinates and its equations of motion:
//! forward kinematics, the composite-rigid-body mass matrix, recursive Newton–Euler bias forces,
//! and loop-closure constraints solved with Lagrange multipliers.
//!
//! # Coordinates
//!
//! Body `i` hangs from its parent `λ(i)` (or the world) by one joint. The joint frame J_i is
//! fixed in the parent at `placement_i`; the child frame coincides with J_i when the joint
//! coordinates are zero (identity quaternion). Bodies are ordered so that `λ(i) < i`.
//!
//! | joint | position q | velocity v | motion subspace S (child axes) |
//! |---|---|---|---|
//! | fixed | – | – | – |
//! | revolute about unit `a` | angle θ (rad) | θ̇ | `[a; 0]` |
//! | prismatic along unit `a` | s (m) | ṡ | `[0; a]` |
//! | spherical | unit quaternion (4) | ω in child axes (3) | `[1; 0]` |
//! | free | origin r in parent axes (3) + quaternion (4) | `[ω; v]` in child axes (6) | `1₆` |
//!
//! `q̇` follows from `v`: `θ̇`, `ṡ` directly; `q̇_quat = ½ q ⊗ (0, ω)` (plus a norm-stabilising
//! term, see [`super::pose`]); for the free joint `ṙ = R v` (R child axes into parent axes).
//! With S constant in child axes the joints add no `Ṡq̇` term.
//!
//! # Equations of motion
//!
//! With spatial velocities `v_i = X_i v_λ(i) + S_i q̇_i` and the velocity-product accelerations
//! `c_i = v_i × S_i q̇_i` (Featherstone's notation, [`super::spatial`]):
//!
//! ```text
//! H(q) v̇ + C(q, v) = τ + Jᵀ λ,        J v̇ = γ
//! ```
//!
//! `H` by the composite-rigid-body algorithm; `C` (gravity, Coriolis, centrifugal, external
//! forces `f_ext` on the bodies) by the recursive Newton–Euler algorithm with `v̇ = 0` and the
//! base accelerated by `−g` (gravity as a fictitious upward acceleration of the world); τ the
//! joint forces (actuators, springs, stops), which act with equal and opposite reaction on the
//! parent by construction. Loop closures (`J`, `γ`, see [`LoopConstraint`]) are enforced at
//! acceleration level with Baumgarte stabilisation `Φ̈ + 2αΦ̇ + α²Φ = 0`; the multipliers come
//! from the Schur complement `(J H⁻¹ Jᵀ) λ = γ − J H⁻¹ (τ − C)` with `H = Lᵀ L`, the sparse
//! factorisation of RBDA §6.5 that the tree's branch-induced sparsity allows without fill-in.
//! [`Tree::inverse_dynamics`] (recursive Newton–Euler with given accelerations) is kept as an
//! independent check of the forward path.

use super::inertia::Inertia;
use super::pose::{normalise_quaternion, quaternion_rate, skew, Pose};
use super::spatial::{ang, cross_force, cross_motion, lin, sv, RigidInertia, Sv, Xform};
use crate::params::ParamError;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Norm-stabilisation rate of joint and base quaternions (1/s).
const QUAT_LAMBDA: f64 = 10.0;

/// The kind of a joint (see the module docs for its coordinates).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum JointKind {
    /// Rigid attachment (0 DOF).
    Fixed,
    /// Rotation about a unit axis of the joint frame (1 DOF).
    Revolute {
        /// Axis in joint (= child) axes.
        axis: Vector3<f64>,
    },
    /// Translation along a unit axis of the joint frame (1 DOF).
    Prismatic {
        /// Axis in joint (= child) axes.
        axis: Vector3<f64>,
    },
    /// Ball joint (3 DOF).
    Spherical,
    /// Floating: six DOF relative to the parent (the base of a vehicle).
    Free,
}

impl JointKind {
    /// Number of position coordinates.
    pub fn nq(&self) -> usize {
        match self {
            JointKind::Fixed => 0,
            JointKind::Revolute { .. } | JointKind::Prismatic { .. } => 1,
            JointKind::Spherical => 4,
            JointKind::Free => 7,
        }
    }

    /// Number of velocity coordinates (degrees of freedom).
    pub fn nv(&self) -> usize {
        match self {
            JointKind::Fixed => 0,
            JointKind::Revolute { .. } | JointKind::Prismatic { .. } => 1,
            JointKind::Spherical => 3,
            JointKind::Free => 6,
        }
    }

    /// Column `k` of the motion subspace S (child axes).
    fn s_col(&self, k: usize) -> Sv {
        match *self {
            JointKind::Revolute { axis } => sv(&axis, &Vector3::zeros()),
            JointKind::Prismatic { axis } => sv(&Vector3::zeros(), &axis),
            JointKind::Spherical | JointKind::Free => {
                let mut s = Sv::zeros();
                s[k] = 1.0;
                s
            }
            JointKind::Fixed => Sv::zeros(),
        }
    }

    /// `S_kᵀ f`: the component of the spatial force `f` (child axes) along column `k` of S.
    fn s_dot(&self, k: usize, f: &Sv) -> f64 {
        match *self {
            JointKind::Revolute { axis } => axis.dot(&ang(f)),
            JointKind::Prismatic { axis } => axis.dot(&lin(f)),
            JointKind::Spherical | JointKind::Free => f[k],
            JointKind::Fixed => 0.0,
        }
    }

    /// `S·v_joint` (child axes).
    fn s_times(&self, v: &[f64]) -> Sv {
        match *self {
            JointKind::Revolute { axis } => sv(&(axis * v[0]), &Vector3::zeros()),
            JointKind::Prismatic { axis } => sv(&Vector3::zeros(), &(axis * v[0])),
            JointKind::Spherical => Sv::new(v[0], v[1], v[2], 0.0, 0.0, 0.0),
            JointKind::Free => Sv::from_column_slice(v),
            JointKind::Fixed => Sv::zeros(),
        }
    }

    /// Transform child ← parent at coordinates `q`, with `x_tree` the joint frame's transform
    /// joint ← parent: `X_J(q)·X_tree` (a rotation `R` of the child in the joint frame gives
    /// `E = Rᵀ E_tree`, a translation `t` moves the origin by `E_treeᵀ t`).
    fn transform(&self, q: &[f64], x_tree: &Xform) -> Xform {
        match *self {
            JointKind::Fixed => *x_tree,
            JointKind::Revolute { axis } => {
                // Rodrigues: Rᵀ = 1 − sinθ [a]× + (1 − cosθ) [a]×².
                let (s, c) = q[0].sin_cos();
                let k = skew(&axis);
                let rt = Matrix3::identity() - k * s + k * k * (1.0 - c);
                Xform {
                    e: rt * x_tree.e,
                    r: x_tree.r,
                }
            }
            JointKind::Prismatic { axis } => Xform {
                e: x_tree.e,
                r: x_tree.r + x_tree.e.tr_mul(&(axis * q[0])),
            },
            JointKind::Spherical => Xform {
                e: quat(&q[0..4]).to_rotation_matrix().into_inner().transpose() * x_tree.e,
                r: x_tree.r,
            },
            JointKind::Free => Xform {
                e: quat(&q[3..7]).to_rotation_matrix().into_inner().transpose() * x_tree.e,
                r: x_tree.r + x_tree.e.tr_mul(&Vector3::new(q[0], q[1], q[2])),
            },
        }
    }
}

/// The unit quaternion stored at `q[0..4]` as `(w, x, y, z)`.
fn quat(q: &[f64]) -> UnitQuaternion<f64> {
    normalise_quaternion(&Quaternion::new(q[0], q[1], q[2], q[3]))
}

/// One body of a tree and the joint that holds it.
#[derive(Clone, Debug, PartialEq)]
pub struct TreeBody {
    /// Body name (unique in the tree).
    pub name: String,
    /// Parent body index (`None`: the world).
    pub parent: Option<usize>,
    /// The joint to the parent.
    pub joint: JointKind,
    /// Joint name.
    pub joint_name: String,
    /// Joint frame in the parent body's frame (the child frame at zero coordinates).
    pub placement: Pose,
    /// Mass properties in the body's own frame.
    pub inertia: Inertia,
}

/// A loop closure: the distance between point `a` of body `body_a` and point `b` of `body_b`
/// (body-frame coordinates, m) stays `length` (m) — a massless rod with a ball joint at each
/// end (two spherical joints), one scalar constraint `Φ = ½(|p_a − p_b|² − L²) = 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopConstraint {
    /// Name, for reports.
    pub name: String,
    /// First body.
    pub body_a: usize,
    /// Point on it (m, body frame).
    pub a: Vector3<f64>,
    /// Second body.
    pub body_b: usize,
    /// Point on it (m, body frame).
    pub b: Vector3<f64>,
    /// Rod length (m).
    pub length: f64,
}

/// A kinematic tree with its loop closures (see the module docs).
#[derive(Clone, Debug)]
pub struct Tree {
    bodies: Vec<TreeBody>,
    q_index: Vec<usize>,
    v_index: Vec<usize>,
    nq: usize,
    nv: usize,
    x_tree: Vec<Xform>,
    inertia: Vec<RigidInertia>,
    /// Parent of each velocity coordinate (`NONE` at the root): the previous coordinate of the
    /// same joint, else the last coordinate of the nearest moving ancestor. `H[i][j] ≠ 0` only
    /// when one of i, j is an ancestor of the other, which the factorisation exploits.
    dof_parent: Vec<usize>,
    gravity: Vector3<f64>,
    loops: Vec<LoopConstraint>,
    /// Baumgarte rate α of the loop closures (1/s).
    baumgarte: f64,
}

/// No parent coordinate.
const NONE: usize = usize::MAX;

/// Everything one evaluation computes, kept to avoid allocation and for sensors and forces.
#[derive(Clone, Debug, Default)]
pub struct Workspace {
    /// Body i ← parent (world for the root).
    pub x_up: Vec<Xform>,
    /// Body i ← world.
    pub x_world: Vec<Xform>,
    /// Spatial velocity of body i, body axes.
    pub vel: Vec<Sv>,
    /// Spatial velocity of body i in world axes (about the world origin).
    pub vel_world: Vec<Sv>,
    /// Velocity-product acceleration of body i (v̇ = 0, no gravity), body axes.
    pub avp: Vec<Sv>,
    /// External forces on body i (body axes, about the body origin).
    pub f_ext: Vec<Sv>,
    /// Joint forces τ (one per velocity coordinate).
    pub tau: Vec<f64>,
    /// The accelerations v̇ of the last [`Tree::forward_dynamics`].
    pub vdot: Vec<f64>,
    h: Vec<f64>,
    c: Vec<f64>,
    f: Vec<Sv>,
    ic: Vec<RigidInertia>,
    s_world: Vec<Sv>,
    jac: Vec<f64>,
    hinv_jt: Vec<f64>,
    gamma: Vec<f64>,
    schur: Vec<f64>,
    /// Loop-closure multipliers λ of the last evaluation (N).
    pub lambda: Vec<f64>,
    loop_phi: Vec<f64>,
}

impl Tree {
    /// A tree of `bodies` (parents before children) under `gravity` (m/s², world). Fails
    /// naming the body or joint when a parent is missing or comes later, a name repeats, or an
    /// inertia or axis is invalid.
    pub fn new(
        bodies: Vec<TreeBody>,
        gravity: Vector3<f64>,
        loops: Vec<LoopConstraint>,
    ) -> Result<Self, ParamError> {
        let bad = |field: String, reason: &'static str, value: f64| {
            Err(ParamError::Invalid {
                field,
                reason,
                value,
            })
        };
        let (mut q_index, mut v_index, mut nq, mut nv) = (Vec::new(), Vec::new(), 0, 0);
        // Last velocity coordinate of each body's joint or, for a fixed joint, of its nearest
        // moving ancestor.
        let mut last_dof: Vec<usize> = Vec::new();
        let mut dof_parent = Vec::new();
        for (i, b) in bodies.iter().enumerate() {
            if let Some(p) = b.parent {
                if p >= i {
                    return bad(
                        format!("bodies.{}.parent", b.name),
                        "parent must be listed before the body",
                        p as f64,
                    );
                }
            }
            if bodies[..i].iter().any(|o| o.name == b.name) {
                return bad(format!("bodies.{}", b.name), "body name repeats", i as f64);
            }
            b.inertia.validate(&format!("bodies.{}", b.name))?;
            if let JointKind::Revolute { axis } | JointKind::Prismatic { axis } = b.joint {
                if (axis.norm() - 1.0).abs() > 1e-9 {
                    return bad(
                        format!("joints.{}.axis", b.joint_name),
                        "axis must be a unit vector",
                        axis.norm(),
                    );
                }
            }
            let mut above = b.parent.map_or(NONE, |p| last_dof[p]);
            for k in 0..b.joint.nv() {
                dof_parent.push(above);
                above = nv + k;
            }
            last_dof.push(above);
            q_index.push(nq);
            v_index.push(nv);
            nq += b.joint.nq();
            nv += b.joint.nv();
        }
        for (k, l) in loops.iter().enumerate() {
            if l.body_a >= bodies.len() || l.body_b >= bodies.len() || l.body_a == l.body_b {
                return bad(
                    format!("loops[{k}]"),
                    "must join two different bodies of the tree",
                    k as f64,
                );
            }
            if !(l.length > 0.0 && l.length.is_finite()) {
                return bad(
                    format!("loops[{k}].length"),
                    "must be finite and > 0 m",
                    l.length,
                );
            }
        }
        let x_tree = bodies
            .iter()
            .map(|b| Xform::from_frame(&b.placement.rotation(), &b.placement.position))
            .collect();
        let inertia = bodies
            .iter()
            .map(|b| RigidInertia::new(b.inertia.mass, &b.inertia.com, &b.inertia.tensor))
            .collect();
        Ok(Self {
            bodies,
            q_index,
            v_index,
            nq,
            nv,
            x_tree,
            inertia,
            dof_parent,
            gravity,
            loops,
            baumgarte: 20.0,
        })
    }

    /// Sets the Baumgarte rate α of the loop closures (1/s).
    pub fn set_baumgarte(&mut self, alpha: f64) {
        self.baumgarte = alpha;
    }

    /// The bodies.
    pub fn bodies(&self) -> &[TreeBody] {
        &self.bodies
    }

    /// Index of the body named `name`.
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }

    /// Number of position coordinates.
    pub fn nq(&self) -> usize {
        self.nq
    }

    /// Number of velocity coordinates (degrees of freedom of the tree).
    pub fn nv(&self) -> usize {
        self.nv
    }

    /// First position coordinate of body i's joint.
    pub fn q_index(&self, i: usize) -> usize {
        self.q_index[i]
    }

    /// First velocity coordinate of body i's joint.
    pub fn v_index(&self, i: usize) -> usize {
        self.v_index[i]
    }

    /// Gravity (m/s², world).
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// The loop closures.
    pub fn loops(&self) -> &[LoopConstraint] {
        &self.loops
    }

    /// Total mass (kg).
    pub fn mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.inertia.mass).sum()
    }

    /// Coordinates with every joint at zero (identity quaternions).
    pub fn zero_q(&self) -> Vec<f64> {
        let mut q = vec![0.0; self.nq];
        for (i, b) in self.bodies.iter().enumerate() {
            let k = self.q_index[i];
            match b.joint {
                JointKind::Spherical => q[k] = 1.0,
                JointKind::Free => q[k + 3] = 1.0,
                _ => {}
            }
        }
        q
    }

    /// A workspace sized for this tree.
    pub fn workspace(&self) -> Workspace {
        let n = self.bodies.len();
        let m = self.loops.len();
        Workspace {
            x_up: vec![Xform::identity(); n],
            x_world: vec![Xform::identity(); n],
            vel: vec![Sv::zeros(); n],
            vel_world: vec![Sv::zeros(); n],
            avp: vec![Sv::zeros(); n],
            f_ext: vec![Sv::zeros(); n],
            tau: vec![0.0; self.nv],
            vdot: vec![0.0; self.nv],
            h: vec![0.0; self.nv * self.nv],
            c: vec![0.0; self.nv],
            f: vec![Sv::zeros(); n],
            ic: vec![RigidInertia::zero(); n],
            s_world: vec![Sv::zeros(); self.nv],
            jac: vec![0.0; m * self.nv],
            hinv_jt: vec![0.0; m * self.nv],
            gamma: vec![0.0; m],
            schur: vec![0.0; m * m],
            lambda: vec![0.0; m],
            loop_phi: vec![0.0; m],
        }
    }

    /// Forward kinematics at `(q, v)`: transforms, velocities, velocity-product accelerations;
    /// clears the external forces and joint forces for the force elements to fill.
    pub fn kinematics(&self, q: &[f64], v: &[f64], ws: &mut Workspace) {
        for (i, b) in self.bodies.iter().enumerate() {
            let (qi, vi) = (self.q_index[i], self.v_index[i]);
            let x_up = b
                .joint
                .transform(&q[qi..qi + b.joint.nq()], &self.x_tree[i]);
            let vj = b.joint.s_times(&v[vi..vi + b.joint.nv()]);
            let (x_world, vel, avp) = match b.parent {
                Some(p) => (
                    x_up.then(&ws.x_world[p]),
                    x_up.motion(&ws.vel[p]) + vj,
                    x_up.motion(&ws.avp[p]),
                ),
                None => (x_up, vj, Sv::zeros()),
            };
            ws.vel_world[i] = x_world.inv_motion(&vel);
            ws.x_up[i] = x_up;
            ws.x_world[i] = x_world;
            ws.vel[i] = vel;
            ws.avp[i] = if b.joint.nv() > 0 {
                avp + cross_motion(&vel, &vj)
            } else {
                avp
            };
            ws.f_ext[i] = Sv::zeros();
        }
        ws.tau.iter_mut().for_each(|t| *t = 0.0);
    }

    /// World pose of body i after [`Tree::kinematics`]: rotation (body axes into world) and
    /// origin (m).
    pub fn body_pose(&self, ws: &Workspace, i: usize) -> (Matrix3<f64>, Vector3<f64>) {
        let x = &ws.x_world[i];
        (x.e.transpose(), x.r)
    }

    /// World position of the body-frame point `p` of body i (m).
    pub fn point_position(&self, ws: &Workspace, i: usize, p: &Vector3<f64>) -> Vector3<f64> {
        let x = &ws.x_world[i];
        x.e.tr_mul(p) + x.r
    }

    /// World angular velocity of body i (rad/s) and the world velocity of the material point
    /// now at the world position `p` (m/s).
    pub fn point_velocity(
        &self,
        ws: &Workspace,
        i: usize,
        p: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let vw = &ws.vel_world[i];
        let w = ang(vw);
        (w, lin(vw) + w.cross(p))
    }

    /// Spatial acceleration of body i (body axes) from the accelerations `vdot` of
    /// [`Tree::forward_dynamics`]: `a_i = X_i a_λ + S v̇ + c_i` with `c_i = avp_i − X_i avp_λ`,
    /// i.e. `a_i = avp_i + S v̇ + X_i (a_λ − avp_λ)`.
    fn body_acceleration(&self, ws: &Workspace, i: usize) -> Sv {
        let b = &self.bodies[i];
        let vi = self.v_index[i];
        let own = ws.avp[i] + b.joint.s_times(&ws.vdot[vi..vi + b.joint.nv()]);
        match b.parent {
            Some(p) => own + ws.x_up[i].motion(&(self.body_acceleration(ws, p) - ws.avp[p])),
            None => own,
        }
    }

    /// World acceleration of the material point of body i now at the world position `p`, from
    /// the accelerations `vdot` of [`Tree::forward_dynamics`] (m/s²; the kinematic acceleration,
    /// gravity not included).
    pub fn point_acceleration(&self, ws: &Workspace, i: usize, p: &Vector3<f64>) -> Vector3<f64> {
        let aw = ws.x_world[i].inv_motion(&self.body_acceleration(ws, i));
        let (w, vp) = self.point_velocity(ws, i, p);
        lin(&aw) + ang(&aw).cross(p) + w.cross(&vp)
    }

    /// Adds the force `f` (N, world axes) applied at the world point `p` (m) to body i.
    pub fn add_world_force(
        &self,
        ws: &mut Workspace,
        i: usize,
        f: &Vector3<f64>,
        p: &Vector3<f64>,
    ) {
        let x = &ws.x_world[i];
        let fb = x.e * f;
        let pb = x.e * (p - x.r);
        ws.f_ext[i] += sv(&pb.cross(&fb), &fb);
    }

    /// Adds the torque `m` (N m, world axes) to body i.
    pub fn add_world_torque(&self, ws: &mut Workspace, i: usize, m: &Vector3<f64>) {
        let mb = ws.x_world[i].e * m;
        ws.f_ext[i] += sv(&mb, &Vector3::zeros());
    }

    /// `q̇` from `(q, v)` into `qd`.
    pub fn q_dot(&self, q: &[f64], v: &[f64], qd: &mut [f64]) {
        for (i, b) in self.bodies.iter().enumerate() {
            let (qi, vi) = (self.q_index[i], self.v_index[i]);
            match b.joint {
                JointKind::Fixed => {}
                JointKind::Revolute { .. } | JointKind::Prismatic { .. } => qd[qi] = v[vi],
                JointKind::Spherical => {
                    write_quat_rate(&q[qi..qi + 4], &v[vi..vi + 3], &mut qd[qi..qi + 4])
                }
                JointKind::Free => {
                    let r = quat(&q[qi + 3..qi + 7]);
                    let vb = Vector3::new(v[vi + 3], v[vi + 4], v[vi + 5]);
                    let rd = r * vb;
                    qd[qi..qi + 3].copy_from_slice(rd.as_slice());
                    write_quat_rate(&q[qi + 3..qi + 7], &v[vi..vi + 3], &mut qd[qi + 3..qi + 7]);
                }
            }
        }
    }

    /// Renormalises every quaternion in `q`.
    pub fn normalise(&self, q: &mut [f64]) {
        for (i, b) in self.bodies.iter().enumerate() {
            let k = match b.joint {
                JointKind::Spherical => self.q_index[i],
                JointKind::Free => self.q_index[i] + 3,
                _ => continue,
            };
            let u = quat(&q[k..k + 4]);
            q[k..k + 4].copy_from_slice(&[u.w, u.i, u.j, u.k]);
        }
    }

    /// Accelerations `v̇` (into `ws.vdot`) after [`Tree::kinematics`] and with the joint forces
    /// `ws.tau` and external forces `ws.f_ext` filled in.
    pub fn forward_dynamics(&self, ws: &mut Workspace) {
        self.bias(ws);
        self.mass_matrix(ws);
        for k in 0..self.nv {
            ws.vdot[k] = ws.tau[k] - ws.c[k];
        }
        self.factorise(&mut ws.h);
        self.solve(&ws.h, &mut ws.vdot);
        if !self.loops.is_empty() {
            self.apply_loops(ws);
        }
    }

    /// Inverse dynamics after [`Tree::kinematics`] (with `ws.f_ext` filled): the joint forces
    /// `H(q) v̇ + C(q, v)` (N m or N, one per velocity coordinate) that give the accelerations
    /// `vdot` without loop closures. An independent check of [`Tree::forward_dynamics`].
    pub fn inverse_dynamics(&self, ws: &Workspace, vdot: &[f64]) -> Vec<f64> {
        let nb = self.bodies.len();
        let a_g = sv(&Vector3::zeros(), &(-self.gravity));
        let mut a = vec![Sv::zeros(); nb];
        let mut f = vec![Sv::zeros(); nb];
        for (i, b) in self.bodies.iter().enumerate() {
            let vi = self.v_index[i];
            let sa = b.joint.s_times(&vdot[vi..vi + b.joint.nv()]);
            let c = ws.avp[i]
                - b.parent
                    .map_or(Sv::zeros(), |p| ws.x_up[i].motion(&ws.avp[p]));
            a[i] = match b.parent {
                Some(p) => ws.x_up[i].motion(&a[p]),
                None => ws.x_up[i].motion(&a_g),
            } + sa
                + c;
            let iv = self.inertia[i].apply(&ws.vel[i]);
            f[i] = self.inertia[i].apply(&a[i]) + cross_force(&ws.vel[i], &iv) - ws.f_ext[i];
        }
        let mut tau = vec![0.0; self.nv];
        for i in (0..nb).rev() {
            let b = &self.bodies[i];
            for k in 0..b.joint.nv() {
                tau[self.v_index[i] + k] = b.joint.s_dot(k, &f[i]);
            }
            if let Some(p) = b.parent {
                let fp = ws.x_up[i].inv_force(&f[i]);
                f[p] += fp;
            }
        }
        tau
    }

    /// Recursive Newton–Euler with v̇ = 0: the bias `C` (gravity, velocity products, minus the
    /// external forces) into `ws.c`. Gravity enters as a uniform upward acceleration of the
    /// world, so body i's bias acceleration is `avp_i + X_{i←world}·[0; −g]`.
    fn bias(&self, ws: &mut Workspace) {
        let a_g = sv(&Vector3::zeros(), &(-self.gravity));
        for i in 0..self.bodies.len() {
            let a = ws.avp[i] + ws.x_world[i].motion(&a_g);
            let inertia = &self.inertia[i];
            let iv = inertia.apply(&ws.vel[i]);
            ws.f[i] = inertia.apply(&a) + cross_force(&ws.vel[i], &iv) - ws.f_ext[i];
        }
        for i in (0..self.bodies.len()).rev() {
            let b = &self.bodies[i];
            let vi = self.v_index[i];
            for k in 0..b.joint.nv() {
                ws.c[vi + k] = b.joint.s_dot(k, &ws.f[i]);
            }
            if let Some(p) = b.parent {
                let fp = ws.x_up[i].inv_force(&ws.f[i]);
                ws.f[p] += fp;
            }
        }
    }

    /// Composite-rigid-body algorithm: the lower triangle of `H` into `ws.h` (row-major; only
    /// the entries `H[i][j]` with j an ancestor coordinate of i, or i itself, are written).
    fn mass_matrix(&self, ws: &mut Workspace) {
        let n = self.nv;
        ws.ic.copy_from_slice(&self.inertia);
        for i in (0..self.bodies.len()).rev() {
            if let Some(p) = self.bodies[i].parent {
                let add = ws.ic[i].to_parent(&ws.x_up[i]);
                ws.ic[p] += add;
            }
        }
        for i in 0..self.bodies.len() {
            let bi = &self.bodies[i];
            let vi = self.v_index[i];
            for k in 0..bi.joint.nv() {
                let row = (vi + k) * n;
                let mut f = ws.ic[i].apply(&bi.joint.s_col(k));
                for l in 0..=k {
                    ws.h[row + vi + l] = bi.joint.s_dot(l, &f);
                }
                let mut j = i;
                while let Some(p) = self.bodies[j].parent {
                    f = ws.x_up[j].inv_force(&f);
                    j = p;
                    let bj = &self.bodies[j];
                    let vj = self.v_index[j];
                    for l in 0..bj.joint.nv() {
                        ws.h[row + vj + l] = bj.joint.s_dot(l, &f);
                    }
                }
            }
        }
    }

    /// Sparse `H = Lᵀ L` in place (RBDA §6.5, Table 6.3): processing coordinates from the
    /// leaves up, the branch-induced sparsity of H gives no fill-in, so the cost is the sum of
    /// the squared depths instead of n³/6. A non-positive pivot (a singular mass matrix: a
    /// massless chain) is replaced by a tiny positive one so the result stays finite; the tree
    /// validation makes that unreachable for physical bodies.
    fn factorise(&self, h: &mut [f64]) {
        let (n, lambda) = (self.nv, &self.dof_parent);
        for k in (0..n).rev() {
            let d = h[k * n + k].max(1e-300).sqrt();
            h[k * n + k] = d;
            let mut i = lambda[k];
            while i != NONE {
                h[k * n + i] /= d;
                i = lambda[i];
            }
            let mut i = lambda[k];
            while i != NONE {
                let hki = h[k * n + i];
                let mut j = i;
                while j != NONE {
                    h[i * n + j] -= hki * h[k * n + j];
                    j = lambda[j];
                }
                i = lambda[i];
            }
        }
    }

    /// Solves `Lᵀ L x = b` in place with the factor of [`Tree::factorise`]: `x = L⁻¹ L⁻ᵀ b`.
    fn solve(&self, l: &[f64], b: &mut [f64]) {
        let (n, lambda) = (self.nv, &self.dof_parent);
        for i in (0..n).rev() {
            b[i] /= l[i * n + i];
            let bi = b[i];
            let mut j = lambda[i];
            while j != NONE {
                b[j] -= l[i * n + j] * bi;
                j = lambda[j];
            }
        }
        for i in 0..n {
            let mut s = b[i];
            let mut j = lambda[i];
            while j != NONE {
                s -= l[i * n + j] * b[j];
                j = lambda[j];
            }
            b[i] = s / l[i * n + i];
        }
    }

    /// World point Jacobian row contribution: adds `s·(dᵀ J_point(i, p))` to `row`, with the
    /// world motion subspace columns `s_world`.
    fn add_point_jacobian(
        &self,
        s_world: &[Sv],
        i: usize,
        p: &Vector3<f64>,
        d: &Vector3<f64>,
        s: f64,
        row: &mut [f64],
    ) {
        let mut k = Some(i);
        while let Some(j) = k {
            let b = &self.bodies[j];
            let vj = self.v_index[j];
            for c in 0..b.joint.nv() {
                let col = &s_world[vj + c];
                let vp = lin(col) + ang(col).cross(p);
                row[vj + c] += s * d.dot(&vp);
            }
            k = b.parent;
        }
    }

    /// Bias acceleration of a point (v̇ = 0, no gravity), world axes.
    fn point_bias_acceleration(&self, ws: &Workspace, i: usize, p: &Vector3<f64>) -> Vector3<f64> {
        let aw = ws.x_world[i].inv_motion(&ws.avp[i]);
        let (w, vp) = self.point_velocity(ws, i, p);
        lin(&aw) + ang(&aw).cross(p) + w.cross(&vp)
    }

    /// Projects the unconstrained accelerations onto the loop closures.
    fn apply_loops(&self, ws: &mut Workspace) {
        let (n, m) = (self.nv, self.loops.len());
        let alpha = self.baumgarte;
        for (i, b) in self.bodies.iter().enumerate() {
            let vi = self.v_index[i];
            for k in 0..b.joint.nv() {
                ws.s_world[vi + k] = ws.x_world[i].inv_motion(&b.joint.s_col(k));
            }
        }
        ws.jac.iter_mut().for_each(|x| *x = 0.0);
        for (r, l) in self.loops.iter().enumerate() {
            let pa = self.point_position(ws, l.body_a, &l.a);
            let pb = self.point_position(ws, l.body_b, &l.b);
            let d = pa - pb;
            let (_, va) = self.point_velocity(ws, l.body_a, &pa);
            let (_, vb) = self.point_velocity(ws, l.body_b, &pb);
            let dv = va - vb;
            let phi = 0.5 * (d.norm_squared() - l.length * l.length);
            let phi_dot = d.dot(&dv);
            let ab = self.point_bias_acceleration(ws, l.body_a, &pa)
                - self.point_bias_acceleration(ws, l.body_b, &pb);
            let row = &mut ws.jac[r * n..(r + 1) * n];
            self.add_point_jacobian(&ws.s_world, l.body_a, &pa, &d, 1.0, row);
            self.add_point_jacobian(&ws.s_world, l.body_b, &pb, &d, -1.0, row);
            ws.gamma[r] =
                -dv.norm_squared() - d.dot(&ab) - 2.0 * alpha * phi_dot - alpha * alpha * phi;
            ws.loop_phi[r] = phi;
        }
        // X = H⁻¹ Jᵀ (column r of X in hinv_jt[r*n..]).
        for r in 0..m {
            ws.hinv_jt[r * n..(r + 1) * n].copy_from_slice(&ws.jac[r * n..(r + 1) * n]);
            self.solve(&ws.h, &mut ws.hinv_jt[r * n..(r + 1) * n]);
        }
        // A λ = γ − J v̇₀ with A = J X (m × m, small and positive definite: dense Cholesky).
        for r in 0..m {
            let jr = &ws.jac[r * n..(r + 1) * n];
            ws.lambda[r] = ws.gamma[r] - dot(jr, &ws.vdot);
            for c in 0..m {
                ws.schur[r * m + c] = dot(jr, &ws.hinv_jt[c * n..(c + 1) * n]);
            }
        }
        cholesky_in_place(&mut ws.schur, m);
        cholesky_solve(&ws.schur, m, &mut ws.lambda);
        for r in 0..m {
            let lam = ws.lambda[r];
            for k in 0..n {
                ws.vdot[k] += ws.hinv_jt[r * n + k] * lam;
            }
        }
    }

    /// Loop-closure residuals Φ of the last evaluation (m²).
    pub fn loop_residuals<'a>(&self, ws: &'a Workspace) -> &'a [f64] {
        &ws.loop_phi
    }

    /// Kinetic energy `½ vᵀ H v` (J) after [`Tree::kinematics`] (from the body velocities).
    pub fn kinetic_energy(&self, ws: &Workspace) -> f64 {
        (0..self.bodies.len())
            .map(|i| 0.5 * ws.vel[i].dot(&self.inertia[i].apply(&ws.vel[i])))
            .sum()
    }

    /// Gravitational potential energy `−Σ m g·c` (J) after [`Tree::kinematics`].
    pub fn potential_energy(&self, ws: &Workspace) -> f64 {
        self.bodies
            .iter()
            .enumerate()
            .map(|(i, b)| {
                -b.inertia.mass
                    * self
                        .gravity
                        .dot(&self.point_position(ws, i, &b.inertia.com))
            })
            .sum()
    }

    /// Linear momentum (kg m/s) and angular momentum about the world origin (kg m²/s), world.
    pub fn momentum(&self, ws: &Workspace) -> (Vector3<f64>, Vector3<f64>) {
        let mut h = Sv::zeros();
        for i in 0..self.bodies.len() {
            let hb = self.inertia[i].apply(&ws.vel[i]);
            h += ws.x_world[i].inv_force(&hb);
        }
        (lin(&h), ang(&h))
    }

    /// Centre of mass of the whole tree (m, world) after [`Tree::kinematics`].
    pub fn centre_of_mass(&self, ws: &Workspace) -> Vector3<f64> {
        let mut s = Vector3::zeros();
        for (i, b) in self.bodies.iter().enumerate() {
            s += self.point_position(ws, i, &b.inertia.com) * b.inertia.mass;
        }
        s / self.mass()
    }
}

fn write_quat_rate(q: &[f64], w: &[f64], out: &mut [f64]) {
    let qq = Quaternion::new(q[0], q[1], q[2], q[3]);
    let d = quaternion_rate(&qq, &Vector3::new(w[0], w[1], w[2]), QUAT_LAMBDA);
    out.copy_from_slice(&[d.w, d.i, d.j, d.k]);
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// In-place dense Cholesky `A = L Lᵀ` of a small symmetric positive definite row-major
/// `n × n` matrix (the loop closures' Schur complement; the lower triangle receives L). A
/// non-positive pivot (redundant closures) is replaced by a tiny positive one.
fn cholesky_in_place(a: &mut [f64], n: usize) {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        let d = d.max(1e-300).sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
}

/// Solves `L Lᵀ x = b` in place with the factor of [`cholesky_in_place`].
fn cholesky_solve(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * n + k] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}
