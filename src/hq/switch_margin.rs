//! How far a design is from the switches of its ADS-33 metrics, in design units
//! (docs/model.md §6.1, "Switch margins").
//!
//! Each switch a metric can jump or kink at is a signed distance s that changes sign there
//! ([`SwitchCandidate`], listed by [`super::hq_metrics`] whatever its fixed margin):
//! * `gain_phase`: s = ω_BW,gain − ω_BW,phase (the limiting bandwidth changes: a kink);
//! * `fit_rule`: s = phase nonlinearity − 5° (τp changes formula: a jump);
//! * `crossing`: s = Φ(ω_e) − (−135° or −180°) at a local phase extremum ω_e, or
//!   ln|G(ω_e)| − (ln|G(ω180)| + 6 dB) at a local gain extremum below ω180 (a crossing
//!   appears or disappears: a jump); the nearest extremum of each kind among those the
//!   `crossing` flag finds (within its margin);
//! * `branch`: s = Re λ of a pole or zero with ζ < 0.05 between the search start and 2ω180
//!   (its crossing of the imaginary axis turns the phase above it by 360°: a jump).
//!
//! With ∂s/∂p of a design parameter p (from the sensitivities: the metric derivatives for
//! the first three, dλ/dp of a pole, [`ZeroSensitivity`] for a zero) the first-order
//! relative change of p that reaches the switch is Δ = −s/(p·∂s/∂p). The margin is the Δ
//! of smallest |Δ| over the candidates and the parameters ([`nearest_switch`]); a design
//! is `smooth` when no switch lies within the sweep's own step along any design direction
//! it varies ([`switch_within`]), or, where it varies none, within
//! [`DEFAULT_SWITCH_STEP`] of every parameter.

use faer::{Mat, MatRef, c64};

use super::metrics::Switch;
use super::sensitivity::HqMetricDerivatives;

/// The relative step of every parameter that `smooth` is judged on when the sweep varies
/// no design dimension (a single design, the Python `analyze`): ±10 %, the paper's step.
pub const DEFAULT_SWITCH_STEP: f64 = 0.1;

/// What the distance to a switch measures (see the module header).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SwitchMeasure {
    /// s = ω_BW,gain − ω_BW,phase [rad/s] (`gain_phase`).
    BandwidthGap,
    /// s = nonlinearity − threshold [deg]; the largest deviation from the chord is at fit
    /// node `node`, on the side `sign` (`fit_rule`).
    Nonlinearity {
        /// Fit node index.
        node: usize,
        /// Sign of Φ − chord there.
        sign: f64,
    },
    /// s = Φ(ω_e) − level [rad] at a local extremum of the phase (`crossing`).
    PhaseExtremum {
        /// ω_e [rad/s].
        omega: f64,
    },
    /// s = ln|G(ω_e)| − ln|G(ω180)| − ln 10^0.3 at a local extremum of the gain (`crossing`).
    GainExtremum {
        /// ω_e [rad/s].
        omega: f64,
    },
    /// s = Re λ [rad/s] of a pole (`branch`).
    Pole(c64),
    /// s = Re z [rad/s] of a transmission zero (`branch`).
    Zero(c64),
}

/// A switch the metrics could reach and the signed distance to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchCandidate {
    /// The switch (`near_switch` spelling).
    pub switch: Switch,
    /// What the distance measures.
    pub measure: SwitchMeasure,
    /// s, in the measure's unit; the switch is at s = 0.
    pub distance: f64,
}

impl SwitchCandidate {
    /// ∂s/∂p of one parameter from its metric derivatives `d` and, for a pole or zero, its
    /// derivative dλ/dp (`root_rate`). None where a needed derivative is missing.
    pub fn rate(&self, d: &HqMetricDerivatives, root_rate: Option<c64>) -> Option<f64> {
        match self.measure {
            SwitchMeasure::BandwidthGap => Some(d.d_omega_bw_gain? - d.d_omega_bw_phase?),
            SwitchMeasure::Nonlinearity { .. } => d.d_phase_nonlinearity_deg,
            SwitchMeasure::PhaseExtremum { .. } => d.d_phase_extremum,
            SwitchMeasure::GainExtremum { .. } => d.d_gain_extremum,
            SwitchMeasure::Pole(_) | SwitchMeasure::Zero(_) => root_rate.map(|r| r.re),
        }
    }

    /// The first-order relative change Δ of a parameter of value p with ∂s/∂p = `rate` that
    /// brings s to zero: −s/(p·rate); None when it does not move s.
    pub fn relative_change(&self, value: f64, rate: f64) -> Option<f64> {
        let delta = -self.distance / (value * rate);
        delta.is_finite().then_some(delta)
    }
}

/// The derivative of a transmission zero z of G(s) = c(sI − A)⁻¹b + d: G(z(p), p) = 0
/// gives dz/dp = −G_p/G_s = (yᵀ∂A x + yᵀ∂b)/(yᵀx), with x = (zI − A)⁻¹b and
/// yᵀ = c(zI − A)⁻¹ (Eq. 3 at the complex frequency z; c and d do not depend on p).
#[derive(Debug, Clone)]
pub struct ZeroSensitivity {
    x: Vec<c64>,
    y: Vec<c64>,
    yx: c64,
}

