//! The sensitivity step of a baseline (docs/model.md §6.3): the semi-analytical
//! derivatives of every pole and ADS-33 metric for every requested property ×
//! element (`[sensitivities] elements`, default 0 and all), and the
//! requested finite-difference comparators (`fd_elements` × `fd_steps`), as
//! rows of `pole_sensitivities` and `hq_sensitivities`. A comparator that
//! fails for one parameter (e.g. a perturbed trim that does not converge)
//! leaves its rows out and is reported in the baseline's message; the
//! semi-analytical rows are still written.
use super::analysis::{BaselineFailure, BaselineJob, BaselineOutput};
use super::fragility::{AxisFragility, ZeroCandidate, axis_fragility, zero_candidates};
use super::spec::{OutputRequest, SensitivityMethod, SensitivityParameter};
use super::table::{self, Cell};
use crate::blade::modes::BladeModes;
use crate::blade::structure::StiffnessProperty;
use crate::hq::HqMetric;
use crate::hq::LeastSquaresReading;
use crate::independent::Independent;
use crate::linear::floquet::{FloquetExponents, FloquetOptions, Stability};
use crate::linear::linearize::{LinearModel, LinearizeOptions};
use crate::linear::{
    Frame, PoleDerivativeKernel, Poles, extrapolate_state_matrix, match_poles, pole_derivative,
};
use crate::model::Helicopter;
use crate::model::aero::Airfoil;
use crate::pipeline::{BaselineRun, PipelineOptions};
use crate::sensitivity::finite_difference::{
    Baseline, Comparator, FdDerivatives, fd_derivatives_with_floquet,
};
use crate::sensitivity::outputs::{AxisEvaluation, HqSetup, hq_context};
use crate::sensitivity::total::{TotalOptions, TotalSensitivity};
use crate::sensitivity::{DesignParameter, ParameterSensitivities, SemiAnalytical};
use crate::trim::{FlightCondition, TrimOptions, TrimSolution};
use faer::c64;
use std::sync::Arc;

fn property(p: SensitivityParameter) -> StiffnessProperty {
    match p {
        SensitivityParameter::Gj => StiffnessProperty::Gj,
        SensitivityParameter::EiFlap => StiffnessProperty::EiFlap,
        SensitivityParameter::EiLag => StiffnessProperty::EiLag,
    }
}

/// Everything of the baseline the sensitivity step reuses.
pub struct SensitivityInputs<'a> {
    pub heli: &'a Helicopter,
    pub modes: &'a BladeModes,
    pub sol: &'a TrimSolution,
    pub lin: &'a LinearModel,
    pub poles: &'a Poles,
    pub evaluations: &'a [Option<AxisEvaluation>],
    pub labels: &'a [String],
    pub airfoil: Arc<dyn Airfoil>,
    pub setup: &'a HqSetup,
    pub trim_options: TrimOptions,
    pub linearize_options: LinearizeOptions,
    /// Which poles the baseline reports: the averaged ones' rows for every method, the
    /// Floquet exponents' for the finite-difference comparators.
    pub stability: Stability,
    /// The baseline's Floquet exponents and labels (when `stability` includes them).
    pub floquet: Option<(&'a FloquetExponents, &'a [String])>,
    pub floquet_options: FloquetOptions,
}

impl<'a> SensitivityInputs<'a> {
    /// The inputs from a pipeline run through the hq stage (`None` if it stopped earlier)
    /// with the baseline's pole labels.
    pub fn of_run(
        run: &'a BaselineRun,
        labels: &'a [String],
        floquet_labels: &'a [String],
        options: &PipelineOptions,
    ) -> Option<SensitivityInputs<'a>> {
        let model = run.model.as_ref()?;
        let linear = run.linear.as_ref()?;
        let (setup, evaluations) = run.hq.as_ref()?;
        Some(SensitivityInputs {
            heli: &model.heli,
            modes: &run.modes.as_ref()?.modes,
            sol: run.trim.as_ref()?,
            lin: &linear.lin,
            poles: &linear.poles,
            evaluations,
            labels,
            airfoil: model.airfoil.clone(),
            setup,
            trim_options: options.trim,
            linearize_options: options.linearize,
            stability: options.stability,
            floquet: run.floquet.as_ref().map(|f| (&f.exponents, floquet_labels)),
            floquet_options: options.floquet,
        })
    }
}

