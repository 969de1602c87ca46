//! `trrex`: an FMI 2.0 co-simulation master — FMU import (zip, XML, libloading), master
//! algorithm, CSV results, SVG plots, the rhai mission engine, and the lunar rover trade
//! (decision analysis on figures of merit, [`trade`]).

pub mod cli;
pub mod error;
pub mod fmi;
pub mod inputs;
pub mod isolate;
pub mod master;
pub mod plot;
pub mod results;
pub mod script;
pub mod sweep;
pub mod tracked;
pub mod trade;
