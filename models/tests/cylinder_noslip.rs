//! The no-slip Newton–Euler model against an independent Lagrange formulation, plus the
//! closed-leg reduction (inertia about the contact point, constant coast-down deceleration).
//!
//! The Lagrange side uses generalised coordinates q = (θ, γ_1..γ_4), absolute CoM positions
//! coded here from the hinge/arm data only, Jacobians coded separately (and checked against
//! complex-step derivatives of the positions), the mass matrix `M(q) = Σ m JᵀJ + I wᵀw`, and
//! exact complex-step derivatives for `∂M/∂θ`, `dM/dt` and `∂V/∂θ`:
//! `Σ_k M_θk q̈_k + Σ_k Ṁ_θk q̇_k − ½ q̇ᵀ ∂_θM q̇ + ∂_θV = Rw·F_R,x`.

use nalgebra::Complex;
use trrex_models::cylinder::geometry::{Geometry, Hand, LegMotion};
use trrex_models::cylinder::noslip::NoSlip;
use trrex_models::params::Rover;
use trrex_models::terrain::Surface;

type C = Complex<f64>;
const H: f64 = 1e-30;

#[derive(Clone, Copy)]
struct V2(C, C);
impl V2 {
    fn add(self, o: V2) -> V2 {
        V2(self.0 + o.0, self.1 + o.1)
    }
    fn scale(self, k: C) -> V2 {
        V2(self.0 * k, self.1 * k)
    }
    fn rot(self, a: C) -> V2 {
        let (s, c) = (a.sin(), a.cos());
        V2(c * self.0 - s * self.1, s * self.0 + c * self.1)
    }
    fn perp(self) -> V2 {
        V2(-self.1, self.0)
    }
    fn dot(self, o: V2) -> C {
        self.0 * o.0 + self.1 * o.1
    }
}

fn c(x: f64) -> C {
    C::new(x, 0.0)
}
fn v(a: nalgebra::Vector2<f64>) -> V2 {
    V2(c(a.x), c(a.y))
}

/// Body CoM positions (chassis, then legs) for complex coordinates q.
fn positions(g: &Geometry, q: &[C; 5]) -> [V2; 5] {
    let pb = V2(q[0] * g.rw, c(-g.rw));
    let mut p = [pb; 5];
    for j in 0..4 {
        let rho = v(g.hinge[j]).add(v(g.arm[j]).rot(q[j + 1] * g.sigma));
        p[j + 1] = pb.add(rho.rot(q[0]));
    }
    p
}

/// Translational Jacobians ∂p_i/∂q_k, coded by hand.
fn jacobians(g: &Geometry, q: &[C; 5]) -> [[V2; 5]; 5] {
    let zero = V2(c(0.0), c(0.0));
    let mut jac = [[zero; 5]; 5];
    let db = V2(c(g.rw), c(0.0));
    jac[0][0] = db;
    for j in 0..4 {
        let d = v(g.arm[j]).rot(q[j + 1] * g.sigma);
        let rho = v(g.hinge[j]).add(d);
        jac[j + 1][0] = db.add(rho.rot(q[0]).perp());
        jac[j + 1][j + 1] = d.perp().rot(q[0]).scale(c(g.sigma));
    }
    jac
}

fn masses(g: &Geometry) -> ([f64; 5], [f64; 5]) {
    (
        [g.m, g.ml, g.ml, g.ml, g.ml],
        [g.izb, g.izc, g.izc, g.izc, g.izc],
    )
}

/// Angular-velocity Jacobian of body i w.r.t. q_k.
fn w_jac(g: &Geometry, i: usize, k: usize) -> f64 {
    match (i, k) {
        (_, 0) => 1.0,
        (i, k) if i == k => g.sigma,
        _ => 0.0,
    }
}

