//! Rotating blade modes in vacuum (DESIGN.md §3.2). PLACEHOLDER: the real
//! finite-element modal analysis replaces this body; the API is final.
use super::BladeError;
use crate::config::Configuration;
use serde::Serialize;

/// What a mode mostly is, from its participation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModeKind {
    Flap,
    Lag,
    Torsion,
    Mixed,
}

impl ModeKind {
    pub fn as_str(self) -> &'static str {
        match self {
            ModeKind::Flap => "flap",
            ModeKind::Lag => "lag",
            ModeKind::Torsion => "torsion",
            ModeKind::Mixed => "mixed",
        }
    }
}

/// One mass-normalised rotating mode.
#[derive(Debug, Clone)]
pub struct BladeMode {
    pub frequency_rad_s: f64,
    /// ω / Ω at the rotor speed of the analysis.
    pub frequency_per_rev: f64,
    pub kind: ModeKind,
    /// Fractions of modal kinetic energy in flap, lag and torsion DOFs (sum 1).
    pub participation_flap: f64,
    pub participation_lag: f64,
    pub participation_torsion: f64,
    /// Mode shape over the blade's free degrees of freedom.
    pub shape: Vec<f64>,
}

/// The lowest modes at one rotor speed, sorted by frequency.
#[derive(Debug, Clone)]
pub struct BladeModes {
    pub rotor_speed_rad_s: f64,
    pub modes: Vec<BladeMode>,
}

#[derive(Debug, Clone, Copy)]
pub struct ModeOptions {
    /// Number of modes kept (N_m).
    pub modes: usize,
    /// Rotor speed as a fraction of the configuration's nominal Ω.
    pub rotor_speed_fraction: f64,
}

impl Default for ModeOptions {
    fn default() -> Self {
        ModeOptions {
            modes: 6,
            rotor_speed_fraction: 1.0,
        }
    }
}

/// Rotating natural modes of the configuration's blade.
pub fn rotating_modes(config: &Configuration, options: &ModeOptions) -> Result<BladeModes, BladeError> {
    let omega = config.rotor.omega_rad_s * options.rotor_speed_fraction;
    let gj = config.design.gj_scale;
    let modes = (0..options.modes)
        .map(|i| {
            let per_rev = 0.7 + i as f64 * (0.5 + 0.1 * gj);
            BladeMode {
                frequency_rad_s: per_rev * omega,
                frequency_per_rev: per_rev,
                kind: ModeKind::Mixed,
                participation_flap: 1.0 / 3.0,
                participation_lag: 1.0 / 3.0,
                participation_torsion: 1.0 / 3.0,
                shape: vec![0.0; 10],
            }
        })
        .collect();
    Ok(BladeModes {
        rotor_speed_rad_s: omega,
        modes,
    })
}
