//! The tether between TRREx's two halves: an elastic line that only pulls, paid out and hauled
//! in by a winch with a reel-speed limit and a tension-limiting slip clutch; and the tethered
//! mode that uses it ([`halves`]: the two halves on a [`crater`], anchor, winching, re-docking).
//!
//! The dissertation (ch. 2, "Detachable tethered halves", "Exploring craters") describes the
//! operation — the halves detach, one anchors on a crater rim and winches the other down the
//! wall and back — but gives no equations or figures for the line or the winch. This module
//! models both in the rigid-body style of the rest of the toolkit (a penalty element with
//! limits), with representative values documented in `models/params/tether/trrex.toml`.
//!
//! # Frames, symbols and signs
//!
//! The line runs between two attachment points `p₁` (on the anchored half, where the winch drum
//! is) and `p₂` (on the lowered half), both in the terrain frame (m), with velocities `v₁`,
//! `v₂` (m/s). Its chord length is `d = |p₂ − p₁|` (m), the unit vector from 1 to 2 is
//! `e = (p₂ − p₁)/d`, and the chord rate is `ḋ = e·(v₂ − v₁)` (m/s).
//!
//! The winch sets the line's **free length** `L₀` (m): the unstretched length of line off the
//! drum. Its rate `L̇₀` (m/s) is positive when the winch pays out.
//!
//! # Line (`line`)
//!
//! A straight, massless Kelvin–Voigt line in strain. The strain is `ε = d/L₀ − 1` (-), its rate
//! `ε̇ = ḋ/L₀ − d·L̇₀/L₀²` (1/s). With axial stiffness `EA` (N) and retardation time `τ` (s):
//!
//! ```text
//! T = max(0, EA·ε + EA·τ·S(ε/ε_d)·ε̇)   for ε > 0,   T = 0 for ε ≤ 0        (N)
//! ```
//!
//! * Unilateral: a slack line (`ε ≤ 0`) carries nothing, and the clamp at zero keeps a line
//!   that is being released faster than it relaxes from ever pushing.
//! * `S(s) = 3s² − 2s³` on `[0, 1]` ramps the damping in over the strain `ε_d`, as the
//!   multibody core's IMPACT contact does over a penetration depth, so the tension is continuous
//!   when the line goes taut (no force jump from the damper at `ε = 0`).
//! * In strain the law is independent of `L₀`: the line's spring constant for a fixed free length
//!   is `k = EA/L₀` (N/m) — a long line is soft, a short one stiff.
//!
//! The line pulls the two attachment points toward each other: the force on half 2 is `−T·e`,
//! on half 1 `+T·e` (N). The pair is collinear and opposite, so the tether conserves the linear
//! and angular momentum of the two halves.
//!
//! Elastic energy (J), stored while taut: `U = ½·EA·L₀·ε²` (for a fixed `L₀` this is
//! `½·k·(d − L₀)²`).
//!
//! # Winch (`winch`)
//!
//! The reel rate is the command `u` (m/s, + pays out) saturated at the reel-speed limit `v_max`,
//! plus a slip clutch that pays out when the tension exceeds the limit `T_max`:
//!
//! ```text
//! L̇₀ = sat(u, ±v_max) + max(0, T − T_max)/b          (m/s)
//! ```
//!
//! with the clutch's viscous coefficient `b` (N s/m). The drum's capacity bounds the free length:
//! at `L₀ = L_min` (drum full) the rate cannot be negative, at `L₀ = L_max` (drum empty, the line
//! tied to the core) it cannot be positive — there the clutch no longer protects the line.
//!
//! # Energy balance
//!
//! Let `E_h` be the kinetic plus potential energy of the two halves and `U` the line's elastic
//! energy. The line's forces on the halves do work at the rate `dE_h/dt = −T·ḋ` (from the line
//! alone). Differentiating `U(d, L₀) = ½·EA·L₀·ε²` with `L₀·ε̇ = ḋ − (1 + ε)·L̇₀` gives
//!
//! ```text
//! d(E_h + U)/dt = −P_drum − D
//! P_drum = T·(1 + ε)·L̇₀ − ½·EA·ε²·L̇₀          (W)
//! D      = (T − EA·ε)·L₀·ε̇ ≥ 0                 (W)
//! ```
//!
//! `P_drum` is the power that leaves through the drum: the line comes off it at the surface speed
//! `(1 + ε)·L̇₀` under the tension `T`, and line wound on or off carries its strain energy
//! `½·EA·ε²` per metre of free length with it. It is positive when the winch pays out under
//! tension (the brake absorbs energy) and negative when it hauls in (the motor supplies it).
//! `D` is the damper's dissipation; it is non-negative both where the damper acts
//! (`EA·τ·S·L₀·ε̇²`) and where the clamp at zero releases a line faster than it relaxes
//! (`−EA·ε·L₀·ε̇` with `ε̇ < 0`). [`Tether::drum_power`] and [`Tether::dissipation`]
//! return both, so that a simulation can check that the balance closes — the test that catches a
//! wrong sign in the winch or in the line.

pub mod crater;
pub mod element;
pub mod halves;
pub mod line;
pub mod params;
pub mod winch;

pub use element::{Attachment, Tether, TetherState};
pub use halves::{Halves, HalvesConfig, HalvesOutputs};
pub use params::TetherParams;
pub use winch::Winch;
