//! Test systems and checks shared by the integrator tests.

use nalgebra::Vector1;
use trrex_models::integrate::OdeSystem;

/// `y' = -y + sin t`, `y(0) = 1`: `y = 1.5 e^-t + (sin t - cos t)/2`. Records the latest time
/// at which the right-hand side was evaluated.
#[derive(Default)]
pub struct Forced {
    pub t_max_eval: f64,
}

impl OdeSystem<1> for Forced {
    fn rhs(&mut self, t: f64, y: &Vector1<f64>, dy: &mut Vector1<f64>) {
        self.t_max_eval = self.t_max_eval.max(t);
        dy[0] = -y[0] + t.sin();
    }
}

/// Exact solution of [`Forced`].
pub fn forced_exact(t: f64) -> f64 {
    1.5 * (-t).exp() + 0.5 * (t.sin() - t.cos())
}

/// Asserts that errors at successively halved steps fall with an observed order in `range`.
pub fn assert_observed_order(errors: &[f64], range: std::ops::Range<f64>) {
    for pair in errors.windows(2) {
        let order = (pair[0] / pair[1]).log2();
        eprintln!(
            "observed order {order:.3} (errors {:.3e} -> {:.3e})",
            pair[0], pair[1]
        );
        assert!(
            range.contains(&order),
            "observed order {order}, errors {errors:?}"
        );
    }
}
