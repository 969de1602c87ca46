//! The multibody core: free-flight conservation, a pendulum chain against its analytic
//! small-oscillation frequencies, a closed loop, the energy account of the force elements, and a
//! wheel settling on the ground under its weight.

use nalgebra::{Cholesky, DMatrix, SymmetricEigen, Vector3};
use std::sync::Arc;
use trrex_models::contact::NormalLaw;
use trrex_models::integrate::dynamic::Rk4Dyn;
use trrex_models::multibody::elements::{HardStop, JointActuator, JointSpringDamper, WheelContact};
use trrex_models::multibody::pose::from_roll_pitch_yaw;
use trrex_models::multibody::system::Multibody;
use trrex_models::multibody::tree::{JointKind, LoopConstraint, Tree, TreeBody};
use trrex_models::multibody::{Inertia, Pose};
use trrex_models::terrain::{Material, PlaneTerrain};

fn body(
    name: &str,
    parent: Option<usize>,
    joint: JointKind,
    at: Vector3<f64>,
    inertia: Inertia,
) -> TreeBody {
    TreeBody {
        name: name.into(),
        parent,
        joint,
        joint_name: format!("{name}_joint"),
        placement: Pose::translation(at),
        inertia,
    }
}

fn revolute(axis: Vector3<f64>) -> JointKind {
    JointKind::Revolute { axis }
}

/// A floating base with a revolute arm, a ball-jointed link on it, and a second revolute arm.
fn floating_chain(gravity: Vector3<f64>) -> Tree {
    let base = Inertia::new(
        8.0,
        Vector3::new(0.05, -0.02, 0.01),
        Inertia::tensor_from([0.4, 0.6, 0.5, 0.02, -0.01, 0.03]),
    );
    let arm = Inertia::solid_box(1.5, Vector3::new(0.25, 0.0, 0.0), [0.5, 0.05, 0.05]);
    let link = Inertia::solid_cylinder(0.8, Vector3::new(0.0, 0.0, -0.2), 0.03, 0.4, 2);
    let bodies = vec![
        body("base", None, JointKind::Free, Vector3::zeros(), base),
        body(
            "arm",
            Some(0),
            revolute(Vector3::y()),
            Vector3::new(0.3, 0.1, 0.0),
            arm,
        ),
        body(
            "link",
            Some(1),
            JointKind::Spherical,
            Vector3::new(0.5, 0.0, 0.0),
            link,
        ),
        body(
            "arm2",
            Some(0),
            revolute(Vector3::new(0.6, 0.0, 0.8)),
            Vector3::new(-0.3, -0.1, 0.05),
            arm,
        ),
    ];
    Tree::new(bodies, gravity, vec![]).unwrap()
}

fn floating_state(tree: &Tree) -> (Vec<f64>, Vec<f64>) {
    let mut q = tree.zero_q();
    q[0..3].copy_from_slice(&[1.0, 2.0, 3.0]);
    let r = from_roll_pitch_yaw(0.2, -0.1, 0.7);
    q[3..7].copy_from_slice(&[r.w, r.i, r.j, r.k]);
    q[7] = 0.4;
    let l = from_roll_pitch_yaw(0.3, 0.2, -0.4);
    q[8..12].copy_from_slice(&[l.w, l.i, l.j, l.k]);
    q[12] = -0.6;
    let v: Vec<f64> = (0..tree.nv())
        .map(|k| 0.5 * ((k as f64) * 1.7).sin() + 0.1)
        .collect();
    (q, v)
}

