//! Tethered mode: TRREx split into its two halves at a crater, one anchored on the rim, the
//! other lowered down the wall on the winch's line and hauled back until the halves re-dock.
//!
//! # Model
//!
//! Frame: the terrain frame of [`crate::terrain::ground`] (x forward toward the crater, y left,
//! z up; gravity `(0, 0, −g)`), on the [`super::crater`] profile. SI units throughout.
//!
//! * **Halves.** Each half `i` is a rigid body that translates only: mass `m_i` (kg), centre
//!   `p_i`, velocity `v_i`. It meets the ground as a ball of the shell's radius `R` about its
//!   centre (its legs folded onto the shell). Rotation is not modelled: with brakes on and the
//!   legs folded a half slides on its shell rather than rolls (assumption; the dissertation
//!   gives no figures for the halves).
//! * **Ground contact.** With the distance `d(p_i)` from the centre to the closest point of the
//!   crater's profile and the unit normal `n` from that point to the centre ([`ball_distance`]:
//!   exact for a ball, where the terrain's vertical projection is not), the penetration is `δ = R − d`, its rate
//!   `δ̇ = −v·n`; the normal force `F_N n` follows the material's penalty law
//!   ([`crate::contact::NormalLaw`]). The tangential slip velocity is `v_t = v − (v·n)n` and
//!   friction `−μ(|v_t|)·F_N·v_t/|v_t|` with the stiction law of the material (μ_s at `v_s`,
//!   μ_k from `v_d`).
//! * **Anchor** (half 1, while the `anchor` input is on). The brakes lock and the legs dig in:
//!   instead of friction the ground holds half 1 to its anchor point `a` by a tangential spring
//!   and damper, `f = k_a·δ_t + c_a·v_t` with `δ_t` the tangential part of `p₁ − a`, up to the
//!   holding force `μ_a·F_N`: the force is `−f·min(1, μ_a F_N/|f|)`. Beyond it the anchor drags:
//!   `ȧ = max(0, k_a|δ_t| − μ_a F_N)/b_a · δ_t/|δ_t|` (a viscous slip like the winch clutch's),
//!   so a pull above the holding force moves the anchor point instead of tearing the spring.
//!   Switching the anchor on sets `a = p₁` (no initial force).
//! * **Tether** ([`super::Tether`]): the line between the two centres, paid out and hauled in by
//!   the winch on half 1; the free length `L₀` is a state. The line is a straight chord: it does
//!   not touch the terrain (a real line bearing on the rim edge would take some of the load by
//!   friction there; with half 1 close to the edge the chord passes through the fillet only).
//! * **Docking.** The halves dock when the drum is full (`L₀` at `L_min`), the chord is within
//!   `tolerance` of `L_min` and they close slower than `speed`; checked at communication
//!   points ([`Halves::advance_to`]). Docking merges the velocities into the common one that
//!   keeps the momentum, `v = (m₁v₁ + m₂v₂)/(m₁ + m₂)` (the relative kinetic energy is lost in
//!   the latch, [`HalvesOutputs::docking_loss`]); docked, the pair moves as one translating body
//!   `p₂ − p₁ = const`, the line carries nothing and the drum is locked.
//! * **Split** ([`Halves::split`]): from the closed sphere at rest, half 1 at
//!   `c − m₂/(m₁+m₂)·L_min·x̂` and half 2 at `c + m₁/(m₁+m₂)·L_min·x̂` (toward the crater), so the
//!   centre of mass stays above the sphere's centre `c` (±½L_min for equal halves), each set
//!   down touching the ground, the line at its minimum free length. Half 2's legs push it off toward the crater at the relative speed
//!   `push_speed` (it would not start down the gentle top of the rim's fillet by itself): half 2
//!   gets `+m₁/(m₁+m₂)·push·x̂` and half 1 recoils with `−m₂/(m₁+m₂)·push·x̂` on top of the
//!   sphere's velocity, so the momentum is kept; the legs add the kinetic energy
//!   `½·m₁m₂/(m₁+m₂)·push²`, and the energy balance starts after the split. A winch already
//!   paying out at the push speed takes the push without a jerk.
//!
//! # State and balance
//!
//! `y = (p₁, v₁, p₂, v₂, a, L₀, W_drum, W_line, W_ground)`: 19 numbers. The last three integrate
//! the power leaving through the drum ([`super::Tether::drum_power`]), the line's dissipation
//! ([`super::Tether::dissipation`]) and the power of every ground force on the halves (normal,
//! friction, anchor) `Σ F_ground·v_i`. With `E = Σ(½m_i|v_i|² + m_i g z_i) + U_line`, the
//! work–energy theorem gives
//!
//! ```text
//! E(t) + W_drum + W_line − W_ground + E_docking = E(0)
//! ```
//!
//! which [`HalvesOutputs::energy_residual`] reports and the tests hold to the integrator's
//! tolerance: a wrong sign in the line force, the drum power or a ground force breaks it.
//! With the anchor off and no ground contact (halves in the air) the line's forces are equal
//! and opposite along the chord, so the momentum changes only by gravity, `Σ m_i v_i` grows by
//! `(m₁+m₂) g t` downward — tested in free fall.
//!
//! Invariants checked in `models/tests/tether_halves.rs`: tension never negative; separation
//! never more than the paid-out length plus the line's stretch (at most 0.1 %, 700 N of elastic
//! tension); the energy balance; momentum in free fall; the lowered half reaching the floor,
//! coming back and docking; an anchor too weak for the line dragging; a snapshot taken
//! mid-winching continuing bit for bit.
//!
//! Operating note: the line is stiff (`EA/L₀` is 70 kN/m on 10 m), so a winch that steps its
//! speed lets the line go slack and snatch when the half catches up (several hundred newtons,
//! enough to drag the anchor). The tests and `scripts/tether_descent.rhai` ramp their commands
//! at 0.1 m/s² and take up slack slowly before hauling.

