//! Rigid-body basics: mass properties are validated and shifted correctly, quaternion
//! kinematics match exact rotations, and a free body conserves energy and momentum.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use trrex_models::multibody::pose::{
    from_roll_pitch_yaw, quaternion_rate, quaternion_rate_reference, roll_pitch_yaw,
    rotate_by_body_rate,
};
use trrex_models::multibody::{BodyState, FreeBody, Inertia, Pose, Wrench, BODY_STATES};

/// The thesis's tensors (kg mm², ch. 6, lower triangles as printed) in kg m².
fn thesis(t: [f64; 6]) -> Matrix3<f64> {
    Inertia::tensor_from(t.map(|v| v * 1e-6))
}

#[test]
fn the_thesis_inertias_are_physical_and_bad_ones_are_refused() {
    let tensors = [
        ("core", thesis([4.77e6, 8.13e6, 4.63e6, 0.0, 0.0, 0.0])),
        ("wheel", thesis([5.3e5, 3.1e5, 3.1e5, 0.0, 0.0, 0.0])),
        ("rocker", thesis([4.7e5, 4.5e5, 2.5e4, -0.86, -3.42, 6.3e4])),
        ("bogie", thesis([9.4e4, 7.6e4, 1.94e4, -0.45, -0.83, 3.4e4])),
        (
            "2bg_bogie",
            thesis([7.16e4, 5.5e5, 5.9e5, -3.95, -3.34, -2.8e4]),
        ),
        (
            "4wa_link",
            thesis([1.66e5, 2.9e4, 1.8e5, -3.2e4, 0.01, 0.27]),
        ),
        ("hbd_link", thesis([1.5e5, 7.9e3, 1.5e5, 1.1e4, 0.02, 0.47])),
    ];
    for (name, t) in tensors {
        Inertia::new(2.0, Vector3::zeros(), t)
            .validate(name)
            .unwrap();
    }
    let ok = Inertia::solid_box(3.0, Vector3::zeros(), [0.3, 0.2, 0.1]);
    let mut neg = ok;
    neg.mass = -1.0;
    assert!(neg
        .validate("bogie")
        .unwrap_err()
        .to_string()
        .starts_with("bogie.mass"));
    let mut not_pd = ok;
    not_pd.tensor[(0, 1)] = 0.05;
    not_pd.tensor[(1, 0)] = 0.05;
    let e = not_pd.validate("link").unwrap_err().to_string();
    assert!(
        e.contains("link.inertia") && e.contains("positive definite"),
        "{e}"
    );
    let mut triangle = ok;
    triangle.tensor = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 2.5));
    assert!(triangle
        .validate("x")
        .unwrap_err()
        .to_string()
        .contains("triangle"));
    let mut asym = ok;
    asym.tensor[(0, 2)] = 1e-3;
    assert!(asym
        .validate("x")
        .unwrap_err()
        .to_string()
        .contains("symmetric"));
}

#[test]
fn parallel_axes_and_combinations_match_closed_forms() {
    let (m, a, b, c) = (6.0, 0.4, 0.3, 0.2);
    let centred = Inertia::solid_box(m, Vector3::new(a / 2.0, b / 2.0, c / 2.0), [a, b, c]);
    // About a corner: I_xx = m (b² + c²)/3, I_xy = −m a b/4.
    let corner = centred.about(&Vector3::zeros());
    assert!((corner[(0, 0)] - m * (b * b + c * c) / 3.0).abs() < 1e-14);
    assert!((corner[(0, 1)] + m * a * b / 4.0).abs() < 1e-14);
    // Two point masses on a rod of length 2L about their centre: I = 2 m L² transverse.
    let (l, mp) = (0.7, 1.5);
    let rod = Inertia::point(mp, Vector3::new(-l, 0.0, 0.0))
        .combine(&Inertia::point(mp, Vector3::new(l, 0.0, 0.0)));
    assert!(
        (rod.tensor[(1, 1)] - 2.0 * mp * l * l).abs() < 1e-14 && rod.tensor[(0, 0)].abs() < 1e-14
    );
    assert!(rod.com.norm() < 1e-15 && rod.mass == 2.0 * mp);
    // A turned body: principal moments are invariant, the centre moves with it.
    let rot = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1)
        .to_rotation_matrix()
        .into_inner();
    let moved = centred.transformed(&rot, &Vector3::new(1.0, 2.0, 3.0));
    assert!((moved.principal_moments() - centred.principal_moments()).norm() < 1e-14);
    assert!((moved.com - (rot * centred.com + Vector3::new(1.0, 2.0, 3.0))).norm() < 1e-15);
}

