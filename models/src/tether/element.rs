//! The tether as a force element between two attachment points: the line law and the winch
//! solved together, the forces on the two halves and the energy terms of the balance in the
//! [module docs](super).

use super::line::LineLaw;
use super::winch::Winch;
use super::TetherParams;
use nalgebra::Vector3;

/// An attachment point of the line: position (m) and velocity (m/s), terrain frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attachment {
    /// Position (m).
    pub position: Vector3<f64>,
    /// Velocity (m/s).
    pub velocity: Vector3<f64>,
}

/// The line and its winch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tether {
    /// Constitutive law of the line.
    pub line: LineLaw,
    /// The winch on half 1.
    pub winch: Winch,
}

/// Everything the tether is at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TetherState {
    /// Chord length `d` between the attachments (m).
    pub chord: f64,
    /// Chord rate `ḋ` (m/s), positive when the halves separate.
    pub chord_rate: f64,
    /// Unit vector from attachment 1 to attachment 2 (zero when they coincide).
    pub direction: Vector3<f64>,
    /// Free length `L₀` (m).
    pub free_length: f64,
    /// Free-length rate `L̇₀` (m/s, + pays out).
    pub free_length_rate: f64,
    /// Strain `ε = d/L₀ − 1` (-), negative when slack.
    pub strain: f64,
    /// Strain rate `ε̇` (1/s).
    pub strain_rate: f64,
    /// Tension `T` (N, ≥ 0).
    pub tension: f64,
    /// The winch's clutch is slipping.
    pub slipping: bool,
    /// The drum is at a capacity stop.
    pub at_stop: bool,
}

impl Tether {
    /// The tether of a (validated) parameter set.
    pub fn new(p: &TetherParams) -> Self {
        Self {
            line: LineLaw::new(p),
            winch: Winch::new(p),
        }
    }

    /// The tether's state for free length `free_length` (m, > 0; the drum stops keep it at or
    /// above `L_min`), reel command `command` (m/s, + pays out) and the two attachments.
    pub fn evaluate(
        &self,
        free_length: f64,
        command: f64,
        first: &Attachment,
        second: &Attachment,
    ) -> TetherState {
        debug_assert!(free_length > 0.0, "free length {free_length} m");
        let span = second.position - first.position;
        let chord = span.norm();
        let direction = if chord > 0.0 {
            span / chord
        } else {
            Vector3::zeros()
        };
        let chord_rate = direction.dot(&(second.velocity - first.velocity));
        let l0 = free_length;
        let strain = chord / l0 - 1.0;
        // T(L̇₀) = a − c·L̇₀ while taut (ε̇ = ḋ/L₀ − d·L̇₀/L₀²).
        let damping = self.line.damping(strain);
        let (a, c) = if strain > 0.0 {
            let a = self.line.elastic_tension(strain) + damping * chord_rate / l0;
            (a, damping * chord / (l0 * l0))
        } else {
            (0.0, 0.0)
        };
        let reel = self.winch.solve(l0, command, a, c);
        TetherState {
            chord,
            chord_rate,
            direction,
            free_length: l0,
            free_length_rate: reel.rate,
            strain,
            strain_rate: chord_rate / l0 - chord * reel.rate / (l0 * l0),
            tension: reel.tension,
            slipping: reel.slipping,
            at_stop: reel.at_stop,
        }
    }

    /// Elastic energy stored in the line (J).
    pub fn elastic_energy(&self, s: &TetherState) -> f64 {
        self.line.elastic_energy(s.free_length, s.strain)
    }

    /// Power leaving through the drum (W): `T·(1 + ε)·L̇₀ − ½·EA·ε²·L̇₀`, positive when paying
    /// out under tension, negative when hauling in.
    pub fn drum_power(&self, s: &TetherState) -> f64 {
        let strain = s.strain.max(0.0);
        let carried = 0.5 * self.line.axial_stiffness * strain * strain;
        (s.tension * (1.0 + strain) - carried) * s.free_length_rate
    }

    /// Power dissipated in the line (W, ≥ 0): `(T − EA·ε)·L₀·ε̇`.
    pub fn dissipation(&self, s: &TetherState) -> f64 {
        (s.tension - self.line.elastic_tension(s.strain)) * s.free_length * s.strain_rate
    }
}

impl TetherState {
    /// Force of the line on half 1 (N): toward half 2.
    pub fn force_on_first(&self) -> Vector3<f64> {
        self.direction * self.tension
    }

    /// Force of the line on half 2 (N): toward half 1.
    pub fn force_on_second(&self) -> Vector3<f64> {
        -self.direction * self.tension
    }
}
