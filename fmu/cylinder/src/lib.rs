//! STUB: the cylinder FMU (to be written by the FMU helper).