#[test]
fn free_flight_conserves_momentum_and_energy() {
    let mut sys = Multibody::new(floating_chain(Vector3::zeros()));
    let (q, v) = floating_state(&sys.tree);
    let y0 = sys.state(&q, &v);
    sys.evaluate(0.0, &y0);
    let (p0, l0) = sys.tree.momentum(&sys.ws);
    let (t0, _, _) = sys.energies(0.0, &y0);
    let mut rk = Rk4Dyn::new(1e-3, 0.0, y0);
    rk.advance(&mut sys, 3.0).unwrap();
    let y = rk.state().1.to_vec();
    sys.evaluate(3.0, &y);
    let (p, l) = sys.tree.momentum(&sys.ws);
    let (t1, _, _) = sys.energies(3.0, &y);
    assert!(
        (p - p0).norm() < 1e-12 * p0.norm().max(1.0),
        "linear momentum {p} vs {p0}"
    );
    assert!(
        (l - l0).norm() < 1e-9 * l0.norm(),
        "angular momentum {l} vs {l0}"
    );
    assert!((t1 - t0).abs() < 1e-9 * t0, "kinetic energy {t1} vs {t0}");
    // It did move: the base travelled and the joints turned.
    assert!((y[0] - 1.0).abs() > 0.1 && (y[7] - 0.4).abs() > 0.05);
}

#[test]
fn under_gravity_energy_is_conserved_and_momentum_grows_by_the_weight() {
    let g = Vector3::new(0.0, 0.0, -1.62);
    let mut sys = Multibody::new(floating_chain(g));
    let (q, v) = floating_state(&sys.tree);
    let y0 = sys.state(&q, &v);
    let (t0, v0, _) = sys.energies(0.0, &y0);
    sys.evaluate(0.0, &y0);
    let (p0, _) = sys.tree.momentum(&sys.ws);
    let mut rk = Rk4Dyn::new(1e-3, 0.0, y0);
    rk.advance(&mut sys, 2.0).unwrap();
    let y = rk.state().1.to_vec();
    let (t1, v1, _) = sys.energies(2.0, &y);
    let (p, _) = sys.tree.momentum(&sys.ws);
    assert!(
        ((t1 + v1) - (t0 + v0)).abs() < 1e-9 * (t0.abs() + v0.abs()),
        "{} vs {}",
        t1 + v1,
        t0 + v0
    );
    let expected = p0 + g * sys.tree.mass() * 2.0;
    assert!((p - expected).norm() < 1e-11, "{p} vs {expected}");
}

/// Three rods hanging from the world by revolute joints about y (lengths, masses).
fn rods() -> [(f64, f64); 3] {
    [(0.6, 2.0), (0.45, 1.2), (0.3, 0.7)]
}

fn pendulum_chain(g: f64) -> Tree {
    let mut bodies = Vec::new();
    let mut at = Vector3::zeros();
    for (i, &(l, m)) in rods().iter().enumerate() {
        let inertia = Inertia::new(
            m,
            Vector3::new(0.0, 0.0, -l / 2.0),
            Inertia::tensor_from([m * l * l / 12.0, m * l * l / 12.0, 1e-4 * m, 0.0, 0.0, 0.0]),
        );
        bodies.push(body(
            &format!("rod{i}"),
            i.checked_sub(1),
            revolute(Vector3::y()),
            at,
            inertia,
        ));
        at = Vector3::new(0.0, 0.0, -l);
    }
    Tree::new(bodies, Vector3::new(0.0, 0.0, -g), vec![]).unwrap()
}

