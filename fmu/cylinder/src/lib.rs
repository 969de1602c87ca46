//! # trrex_cylinder.fmu — the cylindrical TRREx as an FMI 2.0 co-simulation FMU
//!
//! The variable table ([`variables`]) and the glue ([`model`]) over
//! `trrex_models::cylinder::Simulation` ([`physics`]); the FMI layer is `trrex-fmi2`.
//! Names are fixed by SPEC "Cylinder FMU interface"; parameter precedence (defaults <
//! `parameterSet` files from `resources/` < explicitly set values) is in [`params`].
//!
//! Built as a cdylib (`libtrrex_cylinder.so`, packaged as
//! `binaries/linux64/trrex_cylinder.so` by `cargo xtask fmu`) and as an rlib (tests,
//! benchmarks, the `trrex_cylinder_xml` binary that prints modelDescription.xml).

pub mod model;
pub mod params;
pub mod physics;
pub mod variables;

pub use model::CylinderFmu;

trrex_fmi2::export_fmi2!(crate::model::CylinderFmu);

/// modelDescription.xml of this FMU (generated from [`variables::table`]).
pub fn model_description_xml() -> String {
    trrex_fmi2::xml::model_description_xml::<CylinderFmu>()
}

/// The GUID the binary accepts at `fmi2Instantiate`.
pub fn guid() -> String {
    trrex_fmi2::xml::guid::<CylinderFmu>()
}
