//! STUB: the trrex master library (to be written by the runtime helpers).
