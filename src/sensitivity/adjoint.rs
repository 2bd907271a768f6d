//! Adjoint passes of the total sensitivities (docs/total-sensitivities.md,
//! "Two exact routes"): the trim and shape term of one output with respect
//! to every parameter at once, at a cost set by the outputs, not by the
//! parameters.
//!
//! An output of the averaged model is a bilinear form of its change,
//! d = aᵀ ∂A_cl b + g·aᵀ ∂B e_in (a pole: a = conj(w), b = v; a frequency
//! response: the resolvent vectors). The multiblade transform and average
//! (Eq. 13-14) and the feedback (∂A_cl = ∂A_nr + ∂B_nr K) are linear, so it
//! is a sum over the azimuth samples,
//!
//! ```text
//! d = Σ_i α_iᵀ ∂A_rot,i β_i + α_iᵀ ∂B_rot,i γ,   α_i = 𝒯_i⁻ᵀ a / N_ψ,  β_i = 𝒯_i b,  γ = K b + g e_in,
//! ```
//!
//! and with ∂A_rot = −M⁻¹(∂K + ∂M A), ∂B_rot = −M⁻¹(∂U + ∂M B) (Eq. 9
//! differentiated; K, M, U the residual's Jacobians) each term is
//! ŵ_iᵀ (∂J_i) δ_i: the change of the residual's Jacobian J_i along the
//! direction δ_i = (β_i, A_i β_i + B_i γ, γ) of (x, ẋ, u), weighed by
//! ŵ_i = −M_i⁻ᵀ α_i. An azimuth whose model is a representative's with the
//! blades relabelled adds its (ŵ, δ), relabelled, to the representative's:
//! N_b pairs per representative, real and imaginary parts, 2·N_b lanes.
//!
//! So the output is s(y, Φ) = Σ_r Σ_l ŵ_lᵀ J_r(y, Φ) δ_l with the weights
//! and directions frozen, and its gradient with respect to the trim
//! unknowns y and the modal basis Φ is a second-order adjoint: the residual
//! at each representative azimuth is recorded once on a reverse tape
//! (`ad::tape`, from y and Φ through the periodic state), and per output its
//! lanes are replayed from the directions and swept back from the weights,
//! the real and imaginary parts in one complex sweep
//! (`Tape::complex_second_order`), two outputs to a sweep (each one's
//! numbers those of its own sweep, bit for bit). The output's trim and shape term of
//! parameter p is then ∇_y s · dy/dp + ∇_Φ s · dΦ/dp, for every p from the
//! one gradient (dΦ/dp the forward route's; the trim through dy/dp or
//! through the output's trim adjoint, `TotalSensitivity::adjoint_term`):
//! the same number as the forward directions ([`super::direction`]) to
//! rounding.
//!
//! **Functionals.** A real combination of outputs, F = Σ_t c_t,re Re s_t +
//! c_t,im Im s_t (an ADS-33 metric is one over its axis' plan frequencies,
//! `HqSensitivityContext::metric_functionals`), is at each representative
//! azimuth Σ_l ω_lᵀ J δ_l over all its terms' pairs, = tr(J W) with
//! W = Σ_l δ_l ω_lᵀ, its columns of the rows whose Jacobian is constant (the
//! blade modes' ẋ_q − q̇) left out, their second derivatives being zero. W
//! is factored to its rank, W = Σ_i l_i s_iᵀ ([`FunctionalFactors`]), so
//! tr(J W) = Σ_i s_iᵀ J l_i: one lane l_i per product, seeded with s_i on
//! the residual rows, however many terms F has. The rank is far below W's
//! nonzero columns (14-16 of 36 at the BO-105, 2-4 at the UH-60): the
//! resolvent vectors of neighbouring frequencies are nearly parallel.
//! [`PassPlan::functional_lanes`] factors, [`AdjointPasses::functional_gradients`]
//! sweeps, the chunks of several functionals at one azimuth sharing a replay
//! and a sweep on lanes of their own (`Tape::block_second_order`); the route
//! choice counts a functional's lanes before anything is recorded.

use super::BilinearOutput;
use crate::ad::{
    ComplexSecondOrderWork, Dual, MAX_BLOCKS, SecondOrderWork, Tape, Taped, kept, with_lane_scratch,
};
use crate::independent::Independent;
use crate::linear::LinearError;
use crate::linear::linearize::LinearModel;
use crate::linear::multiblade::MultibladeTransform;
use crate::model::Helicopter;
use crate::trim::sensitivity::TrimEquations;
use faer::Mat;
use faer::linalg::solvers::Solve;

/// A representative azimuth: a sample whose model is linearized, and the
/// samples whose model is its own with the blades relabelled.
#[derive(Clone)]
struct Representative {
    /// Index of the azimuth sample.
    index: usize,
    psi: f64,
    /// The azimuth samples whose model is this one's: (sample, σ) with
    /// J_i[a, b] = J_r[σ(a), σ(b)], σ = None for this sample itself.
    members: Vec<(usize, Option<Vec<usize>>)>,
}

