//! # The tracked vehicle (tracked support-equipment paper §2-5)
//!
//! A designer's toolkit for a tracked machine, from the paper's driving theory to its
//! drivetrain dynamics:
//!
//! - [`vehicle`] — the vehicle file (TOML): driving-theory inputs, the Tables 1-3 scenarios,
//!   the 3-D body and contact of `tracked.fmu`, the drivetrain parameters.
//! - [`driving`] — driving resistances (rolling, grade, steering, internal, inertial), traction
//!   from motor power and efficiencies, adhesion, sprocket torque and power.
//! - [`stability`] — uphill, downhill and cross-slope tip-over and slip limit angles; obstacle
//!   height and gully width criteria.
//! - [`report`] — the designer's table (`trrex tracked`, and `tracked.fmu`'s calculated
//!   parameters).
//! - [`kinematics`] — RPY attitude, planar skid-steer kinematics, integrated pose.
//! - [`drivetrain`] — the 14-DOF longitudinal model assembled from its energy functions;
//!   [`modal`] its modes; [`response`] its time response to a drive-torque step on a grade.
//! - [`track`], [`sim`] — the 3-D vehicle of `tracked.fmu`: track envelopes with contact balls,
//!   shear-displacement (Janosi) traction, sprockets driven by speed or torque, on the
//!   [`crate::terrain`] terrains and the [`crate::multibody`] free body.
//!
//! Units are SI throughout (angles in rad) except where a name says `_deg`.
//!
//! # The paper's machine
//! `models/params/tracked/support_equipment.toml` ([`vehicle::VehicleFile::support_equipment`]):
//! h = 205 mm, L1 = 554 mm, L = 1000 mm, B = 800 mm, φ = 0.9, r = 99 mm give the limit angles
//! 69.7° uphill, 65.3° downhill and 42.0° slip. The cross-slope limit 55.65° the paper prints
//! fixes the eccentricity e = B/2 − h tan 55.65° = 100 mm
//! ([`stability::eccentricity_from_cross_slope`]). The adhesion F_φ = 11 466 N = φ m g fixes
//! m g = 12 740 N: m = 1300 kg with g = 9.8 m/s² (the paper's g; with 9.81 the mass would be the
//! unround 1298.7 kg and none of Tables 1-3 would come out to the printed digits).
//!
//! # Tables 1-3: which inputs each table implies
//! The paper computes its "theoretical" torques and powers from T = ½ F r and P = T ω with
//! r = 99 mm, ω = 10.1 rad/s straight and 7 rad/s climbing and steering, but the three tables
//! are not consistent with one mass and one rolling-resistance coefficient. Working back from
//! the printed numbers with m g = 12 740 N:
//!
//! | table | printed | implies | inputs used in `support_equipment.toml` |
//! |---|---|---|---|
//! | 1 straight | 126.13 N m, 1.27 kW | F1 = 2548.1 N = 0.200 m g: f + j + 0.03 = 0.200 | f = 0.15, j = 0.02 (only f + j = 0.17 is fixed; j at the top of the paper's 0.01-0.02) |
//! | 2 climb 25° | 298.05 N m, 2.09 kW | F3 = 6021.2 N = m g (0.05 + sin 25°): j + 0.03 + sin α with no rolling term | f = 0, j = 0.02, α = 25°. With Table 1's f = 0.15 the same formula gives 7753.7 N, 383.8 N m, 2.69 kW |
//! | 3 steer | 165.54 / 228.60 N m, 1.2 / 1.6 kW | F_l + F_r = m g f = 3981.25 N; F_r − F_l = 2 μ m g L/(4B) = 637 N | f = 0.3125 (twice Table 1's), μ = 0.08, L = 1.0 m, B = 0.8 m; the left power is 1.159 kW, which the paper rounds to 1.2 |
//!
//! The test `models/tests/tracked_theory.rs` reproduces each table from exactly these inputs
//! and checks that no single f reproduces all three. The paper's own simulation values
//! (122.85, 287.69, 159.64/220.72 N m) lie 2.6-3.6 % below its theoretical ones.
//!
//! # Obstacles
//! The step criterion of [`stability::max_step_height`] with the support base alone (the centre
//! of mass 554 mm ahead of the rear support contact, pivoting quasi-statically) allows 247 mm,
//! less than the 300 mm the paper's machine is required to (and in its simulation did) cross.
//! The 3-D model crosses 300 mm too: its track wraps the edge over the guide wheel and the
//! rear run, and it carries momentum, none of which the quasi-static criterion credits. The
//! criterion is a conservative design check, not the dynamic limit.
//!
//! # Reading the paper's symbols
//! L1 is used by the paper's equations as the distance from the centre of mass to the rear
//! contact (the pivot of the rearward tip-over); its text says "front support wheel". The
//! climbing resistance is printed m g f sin α but used as m g sin α. The gully condition is
//! printed "L1, L2 > B" and must mean the gully width D. The turning-in-place description
//! (right track 7 rad/s, left −7 rad/s: a left turn) matches Table 3's larger right-track
//! torque when the right track carries more load, i.e. the centre of mass is offset e toward
//! the right track.

pub mod drivetrain;
pub mod driving;
pub mod kinematics;
pub mod modal;
pub mod report;
pub mod response;
pub mod sim;
pub mod stability;
pub mod track;
pub mod vehicle;

pub use vehicle::VehicleFile;
