//! Total sensitivities (trim and modal damping moving with the stiffness)
//! against independent re-analyses:
//! * the trim's stiffness derivative R_p against central differences of the
//!   trim residual in p (same unknowns, same modes);
//! * dy/dp and dP/dp against central differences of re-trimmed solutions
//!   with the baseline's modes;
//! * the frozen-mode total against central differences of that same
//!   re-analysis (re-trim, re-linearize, baseline modes);
//! * the total against `fd_retrim` (new modes, new trim, new linearization)
//!   over configurations, speeds, properties, elements and blade counts:
//!   p95 of the relative difference ≤ 1 %.
use rotorsweep::aero::airfoil::load_airfoil;
use rotorsweep::blade::Blade;
use rotorsweep::blade::modes::{BladeModes, blade_modes};
use rotorsweep::blade::structure::StiffnessProperty;
use rotorsweep::config::{self, Configuration};
use rotorsweep::hq::{Axis, HqSensitivityContext};
use rotorsweep::independent::InOrder;
use rotorsweep::linear::PoleDerivativeKernel;
use rotorsweep::linear::linearize::{LinearModel, LinearizeOptions, linearize};
use rotorsweep::model::Helicopter;
use rotorsweep::model::aero::Airfoil;
use rotorsweep::pseudo_random::Lcg;
use rotorsweep::sensitivity::finite_difference::{
    AnalysisOutputs, Baseline, Comparator, FdDerivatives, absolute_step, central_difference,
    fd_derivatives,
};
use rotorsweep::sensitivity::outputs::{Evaluated, HqSetup, evaluate_outputs, hq_context};
use rotorsweep::sensitivity::total::{TotalOptions, TotalSensitivity};
use rotorsweep::sensitivity::{DesignParameter, ParameterSensitivities};
use rotorsweep::trim::sensitivity::TrimEquations;
use rotorsweep::trim::{FlightCondition, TrimOptions, TrimSolution, trim};
use std::sync::Arc;

struct Case {
    config: Configuration,
    heli: Helicopter,
    modes: BladeModes,
    sol: TrimSolution,
    lin: LinearModel,
    eval: Evaluated,
    airfoil: Arc<dyn Airfoil>,
    condition: FlightCondition,
    setup: HqSetup,
}

fn case(name: &str, speed_kt: f64, overrides: &[String]) -> Case {
    case_with(name, speed_kt, overrides, &[])
}

/// [`case`] with element stiffness multipliers (property, element, factor).
fn case_with(
    name: &str,
    speed_kt: f64,
    overrides: &[String],
    multipliers: &[(StiffnessProperty, usize, f64)],
) -> Case {
    let overrides: Vec<config::Override> = overrides
        .iter()
        .map(|o| config::Override::parse(o).unwrap())
        .collect();
    let mut config = config::load(name, &overrides).unwrap();
    config.flight.speed_kt = speed_kt;
    let mut blade = Blade::from_config(&config);
    for (property, element, factor) in multipliers {
        blade = DesignParameter::new(*property, *element).perturbed(&blade, factor - 1.0);
    }
    let modes = blade_modes(
        &blade,
        config.rotor.omega_rad_s,
        config.rotor.reference_collective_deg.to_radians(),
        6,
    )
    .unwrap();
    let airfoil: Arc<dyn Airfoil> =
        Arc::new(load_airfoil(&config.blade.airfoil, config.source_dir.as_deref()).unwrap());
    let heli = Helicopter::with_modes(&config, blade, &modes, Box::new(airfoil.clone())).unwrap();
    let condition = FlightCondition {
        speed_kt,
        climb_rate_m_s: 0.0,
    };
    let sol = trim(&heli, condition, TrimOptions::default()).unwrap();
    let lin = linearize(&heli, &sol, LinearizeOptions::default()).unwrap();
    let setup = HqSetup {
        axes: vec![Axis::Pitch, Axis::Roll],
        regime: if speed_kt <= 45.0 {
            "hover_low_speed".into()
        } else {
            "forward_flight".into()
        },
        mte: "target_acquisition".into(),
        options: Default::default(),
    };
    let eval = evaluate_outputs(&heli, &lin, &setup).unwrap();
    Case {
        config,
        heli,
        modes,
        sol,
        lin,
        eval,
        airfoil,
        condition,
        setup,
    }
}

impl Case {
    fn total(&self, params: &[DesignParameter], options: TotalOptions) -> TotalSensitivity<'_> {
        TotalSensitivity::new(
            &self.heli,
            self.condition,
            TrimOptions::default(),
            &self.sol,
            &self.lin,
            params,
            options,
            &InOrder,
        )
        .unwrap()
    }

    /// The pole-derivative kernel and the metrics' contexts of the baseline.
    fn kernel_and_contexts(&self) -> (PoleDerivativeKernel, Vec<Option<HqSensitivityContext>>) {
        let kernel = PoleDerivativeKernel::new(&self.eval.outputs.poles.eigen);
        let contexts = self
            .eval
            .evaluations
            .iter()
            .map(|e| e.as_ref().map(hq_context))
            .collect();
        (kernel, contexts)
    }

    fn derivatives(&self, t: &TotalSensitivity) -> Vec<ParameterSensitivities> {
        let (kernel, contexts) = self.kernel_and_contexts();
        t.derivatives(&kernel, &contexts).unwrap()
    }

    fn baseline(&self) -> Baseline<'_> {
        Baseline {
            config: &self.config,
            heli: &self.heli,
            modes: &self.modes,
            trim: &self.sol,
            poles: &self.eval.outputs.poles,
            airfoil: self.airfoil.clone(),
            condition: self.condition,
            trim_options: TrimOptions::default(),
            linearize_options: LinearizeOptions::default(),
            hq: &self.setup,
        }
    }

    /// The helicopter with `param` changed by relative step h and the
    /// baseline's modes (shapes and damping).
    fn frozen_mode_heli(&self, param: DesignParameter, h: f64) -> Helicopter {
        let blade = param.perturbed(&self.heli.blade, h);
        Helicopter::with_modes(
            &self.config,
            blade,
            &self.modes,
            Box::new(self.airfoil.clone()),
        )
        .unwrap()
    }

    /// Re-trim, re-linearize and evaluate with the baseline's modes.
    fn frozen_mode_outputs(
        &self,
        param: DesignParameter,
        h: f64,
    ) -> (TrimSolution, AnalysisOutputs) {
        let heli = self.frozen_mode_heli(param, h);
        let sol = trim(&heli, self.condition, TrimOptions::default()).unwrap();
        let lin = linearize(&heli, &sol, LinearizeOptions::default()).unwrap();
        let out = evaluate_outputs(&heli, &lin, &self.setup).unwrap().outputs;
        (sol, out)
    }

    fn frozen_mode_fd(&self, param: DesignParameter, h: f64) -> FdDerivatives {
        let (_, plus) = self.frozen_mode_outputs(param, h);
        let (_, minus) = self.frozen_mode_outputs(param, -h);
        let dp = absolute_step(param, &self.heli.blade, h);
        central_difference(&self.eval.outputs.poles, &plus, &minus, dp).unwrap()
    }
}

/// The relative step of the comparators. Central differences of a
/// re-analysis are settled between nonlinearity (≳ 1e-2) and the trim's
/// convergence tolerance 1e-9 (≲ 1e-5): rerunning this file's fd_retrim cases
/// with TOTAL_FD_STEP=1e-4 moves the largest differences by < 1 % of
/// themselves (measured on the 5-blade BO-105 at 80 kt); 1e-3 sits in the
/// middle of the band.
const FD_STEP: f64 = 1e-3;

