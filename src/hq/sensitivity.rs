//! Derivatives of the ADS-33 metrics with respect to a design parameter p from ∂G/∂p
//! (paper Eq. 3) at the few frequencies the metrics depend on, and of the distance D (Eq. 6).
//!
//! * Crossing frequencies by the implicit function theorem: Φ(ω*(p), p) = target gives
//!   ∂ω*/∂p = −(∂Φ/∂p)/(∂Φ/∂ω), with ∂Φ/∂x = Im((∂G/∂x)/G) and ∂ln|G|/∂x = Re((∂G/∂x)/G).
//! * Gain bandwidth: ln|G(ω_g)| = ln|G(ω180)| + ln(10^0.3), so
//!   ∂ω_g/∂p = [L_p(ω180) + L_ω(ω180)·∂ω180/∂p − L_p(ω_g)] / L_ω(ω_g).
//! * Two-point τp = −(Φ(2ω180) + π)/(2ω180): differentiated with the 2ω180 shift.
//! * Least-squares τp: the fit q = Gram⁻¹ ∫₀¹ [1, s]ᵀ Φ(ω180(1 + s)) ds (Gauss–Legendre) is
//!   differentiated under the integral: ∂Φ_j = Φ_p(ω_j) + Φ_ω(ω_j)(1 + s_j)·∂ω180/∂p.
//! * D: Eq. 6 via [`BoundaryDistance::derivative`].
//! * The distances to the switches ([`super::switch_margin`]): the phase nonlinearity at its
//!   largest node j, ∂|Φ_j − chord_j| = ±(∂Φ_j − s_j·∂Φ(2ω180)); an extremum of the phase
//!   (of the gain) at ω_e moves by Φ_p(ω_e) (L_p(ω_e)) alone, its slope being zero there.
//!
//! The state-space path ([`HqSensitivityContext`]) stores x = (iωI − A)⁻¹b and
//! y = (iωI − A)⁻ᵀcᵀ at those frequencies once per baseline; each parameter then costs two real
//! n×n by n×K products: ∂G/∂p = yᵀ(∂A/∂p)x + yᵀ(∂B/∂p)_col (Eq. 3).

use faer::{Mat, MatRef, c64};

use super::boundary::BoundaryDistance;
use super::metrics::{
    BandwidthLimit, HqMetrics, LeastSquaresReading, PhaseFit, phase_and_log_gain_rates,
};
use super::response::{ChannelModel, FrequencyResponse};
use super::switch_margin::SwitchMeasure;

const PI: f64 = std::f64::consts::PI;

/// The frequencies [rad/s] at which ∂G/∂p is needed, with the role of each.
#[derive(Debug, Clone)]
pub struct SensitivityPlan {
    /// Frequencies.
    pub frequencies: Vec<f64>,
    i180: Option<usize>,
    iphase: Option<usize>,
    igain: Option<usize>,
    i2w: Option<usize>,
    ifit: Option<usize>,
    /// The nearest phase and gain extrema of the `crossing` switch.
    iphase_extremum: Option<usize>,
    igain_extremum: Option<usize>,
}

impl SensitivityPlan {
    /// The plan for these metrics: ω180, ω_BW,phase, ω_BW,gain, 2ω180, the fit nodes and
    /// the nearest phase and gain extrema of the `crossing` switch.
    pub fn new(m: &HqMetrics) -> Self {
        let mut f = Vec::new();
        let push = |w: Option<f64>, f: &mut Vec<f64>| {
            w.map(|w| {
                f.push(w);
                f.len() - 1
            })
        };
        let i180 = push(m.omega_180, &mut f);
        let iphase = push(m.omega_bw_phase, &mut f);
        let igain = push(m.omega_bw_gain, &mut f);
        let i2w = push(m.omega_180.map(|w| 2.0 * w), &mut f);
        let ifit = m.omega_180.map(|w| {
            let start = f.len();
            f.extend(m.fit_rule.iter().map(|(s, _)| w * (1.0 + s)));
            start
        });
        let nearest = |gain: bool| {
            m.switch_candidates
                .iter()
                .filter_map(|c| match (c.measure, gain) {
                    (SwitchMeasure::PhaseExtremum { omega }, false)
                    | (SwitchMeasure::GainExtremum { omega }, true) => {
                        Some((c.distance.abs(), omega))
                    }
                    _ => None,
                })
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, w)| w)
        };
        let iphase_extremum = push(nearest(false), &mut f);
        let igain_extremum = push(nearest(true), &mut f);
        SensitivityPlan {
            frequencies: f,
            i180,
            iphase,
            igain,
            i2w,
            ifit,
            iphase_extremum,
            igain_extremum,
        }
    }
}