use super::crater::CraterParams;
use super::{Attachment, Tether, TetherParams, TetherState};
use crate::contact::NormalLaw;
use crate::integrate::{
    Dopri5, Dopri5Options, IntegrationError, LookAhead, NoEvents, OdeSystem, Reach, Stepper,
};
use crate::params::{check, ParamError, Rule};
use crate::terrain::profile::Profile;
use crate::terrain::{Material, Terrain};
use nalgebra::{SVector, Vector3};
use serde::{Deserialize, Serialize};

/// State size: p₁ v₁ p₂ v₂ a L₀ W_drum W_line W_ground.
pub const N: usize = 19;
type State = SVector<f64, N>;

const P1: usize = 0;
const V1: usize = 3;
const P2: usize = 6;
const V2: usize = 9;
const ANCHOR: usize = 12;
const L0: usize = 15;
const W_DRUM: usize = 16;
const W_LINE: usize = 17;
const W_GROUND: usize = 18;

/// The two halves (kg, m, m/s²).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HalvesParams {
    /// Mass of half 1, the anchored one with the winch (kg).
    pub mass1: f64,
    /// Mass of half 2, the lowered one (kg).
    pub mass2: f64,
    /// Shell radius: each half meets the ground as a ball of it (m).
    pub radius: f64,
    /// Gravitational acceleration (m/s²).
    pub g: f64,
}

/// Ground contact of the shells: penalty law and stiction friction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactParams {
    /// Linear contact stiffness (N/m).
    pub stiffness: f64,
    /// Full contact damping (N s/m).
    pub damping: f64,
    /// Depth over which the damping ramps in (m).
    pub damping_depth: f64,
    /// Static friction coefficient (-).
    pub mu_s: f64,
    /// Kinetic friction coefficient (-), ≤ mu_s.
    pub mu_k: f64,
    /// Slip speed at which mu_s is reached (m/s).
    pub v_s: f64,
    /// Slip speed from which mu_k holds (m/s), > v_s.
    pub v_d: f64,
}

