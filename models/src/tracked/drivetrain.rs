//! The 14-DOF longitudinal model of one track's drive system (paper §4), assembled from its
//! kinetic, potential and dissipation functions.
//!
//! # Coordinates (paper Fig. 10)
//! X = [x1 … x10, θ1 … θ4]: longitudinal vibration displacements (m, positive forward) of the
//! lower-run track masses m1-m4 (drive wheel → rear support wheel → front support wheel →
//! guide wheel), the upper-run track mass m5, the half shaft m6, driven gear m7, driving gear
//! m8, drive shaft m9 and track frame m10; and the rotations (rad, positive driving forward)
//! of the drive wheel θ1 (radius R1), guide wheel θ2 (R2), front θ3 and rear θ4 support
//! wheels (R3).
//!
//! # Energy functions
//! - Kinetic: T = ½ Σ m_i ẋ_i² + ½ Σ J_k θ̇_k² (paper eq. 28).
//! - Potential: U = ½ Σ k_s e_s(X)² + Σ m_i g sin α x_i, with the element stretches e_s of
//!   [`stretches`] exactly as the paper's eq. 29 pairs them (k_e between drive wheel and m1,
//!   k1-k4 along the lower run, k5-k6 the upper run, k7-k10 the shaft line, k11-k16 frame and
//!   support wheels), plus the ground's shear stiffness k_g under the two support wheels (x2,
//!   x3), and the grade load of every translating mass (α > 0 uphill).
//! - Dissipation: D = ½ Σ c_s ė_s² + ½ c_g (ẋ2² + ẋ3²) (eq. 30, its ground damping c).
//! - The drive torque M does the work M θ1.
//!
//! Lagrange's equations d/dt ∂T/∂Ẋ + ∂D/∂Ẋ + ∂U/∂X = Q give M Ẍ + C Ẋ + K X = F with
//! M = ∂²T/∂Ẋ², C = ∂²D/∂Ẋ², K = ∂²U/∂X² and F = −∂U/∂X|₀ + M e_θ1. [`assemble`] takes those
//! derivatives of the functions themselves: for a quadratic form Q(v) = ½ vᵀ A v the
//! polarization identity A_ij = Q(e_i + e_j) − Q(e_i) − Q(e_j) (A_ii = 2 Q(e_i)) is exact, and
//! the linear part follows from F_i = (U(−e_i) − U(e_i)) / 2. No matrix is typed in.
//!
//! # Where this differs from the printed model, and why
//! - Ground stiffness k_g: the paper's potential has none, so every element stretch vanishes
//!   for a rigid translation of the whole chain and K is singular (that translation is the
//!   vehicle driving away). With the ground's shear stiffness (the initial slope of the
//!   shear-displacement traction law, φ W / K per support wheel) K is positive definite and a
//!   grade load has a static deflection K⁻¹F. Setting k_g = 0 gives back the paper's singular K.
//! - Grade load: the paper's potential sums the grade load over m1-m8 only but its F lists
//!   m1-m10; we load all ten. Its terms 2 J_k/R_k g θ_k sin α are left out: a wheel turning
//!   about its own axle does not move its centre of mass, so gravity does no work on θ_k.
//! - The printed equations and matrices have slips (the m2 row pairs c1 with ẋ3, the m3 row
//!   adds k14 ẋ3); deriving from the functions gives the symmetric matrices by construction.
//!
//! # Representative values
//! The paper gives no numbers for this model. `support_equipment.toml` uses: track masses
//! 6-10 kg (a 45 kg rubber track per side split over five runs); shaft-line masses 2-5 kg; the
//! track frame with half the body, 650 kg; drive and guide wheel inertias 0.25 and 0.2 kg m²,
//! support wheels 0.04 kg m²; meshing stiffness 2e7 N/m; track segments 5e6 N/m; shaft line
//! 3-4e7 N/m; frame-wheel mounts 1-2e7 N/m; dampings 500-2000 N s/m; ground 2.9e5 N/m and
//! 3000 N s/m per support wheel.

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use crate::params::{check, ParamError, Rule};

/// Degrees of freedom.
pub const N: usize = 14;
/// A vector of generalized coordinates (or velocities, forces).
pub type Coords = SVector<f64, N>;
/// A 14 × 14 matrix.
pub type Mat = SMatrix<f64, N, N>;

/// Index of x_i (i = 1..=10) in X.
pub const fn x(i: usize) -> usize {
    i - 1
}
/// Index of θ_k (k = 1..=4) in X.
pub const fn theta(k: usize) -> usize {
    9 + k
}

