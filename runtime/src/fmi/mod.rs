//! Importing an FMI 2.0 co-simulation FMU: the archive, its model description, the binary's
//! 34 functions, and a safe instance wrapper.

pub mod archive;
pub mod binding;
pub mod instance;
pub mod model_description;
pub mod python_runtime;