/// Analytic small-oscillation modes in absolute angles: `M = Σ m_i a_i a_iᵀ + diag(I_i)`,
/// `K = diag(g (m_k l_k/2 + l_k Σ_{i>k} m_i))`; returns (ω, mode shape) ascending.
fn analytic_modes(g: f64) -> Vec<(f64, Vec<f64>)> {
    let r = rods();
    let n = r.len();
    let mut m = DMatrix::<f64>::zeros(n, n);
    let mut k = DMatrix::<f64>::zeros(n, n);
    for i in 0..n {
        let (li, mi) = r[i];
        let mut a = vec![0.0; n];
        for (kk, ak) in a.iter_mut().enumerate().take(i) {
            *ak = r[kk].0;
        }
        a[i] = li / 2.0;
        for p in 0..n {
            for q in 0..n {
                m[(p, q)] += mi * a[p] * a[q];
            }
        }
        m[(i, i)] += mi * li * li / 12.0;
        let below: f64 = r[i + 1..].iter().map(|x| x.1).sum();
        k[(i, i)] = g * (mi * li / 2.0 + li * below);
    }
    let l = Cholesky::new(m.clone()).unwrap().l();
    let li = l.clone().try_inverse().unwrap();
    let a = &li * &k * li.transpose();
    let e = SymmetricEigen::new(a);
    let mut modes: Vec<(f64, Vec<f64>)> = (0..n)
        .map(|j| {
            let x = li.transpose() * e.eigenvectors.column(j);
            (e.eigenvalues[j].sqrt(), x.iter().copied().collect())
        })
        .collect();
    modes.sort_by(|a, b| a.0.total_cmp(&b.0));
    modes
}

