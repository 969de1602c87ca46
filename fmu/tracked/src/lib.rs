//! # tracked.fmu — the tracked vehicle as an FMI 2.0 co-simulation FMU
//!
//! The variable table ([`variables`]) and the glue ([`model`]) over
//! `trrex_models::tracked::sim::Simulation`; the vehicle comes from a vehicle file read through
//! the String parameter `parameterSet` ([`params`]), whose driving-theory report
//! (`trrex_models::tracked::report`) the FMU exposes as calculated parameters `theory.*`. The
//! FMI layer is `trrex-fmi2`.
//!
//! Built as a cdylib (`libtracked.so`, packaged as `binaries/linux64/tracked.so` by
//! `cargo xtask fmu`) and as an rlib (tests, benchmarks, the `tracked_xml` binary that prints
//! modelDescription.xml).

pub mod model;
pub mod params;
pub mod variables;

pub use model::TrackedFmu;

trrex_fmi2::export_fmi2!(crate::model::TrackedFmu);

/// modelDescription.xml of this FMU (generated from [`variables::table`]).
pub fn model_description_xml() -> String {
    trrex_fmi2::xml::model_description_xml::<TrackedFmu>()
}

/// The GUID the binary accepts at `fmi2Instantiate`.
pub fn guid() -> String {
    trrex_fmi2::xml::guid::<TrackedFmu>()
}
