//! The 3-D rigid multibody core: bodies, poses, quaternion kinematics, and (in the modules that
//! build on them) joints, contact elements and the equations of motion of rover trees.
//!
//! Frames and signs (shared by every 3-D model and [`crate::terrain::Terrain`]): a right-handed
//! world frame with `x` forward, `y` left, `z` up; gravity `(0, 0, −g)`; Euler angles for output
//! in the Z-Y-X (yaw, pitch, roll) convention of ROS REP-103 ([`pose`]). Units SI throughout.
//!
//! Building blocks available now:
//! - [`inertia::Inertia`] — mass, centre of mass and full inertia tensor, validated (positive
//!   definite, triangle inequality), parallel-axis shifts, rigid combination.
//! - [`pose::Pose`] — placements (quaternion + translation) and quaternion kinematics
//!   (`q̇ = ½ q ⊗ ω` with norm stabilisation), Euler-angle output.
//! - [`rigid_body::FreeBody`] / [`rigid_body::BodyState`] — one free body's 13 states and its
//!   Newton–Euler equations (a ready right-hand side for single-body models).

pub mod inertia;
pub mod pose;
pub mod rigid_body;

pub use inertia::Inertia;
pub use pose::Pose;
pub use rigid_body::{BodyState, FreeBody, Wrench, BODY_STATES};