/// A residual recording's tape as `ad::kept` keeps it: a kind of its own,
/// apart from the trim's tapes of λᵀR_Φ (`TrimEquations::shape_gradients`),
/// since a kept value is handed out by its kind, whatever its size. Of one
/// kind, the next baseline's recordings (595 000 nodes at 40 elements) took
/// the trim's small tapes and grew them, faulting in every page again, and
/// the trim took the large ones.
#[derive(Default)]
struct RecordingTape(Tape<0>);

/// The residual at one representative azimuth, recorded.
struct AzimuthRecording {
    tape: Tape<0>,
    /// The residual's rows on the tape.
    residual: Vec<Taped<0>>,
}

/// The gradient of one output's real and imaginary part with respect to
/// the trim unknowns and the modal basis (mode by mode over the blade's
/// DOFs, flattened).
#[derive(Debug, Clone)]
pub struct OutputGradient {
    pub re_unknowns: Vec<f64>,
    pub re_shapes: Vec<f64>,
    pub im_unknowns: Vec<f64>,
    pub im_shapes: Vec<f64>,
}

/// The gradient of one functional with respect to the trim unknowns and the
/// modal basis (mode by mode over the blade's DOFs, flattened).
#[derive(Debug, Clone)]
pub struct FunctionalGradient {
    pub unknowns: Vec<f64>,
    pub shapes: Vec<f64>,
}

/// What the passes need of a baseline's linear model, before anything is
/// recorded: its representative azimuths and the multiblade transforms.
/// From it alone an output's (ŵ, δ) pairs and a functional's lanes are
/// known, and so what the adjoint route would cost.
#[derive(Clone)]
pub struct PassPlan {
    representatives: Vec<Representative>,
    n: usize,
    /// 𝒯_i and 𝒯_i⁻¹ per azimuth sample.
    transforms: Vec<(Mat<f64>, Mat<f64>)>,
    /// Residual rows whose Jacobian is constant (the blade modes'
    /// ẋ_q − q̇): no second derivatives, no lanes of a functional.
    constant_rows: Vec<usize>,
}

/// The recordings of a baseline's residual at its representative azimuths
/// (module header), with the plan they follow.
pub struct AdjointPasses {
    plan: PassPlan,
    /// One per representative, in the plan's order.
    azimuths: Vec<AzimuthRecording>,
    n_unknowns: usize,
    n_shapes: usize,
    /// Operations recorded, over every azimuth.
    pub tape_length: usize,
}

/// The lanes of some functionals at every representative azimuth
/// ([`PassPlan::functional_lanes`]), in the order of the functionals.
pub struct FunctionalLanes {
    factors: Vec<Vec<FunctionalFactors>>,
    /// Lanes of one pass, over every representative.
    pass_lanes: usize,
}

impl FunctionalLanes {
    /// No functionals.
    pub fn none() -> FunctionalLanes {
        FunctionalLanes {
            factors: Vec::new(),
            pass_lanes: 0,
        }
    }

    /// What the functionals cost in passes of one output: a replay's cost
    /// is about proportional to its lanes (docs/total-sensitivities.md,
    /// "Two exact routes").
    pub fn passes(&self) -> f64 {
        let lanes: usize = self.factors.iter().flatten().map(|f| f.lanes.ncols()).sum();
        lanes as f64 / self.pass_lanes.max(1) as f64
    }
}

/// Outputs one task of the passes takes in turn (its scratch reused).
const OUTPUTS_PER_TASK: usize = 8;

/// The largest number of lanes a pass carries (2·N_b for 16 blades).
const MAX_LANES: usize = 32;

/// The most lanes of one replay of a functional: its lanes are taken in
/// the fewest replays of at most this many (a replay's cost grows
/// with its lanes, and so does its scratch: per recorded node 2·L + 1
/// numbers).
const FUNCTIONAL_LANES: usize = 20;

/// One real functional of the outputs: (output index, c_re, c_im) terms,
/// F = Σ c_re Re s + c_im Im s.
pub type Functional = Vec<(usize, f64, f64)>;

/// `$call` with the const `$c` the smallest of the literals that is at
/// least `$lanes` (the replays' lane counts are compile-time constants).
macro_rules! with_lanes {
    ($lanes:expr, [$($l:literal),*], |$c:ident| $call:expr) => {
        match $lanes {
            $(x if x <= $l => {
                const $c: usize = $l;
                $call
            })*
            x => unreachable!("{x} lanes: more than any replay carries (checked before)"),
        }
    };
}

/// The (ŵ, δ) pairs of some outputs at one representative azimuth (module
/// header), in the representative's blade labels: per member one matrix of
/// each part, column 2j the real and 2j + 1 the imaginary part of output j.
struct MemberPairs {
    /// ŵ per member, n × 2K.
    weights: Vec<Mat<f64>>,
    /// δ's x part per member, n × 2K.
    states: Vec<Mat<f64>>,
    /// γ = K b + g e_in, inputs × 2K.
    gamma: Mat<f64>,
    /// δ's ẋ part per member, A_r δ_x + B_r γ, n × 2K.
    rates: Vec<Mat<f64>>,
}

