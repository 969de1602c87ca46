//! STUB: to be written (see the lead's plan).
