//! ADS-33 small-amplitude attitude metrics from an exact frequency response: unwrapped phase,
//! ω180, phase and gain bandwidth, ω_BW by the response-type rule, and the phase delay τp with
//! the ADS-33 least-squares rule for a nonlinear phase (paper Eq. 2 evaluated by
//! [`FrequencyResponse`]; τp as quoted in the paper's discussion of negative τp).
//!
//! Every crossing is bracketed on a logarithmic grid (refined until adjacent grid phases differ
//! by less than [`HqOptions::max_phase_step_deg`]) and then solved by Brent's method on the exact
//! response to a relative tolerance [`HqOptions::root_rel_tol`] — nothing is read off a sampled
//! curve.
//!
//! Conventions (documented choices where ADS-33 is silent):
//! * Phase branch: fixed at the phase anchor ω_a by the response's factored form
//!   ([`anchor_phase`], docs/model.md §6.1); a response without known poles and zeros takes
//!   the value of arg G at `omega_min` in (ref − 180°, ref + 180°] with ref =
//!   [`HqOptions::phase_reference_deg`] (default −90°). From there the phase is continuous.
//! * ω180: lowest frequency with unwrapped phase −180°. ω_BW,phase: lowest frequency with phase
//!   −135°. ω_BW,gain: the highest frequency below ω180 where the gain is gain(ω180) + 6 dB
//!   (6 dB = factor 10^(6/20) = 1.99526, exactly), searched from ω180 down to
//!   [`GAIN_SEARCH_FLOOR_RAD_S`] whatever `omega_min` (the gain has no branch). Not found
//!   there: when the gain still rises toward lower frequencies below the floor (more poles
//!   than zeros within 10× the floor, or without the factored form a log-log slope steeper than
//!   −1/2 at the floor) the crossing may lie below it — [`HqNote::GainBandwidthBelowFloor`],
//!   and a rate response's ω_BW is then unknown (null), never the phase bandwidth in silence;
//!   otherwise there is none ([`HqNote::NoGainBandwidth`], ω_BW = ω_BW,phase).
//! * τp two-point: τp = −(Φ(2ω180) + π)/(2ω180) with Φ in rad — the ADS-33 formula
//!   Δφ/(57.3·2ω180) with 57.3 read as 180/π exactly (the rounded 57.3 shifts τp by 5e-5 relative).
//! * Nonlinearity criterion: max |Φ(ω) − chord(ω)| over [ω180, 2ω180] (chord through
//!   (ω180, −180°) and (2ω180, Φ(2ω180)), sampled at the fit nodes) above
//!   [`HqOptions::nonlinearity_threshold_deg`] (default 5°) → least-squares branch.
//! * Least-squares fit: the continuous fit Φ ≈ q0 + q1·s, s = ω/ω180 − 1 ∈ [0, 1], minimising
//!   ∫₀¹ (Φ − q0 − q1 s)² ds, integrated by Gauss–Legendre with [`HqOptions::fit_nodes`] nodes.
//!   Reading [`LeastSquaresReading::FitAt2w180`]: τp = −(q0 + q1 + π)/(2ω180) (the fitted line at
//!   2ω180 in the τp formula). [`LeastSquaresReading::HalfSlope`]: τp = −(slope)/2 =
//!   −q1/(2ω180). Negative τp are kept (paper).

use faer::c64;
use serde::{Deserialize, Serialize};

use super::response::{Factors, FrequencyResponse};
use super::state_space::ResponseType;
use super::switch_margin::{SwitchCandidate, SwitchMeasure};

const PI: f64 = std::f64::consts::PI;

/// Which of the two readings of the ADS-33 least-squares rule gives τp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LeastSquaresReading {
    /// Evaluate the fitted line at 2ω180 and use it in the τp formula.
    FitAt2w180,
    /// τp = −b/2 with b the fitted slope [rad per rad/s].
    HalfSlope,
}

/// When to use the least-squares fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PhaseFitRule {
    /// Least squares when the phase is nonlinear by the criterion (default).
    Auto,
    /// Always the two-point formula.
    AlwaysLinear,
    /// Always the least-squares fit.
    AlwaysLeastSquares,
}

/// How τp was obtained (`phase_fit` column).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PhaseFit {
    /// Two-point formula.
    Linear,
    /// Least-squares fit over [ω180, 2ω180].
    LeastSquares,
}

/// Which bandwidth limits ω_BW (`limited_by` column).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BandwidthLimit {
    /// ω_BW = ω_BW,phase.
    Phase,
    /// ω_BW = ω_BW,gain.
    Gain,
}

/// Lowest frequency of the phase tracking by default [rad/s]. The phase branch is fixed by
/// the phase anchor ([`anchor_of`], [`anchor_phase`]) from the response's poles and zeros,
/// so every start in (0, [`DEFAULT_SHORT_TERM_CUTOFF_RAD_S`]] gives the same metrics
/// (BO-105 at 80 kt, pitch: ω_BW 3.36 rad/s, τp 0.082 s from 0.01 and from 1 rad/s; the
/// older start-frequency rule read 13.84 rad/s, 0.032 s from 0.01 rad/s). The one default
/// of [`HqOptions::default`], the sweep spec's `[hq] omega_min_rad_s` and `rotorsweep hq
/// --omega-min`.
pub const DEFAULT_OMEGA_MIN_RAD_S: f64 = 1.0;

