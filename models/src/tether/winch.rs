//! The winch: reel-speed limit, tension-limiting slip clutch and drum capacity (derivation in
//! the [module docs](super)).

use super::TetherParams;

/// Winch limits; the free length `L₀` itself is a state the caller integrates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Winch {
    /// Reel-speed limit `v_max` (m/s).
    pub reel_speed_max: f64,
    /// Slip-clutch tension `T_max` (N).
    pub tension_max: f64,
    /// Slipping clutch's viscous coefficient `b` (N s/m).
    pub clutch_damping: f64,
    /// Free length with the drum full (m).
    pub length_min: f64,
    /// Free length with the drum empty (m).
    pub length_max: f64,
}

/// The reel rate and the tension it leaves in the line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reel {
    /// Free-length rate `L̇₀` (m/s, + pays out).
    pub rate: f64,
    /// Line tension at that rate (N).
    pub tension: f64,
    /// The clutch is slipping (tension above `T_max`).
    pub slipping: bool,
    /// The drum is at a capacity stop (full or empty) and holds the line.
    pub at_stop: bool,
}

impl Winch {
    /// The winch of a parameter set.
    pub fn new(p: &TetherParams) -> Self {
        Self {
            reel_speed_max: p.reel_speed_max,
            tension_max: p.tension_max,
            clutch_damping: p.clutch_damping,
            length_min: p.length_min,
            length_max: p.length_max,
        }
    }

    /// The commanded reel rate `sat(u, ±v_max)` (m/s) for a command `command` (m/s, + pays
    /// out); a non-finite command holds the drum.
    pub fn commanded_rate(&self, command: f64) -> f64 {
        if command.is_finite() {
            command.clamp(-self.reel_speed_max, self.reel_speed_max)
        } else {
            0.0
        }
    }

    /// Solves the reel rate and the tension together at free length `free_length` (m).
    ///
    /// The tension is affine in the reel rate while the line is taut, `T(L̇₀) = a − c·L̇₀`
    /// with `c ≥ 0` (paying out relaxes the line), before the clamp at zero; the caller passes
    /// `a` (N) and `c` (N s/m) from the line law. The clutch law `L̇₀ = u + max(0, T − T_max)/b`
    /// is increasing in `T`, so the pair has exactly one solution, found in closed form: first
    /// without slip; if that tension exceeds `T_max`, the slipping branch
    /// `L̇₀ = (b·u + a − T_max)/(b + c)`. The drum stops clamp the rate last.
    pub fn solve(&self, free_length: f64, command: f64, a: f64, c: f64) -> Reel {
        let u = self.commanded_rate(command);
        let tension_at = |rate: f64| (a - c * rate).max(0.0);
        let mut rate = u;
        let mut tension = tension_at(u);
        let mut slipping = false;
        if tension > self.tension_max {
            rate = (self.clutch_damping * u + a - self.tension_max) / (self.clutch_damping + c);
            tension = tension_at(rate);
            slipping = true;
        }
        let full = free_length <= self.length_min && rate < 0.0;
        let empty = free_length >= self.length_max && rate > 0.0;
        if full || empty {
            rate = 0.0;
            tension = tension_at(0.0);
            slipping = false;
        }
        Reel {
            rate,
            tension,
            slipping,
            at_stop: full || empty,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn winch() -> Winch {
        Winch {
            reel_speed_max: 0.2,
            tension_max: 100.0,
            clutch_damping: 1000.0,
            length_min: 1.0,
            length_max: 10.0,
        }
    }

    #[test]
    fn command_is_saturated_at_the_reel_speed() {
        let w = winch();
        assert_eq!(w.commanded_rate(1.0), 0.2);
        assert_eq!(w.commanded_rate(-1.0), -0.2);
        assert_eq!(w.commanded_rate(0.05), 0.05);
        assert_eq!(w.commanded_rate(f64::NAN), 0.0);
    }

    #[test]
    fn below_the_clutch_tension_the_drum_follows_the_command() {
        let r = winch().solve(5.0, -0.1, 50.0, 10.0);
        assert_eq!(r.rate, -0.1);
        assert_eq!(r.tension, 51.0);
        assert!(!r.slipping);
    }

    #[test]
    fn above_the_clutch_tension_it_pays_out_and_the_pair_is_consistent() {
        let w = winch();
        // Hauling in against 300 N of elastic tension, c = 0: T stays 300 N and the clutch pays
        // out (300 − 100)/1000 = 0.2 m/s on top of the −0.1 m/s command.
        let r = w.solve(5.0, -0.1, 300.0, 0.0);
        assert!(r.slipping);
        assert!((r.rate - 0.1).abs() < 1e-15);
        assert_eq!(r.tension, 300.0);
        // With damping the solution satisfies both laws at once.
        let (a, c) = (300.0, 500.0);
        let r = w.solve(5.0, -0.1, a, c);
        assert!((r.tension - (a - c * r.rate)).abs() < 1e-12);
        let clutch = -0.1 + (r.tension - w.tension_max) / w.clutch_damping;
        assert!((r.rate - clutch).abs() < 1e-15);
        assert!(r.tension > w.tension_max);
    }

    #[test]
    fn the_drum_stops_hold_the_line() {
        let w = winch();
        let full = w.solve(1.0, -0.2, 10.0, 0.0);
        assert_eq!(full.rate, 0.0);
        assert!(full.at_stop);
        let empty = w.solve(10.0, 0.2, 0.0, 0.0);
        assert_eq!(empty.rate, 0.0);
        // At the empty stop the clutch cannot pay out any more: the line takes the load.
        let tied = w.solve(10.0, 0.0, 500.0, 0.0);
        assert_eq!((tied.rate, tied.tension), (0.0, 500.0));
        // Leaving a stop is allowed.
        assert_eq!(w.solve(1.0, 0.2, 0.0, 0.0).rate, 0.2);
    }
}
