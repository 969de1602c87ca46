//! The 3-D rigid multibody core: bodies, joints, force elements (springs, stops, actuators,
//! wheel–terrain contact) and the equations of motion of rover trees with loop closures. It is
//! built once for every wheeled or tracked model of the project: the lunar rover architectures,
//! the roving and transformation modes of TRREx, and the tracked vehicle's rigid body.
//!
//! # Frames and signs
//!
//! A right-handed world frame with `x` forward, `y` left, `z` up (the frame of
//! [`crate::terrain::Terrain`]); gravity `(0, 0, −g)`; Euler angles for output in the Z-Y-X
//! (yaw, pitch, roll) convention of ROS REP-103 ([`pose`]: positive pitch is nose down).
//! Units SI throughout.
//!
//! # Coordinates: reduced, with loop closures
//!
//! A rover is a tree of bodies (core, rockers, bogies, legs, steering brackets, wheels) with one
//! closed loop at most per side (the rocker-bogie differential: rocker – link – bar – core).
//! The core uses **reduced (joint) coordinates** ([`tree`]): a floating base (position and
//! quaternion) plus one coordinate per joint degree of freedom, the mass matrix by the
//! composite-rigid-body algorithm, bias forces by recursive Newton–Euler, and the sparse
//! `H = LᵀL` factorisation of Featherstone's RBDA §6.5, which exploits that `H[i][j] = 0` unless
//! one of i, j is an ancestor of the other (no fill-in: the cost is the sum of the squared branch
//! depths, not n³/6); the few loop closures are scalar constraints with Lagrange multipliers and
//! Baumgarte stabilisation. Why not maximal coordinates (every body free, joints as stabilised
//! constraints):
//!
//! - accuracy: tree joints hold exactly, so no joint drifts or needs stabilising; only the loop
//!   closures do, and they are two scalar equations solved to round-off at each evaluation;
//! - speed: a rocker-bogie rover has 21 degrees of freedom in reduced coordinates against 114
//!   in maximal ones with about 95 constraint equations; its sparse 21 × 21 mass matrix
//!   factorises in well under a microsecond;
//! - step size: maximal coordinates with light links (1.1 kg bogies between 7 kg wheels and an
//!   86 kg core) enforced by penalty or Baumgarte terms add stiff modes that set the explicit step;
//!   in reduced coordinates the step is set by the physical stiffness only (wheel–ground
//!   contact);
//! - joint forces act along joint coordinates, so every actuator and spring torque has its
//!   reaction on the parent by construction, and joint angles and rates (for PD laws, hard stops
//!   and motor power `|τω|`) are states, not reconstructions.
//!
//! The price — the mass matrix depends on the configuration and is refactorised at every
//! evaluation — is small at these sizes.
//!
//! # Integration and cost
//!
//! Penalty contact (k = 500 N/mm with e = 1.2, c_max = 5 N s/mm on 7 kg wheels) is moderately
//! stiff: the wheel bounce mode under ≈ 40 N is ≈ 240 rad/s and its damping rate ≈ 600 1/s. The
//! models integrate with fixed-step RK4 on a run-time-sized state
//! ([`crate::integrate::dynamic::Rk4Dyn`]) with the step chosen from the linearised spectrum
//! (the lunar rovers' choice and its test: [`crate::lunar`]); the quaternions are renormalised
//! after every step. The stiffest modes of a rover are not the contact bounce but the friction
//! law's steep rise below the stiction velocity acting on the light wheel and leg coordinates
//! (real eigenvalues `≈ −1.5 μ_s F_N/(v_s m_eff)`); [`elements::WheelContact`] caps that slope
//! above a stiction load so load peaks cannot leave the stability region.
//!
//! One evaluation allocates nothing: the [`tree::Workspace`] and each element keep their
//! buffers; rigid-body inertias use the compact `(m, m c, Ī)` form ([`spatial::RigidInertia`])
//! and their change of frame costs a few 3 × 3 products instead of a 6 × 6 triple product.
//!
//! # Parts
//!
//! - [`inertia::Inertia`] — mass, centre of mass and full inertia tensor, validated (positive
//!   definite, triangle inequality), parallel-axis shifts, rigid combination.
//! - [`pose::Pose`] — placements (quaternion + translation) and quaternion kinematics
//!   (`q̇ = ½ q ⊗ ω` with norm stabilisation), Euler-angle output.
//! - [`rigid_body::FreeBody`] / [`rigid_body::BodyState`] — one free body's 13 states and its
//!   Newton–Euler equations (a ready right-hand side for single-body models).
//! - [`spatial`] — 6-D motion/force algebra (Featherstone's convention).
//! - [`tree::Tree`] — bodies and fixed, revolute, prismatic, spherical and free joints; loop
//!   closures ([`tree::LoopConstraint`], a rod with a ball joint at each end); kinematics,
//!   dynamics, energy and momentum.
//! - [`elements`] — the pluggable [`elements::ForceElement`]s: joint spring-dampers, two-sided
//!   hard stops (IMPACT law), joint actuators (PD + feed-forward, torque limit), and
//!   [`elements::WheelContact`] (IMPACT normal law, stiction-transition friction, rolling
//!   resistance, several contact points near edges).
//! - [`system::Multibody`] — a tree plus its elements and an optional
//!   [`system::Controller`] (a law that reads the elements' results, e.g. wheel loads) as one
//!   ODE, with the work put in and the energy dissipated integrated alongside (energy balances
//!   close to integration accuracy).

pub mod elements;
pub mod inertia;
pub mod pose;
pub mod rigid_body;
pub mod spatial;
pub mod system;
pub mod tree;

pub use inertia::Inertia;
pub use pose::Pose;
pub use rigid_body::{BodyState, FreeBody, Wrench, BODY_STATES};