/// Tuning of the metric computation; `Default` gives the documented defaults.
#[derive(Debug, Clone, Copy)]
pub struct HqOptions {
    /// Lowest frequency of the search [rad/s] (default [`DEFAULT_OMEGA_MIN_RAD_S`]).
    pub omega_min: f64,
    /// Highest frequency of the search [rad/s] (default 1000; extended to 2ω180 for τp).
    pub omega_max: f64,
    /// Initial log-grid density (default 40 per decade).
    pub points_per_decade: usize,
    /// Grid refinement until adjacent phases differ by less than this [deg] (default 10°).
    pub max_phase_step_deg: f64,
    /// Relative tolerance of the crossing root finder (default 1e-12).
    pub root_rel_tol: f64,
    /// Branch reference for the phase at `omega_min` [deg] (default −90°).
    pub phase_reference_deg: f64,
    /// Nonlinearity threshold [deg] for the least-squares branch (default 5°).
    pub nonlinearity_threshold_deg: f64,
    /// Rule for the least-squares branch (default `Auto`).
    pub phase_fit_rule: PhaseFitRule,
    /// Reading of the least-squares rule (default `FitAt2w180`).
    pub least_squares_reading: LeastSquaresReading,
    /// Gauss–Legendre nodes of the fit integral (default 24).
    pub fit_nodes: usize,
    /// Short-term cut-off ω_c [rad/s] of the phase anchor (default
    /// [`DEFAULT_SHORT_TERM_CUTOFF_RAD_S`]): poles and zeros with |λ| < ω_c are the
    /// low-frequency (phugoid-type, spiral, heave, heading) modes; crossings are searched from
    /// max(omega_min, ω_c) up.
    pub short_term_cutoff: f64,
    /// Damping ratio below which a pole or zero is lightly damped (default
    /// [`DEFAULT_FRAGILE_ZETA`]; RHP ones have ζ < 0 and count too).
    pub fragile_zeta: f64,
    /// Damping ratio below which a pole or zero between the search start and 2ω180 counts
    /// as next to the imaginary axis, the `branch` switch (default [`DEFAULT_BRANCH_ZETA`]).
    pub branch_zeta: f64,
    /// Relative margin of the gain ↔ phase switch (default 0.05: |ω_BW,gain − ω_BW,phase|
    /// within 5 % of the larger).
    pub bandwidth_switch_margin: f64,
    /// Margin [deg] of the linear ↔ least-squares switch on the nonlinearity (default 1°).
    pub fit_switch_margin_deg: f64,
    /// Margin [deg] of a phase crossing appearing or disappearing: a local extremum of the
    /// phase this close to −135° or −180° (default 5°).
    pub crossing_margin_deg: f64,
    /// Margin [dB] of a gain crossing appearing or disappearing (default 0.5 dB).
    pub gain_margin_db: f64,
}

/// Default short-term cut-off ω_c of the phase anchor [rad/s] ([`HqOptions::short_term_cutoff`]).
pub const DEFAULT_SHORT_TERM_CUTOFF_RAD_S: f64 = 1.0;

/// Lowest frequency of the gain-bandwidth search [rad/s], whatever `omega_min`: a thousand
/// times below the short-term band, a period of 100 minutes. A crossing below it is reported
/// as [`HqNote::GainBandwidthBelowFloor`].
pub const GAIN_SEARCH_FLOOR_RAD_S: f64 = 1e-3;

/// The phase anchor ω_a = max(ω_c, [`ANCHOR_FACTOR`]·max |λ_low|) over the low-frequency
/// poles and zeros λ_low (|λ| < ω_c): three times above the fastest of them, where each
/// one's phase is within 18.5° of its s-asymptote.
pub const ANCHOR_FACTOR: f64 = 3.0;

/// Default damping threshold of a fragile (lightly damped) pole or zero.
pub const DEFAULT_FRAGILE_ZETA: f64 = 0.05;

/// Default damping margin of the `branch` switch: |ζ| < 0.01 (or RHP).
pub const DEFAULT_BRANCH_ZETA: f64 = 0.01;

impl Default for HqOptions {
    fn default() -> Self {
        HqOptions {
            omega_min: DEFAULT_OMEGA_MIN_RAD_S,
            omega_max: 1000.0,
            points_per_decade: 40,
            max_phase_step_deg: 10.0,
            root_rel_tol: 1e-12,
            phase_reference_deg: -90.0,
            nonlinearity_threshold_deg: 5.0,
            phase_fit_rule: PhaseFitRule::Auto,
            least_squares_reading: LeastSquaresReading::FitAt2w180,
            fit_nodes: 24,
            short_term_cutoff: DEFAULT_SHORT_TERM_CUTOFF_RAD_S,
            fragile_zeta: DEFAULT_FRAGILE_ZETA,
            branch_zeta: DEFAULT_BRANCH_ZETA,
            bandwidth_switch_margin: 0.05,
            fit_switch_margin_deg: 1.0,
            crossing_margin_deg: 5.0,
            gain_margin_db: 0.5,
        }
    }
}

