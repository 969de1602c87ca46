//! The 14-DOF drivetrain: matrices from the energy functions (symmetry, definiteness, entries
//! the paper prints), static deflection under a grade load = K⁻¹F reached by the time
//! response, energy dissipated = work of C, modal analysis (two formulations of damping).

use trrex_models::tracked::drivetrain::{self, theta, x, Coords, DrivetrainParams, N};
use trrex_models::tracked::modal;
use trrex_models::tracked::response;
use trrex_models::tracked::VehicleFile;

fn params() -> DrivetrainParams {
    VehicleFile::support_equipment()
        .drivetrain
        .expect("support_equipment.toml has a [drivetrain]")
}

const G: f64 = 9.8;
fn slope() -> f64 {
    15f64.to_radians()
}

fn min_eigen(m: &drivetrain::Mat) -> f64 {
    m.symmetric_eigen().eigenvalues.min()
}

#[test]
fn matrices_are_symmetric_and_definite() {
    let p = params();
    let s = drivetrain::assemble(&p, G, slope(), 300.0);
    for (name, a) in [("M", &s.m), ("C", &s.c), ("K", &s.k)] {
        let asym = (a - a.transpose()).abs().max();
        assert!(asym <= 1e-9 * a.abs().max(), "{name} asymmetric by {asym}");
    }
    assert!(min_eigen(&s.m) > 0.0, "M positive definite");
    assert!(s.m.cholesky().is_some());
    // K, C: positive semi-definite; with the ground stiffness K is definite.
    let scale_k = s.k.abs().max();
    let scale_c = s.c.abs().max();
    assert!(
        min_eigen(&s.k) > 1e-9 * scale_k,
        "K definite with ground stiffness"
    );
    assert!(min_eigen(&s.c) > -1e-9 * scale_c, "C semi-definite");
    // The paper's model (no ground stiffness): K singular, the rigid translation its null space.
    let paper = DrivetrainParams {
        ground_stiffness: 0.0,
        ..p.clone()
    };
    let k0 = drivetrain::assemble(&paper, G, slope(), 0.0).k;
    assert!(min_eigen(&k0).abs() < 1e-7 * scale_k);
    let [r1, r2, r3] = p.radii;
    let mut rigid = Coords::from_element(0.01);
    rigid[theta(1)] = 0.01 / r1;
    rigid[theta(2)] = 0.01 / r2;
    rigid[theta(3)] = 0.01 / r3;
    rigid[theta(4)] = 0.01 / r3;
    assert!(
        (k0 * rigid).abs().max() < 1e-6,
        "rigid translation stores no energy"
    );
    assert!(drivetrain::elastic(&paper, &rigid) < 1e-12);
}

#[test]
fn entries_agree_with_the_printed_matrices() {
    // Entries the paper prints correctly, from its K and C (eq. 31): K11,11 = (ke + k6 + k7 +
    // k11) R1^2, K1,11 = -ke R1, K5,12 = -k5 R2, K10,13 = -k16 R3, K2,2 = k1 + k2 + k13 (+ ground),
    // C2,2 = c1 + c2 + c13 + c.
    let p = params();
    let s = drivetrain::assemble(&p, G, slope(), 0.0);
    let [r1, r2, r3] = p.radii;
    let k = &p.stiffness;
    let c = &p.damping;
    let rel = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    assert!(rel(
        s.k[(theta(1), theta(1))],
        (p.ke + k[5] + k[6] + k[10]) * r1 * r1
    ));
    assert!(rel(s.k[(x(1), theta(1))], -p.ke * r1));
    assert!(rel(s.k[(x(5), theta(2))], -k[4] * r2));
    assert!(rel(s.k[(x(10), theta(3))], -k[15] * r3));
    assert!(rel(
        s.k[(x(2), x(2))],
        k[0] + k[1] + k[12] + p.ground_stiffness
    ));
    assert!(rel(s.k[(x(9), x(9))], k[9]));
    assert!(rel(
        s.c[(x(2), x(2))],
        c[0] + c[1] + c[12] + p.ground_damping
    ));
    assert!(rel(
        s.c[(theta(2), theta(2))],
        (c[3] + c[4] + c[11]) * r2 * r2
    ));
    // M is diag(m1..m10, J1..J4).
    assert_eq!(s.m[(x(10), x(10))], p.shaft_masses[4]);
    assert_eq!(s.m[(theta(4), theta(4))], p.wheel_inertias[3]);
    assert_eq!(
        s.m.sum(),
        p.track_masses
            .iter()
            .chain(&p.shaft_masses)
            .chain(&p.wheel_inertias)
            .sum::<f64>()
    );
    // F: the grade load -m_i g sin(alpha) on every mass, the drive torque on theta1 only.
    let f = drivetrain::assemble(&p, G, slope(), 250.0).f;
    assert!(rel(f[x(10)], -p.shaft_masses[4] * G * slope().sin()));
    assert!(rel(f[theta(1)], 250.0));
    assert_eq!(f[theta(2)], 0.0);
}

