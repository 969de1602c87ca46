//! Shared FMI 2.0 co-simulation export: the C types of the standard's headers ([`types`]).
//! The instance state machine, variable table and export macro follow.

pub mod types;