/// Relative differences of every pole and metric derivative of `total`
/// against `fd` (both per unit relative change, p·∂/∂p). A value counts as
/// negligible below a floor: for a pole max(1e-4 rad/s, 1e-4·|λ|) (a 10 %
/// stiffness change moving it by 1e-5 of itself), for a metric 1e-4 of the
/// metric's baseline value; the difference is then taken relative to the
/// floor.
fn relative_differences(
    c: &Case,
    total: &ParameterSensitivities,
    fd: &FdDerivatives,
    label: &str,
    out: &mut Vec<(f64, String)>,
) {
    let v = total.value;
    for (i, pole) in c.eval.outputs.poles.poles.iter().enumerate() {
        let (a, b) = (total.d_lambda[i] * v, fd.d_lambda[i] * v);
        let floor = (1e-4 * pole.lambda.norm()).max(1e-4);
        let rel = (a - b).norm() / b.norm().max(floor);
        out.push((
            rel,
            format!("{label} pole {i} {}: total {a} fd {b}", pole.label),
        ));
    }
    for (axis, (t, f)) in total.hq.iter().zip(&fd.hq).enumerate() {
        let (Some(t), Some(f)) = (t, f) else { continue };
        let base = c.eval.outputs.hq[axis].as_ref().unwrap();
        let pairs = [
            ("omega_bw", t.d_omega_bw, f.omega_bw, base.omega_bw),
            (
                "omega_bw_phase",
                t.d_omega_bw_phase,
                f.omega_bw_phase,
                base.omega_bw_phase,
            ),
            (
                "omega_bw_gain",
                t.d_omega_bw_gain,
                f.omega_bw_gain,
                base.omega_bw_gain,
            ),
            ("omega_180", t.d_omega_180, f.omega_180, base.omega_180),
            ("tau_p", t.d_tau_p, f.tau_p, base.tau_p),
            (
                "tau_p_two_point",
                t.d_tau_p_two_point,
                f.tau_p_two_point,
                base.tau_p_two_point,
            ),
            ("distance", t.d_distance, f.distance, base.distance),
        ];
        for (name, a, b, m) in pairs {
            let (Some(a), Some(b), Some(m)) = (a, b, m) else {
                continue;
            };
            let (a, b) = (a * v, b * v);
            let floor = 1e-4 * m.abs();
            let rel = (a - b).abs() / b.abs().max(floor).max(1e-12);
            out.push((
                rel,
                format!("{label} axis {axis} {name}: total {a:e} fd {b:e}"),
            ));
        }
    }
}

fn quantile(v: &mut [(f64, String)], q: f64) -> f64 {
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v[((v.len() as f64 - 1.0) * q).round() as usize].0
}

#[test]
fn stiffness_derivative_of_the_trim_residual_matches_central_differences() {
    let c = case("bo105", 80.0, &[]);
    let eq = TrimEquations::new(&c.heli, c.condition, TrimOptions::default());
    let y = eq.unknowns(&c.sol);
    let analytic = eq.stiffness_derivatives(&y);
    let n_el = c.heli.blade.elements.len();
    let h = 1e-4;
    for (pi, prop) in StiffnessProperty::ALL.iter().enumerate() {
        for e in [1, n_el / 2, n_el] {
            let p = DesignParameter::new(*prop, e);
            let residual = |h: f64| {
                let heli = c.frozen_mode_heli(p, h);
                let eq = TrimEquations::new(&heli, c.condition, TrimOptions::default());
                let mut r = vec![0.0; eq.len()];
                eq.residual(&y, &mut r);
                r
            };
            let (rp, rm) = (residual(h), residual(-h));
            let dp = absolute_step(p, &c.heli.blade, h);
            let a = analytic.col_as_slice(pi * n_el + e - 1);
            let scale = a.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            assert!(scale > 0.0);
            for i in 0..eq.len() {
                let fd = (rp[i] - rm[i]) / (2.0 * dp);
                assert!(
                    (a[i] - fd).abs() <= 1e-6 * scale,
                    "{prop:?} element {e} row {i}: analytic {} fd {fd}",
                    a[i]
                );
            }
        }
    }
}

#[test]
fn mode_derivatives_match_central_differences_of_the_modes() {
    use rotorsweep::blade::mode_sensitivity::ModeSensitivity;
    use rotorsweep::sensitivity::finite_difference::aligned_modes;
    let c = case("bo105", 0.0, &[]);
    let theta = c.config.rotor.reference_collective_deg.to_radians();
    let ms = ModeSensitivity::new(
        &c.heli.blade,
        c.heli.omega,
        theta,
        &c.heli.modes,
        &c.heli.mode_frequencies_rad_s,
    );
    let n_el = c.heli.blade.elements.len();
    let h = 1e-4;
    for (pi, prop) in StiffnessProperty::ALL.iter().enumerate() {
        for e in [0, 1, n_el / 2, n_el] {
            let p = DesignParameter::new(*prop, e);
            let d = ms.derivative(pi, &p.weights(&c.heli.blade));
            let modes = |h: f64| {
                aligned_modes(
                    &p.perturbed(&c.heli.blade, h),
                    c.heli.omega,
                    theta,
                    &c.modes,
                )
                .unwrap()
            };
            let (mp, mm) = (modes(h), modes(-h));
            let dp = absolute_step(p, &c.heli.blade, h);
            for j in 0..c.modes.modes.len() {
                let fd_w = (mp.modes[j].frequency_rad_s - mm.modes[j].frequency_rad_s) / (2.0 * dp);
                assert!(
                    (d.d_frequency[j] - fd_w).abs()
                        <= 1e-4 * fd_w.abs() + 1e-9 * c.heli.mode_frequencies_rad_s[j] / dp.abs(),
                    "{p:?} mode {j}: dω nelson {} fd {fd_w}",
                    d.d_frequency[j]
                );
                let fd: Vec<f64> = mp.modes[j]
                    .shape
                    .iter()
                    .zip(&mm.modes[j].shape)
                    .map(|(a, b)| (a - b) / (2.0 * dp))
                    .collect();
                let scale = fd.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
                let err = d.d_shape[j]
                    .iter()
                    .zip(&fd)
                    .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
                let norm = c.heli.modes[j].iter().fold(0.0_f64, |m, x| m.max(x.abs()));
                assert!(
                    err <= 1e-3 * scale + 1e-9 * norm / dp.abs(),
                    "{p:?} mode {j}: dφ error {err:e}, scale {scale:e}"
                );
            }
        }
    }
}

