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
use crate::pipeline::{BaselinePipeline, Stage, flight_condition, reference_collective};
use crate::trim::TrimStart;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// What a sweep keeps of the nominal design of a (configuration, speed): the pole
/// reference for the labels and the converged trim that warm-starts the trims of its
/// other designs.
#[derive(Default)]
struct Nominal {
    reference: Option<Arc<PoleReference>>,
    trim_start: Option<Arc<TrimStart>>,
}

type Entry = Arc<OnceLock<Nominal>>;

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
        self.nominal(config, settings, |n| n.reference.clone())
    }

    /// The converged trim of the nominal design of `config`'s configuration and speed,
    /// with a fresh Jacobian: the warm start of its other designs (computed with the
    /// reference, on first use). `None` when the nominal trim fails.
    pub fn trim_start(
        &self,
        config: &Configuration,
        settings: &AnalysisSettings,
    ) -> Option<Arc<TrimStart>> {
        self.nominal(config, settings, |n| n.trim_start.clone())
    }

    fn nominal<T>(
        &self,
        config: &Configuration,
        settings: &AnalysisSettings,
        part: impl FnOnce(&Nominal) -> T,
    ) -> T {
        let nominal = nominal_configuration(config);
        let key = format!(
            "{}|{:?}|modes={} harmonics={} azimuths={} tolerance={:e}",
            serde_json::to_string(&nominal).unwrap_or_default(),
            nominal.source_dir,
            settings.modes,
            settings.harmonics,
            settings.azimuths,
            settings.trim_tolerance
        );
        let entry: Entry = {
            let mut cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
            cache.entry(key).or_default().clone()
        };
        let n = entry.get_or_init(|| {
            // a panic inside the reference is a missing reference, not a failed baseline
            let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                compute_nominal(&nominal, settings)
            }))
            .unwrap_or_else(|_| (Err("internal error (panic)".into()), None));
            let (reference, trim_start) = result;
            let reference = match reference {
                Ok(r) => Some(Arc::new(r)),
                Err(why) => {
                    eprintln!(
                        "rotorsweep: warning: the nominal reference for pole labels of `{}` at {} kt failed ({why}); \
                         its baselines' poles carry their own participation labels, which may differ between design points",
                        nominal.name, nominal.flight.speed_kt
                    );
                    None
                }
            };
            Nominal {
                reference,
                trim_start: trim_start.map(Arc::new),
            }
        });
        part(n)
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

/// The nominal design's pole reference and trim start (its converged trim with a
/// fresh Jacobian, when the trim converged).
fn compute_nominal(
    cfg: &Configuration,
    settings: &AnalysisSettings,
) -> (Result<PoleReference, String>, Option<TrimStart>) {
    // the labels are the averaged poles' (Floquet exponents take theirs from those)
    let pipeline = BaselinePipeline::new(crate::pipeline::PipelineOptions {
        stability: crate::linear::floquet::Stability::Averaged,
        ..analysis_options(settings)
    });
    let mut run = crate::pipeline::BaselineRun::default();
    let result = pipeline.run_into(cfg, Stage::Linear, &mut run);
    let start = match (&run.model, &run.trim) {
        (Some(model), Some(sol)) => Some(TrimStart::at_solution(
            &model.heli,
            flight_condition(cfg),
            pipeline.options.trim,
            sol,
        )),
        _ => None,
    };
    let reference = match result {
        Ok(()) => reference_of(cfg, &run),
        Err(failed) => Err(format!("{}: {failed}", failed.stage())),
    };
    (reference, start)
}

/// The pipeline's stages up to the poles ([`Stage::Linear`]) for the nominal design, with
/// the baseline's `[analysis]` settings; a failure names the stage.
#[cfg(test)]
fn compute_reference(
    cfg: &Configuration,
    settings: &AnalysisSettings,
) -> Result<PoleReference, String> {
    compute_nominal(cfg, settings).0
}

/// The pole reference of a nominal run that reached the poles.
fn reference_of(
    cfg: &Configuration,
    run: &crate::pipeline::BaselineRun,
) -> Result<PoleReference, String> {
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
