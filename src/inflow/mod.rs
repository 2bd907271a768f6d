//! Inflow models (docs/model.md §3.5): the main rotor's 3-state Pitt–Peters
//! dynamic inflow and the tail rotor's uniform-inflow blade-element/momentum
//! model.
pub mod pitt_peters;
pub mod tail_rotor;
