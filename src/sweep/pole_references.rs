//! The pole labels of the `poles` table (docs/model.md §5.3): every baseline's poles are named
//! after the poles of a **reference** — the nominal design (every design scale 1.0) of
//! the same configuration at the same speed — matched by eigenvector correlation in the
//! common physical basis of [`crate::linear::pole_tracking`], so that a label names the
//! same physical mode at every design point of a sweep, whatever the frequency order.
//!
//! The reference of a (configuration, speed) is computed once, on first use, by the
//! same steps as a baseline (blade modes, trim, linearization, poles with their
//! participation labels), and cached. Its value depends only on the nominal
//! configuration and the analysis settings, never on which worker computes it or when:
//! `--threads` and `--shard` cannot change a label. A reference that cannot be computed
//! (its trim fails, …) leaves every baseline of that (configuration, speed) with its own
//! participation labels, made unique.
use super::analysis::{blade_mode_names, physical_label};
use super::spec::AnalysisSettings;
use crate::blade::{self, BladeModes};
use crate::config::Configuration;
use crate::linear::{BladeMetric, Frame, PoleReference, Poles, unique_labels};
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

type Entry = Arc<OnceLock<Option<Arc<PoleReference>>>>;

/// The references of a sweep, computed on first use (one per nominal configuration,
/// speed and analysis settings).
#[derive(Default)]
pub struct PoleReferences {
    cache: Mutex<HashMap<String, Entry>>,
}

impl std::fmt::Debug for PoleReferences {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.cache.lock().map(|c| c.len()).unwrap_or(0);
        f.debug_struct("PoleReferences")
            .field("references", &n)
            .finish()
    }
}

/// The nominal design of a baseline's configuration: every design scale 1.0, speed and
/// everything else unchanged.
pub fn nominal_configuration(config: &Configuration) -> Configuration {
    let mut c = config.clone();
    let d = &mut c.design;
    d.gj_scale = 1.0;
    d.ei_flap_scale = 1.0;
    d.ei_lag_scale = 1.0;
    for s in &mut d.station {
        s.gj_scale = 1.0;
        s.ei_flap_scale = 1.0;
        s.ei_lag_scale = 1.0;
    }
    c
}

impl PoleReferences {
    /// The reference of the baseline configuration `config` (computed now if it is the
    /// first request; other requests for it wait). `None` when it cannot be computed.
    pub fn reference(
        &self,
        config: &Configuration,
        settings: &AnalysisSettings,
    ) -> Option<Arc<PoleReference>> {
        let nominal = nominal_configuration(config);
        let key = format!(
            "{}|{:?}|modes={} harmonics={} azimuths={}",
            serde_json::to_string(&nominal).unwrap_or_default(),
            nominal.source_dir,
            settings.modes,
            settings.harmonics,
            settings.azimuths
        );
        let entry: Entry = {
            let mut cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
            cache.entry(key).or_default().clone()
        };
        entry
            .get_or_init(|| {
                // a panic inside the reference is a missing reference, not a failed baseline
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    compute_reference(&nominal, settings)
                }))
                .ok()
                .flatten()
                .map(Arc::new)
            })
            .clone()
    }

    /// The `label` column of a baseline: its poles (`poles`, blade modes `modes`) named
    /// after the reference of its configuration and speed, or its own participation
    /// labels (unique) when there is no reference.
    pub fn labels(
        &self,
        config: &Configuration,
        settings: &AnalysisSettings,
        modes: &BladeModes,
        poles: &Poles,
    ) -> Vec<String> {
        let own = own_labels(modes, poles);
        let shapes = shapes(modes);
        self.reference(config, settings)
            .and_then(|r| r.carry_labels(&shapes, poles, &own).ok())
            .map(|c| c.into_iter().map(|l| l.label).collect())
            .unwrap_or_else(|| {
                unique_labels(&own, &poles.eigen.values, &poles.eigen.conjugate, None)
            })
    }
}

/// Participation labels with the blade modes' physical names (`rotor.torsion1.0`, …).
fn own_labels(modes: &BladeModes, poles: &Poles) -> Vec<String> {
    let names = blade_mode_names(modes);
    poles
        .poles
        .iter()
        .map(|p| physical_label(&p.label, &names))
        .collect()
}

fn shapes(modes: &BladeModes) -> Vec<Vec<f64>> {
    modes.modes.iter().map(|m| m.shape.clone()).collect()
}

/// The steps of [`super::StandardAnalysis`] up to the poles, for the nominal design.
fn compute_reference(cfg: &Configuration, settings: &AnalysisSettings) -> Option<PoleReference> {
    use crate::linear::linearize::{LinearizeOptions, linearize};
    use crate::model::Helicopter;
    use crate::trim::{FlightCondition, TrimOptions, trim};
    let blade_model = blade::Blade::from_config(cfg);
    let theta_ref = cfg.rotor.reference_collective_deg.to_radians();
    let omega = cfg.rotor.omega_rad_s;
    let modes = blade::modes::blade_modes(&blade_model, omega, theta_ref, settings.modes).ok()?;
    let metric = BladeMetric::new(&blade_model, omega, theta_ref).ok()?;
    let airfoil =
        crate::aero::airfoil::load_airfoil(&cfg.blade.airfoil, cfg.source_dir.as_deref()).ok()?;
    let heli = Helicopter::with_modes(cfg, blade_model, &modes, Box::new(airfoil)).ok()?;
    let condition = FlightCondition {
        speed_kt: cfg.flight.speed_kt,
        climb_rate_m_s: cfg.flight.climb_rate_m_s,
    };
    let options = TrimOptions {
        harmonics: settings.harmonics,
        ..TrimOptions::default()
    };
    let sol = trim(&heli, condition, options).ok()?;
    let lin = linearize(
        &heli,
        &sol,
        LinearizeOptions {
            azimuths: settings.azimuths,
        },
    )
    .ok()?;
    let poles = Poles::new(lin.a.as_ref(), &heli.layout, Frame::Multiblade, heli.omega).ok()?;
    let own = own_labels(&modes, &poles);
    PoleReference::new(metric, &shapes(&modes), &poles, &own).ok()
}
