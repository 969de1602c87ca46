//! An independent formulation of the same dynamics, for checking [`super::dynamics`]: the
//! momentum balances of the nine bodies about the terrain origin O (a fixed point), with the
//! time derivatives of the momenta taken by complex-step differentiation.
//!
//! Nothing of the Newton–Euler derivation is reused: no relative accelerations `b_j`, no Euler
//! terms `ω × Iω`, no parallel-axis sums, no elimination. Only the body layout (hinges, axes,
//! arms, principal frames) and the first-order velocity of a point of a rigid body are shared.
//!
//! With the configuration `c = (r_B, q, γ)` and the velocities `u = (v_B, ω, γ̇)`, the linear and
//! angular momenta about O,
//!
//! `P(c, u) = Σ_i m_i v_i`,  `H(c, u) = Σ_i (R_i J_i R_iᵀ ω_i + m_i r_i × v_i)`,
//!
//! are linear in `u`, so along a motion `d/dt P = ∂_c P · ċ + P(c, u̇)` with `ċ = (v_B, ½ q ⊗ ω, γ̇)`
//! and `u̇ = (v̇_B, ω̇, γ̈)`. The first term is one complex step `Im P(c + i h ċ, u)/h` (exact to
//! rounding for h = 1e-30, since P is analytic in c), the second is linear in the unknown
//! accelerations. The balances
//!
//! `d/dt P = m_t g + F_c + F_R`,  `d/dt H = Σ_i r_i × m_i g + r_c × F_c + r_B × F_R`
//!
//! (contact force `F_c` at the contact point `r_c`, rolling resistance `F_R = −Crr F_N ŝ`
//! through B), with the no-slip constraint `v̇_B = R (C ω̇) × n` or the slip law `F_c = F_N (n −
//! mu_k t̂)` with `n·v̇_B = 0`, are then solved as one dense linear system (6×6 or 7×7).
//!
//! It is about 20 times slower than the Newton–Euler model and is used by the tests only.

use super::dynamics::{rolling_direction, rotation, ContactMode, State, POS, QUAT, SLIP_SEED};
use super::geometry::{Geometry, LegMotion, LEGS, M3, V3};
use super::ground::ContactSite;
use nalgebra::{Complex, DMatrix, DVector, Matrix3, Vector3, Vector4};

type C = Complex<f64>;
type V3c = Vector3<C>;
type M3c = Matrix3<C>;
const H: f64 = 1e-30;

fn lift(v: &V3) -> V3c {
    v.map(|x| C::new(x, 0.0))
}
fn lift_m(m: &M3) -> M3c {
    m.map(|x| C::new(x, 0.0))
}
fn re(v: &V3c) -> V3 {
    v.map(|x| x.re)
}
fn im(v: &V3c) -> V3 {
    v.map(|x| x.im)
}

fn skew_c(v: &V3c) -> M3c {
    let z = C::new(0.0, 0.0);
    M3c::new(z, -v.z, v.y, v.z, z, -v.x, -v.y, v.x, z)
}

fn rot_c(k: &V3, angle: C) -> M3c {
    let kx = skew_c(&lift(k));
    M3c::identity() + kx * angle.sin() + kx * kx * (C::new(1.0, 0.0) - angle.cos())
}

fn quat_rot_c(q: &Vector4<C>) -> M3c {
    let nrm = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let (q0, q1, q2, q3) = (q[0] / nrm, q[1] / nrm, q[2] / nrm, q[3] / nrm);
    let two = C::new(2.0, 0.0);
    M3c::new(
        q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3,
        two * (q1 * q2 - q0 * q3),
        two * (q1 * q3 + q0 * q2),
        two * (q1 * q2 + q0 * q3),
        q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3,
        two * (q2 * q3 - q0 * q1),
        two * (q1 * q3 - q0 * q2),
        two * (q2 * q3 + q0 * q1),
        q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3,
    )
}

/// Configuration (possibly complex-perturbed).
struct Config {
    r_b: V3c,
    q: Vector4<C>,
    gamma: [C; LEGS],
}

/// Velocities (or, by linearity, accelerations).
struct Rates {
    v_b: V3c,
    w: V3c,
    gamma_dot: [C; LEGS],
}

/// Positions, velocities, world inertias, angular velocities and masses of the nine bodies.
struct Bodies {
    r: [V3c; LEGS + 1],
    v: [V3c; LEGS + 1],
    inertia: [M3c; LEGS + 1],
    w: [V3c; LEGS + 1],
    m: [f64; LEGS + 1],
}