/// Something the metric computation could not find (not an error: reported in `status`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HqNote {
    /// The phase never reaches −180° in [omega_min, omega_max]: no ω180, gain bandwidth, τp.
    NoOmega180,
    /// The phase never reaches −135°.
    NoPhaseBandwidth,
    /// No gain crossing of gain(ω180) + 6 dB below ω180.
    NoGainBandwidth,
    /// No gain crossing between [`GAIN_SEARCH_FLOOR_RAD_S`] and ω180, but the gain still rises
    /// toward lower frequencies there: the gain bandwidth may lie below the floor, so a rate
    /// response's ω_BW is unknown.
    GainBandwidthBelowFloor,
}

impl std::fmt::Display for HqNote {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            HqNote::NoOmega180 => "no_omega_180_in_range",
            HqNote::NoPhaseBandwidth => "no_phase_bandwidth_crossing",
            HqNote::NoGainBandwidth => "no_gain_bandwidth_crossing",
            HqNote::GainBandwidthBelowFloor => "gain_bandwidth_below_search_floor",
        })
    }
}

/// Least-squares phase fit Φ ≈ q0 + q1·s, s = ω/ω180 − 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseLineFit {
    /// Fitted phase at ω180 [rad].
    pub q0: f64,
    /// Fitted phase change over [ω180, 2ω180] [rad] (slope = q1/ω180).
    pub q1: f64,
}

/// The ADS-33 metrics of one channel. Angles in rad unless the name says deg.
#[derive(Debug, Clone)]
pub struct HqMetrics {
    /// Response type used for the bandwidth rule.
    pub response_type: ResponseType,
    /// ω180 [rad/s].
    pub omega_180: Option<f64>,
    /// Phase bandwidth [rad/s].
    pub omega_bw_phase: Option<f64>,
    /// Gain bandwidth [rad/s].
    pub omega_bw_gain: Option<f64>,
    /// Bandwidth by the response-type rule [rad/s].
    pub omega_bw: Option<f64>,
    /// Which bandwidth limits ω_BW.
    pub limited_by: Option<BandwidthLimit>,
    /// 20·log10|G(iω180)| [dB].
    pub gain_180_db: Option<f64>,
    /// Unwrapped phase at 2ω180 [rad].
    pub phase_2w180: Option<f64>,
    /// τp of the branch taken [s].
    pub tau_p: Option<f64>,
    /// Branch taken.
    pub phase_fit: Option<PhaseFit>,
    /// Two-point τp [s] (always computed when ω180 exists).
    pub tau_p_two_point: Option<f64>,
    /// Least-squares τp, reading (i) [s].
    pub tau_p_ls_fit_at_2w180: Option<f64>,
    /// Least-squares τp, reading (ii) [s].
    pub tau_p_ls_half_slope: Option<f64>,
    /// The least-squares fit.
    pub fit: Option<PhaseLineFit>,
    /// Max deviation of the phase from the chord over [ω180, 2ω180] [deg].
    pub phase_nonlinearity_deg: Option<f64>,
    /// Reading used for the least-squares branch.
    pub least_squares_reading: LeastSquaresReading,
    /// Gauss–Legendre nodes s_j ∈ [0, 1] and weights (sum 1) of the fit.
    pub fit_rule: Vec<(f64, f64)>,
    /// What could not be found.
    pub notes: Vec<HqNote>,
    /// Frequency where the phase branch is fixed [rad/s] (see [`anchor_phase`]).
    pub phase_anchor: f64,
    /// Whether the branch came from the factored form (false: the response has no known
    /// poles and zeros, the branch is the one nearest `phase_reference_deg` at the anchor).
    pub anchored_by_factors: bool,
    /// Poles and zeros with ω_n in [ω180, 2ω180] and ζ < `fragile_zeta` (lightly damped
    /// or right half plane), one per conjugate pair (Im ≥ 0), by frequency.
    pub fragile: Vec<FragileRoot>,
    /// Switches the metrics sit within the stated margin of (see [`Switch`]).
    pub near_switch: Vec<Switch>,
    /// Unwrapped phases at the fit nodes ω180(1 + s_j) of `fit_rule` [rad] (empty without ω180).
    pub fit_phases: Vec<f64>,
    /// Every switch the metrics could reach, as a signed distance that changes sign there
    /// (the candidates of the switch margins, [`super::switch_margin`]).
    pub switch_candidates: Vec<SwitchCandidate>,
}

impl HqMetrics {
    /// False when the metrics sit within a stated margin of a switch (`smooth` column).
    pub fn smooth(&self) -> bool {
        self.near_switch.is_empty()
    }
}

/// A lightly damped or right-half-plane pole or zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FragileRoot {
    /// Pole (true) or zero (false).
    pub pole: bool,
    /// The root [rad/s].
    pub value: c64,
}

impl FragileRoot {
    /// Damping ratio −Re/|λ| (negative in the right half plane).
    pub fn zeta(&self) -> f64 {
        -self.value.re / self.value.norm()
    }
}

impl std::fmt::Display for FragileRoot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} {:.4}{:+.4}i (zeta {:.4})",
            if self.pole { "pole" } else { "zero" },
            self.value.re,
            self.value.im,
            self.zeta()
        )
    }
}

/// A switch of the metric definitions (`near_switch` column).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Switch {
    /// ω_BW,gain and ω_BW,phase within the margin: the limiting bandwidth may change.
    GainPhase,
    /// The nonlinearity within the margin of its threshold: τp may change branch.
    FitRule,
    /// A local extremum of the phase (or gain) within the margin of a crossing level: a
    /// crossing may appear or disappear.
    Crossing,
    /// A pole or zero with ζ < `branch_zeta` between the search start and 2ω180: the
    /// phase above it turns by ±180° per root when it crosses the imaginary axis.
    Branch,
}

