//! The roving TRREx: the two halves of the sphere opened into a six-wheeled rover joined by a
//! two-degree-of-freedom flexible hip, on the [`crate::multibody`] core (reduced coordinates,
//! penalty wheel–ground contact with stiction friction, joint actuators) and the height-field
//! terrains of [`crate::terrain`].
//!
//! The dissertation (ch. 2) describes the roving mode in words only: six wheels on legs whose
//! angles are actuated to equalise the wheel loads, a hip with a pitch and a yaw freedom between
//! the halves, crab steering by turning the adapters between legs and frame, turning by the hip,
//! and sideways driving "by lifting the front and rear legs off the ground". What follows is
//! our reading, with every choice named.
//!
//! # Frames, signs, units
//!
//! World: x forward, y left, z up, gravity `(0, 0, −g)` (the frame of [`crate::terrain`]); SI
//! units; Euler angles of half 1 in the REP-103 Z-Y-X convention (positive pitch nose down).
//!
//! - **Half 1** (the front half) is the floating base. Its frame's origin is its hemisphere's
//!   centre of curvature, x along the rover's axis toward its dome (forward), z up when
//!   standing. **Half 2** (the rear half) mirrors it in x: its dome points backward.
//! - **Hip**: at `(−b, 0, 0)` of half 1 (`b = geometry.hip_offset`), half 2's centre `b` behind
//!   it. Two revolute joints in series: *hip yaw* about `−z` of half 1 (positive: half 1 turned
//!   left of half 2, so the rover turns left driving forward), then *hip pitch* about `y`
//!   (positive: half 2's far end rises). Each axis is series-elastic ([`hip`]): a spring-damper
//!   between the joint and an actuator whose angle moves toward the command, rate- and
//!   torque-limited.
//! - **Legs**: the sphere has eight legs, four per half. In the roving pose three of each
//!   half's legs carry wheels — the left and right side legs and the leg at the half's far end
//!   (half 1's nose, half 2's tail) — and the fourth, the top leg, closes over the half as the
//!   "upper frame" of the dissertation's Fig. 2.2. Why: three wheels per half stand each half
//!   on a tripod, so either half keeps its footing while the hip moves; and the sideways
//!   (crab 90°) gait of ch. 2 — lifting the front and rear legs off the ground — then leaves
//!   the four side wheels, a stable rectangle. Wheels 1-3: half 1 left, right, nose (sphere
//!   legs 1-3); wheels 4-6: half 2 left, right, tail (sphere legs 5-7); legs 4 and 8 carry none
//!   ([`build::SPHERE_LEG_OF_WHEEL`]).
//! - **A wheeled leg** is the chain half → *adapter* (revolute about the half's z: the crab
//!   steering joint, positive turns the wheel left) → *leg* (revolute about `z × u`, with `u`
//!   the leg's outward direction, positive lowers the wheel) → *wheel* (revolute about its axle,
//!   the half's y at zero angles; positive spin rolls forward). At zero leg angle the leg points
//!   `u sin σ − z cos σ` (splay σ from the vertical, outward) over `leg_length` to the axle.
//!   Side legs swing about x, so the suspension cambers their wheels a little; end legs swing
//!   about y.
//!
//! # Masses (from the sphere's own parameters, Table 4.1)
//!
//! The rover has the sphere's mass `M + 8 mL` exactly. Each half: half the chassis less half
//! the hip body (`(M − m_hip)/2`; its normal z_B along the rover's x, so `I_xx = IzB/2`,
//! `I_yy = I_zz = IxB/2`; centre of mass 0.1 m toward the dome) plus its top leg folded on it
//! (`mL` 0.35 m up, the leg's own inertias). Each wheeled leg's `mL` splits into the adapter,
//! the leg (a slender rod) and the wheel (a solid disc): `geometry.adapter_mass`, the rest,
//! `wheel.mass`. Geometry, motors and gains are in `models/params/rover/roving.toml`, each
//! with its reason: the dissertation gives no roving figures.
//!
//! # Forces
//!
//! - **Wheel–ground** ([`crate::multibody::elements::WheelContact`]): penalty normal law
//!   `F_N = k pᵉ + c(p) ṗ` (never pulling), stiction-transition friction with the terrain's
//!   `mu_s` (static) and `mu_k` (kinetic) reached at `v_s` and `v_d`, optional rolling
//!   resistance; the wheel load `wheel[k].load` is the sum of its contact points' normal forces.
//! - **Wheel motors** ([`motor`]): a servo on the spin angle following a reference that turns
//!   at `ω* = clamp(v ρ_k/(r ρ_hip), ±ω_max)` — the drive speed scaled by each wheel's distance
//!   from the turn centre over the hip's (1 driving straight) — `τ = clamp(K_θ (θ_ref − θ) +
//!   K_ω (ω* − ω), ±τ_max)`; at zero speed it is a holding brake.
//! - **Static slope limits** ([`limits`]): tip-over about the support polygon and the braked
//!   slip limit `atan μ_s`, as the tracked-vehicle paper computes them.
//! - **Leg and adapter actuators**: PD to their targets, torque-limited
//!   ([`crate::multibody::elements::JointActuator`]).
//! - **Hip**: series-elastic, `τ = −k (θ − θ_a) − c θ̇` ([`hip`]).
//!
//! # Control (sampled at every integration step, [`sim`])
//!
//! - **Active suspension**: the sensed loads `F_k` drive each leg's target,
//!   `θ*_k ← θ*_k − K_s (F_k − F̄) h`, rate-limited and within the leg's travel; a wheel carrying
//!   more than the mean `F̄` is raised, one carrying less lowered. `Σ (F_k − F̄) = 0`, so the
//!   legs' mean target is unchanged (the ride height holds) unless a limit is reached. The loop
//!   gain against the contact stiffness, `K_s k ℓ sin σ h`, must stay below 1 for the sampled
//!   loop to be stable (0.375 with the shipped 0.006 rad/(N s), 1e5 N/m, 0.25 m, 2.5 ms; at
//!   0.002 the legs lagged the study track's bumps and a wheel lifted). Off: the targets return
//!   to zero at the rate limit (fixed legs).
//! - **Crab steering**: every adapter turns to the crab angle, rate-limited.
//! - **Turning by the hip**: the hip yaw command γ bends the rover; its two side axles meet at
//!   the turn centre `(a, a / tan(γ/2))` about the hip in each half's frame (`a` the hip-to-axle
//!   distance), and the end wheels steer so their axles pass through it
//!   (`tan δ = (x_end − a) tan(γ/2) / a`, opposite signs nose and tail).
//!
//! # Assumptions
//!
//! Rigid bodies and ground; the terrain is one height per (x, y); joints are ideal; the
//! controller acts on exact sensed loads with a one-step hold; motor electrical losses are not
//! modelled (the actuators' mechanical work is integrated, `work_in`).
//!
//! # Energy
//!
//! The state carries the actuators' work `W_in` and the dissipation `W_diss` alongside the
//! motion ([`crate::multibody::system`]), so `E(t) − E(0) = W_in − W_diss` closes to the
//! integration error; with every damper, friction and actuator off, `E` itself is conserved.

pub mod build;
pub mod hip;
pub mod limits;
pub mod motor;
pub mod params;
pub mod sim;
pub mod terrain;

pub use params::{RovingConfig, RovingSet};
pub use sim::{Commands, Roving, RovingOutputs};
pub use terrain::GroundShape;