/// One metric of an axis whose derivative can be asked for alone
/// (`[sensitivities] outputs = ["hq.pitch.distance"]`): the stems of the
/// `hq_sensitivities` columns `d_<stem>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum HqMetric {
    OmegaBw,
    OmegaBwPhase,
    OmegaBwGain,
    Omega180,
    TauP,
    TauPTwoPoint,
    TauPLeastSquares,
    Distance,
}

impl HqMetric {
    pub const ALL: [HqMetric; 8] = [
        HqMetric::OmegaBw,
        HqMetric::OmegaBwPhase,
        HqMetric::OmegaBwGain,
        HqMetric::Omega180,
        HqMetric::TauP,
        HqMetric::TauPTwoPoint,
        HqMetric::TauPLeastSquares,
        HqMetric::Distance,
    ];

    /// The stem of its `d_<stem>` column.
    pub fn name(self) -> &'static str {
        match self {
            HqMetric::OmegaBw => "omega_bw",
            HqMetric::OmegaBwPhase => "omega_bw_phase",
            HqMetric::OmegaBwGain => "omega_bw_gain",
            HqMetric::Omega180 => "omega_180",
            HqMetric::TauP => "tau_p",
            HqMetric::TauPTwoPoint => "tau_p_two_point",
            HqMetric::TauPLeastSquares => "tau_p_least_squares",
            HqMetric::Distance => "distance",
        }
    }

    /// The metric of a stem.
    pub fn parse(stem: &str) -> Option<HqMetric> {
        HqMetric::ALL.into_iter().find(|m| m.name() == stem)
    }

    /// The fields of [`HqMetricDerivatives`] that carry it (the least-squares
    /// phase delay: both readings, the row picks one).
    fn fields(self, d: &mut HqMetricDerivatives) -> Vec<&mut Option<f64>> {
        match self {
            HqMetric::OmegaBw => vec![&mut d.d_omega_bw],
            HqMetric::OmegaBwPhase => vec![&mut d.d_omega_bw_phase],
            HqMetric::OmegaBwGain => vec![&mut d.d_omega_bw_gain],
            HqMetric::Omega180 => vec![&mut d.d_omega_180],
            HqMetric::TauP => vec![&mut d.d_tau_p],
            HqMetric::TauPTwoPoint => vec![&mut d.d_tau_p_two_point],
            HqMetric::TauPLeastSquares => {
                vec![&mut d.d_tau_p_ls_fit_at_2w180, &mut d.d_tau_p_ls_half_slope]
            }
            HqMetric::Distance => vec![&mut d.d_distance],
        }
    }
}

/// Derivatives of the metrics with respect to one parameter (None where the metric is missing).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HqMetricDerivatives {
    /// ∂ω180/∂p.
    pub d_omega_180: Option<f64>,
    /// ∂ω_BW,phase/∂p.
    pub d_omega_bw_phase: Option<f64>,
    /// ∂ω_BW,gain/∂p.
    pub d_omega_bw_gain: Option<f64>,
    /// ∂ω_BW/∂p (of the limiting bandwidth).
    pub d_omega_bw: Option<f64>,
    /// ∂τp/∂p of the branch and reading the metrics used.
    pub d_tau_p: Option<f64>,
    /// ∂τp/∂p, two-point formula.
    pub d_tau_p_two_point: Option<f64>,
    /// ∂τp/∂p, least squares reading (i).
    pub d_tau_p_ls_fit_at_2w180: Option<f64>,
    /// ∂τp/∂p, least squares reading (ii).
    pub d_tau_p_ls_half_slope: Option<f64>,
    /// ∂D/∂p (Eq. 6), when a distance was given.
    pub d_distance: Option<f64>,
    /// ∂(phase nonlinearity)/∂p [deg] (the `fit_rule` switch; None unless the rule is `Auto`).
    pub d_phase_nonlinearity_deg: Option<f64>,
    /// ∂Φ(ω_e)/∂p [rad] at the nearest phase extremum of the `crossing` switch.
    pub d_phase_extremum: Option<f64>,
    /// ∂/∂p of ln|G(ω_e)| − ln|G(ω180)| at the nearest gain extremum of the `crossing` switch.
    pub d_gain_extremum: Option<f64>,
}

impl HqMetricDerivatives {
    /// Every field, in the order declared.
    pub fn values(&self) -> [Option<f64>; 12] {
        [
            self.d_omega_180,
            self.d_omega_bw_phase,
            self.d_omega_bw_gain,
            self.d_omega_bw,
            self.d_tau_p,
            self.d_tau_p_two_point,
            self.d_tau_p_ls_fit_at_2w180,
            self.d_tau_p_ls_half_slope,
            self.d_distance,
            self.d_phase_nonlinearity_deg,
            self.d_phase_extremum,
            self.d_gain_extremum,
        ]
    }