/// What the sensitivity step returns besides its rows.
pub struct SensitivityOutcome {
    /// The comparator failures (empty if none).
    pub failures: Vec<String>,
    /// Per axis of the hq setup, the switch margin and `smooth` (empty without an
    /// analytical method).
    pub fragility: Vec<AxisFragility>,
}

/// Pushes the sensitivity rows of one baseline; returns the comparator failures and the
/// switch margins of the `hq` rows.
pub fn push_sensitivity_rows(
    job: &BaselineJob<'_>,
    inputs: &SensitivityInputs<'_>,
    out: &mut BaselineOutput,
) -> Result<SensitivityOutcome, BaselineFailure> {
    let settings = &job.spec.sensitivities;
    let request = OutputRequest::parse(settings.outputs.as_deref())
        .expect("sensitivities.outputs validated with the spec");
    let b = job.baseline.index;
    let heli = inputs.heli;
    let poles = inputs.poles;
    let n_el = heli.blade.elements.len();

    // every property × element (semi-analytical and total)
    let params: Vec<DesignParameter> = settings
        .parameters
        .iter()
        .flat_map(|p| settings.analytical_parameters(property(*p), n_el))
        .collect();
    let readings: Vec<_> = inputs
        .evaluations
        .iter()
        .map(|e| {
            e.as_ref()
                .map(|e| e.evaluation.metrics.least_squares_reading)
        })
        .collect();
    let contexts: Vec<_> = inputs
        .evaluations
        .iter()
        .map(|e| e.as_ref().map(hq_context))
        .collect();
    let cfg = job.config;
    let condition = FlightCondition {
        speed_kt: cfg.flight.speed_kt,
        climb_rate_m_s: cfg.flight.climb_rate_m_s,
    };
    // the derivatives of both analytical methods first: the switch margins (and so the
    // `smooth` flag every sensitivity row carries) take the total ones where asked for
    let kernel = PoleDerivativeKernel::new(&poles.eigen);
    // a two-bladed rotor's averaged model is its constant-coefficient equivalent's, whose
    // trim is the rotor's (docs/model.md §5.5): the analytical methods differentiate it
    let equivalent = heli.constant_coefficient_equivalent();
    let analysed = equivalent.as_ref().unwrap_or(heli);
    // the transmission zeros among the switch candidates of the axes asked for whole:
    // outputs of the sensitivities like the poles (bilinear forms of the model's change)
    let zeros = zero_candidates(inputs, |axis| request.wants_whole_axis(axis));
    let forms: Vec<_> = zeros.iter().map(ZeroCandidate::form).collect();
    let semi = if settings
        .methods
        .contains(&SensitivityMethod::SemiAnalytical)
    {
        let sa = SemiAnalytical::new(analysed, inputs.sol, inputs.lin);
        let all = sa
            .derivatives_with_forms(&params, &kernel, &contexts, &forms)
            .map_err(BaselineFailure::error)?;
        Some((sa, all))
    } else {
        None
    };
    let total = if settings.methods.contains(&SensitivityMethod::Total) {
        // the uniform changes are included for the extrapolation
        let mut total_params = params.clone();
        for p in settings
            .parameters
            .iter()
            .filter(|_| !settings.extrapolation_steps.is_empty())
        {
            let u = DesignParameter::new(property(*p), 0);
            if !total_params.contains(&u) {
                total_params.push(u);
            }
        }
        // the route follows the outputs asked for (the switch margins' zeros among them)
        let options = TotalOptions::default();
        let total = TotalSensitivity::new(
            analysed,
            condition,
            inputs.trim_options,
            inputs.sol,
            inputs.lin,
            &total_params,
            options,
            &OnPool,
        )
        .map_err(BaselineFailure::error)?;
        // the trim rows need dy/dp: made first, the outputs' trim terms use
        // it rather than their trim adjoints
        if request.trim || request.power {
            total.trim_sensitivities();
        }
        // the cost of the trim and shape term follows the outputs asked for
        // (and the poles the switch margins of the axes asked for read)
        let asked: Vec<_> = contexts
            .iter()
            .zip(&inputs.setup.axes)
            .map(|(c, axis)| {
                c.clone()
                    .filter(|_| request.wants_axis_named(axis.as_str()))
            })
            .collect();
        let mut poles_asked: Vec<bool> = inputs
            .labels
            .iter()
            .map(|l| request.wants_pole(l))
            .collect();
        // (an axis' metrics asked for alone have no switch margins)
        for (e, axis) in inputs.evaluations.iter().zip(&inputs.setup.axes) {
            let Some(e) = e
                .as_ref()
                .filter(|_| request.wants_whole_axis(axis.as_str()))
            else {
                continue;
            };
            for c in &e.evaluation.metrics.switch_candidates {
                if let crate::hq::SwitchMeasure::Pole(l) = c.measure {
                    poles_asked[super::fragility::nearest_pole(inputs, l)] = true;
                }
            }
        }
        let metrics: Vec<_> = inputs
            .setup
            .axes
            .iter()
            .map(|axis| request.metrics_of(axis.as_str()).map(<[_]>::to_vec))
            .collect();
        let all = total
            .derivatives_with_forms(
                &kernel,
                &asked,
                &metrics,
                Some(&poles_asked),
                &forms,
                &OnPool,
            )
            .map_err(BaselineFailure::error)?;
        Some((total, total_params, all))
    } else {
        None
    };
    let fragility = match (&total, &semi) {
        (Some((_, _, all)), _) => axis_fragility(
            job,
            inputs,
            &all[..params.len()],
            "total",
            |axis| request.wants_whole_axis(axis),
            &zeros,
        ),
        (None, Some((_, all))) => axis_fragility(
            job,
            inputs,
            all,
            "semi_analytical",
            |axis| request.wants_whole_axis(axis),
            &zeros,
        ),
        (None, None) => Vec::new(),
    };
    // (axis, smooth): the sensitivity rows carry the `smooth` flag of their `hq` row
    let axes: Vec<(&str, bool)> = inputs
        .setup
        .axes
        .iter()
        .zip(inputs.evaluations)
        .enumerate()
        .map(|(a, (axis, e))| {
            let smooth = match fragility.get(a) {
                Some(f) => f.smooth,
                None => e.as_ref().is_none_or(|e| e.evaluation.metrics.smooth()),
            };
            (axis.as_str(), smooth)
        })
        .collect();
    if let Some((sa, all)) = &semi {
        for s in all {
            let extent = element_extent(heli, s.parameter);
            push_analytical_rows(
                b,
                "semi_analytical",
                extent,
                s,
                inputs,
                &axes,
                &readings,
                &request,
                out,
            );
        }
        if !settings.extrapolation_steps.is_empty() {
            for p in &settings.parameters {
                let param = DesignParameter::new(property(*p), 0);
                let d_a = sa.state_space_derivative(param).d_a;
                push_extrapolated_poles(
                    b,
                    "semi_analytical",
                    param,
                    &d_a,
                    inputs,
                    &settings.extrapolation_steps,
                    out,
                )
                .map_err(BaselineFailure::error)?;
            }
        }
    }

    // total: trim and modes moving with the design, plus the trim's own change
    if let Some((total, total_params, all)) = &total {
        for (k, s) in all.iter().enumerate().take(params.len()) {
            let extent = element_extent(heli, s.parameter);
            push_analytical_rows(
                b, "total", extent, s, inputs, &axes, &readings, &request, out,
            );
            if request.trim || request.power {
                push_trim_sensitivities(b, total, k, extent, s.value, out);
            }
        }
        if !settings.extrapolation_steps.is_empty() {
            for p in &settings.parameters {
                let param = DesignParameter::new(property(*p), 0);
                let k = total_params
                    .iter()
                    .position(|x| *x == param)
                    .expect("uniform change included");
                let d_a = total
                    .state_space_derivative(k)
                    .map_err(BaselineFailure::error)?
                    .d_a;
                push_extrapolated_poles(
                    b,
                    "total",
                    param,
                    &d_a,
                    inputs,
                    &settings.extrapolation_steps,
                    out,
                )
                .map_err(BaselineFailure::error)?;
            }
        }
    }

    // comparators
    let mut failures = Vec::new();
    let comparators: Vec<Comparator> = settings
        .methods
        .iter()
        .filter_map(|m| match m {
            SensitivityMethod::FdNoRetrim => Some(Comparator::NoRetrim),
            SensitivityMethod::FdRetrim => Some(Comparator::Retrim),
            SensitivityMethod::SemiAnalytical | SensitivityMethod::Total => None,
        })
        .collect();
    if comparators.is_empty() {
        return Ok(SensitivityOutcome {
            failures,
            fragility,
        });
    }
    let base = Baseline {
        config: cfg,
        heli,
        modes: inputs.modes,
        trim: inputs.sol,
        poles,
        airfoil: inputs.airfoil.clone(),
        condition,
        trim_options: inputs.trim_options,
        linearize_options: inputs.linearize_options,
        hq: inputs.setup,
    };
    for comparator in comparators {
        for p in &settings.parameters {
            for entry in &settings.fd_elements {
                let param = entry.parameter(property(*p));
                let e = param.element;
                for &h in &settings.fd_steps {
                    let floquet = inputs
                        .floquet
                        .map(|(exponents, _)| (exponents, inputs.floquet_options));
                    match fd_derivatives_with_floquet(&base, comparator, param, h, floquet) {
                        Ok((fd, d_floquet)) => push_fd(
                            b,
                            comparator,
                            param,
                            element_extent(heli, param),
                            h,
                            param.value(&heli.blade),
                            &fd,
                            d_floquet.as_deref(),
                            inputs,
                            &axes,
                            &request,
                            out,
                        ),
                        Err(err) => failures.push(format!(
                            "{} {} element {e} step {h:e}: {err}",
                            comparator.name(),
                            param.property.name()
                        )),
                    }
                }
            }
        }
    }
    Ok(SensitivityOutcome {
        failures,
        fragility,
    })
}