/// The anchored half's hold on the ground.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnchorParams {
    /// Holding force over normal load, `μ_a` (-).
    pub mu: f64,
    /// Tangential stiffness `k_a` (N/m).
    pub stiffness: f64,
    /// Tangential damping `c_a` (N s/m).
    pub damping: f64,
    /// Drag coefficient beyond the holding force, `b_a` (N s/m).
    pub slip_damping: f64,
}

/// When the halves re-dock.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DockingParams {
    /// Chord within this of `L_min` (m).
    pub tolerance: f64,
    /// Closing slower than this (m/s).
    pub speed: f64,
}

/// How the halves part.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SplitParams {
    /// Speed (m/s) at which half 2's legs push it away from half 1, toward +x (the crater).
    pub push_speed: f64,
}

/// Everything the tethered mode needs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HalvesConfig {
    /// The halves.
    pub halves: HalvesParams,
    /// The crater they work on.
    pub crater: CraterParams,
    /// Shell–ground contact.
    pub contact: ContactParams,
    /// Anchor.
    pub anchor: AnchorParams,
    /// Docking latch.
    pub docking: DockingParams,
    /// Parting.
    pub split: SplitParams,
    /// Line and winch (from `tether/trrex.toml` in [`HalvesConfig::builtin`]).
    #[serde(default = "builtin_tether")]
    pub tether: TetherParams,
}

fn builtin_tether() -> TetherParams {
    TetherParams::builtin("trrex").expect("the built-in tether set is valid")
}

const CRATER: &str = include_str!("../../params/tether/crater.toml");

impl HalvesConfig {
    /// The built-in set: `tether/crater.toml` with the line of `tether/trrex.toml`.
    pub fn builtin() -> Self {
        Self::from_toml("tether/crater.toml", CRATER).expect("the built-in crater set is valid")
    }

    /// Parses and validates a set (`[halves] [crater] [contact] [anchor] [docking]`, and
    /// optionally `[tether]`); `what` names it in errors.
    pub fn from_toml(what: &str, text: &str) -> Result<Self, ParamError> {
        let c: Self = toml::from_str(text).map_err(|e| ParamError::Parse {
            what: what.to_string(),
            message: e.to_string(),
        })?;
        c.validate()?;
        Ok(c)
    }

    /// Validates every field, naming it.
    pub fn validate(&self) -> Result<(), ParamError> {
        use Rule::*;
        let h = &self.halves;
        let c = &self.contact;
        let a = &self.anchor;
        let d = &self.docking;
        for (name, v, rule) in [
            ("halves.mass1", h.mass1, Positive),
            ("halves.mass2", h.mass2, Positive),
            ("halves.radius", h.radius, Positive),
            ("halves.g", h.g, Positive),
            ("contact.stiffness", c.stiffness, Positive),
            ("contact.damping", c.damping, NonNegative),
            ("contact.damping_depth", c.damping_depth, NonNegative),
            ("contact.mu_s", c.mu_s, Positive),
            ("contact.mu_k", c.mu_k, NonNegative),
            ("contact.v_s", c.v_s, Positive),
            ("contact.v_d", c.v_d, Positive),
            ("anchor.mu", a.mu, Positive),
            ("anchor.stiffness", a.stiffness, Positive),
            ("anchor.damping", a.damping, NonNegative),
            ("anchor.slip_damping", a.slip_damping, Positive),
            ("docking.tolerance", d.tolerance, Positive),
            ("docking.speed", d.speed, Positive),
            ("split.push_speed", self.split.push_speed, NonNegative),
        ] {
            check(name, v, rule)?;
        }
        let bad = |field: &str, reason, value| {
            Err(ParamError::Invalid {
                field: field.into(),
                reason,
                value,
            })
        };
        if c.mu_k > c.mu_s {
            return bad("contact.mu_k", "must not exceed contact.mu_s", c.mu_k);
        }
        if c.v_d <= c.v_s {
            return bad("contact.v_d", "must exceed contact.v_s", c.v_d);
        }
        self.tether.validate()?;
        self.crater.terrain(self.material())?;
        Ok(())
    }

