//! The line's constitutive law: a Kelvin–Voigt element in strain that only pulls (derivation in
//! the [module docs](super)).

use super::TetherParams;

/// The line's tension law `T = max(0, EA·ε + EA·τ·S(ε/ε_d)·ε̇)` for `ε > 0`, else 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineLaw {
    /// Axial stiffness `EA` (N).
    pub axial_stiffness: f64,
    /// Retardation time `τ` (s).
    pub retardation_time: f64,
    /// Damping ramp strain `ε_d` (-); 0 for damping from the first touch.
    pub damping_strain: f64,
}

impl LineLaw {
    /// The law of a parameter set.
    pub fn new(p: &TetherParams) -> Self {
        Self {
            axial_stiffness: p.axial_stiffness,
            retardation_time: p.retardation_time,
            damping_strain: p.damping_strain,
        }
    }

    /// Elastic tension `EA·ε` (N) at strain `strain` (-), 0 when slack.
    pub fn elastic_tension(&self, strain: f64) -> f64 {
        if strain <= 0.0 {
            0.0
        } else {
            self.axial_stiffness * strain
        }
    }

    /// Damping coefficient on the strain rate, `EA·τ·S(ε/ε_d)` (N s), 0 when slack.
    pub fn damping(&self, strain: f64) -> f64 {
        if strain <= 0.0 {
            return 0.0;
        }
        let ramp = if self.damping_strain > 0.0 {
            smooth_step(strain / self.damping_strain)
        } else {
            1.0
        };
        self.axial_stiffness * self.retardation_time * ramp
    }

    /// Tension (N, ≥ 0) at strain `strain` (-) and strain rate `strain_rate` (1/s).
    pub fn tension(&self, strain: f64, strain_rate: f64) -> f64 {
        if strain <= 0.0 {
            return 0.0;
        }
        (self.elastic_tension(strain) + self.damping(strain) * strain_rate).max(0.0)
    }

    /// Elastic energy (J) of a line of free length `free_length` (m) at strain `strain`:
    /// `½·EA·L₀·ε²` while taut, 0 when slack.
    pub fn elastic_energy(&self, free_length: f64, strain: f64) -> f64 {
        if strain <= 0.0 {
            0.0
        } else {
            0.5 * self.axial_stiffness * free_length * strain * strain
        }
    }
}

/// Smooth cubic step `3s² − 2s³`, 0 below 0 and 1 above 1.
fn smooth_step(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> LineLaw {
        LineLaw {
            axial_stiffness: 1000.0,
            retardation_time: 0.1,
            damping_strain: 0.01,
        }
    }

    #[test]
    fn slack_line_carries_nothing_whatever_its_rate() {
        let l = law();
        assert_eq!(l.tension(-1e-3, 10.0), 0.0);
        assert_eq!(l.tension(0.0, 10.0), 0.0);
        assert_eq!(l.elastic_energy(5.0, -0.1), 0.0);
    }

    #[test]
    fn taut_line_pulls_and_never_pushes() {
        let l = law();
        // Elastic part at full damping strain: EA·ε.
        assert_eq!(l.tension(0.02, 0.0), 20.0);
        // Stretching adds tension, releasing removes it, and never below zero.
        assert!(l.tension(0.02, 1.0) > 20.0);
        assert!(l.tension(0.02, -1.0) < 20.0);
        assert_eq!(l.tension(0.02, -1e3), 0.0);
    }

    #[test]
    fn damping_ramps_in_so_tension_is_continuous_at_going_taut() {
        let l = law();
        // Just taut and stretching fast: the tension is still near zero.
        assert!(l.tension(1e-9, 100.0) < 2e-6);
        assert_eq!(l.damping(0.01), 100.0);
        assert_eq!(l.damping(0.005), 50.0);
    }
}
