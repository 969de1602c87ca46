//! The lunar rovers' fixed RK4 step ([`trrex_models::lunar::STEP`]) is inside RK4's stability
//! region for every architecture, standing and driving, with the stiction transition of the DRM
//! regolith at its steepest load (the stiction load cap): every eigenvalue λ of the linearised
//! system faster than 0.1/h, scaled by that cap, gives `|R(hλ)| ≤ 1` with R RK4's stability polynomial. A stiffer
//! element (a lower stiction velocity, a higher PD gain) fails this before it fails a run.

use nalgebra::{Complex, DMatrix};
use trrex_models::integrate::dynamic::{DynSystem, Rk4Dyn};
use trrex_models::lunar::drive::Drive;
use trrex_models::lunar::rover::STICTION_LOAD_FACTOR;
use trrex_models::lunar::{builtin, drm, Rover, ARCHITECTURES, STEP};

/// Eigenvalues of the finite-difference Jacobian of the motion states (the two energy
/// quadratures excluded).
fn spectrum(rover: &mut Rover, y: &[f64]) -> Vec<Complex<f64>> {
    let n = y.len() - 2;
    let sys = &mut rover.system;
    let mut j = DMatrix::zeros(n, n);
    let (mut fp, mut fm) = (vec![0.0; n + 2], vec![0.0; n + 2]);
    for c in 0..n {
        let e = 1e-7 * (1.0 + y[c].abs());
        let (mut yp, mut ym) = (y.to_vec(), y.to_vec());
        yp[c] += e;
        ym[c] -= e;
        sys.rhs(0.0, &yp, &mut fp);
        sys.rhs(0.0, &ym, &mut fm);
        for r in 0..n {
            j[(r, c)] = (fp[r] - fm[r]) / (2.0 * e);
        }
    }
    j.complex_eigenvalues().iter().copied().collect()
}

/// |R(z)| of classical RK4.
fn rk4_amplification(z: Complex<f64>) -> f64 {
    let one = Complex::new(1.0, 0.0);
    (one + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0).norm()
}

#[test]
fn the_fixed_step_is_stable_for_every_architecture_standing_and_driving() {
    for name in ARCHITECTURES {
        for speed in [0.0, 1.0] {
            let mut r = Rover::new(builtin(name).unwrap().unwrap(), drm::drm3()).unwrap();
            let y0 = r.state_on_ground(0.0, 0.0, 0.0, 0.0, 0.0);
            r.set_drive(&Drive::straight(speed));
            let mut rk = Rk4Dyn::new(STEP, 0.0, y0);
            rk.advance(&mut r.system, 3.0).unwrap();
            let y = rk.state().1.to_vec();
            let eig = spectrum(&mut r, &y);
            // The fast modes only: the slow ones (rigid-body drift, λ ≈ 0) are the physics the
            // step resolves, with |R| ≈ 1 either side.
            let worst = eig
                .iter()
                .map(|l| l * STEP * STICTION_LOAD_FACTOR)
                .filter(|z| z.norm() > 0.1)
                .map(rk4_amplification)
                .fold(0.0, f64::max);
            let radius = eig.iter().map(|l| l.norm()).fold(0.0, f64::max);
            eprintln!(
                "{name} at {speed} m/s: spectral radius {radius:.0} 1/s, worst |R| {worst:.3}"
            );
            assert!(
                worst <= 1.0,
                "{name} at {speed} m/s: |R(h λ)| = {worst} with spectral radius {radius} 1/s"
            );
        }
    }
}
