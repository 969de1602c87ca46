//! The Newton–Euler model of the sphere (`dynamics`) against the independent momentum
//! formulation (`momentum`: momentum balances about the terrain origin with complex-step time
//! derivatives), on random states, slopes and leg motions, in both contact modes; and the
//! structure of the no-slip equations (the system's inertia about the contact point).

use nalgebra::Vector4;
use trrex_models::sphere::dynamics::{self, ContactMode, Frame, State};
use trrex_models::sphere::geometry::{skew, Geometry, LegMotion, V3};
use trrex_models::sphere::ground::{Ground, Plane};
use trrex_models::sphere::momentum;
use trrex_models::sphere::params::{Environment, SphereRover, DESIGNS};

/// A small deterministic generator (uniform in [−1, 1)).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// A random state touching the plane; rolling without slip if `stick`.
fn random_state(g: &Geometry, rng: &mut Lcg, stick: bool) -> State {
    let mut q = Vector4::new(rng.next(), rng.next(), rng.next(), rng.next());
    q /= q.norm();
    let w = V3::new(rng.next(), rng.next(), rng.next()) * 2.0;
    let c = dynamics::rotation(&q);
    let mut v = V3::new(rng.next(), rng.next(), 0.0);
    if stick {
        v = (c * w).cross(&V3::z()) * g.radius;
    }
    let mut y = State::zeros();
    y.fixed_rows_mut::<3>(0)
        .copy_from(&V3::new(rng.next(), rng.next(), g.radius));
    y.fixed_rows_mut::<3>(3).copy_from(&v);
    y.fixed_rows_mut::<4>(6).copy_from(&q);
    y.fixed_rows_mut::<3>(10).copy_from(&w);
    y
}

#[test]
fn newton_euler_equals_the_momentum_balance() {
    let mut rng = Lcg(7);
    let mut worst: f64 = 0.0;
    for (k, design) in DESIGNS.iter().enumerate() {
        let g = Geometry::new(&SphereRover::design(design).unwrap());
        let env = Environment {
            g: 3.711,
            crr: [0.0, 0.05, 0.1][k % 3],
            mu_s: 0.3,
            mu_k: 0.24,
            beta: 0.3 * rng.next(),
        };
        let plane = Plane::new(env);
        for trial in 0..12 {
            let stick = trial % 2 == 0;
            let y = random_state(&g, &mut rng, stick);
            let legs = LegMotion {
                gamma: std::array::from_fn(|_| 1.0 * (rng.next() + 1.0)),
                gamma_dot: std::array::from_fn(|_| 3.0 * rng.next()),
                gamma_ddot: std::array::from_fn(|_| 20.0 * rng.next()),
            };
            let site = plane.under(&y.fixed_rows::<3>(0).into(), g.radius);
            let f = Frame::new(&y, &site, g.radius);
            let poses = std::array::from_fn(|j| g.pose(j, legs.gamma[j]));
            let seed = V3::new(rng.next(), rng.next(), 0.0).normalize();
            let mode = if stick {
                ContactMode::Stick
            } else {
                ContactMode::Slip { seed }
            };
            let a = g
                .solve(&f, &plane.gravity(), &site, &poses, &legs, mode, 0.0)
                .unwrap();
            let b = momentum::solve(&g, &y, &plane.gravity(), &site, &legs, mode).unwrap();
            let rel = |x: V3, y: V3| (x - y).norm() / (1.0 + y.norm());
            for d in [
                rel(a.v_dot, b.v_dot),
                rel(a.w_dot, b.w_dot),
                (a.f_n - b.f_n).abs() / (1.0 + b.f_n.abs()),
                rel(a.f_fr, b.f_fr),
                rel(a.f_rr, b.f_rr),
            ] {
                worst = worst.max(d);
            }
            if stick {
                assert!((a.v_contact).norm() < 1e-12, "no-slip state");
            }
        }
    }
    eprintln!("Newton–Euler vs momentum balance: worst relative difference {worst:.1e}");
    assert!(worst < 1e-10, "{worst:e}");
}