/// A functional's W at one representative azimuth as a sum of as few
/// products as its rank: W = Σ_i l_i s_iᵀ, from its thin singular value
/// decomposition U Σ Vᵀ (l_i = σ_i u_i, s_i = v_i) after its rows and
/// columns are scaled to a largest entry of one, the singular values below
/// [`RANK_TOLERANCE`] × the largest left out. Then
/// tr(J W) = Σ_i s_iᵀ J l_i: one lane l_i on (x, ẋ, u) per product, its
/// seed s_i on the residual rows. W sums 2·N_b pairs per plan frequency
/// (224 into 36 nonzero columns for an axis of the BO-105), but its rank
/// is 14-16: the resolvent vectors of neighbouring frequencies are nearly
/// parallel. Unscaled, the sweeps' rounding on rows where W is small but
/// the second derivatives large left 3.6e-8 of a metric's scale against
/// the forward route; scaled, 1.2e-13.
struct FunctionalFactors {
    /// l_i, one column each: (2n + 4) × rank.
    lanes: Mat<f64>,
    /// s_i, one column each: n × rank.
    seeds: Mat<f64>,
}

/// The singular values of a functional's W that [`FunctionalFactors`]
/// keeps: above this fraction of the largest, below the accuracy of the
/// resolvent vectors W is made of. Measured at the BO-105, 80 kt, against
/// the forward route: 8.5e-14 of the metrics' scales with ranks 14-16
/// (every value kept: 1.2e-13 with 16-19; 1e-12: 2.0e-12 with 13-15).
const RANK_TOLERANCE: f64 = 1e-13;

impl FunctionalFactors {
    /// Every column of W as its own product, l_k = W e_k and s_k = e_k:
    /// exact, only more lanes (the decomposition's fallback).
    fn every_column(w: faer::MatRef<'_, f64>) -> FunctionalFactors {
        FunctionalFactors {
            lanes: w.to_owned(),
            seeds: Mat::identity(w.ncols(), w.ncols()),
        }
    }

    fn of(w: faer::MatRef<'_, f64>) -> FunctionalFactors {
        let (m, n) = w.shape();
        let size = m.min(n);
        // rows and columns scaled to a largest entry of one (R⁻¹ W C⁻¹):
        // the decomposition's rounding is then relative to each row's and
        // column's own size, as the lanes' would be without it
        let scale = |v: f64| if v > 0.0 { v } else { 1.0 };
        let row: Vec<f64> = (0..m)
            .map(|q| scale((0..n).fold(0.0f64, |a, k| a.max(w[(q, k)].abs()))))
            .collect();
        let col: Vec<f64> = (0..n)
            .map(|k| scale((0..m).fold(0.0f64, |a, q| a.max((w[(q, k)] / row[q]).abs()))))
            .collect();
        let scaled = Mat::from_fn(m, n, |q, k| w[(q, k)] / row[q] / col[k]);
        let mut s = faer::diag::Diag::<f64>::zeros(size);
        let mut u = Mat::<f64>::zeros(m, size);
        let mut v = Mat::<f64>::zeros(n, size);
        let par = faer::Par::Seq;
        let thin = faer::linalg::svd::ComputeSvdVectors::Thin;
        let req = faer::linalg::svd::svd_scratch::<f64>(m, n, thin, thin, par, Default::default());
        let mut buf = faer::dyn_stack::MemBuffer::new(req);
        let stack = faer::dyn_stack::MemStack::new(&mut buf);
        let converged = faer::linalg::svd::svd(
            scaled.as_ref(),
            s.as_mut(),
            Some(u.as_mut()),
            Some(v.as_mut()),
            par,
            stack,
            Default::default(),
        );
        if converged.is_err() {
            return FunctionalFactors::every_column(w);
        }
        let largest = if size > 0 { s[0] } else { 0.0 };
        let rank = (0..size)
            .take_while(|&i| s[i] > RANK_TOLERANCE * largest)
            .count();
        FunctionalFactors {
            lanes: Mat::from_fn(m, rank, |q, i| row[q] * u[(q, i)] * s[i]),
            seeds: Mat::from_fn(n, rank, |k, i| col[k] * v[(k, i)]),
        }
    }
}

impl PassPlan {
    /// The plan of `heli`'s passes at the representative azimuths of `lin`.
    pub fn new(heli: &Helicopter, lin: &LinearModel) -> Result<PassPlan, LinearError> {
        let rot = &lin.rotating;
        let lay = &heli.layout;
        let mut representatives: Vec<Representative> = rot
            .azimuths
            .iter()
            .enumerate()
            .filter(|(i, _)| rot.relabelled[*i].is_none())
            .map(|(i, &psi)| Representative {
                index: i,
                psi,
                members: vec![(i, None)],
            })
            .collect();
        for (i, r) in rot.relabelled.iter().enumerate() {
            if let Some((r, sigma)) = r {
                let rep = representatives
                    .iter_mut()
                    .find(|a| a.index == *r)
                    .expect("a relabelled azimuth's representative is differenced");
                rep.members.push((i, Some(sigma.clone())));
            }
        }
        if let Some(a) = representatives
            .iter()
            .find(|a| 2 * a.members.len() > MAX_LANES)
        {
            return Err(LinearError::DimensionMismatch {
                what: "adjoint pass lanes",
                expected: format!("at most {} azimuths per representative", MAX_LANES / 2),
                found: format!("{} at ψ = {}", a.members.len(), a.psi),
            });
        }
        let transform = MultibladeTransform::new(&rot.azimuths, lin.omega, lay)?;
        let transforms = (0..rot.azimuths.len())
            .map(|i| transform.azimuth_transforms(i))
            .collect();
        Ok(PassPlan {
            representatives,
            n: lay.n_states(),
            transforms,
            constant_rows: constant_rows(lay),
        })
    }