/// Masses, inertias, radii, stiffnesses and dampings (TOML `[drivetrain]`), SI units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DrivetrainParams {
    /// m1..m5: lower-run (m1-m4) and upper-run (m5) track masses, kg.
    pub track_masses: [f64; 5],
    /// m6..m10: half shaft, driven gear, driving gear, drive shaft, track frame, kg.
    pub shaft_masses: [f64; 5],
    /// J1..J4: drive wheel, guide wheel, front and rear support wheels, kg m².
    pub wheel_inertias: [f64; 4],
    /// R1 (drive wheel), R2 (guide wheel), R3 (support wheels), m.
    pub radii: [f64; 3],
    /// Meshing stiffness k_e between drive wheel and track, N/m.
    pub ke: f64,
    /// Meshing damping c_e, N s/m.
    pub ce: f64,
    /// k1..k16 in the paper's numbering, N/m.
    pub stiffness: [f64; 16],
    /// c1..c16, N s/m.
    pub damping: [f64; 16],
    /// Ground shear stiffness under each support wheel (on x2 and x3), N/m.
    pub ground_stiffness: f64,
    /// Ground damping c under each support wheel, N s/m.
    pub ground_damping: f64,
}

impl DrivetrainParams {
    /// Validates every field, naming it as `drivetrain.<key>[i]`.
    pub fn validate(&self) -> Result<(), ParamError> {
        let each = |key: &str, values: &[f64], rule| {
            values
                .iter()
                .enumerate()
                .try_for_each(|(i, &v)| check(&format!("drivetrain.{key}[{}]", i + 1), v, rule))
        };
        each("track_masses", &self.track_masses, Rule::Positive)?;
        each("shaft_masses", &self.shaft_masses, Rule::Positive)?;
        each("wheel_inertias", &self.wheel_inertias, Rule::Positive)?;
        each("radii", &self.radii, Rule::Positive)?;
        each("stiffness", &self.stiffness, Rule::NonNegative)?;
        each("damping", &self.damping, Rule::NonNegative)?;
        check("drivetrain.ke", self.ke, Rule::NonNegative)?;
        check("drivetrain.ce", self.ce, Rule::NonNegative)?;
        check(
            "drivetrain.ground_stiffness",
            self.ground_stiffness,
            Rule::NonNegative,
        )?;
        check(
            "drivetrain.ground_damping",
            self.ground_damping,
            Rule::NonNegative,
        )
    }

    fn mass(&self, i: usize) -> f64 {
        if i <= 5 {
            self.track_masses[i - 1]
        } else {
            self.shaft_masses[i - 6]
        }
    }
}

/// Number of elastic elements: k_e, k1..k16, and the two ground springs.
pub const ELEMENTS: usize = 19;

/// The element stretches e_s(X) (m) in the order k_e, k1..k16, ground under x2, ground under
/// x3, as the paper's eq. 29 pairs the coordinates.
pub fn stretches(p: &DrivetrainParams, q: &Coords) -> [f64; ELEMENTS] {
    let [r1, r2, r3] = p.radii;
    let xi = |i: usize| q[x(i)];
    let w1 = r1 * q[theta(1)];
    let w2 = r2 * q[theta(2)];
    let w3 = r3 * q[theta(3)];
    let w4 = r3 * q[theta(4)];
    [
        w1 - xi(1),
        xi(1) - xi(2),
        xi(2) - xi(3),
        xi(3) - xi(4),
        xi(4) - w2,
        w2 - xi(5),
        xi(5) - w1,
        xi(6) - w1,
        xi(7) - xi(6),
        xi(8) - xi(7),
        xi(9) - xi(8),
        xi(10) - w1,
        w2 - xi(10),
        w4 - xi(2),
        w3 - xi(3),
        xi(10) - w4,
        xi(10) - w3,
        xi(2),
        xi(3),
    ]
}

fn element_stiffness(p: &DrivetrainParams) -> [f64; ELEMENTS] {
    let mut k = [0.0; ELEMENTS];
    k[0] = p.ke;
    k[1..17].copy_from_slice(&p.stiffness);
    k[17] = p.ground_stiffness;
    k[18] = p.ground_stiffness;
    k
}

fn element_damping(p: &DrivetrainParams) -> [f64; ELEMENTS] {
    let mut c = [0.0; ELEMENTS];
    c[0] = p.ce;
    c[1..17].copy_from_slice(&p.damping);
    c[17] = p.ground_damping;
    c[18] = p.ground_damping;
    c
}

