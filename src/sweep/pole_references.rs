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
//! participation labels, made unique, and says so: one warning on stderr per reference,
//! naming the configuration, the speed and the failed step.
use super::analysis::analysis_options;
use super::spec::AnalysisSettings;
use crate::blade::BladeModes;
use crate::config::Configuration;
use crate::linear::{
    BladeMetric, PoleReference, Poles, blade_mode_names, physical_label, unique_labels,
};
use crate::pipeline::{BaselinePipeline, Stage, reference_collective};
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
                let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    compute_reference(&nominal, settings)
                }))
                .unwrap_or_else(|_| Err("internal error (panic)".into()));
                match result {
                    Ok(r) => Some(Arc::new(r)),
                    Err(why) => {
                        eprintln!(
                            "rotorsweep: warning: the nominal reference for pole labels of `{}` at {} kt failed ({why}); \
                             its baselines' poles carry their own participation labels, which may differ between design points",
                            nominal.name, nominal.flight.speed_kt
                        );
                        None
                    }
                }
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

/// The pipeline's stages up to the poles ([`Stage::Linear`]) for the nominal design, with
/// the baseline's `[analysis]` settings; a failure names the stage.
fn compute_reference(
    cfg: &Configuration,
    settings: &AnalysisSettings,
) -> Result<PoleReference, String> {
    let run = BaselinePipeline::new(analysis_options(settings)).run(cfg, Stage::Linear);
    let run = match run {
        Ok(run) => run,
        Err(failed) => return Err(format!("{}: {failed}", failed.stage())),
    };
    let (Some(modes), Some(linear)) = (run.modes.as_ref(), run.linear.as_ref()) else {
        return Err("the pipeline stopped before the poles".into());
    };
    let modes = &modes.modes;
    let heli = run.heli();
    let metric = BladeMetric::new(&heli.blade, heli.omega, reference_collective(cfg))
        .map_err(|e| format!("blade metric: {e}"))?;
    let own = own_labels(modes, &linear.poles);
    PoleReference::new(metric, &shapes(modes), &linear.poles, &own)
        .map_err(|e| format!("labels: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reference_that_cannot_be_computed_is_none_with_its_reason() {
        // the BO-105 does not trim at 250 kt (the top of the accepted speeds)
        let mut cfg = crate::config::load("bo105", &[]).unwrap();
        cfg.flight.speed_kt = 250.0;
        let settings = AnalysisSettings::default();
        let why = compute_reference(&cfg, &settings).err().unwrap();
        assert!(why.starts_with("trim: "), "{why}");
        assert!(
            PoleReferences::default()
                .reference(&cfg, &settings)
                .is_none()
        );
    }
}