impl Switch {
    /// Column spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Switch::GainPhase => "gain_phase",
            Switch::FitRule => "fit_rule",
            Switch::Crossing => "crossing",
            Switch::Branch => "branch",
        }
    }
}

/// Unwrapped phase and log-gain on a refined log grid, with exact evaluation in between.
pub struct PhaseTrack<'m, M: FrequencyResponse + ?Sized> {
    model: &'m M,
    omega: Vec<f64>,
    phase: Vec<f64>,
    max_step: f64,
}

/// Wraps an angle to (−π, π].
fn wrap(x: f64) -> f64 {
    let y = x.rem_euclid(2.0 * PI);
    if y > PI { y - 2.0 * PI } else { y }
}

impl<'m, M: FrequencyResponse + ?Sized> PhaseTrack<'m, M> {
    /// Tracks the phase over [omega_min, omega_max] (plus the model's phase hints), the
    /// branch picked at omega_min nearest `phase_reference_deg` (see [`Self::anchored`] for
    /// the branch the metrics use).
    pub fn new(model: &'m M, options: &HqOptions) -> Self {
        Self::with_points(model, options, &[])
    }

    /// [`Self::new`] with the branch fixed by the phase anchor ([`anchor_phase`]): the
    /// track, the anchor and whether the factored form fixed it.
    pub fn anchored(
        model: &'m M,
        options: &HqOptions,
        factors: Option<&Factors>,
    ) -> (Self, Anchor) {
        let anchor = anchor_of(factors, options);
        let mut track = Self::with_points(model, options, &[anchor.search_from, anchor.omega]);
        if let Some(f) = factors {
            let target = anchor_phase(
                f,
                options.short_term_cutoff,
                anchor.omega,
                model.response(anchor.omega),
            );
            let k = ((target - track.phase_at(anchor.omega)) / (2.0 * PI)).round();
            if k != 0.0 {
                track.phase.iter_mut().for_each(|p| *p += 2.0 * PI * k);
            }
        }
        (track, anchor)
    }

    fn with_points(model: &'m M, options: &HqOptions, extra: &[f64]) -> Self {
        let (w0, w1) = (options.omega_min, options.omega_max);
        let decades = (w1 / w0).log10();
        let n = ((decades * options.points_per_decade as f64).ceil() as usize).max(2);
        let mut grid: Vec<f64> = (0..=n)
            .map(|k| w0 * 10f64.powf(decades * k as f64 / n as f64))
            .collect();
        grid.extend(
            model
                .phase_hints()
                .into_iter()
                .chain(extra.iter().copied())
                .filter(|w| *w > w0 && *w < w1),
        );
        grid.sort_by(|a, b| a.total_cmp(b));
        grid.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
        let reference = options.phase_reference_deg.to_radians();
        let p0 = reference + wrap(model.response_coarse(grid[0]).arg() - reference);
        let mut track = PhaseTrack {
            model,
            omega: vec![grid[0]],
            phase: vec![p0],
            max_step: options.max_phase_step_deg.to_radians(),
        };
        for &w in &grid[1..] {
            track.push_refined(w);
        }
        track
    }

    /// Appends ω (> last), bisecting (geometrically) while the phase step is too large.
    fn push_refined(&mut self, w_new: f64) {
        let mut stack = vec![w_new];
        while let Some(w) = stack.pop() {
            let (wl, pl) = (*self.omega.last().unwrap(), *self.phase.last().unwrap());
            let p = pl + wrap(self.model.response_coarse(w).arg() - pl);
            if (p - pl).abs() > self.max_step && w / wl > 1.0 + 1e-9 {
                stack.push(w);
                stack.push((w * wl).sqrt());
            } else {
                self.omega.push(w);
                self.phase.push(p);
            }
        }
    }

    /// Extends the track to at least ω.
    pub fn extend_to(&mut self, w: f64) {
        let last = *self.omega.last().unwrap();
        if w > last {
            let n = ((w / last).log10() * 40.0).ceil().max(1.0) as usize;
            for k in 1..=n {
                self.push_refined(last * (w / last).powf(k as f64 / n as f64) * (1.0 + 1e-9));
            }
        }
    }

    /// Highest tracked frequency.
    pub fn omega_end(&self) -> f64 {
        *self.omega.last().unwrap()
    }

    /// Grid frequencies and unwrapped phases.
    pub fn grid(&self) -> (&[f64], &[f64]) {
        (&self.omega, &self.phase)
    }

    /// Exact unwrapped phase at ω, anchored at grid point k (ω near ω_k).
    fn phase_anchored(&self, k: usize, w: f64) -> f64 {
        let pk = self.phase[k];
        pk + wrap(self.model.response(w).arg() - pk)
    }

    /// Exact unwrapped phase at any ω in the tracked range [rad].
    pub fn phase_at(&self, w: f64) -> f64 {
        let k = self.omega.partition_point(|x| *x <= w).saturating_sub(1);
        self.phase_anchored(k, w)
    }

    /// Lowest crossing of the unwrapped phase with `target` [rad], solved exactly.
    pub fn lowest_phase_crossing(&self, target: f64, tol: f64) -> Option<f64> {
        self.lowest_phase_crossing_from(self.omega[0], target, tol)
    }