#[test]
fn a_pendulum_chain_swings_at_its_analytic_frequencies() {
    let g = 9.81;
    for (omega, shape) in analytic_modes(g) {
        let mut sys = Multibody::new(pendulum_chain(g));
        // Absolute angles φ = amplitude·shape; joint angles are their differences.
        let amp = 1e-3 / shape.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let phi: Vec<f64> = shape.iter().map(|s| s * amp).collect();
        let q: Vec<f64> = (0..3)
            .map(|i| if i == 0 { phi[0] } else { phi[i] - phi[i - 1] })
            .collect();
        let y0 = sys.state(&q, &[0.0; 3]);
        let period = 2.0 * std::f64::consts::PI / omega;
        let h = period / 400.0;
        let mut rk = Rk4Dyn::new(h, 0.0, y0);
        // Zero crossings of φ₀ = q₀ (linear interpolation) over four periods.
        let (mut prev_t, mut prev) = (0.0, phi[0]);
        let mut crossings = Vec::new();
        while rk.state().0 < 4.0 * period {
            let t = rk.state().0 + h;
            rk.advance(&mut sys, t).unwrap();
            let now = rk.state().1[0];
            if prev.signum() != now.signum() {
                crossings.push(prev_t + (t - prev_t) * prev / (prev - now));
            }
            (prev_t, prev) = (t, now);
        }
        assert!(crossings.len() >= 7, "{} crossings", crossings.len());
        let measured =
            (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64 * 2.0;
        let w = 2.0 * std::f64::consts::PI / measured;
        assert!(
            (w - omega).abs() < 1e-5 * omega,
            "mode at {omega} rad/s measured {w}"
        );
    }
}

#[test]
fn a_parallelogram_loop_stays_closed_and_swings_as_one_body() {
    let (l, m, d, g) = (0.8, 1.5, 0.5, 9.81);
    let rod = Inertia::new(
        m,
        Vector3::new(0.0, 0.0, -l / 2.0),
        Inertia::tensor_from([m * l * l / 12.0, m * l * l / 12.0, 1e-4, 0.0, 0.0, 0.0]),
    );
    // The right crank carries its mass lower (centre at 0.7 l): alone it would swing slower, so
    // only the coupler (the loop closure) keeps the two in step, and it carries load.
    let (m2, c2) = (2.5, 0.7 * l);
    let crank2 = Inertia::new(
        m2,
        Vector3::new(0.0, 0.0, -c2),
        Inertia::tensor_from([0.02, 0.02, 1e-4, 0.0, 0.0, 0.0]),
    );
    let bodies = vec![
        body("left", None, revolute(Vector3::y()), Vector3::zeros(), rod),
        body(
            "right",
            None,
            revolute(Vector3::y()),
            Vector3::new(d, 0.0, 0.0),
            crank2,
        ),
    ];
    let coupler = LoopConstraint {
        name: "coupler".into(),
        body_a: 0,
        a: Vector3::new(0.0, 0.0, -l),
        body_b: 1,
        b: Vector3::new(0.0, 0.0, -l),
        length: d,
    };
    let mut sys =
        Multibody::new(Tree::new(bodies, Vector3::new(0.0, 0.0, -g), vec![coupler]).unwrap());
    let amp = 0.05;
    let y0 = sys.state(&[amp, amp], &[0.0, 0.0]);
    let (t0, v0, _) = sys.energies(0.0, &y0);
    let mut rk = Rk4Dyn::new(1e-3, 0.0, y0);
    let (mut worst_gap, mut worst_phi, mut peak_lambda) = (0.0f64, 0.0f64, 0.0f64);
    for k in 1..=3000 {
        rk.advance(&mut sys, k as f64 * 1e-3).unwrap();
        let y = rk.state().1.to_vec();
        worst_gap = worst_gap.max((y[0] - y[1]).abs());
        sys.evaluate(0.0, &y);
        worst_phi = worst_phi.max(sys.tree.loop_residuals(&sys.ws)[0].abs());
        peak_lambda = peak_lambda.max(sys.ws.lambda[0].abs());
    }
    assert!(
        worst_gap < 1e-9,
        "the cranks stay parallel: gap {worst_gap}"
    );
    assert!(worst_phi < 1e-10, "loop residual {worst_phi}");
    assert!(
        peak_lambda > 0.01,
        "the coupler carries load: peak multiplier {peak_lambda}"
    );
    let y = rk.state().1.to_vec();
    let (t1, v1, _) = sys.energies(3.0, &y);
    assert!(
        ((t1 + v1) - (t0 + v0)).abs() < 1e-9 * (t0 + v0).abs().max(1.0),
        "{} vs {}",
        t1 + v1,
        t0 + v0
    );
    // Together they are one compound pendulum about parallel axes (the coupler translates):
    // ω² = g (m l/2 + m₂ c₂) / (m l²/3 + I₂ + m₂ c₂²); at 0.05 rad the period is longer by
    // ≈ 1 + θ₀²/16.
    let w0 = (g * (m * l / 2.0 + m2 * c2) / (m * l * l / 3.0 + 0.02 + m2 * c2 * c2)).sqrt();
    let period = 2.0 * std::f64::consts::PI / w0 * (1.0 + amp * amp / 16.0);
    let mut rk = Rk4Dyn::new(1e-4, 0.0, sys.state(&[amp, amp], &[0.0, 0.0]));
    rk.advance(&mut sys, period).unwrap();
    let back = rk.state().1[0];
    assert!(
        (back - amp).abs() < 2e-6 * amp.max(1.0),
        "after one period {back} (from {amp})"
    );
    rk.advance(&mut sys, 1.5 * period).unwrap();
    assert!(
        (rk.state().1[0] + amp).abs() < 1e-5,
        "half a period later {}",
        rk.state().1[0]
    );
}

#[test]
fn spring_damper_stop_and_actuator_close_the_energy_balance() {
    let (l, m, g) = (0.5, 2.0, 9.81);
    let rod = Inertia::new(
        m,
        Vector3::new(0.0, 0.0, -l / 2.0),
        Inertia::tensor_from([m * l * l / 12.0, m * l * l / 12.0, 1e-4, 0.0, 0.0, 0.0]),
    );
    let tree = Tree::new(
        vec![body(
            "arm",
            None,
            revolute(Vector3::y()),
            Vector3::zeros(),
            rod,
        )],
        Vector3::new(0.0, 0.0, -g),
        vec![],
    )
    .unwrap();
    let mut sys = Multibody::new(tree);
    let spring = JointSpringDamper::new(&sys.tree, 0, 3.0, 0.05, 0.1);
    let stop = HardStop::new(
        &sys.tree,
        0,
        -0.4,
        0.4,
        NormalLaw {
            stiffness: 2e4,
            exponent: 1.5,
            damping: 50.0,
            damping_depth: 0.01,
        },
    );
    let mut motor = JointActuator::new(&sys.tree, 0, 20.0);
    motor.kp = 40.0;
    motor.kd = 1.0;
    motor.target = 1.0; // pushes the arm into the upper stop
    sys.add(Box::new(spring));
    sys.add(Box::new(stop));
    let im = sys.add(Box::new(motor));
    let y0 = sys.state(&[-0.3], &[0.0]);
    let (t0, v0, u0) = sys.energies(0.0, &y0);
    let mut rk = Rk4Dyn::new(2e-4, 0.0, y0);
    rk.advance(&mut sys, 2.0).unwrap();
    let y = rk.state().1.to_vec();
    let (t1, v1, u1) = sys.energies(2.0, &y);
    let (w_in, w_diss) = (y[2], y[3]);
    let balance = w_in - ((t1 + v1 + u1) - (t0 + v0 + u0)) - w_diss;
    assert!(
        w_in > 1.0 && w_diss > 0.5,
        "work {w_in}, dissipated {w_diss}"
    );
    assert!(
        balance.abs() < 1e-6 * w_in,
        "energy balance off by {balance} J of {w_in} J"
    );
    // The arm rests against the upper stop, the motor saturated at its limit.
    assert!(y[0] > 0.4 && y[0] < 0.45, "angle {}", y[0]);
    let motor: &JointActuator = sys.element(im).unwrap();
    assert!((motor.torque - 20.0).abs() < 1e-12);
}

#[test]
fn a_dropped_wheel_settles_with_its_weight_on_the_ground() {
    let g = 1.62;
    let (r, w, m) = (0.3, 0.3, 7.0);
    let wheel = Inertia::new(
        m,
        Vector3::zeros(),
        Inertia::tensor_from([0.31, 0.53, 0.31, 0.0, 0.0, 0.0]),
    );
    let tree = Tree::new(
        vec![body(
            "wheel",
            None,
            JointKind::Free,
            Vector3::zeros(),
            wheel,
        )],
        Vector3::new(0.0, 0.0, -g),
        vec![],
    )
    .unwrap();
    let mut sys = Multibody::new(tree);
    let terrain = Arc::new(PlaneTerrain::flat(0.0, Material::lunar_regolith()));
    let ic = sys.add(Box::new(WheelContact::new(
        0,
        Vector3::zeros(),
        Vector3::y(),
        r,
        w,
        3,
        terrain,
    )));
    let mut q = sys.tree.zero_q();
    q[2] = r + 0.01;
    let mut v = vec![0.0; 6];
    v[3] = 0.2; // rolling start along +x, no spin: it must spin up by friction
    let mut rk = Rk4Dyn::new(5e-4, 0.0, sys.state(&q, &v));
    rk.advance(&mut sys, 6.0).unwrap();
    let y = rk.state().1.to_vec();
    sys.evaluate(6.0, &y);
    let contact: &WheelContact = sys.element(ic).unwrap();
    let weight = m * g;
    assert!(
        (contact.load - weight).abs() < 1e-3 * weight,
        "load {} vs weight {weight}",
        contact.load
    );
    assert_eq!(contact.contacts.len(), 3);
    // Static sink (W/k)^(1/e) under the IMPACT law, within 1%.
    let law = Material::lunar_regolith().normal_law();
    let sink = law.static_penetration(weight);
    assert!(
        ((r - y[2]) - sink).abs() < 0.01 * sink,
        "sink {} vs {sink}",
        r - y[2]
    );
    // Friction spun it up to rolling: v = ω r about +y (body ω_y, world v_x).
    let (w, vc) = sys
        .tree
        .point_velocity(&sys.ws, 0, &Vector3::new(y[0], y[1], y[2]));
    let (wy, vx) = (w.y, vc.x);
    assert!(
        vx > 0.0 && (vx - wy * r).abs() < 1e-3 * vx,
        "v {vx}, ω r {}",
        wy * r
    );
}

#[test]
fn a_wheel_against_a_block_touches_the_ground_and_the_edge_at_once() {
    use trrex_models::terrain::blocks::{Block, Blocks};
    let (r, m) = (0.3, 7.0);
    let wheel = Inertia::new(
        m,
        Vector3::zeros(),
        Inertia::tensor_from([0.31, 0.53, 0.31, 0.0, 0.0, 0.0]),
    );
    let tree = Tree::new(
        vec![body(
            "wheel",
            None,
            JointKind::Free,
            Vector3::zeros(),
            wheel,
        )],
        Vector3::new(0.0, 0.0, -1.62),
        vec![],
    )
    .unwrap();
    let mut sys = Multibody::new(tree);
    let block = Block {
        cx: 1.0,
        cy: 0.0,
        length: 0.6,
        width: 1.0,
        top: 0.1,
        depth: 0.3,
        yaw: 0.0,
        fillet: 0.02,
        material: 0,
    };
    let terrain = Arc::new(
        Blocks::new(
            PlaneTerrain::flat(0.0, Material::lunar_regolith()),
            vec![block],
            vec![Material::lunar_regolith()],
        )
        .unwrap(),
    );
    let ic = sys.add(Box::new(WheelContact::new(
        0,
        Vector3::zeros(),
        Vector3::y(),
        r,
        0.3,
        1,
        terrain,
    )));
    // Centre 0.2 mm into the ground, just touching the rounded front edge (x = 0.7) ahead.
    let edge = Vector3::new(0.7 + 0.02, 0.0, 0.1 - 0.02); // fillet centre
    let z = r - 2e-4;
    let dz = edge.z - z;
    let x = edge.x - ((r + 0.02 - 2e-4).powi(2) - dz * dz).sqrt();
    let mut q = sys.tree.zero_q();
    q[0] = x;
    q[2] = z;
    let y = sys.state(&q, &[0.0; 6]);
    sys.evaluate(0.0, &y);
    let c: &WheelContact = sys.element(ic).unwrap();
    assert_eq!(c.contacts.len(), 2, "{:?}", c.contacts);
    let (ground, edge_pt) = if c.contacts[0].normal.z > 0.99 {
        (c.contacts[0], c.contacts[1])
    } else {
        (c.contacts[1], c.contacts[0])
    };
    assert!(
        (ground.depth - 2e-4).abs() < 1e-6,
        "ground depth {}",
        ground.depth
    );
    // The edge pushes back and up along the line from the fillet centre to the wheel centre.
    let dir = (Vector3::new(x, 0.0, z) - edge).normalize();
    assert!(
        (edge_pt.normal - dir).norm() < 1e-2,
        "edge normal {} vs {dir}",
        edge_pt.normal
    );
    assert!(
        edge_pt.normal.x < -0.5 && edge_pt.depth > 1e-4 && edge_pt.depth < 3e-4,
        "{:?}",
        edge_pt
    );
}

#[test]
fn point_accelerations_match_differentiated_velocities() {
    let mut sys = Multibody::new(floating_chain(Vector3::new(0.0, 0.0, -1.62)));
    let (q, v) = floating_state(&sys.tree);
    let marker = Vector3::new(0.1, 0.2, -0.3); // on the ball-jointed link (body 2)
    let vel_at = |sys: &mut Multibody, y: &[f64]| {
        sys.evaluate(0.0, y);
        let p = sys.tree.point_position(&sys.ws, 2, &marker);
        sys.tree.point_velocity(&sys.ws, 2, &p).1
    };
    let y0 = sys.state(&q, &v);
    sys.evaluate(0.0, &y0);
    let p0 = sys.tree.point_position(&sys.ws, 2, &marker);
    let a = sys.tree.point_acceleration(&sys.ws, 2, &p0);
    let h = 1e-4;
    let mut rk = Rk4Dyn::new(h / 4.0, 0.0, y0.clone());
    let v0 = vel_at(&mut sys, &y0);
    rk.advance(&mut sys, h).unwrap();
    let y1 = rk.state().1.to_vec();
    rk.advance(&mut sys, 2.0 * h).unwrap();
    let y2 = rk.state().1.to_vec();
    let (v1, v2) = (vel_at(&mut sys, &y1), vel_at(&mut sys, &y2));
    let fd = (-v0 * 3.0 + v1 * 4.0 - v2) / (2.0 * h);
    assert!((a - fd).norm() < 1e-5 * a.norm().max(1.0), "{a} vs {fd}");
    assert!(a.norm() > 0.1);
}

/// Forward dynamics (sparse Lᵀ L factorisation of the composite-rigid-body mass matrix) and
/// inverse dynamics (recursive Newton–Euler with the accelerations given) are two independent
/// formulations: feeding one's accelerations to the other returns the joint forces, on the
/// floating chain (a spherical joint and a skew axis) and on the 26-DOF hybrid rover with
/// external forces on its wheels. The mass matrix built column by column from inverse dynamics
/// also matches a dense Cholesky solve of the same accelerations.
#[test]
fn forward_and_inverse_dynamics_agree() {
    let hbd = trrex_models::lunar::builtin("HBD").unwrap().unwrap();
    for tree in [
        floating_chain(Vector3::new(0.0, 0.0, -1.62)),
        hbd.tree().unwrap(),
    ] {
        let n = tree.nv();
        let mut ws = tree.workspace();
        let mut q = tree.zero_q();
        for (k, x) in q.iter_mut().enumerate().skip(7) {
            *x += 0.3 * ((k as f64) * 0.9).sin();
        }
        tree.normalise(&mut q);
        let v: Vec<f64> = (0..n).map(|k| 0.7 * ((k as f64) * 1.3).cos()).collect();
        let tau: Vec<f64> = (0..n).map(|k| 2.0 * ((k as f64) * 0.4).sin()).collect();
        let push = |tree: &Tree, ws: &mut trrex_models::multibody::tree::Workspace| {
            let last = tree.bodies().len() - 1;
            let p = tree.point_position(ws, last, &Vector3::new(0.05, 0.0, -0.1));
            tree.add_world_force(ws, last, &Vector3::new(3.0, -1.0, 20.0), &p);
        };
        tree.kinematics(&q, &v, &mut ws);
        push(&tree, &mut ws);
        ws.tau.copy_from_slice(&tau);
        tree.forward_dynamics(&mut ws);
        let vdot = ws.vdot.clone();
        let back = tree.inverse_dynamics(&ws, &vdot);
        for k in 0..n {
            assert!(
                (back[k] - tau[k]).abs() < 1e-9 * (1.0 + tau[k].abs()),
                "coordinate {k}: {} vs {}",
                back[k],
                tau[k]
            );
        }
        // H column by column: H e_k = ID(e_k) − ID(0).
        let bias = tree.inverse_dynamics(&ws, &vec![0.0; n]);
        let mut h = DMatrix::zeros(n, n);
        for k in 0..n {
            let mut e = vec![0.0; n];
            e[k] = 1.0;
            let col = tree.inverse_dynamics(&ws, &e);
            for r in 0..n {
                h[(r, k)] = col[r] - bias[r];
            }
        }
        assert!(
            (&h - h.transpose()).norm() < 1e-9 * h.norm(),
            "H is symmetric"
        );
        let rhs = nalgebra::DVector::from_iterator(n, (0..n).map(|k| tau[k] - bias[k]));
        let dense = Cholesky::new(h)
            .expect("H is positive definite")
            .solve(&rhs);
        for k in 0..n {
            assert!(
                (dense[k] - vdot[k]).abs() < 1e-8 * (1.0 + vdot[k].abs()),
                "v̇[{k}]: dense {} vs sparse {}",
                dense[k],
                vdot[k]
            );
        }
    }
}
