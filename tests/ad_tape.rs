//! The reverse tape (`rotorsweep::ad::tape`) on the real blade contribution
//! (BO-105 trimmed at 80 kt, blade 1 at ψ = 0.3 rad, its 38 inputs z and its
//! outputs g: the modal residual, the loads on the body and the aerodynamic
//! hub loads), against forward duals it was not derived from:
//! - the gradient of `Taped<0>` against the Jacobian of `Dual<38>`;
//! - the second-order adjoint of `Taped<8>`, ∇_z s for s = Σ_l ω_lᵀ J δ_l
//!   with random directions δ_l and seeds ω_l, and the lane adjoints Jᵀω_l,
//!   against `Dual<38, Dual<1>>` run once per direction (the Jacobian and its
//!   derivative along δ_l), to 1e-10 relative;
//! - the value parts bit for bit those of `Dual<8>` (and of `f64` for
//!   `Taped<0>`);
//! - two sweeps of one recording equal to two recordings;
//! - one scratch carried from a recording to a smaller and back to the
//!   first (as the adjoint passes keep theirs, one per thread) gives bit for
//!   bit what a fresh scratch gives.
#[path = "common/blade_case.rs"]
mod blade_case;

use blade_case::{Case, PSI, case, lifted};
use rotorsweep::ad::{Adjoint, Dual, Scalar, SecondOrderWork, Tape, Taped};
use rotorsweep::model::BladeContribution;
use std::sync::LazyLock;

static CASE: LazyLock<Case> = LazyLock::new(case);

/// Inputs of the case.
const Z: usize = 38;
/// Lanes of the second-order checks.
const L: usize = 8;

/// The outputs of blade 1's contribution: its modal residual (the case's
/// modes), the force and moment on the body and the aerodynamic hub loads.
fn outputs<S: Scalar>(c: &Case, x: &[S], xd: &[S], u: &[S; 4]) -> Vec<S> {
    let mut ws = c.heli.workspace();
    let b: BladeContribution<S> = c.heli.contribution_of(x, xd, u, PSI, 0, &mut ws);
    let loads = [
        b.on_body.force,
        b.on_body.moment,
        b.aero_hub.force,
        b.aero_hub.moment,
    ];
    let mut g = b.modal[..c.heli.layout.n_modes()].to_vec();
    g.extend(loads.iter().flatten());
    g
}

