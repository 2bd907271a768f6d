//! The switch margins of a baseline's `hq` rows from its sensitivities
//! ([`crate::hq::switch_margin`]): ∂s/∂p of every switch candidate of every axis for every
//! sensitivity parameter (a transmission zero's as an output of the sensitivities,
//! [`ZeroCandidate`]), the nearest switch (`switch_margin_*` columns), and `smooth`
//! judged on the sweep's own design steps (the neighbouring values of every design scale
//! the spec varies; [`DEFAULT_SWITCH_STEP`] of every parameter where it varies none).
use super::analysis::BaselineJob;
use super::sensitivities::SensitivityInputs;
use crate::blade::structure::StiffnessProperty;
use crate::hq::{
    DEFAULT_SWITCH_STEP, DesignStep, SwitchMeasure, ZeroSensitivity, attitude_channel,
    attitude_input_sign, nearest_along, nearest_switch, switch_within,
};
use crate::sensitivity::{BilinearForm, DesignParameter, ParameterSensitivities};
use faer::c64;

/// The switch margin of one axis and its `smooth` flag.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisFragility {
    /// (relative change, switch, parameter, method) of the nearest switch.
    pub margin: Option<(f64, &'static str, DesignParameter, &'static str)>,
    /// (relative change, design column) of the nearest switch along the sweep's scales.
    pub scale_margin: Option<(f64, String)>,
    /// No switch within the sweep's step.
    pub smooth: bool,
}

impl AxisFragility {
    /// Sets the switch margin columns and `smooth` of an `hq` row.
    pub fn apply(&self, row: &mut crate::hq::HqRow) {
        row.smooth = self.smooth;
        if let Some((relative, switch, parameter, method)) = self.margin {
            row.switch_margin_rel = Some(relative);
            row.switch_margin_switch = Some(switch.into());
            row.switch_margin_parameter = Some(parameter.property.name().into());
            row.switch_margin_element = Some(parameter.element as i64);
            row.switch_margin_method = Some(method.into());
        }
        if let Some((relative, scale)) = &self.scale_margin {
            row.switch_margin_design_rel = Some(*relative);
            row.switch_margin_design = Some(scale.clone());
        }
    }
}

/// A transmission zero among the switch candidates of an axis whose derivatives are
/// asked for ([`zero_candidates`]): where it is, and its derivative as a bilinear form
/// of the model's change, which the sensitivities compute beside the poles
/// ([`crate::sensitivity::ParameterSensitivities::d_forms`]).
#[derive(Debug, Clone)]
pub struct ZeroCandidate {
    /// Axis (of the hq setup) and switch candidate of that axis.
    pub axis: usize,
    pub candidate: usize,
    pub zero: ZeroSensitivity,
    /// The channel's input and its sign: ∂b = sign·∂B e_input.
    input: usize,
    sign: f64,
}

impl ZeroCandidate {
    /// dz/dp = aᵀ ∂A b + sign·aᵀ ∂B e_input as an output of the sensitivities.
    pub fn form(&self) -> BilinearForm {
        let (a, b) = self.zero.form_vectors();
        BilinearForm::new(&a, &b, Some((self.input, self.sign)))
    }
}

/// The transmission zeros among the switch candidates of the axes `wanted` asks for
/// (by axis name), in axis and candidate order.
pub fn zero_candidates(
    inputs: &SensitivityInputs<'_>,
    wanted: impl Fn(&str) -> bool,
) -> Vec<ZeroCandidate> {
    let lin = inputs.lin;
    let n = lin.a.nrows();
    let mut zeros = Vec::new();
    for (a, axis) in inputs.setup.axes.iter().enumerate() {
        let Some(e) = inputs.evaluations[a]
            .as_ref()
            .filter(|_| wanted(axis.as_str()))
        else {
            continue;
        };
        let (input, output) = attitude_channel(*axis);
        let sign = attitude_input_sign(input);
        let b: Vec<f64> = (0..n).map(|i| sign * lin.b[(i, input)]).collect();
        let c: Vec<f64> = (0..n).map(|i| f64::from(i == output)).collect();
        for (ci, cand) in e.evaluation.metrics.switch_candidates.iter().enumerate() {
            if let SwitchMeasure::Zero(z) = cand.measure {
                zeros.push(ZeroCandidate {
                    axis: a,
                    candidate: ci,
                    zero: ZeroSensitivity::new(lin.a.as_ref(), &b, &c, z),
                    input,
                    sign,
                });
            }
        }
    }
    zeros
}