/// The poles of A + (∂A/∂p)Δ·p for every Δ of `steps` (Eq. 30-31), each
/// matched to the baseline pole it continues; ∂A/∂p of `method`.
#[allow(clippy::too_many_arguments)]
fn push_extrapolated_poles(
    b: usize,
    method: &str,
    param: DesignParameter,
    d_a: &faer::Mat<f64>,
    inputs: &SensitivityInputs<'_>,
    steps: &[f64],
    out: &mut BaselineOutput,
) -> Result<(), crate::linear::LinearError> {
    let heli = inputs.heli;
    let value = param.value(&heli.blade);
    let [r_start, r_end] = element_extent(heli, param);
    for &step in steps {
        let a = extrapolate_state_matrix(inputs.lin.a.as_ref(), d_a.as_ref(), step * value);
        let moved = Poles::new(
            a.as_ref(),
            &inputs.lin.layout,
            Frame::Multiblade,
            heli.omega,
        )?;
        let to_moved = match_poles(inputs.poles, &moved)?;
        let rows = out.rows(&table::EXTRAPOLATED_POLES);
        for (i, &k) in to_moved.iter().enumerate() {
            let pole = &moved.poles[k];
            rows.push(
                b,
                &[
                    Cell::I64(i as i64 + 1),
                    Cell::Str(&inputs.labels[i]),
                    Cell::Str(param.property.name()),
                    Cell::I64(0),
                    Cell::F64(r_start),
                    Cell::F64(r_end),
                    Cell::Str(method),
                    Cell::F64(step),
                    Cell::F64(value),
                    Cell::F64(pole.lambda.re),
                    Cell::F64(pole.lambda.im),
                    Cell::F64(pole.omega_rad_s),
                    Cell::F64(pole.omega_per_rev),
                    Cell::F64(pole.zeta),
                ],
            );
        }
    }
    Ok(())
}