/// Without rolling resistance the no-slip matrix is the inertia of the whole system about the
/// contact point: symmetric, positive definite, and `I_B,sys + m_t(|r|² 1 − r rᵀ)` for closed
/// (balanced) legs.
#[test]
fn the_no_slip_matrix_is_the_inertia_about_the_contact_point() {
    let g = Geometry::new(&SphereRover::table_4_1());
    let poses = std::array::from_fn(|j| g.pose(j, 0.0));
    let sums = g.leg_sums(&V3::zeros(), &poses, &LegMotion::default());
    assert!(sums.s.norm() < 1e-15, "balanced");
    let r_p = V3::new(0.3, -0.2, -0.1).normalize() * g.radius;
    let (ml, mt) = (g.ml, g.total_mass());
    let (sx, rx) = (skew(&sums.s), skew(&r_p));
    let k = rx * mt - sx * ml;
    let lhs = sx * rx * ml + sums.i_sys - rx * k;
    let expected = sums.i_sys
        + (nalgebra::Matrix3::identity() * r_p.norm_squared() - r_p * r_p.transpose()) * mt;
    assert!((lhs - expected).norm() < 1e-12 * expected.norm());
    assert!((lhs - lhs.transpose()).norm() < 1e-12);
    assert!(lhs.symmetric_eigenvalues().iter().all(|&e| e > 0.0));
}

/// The dissertation's plane (its terrain frame, gravity turned by the slope) and the shared
/// world-frame terrain (a `PlaneTerrain` rising by β, gravity vertical) are the same physics:
/// accelerations and forces agree once turned into one frame.
#[test]
fn the_shared_terrain_gives_the_same_dynamics_as_the_dissertation_plane() {
    use trrex_models::sphere::ground::OnTerrain;
    use trrex_models::terrain::{Material, PlaneTerrain};
    let g = Geometry::new(&SphereRover::table_4_1());
    let beta = 0.25;
    let env = Environment {
        g: 3.711,
        crr: 0.05,
        mu_s: 0.3,
        mu_k: 0.24,
        beta,
    };
    let plane = Plane::new(env);
    let material = Material {
        mu_s: 0.3,
        mu_d: 0.24,
        crr: 0.05,
        ..Material::lunar_regolith()
    };
    let world = OnTerrain {
        terrain: PlaneTerrain::slope(0.0, beta, 0.0, material),
        g: 3.711,
    };
    // O → W: turn about y by −β
    let turn = nalgebra::UnitQuaternion::from_axis_angle(&V3::y_axis(), -beta);
    let r_wo = turn.to_rotation_matrix().into_inner();
    let mut rng = Lcg(11);
    for trial in 0..6 {
        let stick = trial % 2 == 0;
        let y_o = random_state(&g, &mut rng, stick);
        let mut y_w = y_o;
        let r: V3 = y_o.fixed_rows::<3>(0).into();
        let v: V3 = y_o.fixed_rows::<3>(3).into();
        y_w.fixed_rows_mut::<3>(0).copy_from(&(r_wo * r));
        y_w.fixed_rows_mut::<3>(3).copy_from(&(r_wo * v));
        let q = dynamics::quaternion(&y_o.fixed_rows::<4>(6).into());
        let qw = turn.quaternion() * q;
        y_w.fixed_rows_mut::<4>(6)
            .copy_from(&Vector4::new(qw.w, qw.i, qw.j, qw.k));
        let legs = LegMotion {
            gamma: std::array::from_fn(|_| rng.next() + 1.0),
            gamma_dot: std::array::from_fn(|_| rng.next()),
            gamma_ddot: std::array::from_fn(|_| 5.0 * rng.next()),
        };
        let poses = std::array::from_fn(|j| g.pose(j, legs.gamma[j]));
        let seed = V3::x();
        let (mode_o, mode_w) = if stick {
            (ContactMode::Stick, ContactMode::Stick)
        } else {
            (
                ContactMode::Slip { seed },
                ContactMode::Slip { seed: r_wo * seed },
            )
        };
        let solve = |gr: &dyn Ground, y: &State, mode| {
            let site = gr.under(&y.fixed_rows::<3>(0).into(), g.radius);
            let f = Frame::new(y, &site, g.radius);
            g.solve(&f, &gr.gravity(), &site, &poses, &legs, mode, 0.0)
                .unwrap()
        };
        let a = solve(&plane, &y_o, mode_o);
        let b = solve(&world, &y_w, mode_w);
        assert!((r_wo * a.v_dot - b.v_dot).norm() < 1e-12, "{trial}");
        assert!((a.w_dot - b.w_dot).norm() < 1e-12);
        assert!((a.f_n - b.f_n).abs() < 1e-10);
        assert!((r_wo * a.f_fr - b.f_fr).norm() < 1e-10);
    }
}
