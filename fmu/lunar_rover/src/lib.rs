//! # lunar_rover.fmu — the four lunar rover architectures as an FMI 2.0 co-simulation FMU
//!
//! One FMU for the rocker-bogie (RB), double-bogie (2BG), four-wheel active (4WA) and hybrid
//! (HBD) rovers of `trrex_models::lunar`, chosen by the Integer parameter `architecture`
//! (1 RB, 2 2BG, 3 4WA, 4 HBD) on one of the design reference mission terrains (`terrain`),
//! driven by a speed and a path curvature as inputs. The variable table is [`variables`], the
//! glue [`model`]; the FMI layer is `trrex-fmi2`.
//!
//! Built as a cdylib (`liblunar_rover.so`, packaged as `binaries/linux64/lunar_rover.so` by
//! `cargo xtask fmu`) and as an rlib (tests, the `lunar_rover_xml` binary that prints
//! modelDescription.xml).

pub mod model;
pub mod variables;

pub use model::LunarRoverFmu;

trrex_fmi2::export_fmi2!(crate::model::LunarRoverFmu);

/// modelDescription.xml of this FMU (generated from [`variables::table`]).
pub fn model_description_xml() -> String {
    trrex_fmi2::xml::model_description_xml::<LunarRoverFmu>()
}

/// The GUID the binary accepts at `fmi2Instantiate`.
pub fn guid() -> String {
    trrex_fmi2::xml::guid::<LunarRoverFmu>()
}