    /// The ground material of the crater.
    pub fn material(&self) -> Material {
        let c = &self.contact;
        Material {
            name: "crater regolith".into(),
            mu_s: c.mu_s,
            mu_d: c.mu_k,
            v_s: c.v_s,
            v_d: c.v_d,
            crr: 0.0,
            stiffness: c.stiffness,
            exponent: 1.0,
            damping: c.damping,
            damping_depth: c.damping_depth,
        }
    }
}

/// What the tethered rover is at one instant (terrain frame, SI).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HalvesOutputs {
    /// Centre of half 1 (m).
    pub p1: [f64; 3],
    /// Centre of half 2 (m).
    pub p2: [f64; 3],
    /// Velocity of half 1 (m/s).
    pub v1: [f64; 3],
    /// Velocity of half 2 (m/s).
    pub v2: [f64; 3],
    /// Line tension (N, ≥ 0).
    pub tension: f64,
    /// Free (paid-out, unstretched) length `L₀` (m).
    pub free_length: f64,
    /// Rate of the free length (m/s, + paying out).
    pub reel_rate: f64,
    /// Chord between the centres, the separation (m).
    pub separation: f64,
    /// Line strain (-), negative when slack.
    pub strain: f64,
    /// The winch's clutch slips.
    pub clutch_slipping: bool,
    /// The halves are docked.
    pub docked: bool,
    /// The anchor is on.
    pub anchored: bool,
    /// How far the anchor point has dragged since it was set (m).
    pub anchor_drag: f64,
    /// Normal ground force on half 1 and on half 2 (N).
    pub normal: [f64; 2],
    /// Kinetic + potential energy of the halves plus the line's elastic energy (J).
    pub energy: f64,
    /// Energy lost in docking latches so far (J).
    pub docking_loss: f64,
    /// `E + W_drum + W_line − W_ground + E_docking − E(0)` (J): zero up to the integrator's error.
    pub energy_residual: f64,
    /// Work that has left through the drum (J), line dissipation (J), work of the ground (J).
    pub works: [f64; 3],
}

/// The tethered rover on its crater.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Halves {
    config: HalvesConfig,
    terrain: Profile,
    integrator: LookAhead<N>,
    /// Winch command (m/s, + pays out).
    winch_speed: f64,
    anchor: bool,
    /// Where the anchor point was set (m).
    anchor_origin: Vector3<f64>,
    /// `p₂ − p₁` while docked.
    docked: Option<Vector3<f64>>,
    docking_loss: f64,
    /// Energy at the split (J).
    energy0: f64,
}

/// The ODE system at fixed inputs.
struct Dynamics<'a> {
    config: &'a HalvesConfig,
    terrain: &'a Profile,
    tether: Tether,
    normal: NormalLaw,
    winch_speed: f64,
    anchor: bool,
    docked: bool,
}

fn v3(y: &State, i: usize) -> Vector3<f64> {
    Vector3::new(y[i], y[i + 1], y[i + 2])
}

/// Ground force on one half.
struct Ground {
    /// Total force of the ground (N).
    force: Vector3<f64>,
    /// Normal force magnitude (N).
    normal: f64,
    /// Anchor point rate (m/s).
    anchor_rate: Vector3<f64>,
}

impl<'a> Dynamics<'a> {
    fn new(
        config: &'a HalvesConfig,
        terrain: &'a Profile,
        winch_speed: f64,
        anchor: bool,
        docked: bool,
    ) -> Self {
        Self {
            config,
            terrain,
            tether: Tether::new(&config.tether),
            normal: config.material().normal_law(),
            winch_speed,
            anchor,
            docked,
        }
    }