    /// The derivatives of `metrics` kept, every other field None (the
    /// switch measures' too): what a request of those metrics writes.
    pub fn keep_only(&mut self, metrics: &[HqMetric]) {
        let mut kept = HqMetricDerivatives::default();
        for m in metrics {
            for (to, from) in m.fields(&mut kept).into_iter().zip(m.fields(self)) {
                *to = *from;
            }
        }
        *self = kept;
    }
}

/// Metric derivatives from samples at `plan.frequencies`: G, dG/dω and ∂G/∂p.
pub fn metric_derivatives_from_samples(
    m: &HqMetrics,
    plan: &SensitivityPlan,
    g: &[c64],
    g_omega: &[c64],
    dg: &[c64],
    distance: Option<&BoundaryDistance>,
) -> HqMetricDerivatives {
    // (Φ_p, L_p, Φ_ω, L_ω) at plan index k.
    let rates = |k: usize| {
        let (pp, lp) = phase_and_log_gain_rates(g[k], dg[k]);
        let (pw, lw) = phase_and_log_gain_rates(g[k], g_omega[k]);
        (pp, lp, pw, lw)
    };
    let lp_at = |k: usize| phase_and_log_gain_rates(g[k], dg[k]).1;
    let mut out = HqMetricDerivatives {
        d_omega_bw_phase: plan.iphase.map(|k| {
            let (pp, _, pw, _) = rates(k);
            -pp / pw
        }),
        d_phase_extremum: plan
            .iphase_extremum
            .map(|k| phase_and_log_gain_rates(g[k], dg[k]).0),
        ..Default::default()
    };
    if let Some(k180) = plan.i180 {
        let (pp, lp180, pw, lw180) = rates(k180);
        let dw180 = -pp / pw;
        out.d_omega_180 = Some(dw180);
        out.d_omega_bw_gain = plan.igain.map(|kg| {
            let (_, lpg, _, lwg) = rates(kg);
            (lp180 + lw180 * dw180 - lpg) / lwg
        });
        let a = m.omega_180.expect("plan has ω180");
        let b = 2.0 * a;
        let db = 2.0 * dw180;
        if let (Some(k2), Some(pb)) = (plan.i2w, m.phase_2w180) {
            let (pp2, _, pw2, _) = rates(k2);
            out.d_tau_p_two_point = Some(-(pp2 + pw2 * db) / b + (pb + PI) * db / (b * b));
        }
        let d_phase_2w = plan.i2w.map(|k2| {
            let (pp2, _, pw2, _) = rates(k2);
            pp2 + pw2 * db
        });
        out.d_gain_extremum = plan
            .igain_extremum
            .map(|ke| lp_at(ke) - lp180 - lw180 * dw180);
        if let (Some(kf), Some(d2)) = (plan.ifit, d_phase_2w) {
            out.d_phase_nonlinearity_deg =
                m.switch_candidates.iter().find_map(|c| match c.measure {
                    SwitchMeasure::Nonlinearity { node, sign } => {
                        let (s, _) = m.fit_rule[node];
                        let (pp, _, pw, _) = rates(kf + node);
                        let d_phase = pp + pw * (1.0 + s) * dw180;
                        Some((sign * (d_phase - s * d2)).to_degrees())
                    }
                    _ => None,
                });
        }
        if let (Some(kf), Some(fit)) = (plan.ifit, m.fit) {
            let (mut dm0, mut dm1) = (0.0, 0.0);
            for (j, (s, w)) in m.fit_rule.iter().enumerate() {
                let (pp, _, pw, _) = rates(kf + j);
                let dphi = pp + pw * (1.0 + s) * dw180;
                dm0 += w * dphi;
                dm1 += w * s * dphi;
            }
            let dq0 = 4.0 * dm0 - 6.0 * dm1;
            let dq1 = -6.0 * dm0 + 12.0 * dm1;
            out.d_tau_p_ls_fit_at_2w180 =
                Some(-(dq0 + dq1) / b + (fit.q0 + fit.q1 + PI) * db / (b * b));
            out.d_tau_p_ls_half_slope = Some(-dq1 / b + fit.q1 * db / (b * b));
        }
        out.d_tau_p = match m.phase_fit {
            Some(PhaseFit::Linear) => out.d_tau_p_two_point,
            Some(PhaseFit::LeastSquares) => match m.least_squares_reading {
                LeastSquaresReading::FitAt2w180 => out.d_tau_p_ls_fit_at_2w180,
                LeastSquaresReading::HalfSlope => out.d_tau_p_ls_half_slope,
            },
            None => None,
        };
    }
    out.d_omega_bw = match m.limited_by {
        Some(BandwidthLimit::Phase) => out.d_omega_bw_phase,
        Some(BandwidthLimit::Gain) => out.d_omega_bw_gain,
        None => None,
    };
    if let (Some(d), Some(dw), Some(dt)) = (distance, out.d_omega_bw, out.d_tau_p) {
        out.d_distance = Some(d.derivative(dw, dt));
    }
    out
}