    /// The lanes of each functional at every representative azimuth
    /// (module header, "Functionals"): its W = Σ_l δ_l ω_lᵀ over every
    /// term, factored to its rank ([`FunctionalFactors`]). The
    /// functionals are independent.
    pub(super) fn functional_lanes(
        &self,
        lin: &LinearModel,
        outputs: &[BilinearOutput<'_>],
        functionals: &[Functional],
        run: &impl Independent,
    ) -> FunctionalLanes {
        // every term's pairs once per azimuth, all outputs at once (an
        // axis' functionals share its frequencies); `column[o]`: output o's
        // place among them
        let used: Vec<usize> = functionals
            .iter()
            .flatten()
            .map(|t| t.0)
            .collect::<std::collections::BTreeSet<usize>>()
            .into_iter()
            .collect();
        let mut column = vec![usize::MAX; outputs.len()];
        for (j, &o) in used.iter().enumerate() {
            column[o] = j;
        }
        let used_outputs: Vec<&BilinearOutput<'_>> = used.iter().map(|&o| &outputs[o]).collect();
        let pairs: Vec<MemberPairs> = self
            .representatives
            .iter()
            .map(|rep| self.member_pairs(lin, rep, &used_outputs))
            .collect();
        let factors = run.map(functionals.len(), |f| {
            pairs
                .iter()
                .map(|p| self.functional_factors(p, &column, &functionals[f]))
                .collect()
        });
        FunctionalLanes {
            factors,
            pass_lanes: self
                .representatives
                .iter()
                .map(|r| 2 * r.members.len())
                .sum(),
        }
    }

    /// A functional's W = Σ_l δ_l ω_lᵀ at one representative azimuth from
    /// its terms' `pairs` there (output o's in its columns `column[o]`),
    /// factored to its rank.
    fn functional_factors(
        &self,
        pairs: &MemberPairs,
        column: &[usize],
        functional: &Functional,
    ) -> FunctionalFactors {
        let n = self.n;
        let members = pairs.weights.len();
        // W = D Ωᵀ, its (x, ẋ, u) rows stacked: (2n + 4) × n, one product
        // of D's columns δ_l and Ω's ω_l per term, member and part; Ω is
        // zero on the rows whose Jacobian is constant (no lanes there)
        let terms = 2 * members * functional.len();
        let mut d = Mat::<f64>::zeros(2 * n + 4, terms);
        let mut omega = Mat::<f64>::zeros(n, terms);
        let mut t = 0;
        for &(o, c_re, c_im) in functional {
            let j = column[o];
            for m in 0..members {
                let w = &pairs.weights[m];
                for part in 0..2 {
                    let c = 2 * j + part;
                    for q in 0..n {
                        d[(q, t)] = pairs.states[m][(q, c)];
                        d[(n + q, t)] = pairs.rates[m][(q, c)];
                        // Re s = Σ ŵ_reᵀJδ_re − ŵ_imᵀJδ_im, Im s = Σ ŵ_reᵀJδ_im + ŵ_imᵀJδ_re
                        let (w_re, w_im) = (w[(q, 2 * j)], w[(q, 2 * j + 1)]);
                        omega[(q, t)] = if part == 0 {
                            w_re * c_re + w_im * c_im
                        } else {
                            w_im * -c_re + w_re * c_im
                        };
                    }
                    for i in 0..pairs.gamma.nrows() {
                        d[(2 * n + i, t)] = pairs.gamma[(i, c)];
                    }
                    t += 1;
                }
            }
        }
        for &k in &self.constant_rows {
            omega.row_mut(k).fill(0.0);
        }
        let w = &d * omega.transpose();
        FunctionalFactors::of(w.as_ref())
    }

    /// The (ŵ, δ) pairs of `outputs` at the representative azimuth `rec`,
    /// all outputs in each product.
    fn member_pairs(
        &self,
        lin: &LinearModel,
        rec: &Representative,
        outputs: &[&BilinearOutput<'_>],
    ) -> MemberPairs {
        let n = self.n;
        let rot = &lin.rotating;
        let n_psi = rot.azimuths.len() as f64;
        let k = 2 * outputs.len();
        // column 2j: output j's real part, 2j + 1 its imaginary part
        let a = Mat::from_fn(n, k, |r, c| {
            let o = outputs[c / 2];
            let sign = if o.conjugate_a { -1.0 } else { 1.0 };
            match c % 2 {
                0 => o.a_re[r],
                _ => o.a_im.map_or(0.0, |v| sign * v[r]),
            }
        });
        let b = Mat::from_fn(n, k, |r, c| {
            let o = outputs[c / 2];
            match c % 2 {
                0 => o.b_re[r],
                _ => o.b_im.map_or(0.0, |v| v[r]),
            }
        });
        // γ = K b + g e_in
        let mut gamma = &lin.feedback * &b;
        for (j, o) in outputs.iter().enumerate() {
            if let Some((i, g)) = o.input {
                gamma[(i, 2 * j)] += g;
            }
        }
        let r = rec.index;
        // −1/N_ψ: the average and ŵ = −M⁻ᵀ α
        let scale = -1.0 / n_psi;
        let relabel = |m: Mat<f64>, sigma: &Option<Vec<usize>>| match sigma {
            None => m,
            Some(s) => {
                let mut p = Mat::<f64>::zeros(n, k);
                for c in 0..k {
                    for q in 0..n {
                        p[(s[q], c)] = m[(q, c)];
                    }
                }
                p
            }
        };
        let mut weights = Vec::with_capacity(rec.members.len());
        let mut states = Vec::with_capacity(rec.members.len());
        for (i, sigma) in &rec.members {
            let (t, t_inv) = &self.transforms[*i];
            let mut w = relabel(t_inv.transpose() * &a * scale, sigma);
            rot.df_dxdot[r].solve_transpose_in_place(w.as_mut());
            weights.push(w);
            states.push(relabel(t * &b, sigma));
        }
        let (a_r, b_r) = (&rot.a[r], &rot.b[r]);
        let rates = states.iter().map(|d| a_r * d + b_r * &gamma).collect();
        MemberPairs {
            weights,
            states,
            gamma,
            rates,
        }
    }
}

impl AdjointPasses {
    /// Records the residual of `heli` at the representative azimuths of
    /// `plan`, trimmed at the unknowns `y` of `eq`, the azimuths
    /// (independent) run as `run` chooses.
    pub fn record(
        heli: &Helicopter,
        eq: &TrimEquations<'_>,
        y: &[f64],
        plan: &PassPlan,
        run: &impl Independent,
    ) -> AdjointPasses {
        let azimuths: Vec<AzimuthRecording> = run.map(plan.representatives.len(), |k| {
            let RecordingTape(mut tape) = kept::take();
            let psi = plan.representatives[k].psi;
            let mut residual = record_residual(heli, eq, y, psi, &mut tape);
            // what the evaluation computes besides the residual (7 % of
            // the operations at the 10-element BO-105) is swept by no pass,
            // and the partial sums of what is left (44 % at 10 and 40
            // elements) need no lanes or adjoints of their own
            tape.retain_reaching_and_fold(&mut residual);
            AzimuthRecording { tape, residual }
        });
        let n_shapes = heli.modes.iter().map(Vec::len).sum();
        let tape_length = azimuths.iter().map(|a| a.tape.len()).sum();
        AdjointPasses {
            plan: plan.clone(),
            azimuths,
            n_unknowns: y.len(),
            n_shapes,
            tape_length,
        }
    }

    /// The gradient of every output (module header), in their order.
    pub(super) fn gradients(
        &self,
        lin: &LinearModel,
        outputs: &[BilinearOutput<'_>],
        run: &impl Independent,
    ) -> Vec<OutputGradient> {
        let lanes = 2 * self
            .plan
            .representatives
            .iter()
            .map(|a| a.members.len())
            .max()
            .unwrap_or(1);
        with_lanes!(lanes, [2, 4, 6, 8, 10, 12, 16, 24, 32], |L| self
            .gradients_in::<L, { 2 * L }>(lin, outputs, run))
    }

    /// The outputs in groups of [`OUTPUTS_PER_TASK`], the groups
    /// independent; in a group, two outputs share each replay and sweep
    /// (L lanes each, L2 = 2·L together; an odd one out has its own).
    fn gradients_in<const L: usize, const L2: usize>(
        &self,
        lin: &LinearModel,
        outputs: &[BilinearOutput<'_>],
        run: &impl Independent,
    ) -> Vec<OutputGradient> {
        const { assert!(L2 == 2 * L, "a pair carries twice an output's lanes") };
        let groups: Vec<&[BilinearOutput<'_>]> = outputs.chunks(OUTPUTS_PER_TASK).collect();
        run.map(groups.len(), |g| {
            let mut out = Vec::with_capacity(groups[g].len());
            for pair in groups[g].chunks(2) {
                match pair {
                    [a, b] => with_lane_scratch(|work: &mut ComplexSecondOrderWork<L2, 2>| {
                        out.extend(self.gradient::<L2, 2>(lin, [a, b], work));
                    }),
                    [a] => with_lane_scratch(|work: &mut ComplexSecondOrderWork<L, 1>| {
                        out.extend(self.gradient::<L, 1>(lin, [a], work));
                    }),
                    _ => unreachable!("chunks of two"),
                }
            }
            out
        })
        .into_iter()
        .flatten()
        .collect()
    }

    /// The gradients of P outputs: per representative azimuth one lane
    /// replay and one sweep for the real and imaginary parts of all P
    /// (output p on lanes p·LP/P onwards), each output's numbers those of
    /// its own sweep bit for bit (`Tape::complex_second_order`).
    fn gradient<const LP: usize, const P: usize>(
        &self,
        lin: &LinearModel,
        outputs: [&BilinearOutput<'_>; P],
        work: &mut ComplexSecondOrderWork<LP, P>,
    ) -> [OutputGradient; P] {
        let (n, ny, ns) = (self.plan.n, self.n_unknowns, self.n_shapes);
        let per = LP / P;
        let complex = outputs.map(|o| o.a_im.is_some() || o.b_im.is_some());
        let mut out: [OutputGradient; P] = std::array::from_fn(|p| OutputGradient {
            re_unknowns: vec![0.0; ny],
            re_shapes: vec![0.0; ns],
            im_unknowns: vec![0.0; if complex[p] { ny } else { 0 }],
            im_shapes: vec![0.0; if complex[p] { ns } else { 0 }],
        });
        let mut input_lanes: Vec<[f64; LP]> = Vec::new();
        let mut seeds: Vec<(Taped<0>, [f64; LP])> = Vec::new();
        for (rep, rec) in self.plan.representatives.iter().zip(&self.azimuths) {
            // the inputs' lanes: none on y and Φ; δ on (x, ẋ, u)
            input_lanes.clear();
            input_lanes.resize(ny + ns + 2 * n + 4, [0.0; LP]);
            // s = Σ ŵᵀJδ over the members, complex (Re s = Σ ŵ_reᵀJδ_re −
            // ŵ_imᵀJδ_im, Im s = Σ ŵ_reᵀJδ_im + ŵ_imᵀJδ_re): both parts in one
            // replay and one sweep
            seeds.clear();
            seeds.extend(rec.residual.iter().map(|f| (*f, [0.0; LP])));
            let MemberPairs {
                weights,
                states,
                gamma,
                rates,
            } = self.plan.member_pairs(lin, rep, &outputs);
            for p in 0..P {
                let lanes = &mut input_lanes[ny + ns..];
                let (lanes_x, rest) = lanes.split_at_mut(n);
                let (lanes_xd, lanes_u) = rest.split_at_mut(n);
                for (j, (d, rate)) in states.iter().zip(&rates).enumerate() {
                    for part in 0..2 {
                        let (c, l) = (2 * p + part, p * per + 2 * j + part);
                        for q in 0..n {
                            lanes_x[q][l] = d[(q, c)];
                            lanes_xd[q][l] = rate[(q, c)];
                        }
                        for (i, lane) in lanes_u.iter_mut().enumerate() {
                            lane[l] = gamma[(i, c)];
                        }
                    }
                }
                for (row, (_, s)) in seeds.iter_mut().enumerate() {
                    for (j, w) in weights.iter().enumerate() {
                        s[p * per + 2 * j] = w[(row, 2 * p)];
                        s[p * per + 2 * j + 1] = w[(row, 2 * p + 1)];
                    }
                }
            }
            rec.tape.complex_second_order(&input_lanes, &seeds, work);
            for (p, out) in out.iter_mut().enumerate() {
                for part in 0..if complex[p] { 2 } else { 1 } {
                    let g = work.input_adjoints_of(p, part);
                    let (gu, gs) = if part == 0 {
                        (&mut out.re_unknowns, &mut out.re_shapes)
                    } else {
                        (&mut out.im_unknowns, &mut out.im_shapes)
                    };
                    gu.iter_mut().zip(&g[..ny]).for_each(|(a, b)| *a += b);
                    gs.iter_mut()
                        .zip(&g[ny..ny + ns])
                        .for_each(|(a, b)| *a += b);
                }
            }
        }
        out
    }

    /// The gradient of each functional with respect to the trim unknowns and
    /// the modal basis (module header, "Functionals"), in the order of
    /// `lanes` ([`PassPlan::functional_lanes`]): per representative
    /// azimuth its lanes in the fewest chunks of at most
    /// [`FUNCTIONAL_LANES`] lanes, and the chunks of every functional there
    /// packed into shared replays ([`replays_of`]), each chunk a seed of its
    /// own on its own lanes (`Tape::block_second_order`). The replays are
    /// independent; each chunk's gradient is bit for bit what a replay of
    /// its own gives, and a functional's are summed in the order of its
    /// representatives and chunks, so the packing changes no number.
    pub(super) fn functional_gradients(
        &self,
        lanes: &FunctionalLanes,
        run: &impl Independent,
    ) -> Vec<FunctionalGradient> {
        let factors = &lanes.factors;
        // per representative, its chunks: (functional, first lane, count)
        let replays: Vec<(usize, Vec<Chunk>)> = (0..self.azimuths.len())
            .flat_map(|r| {
                let chunks = factors
                    .iter()
                    .enumerate()
                    .flat_map(|(f, per_rep)| chunks_of(f, per_rep[r].lanes.ncols()))
                    .collect();
                replays_of(chunks).into_iter().map(move |c| (r, c))
            })
            .collect();
        let gradients = run.map(replays.len(), |k| {
            let (r, chunks) = &replays[k];
            let total: usize = chunks.iter().map(|c| c.count).sum();
            let rec = &self.azimuths[*r];
            with_lanes!(total, [2, 4, 6, 8, 10, 12, 14, 16, 18, 20], |C| {
                match chunks.len() {
                    1 => with_lane_scratch(|work: &mut SecondOrderWork<C, 1>| {
                        self.chunk_gradients(rec, factors, *r, chunks, work)
                    }),
                    2 => with_lane_scratch(|work: &mut SecondOrderWork<C, 2>| {
                        self.chunk_gradients(rec, factors, *r, chunks, work)
                    }),
                    _ => with_lane_scratch(|work: &mut SecondOrderWork<C, MAX_BLOCKS>| {
                        self.chunk_gradients(rec, factors, *r, chunks, work)
                    }),
                }
            })
        });
        // each functional's chunks in the order of its representatives and lanes
        let mut found: std::collections::BTreeMap<(usize, usize, usize), &[f64]> =
            std::collections::BTreeMap::new();
        for ((r, chunks), g) in replays.iter().zip(&gradients) {
            for (c, g) in chunks.iter().zip(g) {
                found.insert((c.functional, *r, c.first), g);
            }
        }
        let (ny, ns) = (self.n_unknowns, self.n_shapes);
        let mut out: Vec<FunctionalGradient> = (0..factors.len())
            .map(|_| FunctionalGradient {
                unknowns: vec![0.0; ny],
                shapes: vec![0.0; ns],
            })
            .collect();
        for ((f, _, _), g) in found {
            let o = &mut out[f];
            o.unknowns
                .iter_mut()
                .zip(&g[..ny])
                .for_each(|(a, b)| *a += b);
            o.shapes
                .iter_mut()
                .zip(&g[ny..ny + ns])
                .for_each(|(a, b)| *a += b);
        }
        out
    }

    /// The input adjoints of each of `chunks` (functionals' lanes at the
    /// representative `r`, recorded in `rec`) from one replay and one sweep
    /// of C lanes, chunk after chunk on them: B blocks of a blocked sweep,
    /// or one chunk alone the plain sweep of one seed (a blocked one reads
    /// its block's bounds at every node).
    fn chunk_gradients<const C: usize, const B: usize>(
        &self,
        rec: &AzimuthRecording,
        factors: &[Vec<FunctionalFactors>],
        r: usize,
        chunks: &[Chunk],
        work: &mut SecondOrderWork<C, B>,
    ) -> Vec<Vec<f64>> {
        let (ny, ns) = (self.n_unknowns, self.n_shapes);
        let rows = factors[chunks[0].functional][r].lanes.nrows();
        let mut input_lanes: Vec<[f64; C]> = vec![[0.0; C]; ny + ns + rows];
        let mut seeds: Vec<(Taped<0>, [f64; C])> =
            rec.residual.iter().map(|&row| (row, [0.0; C])).collect();
        let mut blocks = [(0, 0); B];
        let mut next = 0;
        for (b, c) in chunks.iter().enumerate() {
            let f = &factors[c.functional][r];
            for l in 0..c.count {
                for (q, lane) in input_lanes[ny + ns..].iter_mut().enumerate() {
                    lane[next + l] = f.lanes[(q, c.first + l)];
                }
                for (k, (_, seed)) in seeds.iter_mut().enumerate() {
                    seed[next + l] = f.seeds[(k, c.first + l)];
                }
            }
            blocks[b] = (next, next + c.count);
            next += c.count;
        }
        for block in &mut blocks[chunks.len()..] {
            *block = (next, next);
        }
        if B == 1 {
            let seeds: Vec<(Taped<0>, [[f64; C]; B])> =
                seeds.into_iter().map(|(v, s)| (v, [s; B])).collect();
            rec.tape.second_order(&input_lanes, work);
            rec.tape.second_order_sweep(&seeds, work);
        } else {
            rec.tape
                .block_second_order(&input_lanes, &seeds, &blocks, work);
        }
        (0..chunks.len())
            .map(|g| work.input_adjoints(g)[..ny + ns].to_vec())
            .collect()
    }
}

/// Some lanes of one functional at one representative azimuth: its
/// products `first..first + count`.
#[derive(Debug, Clone, Copy)]
struct Chunk {
    functional: usize,
    first: usize,
    count: usize,
}

/// The chunks of functional `f`'s `rank` products: the fewest of at most
/// [`FUNCTIONAL_LANES`], of equal size but the last.
fn chunks_of(f: usize, rank: usize) -> impl Iterator<Item = Chunk> {
    let per = rank.div_ceil(rank.div_ceil(FUNCTIONAL_LANES).max(1)).max(1);
    (0..rank).step_by(per).map(move |first| Chunk {
        functional: f,
        first,
        count: per.min(rank - first),
    })
}

/// `chunks` packed into replays of at most [`FUNCTIONAL_LANES`] lanes and
/// [`MAX_BLOCKS`] chunks, largest first, each into the first replay it
/// fits (first-fit decreasing). A replay's cost is mostly its lanes', but
/// not only: at the 10-element BO-105 the two rank-2 functionals of the
/// three-metric request cost 7.1 ms in replays of their own and 4.7 ms in
/// the distance functionals' (docs/total-sensitivities.md).
fn replays_of(mut chunks: Vec<Chunk>) -> Vec<Vec<Chunk>> {
    chunks.sort_by_key(|c| std::cmp::Reverse(c.count));
    let mut replays: Vec<(usize, Vec<Chunk>)> = Vec::new();
    for c in chunks {
        match replays
            .iter_mut()
            .find(|(lanes, r)| lanes + c.count <= FUNCTIONAL_LANES && r.len() < MAX_BLOCKS)
        {
            Some((lanes, r)) => {
                *lanes += c.count;
                r.push(c);
            }
            None => replays.push((c.count, vec![c])),
        }
    }
    replays.into_iter().map(|(_, r)| r).collect()
}

impl Drop for AdjointPasses {
    /// The recordings' tapes are kept on this thread for the next
    /// baseline's (`ad::kept`): 10 MB each at 10 elements, 41 MB at 40.
    fn drop(&mut self) {
        for a in self.azimuths.drain(..) {
            kept::keep(RecordingTape(a.tape));
        }
    }
}

/// Residual rows whose Jacobian is constant, so that a functional carries no
/// lanes for them: each blade mode's ẋ_q − q̇ (`Helicopter::assemble`).
pub(super) fn constant_rows(lay: &crate::model::layout::StateLayout) -> Vec<usize> {
    (0..lay.n_blades())
        .flat_map(|k| (0..lay.n_modes()).map(move |j| lay.blade_position(k, j)))
        .collect()
}

/// Records the residual at ψ from the trim unknowns and the modal basis as
/// the tape's inputs (in that order), through the periodic state, then
/// (x, ẋ, u) offsets of value zero that carry the directions' lanes.
fn record_residual(
    heli: &Helicopter,
    eq: &TrimEquations<'_>,
    y: &[f64],
    psi: f64,
    tape: &mut Tape<0>,
) -> Vec<Taped<0>> {
    let n = heli.layout.n_states();
    let mut ws = heli.workspace::<Taped<0>>();
    tape.record(|rec| {
        let var = |v: f64| rec.variable(Dual::new(v, []));
        let yv: Vec<Taped<0>> = y.iter().map(|&v| var(v)).collect();
        let basis: Vec<Vec<Taped<0>>> = heli
            .modes
            .iter()
            .map(|phi| phi.iter().map(|&v| var(v)).collect())
            .collect();
        let (x, xd, u) = eq.periodic_state_of(&yv, psi);
        let offset =
            |v: &[Taped<0>]| -> Vec<Taped<0>> { v.iter().map(|&a| a + var(0.0)).collect() };
        let x = offset(&x);
        let xd = offset(&xd);
        let uo = offset(&u);
        let u = [uo[0], uo[1], uo[2], uo[3]];
        let blades: Vec<_> = (0..heli.layout.n_blades())
            .map(|k| heli.contribution_of_in(&basis, &x, &xd, &u, psi, k, &mut ws))
            .collect();
        let mut f = vec![Taped::<0>::default(); n];
        heli.assemble(&x, &xd, &u, &blades, &mut f);
        f
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A W of known rank whose rows and columns differ in size by up to
    /// 1e13 (as W's x, ẋ and u rows do), its small rows not in the span of
    /// its large ones: the factors give every entry back to rounding of
    /// its own row and column's size, with as many lanes as the rank, and
    /// a zero W none. (What the scaling protects, the rounding of a
    /// functional's sweep, `tests/total_sensitivity.rs` checks against the
    /// forward route.)
    #[test]
    fn factors_give_back_a_badly_scaled_matrix_of_known_rank() {
        let (m, n, half) = (40, 24, 3);
        let mut rng = crate::pseudo_random::Lcg(12345);
        let mut next = || rng.centered();
        // rows 0..20 from one rank-3 product, rows 20..40 from another
        let a = Mat::from_fn(m, half, |_, _| next());
        let b = [
            Mat::from_fn(n, half, |_, _| next()),
            Mat::from_fn(n, half, |_, _| next()),
        ];
        let row = |q: usize| {
            if q < m / 2 {
                1.0
            } else {
                10f64.powi(-6 - (q % 5) as i32)
            }
        };
        let col = |k: usize| 10f64.powi(-((k % 4) as i32));
        let w = Mat::from_fn(m, n, |q, k| {
            let b = &b[usize::from(q >= m / 2)];
            row(q) * col(k) * (0..half).map(|i| a[(q, i)] * b[(k, i)]).sum::<f64>()
        });
        let f = FunctionalFactors::of(w.as_ref());
        assert_eq!(f.lanes.ncols(), 2 * half);
        assert_eq!(f.seeds.ncols(), 2 * half);
        let back = &f.lanes * f.seeds.transpose();
        let mut worst = 0.0f64;
        for q in 0..m {
            for k in 0..n {
                worst = worst.max((back[(q, k)] - w[(q, k)]).abs() / (row(q) * col(k)));
            }
        }
        assert!(worst <= 1e-12, "{worst:e}");
        let none = FunctionalFactors::of(Mat::<f64>::zeros(m, n).as_ref());
        assert_eq!(none.lanes.ncols(), 0, "a zero W carries no lanes");
        // the fallback when the decomposition does not converge: W back
        // exactly (each product one column times a unit vector), one lane a
        // column
        let all = FunctionalFactors::every_column(w.as_ref());
        assert_eq!(all.lanes.ncols(), n);
        assert_eq!(&all.lanes * all.seeds.transpose(), w);
    }
}