#[test]
fn time_response_settles_on_the_static_deflection() {
    let p = params();
    let resp = response::torque_step(&p, G, slope(), 300.0, 3.0, 0.01).unwrap();
    let k_inv_f = resp.after.static_deflection().unwrap();
    assert_eq!(k_inv_f, resp.final_deflection);
    // K X = F at the static deflection.
    let residual = resp.after.k * k_inv_f - resp.after.f;
    assert!(residual.abs().max() < 1e-8 * resp.after.f.abs().max());
    // The grade load alone deflects the chain backward (downhill) and the torque moves the
    // drive wheel forward against it.
    assert!(resp.initial[x(10)] < 0.0);
    assert!(k_inv_f[theta(1)] > resp.initial[theta(1)]);
    // The integrated response ends on K^-1 F (damped transients die out within 3 s).
    let last = resp.samples.last().unwrap();
    let err = (last.q - k_inv_f).abs().max();
    let travel = (k_inv_f - resp.initial).abs().max();
    assert!(
        err < 1e-4 * travel,
        "end state off K^-1 F by {err} of {travel}"
    );
    assert!(
        last.v.abs().max() < 1e-3 * travel,
        "at rest (per second of travel)"
    );
}

#[test]
fn energy_dissipated_equals_the_work_of_c() {
    let p = params();
    let resp = response::torque_step(&p, G, slope(), 300.0, 1.0, 0.005).unwrap();
    let e0 = resp.energy(&p, &resp.samples[0]);
    let mut worst: f64 = 0.0;
    for s in &resp.samples {
        // Mechanical energy from T and U (the functions) drops by the integral of dX'CdX.
        let balance = e0 - resp.energy(&p, s) - s.dissipated;
        worst = worst.max(balance.abs());
    }
    let total = resp.samples.last().unwrap().dissipated;
    assert!(total > 0.1, "the step dissipates energy ({total} J)");
    assert!(
        worst < 1e-6 * total,
        "energy balance off by {worst} J of {total} J"
    );
    // The dissipation rate is twice the Rayleigh function: dE/dt = 2 D.
    let s = &resp.samples[10];
    let two_d = 2.0 * drivetrain::dissipation(&p, &s.v);
    let vcv = s.v.dot(&(resp.after.c * s.v));
    assert!((two_d - vcv).abs() <= 1e-9 * vcv.abs());
}

#[test]
fn modes_are_mass_normalized_and_damping_estimates_agree() {
    let p = params();
    let sys = drivetrain::assemble(&p, G, slope(), 0.0);
    let modes = modal::undamped_modes(&sys).unwrap();
    assert_eq!(modes.len(), N);
    for (i, a) in modes.iter().enumerate() {
        assert!(a.omega > 0.0 && a.omega.is_finite());
        // K phi = w^2 M phi, phi' M phi = 1, orthogonality.
        let r = sys.k * a.shape - a.omega.powi(2) * (sys.m * a.shape);
        assert!(r.abs().max() < 1e-6 * (sys.k * a.shape).abs().max().max(1e-12));
        for (j, b) in modes.iter().enumerate() {
            let mij = (a.shape.transpose() * sys.m * b.shape)[(0, 0)];
            let want = if i == j { 1.0 } else { 0.0 };
            assert!((mij - want).abs() < 1e-8, "phi{i}' M phi{j} = {mij}");
        }
    }
    // The lowest mode is the vehicle (frame) on the ground spring: sqrt(2 kg / total mass)
    // within a few percent, well below the others.
    let total: f64 = p.track_masses.iter().chain(&p.shaft_masses).sum();
    let est = (2.0 * p.ground_stiffness / total).sqrt();
    assert!(
        (modes[0].omega / est - 1.0).abs() < 0.1,
        "{} vs {est}",
        modes[0].omega
    );
    // ... in which every translating mass moves with the frame.
    let frame = modes[0].shape[x(10)];
    for i in 1..=10 {
        let r = modes[0].shape[x(i)] / frame;
        assert!((r - 1.0).abs() < 0.2, "x{i} moves {r} times the frame");
    }
    // Lightly damped modes: the classical estimate agrees with the exact eigenvalues.
    let damped = modal::damped_modes(&sys).unwrap();
    for m in modes.iter().filter(|m| m.damping_ratio < 0.05) {
        let exact = damped
            .iter()
            .min_by(|a, b| {
                (a.omega - m.omega)
                    .abs()
                    .total_cmp(&(b.omega - m.omega).abs())
            })
            .unwrap();
        assert!(
            (exact.omega / m.omega - 1.0).abs() < 0.01,
            "{exact:?} vs {}",
            m.omega
        );
        assert!((exact.damping_ratio - m.damping_ratio).abs() < 0.01);
    }
    assert!(
        damped.iter().all(|d| d.damping_ratio > 0.0),
        "every mode decays"
    );
}