    fn ground(&self, p: Vector3<f64>, v: Vector3<f64>, anchor: Option<Vector3<f64>>) -> Ground {
        let (dist, n) = ball_distance(self.terrain, &p, self.config.halves.radius);
        let depth = self.config.halves.radius - dist;
        let f_n = self.normal.force(depth, -v.dot(&n));
        let v_t = v - n * v.dot(&n);
        let mut anchor_rate = Vector3::zeros();
        let tangential = match anchor {
            Some(a) => {
                let k = &self.config.anchor;
                let d = p - a;
                let d_t = d - n * d.dot(&n);
                let f = d_t * k.stiffness + v_t * k.damping;
                let cap = k.mu * f_n;
                let f_mag = f.norm();
                let spring = k.stiffness * d_t.norm();
                if spring > cap {
                    anchor_rate = d_t / d_t.norm() * ((spring - cap) / k.slip_damping);
                }
                if f_mag > cap {
                    -f * (cap / f_mag)
                } else {
                    -f
                }
            }
            None => {
                let speed = v_t.norm();
                if speed > 0.0 && f_n > 0.0 {
                    let mu = self
                        .terrain
                        .material(p.x, p.y)
                        .friction_law()
                        .coefficient(speed);
                    -v_t * (mu * f_n / speed)
                } else {
                    Vector3::zeros()
                }
            }
        };
        Ground {
            force: n * f_n + tangential,
            normal: f_n,
            anchor_rate,
        }
    }

    fn line(&self, y: &State) -> TetherState {
        let first = Attachment {
            position: v3(y, P1),
            velocity: v3(y, V1),
        };
        let second = Attachment {
            position: v3(y, P2),
            velocity: v3(y, V2),
        };
        // A trial stage of a step the integrator will reject can overshoot below the drum's
        // stop; the line law needs a positive free length.
        let free_length = y[L0].max(1e-3 * self.config.tether.length_min);
        self.tether
            .evaluate(free_length, self.winch_speed, &first, &second)
    }
}

impl OdeSystem<N> for Dynamics<'_> {
    fn rhs(&mut self, _t: f64, y: &State, dy: &mut State) {
        let h = &self.config.halves;
        let gravity = Vector3::new(0.0, 0.0, -h.g);
        let (v1, v2) = (v3(y, V1), v3(y, V2));
        let anchor = self.anchor.then(|| v3(y, ANCHOR));
        let g1 = self.ground(v3(y, P1), v1, anchor);
        let g2 = self.ground(v3(y, P2), v2, None);
        let (a1, a2, s) = if self.docked {
            let a = (g1.force + g2.force) / (h.mass1 + h.mass2) + gravity;
            (a, a, None)
        } else {
            let s = self.line(y);
            (
                (g1.force + s.force_on_first()) / h.mass1 + gravity,
                (g2.force + s.force_on_second()) / h.mass2 + gravity,
                Some(s),
            )
        };
        for k in 0..3 {
            dy[P1 + k] = v1[k];
            dy[V1 + k] = a1[k];
            dy[P2 + k] = v2[k];
            dy[V2 + k] = a2[k];
            dy[ANCHOR + k] = g1.anchor_rate[k];
        }
        let (rate, drum, line) = s.map_or((0.0, 0.0, 0.0), |s| {
            (
                s.free_length_rate,
                self.tether.drum_power(&s),
                self.tether.dissipation(&s),
            )
        });
        dy[L0] = rate;
        dy[W_DRUM] = drum;
        dy[W_LINE] = line;
        dy[W_GROUND] = g1.force.dot(&v1) + g2.force.dot(&v2);
    }
}