/// Metric derivatives of any [`FrequencyResponse`] given ∂G/∂p as a function of ω (e.g. an
/// analytic transfer function's parameter derivative).
pub fn metric_derivatives_with<M: FrequencyResponse + ?Sized>(
    model: &M,
    m: &HqMetrics,
    dg_dp: impl Fn(f64) -> c64,
    distance: Option<&BoundaryDistance>,
) -> HqMetricDerivatives {
    let plan = SensitivityPlan::new(m);
    let g: Vec<c64> = plan
        .frequencies
        .iter()
        .map(|w| model.response(*w))
        .collect();
    let gw: Vec<c64> = plan
        .frequencies
        .iter()
        .map(|w| model.response_slope(*w))
        .collect();
    let dg: Vec<c64> = plan.frequencies.iter().map(|w| dg_dp(*w)).collect();
    metric_derivatives_from_samples(m, &plan, &g, &gw, &dg, distance)
}

/// Baseline data reused for every parameter of one state-space channel.
#[derive(Debug, Clone)]
pub struct HqSensitivityContext {
    metrics: HqMetrics,
    plan: SensitivityPlan,
    g: Vec<c64>,
    g_omega: Vec<c64>,
    /// Re, Im of x = (iωI − A)⁻¹b, n × K.
    xr: Mat<f64>,
    xi: Mat<f64>,
    /// Re, Im of y = (iωI − A)⁻ᵀcᵀ, n × K.
    yr: Mat<f64>,
    yi: Mat<f64>,
    input: usize,
    distance: Option<BoundaryDistance>,
}

impl HqSensitivityContext {
    /// Evaluates the resolvent vectors at the plan frequencies (once per baseline).
    pub fn new(
        model: &ChannelModel,
        metrics: &HqMetrics,
        distance: Option<&BoundaryDistance>,
    ) -> Self {
        let plan = SensitivityPlan::new(metrics);
        let [xr, xi, yr, yi] = model.resolvent_matrices(&plan.frequencies);
        let mut g = Vec::with_capacity(plan.frequencies.len());
        let mut g_omega = Vec::with_capacity(plan.frequencies.len());
        let mut x = vec![c64::new(0.0, 0.0); model.n_states()];
        for j in 0..plan.frequencies.len() {
            let mut xy = c64::new(0.0, 0.0);
            for (i, xi_) in x.iter_mut().enumerate() {
                *xi_ = c64::new(xr[(i, j)], xi[(i, j)]);
                xy += *xi_ * c64::new(yr[(i, j)], yi[(i, j)]);
            }
            // G = c·x: the resolvent column already holds it (no third solve)
            g.push(model.output_of(&x));
            // dG/dω = −i yᵀx
            g_omega.push(c64::new(0.0, -1.0) * xy);
        }
        HqSensitivityContext {
            metrics: metrics.clone(),
            plan,
            g,
            g_omega,
            xr,
            xi,
            yr,
            yi,
            input: model.input(),
            distance: distance.copied(),
        }
    }

    /// The frequencies and roles used.
    pub fn plan(&self) -> &SensitivityPlan {
        &self.plan
    }

    /// ∂G/∂p at the plan frequencies by Eq. 3: yᵀ(∂A/∂p)x + yᵀ(∂B/∂p)e_input.
    pub fn response_derivatives(&self, d_a: MatRef<'_, f64>, d_b: MatRef<'_, f64>) -> Vec<c64> {
        let tr = d_a * &self.xr;
        let ti = d_a * &self.xi;
        let dbc: Vec<f64> = d_b.col(self.input).iter().copied().collect();
        self.response_derivatives_from(&tr, &ti, &dbc)
    }

