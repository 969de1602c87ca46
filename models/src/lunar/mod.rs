//! The lunar rover architectures of the lunar rover thesis (its ch. 4-8): rocker-bogie (RB),
//! double-bogie (2BG), four-wheel active (4WA) and hybrid (HBD), as data files read into the
//! [`crate::multibody`] core.
//!
//! - [`description`] — the TOML rover description (why TOML and not URDF), validated with the
//!   file, line and field of every error.
//! - [`rover`] — a description built into a multibody system on a terrain, placed on the
//!   ground, with its wheel loads and motor powers.
//! - [`drive`] — speed and curvature commands turned into wheel speed targets and steering
//!   angles (double Ackermann for RB and HBD, skid steering with the χ factor for 2BG and 4WA).
//! - [`drm`] — the design reference missions' terrains.
//!
//! The shipped descriptions are in `models/params/lunar/` ([`builtin`]).

pub mod description;
pub mod drive;
pub mod drm;
pub mod rover;

pub use description::{Description, DescriptionError};
pub use rover::Rover;

/// The architectures, in the order of the FMU's `architecture` parameter (1 RB … 4 HBD).
pub const ARCHITECTURES: [&str; 4] = ["RB", "2BG", "4WA", "HBD"];

/// The shipped description of architecture `name` (`RB`, `2BG`, `4WA`, `HBD`), parsed.
pub fn builtin(name: &str) -> Option<Result<Description, DescriptionError>> {
    let (file, text) = match name {
        "RB" => (
            "models/params/lunar/rb.toml",
            include_str!("../../params/lunar/rb.toml"),
        ),
        "2BG" => (
            "models/params/lunar/2bg.toml",
            include_str!("../../params/lunar/2bg.toml"),
        ),
        "4WA" => (
            "models/params/lunar/4wa.toml",
            include_str!("../../params/lunar/4wa.toml"),
        ),
        "HBD" => (
            "models/params/lunar/hbd.toml",
            include_str!("../../params/lunar/hbd.toml"),
        ),
        _ => return None,
    };
    Some(Description::parse(file, text))
}