#[test]
fn trim_sensitivities_match_retrimmed_solutions() {
    for (name, v) in [("bo105", 0.0), ("uh60", 120.0)] {
        let c = case(name, v, &[]);
        let n_el = c.heli.blade.elements.len();
        let params: Vec<DesignParameter> = StiffnessProperty::ALL
            .iter()
            .flat_map(|p| [0, 1, n_el].map(|e| DesignParameter::new(*p, e)))
            .collect();
        let options = TotalOptions {
            modes: false,
            trim: false,
            ..TotalOptions::default()
        };
        let t = c.total(&params, options);
        let eq = TrimEquations::new(&c.heli, c.condition, TrimOptions::default());
        for (k, p) in params.iter().enumerate() {
            let (sp, _) = c.frozen_mode_outputs(*p, FD_STEP);
            let (sm, _) = c.frozen_mode_outputs(*p, -FD_STEP);
            let dp = absolute_step(*p, &c.heli.blade, FD_STEP);
            let (yp, ym) = (eq.unknowns(&sp), eq.unknowns(&sm));
            let fd: Vec<f64> = yp
                .iter()
                .zip(&ym)
                .map(|(a, b)| (a - b) / (2.0 * dp))
                .collect();
            let a = t.trim_sensitivities().d_unknowns.col_as_slice(k);
            // controls, attitudes, inflow: relative to the largest of them
            let i0 = t.trim_sensitivities().inflow_index;
            let scale = (i0..eq.len()).fold(0.0_f64, |m, i| m.max(fd[i].abs()));
            for i in i0..eq.len() {
                assert!(
                    (a[i] - fd[i]).abs() <= 1e-3 * scale,
                    "{name} {v} kt {p:?} unknown {i}: ift {} retrim {}",
                    a[i],
                    fd[i]
                );
            }
            let fd_power = (sp.power_w - sm.power_w) / (2.0 * dp);
            assert!(
                (t.trim_sensitivities().d_power[k] - fd_power).abs()
                    <= 1e-3 * fd_power.abs() + 1e-9,
                "{name} {v} kt {p:?} power: ift {} retrim {fd_power}",
                t.trim_sensitivities().d_power[k]
            );
        }
    }
}