impl ZeroSensitivity {
    /// Solves for x and y at the zero `z` of the channel (A, b, c).
    pub fn new(a: MatRef<'_, f64>, b: &[f64], c: &[f64], z: c64) -> Self {
        use faer::linalg::solvers::Solve;
        let n = a.nrows();
        let shifted = Mat::<c64>::from_fn(n, n, |i, j| {
            let diag = if i == j { z } else { c64::new(0.0, 0.0) };
            diag - c64::new(a[(i, j)], 0.0)
        });
        let lu = shifted.partial_piv_lu();
        let x = lu.solve(Mat::<c64>::from_fn(n, 1, |i, _| c64::new(b[i], 0.0)));
        let y = lu.solve_transpose(Mat::<c64>::from_fn(n, 1, |i, _| c64::new(c[i], 0.0)));
        let x: Vec<c64> = (0..n).map(|i| x[(i, 0)]).collect();
        let y: Vec<c64> = (0..n).map(|i| y[(i, 0)]).collect();
        let yx = x.iter().zip(&y).map(|(x, y)| x * y).sum();
        ZeroSensitivity { x, y, yx }
    }

    /// The vectors of dz/dp = aᵀ(∂A b + ∂b): a = y/(yᵀx) and b = x (an adjoint
    /// output, `crate::sensitivity::BilinearForm`).
    pub fn form_vectors(&self) -> (Vec<c64>, Vec<c64>) {
        (self.y.iter().map(|y| y / self.yx).collect(), self.x.clone())
    }

    /// dz/dp for ∂A/∂p = `d_a` and ∂b/∂p = `d_b`.
    pub fn rate(&self, d_a: MatRef<'_, f64>, d_b: &[f64]) -> c64 {
        let mut num = c64::new(0.0, 0.0);
        for (i, yi) in self.y.iter().enumerate() {
            let mut row = c64::new(d_b[i], 0.0);
            for (j, xj) in self.x.iter().enumerate() {
                row += xj * d_a[(i, j)];
            }
            num += yi * row;
        }
        num / self.yx
    }
}

/// The nearest switch of one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchMargin {
    /// The signed first-order relative change of the parameter that reaches the switch.
    pub relative: f64,
    /// Which switch.
    pub switch: Switch,
    /// Index of the parameter (in the caller's order).
    pub parameter: usize,
}

/// The switch reached by the smallest relative change of a single parameter:
/// `rates[c][k]` = ∂s_c/∂p_k of candidate c (None: unknown), `values[k]` = p_k.
pub fn nearest_switch(
    candidates: &[SwitchCandidate],
    rates: &[Vec<Option<f64>>],
    values: &[f64],
) -> Option<SwitchMargin> {
    let mut best: Option<SwitchMargin> = None;
    for (c, row) in candidates.iter().zip(rates) {
        for (k, (r, p)) in row.iter().zip(values).enumerate() {
            let Some(delta) = r.and_then(|r| c.relative_change(*p, r)) else {
                continue;
            };
            if best.is_none_or(|b| delta.abs() < b.relative.abs()) {
                best = Some(SwitchMargin {
                    relative: delta,
                    switch: c.switch,
                    parameter: k,
                });
            }
        }
    }
    best
}

/// A direction the sweep steps along from this design: the relative change of a scale that
/// multiplies the parameters `parameters` together (∂/∂ln(scale) = Σ_k p_k ∂/∂p_k), and the
/// relative distances to the neighbouring designs along it (`up` > 0, `down` < 0; None at
/// the end of the grid).
#[derive(Debug, Clone, PartialEq)]
pub struct DesignStep {
    /// Indices of the parameters the scale multiplies.
    pub parameters: Vec<usize>,
    /// v_next/v − 1.
    pub up: Option<f64>,
    /// v_previous/v − 1.
    pub down: Option<f64>,
}

impl DesignStep {
    /// Every parameter alone, ±`step` (the rule where the sweep varies no design).
    pub fn each_parameter(count: usize, step: f64) -> Vec<DesignStep> {
        (0..count)
            .map(|k| DesignStep {
                parameters: vec![k],
                up: Some(step),
                down: Some(-step),
            })
            .collect()
    }
}

impl DesignStep {
    /// ∂s/∂ln(scale) = Σ_k p_k ∂s/∂p_k of one candidate's `rates` row (None: one unknown).
    fn rate(&self, row: &[Option<f64>], values: &[f64]) -> Option<f64> {
        self.parameters
            .iter()
            .map(|&k| row[k].map(|r| r * values[k]))
            .sum()
    }
}

/// The switch reached by the smallest relative change of one of the design scales `steps`:
/// (Δ, switch, index of the step).
pub fn nearest_along(
    candidates: &[SwitchCandidate],
    rates: &[Vec<Option<f64>>],
    values: &[f64],
    steps: &[DesignStep],
) -> Option<(f64, Switch, usize)> {
    let mut best: Option<(f64, Switch, usize)> = None;
    for (c, row) in candidates.iter().zip(rates) {
        for (i, step) in steps.iter().enumerate() {
            let Some(delta) = step
                .rate(row, values)
                .and_then(|r| c.relative_change(1.0, r))
            else {
                continue;
            };
            if best.is_none_or(|b| delta.abs() < b.0.abs()) {
                best = Some((delta, c.switch, i));
            }
        }
    }
    best
}

/// Whether a switch lies within a step: along each direction the first-order change
/// Δ = −s/Σ_k p_k ∂s/∂p_k reaches a candidate at or before the neighbour on its side. A
/// candidate with an unknown rate along a direction counts as reached (the safe side).
pub fn switch_within(
    candidates: &[SwitchCandidate],
    rates: &[Vec<Option<f64>>],
    values: &[f64],
    steps: &[DesignStep],
) -> bool {
    candidates.iter().zip(rates).any(|(c, row)| {
        steps.iter().any(|step| {
            let Some(rate) = step.rate(row, values) else {
                return true;
            };
            match c.relative_change(1.0, rate) {
                Some(0.0) => true,
                Some(delta) if delta > 0.0 => step.up.is_some_and(|u| delta <= u),
                Some(delta) => step.down.is_some_and(|d| delta >= d),
                None => false,
            }
        })
    })
}
