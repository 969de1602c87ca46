//! Modal analysis of M Ẍ + C Ẋ + K X = F.
//!
//! - Undamped modes: the generalized symmetric eigenproblem K φ = ω² M φ, reduced with the
//!   Cholesky factor M = L Lᵀ to the standard symmetric problem (L⁻¹ K L⁻ᵀ) y = ω² y (nalgebra
//!   `SymmetricEigen`), φ = L⁻ᵀ y, so the shapes are mass-normalized (φᵀ M φ = 1).
//! - Damping ratios: the classical modal estimate ζ_i = φ_iᵀ C φ_i / (2 ω_i) (exact for
//!   proportional damping), and the exact complex eigenvalues λ of the first-order system
//!   [[0, I], [−M⁻¹K, −M⁻¹C]] (Schur decomposition), with ζ = −Re λ / |λ| and the damped
//!   frequency |Im λ|.

use nalgebra::{DMatrix, SymmetricEigen};

use crate::tracked::drivetrain::{Coords, Mat, Matrices, N};

/// One undamped mode.
#[derive(Clone, Debug, PartialEq)]
pub struct Mode {
    /// Natural angular frequency ω, rad/s.
    pub omega: f64,
    /// Natural frequency ω / 2π, Hz.
    pub frequency_hz: f64,
    /// Modal damping ratio φᵀ C φ / (2 ω), –.
    pub damping_ratio: f64,
    /// Mass-normalized shape φ (m or rad per √kg).
    pub shape: Coords,
}

/// A complex eigenvalue of the damped system.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DampedMode {
    /// Undamped-equivalent angular frequency |λ|, rad/s.
    pub omega: f64,
    /// Damped angular frequency |Im λ|, rad/s.
    pub damped_omega: f64,
    /// Damping ratio −Re λ / |λ|, –.
    pub damping_ratio: f64,
}

/// The undamped modes, ascending in frequency (None if M is not positive definite).
pub fn undamped_modes(sys: &Matrices) -> Option<Vec<Mode>> {
    let l = sys.m.cholesky()?.l();
    let l_inv = l.try_inverse()?;
    let a: Mat = l_inv * sys.k * l_inv.transpose();
    let a = (a + a.transpose()) * 0.5;
    let eig = SymmetricEigen::new(a);
    let mut modes: Vec<Mode> = (0..N)
        .map(|i| {
            let w2 = eig.eigenvalues[i].max(0.0);
            let omega = w2.sqrt();
            let shape: Coords = l_inv.transpose() * eig.eigenvectors.column(i);
            let modal_c = (shape.transpose() * sys.c * shape)[(0, 0)];
            Mode {
                omega,
                frequency_hz: omega / std::f64::consts::TAU,
                damping_ratio: if omega > 0.0 {
                    modal_c / (2.0 * omega)
                } else {
                    f64::INFINITY
                },
                shape,
            }
        })
        .collect();
    modes.sort_by(|a, b| a.omega.total_cmp(&b.omega));
    Some(modes)
}

/// The damped modes from the state matrix's eigenvalues: one per complex-conjugate pair (or
/// real eigenvalue of an overdamped mode), ascending in |λ| (None if M is singular).
pub fn damped_modes(sys: &Matrices) -> Option<Vec<DampedMode>> {
    let m_inv = sys.m.try_inverse()?;
    let mut a = DMatrix::<f64>::zeros(2 * N, 2 * N);
    for i in 0..N {
        a[(i, N + i)] = 1.0;
    }
    let mk = -(m_inv * sys.k);
    let mc = -(m_inv * sys.c);
    for i in 0..N {
        for j in 0..N {
            a[(N + i, j)] = mk[(i, j)];
            a[(N + i, N + j)] = mc[(i, j)];
        }
    }
    let lambdas = a.complex_eigenvalues();
    let mut modes: Vec<DampedMode> = lambdas
        .iter()
        .filter(|l| l.im >= 0.0)
        .map(|l| {
            let omega = l.norm();
            DampedMode {
                omega,
                damped_omega: l.im.abs(),
                damping_ratio: if omega > 0.0 { -l.re / omega } else { 1.0 },
            }
        })
        .collect();
    modes.sort_by(|a, b| a.omega.total_cmp(&b.omega));
    Some(modes)
}