/// Distance (m) from the centre `p` of a ball of radius `radius` (m) to the profile, and the
/// unit normal from the closest profile point toward `p` (in the x-z plane: the profile is
/// extruded along y).
///
/// The closest point `(x, h(x))` minimises `(x − p_x)² + (h(x) − p_z)²`; a ball within `radius`
/// of the surface touches it within `radius` of `p_x`, so a golden-section search over
/// `[p_x − radius, p_x + radius]` finds it (the squared distance is unimodal there while the
/// profile's concave fillets are larger than the ball). The default
/// [`Terrain::distance`] projects vertically and takes the normal below the centre: exact for a
/// plane, but for a ball as large as the rim's fillet it points the contact force the wrong
/// way (a half pulled back over the rim would be lifted).
pub fn ball_distance(terrain: &Profile, p: &Vector3<f64>, radius: f64) -> (f64, Vector3<f64>) {
    let f = |x: f64| {
        let dz = terrain.height(x, p.y) - p.z;
        (x - p.x) * (x - p.x) + dz * dz
    };
    const INV_PHI: f64 = 0.618_033_988_749_894_8;
    let (mut a, mut b) = (p.x - radius, p.x + radius);
    let mut c = b - INV_PHI * (b - a);
    let mut d = a + INV_PHI * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    // 60 iterations shrink the bracket by 0.618^60 ≈ 3e-13 of the ball's diameter.
    for _ in 0..60 {
        if fc < fd {
            b = d;
            (d, fd) = (c, fc);
            c = b - INV_PHI * (b - a);
            fc = f(c);
        } else {
            a = c;
            (c, fc) = (d, fd);
            d = a + INV_PHI * (b - a);
            fd = f(d);
        }
    }
    let x = 0.5 * (a + b);
    let q = Vector3::new(x, p.y, terrain.height(x, p.y));
    let span = p - q;
    let dist = span.norm();
    let below = p.z < terrain.height(p.x, p.y);
    if dist > 0.0 {
        let n = span / dist;
        if below {
            (-dist, -n)
        } else {
            (dist, n)
        }
    } else {
        (0.0, terrain.normal(p.x, p.y))
    }
}