/// Kinetic energy T(Ẋ), J.
pub fn kinetic(p: &DrivetrainParams, v: &Coords) -> f64 {
    let trans: f64 = (1..=10).map(|i| p.mass(i) * v[x(i)].powi(2)).sum();
    let rot: f64 = (1..=4)
        .map(|k| p.wheel_inertias[k - 1] * v[theta(k)].powi(2))
        .sum();
    0.5 * (trans + rot)
}

/// Elastic potential energy ½ Σ k_s e_s², J.
pub fn elastic(p: &DrivetrainParams, q: &Coords) -> f64 {
    let k = element_stiffness(p);
    0.5 * stretches(p, q)
        .iter()
        .zip(k)
        .map(|(e, k)| k * e * e)
        .sum::<f64>()
}

/// Grade potential Σ m_i g sin α x_i, J (α rad, positive uphill; g m/s²).
pub fn grade_potential(p: &DrivetrainParams, q: &Coords, g: f64, slope: f64) -> f64 {
    (1..=10).map(|i| p.mass(i) * q[x(i)]).sum::<f64>() * g * slope.sin()
}

/// Potential energy U(X) = elastic + grade, J.
pub fn potential(p: &DrivetrainParams, q: &Coords, g: f64, slope: f64) -> f64 {
    elastic(p, q) + grade_potential(p, q, g, slope)
}

/// Rayleigh dissipation function D(Ẋ), W (half the dissipated power).
pub fn dissipation(p: &DrivetrainParams, v: &Coords) -> f64 {
    let c = element_damping(p);
    0.5 * stretches(p, v)
        .iter()
        .zip(c)
        .map(|(e, c)| c * e * e)
        .sum::<f64>()
}

/// M, C, K and F of M Ẍ + C Ẋ + K X = F.
#[derive(Clone, Debug, PartialEq)]
pub struct Matrices {
    /// Mass matrix, kg (kg m² on the rotations).
    pub m: Mat,
    /// Damping matrix.
    pub c: Mat,
    /// Stiffness matrix.
    pub k: Mat,
    /// Generalized forces: the grade load (N) and the drive torque on θ1 (N m).
    pub f: Coords,
}

/// The Hessian of a quadratic form `q(v) = ½ vᵀ A v`, by polarization (exact up to rounding).
pub fn quadratic_form_matrix(q: impl Fn(&Coords) -> f64) -> Mat {
    let unit = |i: usize| {
        let mut e = Coords::zeros();
        e[i] = 1.0;
        e
    };
    let diag: Vec<f64> = (0..N).map(|i| q(&unit(i))).collect();
    Mat::from_fn(|i, j| {
        if i == j {
            2.0 * diag[i]
        } else {
            q(&(unit(i) + unit(j))) - diag[i] - diag[j]
        }
    })
}

/// The linear-term forces −∂U/∂X at X = 0 of an energy U with even quadratic part, by central
/// differences over unit vectors (exact for quadratic + linear U).
pub fn linear_forces(u: impl Fn(&Coords) -> f64) -> Coords {
    Coords::from_fn(|i, _| {
        let mut e = Coords::zeros();
        e[i] = 1.0;
        0.5 * (u(&-e) - u(&e))
    })
}

/// Assembles the matrices for slope `slope` (rad, uphill positive), gravity `g` (m/s²) and
/// drive torque `torque` (N m on the drive wheel, positive driving forward).
pub fn assemble(p: &DrivetrainParams, g: f64, slope: f64, torque: f64) -> Matrices {
    let m = quadratic_form_matrix(|v| kinetic(p, v));
    let c = quadratic_form_matrix(|v| dissipation(p, v));
    let k = quadratic_form_matrix(|q| elastic(p, q));
    let mut f = linear_forces(|q| potential(p, q, g, slope));
    f[theta(1)] += torque;
    Matrices { m, c, k, f }
}

impl Matrices {
    /// Static deflection X = K⁻¹ F (None when K is singular), m and rad.
    pub fn static_deflection(&self) -> Option<Coords> {
        self.k.cholesky().map(|ch| ch.solve(&self.f))
    }

    /// Accelerations Ẍ = M⁻¹ (F − C Ẋ − K X) for a given F.
    pub fn accelerations(&self, f: &Coords, q: &Coords, v: &Coords) -> Coords {
        let rhs = f - self.c * v - self.k * q;
        // M is diagonal for this model, but solve generally.
        self.m
            .cholesky()
            .expect("the mass matrix is positive definite")
            .solve(&rhs)
    }
}