#[test]
fn quaternion_rates_integrate_to_exact_rotations() {
    let q0 = UnitQuaternion::from_euler_angles(0.2, 0.4, -0.7);
    let w = Vector3::new(0.3, -1.1, 0.8);
    // RK4 on q̇ = ½ q ⊗ ω (no stabilisation) for 2 s against the exponential map.
    let (mut q, h, n) = (*q0.quaternion(), 1e-3, 2000);
    for _ in 0..n {
        let k1 = quaternion_rate(&q, &w, 0.0);
        let k2 = quaternion_rate(&(q + k1 * (h / 2.0)), &w, 0.0);
        let k3 = quaternion_rate(&(q + k2 * (h / 2.0)), &w, 0.0);
        let k4 = quaternion_rate(&(q + k3 * h), &w, 0.0);
        q += (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
    }
    let exact = rotate_by_body_rate(&q0, &w, n as f64 * h);
    assert!(
        (q - exact.quaternion()).norm() < 1e-12,
        "{}",
        (q - exact.quaternion()).norm()
    );
    // Body-axes and world-axes forms agree: ω_A = R ω_B.
    let a = quaternion_rate(q0.quaternion(), &w, 0.0);
    let b = quaternion_rate_reference(q0.quaternion(), &(q0 * w));
    assert!((a - b).norm() < 1e-15);
    // The stabilising term pulls a drifted norm back and vanishes on the sphere.
    let drifted = q0.quaternion() * 1.01;
    let rate = quaternion_rate(&drifted, &Vector3::zeros(), 10.0);
    assert!(rate.dot(&drifted) < 0.0);
    assert!(quaternion_rate(q0.quaternion(), &Vector3::zeros(), 10.0).norm() < 1e-13);
}

#[test]
fn euler_angles_follow_rep_103() {
    // A turn about +y by 10° is pitch +10° and puts the nose (body x) down.
    let q = from_roll_pitch_yaw(0.0, 10f64.to_radians(), 0.0);
    assert!((q * Vector3::x()).z < 0.0);
    let (r, p, y) = roll_pitch_yaw(&q);
    assert!(r.abs() < 1e-15 && (p - 10f64.to_radians()).abs() < 1e-15 && y.abs() < 1e-15);
    // Positive roll lifts the left side (body y up).
    assert!((from_roll_pitch_yaw(0.1, 0.0, 0.0) * Vector3::y()).z > 0.0);
    let q = from_roll_pitch_yaw(0.1, -0.2, 2.5);
    let (r, p, y) = roll_pitch_yaw(&q);
    assert!((r - 0.1).abs() < 1e-14 && (p + 0.2).abs() < 1e-14 && (y - 2.5).abs() < 1e-14);
    // Pose composition and inverse.
    let a = Pose::new(Vector3::new(1.0, 2.0, 3.0), q);
    let b = Pose::new(
        Vector3::new(-0.5, 0.1, 0.0),
        from_roll_pitch_yaw(0.3, 0.0, -1.0),
    );
    let p = Vector3::new(0.2, -0.4, 0.9);
    assert!(
        (a.compose(&b).transform_point(&p) - a.transform_point(&b.transform_point(&p))).norm()
            < 1e-14
    );
    assert!((a.compose(&a.inverse()).position).norm() < 1e-14);
}

fn rk4(body: &FreeBody, y: &mut [f64; BODY_STATES], wrench: impl Fn(&[f64]) -> Wrench, h: f64) {
    let f = |y: &[f64; BODY_STATES]| {
        let mut dy = [0.0; BODY_STATES];
        body.derivative(y, &wrench(y), &mut dy);
        dy
    };
    let add = |y: &[f64; BODY_STATES], k: &[f64; BODY_STATES], s: f64| {
        let mut o = *y;
        o.iter_mut().zip(k).for_each(|(a, b)| *a += s * b);
        o
    };
    let k1 = f(y);
    let k2 = f(&add(y, &k1, h / 2.0));
    let k3 = f(&add(y, &k2, h / 2.0));
    let k4 = f(&add(y, &k3, h));
    for i in 0..BODY_STATES {
        y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

#[test]
fn a_free_body_conserves_energy_and_momentum_and_tumbles_about_its_middle_axis() {
    let tensor = Inertia::tensor_from([0.4, 0.9, 1.3, 0.05, -0.02, 0.03]);
    let body = FreeBody::new(5.0, tensor).unwrap();
    let mut s = BodyState::at_rest(Pose::new(
        Vector3::new(1.0, -2.0, 0.5),
        from_roll_pitch_yaw(0.1, 0.2, 0.3),
    ));
    s.velocity = Vector3::new(0.3, 0.1, -0.2);
    s.omega = Vector3::new(0.2, 4.0, 0.1); // near the intermediate axis: it will flip
    let mut y = s.to_array();
    let (e0, p0, l0) = (
        body.kinetic_energy(&s),
        body.momentum(&s),
        body.angular_momentum(&s),
    );
    let none = |_: &[f64]| Wrench::default();
    let mut min_wy: f64 = 4.0;
    for _ in 0..20_000 {
        rk4(&body, &mut y, none, 5e-4);
        min_wy = min_wy.min(y[11]);
    }
    let s1 = BodyState::from_slice(&y);
    assert!(
        (body.kinetic_energy(&s1) - e0).abs() < 1e-9 * e0,
        "energy {} vs {e0}",
        body.kinetic_energy(&s1)
    );
    assert!((body.momentum(&s1) - p0).norm() < 1e-13);
    assert!(
        (body.angular_momentum(&s1) - l0).norm() < 1e-9 * l0.norm(),
        "{} vs {}",
        body.angular_momentum(&s1),
        l0
    );
    assert!(
        min_wy < 0.0,
        "the spin about the middle axis must reverse (Dzhanibekov), min ωy = {min_wy}"
    );
    // A constant force at the centre: exact parabola, no rotation.
    let mut s = BodyState::at_rest(Pose::identity());
    s.omega = Vector3::zeros();
    let mut y = s.to_array();
    let push = |_: &[f64]| Wrench {
        force: Vector3::new(0.0, 0.0, -5.0 * 1.62),
        moment: Vector3::zeros(),
    };
    for _ in 0..1000 {
        rk4(&body, &mut y, push, 1e-3);
    }
    assert!((y[2] + 0.5 * 1.62).abs() < 1e-12 && (y[9] + 1.62).abs() < 1e-12);
    // An off-centre force spins it the right way: +x force at +y arm turns it about −z.
    let mut w = Wrench::default();
    w.add_force_at(
        &Vector3::x(),
        &Vector3::new(0.0, 1.0, 0.0),
        &Vector3::zeros(),
    );
    assert_eq!(w.moment, Vector3::new(0.0, 0.0, -1.0));
}
