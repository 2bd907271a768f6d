//! The elastic blade (docs/model.md §3.1, §3.2, §3.3): finite elements, structural loads
//! (Eq. 17-29), section inertia and the rotating natural modes.
pub mod band;
pub mod discretization;
pub mod jet;
pub mod mode_sensitivity;
pub mod modes;
pub mod residual;
pub mod section;
pub mod shape;
pub mod structure;

pub use discretization::{Blade, Element};
pub use modes::{BladeMode, BladeModes, ModeKind, ModeOptions, rotating_modes};

/// Errors of the blade analysis.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BladeError {
    #[error("blade modal analysis failed: {0}")]
    Eigen(String),
    #[error("blade has only {available} degrees of freedom, {requested} modes requested")]
    TooManyModes { requested: usize, available: usize },
}