fn bodies(g: &Geometry, c: &Config, u: &Rates) -> Bodies {
    let rot = quat_rot_c(&c.q);
    let w_world = rot * u.w;
    let mut out = Bodies {
        r: [c.r_b; LEGS + 1],
        v: [u.v_b; LEGS + 1],
        inertia: [rot * lift_m(&g.chassis_inertia) * rot.transpose(); LEGS + 1],
        w: [w_world; LEGS + 1],
        m: [g.ml; LEGS + 1],
    };
    out.m[0] = g.m;
    for (j, leg) in g.legs.iter().enumerate() {
        let qj = rot_c(&leg.axis, c.gamma[j]);
        let arm = qj * lift(&leg.arm);
        let rho = lift(&leg.hinge) + arm;
        let k = lift(&leg.axis);
        // velocity of a point of the leg relative to B (chassis frame): γ̇ k × arm
        let rho_dot = k.cross(&arm) * u.gamma_dot[j];
        out.r[j + 1] = c.r_b + rot * rho;
        out.v[j + 1] = u.v_b + rot * (u.w.cross(&rho) + rho_dot);
        let frame = rot * qj * lift_m(&leg.frame);
        // closed-leg principal inertia, recovered in the leg frame
        let principal = lift_m(&(leg.frame.transpose() * leg.inertia * leg.frame));
        out.inertia[j + 1] = frame * principal * frame.transpose();
        out.w[j + 1] = rot * (u.w + k * u.gamma_dot[j]);
    }
    out
}

fn momenta(b: &Bodies) -> (V3c, V3c) {
    let mut p = V3c::zeros();
    let mut h = V3c::zeros();
    for i in 0..=LEGS {
        let m = C::new(b.m[i], 0.0);
        p += b.v[i] * m;
        h += b.inertia[i] * b.w[i] + b.r[i].cross(&(b.v[i] * m));
    }
    (p, h)
}

fn config(y: &State, legs: &LegMotion) -> Config {
    Config {
        r_b: lift(&y.fixed_rows::<3>(POS).into()),
        q: y.fixed_rows::<4>(QUAT).map(|x| C::new(x, 0.0)),
        gamma: legs.gamma.map(|x| C::new(x, 0.0)),
    }
}

fn rates(v_b: V3, w: V3, gamma_dot: &[f64; LEGS]) -> Rates {
    Rates {
        v_b: lift(&v_b),
        w: lift(&w),
        gamma_dot: gamma_dot.map(|x| C::new(x, 0.0)),
    }
}