/// Deterministic numbers in [−1, 1) (SplitMix64).
fn uniform(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// `count` sets of L deterministic lanes in [−1, 1).
fn random_lanes(count: usize, rng: &mut u64) -> Vec<[f64; L]> {
    (0..count)
        .map(|_| std::array::from_fn(|_| uniform(rng)))
        .collect()
}

/// Records the outputs on `tape` with input k a variable of lanes `lanes(k)`.
fn recorded<const N: usize>(
    c: &Case,
    tape: &mut Tape<N>,
    lanes: impl Fn(usize) -> [f64; N],
) -> Vec<Taped<N>> {
    tape.record(|r| {
        let (x, xd, u) = lifted(c, |k, v| r.variable(Dual::new(v, lanes(k))));
        outputs(c, &x, &xd, &u)
    })
}

/// The largest of |a_j − b_j| / ‖b‖_∞.
fn relative_error(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(scale > 0.0);
    a.iter()
        .zip(b)
        .map(|(a, b)| (a - b).abs() / scale)
        .fold(0.0, f64::max)
}

#[test]
fn gradient_matches_the_forward_jacobian() {
    let c = &*CASE;
    assert_eq!(c.inputs.len(), Z);
    let (x, xd, u) = lifted(c, |k, v| Dual::<Z>::variable(v, k));
    let forward = outputs(c, &x, &xd, &u);
    let mut rng = 7;
    let weights: Vec<f64> = forward.iter().map(|_| uniform(&mut rng)).collect();
    // Jᵀ w from the forward Jacobian
    let expected: Vec<f64> = (0..Z)
        .map(|j| {
            forward
                .iter()
                .zip(&weights)
                .map(|(g, w)| g.eps[j] * w)
                .sum()
        })
        .collect();
    let mut tape = Tape::<0>::new();
    let out = recorded(c, &mut tape, |_| []);
    let seeds: Vec<_> = out
        .iter()
        .zip(&weights)
        .map(|(g, w)| (*g, Adjoint::value(*w)))
        .collect();
    tape.reverse(&seeds);
    let gradient: Vec<f64> = tape.input_adjoints().map(|a| a.value).collect();
    let err = relative_error(&gradient, &expected);
    println!(
        "{} nodes; gradient: largest error / ‖Jᵀw‖∞ = {err:.1e}",
        tape.len()
    );
    assert!(err < 1e-12, "{err:e}");
}

#[test]
fn second_order_adjoint_matches_nested_duals() {
    let c = &*CASE;
    let mut rng = 11;
    let directions = random_lanes(Z, &mut rng);
    let mut tape = Tape::<L>::new();
    let out = recorded(c, &mut tape, |k| directions[k]);
    let omega = random_lanes(out.len(), &mut rng);
    let seeds: Vec<_> = out
        .iter()
        .zip(&omega)
        .map(|(g, w)| (*g, Adjoint::lanes(*w)))
        .collect();
    tape.reverse(&seeds);
    let adjoints: Vec<Adjoint<L>> = tape.input_adjoints().collect();

    let (hessian_term, lane_terms) = nested_terms(c, &directions, &omega);
    let values: Vec<f64> = adjoints.iter().map(|a| a.value).collect();
    let err = relative_error(&values, &hessian_term);
    println!("∇_z s: largest error / ‖∇_z s‖∞ = {err:.1e}");
    assert!(err < 1e-10, "∇_z s: {err:e}");
    for (l, expected) in lane_terms.iter().enumerate() {
        let lanes: Vec<f64> = adjoints.iter().map(|a| a.lanes[l]).collect();
        let err = relative_error(&lanes, expected);
        assert!(err < 1e-12, "Jᵀω_{l}: {err:e}");
    }
}

/// ∇_z Σ_l ω_lᵀ J δ_l and each Jᵀω_l from one nested evaluation per direction
/// (`Dual<Z, Dual<1>>`: g.eps[j].re = J_gj, g.eps[j].eps[0] = ∂(J δ_l)_g/∂z_j).
fn nested_terms(
    c: &Case,
    directions: &[[f64; L]],
    omega: &[[f64; L]],
) -> (Vec<f64>, Vec<Vec<f64>>) {
    let mut hessian_term = vec![0.0; Z];
    let mut lane_terms = vec![vec![0.0; Z]; L];
    for l in 0..L {
        let (x, xd, u) = lifted(c, |k, v| {
            Dual::<Z, Dual<1>>::new(
                Dual::new(v, [directions[k][l]]),
                std::array::from_fn(|j| Dual::constant(if j == k { 1.0 } else { 0.0 })),
            )
        });
        for (g, w) in outputs(c, &x, &xd, &u).iter().zip(omega) {
            for j in 0..Z {
                hessian_term[j] += w[l] * g.eps[j].eps[0];
                lane_terms[l][j] += w[l] * g.eps[j].re;
            }
        }
    }
    (hessian_term, lane_terms)
}

/// The lanes replayed on a recording made without them
/// (`Tape::<0>::second_order`) give the same second-order adjoint as the
/// nested duals, and a second sweep of one replay equals a replay of its own.
#[test]
fn lanes_replayed_on_a_plain_recording_match_nested_duals() {
    let c = &*CASE;
    let mut rng = 11;
    let directions = random_lanes(Z, &mut rng);
    let mut tape = Tape::<0>::new();
    let out = recorded(c, &mut tape, |_| []);
    let omega = random_lanes(out.len(), &mut rng);
    let seeds: Vec<(Taped<0>, [[f64; L]; 1])> =
        out.iter().zip(&omega).map(|(g, w)| (*g, [*w])).collect();
    let mut work = SecondOrderWork::<L>::default();
    tape.second_order(&directions, &mut work);
    tape.second_order_sweep(&seeds, &mut work);
    let replayed = work.input_adjoints(0).to_vec();
    let (expected, _) = nested_terms(c, &directions, &omega);
    let err = relative_error(&replayed, &expected);
    println!("replayed lanes: ∇_z s largest error / ‖∇_z s‖∞ = {err:.1e}");
    assert!(err < 1e-10, "{err:e}");
    // a second sweep of the same replay, other seeds, against a fresh replay
    let half: Vec<(Taped<0>, [[f64; L]; 1])> = seeds
        .iter()
        .map(|(g, w)| (*g, [w[0].map(|v| 0.5 * v)]))
        .collect();
    tape.second_order_sweep(&half, &mut work);
    let again = work.input_adjoints(0).to_vec();
    let mut fresh = SecondOrderWork::<L>::default();
    tape.second_order(&directions, &mut fresh);
    tape.second_order_sweep(&half, &mut fresh);
    assert_eq!(again, fresh.input_adjoints(0));
    // two seeds in one sweep: each the gradient of its own sweep
    let both: Vec<(Taped<0>, [[f64; L]; 2])> = seeds
        .iter()
        .zip(&half)
        .map(|((g, w), (_, h))| (*g, [w[0], h[0]]))
        .collect();
    let mut pair = SecondOrderWork::<L, 2>::default();
    tape.second_order(&directions, &mut pair);
    tape.second_order_sweep(&both, &mut pair);
    assert_eq!(pair.input_adjoints(0), &replayed[..]);
    assert_eq!(pair.input_adjoints(1), &again[..]);
    for (a, b) in again.iter().zip(&replayed) {
        assert!(
            (a - 0.5 * b).abs() <= 1e-12 * b.abs().max(1e-300) + 1e-300,
            "{a} against {b}/2"
        );
    }
}

/// A scratch reused from one recording to another (the passes keep one per
/// thread, `with_scratch` in `src/sensitivity/adjoint.rs`) leaves nothing
/// behind: a sweep of the blade, then of a small function of its first two
/// inputs, then of the blade again, each equal bit for bit to the same
/// sweep on a fresh scratch.
#[test]
fn a_reused_scratch_gives_what_a_fresh_one_gives() {
    let c = &*CASE;
    let mut rng = 5;
    let directions = random_lanes(Z, &mut rng);
    let mut blade = Tape::<0>::new();
    let out = recorded(c, &mut blade, |_| []);
    let seeds: Vec<(Taped<0>, [[f64; L]; 1])> = out
        .iter()
        .zip(random_lanes(out.len(), &mut rng))
        .map(|(g, w)| (*g, [w]))
        .collect();
    let mut small = Tape::<0>::new();
    let small_out = small.record(|r| {
        let x = r.variable(Dual::new(0.7, []));
        let y = r.variable(Dual::new(-0.4, []));
        [(x * y * x).sin() + y * y, x.atan2(y) * x]
    });
    let small_seeds: Vec<(Taped<0>, [[f64; L]; 1])> = small_out
        .iter()
        .zip(random_lanes(small_out.len(), &mut rng))
        .map(|(g, w)| (*g, [w]))
        .collect();
    let sweep = |tape: &Tape<0>,
                 lanes: &[[f64; L]],
                 seeds: &[(Taped<0>, [[f64; L]; 1])],
                 work: &mut SecondOrderWork<L>| {
        tape.second_order(lanes, work);
        tape.second_order_sweep(seeds, work);
        work.input_adjoints(0)
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<_>>()
    };
    let fresh = |tape: &Tape<0>, lanes: &[[f64; L]], seeds: &[(Taped<0>, [[f64; L]; 1])]| {
        sweep(tape, lanes, seeds, &mut SecondOrderWork::default())
    };
    let mut kept = SecondOrderWork::<L>::default();
    let blade_fresh = fresh(&blade, &directions, &seeds);
    assert_eq!(sweep(&blade, &directions, &seeds, &mut kept), blade_fresh);
    let small_lanes = &directions[..2];
    assert_eq!(
        sweep(&small, small_lanes, &small_seeds, &mut kept),
        fresh(&small, small_lanes, &small_seeds)
    );
    assert_eq!(sweep(&blade, &directions, &seeds, &mut kept), blade_fresh);
}

#[test]
fn value_parts_are_those_of_dual() {
    let c = &*CASE;
    let lanes = |k: usize| std::array::from_fn(|l| (k * L + l) as f64 * 0.01 - 1.0);
    let mut tape = Tape::<L>::new();
    let taped = recorded(c, &mut tape, lanes);
    let (x, xd, u) = lifted(c, |k, v| Dual::<L>::new(v, lanes(k)));
    let dual = outputs(c, &x, &xd, &u);
    let bits = |d: Dual<L>| {
        let mut v = vec![d.re.to_bits()];
        v.extend(d.eps.map(f64::to_bits));
        v
    };
    for (i, (t, d)) in taped.iter().zip(&dual).enumerate() {
        assert_eq!(bits(t.dual()), bits(*d), "output {i}");
    }
    let mut tape = Tape::<0>::new();
    let taped = recorded(c, &mut tape, |_| []);
    let plain = outputs(c, &c.x, &c.xd, &c.u);
    for (i, (t, p)) in taped.iter().zip(&plain).enumerate() {
        assert_eq!(t.value().to_bits(), p.to_bits(), "output {i}: f64");
    }
}

#[test]
fn a_second_sweep_equals_a_second_recording() {
    let c = &*CASE;
    let lanes = |k: usize| std::array::from_fn(|l| ((k + 3 * l) % 5) as f64 - 2.0);
    let seeds = |out: &[Taped<L>], s: f64| -> Vec<(Taped<L>, Adjoint<L>)> {
        out.iter()
            .enumerate()
            .map(|(i, g)| {
                let w = std::array::from_fn(|l| s * ((i + l) % 3) as f64 - 0.5);
                (*g, Adjoint { value: s, lanes: w })
            })
            .collect()
    };
    let sweep = |tape: &Tape<L>| tape.input_adjoints().collect::<Vec<_>>();
    let mut tape = Tape::<L>::new();
    let out = recorded(c, &mut tape, lanes);
    tape.reverse(&seeds(&out, 1.0));
    let first = sweep(&tape);
    tape.reverse(&seeds(&out, -0.3));
    let second = sweep(&tape);
    assert_ne!(first, second);
    for (s, expected) in [(1.0, &first), (-0.3, &second)] {
        let mut fresh = Tape::<L>::new();
        let out = recorded(c, &mut fresh, lanes);
        fresh.reverse(&seeds(&out, s));
        assert_eq!(&sweep(&fresh), expected, "seed scale {s}");
    }
}
