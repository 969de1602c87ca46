//! The time grid of a run: start, stop, communication step, and the points t_k = t0 + k·h
//! (no accumulated rounding; the last point is the stop time exactly).

use crate::error::MasterError;

/// Time span and communication step of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Experiment {
    /// Start time, s.
    pub start_time: f64,
    /// Stop time, s (hit exactly by the last step).
    pub stop_time: f64,
    /// Communication step, s.
    pub step: f64,
    /// Relative tolerance passed to `fmi2SetupExperiment`, if any.
    pub tolerance: Option<f64>,
}

impl Experiment {
    /// Checks the times: finite, stop after start, step positive.
    pub fn validate(&self) -> Result<(), MasterError> {
        let Experiment {
            start_time: t0,
            stop_time: t1,
            step: h,
            ..
        } = *self;
        if !(t0.is_finite() && t1.is_finite() && h.is_finite()) {
            return Err(MasterError::Config(format!(
                "start time {t0}, stop time {t1} and step {h} must be finite numbers"
            )));
        }
        if t1 <= t0 {
            return Err(MasterError::Config(format!(
                "stop time {t1} s must be after the start time {t0} s"
            )));
        }
        if h <= 0.0 {
            return Err(MasterError::Config(format!(
                "step size {h} s must be positive"
            )));
        }
        if (t1 - t0) / h > 1e9 {
            return Err(MasterError::Config(format!(
                "step {h} s gives more than 1e9 steps over [{t0}, {t1}] s"
            )));
        }
        Ok(())
    }

    /// Number of communication steps: ⌈(stop − start)/h⌉, where a ratio within 1e-9 of an
    /// integer counts as that integer (so 0.3/0.1 is 3 steps, not 4).
    pub fn step_count(&self) -> u64 {
        let r = (self.stop_time - self.start_time) / self.step;
        let nearest = r.round();
        if (r - nearest).abs() <= 1e-9 * nearest.max(1.0) {
            nearest.max(1.0) as u64
        } else {
            r.ceil() as u64
        }
    }

    /// Communication point k: start + k·h (no accumulated rounding), the stop time at k = n.
    pub fn point(&self, k: u64) -> f64 {
        if k >= self.step_count() {
            self.stop_time
        } else {
            self.start_time + k as f64 * self.step
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn exp(t0: f64, t1: f64, h: f64) -> Experiment {
        Experiment {
            start_time: t0,
            stop_time: t1,
            step: h,
            tolerance: None,
        }
    }

    #[test]
    fn step_count_treats_near_integer_ratios_as_integers() {
        assert_eq!(exp(0.0, 0.3, 0.1).step_count(), 3);
        assert_eq!(exp(0.0, 1.0, 0.3).step_count(), 4);
        assert_eq!(exp(0.0, 1.0, 2.0).step_count(), 1);
        assert_eq!(exp(0.0, 10.0, 1e-3).step_count(), 10_000);
    }

    #[test]
    fn points_do_not_accumulate_rounding_and_end_exactly_at_stop() {
        let e = exp(0.0, 0.3, 0.1);
        assert_eq!(e.point(3), 0.3);
        let e = exp(0.0, 1.0, 0.3);
        assert_eq!(e.point(4), 1.0);
        assert_eq!(e.point(3), 3.0 * 0.3);
        let e = exp(0.0, 100.0, 0.01);
        // Summing 0.01 ten thousand times drifts; k·h does not.
        let summed: f64 = (0..7777).map(|_| 0.01).sum();
        assert_ne!(summed, 77.77);
        assert!((e.point(7777) - 77.77).abs() < 1e-12);
        assert_eq!(e.point(10_000), 100.0);
    }

    #[test]
    fn bad_experiments_are_refused() {
        assert!(exp(1.0, 1.0, 0.1).validate().is_err());
        assert!(exp(0.0, 1.0, 0.0).validate().is_err());
        assert!(exp(0.0, 1.0, -0.1).validate().is_err());
        assert!(exp(0.0, f64::NAN, 0.1).validate().is_err());
        assert!(exp(0.0, 1.0, 0.1).validate().is_ok());
    }
}