/// The power of the re-analysis (new blade modes, re-trimmed), the quantity
/// `trim_sensitivities.d_power_w` differentiates: dP/dp includes the change of
/// the modal basis at fixed trim unknowns (∂P/∂Φ·dΦ/dp), not only ∂P/∂y·dy/dp.
#[test]
fn total_power_derivative_matches_the_retrimmed_power() {
    let mut bad = Vec::new();
    for (name, v) in [
        ("bo105", 80.0),
        ("bo105", 0.0),
        ("uh60", 120.0),
        ("uh60", 0.0),
    ] {
        let c = case(name, v, &[]);
        let n_el = c.heli.blade.elements.len();
        let params: Vec<DesignParameter> = StiffnessProperty::ALL
            .iter()
            .flat_map(|p| [0, n_el / 2, n_el].map(|e| DesignParameter::new(*p, e)))
            .collect();
        let t = c.total(&params, TotalOptions::default());
        let power = |p: DesignParameter, h: f64| {
            let blade = p.perturbed(&c.heli.blade, h);
            let modes = blade_modes(
                &blade,
                c.config.rotor.omega_rad_s,
                c.config.rotor.reference_collective_deg.to_radians(),
                6,
            )
            .unwrap();
            let heli =
                Helicopter::with_modes(&c.config, blade, &modes, Box::new(c.airfoil.clone()))
                    .unwrap();
            trim(&heli, c.condition, TrimOptions::default())
                .unwrap()
                .power_w
        };
        // p·dP/dp, W per unit relative change. The trim converges to a scaled
        // residual of 1e-8, so the re-trimmed power carries noise of about
        // 1e-8·P: central differences at a relative step of 1e-2 leave
        // about 1e-8·P/(2·1e-2) = 5e-7·P of noise in p·dP/dp; below
        // 2e-5·P (a 10 % stiffness change moving the power by 2e-6 of
        // itself) a derivative is negligible and compared with that floor
        let h = 1e-2;
        let floor = 2e-5 * c.sol.power_w.abs();
        for (k, p) in params.iter().enumerate() {
            let dp = absolute_step(*p, &c.heli.blade, h);
            let fd = (power(*p, h) - power(*p, -h)) / (2.0 * dp);
            let value = dp / h;
            let (a, b) = (t.trim_sensitivities().d_power[k] * value, fd * value);
            eprintln!("{name} {v} kt {p:?}: p·dP/dp total {a:.6e} W, retrim {b:.6e} W");
            // (the UH-60's hover power against the uniform GJ change was 9 %
            // below the re-analysis with differenced directions; exact: 1.7 %)
            if (a - b).abs() > 0.02 * b.abs().max(floor) {
                bad.push(format!(
                    "{name} {v} kt {p:?}: total {a:e} W, retrim {b:e} W"
                ));
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn frozen_mode_total_matches_the_frozen_mode_reanalysis() {
    let c = case("bo105", 80.0, &[]);
    let n_el = c.heli.blade.elements.len();
    let params: Vec<DesignParameter> = StiffnessProperty::ALL
        .iter()
        .flat_map(|p| [0, n_el].map(|e| DesignParameter::new(*p, e)))
        .collect();
    let options = TotalOptions {
        modes: false,
        ..TotalOptions::default()
    };
    let t = c.total(&params, options);
    eprintln!("directions {}", t.direction_count());
    let d = c.derivatives(&t);
    let mut rel = Vec::new();
    for (p, s) in params.iter().zip(&d) {
        let fd = c.frozen_mode_fd(*p, FD_STEP);
        relative_differences(&c, s, &fd, &format!("{p:?}"), &mut rel);
    }
    let p95 = quantile(&mut rel, 0.95);
    let worst = rel.last().unwrap().clone();
    eprintln!(
        "frozen-mode total vs frozen-mode re-analysis: p95 {p95:.2e}, max {:.2e} ({})",
        worst.0, worst.1
    );
    assert!(p95 <= 0.02, "p95 {p95}");
}

/// Total vs fd_retrim for one case: p95 ≤ 1 %, on the default route and on
/// the adjoint route with the trim's shape term by its adjoint.
fn check_against_fd_retrim(name: &str, v: f64, overrides: &[String]) {
    let c = case(name, v, overrides);
    let n_el = c.heli.blade.elements.len();
    let params: Vec<DesignParameter> = StiffnessProperty::ALL
        .iter()
        .flat_map(|p| [0, 1, n_el / 2, n_el].map(|e| DesignParameter::new(*p, e)))
        .collect();
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    let options = TotalOptions::default();
    let fd_step = env("TOTAL_FD_STEP").unwrap_or(FD_STEP);
    let t = c.total(&params, options);
    let d = c.derivatives(&t);
    let frozen = {
        let o = TotalOptions {
            trim: false,
            modes: false,
            ..TotalOptions::default()
        };
        c.derivatives(&c.total(&params, o))
    };
    // the adjoint route, the trim's shape term by its adjoint too
    let adjoint = {
        use rotorsweep::sensitivity::total::TotalMethod;
        let o = TotalOptions {
            method: TotalMethod::Adjoint,
            trim_method: TotalMethod::Adjoint,
            ..TotalOptions::default()
        };
        c.derivatives(&c.total(&params, o))
    };
    let base = c.baseline();
    let (mut rel, mut rel_frozen, mut rel_adjoint) = (Vec::new(), Vec::new(), Vec::new());
    for (((p, s), f), a) in params.iter().zip(&d).zip(&frozen).zip(&adjoint) {
        let fd = fd_derivatives(&base, Comparator::Retrim, *p, fd_step).unwrap();
        relative_differences(&c, s, &fd, &format!("{p:?}"), &mut rel);
        relative_differences(&c, f, &fd, &format!("{p:?}"), &mut rel_frozen);
        relative_differences(&c, a, &fd, &format!("{p:?}"), &mut rel_adjoint);
    }
    let p95 = quantile(&mut rel, 0.95);
    let p95_frozen = quantile(&mut rel_frozen, 0.95);
    let p95_adjoint = quantile(&mut rel_adjoint, 0.95);
    let worst = rel.last().unwrap().clone();
    if std::env::var("TOTAL_SENSITIVITY_WORST").is_ok() {
        for (r, what) in rel.iter().rev().take(25) {
            eprintln!("  {r:.2e} {what}");
        }
        eprintln!(
            "  p50 {:.2e} p90 {:.2e}",
            quantile(&mut rel, 0.5),
            quantile(&mut rel, 0.9)
        );
    }
    eprintln!(
        "{name} {v} kt {overrides:?}: directions {}; total vs fd_retrim p95 {p95:.2e} max {:.2e} [{}]; adjoint route p95 {p95_adjoint:.2e}; frozen p95 {p95_frozen:.2e}",
        t.direction_count(),
        worst.0,
        worst.1
    );
    assert!(p95 <= 0.01, "{name} {v} kt: p95 {p95}");
    assert!(
        p95_adjoint <= 0.01,
        "{name} {v} kt: adjoint route p95 {p95_adjoint}"
    );
}

#[test]
fn total_matches_fd_retrim_bo105() {
    check_against_fd_retrim("bo105", 0.0, &[]);
    check_against_fd_retrim("bo105", 80.0, &[]);
}

#[test]
fn total_matches_fd_retrim_uh60() {
    check_against_fd_retrim("uh60", 0.0, &[]);
    check_against_fd_retrim("uh60", 120.0, &[]);
}

#[test]
fn total_matches_fd_retrim_other_blade_count() {
    check_against_fd_retrim("bo105", 80.0, &["rotor.blades=5".to_string()]);
}

/// The paper's extrapolated eigenvalues (Tables 3-4: eigenvalues of
/// A + (dA/dp)Δp, uniform GJ change) with the total dA/dp beside the
/// frozen one, against the exact re-analysis (new modes, trim and
/// linearization) at ±10 % and ±20 %; errors as in `tests/sensitivity.rs`
/// (ω relative, ζ relative to max(|ζ|, 0.05), poles above 0.05/rev).
#[test]
fn total_extrapolated_poles_match_the_reanalysis() {
    use rotorsweep::linear::{Frame, Poles, extrapolate_state_matrix, match_poles};
    use rotorsweep::sensitivity::finite_difference::perturbed_outputs;
    for name in ["bo105", "uh60"] {
        let c = case(name, 0.0, &[]);
        let p = DesignParameter::new(StiffnessProperty::Gj, 0);
        let total = c.total(&[p], TotalOptions::default());
        let frozen = c.total(
            &[p],
            TotalOptions {
                trim: false,
                modes: false,
                ..TotalOptions::default()
            },
        );
        let value = p.value(&c.heli.blade);
        let base = c.baseline();
        let poles = &c.eval.outputs.poles;
        for step in [-0.2, -0.1, 0.1, 0.2] {
            let exact = perturbed_outputs(&base, Comparator::Retrim, p, step).unwrap();
            let to_exact = match_poles(poles, &exact.poles).unwrap();
            let worst = |t: &TotalSensitivity| {
                let d_a = t.state_space_derivative(0).unwrap().d_a;
                let a = extrapolate_state_matrix(c.lin.a.as_ref(), d_a.as_ref(), step * value);
                let m = Poles::new(a.as_ref(), &c.heli.layout, Frame::Multiblade, c.heli.omega)
                    .unwrap();
                let to_m = match_poles(poles, &m).unwrap();
                let mut w: (f64, f64) = (0.0, 0.0);
                for (i, pole) in poles.poles.iter().enumerate() {
                    if pole.omega_per_rev < 0.05 {
                        continue;
                    }
                    let (e, x) = (&exact.poles.poles[to_exact[i]], &m.poles[to_m[i]]);
                    w.0 =
                        w.0.max((x.omega_rad_s - e.omega_rad_s).abs() / e.omega_rad_s);
                    w.1 = w.1.max((x.zeta - e.zeta).abs() / e.zeta.abs().max(0.05));
                }
                w
            };
            let (wt, wf) = (worst(&total), worst(&frozen));
            eprintln!(
                "{name} GJ {:+.0}%: largest error total ω {:.2}% ζ {:.2}%, frozen ω {:.2}% ζ {:.2}%",
                100.0 * step,
                100.0 * wt.0,
                100.0 * wt.1,
                100.0 * wf.0,
                100.0 * wf.1
            );
            if step.abs() < 0.15 {
                assert!(
                    wt.0 <= 0.005 && wt.1 <= 0.005,
                    "{name} {step}: total {wt:?}"
                );
            }
        }
    }
}

/// The breakdown of the paper's Tables 1-2 derivatives (uniform GJ, per unit
/// relative change): frozen (semi-analytical), + trim, + modes (= total),
/// beside fd_retrim. Printed (`--nocapture`); asserts only that the total is
/// the closest to fd_retrim of the three where fd_retrim is not negligible, to
/// the comparison's resolution.
#[test]
fn breakdown_of_the_uniform_gj_derivatives() {
    for (name, v) in [("bo105", 0.0), ("bo105", 40.0), ("bo105", 80.0)] {
        let c = case(name, v, &[]);
        let p = DesignParameter::new(StiffnessProperty::Gj, 0);
        let run = |trim: bool, modes: bool| {
            let o = TotalOptions {
                trim,
                modes,
                ..TotalOptions::default()
            };
            c.derivatives(&c.total(&[p], o)).remove(0)
        };
        let (frozen, plus_trim, total) = (run(false, false), run(true, false), run(true, true));
        // the re-analysis at a relative step of 3e-4: at 1e-3 the BO-105's 40 kt
        // roll τ_p derivative is 2.7e-3 below its limit (fd_retrim at 3e-4, 1e-3,
        // 3e-3, 1e-2: 7.3774, 7.3572, 7.3708, 7.4145 e-3; the exact total 7.3774e-3)
        let fd = fd_derivatives(&c.baseline(), Comparator::Retrim, p, 3e-4).unwrap();
        let value = total.value;
        for axis in 0..2 {
            let pick = |s: &ParameterSensitivities| {
                let h = s.hq[axis].unwrap();
                [h.d_omega_bw, h.d_tau_p]
            };
            let f = fd.hq[axis].unwrap();
            let fdv = [f.omega_bw, f.tau_p];
            for (k, metric) in ["omega_bw", "tau_p"].iter().enumerate() {
                let get = |x: Option<f64>| x.map_or(f64::NAN, |x| x * value);
                let (a, b, t, r) = (
                    get(pick(&frozen)[k]),
                    get(pick(&plus_trim)[k]),
                    get(pick(&total)[k]),
                    get(fdv[k]),
                );
                eprintln!(
                    "{name} {v:>3} kt axis {axis} p·d{metric}/dp: frozen {a:+.4e}  + trim {b:+.4e}  + modes (total) {t:+.4e}  fd_retrim {r:+.4e}"
                );
                // the resolution of the comparison: 1e-3 of the derivative, 3e-3 where a
                // lightly damped root lies in the metrics' frequency range (the
                // `fragile_poles_zeros` column). There the derivatives carry more
                // differencing noise: the BO-105's 40 kt roll τ_p derivatives moved by
                // 2e-3 (+ trim) and 4e-4 (total) when the blade modes moved by 1e-10 (the
                // element-assembled vacuum matrices of issue 14)
                let metrics = &c.eval.evaluations[axis]
                    .as_ref()
                    .unwrap()
                    .evaluation
                    .metrics;
                let resolution = if metrics.fragile.is_empty() {
                    1e-3
                } else {
                    3e-3
                };
                if r.is_finite() && r.abs() > 1e-6 {
                    assert!(
                        (t - r).abs() <= (a - r).abs().min((b - r).abs()) + resolution * r.abs(),
                        "{name} {v} kt axis {axis} {metric}"
                    );
                }
            }
        }
    }
}

/// The relative differences of `a` from `b` (two analytic derivative sets),
/// with the floors of [`relative_differences`].
fn relative_between(
    c: &Case,
    a: &ParameterSensitivities,
    b: &ParameterSensitivities,
    out: &mut Vec<(f64, String)>,
) {
    let v = b.value;
    for (i, pole) in c.eval.outputs.poles.poles.iter().enumerate() {
        let (x, y) = (a.d_lambda[i] * v, b.d_lambda[i] * v);
        let floor = (1e-4 * pole.lambda.norm()).max(1e-4);
        out.push(((x - y).norm() / y.norm().max(floor), format!("pole {i}")));
    }
    for (axis, (s, t)) in a.hq.iter().zip(&b.hq).enumerate() {
        let (Some(s), Some(t)) = (s, t) else { continue };
        let base = c.eval.outputs.hq[axis].as_ref().unwrap();
        let pairs = [
            (s.d_omega_bw, t.d_omega_bw, base.omega_bw),
            (s.d_omega_180, t.d_omega_180, base.omega_180),
            (s.d_tau_p, t.d_tau_p, base.tau_p),
            (s.d_distance, t.d_distance, base.distance),
        ];
        for (x, y, m) in pairs {
            let (Some(x), Some(y), Some(m)) = (x, y, m) else {
                continue;
            };
            let (x, y) = (x * v, y * v);
            let floor = (1e-4 * m.abs()).max(1e-12);
            out.push(((x - y).abs() / y.abs().max(floor), format!("axis {axis}")));
        }
    }
}

/// The cost of the total sensitivities is set by the number of directions
/// linearized (two linearizations each). Could a few well-chosen directions
/// do? The best any method could choose (an oracle: the leading right
/// singular vectors of the computed direction term, outputs scaled by their
/// largest term, directions by their RMS coordinate) is measured here on the
/// BO-105 at 80 kt with every element: the term restricted to a k-dimensional
/// subspace against the full term (the full term matches `fd_retrim` to
/// p95 5e-4). It stays above 2 % at p95 for every k ≤ 10 of 30 (p95 ≈ 2.5,
/// 1.8, 2.2, 0.57 at k = 1, 4, 6, 10; 0.17 and 0.034 at 15 and 20): the
/// term has no low-rank shortcut, and all 30 give it back to rounding.
/// docs/total-sensitivities.md.
#[test]
fn the_direction_term_has_no_low_rank_shortcut() {
    let c = case("bo105", 80.0, &[]);
    let n_el = c.heli.blade.elements.len();
    let params: Vec<DesignParameter> = StiffnessProperty::ALL
        .iter()
        .flat_map(|p| (0..=n_el).map(|e| DesignParameter::new(*p, e)))
        .collect();
    let t = c.total(&params, TotalOptions::default());
    let reference = c.derivatives(&t);
    let (kernel, contexts) = c.kernel_and_contexts();
    let np = params.len();
    let mut captured = None;
    t.derivatives_with_direction_term(&kernel, &contexts, |p, cm, r| {
        captured = Some((p.clone(), cm.clone(), r));
        p * cm
    })
    .unwrap();
    let (p, cm, rank) = captured.unwrap();
    assert_eq!(rank, t.direction_count());
    let full = &p * &cm;
    let w: Vec<f64> = (0..p.nrows())
        .map(|i| {
            let m = (0..np).map(|k| full[(i, k)].abs()).fold(0.0, f64::max);
            if m > 0.0 { 1.0 / m } else { 0.0 }
        })
        .collect();
    let dc: Vec<f64> = (0..rank)
        .map(|d| ((0..np).map(|k| cm[(d, k)].powi(2)).sum::<f64>() / np as f64).sqrt())
        .collect();
    let scaled = faer::Mat::from_fn(p.nrows(), rank, |i, d| w[i] * p[(i, d)] * dc[d]);
    let svd = scaled.thin_svd().unwrap();
    let v = svd.V();
    let p95_at = |k: usize| -> f64 {
        let d_k = t
            .derivatives_with_direction_term(&kernel, &contexts, |p, cm, r| {
                // the projector Dc V_k V_kᵀ Dc⁻¹ on the linearized directions
                let proj = faer::Mat::from_fn(r, r, |a, b| {
                    (0..k)
                        .map(|j| dc[a] * v[(a, j)] * v[(b, j)] / dc[b])
                        .sum::<f64>()
                });
                let nd = p.ncols();
                let mut term = p.subcols(0, r) * (&proj * cm.subrows(0, r));
                if nd > r {
                    term += p.subcols(r, nd - r) * cm.subrows(r, nd - r);
                }
                term
            })
            .unwrap();
        let mut rel = Vec::new();
        for (a, b) in d_k.iter().zip(&reference) {
            relative_between(&c, a, b, &mut rel);
        }
        quantile(&mut rel, 0.95)
    };
    let mut table = Vec::new();
    for k in [1, 2, 4, 6, 8, 10, 15, 20] {
        let p95 = p95_at(k);
        table.push((k, p95));
        if k <= 10 {
            assert!(p95 > 0.02, "{k} of {rank} directions: p95 {p95}");
        }
    }
    let all = p95_at(rank);
    eprintln!("oracle subspace of k of {rank} directions, p95 vs all: {table:?}, all {all:.1e}");
    assert!(all < 1e-9, "all directions: {all}");
}

/// A parameter's total derivatives do not depend on which other parameters
/// are asked for. At the optimum of the Python package's worked optimization
/// (BO-105, 80 kt, multipliers on five two-element stations; EI_flap ×0.56
/// at the root) the normalised joint changes of GJ on elements 1 and 2 are
/// nearly parallel. With an orthonormal basis of the parameters' span and a
/// truncation bound of 1e-3 they shared one direction and their derivatives
/// moved by 2 % (poles) and 30 % (∂D) with the request; with the bound at
/// rounding level the mixed directions still moved them by 3 % (body poles)
/// and 14 % (∂D). With a direction of its own per parameter they are the same
/// to rounding: GJ of elements 1 and 2 alone and among all 30 element
/// parameters, every pole and ADS-33 metric derivative within 1e-12.
#[test]
fn total_derivatives_do_not_depend_on_the_request() {
    use StiffnessProperty::{EiFlap, EiLag, Gj};
    let stations = [
        (Gj, [1.19653, 1.27390, 1.28374, 1.21424, 1.05611]),
        (EiFlap, [0.56103, 0.99741, 1.00771, 1.03660, 1.01710]),
        (EiLag, [1.15670, 0.95373, 0.73672, 0.82071, 0.98950]),
    ];
    let multipliers: Vec<(StiffnessProperty, usize, f64)> = stations
        .iter()
        .flat_map(|(p, m)| {
            m.iter()
                .enumerate()
                .flat_map(move |(g, f)| [(*p, 2 * g + 1, *f), (*p, 2 * g + 2, *f)])
        })
        .collect();
    let c = if std::env::var("NOMINAL").is_ok() {
        case("bo105", 80.0, &[])
    } else {
        case_with("bo105", 80.0, &[], &multipliers)
    };
    let n_el = c.heli.blade.elements.len();
    let all: Vec<DesignParameter> = StiffnessProperty::ALL
        .iter()
        .flat_map(|p| (1..=n_el).map(|e| DesignParameter::new(*p, e)))
        .collect();
    let two = [DesignParameter::new(Gj, 1), DesignParameter::new(Gj, 2)];
    let t_all = c.total(&all, TotalOptions::default());
    let t_two = c.total(&two, TotalOptions::default());
    assert_eq!((t_all.direction_count(), t_two.direction_count()), (30, 2));
    let (d_all, d_two) = (c.derivatives(&t_all), c.derivatives(&t_two));
    let mut poles = Vec::new();
    let mut metrics = Vec::new();
    for (k, p) in two.iter().enumerate() {
        let a = &d_all[all.iter().position(|x| x == p).unwrap()];
        let mut rel = Vec::new();
        relative_between(&c, a, &d_two[k], &mut rel);
        for (r, what) in rel {
            if what.starts_with("pole") {
                poles.push(r);
            } else {
                metrics.push(r);
            }
        }
    }
    let worst = |v: &[f64]| v.iter().copied().fold(0.0_f64, f64::max);
    eprintln!(
        "alone vs among all 30: poles worst {:.1e}, metrics worst {:.1e}",
        worst(&poles),
        worst(&metrics)
    );
    assert!(worst(&poles) <= 1e-12, "poles {}", worst(&poles));
    assert!(worst(&metrics) <= 1e-12, "metrics {}", worst(&metrics));
}

/// The chain rule as an exact identity: the uniform change of a property is the sum of
/// its element changes (∂p_e/∂p₀ = 1 for every element, `DesignParameter::weights`),
/// so its total derivative of every output — every pole, every ADS-33 metric of both
/// axes, every trim unknown and the power — equals the sum of the element ones. It holds
/// for any correct total method (a linear map of the parameter's load data), however the
/// uniform change is expressed through the elements' directions; the BO-105 at 80 kt with
/// non-uniform stations (elements 1-5 GJ ×1.2…0.9), GJ and EI_lag: worst 1.1e-12 of the
/// terms' sizes (with `t[i] - tail` → `t[i] + tail` in the back-substitution of the
/// uniform change: 1.9).
#[test]
fn total_of_the_uniform_change_is_the_sum_of_the_element_totals() {
    use StiffnessProperty::{EiLag, Gj};
    let multipliers: Vec<(StiffnessProperty, usize, f64)> = [1.2, 1.1, 1.0, 0.95, 0.9]
        .iter()
        .enumerate()
        .map(|(e, f)| (Gj, e + 1, *f))
        .collect();
    let c = case_with("bo105", 80.0, &[], &multipliers);
    let n_el = c.heli.blade.elements.len();
    let mut worst = Vec::new();
    for property in [Gj, EiLag] {
        let mut params: Vec<DesignParameter> = (1..=n_el)
            .map(|e| DesignParameter::new(property, e))
            .collect();
        params.push(DesignParameter::new(property, 0));
        let t = c.total(&params, TotalOptions::default());
        let d = c.derivatives(&t);
        let (elements, uniform) = d.split_at(n_el);
        let uniform = &uniform[0];
        // (what, uniform, Σ elements, Σ |element|) per output
        let mut outputs: Vec<(String, f64, f64, f64)> = Vec::new();
        let mut push = |what: String, u: f64, parts: &mut dyn Iterator<Item = f64>| {
            let (sum, abs) = parts.fold((0.0, 0.0), |(s, a), x| (s + x, a + x.abs()));
            outputs.push((what, u, sum, abs));
        };
        for (i, dl) in uniform.d_lambda.iter().enumerate() {
            push(
                format!("pole {i} Re"),
                dl.re,
                &mut elements.iter().map(|s| s.d_lambda[i].re),
            );
            push(
                format!("pole {i} Im"),
                dl.im,
                &mut elements.iter().map(|s| s.d_lambda[i].im),
            );
        }
        for axis in 0..uniform.hq.len() {
            let metric = |s: &ParameterSensitivities, k: usize| {
                let d = s.hq[axis].expect("every parameter has the axis' metrics");
                [
                    d.d_omega_bw,
                    d.d_omega_bw_phase,
                    d.d_omega_bw_gain,
                    d.d_omega_180,
                    d.d_tau_p,
                    d.d_tau_p_two_point,
                    d.d_tau_p_ls_fit_at_2w180,
                    d.d_distance,
                ][k]
            };
            if uniform.hq[axis].is_none() {
                continue;
            }
            for k in 0..8 {
                let Some(u) = metric(uniform, k) else {
                    continue;
                };
                push(
                    format!("axis {axis} metric {k}"),
                    u,
                    &mut elements.iter().map(|s| metric(s, k).unwrap()),
                );
            }
        }
        let trim = t.trim_sensitivities();
        for row in 0..trim.d_unknowns.nrows() {
            push(
                format!("trim unknown {row}"),
                trim.d_unknowns[(row, n_el)],
                &mut (0..n_el).map(|k| trim.d_unknowns[(row, k)]),
            );
        }
        push(
            "power".into(),
            trim.d_power[n_el],
            &mut (0..n_el).map(|k| trim.d_power[k]),
        );
        for (what, u, sum, abs) in outputs {
            // relative to the size of the terms summed: rounding in the sum and in the
            // directions' coordinates
            let scale = abs.max(u.abs());
            if scale == 0.0 {
                continue;
            }
            worst.push((
                (u - sum).abs() / scale,
                format!("{} {what}", property.name()),
            ));
        }
    }
    worst.sort_by(|a, b| b.0.total_cmp(&a.0));
    eprintln!("uniform vs Σ elements, worst: {:?}", &worst[..3]);
    // today 1e-12 (the uniform change is a combination of the element directions); the bound
    // leaves room for a method that differences the uniform change along its own direction
    // (a sign error in its coordinates gives O(1))
    assert!(
        worst[0].0 <= 1e-6,
        "total(uniform) ≠ Σ total(element): {:?}",
        &worst[..3.min(worst.len())]
    );
}

/// The two exact routes of the trim and shape term, one exact direction of
/// the linear model per parameter (forward) and one adjoint pass per output
/// (the residual recorded at each representative azimuth, its second-order
/// adjoint seeded with the output's weights and directions), give the same
/// total derivatives to rounding, on the BO-105 at 80 kt and the UH-60 at
/// 120 kt, every element and property, the uniform changes as sums: every
/// pole and metric derivative (per unit relative change, p·∂/∂p) of every
/// parameter within 1e-6 of that output's scale, its largest derivative
/// over the parameters or, for an output that hardly moves, the floor of
/// [`relative_differences`] (the heading pole at λ ≈ 0 moves by 1e-12).
/// The adjoint route twice: the trim through dy/dp of every parameter, and
/// through each output's trim adjoint with the shape term λᵀR_Φ by reverse
/// passes of the trim residual.
#[test]
fn adjoint_passes_equal_forward_directions() {
    use rotorsweep::sensitivity::total::TotalMethod;
    for (name, speed) in [("bo105", 0.0), ("bo105", 80.0), ("uh60", 120.0)] {
        let c = case(name, speed, &[]);
        let n_el = c.heli.blade.elements.len();
        let mut params = Vec::new();
        for property in StiffnessProperty::ALL {
            params.extend((1..=n_el).map(|e| DesignParameter::new(property, e)));
            params.push(DesignParameter::new(property, 0));
        }
        let run = |method, trim_method| {
            let t = c.total(
                &params,
                TotalOptions {
                    method,
                    trim_method,
                    ..TotalOptions::default()
                },
            );
            let d = c.derivatives(&t);
            assert_eq!(t.route(), Some(method));
            // the trim's shape term by the route asked for
            let timings = t.timings();
            if method == TotalMethod::Adjoint {
                let by_adjoint = trim_method == TotalMethod::Adjoint;
                assert_eq!(timings.shape_adjoint > 0.0, by_adjoint);
                assert_eq!(timings.shape_residuals > 0.0, !by_adjoint);
            }
            d
        };
        let forward = run(TotalMethod::Forward, TotalMethod::Auto);
        for trim_method in [TotalMethod::Forward, TotalMethod::Adjoint] {
            let adjoint = run(TotalMethod::Adjoint, trim_method);
            // every output over the parameters (forward, adjoint), with its floor
            let mut outputs: Vec<(Vec<(f64, f64)>, f64)> = Vec::new();
            for (i, pole) in c.eval.outputs.poles.poles.iter().enumerate() {
                let floor = (1e-4 * pole.lambda.norm()).max(1e-4);
                for part in [|z: faer::c64| z.re, |z: faer::c64| z.im] {
                    let values = forward
                        .iter()
                        .zip(&adjoint)
                        .map(|(f, a)| {
                            (part(f.d_lambda[i]) * f.value, part(a.d_lambda[i]) * a.value)
                        })
                        .collect();
                    outputs.push((values, floor));
                }
            }
            // every derivative field of each axis (the metrics and the switch
            // measures; on the adjoint route all from the axis' functionals)
            let poles_only = outputs.len();
            for axis in 0..c.eval.outputs.hq.len() {
                for field in 0..12 {
                    let value = |s: &ParameterSensitivities| -> Option<f64> {
                        s.hq[axis]?.values()[field].map(|d| d * s.value)
                    };
                    let values: Vec<(f64, f64)> = forward
                        .iter()
                        .zip(&adjoint)
                        .filter_map(|(f, a)| {
                            assert_eq!(
                                value(f).is_some(),
                                value(a).is_some(),
                                "{name} field {field}"
                            );
                            Some((value(f)?, value(a)?))
                        })
                        .collect();
                    if !values.is_empty() {
                        outputs.push((values, 1e-12));
                    }
                }
            }
            assert!(outputs.len() > poles_only + 8, "the metrics compared too");
            let mut worst = 0.0f64;
            let mut worst_hq = 0.0f64;
            let mut compared = 0;
            for (k, (o, floor)) in outputs.iter().enumerate() {
                let scale = o.iter().fold(*floor, |s, (f, _)| s.max(f.abs()));
                for (f, a) in o {
                    assert!(
                        f.is_finite() && a.is_finite(),
                        "{name} {speed} kt: forward {f}, adjoint {a}"
                    );
                    worst = worst.max((f - a).abs() / scale);
                    if k >= poles_only {
                        worst_hq = worst_hq.max((f - a).abs() / scale);
                    }
                    compared += 1;
                }
            }
            println!(
                "{name} {speed} kt, the trim's shape term {trim_method:?}: {compared} derivatives, largest |adjoint − forward| / output scale = {worst:.1e} (ADS-33 fields: {worst_hq:.1e})"
            );
            assert!(compared > 1000, "{compared}");
            assert!(worst <= 1e-6, "{name} {speed} kt: {worst:e}");
        }
    }
}

/// ADS-33 metrics asked for alone (`derivatives_of_metrics`): on the adjoint
/// route each axis' trim and shape term comes from one functional per
/// independent metric (the metric as a linear functional of the plan
/// frequencies' responses) instead of one pass per frequency. Against the
/// forward route of the full request: every asked metric of every parameter
/// within 1e-6 of the metric's scale (two exact methods), and the metrics
/// not asked for are None.
#[test]
fn metric_functionals_equal_forward_directions() {
    use rotorsweep::hq::HqMetric;
    use rotorsweep::sensitivity::total::TotalMethod;
    let c = case("bo105", 80.0, &[]);
    let n_el = c.heli.blade.elements.len();
    let mut params = Vec::new();
    for property in StiffnessProperty::ALL {
        params.extend((1..=n_el).map(|e| DesignParameter::new(property, e)));
    }
    let (kernel, contexts) = c.kernel_and_contexts();
    let none = vec![false; kernel.len()];
    let options = |method| TotalOptions {
        method,
        ..TotalOptions::default()
    };
    let forward = c.derivatives(&c.total(&params, options(TotalMethod::Forward)));
    let asked = [HqMetric::Distance, HqMetric::TauP, HqMetric::OmegaBw];
    let metrics: Vec<Option<Vec<HqMetric>>> =
        contexts.iter().map(|_| Some(asked.to_vec())).collect();
    let t = c.total(&params, options(TotalMethod::Adjoint));
    let adjoint = t
        .derivatives_of_metrics(&kernel, &contexts, &metrics, Some(&none), &InOrder)
        .unwrap();
    assert_eq!(t.route(), Some(TotalMethod::Adjoint));
    // D alone on both axes: two functionals of 4.5 passes, fewer than the 30
    // directions' worth: the route the choice takes
    let t = c.total(&params, options(TotalMethod::Auto));
    let distance: Vec<_> = contexts
        .iter()
        .map(|_| Some(vec![HqMetric::Distance]))
        .collect();
    t.derivatives_of_metrics(&kernel, &contexts, &distance, Some(&none), &InOrder)
        .unwrap();
    assert_eq!(
        t.route(),
        Some(TotalMethod::Adjoint),
        "two functionals: the adjoint route"
    );
    let mut worst = 0.0f64;
    let mut compared = 0;
    for axis in 0..contexts.len() {
        let field = |s: &ParameterSensitivities, m: usize| {
            let h = s.hq[axis].expect("axis evaluated");
            [h.d_distance, h.d_tau_p, h.d_omega_bw][m].map(|d| d * s.value)
        };
        for m in 0..asked.len() {
            let scale = forward
                .iter()
                .filter_map(|f| field(f, m))
                .fold(1e-12f64, |s, v| s.max(v.abs()));
            for (f, a) in forward.iter().zip(&adjoint) {
                let (Some(f), Some(a)) = (field(f, m), field(a, m)) else {
                    assert_eq!(field(f, m).is_some(), field(a, m).is_some());
                    continue;
                };
                worst = worst.max((f - a).abs() / scale);
                compared += 1;
            }
        }
        for a in &adjoint {
            let h = a.hq[axis].unwrap();
            assert!(h.d_omega_180.is_none() && h.d_omega_bw_phase.is_none());
            assert!(h.d_phase_extremum.is_none() && h.d_tau_p_two_point.is_none());
        }
    }
    println!(
        "bo105 80 kt: {compared} metric derivatives by functionals, largest |functional − forward| / scale = {worst:.1e}"
    );
    assert!(compared >= 150, "{compared}");
    // two exact methods: rounding is the only difference (8.5e-14 measured;
    // a functional's factors without their row and column scaling gave
    // 3.6e-8, docs/total-sensitivities.md, "W factored to its rank")
    assert!(worst <= 1e-10, "{worst:e}");
}

/// λᵀR_Φ of the trim residual by reverse passes (`shape_gradients`, one
/// recording per trim azimuth) against λᵀ(R_Φ dΦ) from the forward duals
/// (`shape_derivatives`, the basis moving along dΦ), for pseudo-random
/// weights λ and basis changes dΦ: two exact methods, equal to rounding.
/// Nine weights, so that the seeds take two sweeps of eight; the BO-105 in
/// forward flight, the UH-60 and a teetering two-bladed rotor (its teeter
/// rows read the contribution too).
#[test]
fn trim_shape_gradients_equal_forward_shape_derivatives() {
    let teetering = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/bo105-teetering.toml"
    );
    for (name, speed) in [("bo105", 80.0), ("uh60", 120.0), (teetering, 60.0)] {
        let c = case(name, speed, &[]);
        let eq = TrimEquations::new(&c.heli, c.condition, TrimOptions::default());
        let y = eq.unknowns(&c.sol);
        let mut rng = Lcg(0x9e3779b97f4a7c15);
        let mut next = || rng.centered();
        let changes: Vec<Vec<Vec<f64>>> = (0..3)
            .map(|_| {
                c.heli
                    .modes
                    .iter()
                    .map(|phi| phi.iter().map(|v| v * next()).collect())
                    .collect()
            })
            .collect();
        let weights: Vec<Vec<f64>> = (0..9)
            .map(|_| (0..eq.len()).map(|_| next()).collect())
            .collect();
        let (r_phi, _) = eq.shape_derivatives(&y, &changes);
        let gradients = eq.shape_gradients(&y, &weights, &InOrder);
        let mut worst: f64 = 0.0;
        for (w, g) in weights.iter().zip(&gradients) {
            for (k, d) in changes.iter().enumerate() {
                let forward: f64 = (0..eq.len()).map(|r| w[r] * r_phi[(r, k)]).sum();
                let reverse: f64 = g.iter().zip(d.concat()).map(|(a, b)| a * b).sum();
                // the scale: the sum of the terms' magnitudes
                let scale: f64 = (0..eq.len()).map(|r| (w[r] * r_phi[(r, k)]).abs()).sum();
                let e = (forward - reverse).abs() / scale;
                assert!(
                    e <= 1e-10,
                    "{name} {speed} kt, weight set and change {k}: forward {forward:e}, reverse {reverse:e}"
                );
                worst = worst.max(e);
            }
        }
        eprintln!(
            "{name} {speed} kt: λᵀR_Φ dΦ reverse vs forward, worst {worst:.1e} of the terms' scale"
        );
    }
}

/// A transmission zero of a switch margin as an output of the sensitivities (a
/// bilinear form of the model's change, `derivatives_with_forms`): on the adjoint
/// route one pass, like a pole. Against an independent computation, its rate from
/// the forward route's ∂A and ∂B of every parameter (`state_space_derivatives`,
/// `ZeroSensitivity::rate`): every parameter of the BO-105 at 80 kt and the UH-60 at
/// 120 kt within 1e-6 of the zero's scale (its largest rate over the parameters),
/// on both routes; and the frozen (semi-analytical) form against the frozen ∂A, ∂B.
/// The zeros are the axes' own switch candidates and, so that every axis has
/// some, the channel's zero-like points z = −1 ± 2i (any z gives a bilinear form).
#[test]
fn transmission_zero_forms_equal_their_rates_from_the_state_space_derivatives() {
    use rotorsweep::hq::{SwitchMeasure, ZeroSensitivity, attitude_channel, attitude_input_sign};
    use rotorsweep::sensitivity::total::TotalMethod;
    use rotorsweep::sensitivity::{BilinearForm, SemiAnalytical};
    for (name, speed) in [("bo105", 80.0), ("uh60", 120.0)] {
        let c = case(name, speed, &[]);
        let n_el = c.heli.blade.elements.len();
        let params: Vec<DesignParameter> = StiffnessProperty::ALL
            .iter()
            .flat_map(|&p| (1..=n_el).map(move |e| DesignParameter::new(p, e)))
            .collect();
        let n = c.lin.a.nrows();
        let (mut zeros, mut forms, mut genuine) = (Vec::new(), Vec::new(), 0);
        for (axis, e) in c.setup.axes.iter().zip(&c.eval.evaluations) {
            let (input, output) = attitude_channel(*axis);
            let sign = attitude_input_sign(input);
            let b: Vec<f64> = (0..n).map(|i| sign * c.lin.b[(i, input)]).collect();
            let out: Vec<f64> = (0..n).map(|i| f64::from(i == output)).collect();
            let mut points = vec![faer::c64::new(-1.0, 2.0), faer::c64::new(-1.0, -2.0)];
            for cand in &e.as_ref().unwrap().evaluation.metrics.switch_candidates {
                if let SwitchMeasure::Zero(z) = cand.measure {
                    points.push(z);
                    genuine += 1;
                }
            }
            for z in points {
                let zero = ZeroSensitivity::new(c.lin.a.as_ref(), &b, &out, z);
                let (a, x) = zero.form_vectors();
                forms.push(BilinearForm::new(&a, &x, Some((input, sign))));
                zeros.push((zero, input, sign));
            }
        }
        let rate = |(zero, input, sign): &(ZeroSensitivity, usize, f64),
                    d: &rotorsweep::sensitivity::StateSpaceDerivative| {
            let db: Vec<f64> = (0..n).map(|i| sign * d.d_b[(i, *input)]).collect();
            zero.rate(d.d_a.as_ref(), &db)
        };
        let (kernel, contexts) = c.kernel_and_contexts();
        let all_metrics = vec![None; contexts.len()];
        let largest = |expected: &[Vec<faer::c64>], got: &dyn Fn(usize, usize) -> faer::c64| {
            let mut worst = 0.0f64;
            for (z, e) in expected.iter().enumerate() {
                let scale = e.iter().fold(0.0f64, |s, r| s.max(r.norm()));
                assert!(scale > 0.0, "{name}: zero {z} does not move");
                for (k, r) in e.iter().enumerate() {
                    let g = got(z, k);
                    assert!(g.re.is_finite() && g.im.is_finite());
                    worst = worst.max((g - r).norm() / scale);
                }
            }
            worst
        };
        // total: the forward route's ∂A, ∂B, then each route's forms
        let forward = c.total(
            &params,
            TotalOptions {
                method: TotalMethod::Forward,
                ..TotalOptions::default()
            },
        );
        let d = forward
            .state_space_derivatives(params.len(), &InOrder)
            .unwrap();
        let expected: Vec<Vec<faer::c64>> = zeros
            .iter()
            .map(|z| d.iter().map(|d| rate(z, d)).collect())
            .collect();
        for method in [TotalMethod::Forward, TotalMethod::Adjoint] {
            let t = c.total(
                &params,
                TotalOptions {
                    method,
                    ..TotalOptions::default()
                },
            );
            let s = t
                .derivatives_with_forms(&kernel, &contexts, &all_metrics, None, &forms, &InOrder)
                .unwrap();
            assert_eq!(t.route(), Some(method));
            let worst = largest(&expected, &|z, k| s[k].d_forms[z]);
            println!(
                "{name} {speed} kt, {method:?}: {} zeros ({genuine} switch candidates) × {} parameters, largest |form − rate| / scale = {worst:.1e}",
                forms.len(),
                params.len()
            );
            assert!(worst <= 1e-6, "{name} {method:?}: {worst:e}");
        }
        // frozen
        let sa = SemiAnalytical::new(&c.heli, &c.sol, &c.lin);
        let s = sa
            .derivatives_with_forms(&params, &kernel, &contexts, &forms)
            .unwrap();
        let expected: Vec<Vec<faer::c64>> = zeros
            .iter()
            .map(|z| {
                params
                    .iter()
                    .map(|p| rate(z, &sa.state_space_derivative(*p)))
                    .collect()
            })
            .collect();
        let worst = largest(&expected, &|z, k| s[k].d_forms[z]);
        println!("{name} {speed} kt, semi-analytical: largest |form − rate| / scale = {worst:.1e}");
        assert!(worst <= 1e-9, "{name} semi-analytical: {worst:e}");
    }
}