    /// yᵀ(t + db) at every plan frequency from t = (∂A/∂p)x (Re, Im columns).
    fn response_derivatives_from(&self, tr: &Mat<f64>, ti: &Mat<f64>, dbc: &[f64]) -> Vec<c64> {
        let n = self.xr.nrows();
        (0..self.plan.frequencies.len())
            .map(|j| {
                let (yr, yi) = (self.yr.col(j), self.yi.col(j));
                let (tr, ti) = (tr.col(j), ti.col(j));
                let (mut re, mut im) = (0.0, 0.0);
                for i in 0..n {
                    let (ar, ai) = (tr[i] + dbc[i], ti[i]);
                    re += yr[i] * ar - yi[i] * ai;
                    im += yr[i] * ai + yi[i] * ar;
                }
                c64::new(re, im)
            })
            .collect()
    }

    /// The input (column of B) of the channel.
    pub fn input(&self) -> usize {
        self.input
    }

    /// Re x, Im x, Re y, Im y of the resolvent vectors x = (iωI − A)⁻¹b,
    /// y = (iωI − A)⁻ᵀcᵀ at the plan frequencies (n × K each), for callers
    /// that form ∂G/∂p = yᵀ(∂A/∂p)x + yᵀ(∂B/∂p)e_input themselves.
    pub fn resolvent_vectors(&self) -> [&Mat<f64>; 4] {
        [&self.xr, &self.xi, &self.yr, &self.yi]
    }

    /// The metrics `metrics` as linear functionals of ∂G at the plan
    /// frequencies: one column per field carrying them (order of `metrics`,
    /// [`HqMetric`]'s fields; a missing metric has none), each of 2K rows,
    /// the coefficients of Re ∂G_k then of Im ∂G_k (K plan frequencies).
    /// [`Self::derivatives_from_response`] is linear in ∂G, so a field's
    /// derivative is its column's dot product with (Re ∂G, Im ∂G).
    pub fn metric_functionals(&self, metrics: &[HqMetric]) -> Mat<f64> {
        self.functionals_of(|d| {
            metrics
                .iter()
                .flat_map(|m| {
                    let mut d = *d;
                    m.fields(&mut d).into_iter().map(|f| *f).collect::<Vec<_>>()
                })
                .collect()
        })
    }

    /// Every field of [`HqMetricDerivatives`] (the switch measures too) as
    /// a linear functional of ∂G, as [`Self::metric_functionals`]: what a
    /// request of the axis' every derivative needs.
    pub fn every_field_functionals(&self) -> Mat<f64> {
        self.functionals_of(|d| d.values().to_vec())
    }

    /// The columns of the fields `select` reads ([`Self::metric_functionals`]),
    /// those of a field missing at zero ∂G left out.
    fn functionals_of(
        &self,
        select: impl Fn(&HqMetricDerivatives) -> Vec<Option<f64>>,
    ) -> Mat<f64> {
        let k = self.plan.frequencies.len();
        let zero = vec![c64::new(0.0, 0.0); k];
        let unit: Vec<Vec<Option<f64>>> = (0..2 * k)
            .map(|r| {
                let mut dg = zero.clone();
                dg[r % k] = if r < k {
                    c64::new(1.0, 0.0)
                } else {
                    c64::new(0.0, 1.0)
                };
                select(&self.derivatives_from_response(&dg))
            })
            .collect();
        let probe = select(&self.derivatives_from_response(&zero));
        let columns: Vec<Vec<f64>> = (0..probe.len())
            .filter(|&f| probe[f].is_some())
            .map(|f| unit.iter().map(|u| u[f].unwrap_or(0.0)).collect())
            .collect();
        Mat::from_fn(2 * k, columns.len(), |r, c| columns[c][r])
    }

    /// Metric derivatives from ∂G/∂p at the plan frequencies.
    pub fn derivatives_from_response(&self, dg: &[c64]) -> HqMetricDerivatives {
        metric_derivatives_from_samples(
            &self.metrics,
            &self.plan,
            &self.g,
            &self.g_omega,
            dg,
            self.distance.as_ref(),
        )
    }

    /// Metric derivatives for one parameter with ∂A/∂p (n × n) and ∂B/∂p (n × m).
    pub fn derivatives(&self, d_a: MatRef<'_, f64>, d_b: MatRef<'_, f64>) -> HqMetricDerivatives {
        self.derivatives_from_response(&self.response_derivatives(d_a, d_b))
    }
}

/// One-shot convenience: metric derivatives of a state-space channel for one parameter
/// (for many parameters build one [`HqSensitivityContext`] and call `derivatives`).
pub fn hq_metric_derivatives(
    model: &ChannelModel,
    metrics: &HqMetrics,
    d_a: MatRef<'_, f64>,
    d_b: MatRef<'_, f64>,
    distance: Option<&BoundaryDistance>,
) -> HqMetricDerivatives {
    HqSensitivityContext::new(model, metrics, distance).derivatives(d_a, d_b)
}