    /// Index of the first grid point at or above ω (within 1e-12 relative).
    fn index_from(&self, w: f64) -> usize {
        self.omega.partition_point(|x| *x < w * (1.0 - 1e-12))
    }

    /// Lowest crossing at or above the grid point `from` (a grid frequency).
    pub fn lowest_phase_crossing_from(&self, from: f64, target: f64, tol: f64) -> Option<f64> {
        for k in self.index_from(from)..self.omega.len() - 1 {
            let (f0, f1) = (self.phase[k] - target, self.phase[k + 1] - target);
            if f0 == 0.0 {
                return Some(self.omega[k]);
            }
            if f0 * f1 <= 0.0 {
                // Grid phases are coarse: re-evaluate the bracket ends exactly.
                let f = |w: f64| self.phase_anchored(k, w) - target;
                let (e0, e1) = (f(self.omega[k]), f(self.omega[k + 1]));
                if e0 * e1 <= 0.0 {
                    return brent(f, self.omega[k], self.omega[k + 1], e0, e1, tol);
                }
            }
        }
        None
    }
}

/// Where the phase branch is fixed and the crossings are searched from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anchor {
    /// ω_a [rad/s].
    pub omega: f64,
    /// Lowest frequency of the crossing search [rad/s].
    pub search_from: f64,
    /// Whether the response's poles and zeros fixed the branch.
    pub by_factors: bool,
}

/// The anchor of a response: with known factors, ω_a = max(s, [`ANCHOR_FACTOR`]·max|λ_low|)
/// with s = max(omega_min, ω_c) the search start and λ_low the poles and zeros below
/// ω_c; without, ω_a = s = omega_min (the branch nearest `phase_reference_deg` there).
pub fn anchor_of(factors: Option<&Factors>, options: &HqOptions) -> Anchor {
    match factors {
        None => Anchor {
            omega: options.omega_min,
            search_from: options.omega_min,
            by_factors: false,
        },
        Some(f) => {
            let cut = options.short_term_cutoff;
            let s = options.omega_min.max(cut);
            let low = f
                .poles
                .iter()
                .chain(&f.zeros)
                .map(|l| l.norm())
                .filter(|m| *m < cut)
                .fold(0.0, f64::max);
            Anchor {
                omega: s.max(ANCHOR_FACTOR * low).min(options.omega_max),
                search_from: s,
                by_factors: true,
            }
        }
    }
}

/// arg(1 − iω/λ), continuous in ω > 0 for Re λ ≠ 0 and 0 at ω = 0.
fn factor_arg(w: f64, l: c64) -> f64 {
    let n2 = l.re * l.re + l.im * l.im;
    (-w * l.re / n2).atan2(1.0 - w * l.im / n2)
}

/// The short-term phase of the factored form at ω [rad] without the sign of its gain: every
/// pole and zero below the cut-off as its s-asymptote (∓90°), every other one as
/// arg(1 − iω/λ) (0 at ω = 0), and −ωτ.
pub fn short_term_phase(f: &Factors, cut: f64, w: f64) -> f64 {
    let part = |roots: &[c64]| -> f64 {
        roots
            .iter()
            .map(|l| {
                if l.norm() < cut {
                    0.5 * PI
                } else {
                    factor_arg(w, *l)
                }
            })
            .sum()
    };
    part(&f.zeros) - part(&f.poles) - w * f.delay
}

/// The unwrapped phase at the anchor ω_a [rad]: arg G(iω_a) on the branch nearest the
/// short-term phase Φ_s(ω_a) ([`short_term_phase`]), where a difference of more than 90°
/// (a negative gain of the short-term part) reads as a lag: Φ = Φ_s + d with
/// d = arg(G/e^(iΦ_s)) ∈ (−π, π], less 2π when d > π/2.
pub fn anchor_phase(f: &Factors, cut: f64, w: f64, g: c64) -> f64 {
    let ps = short_term_phase(f, cut, w);
    let mut d = wrap(g.arg() - ps);
    if d > 0.5 * PI {
        d -= 2.0 * PI;
    }
    ps + d
}

/// ln|G(iω)|.
fn log_gain<M: FrequencyResponse + ?Sized>(m: &M, w: f64) -> f64 {
    m.response(w).norm().ln()
}