/// Spanwise extent [r/R start, r/R end] of the elements a parameter moves:
/// element e (1-based) itself, a span's elements, or for element 0 the whole
/// blade.
fn element_extent(heli: &Helicopter, param: DesignParameter) -> [f64; 2] {
    let els = &heli.blade.elements;
    let (first, last) = match param.element {
        0 => (&els[0], &els[els.len() - 1]),
        e => (&els[e - 1], &els[param.last - 1]),
    };
    [
        first.x_start / heli.radius,
        (last.x_start + last.length) / heli.radius,
    ]
}

fn opt(x: Option<f64>) -> Cell<'static> {
    x.map_or(Cell::Null, Cell::F64)
}

#[allow(clippy::too_many_arguments)]
fn push_pole_rows(
    b: usize,
    method: &str,
    step: Option<f64>,
    param: DesignParameter,
    extent: [f64; 2],
    value: f64,
    d_lambda: &[c64],
    (poles, labels, stability): (&Poles, &[String], Stability),
    request: &OutputRequest,
    out: &mut BaselineOutput,
) {
    let rows = out.rows(&table::POLE_SENSITIVITIES);
    for (i, (pole, dl)) in poles.poles.iter().zip(d_lambda).enumerate() {
        if !request.wants_pole(&labels[i]) {
            continue;
        }
        let d = pole_derivative(pole.lambda, *dl, poles.omega_rotor);
        rows.push(
            b,
            &[
                Cell::I64(i as i64 + 1),
                Cell::Str(&labels[i]),
                Cell::Str(param.property.name()),
                Cell::I64(param.element as i64),
                Cell::I64(param.last as i64),
                Cell::F64(extent[0]),
                Cell::F64(extent[1]),
                Cell::Str(method),
                opt(step),
                Cell::F64(value),
                Cell::F64(dl.re),
                Cell::F64(dl.im),
                Cell::F64(d.d_omega_per_rev),
                Cell::F64(d.d_zeta),
                Cell::F64(value * dl.re),
                Cell::F64(value * dl.im),
                Cell::F64(value * d.d_omega_per_rev),
                Cell::F64(value * d.d_zeta),
                Cell::Str(stability.as_str()),
            ],
        );
    }
}