/// The fragility of every axis of `inputs` whose derivatives are asked for
/// (`wanted`, by axis name; the others keep their rows' own `smooth` and no
/// margin) from the derivatives `all` of the parameters (`method`: total or
/// semi_analytical), whose [`d_forms`](crate::sensitivity::ParameterSensitivities::d_forms)
/// are the rates of the transmission zeros `zeros` (made by [`zero_candidates`]
/// with the same `wanted`).
pub fn axis_fragility(
    job: &BaselineJob<'_>,
    inputs: &SensitivityInputs<'_>,
    all: &[ParameterSensitivities],
    method: &'static str,
    wanted: impl Fn(&str) -> bool,
    zeros: &[ZeroCandidate],
) -> Vec<AxisFragility> {
    let params: Vec<DesignParameter> = all.iter().map(|s| s.parameter).collect();
    let values: Vec<f64> = all.iter().map(|s| s.value).collect();
    let (names, scales) = design_steps(job, &params, inputs.heli.blade.elements.len());
    let steps = if scales.is_empty() {
        DesignStep::each_parameter(params.len(), DEFAULT_SWITCH_STEP)
    } else {
        scales.clone()
    };
    inputs
        .setup
        .axes
        .iter()
        .enumerate()
        .map(|(a, &axis)| {
            let Some(e) = &inputs.evaluations[a] else {
                return AxisFragility {
                    margin: None,
                    scale_margin: None,
                    smooth: true,
                };
            };
            if !wanted(axis.as_str()) {
                return AxisFragility {
                    margin: None,
                    scale_margin: None,
                    smooth: e.evaluation.metrics.smooth(),
                };
            }
            let candidates = &e.evaluation.metrics.switch_candidates;
            let rates: Vec<Vec<Option<f64>>> = candidates
                .iter()
                .enumerate()
                .map(|(ci, c)| {
                    // the candidate's root among the poles or the forms, found once
                    let (pole, form) = match c.measure {
                        SwitchMeasure::Pole(l) => (Some(nearest_pole(inputs, l)), None),
                        SwitchMeasure::Zero(_) => (
                            None,
                            zeros.iter().position(|z| z.axis == a && z.candidate == ci),
                        ),
                        _ => (None, None),
                    };
                    let root = |k: usize| match (pole, form) {
                        (Some(i), _) => Some(all[k].d_lambda[i]),
                        (_, Some(z)) => all[k].d_forms.get(z).copied(),
                        _ => None,
                    };
                    (0..all.len())
                        .map(|k| c.rate(all[k].hq[a].as_ref()?, root(k)))
                        .collect()
                })
                .collect();
            let margin = nearest_switch(candidates, &rates, &values)
                .map(|m| (m.relative, m.switch.as_str(), params[m.parameter], method));
            let scale_margin = nearest_along(candidates, &rates, &values, &scales)
                .map(|(delta, _, i)| (delta, names[i].clone()));
            AxisFragility {
                margin,
                scale_margin,
                smooth: !switch_within(candidates, &rates, &values, &steps),
            }
        })
        .collect()
}

/// The baseline pole nearest λ (the channel's poles are the eigenvalues of A).
pub(super) fn nearest_pole(inputs: &SensitivityInputs<'_>, l: c64) -> usize {
    inputs
        .poles
        .poles
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1.lambda - l).norm().total_cmp(&(b.1.lambda - l).norm()))
        .map_or(0, |(i, _)| i)
}

/// The design directions the sweep steps along from this baseline, with their design
/// columns: every design scale the spec varies (whole-blade and station-block GJ, EI_flap,
/// EI_lag) with the relative distances to the neighbouring values; the parameters it
/// multiplies are the elements it covers (or, for a whole-blade scale without every
/// element among the parameters, the uniform change). Empty where the spec varies none.
fn design_steps(
    job: &BaselineJob<'_>,
    params: &[DesignParameter],
    n_elements: usize,
) -> (Vec<String>, Vec<DesignStep>) {
    use StiffnessProperty::{EiFlap, EiLag, Gj};
    let design = &job.spec.design;
    let base = job.baseline;
    let all: Vec<usize> = (1..=n_elements).collect();
    // (design column, property, elements it multiplies, its values, this design's value)
    type Dimension<'a> = (String, StiffnessProperty, &'a [usize], &'a [f64], f64);
    let mut dims: Vec<Dimension<'_>> = vec![
        ("gj_scale".into(), Gj, &all, &design.gj_scale, base.gj_scale),
        (
            "ei_flap_scale".into(),
            EiFlap,
            &all,
            &design.ei_flap_scale,
            base.ei_flap_scale,
        ),
        (
            "ei_lag_scale".into(),
            EiLag,
            &all,
            &design.ei_lag_scale,
            base.ei_lag_scale,
        ),
    ];
    for (b, (block, scales)) in design.stations.iter().zip(&base.stations).enumerate() {
        let e = &block.elements;
        let name = |p: &str| format!("station{}_{p}_scale", b + 1);
        dims.push((name("gj"), Gj, e, &block.gj_scale, scales[0]));
        dims.push((name("ei_flap"), EiFlap, e, &block.ei_flap_scale, scales[1]));
        dims.push((name("ei_lag"), EiLag, e, &block.ei_lag_scale, scales[2]));
    }
    let index = |p: StiffnessProperty, e: usize| {
        params.iter().position(|q| *q == DesignParameter::new(p, e))
    };
    let (mut names, mut steps) = (Vec::new(), Vec::new());
    for (name, property, elements, values, value) in dims {
        if values.len() < 2 {
            continue;
        }
        let parameters: Option<Vec<usize>> = elements.iter().map(|&e| index(property, e)).collect();
        let parameters = match parameters {
            Some(p) => p,
            None if elements.len() == n_elements => match index(property, 0) {
                Some(k) => vec![k],
                None => continue,
            },
            None => continue,
        };
        let up = values
            .iter()
            .filter(|v| **v > value)
            .copied()
            .reduce(f64::min);
        let down = values
            .iter()
            .filter(|v| **v < value)
            .copied()
            .reduce(f64::max);
        names.push(name);
        steps.push(DesignStep {
            parameters,
            up: up.map(|v| v / value - 1.0),
            down: down.map(|v| v / value - 1.0),
        });
    }
    (names, steps)
}
