//! STUB: shared FMI 2.0 co-simulation export (to be written by the FMU helper).