/// Why the tethered mode could not be set up or go on.
#[derive(Debug, thiserror::Error)]
pub enum HalvesError {
    /// A parameter is invalid.
    #[error(transparent)]
    Params(#[from] ParamError),
    /// The integrator failed.
    #[error(transparent)]
    Integration(#[from] IntegrationError),
}

impl Halves {
    /// Splits the closed sphere whose centre is at `centre` (m) moving at `velocity` (m/s) at
    /// model time `t` (s): see the module docs. The line starts at its minimum free length.
    pub fn split(
        config: HalvesConfig,
        t: f64,
        centre: [f64; 3],
        velocity: [f64; 3],
    ) -> Result<Self, HalvesError> {
        config.validate()?;
        let terrain = config.crater.terrain(config.material())?;
        // The halves part along x about their centre of mass, which stays at the sphere's.
        let (m1, m2) = (config.halves.mass1, config.halves.mass2);
        let gap = config.tether.length_min;
        // Each half set down touching the ground: its centre `radius` from the closest point.
        let r = config.halves.radius;
        let on_ground = |x: f64| {
            let mut p = Vector3::new(x, centre[1], terrain.height(x, centre[1]) + r);
            for _ in 0..50 {
                let (d, n) = ball_distance(&terrain, &p, r);
                p += n * (r - d);
            }
            p
        };
        let p1 = on_ground(centre[0] - gap * m2 / (m1 + m2));
        let p2 = on_ground(centre[0] + gap * m1 / (m1 + m2));
        // The line just taut at the docked separation (no tension, no jump).
        let l0 = (p2 - p1).norm().max(config.tether.length_min);
        // Half 2's legs push it off toward the crater; half 1 recoils (momentum kept).
        let push = config.split.push_speed;
        let v = Vector3::from(velocity);
        let v1 = v - Vector3::x() * (push * m2 / (m1 + m2));
        let v2 = v + Vector3::x() * (push * m1 / (m1 + m2));
        Self::from_state(config, t, p1.into(), v1.into(), p2.into(), v2.into(), l0)
    }

    /// The halves at centres `p1`, `p2` (m) with velocities `v1`, `v2` (m/s) and the line's
    /// free length `free_length` (m) at model time `t` (s), undocked, anchor off, winch held.
    pub fn from_state(
        config: HalvesConfig,
        t: f64,
        p1: [f64; 3],
        v1: [f64; 3],
        p2: [f64; 3],
        v2: [f64; 3],
        free_length: f64,
    ) -> Result<Self, HalvesError> {
        config.validate()?;
        let terrain = config.crater.terrain(config.material())?;
        let tp = &config.tether;
        if !(free_length >= tp.length_min && free_length <= tp.length_max) {
            return Err(ParamError::Invalid {
                field: "free_length".into(),
                reason: "must lie between tether.length_min and tether.length_max",
                value: free_length,
            }
            .into());
        }
        let mut y = State::zeros();
        for k in 0..3 {
            y[P1 + k] = p1[k];
            y[V1 + k] = v1[k];
            y[P2 + k] = p2[k];
            y[V2 + k] = v2[k];
            y[ANCHOR + k] = p1[k];
        }
        if y.iter().any(|v| !v.is_finite()) {
            return Err(ParamError::Invalid {
                field: "initial state".into(),
                reason: "must be finite",
                value: f64::NAN,
            }
            .into());
        }
        y[L0] = free_length;
        let opts = Dopri5Options {
            rtol: 1e-8,
            atol: 1e-9,
            h_max: 0.05,
            ..Default::default()
        };
        opts.validate()?;
        let mut h = Self {
            config,
            terrain,
            integrator: LookAhead::new(Stepper::Adaptive(Dopri5::new(opts, t, y))),
            winch_speed: 0.0,
            anchor: false,
            anchor_origin: Vector3::from(p1),
            docked: None,
            docking_loss: 0.0,
            energy0: 0.0,
        };
        h.energy0 = h.outputs().energy;
        Ok(h)
    }

    /// The configuration.
    pub fn config(&self) -> &HalvesConfig {
        &self.config
    }

    /// The crater terrain.
    pub fn terrain(&self) -> &Profile {
        &self.terrain
    }

    /// Model time (s).
    pub fn time(&self) -> f64 {
        self.integrator.state().0
    }

    /// Sets the winch command (m/s, + pays out; saturated at the reel-speed limit, a
    /// non-finite value holds the drum).
    pub fn set_winch_speed(&mut self, u: f64) {
        if u.to_bits() != self.winch_speed.to_bits() {
            self.winch_speed = u;
            self.integrator.restart();
        }
    }

    /// Switches the anchor of half 1 on (the anchor point set where half 1 is now) or off.
    pub fn set_anchor(&mut self, on: bool) {
        if on == self.anchor {
            return;
        }
        self.anchor = on;
        if on {
            let (t, y) = self.integrator.state();
            let mut y = *y;
            for k in 0..3 {
                y[ANCHOR + k] = y[P1 + k];
            }
            self.anchor_origin = v3(&y, P1);
            self.integrator.set_state(t, y);
        } else {
            self.integrator.restart();
        }
    }

    /// Whether the anchor is on.
    pub fn anchor(&self) -> bool {
        self.anchor
    }

    /// The winch command (m/s).
    pub fn winch_speed(&self) -> f64 {
        self.winch_speed
    }

    /// Whether the halves are docked.
    pub fn docked(&self) -> bool {
        self.docked.is_some()
    }

    fn dynamics(&self) -> Dynamics<'_> {
        Dynamics::new(
            &self.config,
            &self.terrain,
            self.winch_speed,
            self.anchor,
            self.docked.is_some(),
        )
    }

    /// Integrates exactly to `t` (s), then closes the docking latch if its conditions hold.
    pub fn advance_to(&mut self, t: f64) -> Result<(), IntegrationError> {
        while self.integrator.state().0 < t {
            if self.integrator.answer(t)?.is_some() {
                continue;
            }
            let mut sys = Dynamics::new(
                &self.config,
                &self.terrain,
                self.winch_speed,
                self.anchor,
                self.docked.is_some(),
            );
            match self
                .integrator
                .advance(&mut sys, &NoEvents, t, |_| f64::INFINITY)?
            {
                Reach::Target => {}
                Reach::Limit | Reach::Event { .. } => self.integrator.restart(),
            }
        }
        self.try_dock();
        Ok(())
    }

    /// Closes the latch when the drum is full and the halves are close and slow.
    fn try_dock(&mut self) {
        if self.docked.is_some() {
            return;
        }
        let (t, y) = self.integrator.state();
        let mut y = *y;
        let tp = &self.config.tether;
        let d = &self.config.docking;
        let span = v3(&y, P2) - v3(&y, P1);
        let closing = (v3(&y, V2) - v3(&y, V1)).norm();
        let full = y[L0] <= tp.length_min * (1.0 + 1e-9);
        if !(full && span.norm() <= tp.length_min + d.tolerance && closing <= d.speed) {
            return;
        }
        let (m1, m2) = (self.config.halves.mass1, self.config.halves.mass2);
        let (v1, v2) = (v3(&y, V1), v3(&y, V2));
        let v = (v1 * m1 + v2 * m2) / (m1 + m2);
        self.docking_loss +=
            0.5 * m1 * (v1 - v).norm_squared() + 0.5 * m2 * (v2 - v).norm_squared();
        for k in 0..3 {
            y[V1 + k] = v[k];
            y[V2 + k] = v[k];
        }
        self.docked = Some(span);
        self.integrator.set_state(t, y);
    }

    /// The outputs at the present state.
    pub fn outputs(&self) -> HalvesOutputs {
        let (_, y) = self.integrator.state();
        let sys = self.dynamics();
        let h = &self.config.halves;
        let (p1, p2, v1, v2) = (v3(y, P1), v3(y, P2), v3(y, V1), v3(y, V2));
        let s = sys.line(y);
        let docked = self.docked.is_some();
        let (tension, rate, u_line) = if docked {
            (0.0, 0.0, 0.0)
        } else {
            (s.tension, s.free_length_rate, sys.tether.elastic_energy(&s))
        };
        let anchor = self.anchor.then(|| v3(y, ANCHOR));
        let n1 = sys.ground(p1, v1, anchor).normal;
        let n2 = sys.ground(p2, v2, None).normal;
        let energy = 0.5 * h.mass1 * v1.norm_squared()
            + 0.5 * h.mass2 * v2.norm_squared()
            + h.g * (h.mass1 * p1.z + h.mass2 * p2.z)
            + u_line;
        let works = [y[W_DRUM], y[W_LINE], y[W_GROUND]];
        HalvesOutputs {
            p1: p1.into(),
            p2: p2.into(),
            v1: v1.into(),
            v2: v2.into(),
            tension,
            free_length: y[L0],
            reel_rate: rate,
            separation: s.chord,
            strain: s.strain,
            clutch_slipping: !docked && s.slipping,
            docked,
            anchored: self.anchor,
            anchor_drag: if self.anchor {
                (v3(y, ANCHOR) - self.anchor_origin).norm()
            } else {
                0.0
            },
            normal: [n1, n2],
            energy,
            docking_loss: self.docking_loss,
            energy_residual: energy + works[0] + works[1] - works[2] + self.docking_loss
                - self.energy0,
            works,
        }
    }

    /// Right-hand-side evaluations so far.
    pub fn rhs_evaluations(&self) -> u64 {
        self.integrator.counters().rhs_evals
    }
}