/// The metric derivatives of one axis in table order.
struct MetricDerivatives {
    omega_bw: Option<f64>,
    omega_bw_phase: Option<f64>,
    omega_bw_gain: Option<f64>,
    omega_180: Option<f64>,
    tau_p: Option<f64>,
    tau_p_two_point: Option<f64>,
    tau_p_least_squares: Option<f64>,
    distance: Option<f64>,
}

impl MetricDerivatives {
    /// Only `metrics` kept (None: all), the others null: the columns a
    /// request of some metrics of an axis writes.
    fn restricted(self, metrics: Option<&[HqMetric]>) -> Self {
        let Some(metrics) = metrics else { return self };
        let keep = |m: HqMetric, v: Option<f64>| v.filter(|_| metrics.contains(&m));
        MetricDerivatives {
            omega_bw: keep(HqMetric::OmegaBw, self.omega_bw),
            omega_bw_phase: keep(HqMetric::OmegaBwPhase, self.omega_bw_phase),
            omega_bw_gain: keep(HqMetric::OmegaBwGain, self.omega_bw_gain),
            omega_180: keep(HqMetric::Omega180, self.omega_180),
            tau_p: keep(HqMetric::TauP, self.tau_p),
            tau_p_two_point: keep(HqMetric::TauPTwoPoint, self.tau_p_two_point),
            tau_p_least_squares: keep(HqMetric::TauPLeastSquares, self.tau_p_least_squares),
            distance: keep(HqMetric::Distance, self.distance),
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn push_hq_row(
    b: usize,
    (axis, smooth): (&str, bool),
    method: &str,
    step: Option<f64>,
    param: DesignParameter,
    extent: [f64; 2],
    value: f64,
    m: &MetricDerivatives,
    out: &mut BaselineOutput,
) {
    let v = [
        m.omega_bw,
        m.omega_bw_phase,
        m.omega_bw_gain,
        m.omega_180,
        m.tau_p,
        m.tau_p_two_point,
        m.tau_p_least_squares,
        m.distance,
    ];
    let mut cells = vec![
        Cell::Str(axis),
        Cell::Str(param.property.name()),
        Cell::I64(param.element as i64),
        Cell::I64(param.last as i64),
        Cell::F64(extent[0]),
        Cell::F64(extent[1]),
        Cell::Str(method),
        opt(step),
        Cell::F64(value),
    ];
    cells.extend(v.iter().map(|x| opt(*x)));
    cells.extend(v.iter().map(|x| opt(x.map(|x| x * value))));
    cells.push(Cell::Bool(smooth));
    out.rows(&table::HQ_SENSITIVITIES).push(b, &cells);
}

/// The `pole_sensitivities` and `hq_sensitivities` rows of one parameter of an
/// analytical method (`semi_analytical` or `total`: no step).
#[allow(clippy::too_many_arguments)]
fn push_analytical_rows(
    b: usize,
    method: &str,
    extent: [f64; 2],
    s: &ParameterSensitivities,
    inputs: &SensitivityInputs<'_>,
    axes: &[(&str, bool)],
    readings: &[Option<LeastSquaresReading>],
    request: &OutputRequest,
    out: &mut BaselineOutput,
) {
    if inputs.stability.averaged() {
        push_pole_rows(
            b,
            method,
            None,
            s.parameter,
            extent,
            s.value,
            &s.d_lambda,
            (inputs.poles, inputs.labels, Stability::Averaged),
            request,
            out,
        );
    }
    for ((&(axis, smooth), d), reading) in axes.iter().zip(&s.hq).zip(readings) {
        let Some(d) = d else { continue };
        if !request.wants_axis_named(axis) {
            continue;
        }
        let ls = match reading {
            Some(LeastSquaresReading::HalfSlope) => d.d_tau_p_ls_half_slope,
            _ => d.d_tau_p_ls_fit_at_2w180,
        };
        let m = MetricDerivatives {
            omega_bw: d.d_omega_bw,
            omega_bw_phase: d.d_omega_bw_phase,
            omega_bw_gain: d.d_omega_bw_gain,
            omega_180: d.d_omega_180,
            tau_p: d.d_tau_p,
            tau_p_two_point: d.d_tau_p_two_point,
            tau_p_least_squares: ls,
            distance: d.d_distance,
        };
        let row = (axis, smooth);
        let m = m.restricted(request.metrics_of(axis));
        push_hq_row(b, row, method, None, s.parameter, extent, s.value, &m, out);
    }
}

#[allow(clippy::too_many_arguments)]
fn push_fd(
    b: usize,
    comparator: Comparator,
    param: DesignParameter,
    extent: [f64; 2],
    step: f64,
    value: f64,
    fd: &FdDerivatives,
    d_floquet: Option<&[c64]>,
    inputs: &SensitivityInputs<'_>,
    axes: &[(&str, bool)],
    request: &OutputRequest,
    out: &mut BaselineOutput,
) {
    let method = comparator.name();
    let averaged = inputs.stability.averaged().then_some((
        &fd.d_lambda[..],
        inputs.poles,
        inputs.labels,
        Stability::Averaged,
    ));
    let floquet = d_floquet
        .zip(inputs.floquet)
        .map(|(d, (e, labels))| (d, &e.poles, labels, Stability::Floquet));
    for (d, poles, labels, stability) in averaged.into_iter().chain(floquet) {
        let rows = (poles, labels, stability);
        push_pole_rows(
            b,
            method,
            Some(step),
            param,
            extent,
            value,
            d,
            rows,
            request,
            out,
        );
    }
    for (&axis, d) in axes.iter().zip(&fd.hq) {
        let Some(d) = d else { continue };
        if !request.wants_axis_named(axis.0) {
            continue;
        }
        let m = MetricDerivatives {
            omega_bw: d.omega_bw,
            omega_bw_phase: d.omega_bw_phase,
            omega_bw_gain: d.omega_bw_gain,
            omega_180: d.omega_180,
            tau_p: d.tau_p,
            tau_p_two_point: d.tau_p_two_point,
            tau_p_least_squares: d.tau_p_least_squares,
            distance: d.distance,
        }
        .restricted(request.metrics_of(axis.0));
        push_hq_row(b, axis, method, Some(step), param, extent, value, &m, out);
    }
}

/// One `trim_sensitivities` row: parameter `k` of `total`, p = `value`.
fn push_trim_sensitivities(
    b: usize,
    total: &TotalSensitivity,
    k: usize,
    extent: [f64; 2],
    value: f64,
    out: &mut BaselineOutput,
) {
    let t = total.trim_sensitivities();
    let param = total.parameters()[k];
    let dy = t.d_unknowns.col_as_slice(k);
    let (c, i, a) = (t.controls_index, t.inflow_index, t.attitude_index);
    let d = [
        dy[c],
        dy[c + 1],
        dy[c + 2],
        dy[c + 3],
        dy[a],
        dy[a + 1],
        dy[i],
        dy[i + 1],
        dy[i + 2],
        t.d_power[k],
    ];
    let mut cells = vec![
        Cell::Str(param.property.name()),
        Cell::I64(param.element as i64),
        Cell::I64(param.last as i64),
        Cell::F64(extent[0]),
        Cell::F64(extent[1]),
        Cell::F64(value),
    ];
    cells.extend(d.iter().map(|x| Cell::F64(*x)));
    cells.extend(d.iter().map(|x| Cell::F64(x * value)));
    out.rows(&table::TRIM_SENSITIVITIES).push(b, &cells);
}

/// The independent loops of the physics on the rayon pool the sweep runs
/// on (`crate::independent`): a worker that has no baseline left (the end of a
/// shard, a single-baseline run) takes some of them over. The results come
/// back in index order, so they do not depend on the thread count. Inside
/// `ThreadPool::install` it uses that pool (the benchmarks do).
#[derive(Debug, Clone, Copy, Default)]
pub struct OnPool;

impl Independent for OnPool {
    fn map<T, F>(&self, count: usize, f: F) -> Vec<T>
    where
        T: Send,
        F: Fn(usize) -> T + Sync,
    {
        use rayon::prelude::*;
        (0..count).into_par_iter().map(&f).collect()
    }
}