fn mass_matrix(g: &Geometry, q: &[C; 5]) -> [[C; 5]; 5] {
    let jac = jacobians(g, q);
    let (m, iz) = masses(g);
    let mut mm = [[c(0.0); 5]; 5];
    for (a, row) in mm.iter_mut().enumerate() {
        for (b, e) in row.iter_mut().enumerate() {
            for i in 0..5 {
                *e += jac[i][a].dot(jac[i][b]) * m[i] + c(iz[i] * w_jac(g, i, a) * w_jac(g, i, b));
            }
        }
    }
    mm
}

fn potential(g: &Geometry, s: &Surface, q: &[C; 5]) -> C {
    let gr = s.gravity();
    let gv = V2(c(gr[0]), c(gr[1]));
    let (m, _) = masses(g);
    positions(g, q)
        .iter()
        .zip(m)
        .map(|(p, mi)| -p.dot(gv) * mi)
        .sum()
}

fn shift(q: &[f64; 5], dir: &[f64; 5]) -> [C; 5] {
    std::array::from_fn(|k| C::new(q[k], H * dir[k]))
}

/// θ̈ from the Lagrange equation of θ (see module docs).
fn lagrange_theta_ddot(model: &NoSlip, theta: f64, omega: f64, legs: &LegMotion) -> f64 {
    let g = &model.geom;
    let q = [
        theta,
        legs.gamma[0],
        legs.gamma[1],
        legs.gamma[2],
        legs.gamma[3],
    ];
    let qd = [
        omega,
        legs.gamma_dot[0],
        legs.gamma_dot[1],
        legs.gamma_dot[2],
        legs.gamma_dot[3],
    ];
    let qdd_legs = legs.gamma_ddot;
    let qc = shift(&q, &[0.0; 5]);
    let mm = mass_matrix(g, &qc);
    let m_dot = mass_matrix(g, &shift(&q, &qd)); // Im / H = dM/dt
    let e0 = [1.0, 0.0, 0.0, 0.0, 0.0];
    let m_th = mass_matrix(g, &shift(&q, &e0));
    let v_th = potential(g, &model.surface, &shift(&q, &e0)).im / H;
    let mut rest = v_th;
    for k in 0..5 {
        rest += m_dot[0][k].im / H * qd[k];
        if k > 0 {
            rest += mm[0][k].re * qdd_legs[k - 1];
        }
        for l in 0..5 {
            rest -= 0.5 * qd[k] * m_th[k][l].im / H * qd[l];
        }
    }
    // Normal force from Newton's law (y row), a_i = J_i q̈ + J̇_i q̇; affine in θ̈.
    let jac = jacobians(g, &qc);
    let jac_dot = jacobians(g, &shift(&q, &qd));
    let (m, _) = masses(g);
    let gy = model.surface.gravity()[1];
    let (mut n0, mut n1) = (g.total_mass() * gy, 0.0);
    for i in 0..5 {
        let mut ay0 = 0.0;
        for k in 0..5 {
            ay0 += jac_dot[i][k].1.im / H * qd[k];
            if k > 0 {
                ay0 += jac[i][k].1.re * qdd_legs[k - 1];
            }
        }
        n0 -= m[i] * ay0;
        n1 -= m[i] * jac[i][0].1.re;
    }
    let s = model.surface.crr * (omega / model.theta_dot_trigger).tanh();
    // M_θθ θ̈ + rest = −Rw s (n0 + n1 θ̈)
    let rw = g.rw;
    -(rest + rw * s * n0) / (mm[0][0].re + rw * s * n1)
}

/// Deterministic pseudo-random numbers in [0, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

fn model(rover: &str, hand: Hand, crr: f64, beta: f64) -> NoSlip {
    let surface = Surface {
        g: 9.81,
        crr,
        mu_s: 0.5,
        beta,
    };
    NoSlip::new(
        Geometry::new(&Rover::builtin(rover).unwrap(), hand),
        surface,
    )
}

