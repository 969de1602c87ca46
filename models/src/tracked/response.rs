//! Time response of the 14-DOF drivetrain to a drive-torque step on a grade.
//!
//! The state is [X, Ẋ, E_d] (29 values): the coordinates, their rates and the energy
//! dissipated so far, E_d = ∫ Ẋᵀ C Ẋ dt (J, the work of the damping forces, twice the
//! dissipation function D). Integrated with the project's Dopri5 at tight tolerances. The
//! vehicle starts at rest in its static deflection under the grade load alone; the drive
//! torque steps from 0 to `torque` at t = 0.

use nalgebra::SVector;

use crate::integrate::{Dopri5, Dopri5Options, IntegrationError, NoEvents, OdeSystem};
use crate::tracked::drivetrain::{self, Coords, DrivetrainParams, Mat, Matrices, N};

/// State length: X, Ẋ, E_d.
pub const STATE: usize = 2 * N + 1;

/// The linear system with a constant load.
pub struct Linear {
    /// M⁻¹.
    pub m_inv: Mat,
    /// C.
    pub c: Mat,
    /// K.
    pub k: Mat,
    /// F.
    pub f: Coords,
}

impl Linear {
    /// From assembled matrices (None if M is singular).
    pub fn new(sys: &Matrices) -> Option<Self> {
        Some(Self {
            m_inv: sys.m.try_inverse()?,
            c: sys.c,
            k: sys.k,
            f: sys.f,
        })
    }
}

impl OdeSystem<STATE> for Linear {
    fn rhs(&mut self, _t: f64, y: &SVector<f64, STATE>, dy: &mut SVector<f64, STATE>) {
        let q: Coords = y.fixed_rows::<N>(0).into();
        let v: Coords = y.fixed_rows::<N>(N).into();
        let cv = self.c * v;
        let a = self.m_inv * (self.f - cv - self.k * q);
        dy.fixed_rows_mut::<N>(0).copy_from(&v);
        dy.fixed_rows_mut::<N>(N).copy_from(&a);
        dy[2 * N] = v.dot(&cv);
    }
}

/// One sample of the response.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time since the step, s.
    pub t: f64,
    /// Coordinates X.
    pub q: Coords,
    /// Rates Ẋ.
    pub v: Coords,
    /// Energy dissipated since the step, J.
    pub dissipated: f64,
}

/// The response to a drive-torque step: samples every `dt` s up to `duration` s.
#[derive(Clone, Debug)]
pub struct StepResponse {
    /// The matrices after the step (grade load and torque).
    pub after: Matrices,
    /// Static deflection under the grade load alone (the initial state).
    pub initial: Coords,
    /// Static deflection after the step, K⁻¹F.
    pub final_deflection: Coords,
    /// The samples (the first at t = 0).
    pub samples: Vec<Sample>,
    /// g, m/s².
    pub g: f64,
    /// Slope, rad.
    pub slope: f64,
    /// Drive torque after the step, N m.
    pub torque: f64,
}

/// Computes the response to a torque step from 0 to `torque` N m on slope `slope` rad.
pub fn torque_step(
    p: &DrivetrainParams,
    g: f64,
    slope: f64,
    torque: f64,
    duration: f64,
    dt: f64,
) -> Result<StepResponse, IntegrationError> {
    let before = drivetrain::assemble(p, g, slope, 0.0);
    let after = drivetrain::assemble(p, g, slope, torque);
    let singular = || IntegrationError::BadInput("K is singular (ground_stiffness = 0?)".into());
    let initial = before.static_deflection().ok_or_else(singular)?;
    let final_deflection = after.static_deflection().ok_or_else(singular)?;
    let mut sys =
        Linear::new(&after).ok_or_else(|| IntegrationError::BadInput("M is singular".into()))?;
    let mut y0 = SVector::<f64, STATE>::zeros();
    y0.fixed_rows_mut::<N>(0).copy_from(&initial);
    let opts = Dopri5Options {
        rtol: 1e-10,
        atol: 1e-14,
        ..Dopri5Options::default()
    };
    let mut ode = Dopri5::new(opts, 0.0, y0);
    let steps = (duration / dt).round() as usize;
    let mut samples = Vec::with_capacity(steps + 1);
    let sample = |t: f64, y: &SVector<f64, STATE>| Sample {
        t,
        q: y.fixed_rows::<N>(0).into(),
        v: y.fixed_rows::<N>(N).into(),
        dissipated: y[2 * N],
    };
    samples.push(sample(0.0, &y0));
    for i in 1..=steps {
        let t = i as f64 * dt;
        ode.advance(&mut sys, &NoEvents, t)?;
        let (_, y) = ode.state();
        samples.push(sample(t, y));
    }
    Ok(StepResponse {
        after,
        initial,
        final_deflection,
        samples,
        g,
        slope,
        torque,
    })
}

impl StepResponse {
    /// Mechanical energy of a sample from the energy functions themselves, J:
    /// T(Ẋ) + U(X) − M θ1 (the drive torque as a constant potential). Its drop since t = 0
    /// must equal the energy the damping matrix dissipated.
    pub fn energy(&self, p: &DrivetrainParams, s: &Sample) -> f64 {
        drivetrain::kinetic(p, &s.v) + drivetrain::potential(p, &s.q, self.g, self.slope)
            - self.torque * s.q[drivetrain::theta(1)]
    }
}