/// Brent's root finder on [a, b] with f(a) = fa, f(b) = fb of opposite sign; relative x-tolerance.
pub fn brent(
    f: impl Fn(f64) -> f64,
    mut a: f64,
    mut b: f64,
    mut fa: f64,
    mut fb: f64,
    rel_tol: f64,
) -> Option<f64> {
    if fa == 0.0 {
        return Some(a);
    }
    if fb == 0.0 {
        return Some(b);
    }
    if fa * fb > 0.0 || !fa.is_finite() || !fb.is_finite() {
        return None;
    }
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..200 {
        if fb * fc > 0.0 {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5 * rel_tol * b.abs();
        let m = 0.5 * (c - b);
        if m.abs() <= tol || fb == 0.0 {
            return Some(b);
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * m * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol * m.signum() };
        fb = f(b);
    }
    Some(b)
}

/// Gauss–Legendre nodes and weights mapped to [0, 1] (weights sum to 1).
pub fn gauss_legendre_unit(n: usize) -> Vec<(f64, f64)> {
    let n = n.max(2);
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        out.push((0.5 * (1.0 - x), 0.5 * w));
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// Continuous least-squares line through phases φ_j at nodes s_j (Gram matrix of {1, s} on
/// [0, 1] inverted exactly: [[4, −6], [−6, 12]]).
pub fn fit_line(rule: &[(f64, f64)], phase: &[f64]) -> PhaseLineFit {
    let (mut m0, mut m1) = (0.0, 0.0);
    for ((s, w), p) in rule.iter().zip(phase) {
        m0 += w * p;
        m1 += w * s * p;
    }
    PhaseLineFit {
        q0: 4.0 * m0 - 6.0 * m1,
        q1: -6.0 * m0 + 12.0 * m1,
    }
}

/// Computes the ADS-33 metrics of one channel (see the module doc for every convention).
pub fn hq_metrics<M: FrequencyResponse + ?Sized>(
    model: &M,
    response_type: ResponseType,
    options: &HqOptions,
) -> HqMetrics {
    let factors = model.factors();
    let (mut track, anchor) = PhaseTrack::anchored(model, options, factors.as_ref());
    let from = anchor.search_from;
    let tol = options.root_rel_tol;
    let mut out = HqMetrics {
        response_type,
        omega_180: None,
        omega_bw_phase: None,
        omega_bw_gain: None,
        omega_bw: None,
        limited_by: None,
        gain_180_db: None,
        phase_2w180: None,
        tau_p: None,
        phase_fit: None,
        tau_p_two_point: None,
        tau_p_ls_fit_at_2w180: None,
        tau_p_ls_half_slope: None,
        fit: None,
        phase_nonlinearity_deg: None,
        least_squares_reading: options.least_squares_reading,
        fit_rule: gauss_legendre_unit(options.fit_nodes),
        notes: Vec::new(),
        phase_anchor: anchor.omega,
        anchored_by_factors: anchor.by_factors,
        fragile: Vec::new(),
        near_switch: Vec::new(),
        fit_phases: Vec::new(),
        switch_candidates: Vec::new(),
    };
    out.omega_bw_phase = track.lowest_phase_crossing_from(from, -0.75 * PI, tol);
    out.omega_180 = track.lowest_phase_crossing_from(from, -PI, tol);
    if out.omega_bw_phase.is_none() {
        out.notes.push(HqNote::NoPhaseBandwidth);
    }
    match out.omega_180 {
        None => out.notes.push(HqNote::NoOmega180),
        Some(w180) => {
            let l180 = log_gain(model, w180);
            out.gain_180_db = Some(20.0 * l180 / std::f64::consts::LN_10);
            // Gain bandwidth: highest crossing of ln|G| = ln|G(ω180)| + 6 dB below ω180, on
            // the track from ω180 down to the floor and, below the track's start, on a grid of
            // its own (refined like the track where the phase turns fast)
            let target = l180 + 0.3 * std::f64::consts::LN_10;
            let floor = GAIN_SEARCH_FLOOR_RAD_S.min(w180);
            let (grid, _) = track.grid();
            let below = grid.partition_point(|w| *w < w180);
            let lowest = grid.partition_point(|w| *w < floor).min(below);
            let start = grid.get(lowest).copied().unwrap_or(w180);
            let mut points: Vec<f64> = if start > floor * (1.0 + 1e-12) {
                let lower = HqOptions {
                    omega_min: floor,
                    omega_max: start,
                    ..*options
                };
                let extension = PhaseTrack::with_points(model, &lower, &[]);
                let (w, _) = extension.grid();
                w.iter().copied().filter(|x| *x < start).collect()
            } else {
                Vec::new()
            };
            points.extend_from_slice(&grid[lowest..below]);
            let mut hi = (w180, l180 - target);
            let f = |w: f64| log_gain(model, w) - target;
            for &w in points.iter().rev() {
                let lo = (w, model.response_coarse(w).norm().ln() - target);
                if lo.1 * hi.1 <= 0.0 {
                    let (e0, e1) = (f(lo.0), f(hi.0));
                    if e0 * e1 <= 0.0 {
                        out.omega_bw_gain = brent(f, lo.0, hi.0, e0, e1, tol);
                        break;
                    }
                }
                hi = lo;
            }
            if out.omega_bw_gain.is_none() {
                // below the floor the gain can still rise to the level only if it grows
                // toward ω → 0: more poles than zeros within 10× the floor (an integrator);
                // without the factored form, a log-log slope steeper than −1/2 there
                let rising = match factors.as_ref() {
                    Some(fs) => {
                        let near = |roots: &[c64]| {
                            roots.iter().filter(|l| l.norm() < 10.0 * floor).count()
                        };
                        near(&fs.poles) > near(&fs.zeros)
                    }
                    None => floor * (model.response_slope(floor) / model.response(floor)).re < -0.5,
                };
                out.notes.push(if rising {
                    HqNote::GainBandwidthBelowFloor
                } else {
                    HqNote::NoGainBandwidth
                });
            }
            // Phase delay.
            let b = 2.0 * w180;
            track.extend_to(b);
            let pb = track.phase_at(b);
            out.phase_2w180 = Some(pb);
            let two_point = -(pb + PI) / b;
            out.tau_p_two_point = Some(two_point);
            let phases: Vec<f64> = out
                .fit_rule
                .iter()
                .map(|(s, _)| track.phase_at(w180 * (1.0 + s)))
                .collect();
            let dev = out
                .fit_rule
                .iter()
                .zip(&phases)
                .map(|((s, _), p)| (p - (-PI + (pb + PI) * s)).abs())
                .fold(0.0, f64::max);
            out.phase_nonlinearity_deg = Some(dev.to_degrees());
            let fit = fit_line(&out.fit_rule, &phases);
            out.fit = Some(fit);
            out.fit_phases = phases;
            let ls_i = -(fit.q0 + fit.q1 + PI) / b;
            let ls_ii = -fit.q1 / b;
            out.tau_p_ls_fit_at_2w180 = Some(ls_i);
            out.tau_p_ls_half_slope = Some(ls_ii);
            let use_ls = match options.phase_fit_rule {
                PhaseFitRule::Auto => dev.to_degrees() > options.nonlinearity_threshold_deg,
                PhaseFitRule::AlwaysLinear => false,
                PhaseFitRule::AlwaysLeastSquares => true,
            };
            if use_ls {
                out.phase_fit = Some(PhaseFit::LeastSquares);
                out.tau_p = Some(match options.least_squares_reading {
                    LeastSquaresReading::FitAt2w180 => ls_i,
                    LeastSquaresReading::HalfSlope => ls_ii,
                });
            } else {
                out.phase_fit = Some(PhaseFit::Linear);
                out.tau_p = Some(two_point);
            }
        }
    }
    // Response-type rule (a rate response whose gain bandwidth may lie below the search
    // floor has no known ω_BW).
    let gain_unknown = out.notes.contains(&HqNote::GainBandwidthBelowFloor);
    match (response_type, out.omega_bw_phase, out.omega_bw_gain) {
        (ResponseType::Rate, _, None) if gain_unknown => {}
        (ResponseType::Rate, Some(p), Some(g)) if g < p => {
            out.omega_bw = Some(g);
            out.limited_by = Some(BandwidthLimit::Gain);
        }
        (_, Some(p), _) => {
            out.omega_bw = Some(p);
            out.limited_by = Some(BandwidthLimit::Phase);
        }
        (ResponseType::Rate, None, Some(g)) => {
            out.omega_bw = Some(g);
            out.limited_by = Some(BandwidthLimit::Gain);
        }
        _ => {}
    }
    fragility(model, &track, factors.as_ref(), &anchor, options, &mut out);
    out
}

/// The fragile poles and zeros and the switches the metrics sit near (`near_switch`).
fn fragility<M: FrequencyResponse + ?Sized>(
    model: &M,
    track: &PhaseTrack<'_, M>,
    factors: Option<&Factors>,
    anchor: &Anchor,
    options: &HqOptions,
    out: &mut HqMetrics,
) {
    let mut near = Vec::new();
    let mut candidates = Vec::new();
    // gain ↔ phase limited
    if let (ResponseType::Rate, Some(p), Some(g)) =
        (out.response_type, out.omega_bw_phase, out.omega_bw_gain)
    {
        candidates.push(SwitchCandidate {
            switch: Switch::GainPhase,
            measure: SwitchMeasure::BandwidthGap,
            distance: g - p,
        });
        if (p - g).abs() <= options.bandwidth_switch_margin * p.max(g) {
            near.push(Switch::GainPhase);
        }
    }
    // linear ↔ least squares
    if let (PhaseFitRule::Auto, Some(dev), Some(pb)) = (
        options.phase_fit_rule,
        out.phase_nonlinearity_deg,
        out.phase_2w180,
    ) {
        // the node of the largest deviation from the chord, and its side
        let (node, sign) = out
            .fit_rule
            .iter()
            .zip(&out.fit_phases)
            .map(|((s, _), p)| p - (-PI + (pb + PI) * s))
            .enumerate()
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
            .map_or((0, 1.0), |(j, d)| (j, d.signum()));
        candidates.push(SwitchCandidate {
            switch: Switch::FitRule,
            measure: SwitchMeasure::Nonlinearity { node, sign },
            distance: dev - options.nonlinearity_threshold_deg,
        });
        if (dev - options.nonlinearity_threshold_deg).abs() <= options.fit_switch_margin_deg {
            near.push(Switch::FitRule);
        }
    }
    // a crossing appearing or disappearing: a local extremum of the phase near −135° or
    // −180° (between the search start and 2ω180, or the whole track), or of the gain near
    // the gain-bandwidth level (below ω180); extrema where the exact slope changes sign
    // between grid points, solved by Brent's method and evaluated exactly
    // (candidates: grid extrema of the tracked phase and of the coarse gain; each is checked
    // on the two grid intervals beside it, so an isolated extremum is found whatever the grid)
    let (grid, phase) = track.grid();
    let first = track.index_from(anchor.search_from);
    let top = out.omega_180.map_or(f64::INFINITY, |w| 2.0 * w);
    let end = first + grid[first..].partition_point(|w| *w <= top);
    let rates = |w: f64| {
        let r = model.response_slope(w) / model.response(w);
        (r.im, r.re)
    };
    let mut crossing = false;
    let margin = options.crossing_margin_deg.to_radians();
    let tol = options.root_rel_tol.max(1e-10);
    // the exact extremum of component `c` (0 phase, 1 log gain) in [a, b], if its slope
    // changes sign there
    let extremum = |c: usize, a: f64, b: f64| -> Option<f64> {
        let pick = |w: f64| if c == 0 { rates(w).0 } else { rates(w).1 };
        let (fa, fb) = (pick(a), pick(b));
        (fa * fb < 0.0)
            .then(|| brent(pick, a, b, fa, fb, tol))
            .flatten()
    };
    let is_grid_extremum = |v: &[f64], k: usize| (v[k] - v[k - 1]) * (v[k + 1] - v[k]) <= 0.0;
    for k in (first + 1)..end.min(grid.len() - 1) {
        // the exact extremum lies within one grid step (< max_phase_step) of the grid value
        let near = [-0.75 * PI, -PI]
            .iter()
            .any(|t| (phase[k] - t).abs() <= margin + track.max_step);
        if !near || !is_grid_extremum(phase, k) {
            continue;
        }
        for (a, b) in [(grid[k - 1], grid[k]), (grid[k], grid[k + 1])] {
            if let Some(we) = extremum(0, a, b) {
                let p = track.phase_at(we);
                for t in [-0.75 * PI, -PI] {
                    if (p - t).abs() <= margin {
                        crossing = true;
                        candidates.push(SwitchCandidate {
                            switch: Switch::Crossing,
                            measure: SwitchMeasure::PhaseExtremum { omega: we },
                            distance: p - t,
                        });
                    }
                }
            }
        }
    }
    if let Some(db) = out.gain_180_db {
        let level = (db + 6.0) * std::f64::consts::LN_10 / 20.0;
        let gain_margin = options.gain_margin_db * std::f64::consts::LN_10 / 20.0;
        let w180 = out.omega_180.unwrap_or(f64::INFINITY);
        let below = grid.partition_point(|w| *w <= w180);
        let gains: Vec<f64> = grid[..below.min(grid.len())]
            .iter()
            .map(|w| model.response_coarse(*w).norm().ln())
            .collect();
        for k in (first + 1)..gains.len().saturating_sub(1) {
            let step = (gains[k + 1] - gains[k])
                .abs()
                .max((gains[k] - gains[k - 1]).abs());
            if (gains[k] - level).abs() > gain_margin + step || !is_grid_extremum(&gains, k) {
                continue;
            }
            for (a, b) in [(grid[k - 1], grid[k]), (grid[k], grid[k + 1])] {
                if let Some(we) = extremum(1, a, b)
                    && (log_gain(model, we) - level).abs() <= gain_margin
                {
                    crossing = true;
                    candidates.push(SwitchCandidate {
                        switch: Switch::Crossing,
                        measure: SwitchMeasure::GainExtremum { omega: we },
                        distance: log_gain(model, we) - level,
                    });
                }
            }
        }
    }
    if crossing {
        near.push(Switch::Crossing);
    }
    // fragile poles and zeros
    if let (Some(f), Some(w180)) = (factors, out.omega_180) {
        let z = options.fragile_zeta;
        let roots = f
            .poles
            .iter()
            .map(|l| (true, *l))
            .chain(f.zeros.iter().map(|l| (false, *l)))
            .filter(|(_, l)| l.im >= 0.0 && l.norm() > 0.0)
            .map(|(pole, value)| FragileRoot { pole, value })
            .filter(|r| r.zeta() < z.max(options.branch_zeta));
        let mut branch = false;
        for r in roots {
            let w = r.value.norm();
            if w >= w180 && w <= 2.0 * w180 && r.zeta() < z {
                out.fragile.push(r);
            }
            let in_band = w >= anchor.search_from
                && w <= 2.0 * w180 * (1.0 + options.bandwidth_switch_margin);
            if r.zeta() < options.branch_zeta && in_band {
                branch = true;
            }
            // every lightly damped root in the band: its crossing of the imaginary axis
            // (Re = 0) turns the phase above it by 360°
            if in_band {
                candidates.push(SwitchCandidate {
                    switch: Switch::Branch,
                    measure: if r.pole {
                        SwitchMeasure::Pole(r.value)
                    } else {
                        SwitchMeasure::Zero(r.value)
                    },
                    distance: r.value.re,
                });
            }
        }
        out.fragile
            .sort_by(|a, b| a.value.norm().total_cmp(&b.value.norm()));
        if branch {
            near.push(Switch::Branch);
        }
    }
    out.near_switch = near;
    // of the crossing extrema, the nearest of each kind (phase, gain)
    let nearest = |gain: bool| {
        candidates
            .iter()
            .filter(|c| match c.measure {
                SwitchMeasure::PhaseExtremum { .. } => !gain,
                SwitchMeasure::GainExtremum { .. } => gain,
                _ => false,
            })
            .min_by(|a, b| a.distance.abs().total_cmp(&b.distance.abs()))
            .copied()
    };
    let extrema = [nearest(false), nearest(true)];
    candidates.retain(|c| {
        !matches!(
            c.measure,
            SwitchMeasure::PhaseExtremum { .. } | SwitchMeasure::GainExtremum { .. }
        )
    });
    candidates.extend(extrema.into_iter().flatten());
    out.switch_candidates = candidates;
}

/// ∂(unwrapped phase)/∂x and ∂(ln gain)/∂x from G and ∂G/∂x: Im and Re of (∂G/∂x)/G.
pub fn phase_and_log_gain_rates(g: c64, dg: c64) -> (f64, f64) {
    let r = dg / g;
    (r.im, r.re)
}