/// Accelerations and forces from the momentum balances (same meaning as
/// [`super::dynamics::Solution`]; no constraint stabilisation). `None` if the system is
/// singular.
pub fn solve(
    g: &Geometry,
    y: &State,
    g_o: &V3,
    site: &ContactSite,
    legs: &LegMotion,
    mode: ContactMode,
) -> Option<super::dynamics::Solution> {
    let v_b: V3 = y.fixed_rows::<3>(super::dynamics::VEL).into();
    let w: V3 = y.fixed_rows::<3>(super::dynamics::OMEGA).into();
    let q: Vector4<f64> = y.fixed_rows::<4>(QUAT).into();
    let rot = rotation(&(q / q.norm()));
    let qd = super::dynamics::quaternion_rate(&q, &w, 0.0);
    let c0 = config(y, legs);
    let u = rates(v_b, w, &legs.gamma_dot);
    // ∂_c (P, H) · ċ by one complex step
    let cp = Config {
        r_b: c0.r_b + lift(&v_b) * C::new(0.0, H),
        q: c0.q + qd.map(|x| C::new(0.0, x * H)),
        gamma: std::array::from_fn(|j| c0.gamma[j] + C::new(0.0, legs.gamma_dot[j] * H)),
    };
    let (pc, hc) = momenta(&bodies(g, &cp, &u));
    let (dp0, dh0) = (im(&pc) / H, im(&hc) / H);
    // + (P, H)(c, (0, 0, γ̈)); then the columns for v̇_B and ω̇
    let at = |v: V3, wd: V3, gdd: &[f64; LEGS]| {
        let (p, h) = momenta(&bodies(g, &c0, &rates(v, wd, gdd)));
        (re(&p), re(&h))
    };
    let (pg, hg) = at(V3::zeros(), V3::zeros(), &legs.gamma_ddot);
    let zero = [0.0; LEGS];
    let mut a_p = M3::zeros();
    let mut a_h = M3::zeros();
    let mut b_p = M3::zeros();
    let mut b_h = M3::zeros();
    for k in 0..3 {
        let e = V3::ith(k, 1.0);
        let (p, h) = at(e, V3::zeros(), &zero);
        a_p.set_column(k, &p);
        a_h.set_column(k, &h);
        let (p, h) = at(V3::zeros(), e, &zero);
        b_p.set_column(k, &p);
        b_h.set_column(k, &h);
    }
    let bod = bodies(g, &c0, &u);
    let mt = g.total_mass();
    let mut gravity_moment = V3::zeros();
    for i in 0..=LEGS {
        gravity_moment += re(&bod.r[i]).cross(&(g_o * bod.m[i]));
    }
    let n = site.normal;
    let r_b = re(&c0.r_b);
    let r_c = r_b - n * g.radius;
    let crr = site.material.crr;
    let s_hat = rolling_direction(&(v_b - n * n.dot(&v_b)));
    let p_rhs = g_o * mt - dp0 - pg;
    let h_rhs = gravity_moment - dh0 - hg;
    let rcx = super::geometry::skew(&r_c);
    let rbx = super::geometry::skew(&r_b);
    match mode {
        ContactMode::Stick => {
            // unknowns x = (ω̇ (3), F_c (3)); v̇_B = R (C ω̇) × n = −R [n]× C ω̇
            let vd = -super::geometry::skew(&n) * rot * g.radius;
            let mut m = DMatrix::zeros(6, 6);
            let lp = a_p * vd + b_p;
            let lh = a_h * vd + b_h;
            // F_R = −Crr (n·F_c) ŝ  ⇒  P: −F_c + Crr ŝ nᵀ F_c ;  H: −r_c × F_c + Crr (r_B × ŝ) nᵀ F_c
            let fp = -M3::identity() + s_hat * n.transpose() * crr;
            let fh = -rcx + rbx * s_hat * n.transpose() * crr;
            m.view_mut((0, 0), (3, 3)).copy_from(&lp);
            m.view_mut((0, 3), (3, 3)).copy_from(&fp);
            m.view_mut((3, 0), (3, 3)).copy_from(&lh);
            m.view_mut((3, 3), (3, 3)).copy_from(&fh);
            let rhs = DVector::from_iterator(6, p_rhs.iter().chain(h_rhs.iter()).copied());
            let x = m.lu().solve(&rhs)?;
            let w_dot = V3::new(x[0], x[1], x[2]);
            let f_c = V3::new(x[3], x[4], x[5]);
            let f_n = n.dot(&f_c);
            Some(super::dynamics::Solution {
                v_dot: vd * w_dot,
                w_dot,
                f_n,
                f_fr: f_c - n * f_n,
                f_rr: -s_hat * (crr * f_n),
                v_contact: v_b + rot * w.cross(&(-(rot.transpose() * n) * g.radius)),
            })
        }
        ContactMode::Slip { seed } => {
            // unknowns x = (v̇_B (3), ω̇ (3), F_N); n·v̇_B = 0
            let r_p_b = -(rot.transpose() * n) * g.radius;
            let v_p = v_b + rot * w.cross(&r_p_b);
            let v_pt = v_p - n * n.dot(&v_p);
            let t_hat = (v_pt + seed * SLIP_SEED).normalize();
            let e = n - t_hat * site.material.mu_k;
            let fp = -(e - s_hat * crr);
            let fh = -(rcx * e) + rbx * s_hat * crr;
            let mut m = DMatrix::zeros(7, 7);
            m.view_mut((0, 0), (3, 3)).copy_from(&a_p);
            m.view_mut((0, 3), (3, 3)).copy_from(&b_p);
            m.view_mut((0, 6), (3, 1)).copy_from(&fp);
            m.view_mut((3, 0), (3, 3)).copy_from(&a_h);
            m.view_mut((3, 3), (3, 3)).copy_from(&b_h);
            m.view_mut((3, 6), (3, 1)).copy_from(&fh);
            m.view_mut((6, 0), (1, 3)).copy_from(&n.transpose());
            let rhs =
                DVector::from_iterator(7, p_rhs.iter().chain(h_rhs.iter()).copied().chain([0.0]));
            let x = m.lu().solve(&rhs)?;
            let f_n = x[6];
            Some(super::dynamics::Solution {
                v_dot: V3::new(x[0], x[1], x[2]),
                w_dot: V3::new(x[3], x[4], x[5]),
                f_n,
                f_fr: -t_hat * (site.material.mu_k * f_n),
                f_rr: -s_hat * (crr * f_n),
                v_contact: v_p,
            })
        }
    }
}

/// Mechanical energy, kinetic plus gravitational potential (J), from the absolute body
/// velocities (gravity `g_o`, terrain frame).
pub fn energy(g: &Geometry, y: &State, g_o: &V3, legs: &LegMotion) -> f64 {
    let v_b: V3 = y.fixed_rows::<3>(super::dynamics::VEL).into();
    let w: V3 = y.fixed_rows::<3>(super::dynamics::OMEGA).into();
    let b = bodies(g, &config(y, legs), &rates(v_b, w, &legs.gamma_dot));
    let mut e = 0.0;
    for i in 0..=LEGS {
        let (v, wi, ii, r) = (
            re(&b.v[i]),
            re(&b.w[i]),
            b.inertia[i].map(|x| x.re),
            re(&b.r[i]),
        );
        e += 0.5 * b.m[i] * v.norm_squared() + 0.5 * wi.dot(&(ii * wi)) - b.m[i] * g_o.dot(&r);
    }
    e
}

/// Total linear and angular momentum about the terrain origin (N s, N m s), for tests.
pub fn momentum(g: &Geometry, y: &State, legs: &LegMotion) -> (V3, V3) {
    let v_b: V3 = y.fixed_rows::<3>(super::dynamics::VEL).into();
    let w: V3 = y.fixed_rows::<3>(super::dynamics::OMEGA).into();
    let (p, h) = momenta(&bodies(
        g,
        &config(y, legs),
        &rates(v_b, w, &legs.gamma_dot),
    ));
    (re(&p), re(&h))
}
