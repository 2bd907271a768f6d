//! rotorsweep — design-oriented helicopter analysis as a parallel batch sweep engine.
//!
//! The modules follow the pipeline (docs/model.md §1):
//! configuration → blade → aero/inflow → model → trim → linear → hq → pipeline (the
//! stages of one baseline analysis) → sensitivity → sweep.
// Index loops mirror the mathematics (sums over DOFs, Gauss points, states).
#![allow(clippy::needless_range_loop)]

pub mod ad;
pub mod aero;
pub mod blade;
pub mod config;
pub mod hq;
pub mod independent;
pub mod inflow;
pub mod linear;
pub mod model;
pub mod pipeline;
pub mod pseudo_random;
pub mod sensitivity;
pub mod sweep;
pub mod trim;