#[test]
fn jacobians_match_complex_step_of_positions() {
    let g = Geometry::new(&Rover::builtin("C").unwrap(), Hand::Right);
    let q = [0.7, 0.2, 0.9, 0.0, 1.3];
    let jac = jacobians(&g, &shift(&q, &[0.0; 5]));
    for k in 0..5 {
        let mut e = [0.0; 5];
        e[k] = 1.0;
        let p = positions(&g, &shift(&q, &e));
        for i in 0..5 {
            assert!((p[i].0.im / H - jac[i][k].0.re).abs() < 1e-14);
            assert!((p[i].1.im / H - jac[i][k].1.re).abs() < 1e-14);
        }
    }
}

#[test]
fn newton_euler_equals_lagrange_on_random_states() {
    let mut rng = Lcg(42);
    let mut worst: f64 = 0.0;
    for n in 0..400 {
        let rover = ["A", "B", "C", "candidate2"][n % 4];
        let hand = if n % 2 == 0 { Hand::Right } else { Hand::Left };
        let m = model(rover, hand, rng.range(0.0, 0.1), rng.range(-0.3, 0.3));
        let mut legs = LegMotion::default();
        for j in 0..4 {
            legs.gamma[j] = rng.range(0.0, 1.6);
            legs.gamma_dot[j] = rng.range(-5.0, 5.0);
            legs.gamma_ddot[j] = rng.range(-40.0, 40.0);
        }
        let (theta, omega) = (rng.range(-10.0, 10.0), rng.range(-6.0, 6.0));
        let ne = m.dynamics(theta, omega, &legs).theta_ddot;
        let la = lagrange_theta_ddot(&m, theta, omega, &legs);
        let err = (ne - la).abs() / (1.0 + la.abs());
        worst = worst.max(err);
        assert!(err < 1e-9, "state {n}: NE {ne} vs Lagrange {la}");
    }
    eprintln!("worst relative NE-Lagrange difference: {worst:e}");
}

#[test]
fn closed_legs_reduce_to_rolling_disk_about_the_contact_point() {
    for rover in ["A", "B", "C"] {
        let m = model(rover, Hand::Right, 0.0175, 0.05);
        let g = &m.geom;
        let r2 = g.leg_com_chassis(0, 0.0).norm_squared();
        let i_p = g.izb + 4.0 * (g.izc + g.ml * r2) + g.total_mass() * g.rw * g.rw;
        let s = m.surface;
        for omega in [0.5, 3.0, -2.0] {
            for theta in [0.0, 0.4, 2.0] {
                let d = m.dynamics(theta, omega, &LegMotion::default());
                let sign = (omega / m.theta_dot_trigger).tanh();
                let expect =
                    -g.total_mass() * s.g * g.rw * (s.beta.sin() + s.crr * sign * s.beta.cos())
                        / i_p;
                assert!((d.theta_ddot - expect).abs() < 1e-12 * expect.abs().max(1.0));
                // Normal force: weight component plus the centripetal part is zero (balanced).
                assert!((d.f_n - g.total_mass() * s.g * s.beta.cos()).abs() < 1e-9);
            }
        }
    }
}

#[test]
fn an_opening_leg_ahead_of_the_contact_drives_rolling_forward() {
    // A leg in the front-upper quadrant swinging open shifts the CoM toward +x: θ̈ > 0 at rest.
    let m = model("B", Hand::Right, 0.0, 0.0);
    let g = &m.geom;
    for theta in [0.0, 0.5, 1.0, 1.5] {
        let mut legs = LegMotion::default();
        // choose the leg whose CoM is in the upper-front quadrant (x > 0, y < 0 in ground frame)
        let j = (0..4)
            .find(|&j| {
                let r = g.leg_state(j, theta, 0.0, &legs).r;
                r.x > 0.0 && r.y < 0.0
            })
            .unwrap();
        legs.gamma[j] = 0.6;
        let d = m.dynamics(theta, 0.0, &legs);
        let com_x = g.leg_state(j, theta, 0.0, &legs).r.x
            - g.leg_state(j, theta, 0.0, &LegMotion::default()).r.x;
        assert_eq!(d.theta_ddot > 0.0, com_x > 0.0, "theta {theta}");
    }
}
