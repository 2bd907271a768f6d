//! The differentiation spike (docs/total-sensitivities.md, "What one
//! derivative costs"): one evaluation of the real blade contribution
//! (`Helicopter::contribution_of`, BO-105 trimmed at 80 kt, blade 1 at
//! ψ = 0.3 rad) in each scalar the residual path is written over:
//!
//! - `f64`, the plain evaluation;
//! - the project's forward duals `Dual<N>` with N = 1, 4, 8, 16, 32 and 38
//!   lanes (38: every input the blade contribution reads — its modal
//!   positions, rates and accelerations, the body's velocity, rates,
//!   attitude and accelerations, the inflow and the controls — so one
//!   evaluation gives its whole Jacobian);
//! - second order: `Dual<1, Dual<1>>` (a hyper-dual number) and
//!   `Dual<38, Dual<1>>` (the Jacobian's derivative along one direction: what
//!   a direction of the total sensitivities needs per blade azimuth);
//! - the project's reverse tape (`rotorsweep::ad::tape`): `tape_gradient`
//!   (`Taped<0>`: recording and one reverse sweep, the gradient of the
//!   output), `tape_hvp` (`Taped<L>`, L = 1 and 8 lanes: recording and one
//!   reverse sweep seeded on the output's lanes, the gradient of its
//!   directional derivatives: L Hessian–vector products) and
//!   `tape_second_sweep` (one more reverse sweep of an existing recording);
//! - with `--features ad-comparison`: num-dual's `Dual64`, `DualSVec64<N>`,
//!   `HyperDual64` and echidna's `Reverse<f64>` (gradient and
//!   forward-over-reverse HVP), behind the same scalar trait.
//!
//! `cargo bench --bench differentiation` (`--features ad-comparison` for the
//! other crates). Report ratios to the `f64` row of the same run.
use divan::{Bencher, black_box};
use rotorsweep::ad::{Adjoint, Dual, Scalar, Tape, Taped};
use rotorsweep::model::ModelWorkspace;

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    divan::main();
}

#[path = "../tests/common/blade_case.rs"]
mod blade_case;
use blade_case::{Case, case, contribution, lifted};

#[divan::bench]
fn plain_f64(b: Bencher) {
    let c = case();
    let mut ws = c.heli.workspace();
    b.bench_local(|| contribution(&c, black_box(&c.x), &c.xd, &c.u, &mut ws));
}

fn forward<const N: usize>(b: Bencher) {
    let c = case();
    let (x, xd, u) = lifted(&c, |k, v| Dual::<N>::variable(v, k % N));
    let mut ws = c.heli.workspace();
    b.bench_local(|| contribution(&c, black_box(&x), &xd, &u, &mut ws));
}

#[divan::bench(consts = [1, 4, 8, 15, 16, 19, 32, 38])]
fn dual<const N: usize>(b: Bencher) {
    forward::<N>(b)
}

/// Value and first derivatives along K directions, each with N lanes of
/// their own derivatives: the inner lanes are the directions (what one
/// evaluation of `sensitivity::direction` costs per blade and chunk).
fn second_order<const N: usize, const K: usize>(b: Bencher) {
    let c = case();
    let (x, xd, u) = lifted(&c, |k, v| {
        Dual::<N, Dual<K>>::new(
            Dual::new(
                v,
                std::array::from_fn(|l| 0.01 * (k as f64 + 1.0 + l as f64)),
            ),
            std::array::from_fn(|i| Dual::constant(if i == k % N { 1.0 } else { 0.0 })),
        )
    });
    let mut ws = c.heli.workspace();
    b.bench_local(|| contribution(&c, black_box(&x), &xd, &u, &mut ws));
}

#[divan::bench(consts = [1, 19, 38])]
fn dual_of_dual<const N: usize>(b: Bencher) {
    second_order::<N, 1>(b)
}

/// `Dual<K, Dual<19>>`: K directions outside, 19 Jacobian lanes inside
/// (contiguous, so their operations vectorize).
fn directions_over_jacobian_lanes<const K: usize>(b: Bencher) {
    let c = case();
    let (x, xd, u) = lifted(&c, |k, v| {
        let lane = |x: f64| {
            Dual::<19>::new(
                x,
                std::array::from_fn(|i| if i == k % 19 { 1.0 } else { 0.0 }),
            )
        };
        Dual::<K, Dual<19>>::new(
            lane(v),
            std::array::from_fn(|l| Dual::constant(0.01 * (k as f64 + 1.0 + l as f64))),
        )
    });
    let mut ws = c.heli.workspace();
    b.bench_local(|| contribution(&c, black_box(&x), &xd, &u, &mut ws));
}

#[divan::bench(consts = [1, 2, 4])]
fn directions_outside<const K: usize>(b: Bencher) {
    directions_over_jacobian_lanes::<K>(b)
}

/// `Dual<19, Dual<K>>`: 19 Jacobian lanes, K directions.
#[divan::bench(consts = [1, 2, 4, 8])]
fn jacobian_lanes_over_directions<const K: usize>(b: Bencher) {
    second_order::<19, K>(b)
}

/// The case's inputs on `tape` as variables of L lanes (lane k % L of input
/// k, as the `dual` rows) and the recorded output.
fn record<const L: usize>(
    c: &Case,
    tape: &mut Tape<L>,
    ws: &mut ModelWorkspace<Taped<L>>,
) -> Taped<L> {
    tape.record(|r| {
        let (x, xd, u) = lifted(c, |k, v| {
            r.variable(Dual::new(
                v,
                std::array::from_fn(|l| if l == k % L { 1.0 } else { 0.0 }),
            ))
        });
        contribution(c, &x, &xd, &u, ws)
    })
}

/// The seed of the reverse sweeps: every lane of the output (and its value
/// part when there are no lanes).
fn seed<const L: usize>() -> Adjoint<L> {
    Adjoint {
        value: if L == 0 { 1.0 } else { 0.0 },
        lanes: [1.0; L],
    }
}

/// Recording and one reverse sweep.
fn record_and_sweep<const L: usize>(b: Bencher) {
    let c = case();
    let mut tape = Tape::<L>::new();
    let mut ws = c.heli.workspace();
    b.bench_local(|| {
        let out = record(black_box(&c), &mut tape, &mut ws);
        tape.reverse(&[(out, seed())]);
        tape.input_adjoints().map(|a| a.value).sum::<f64>()
    });
}

#[divan::bench]
fn tape_gradient(b: Bencher) {
    record_and_sweep::<0>(b)
}

#[divan::bench(consts = [1, 8])]
fn tape_hvp<const L: usize>(b: Bencher) {
    record_and_sweep::<L>(b)
}

#[divan::bench(consts = [0, 1, 8])]
fn tape_second_sweep<const L: usize>(b: Bencher) {
    let c = case();
    let mut tape = Tape::<L>::new();
    let mut ws = c.heli.workspace();
    let out = record(&c, &mut tape, &mut ws);
    b.bench_local(|| {
        tape.reverse(&[(black_box(out), seed())]);
        tape.input_adjoints().map(|a| a.value).sum::<f64>()
    });
}

#[cfg(feature = "ad-comparison")]
mod other_crates {
    use super::*;
    use rotorsweep::ad::comparison::Other;

    #[divan::bench]
    fn num_dual_dual64(b: Bencher) {
        let c = case();
        let (x, xd, u) = lifted(&c, |k, v| {
            Other(num_dual::Dual64::new(v, if k == 0 { 1.0 } else { 0.0 }))
        });
        let mut ws = c.heli.workspace();
        b.bench_local(|| contribution(&c, black_box(&x), &xd, &u, &mut ws));
    }

    fn num_dual_vec<const N: usize>(b: Bencher) {
        let c = case();
        let (x, xd, u) = lifted(&c, |k, v| {
            Other(num_dual::DualSVec64::<N>::from_re(v).derivative(k % N))
        });
        let mut ws = c.heli.workspace();
        b.bench_local(|| contribution(&c, black_box(&x), &xd, &u, &mut ws));
    }

    #[divan::bench(consts = [4, 8, 16, 32])]
    fn num_dual_dualsvec64<const N: usize>(b: Bencher) {
        num_dual_vec::<N>(b)
    }

    #[divan::bench]
    fn num_dual_hyperdual64(b: Bencher) {
        let c = case();
        let (x, xd, u) = lifted(&c, |k, v| {
            Other(num_dual::HyperDual64::new(
                v,
                if k == 0 { 1.0 } else { 0.0 },
                0.01 * (k as f64 + 1.0),
                0.0,
            ))
        });
        let mut ws = c.heli.workspace();
        b.bench_local(|| contribution(&c, black_box(&x), &xd, &u, &mut ws));
    }

    type Rev = Other<echidna::Reverse<f64>>;

    /// Records one evaluation on a fresh echidna tape with every input a
    /// variable, and returns the tape's gradient of the output.
    fn echidna_gradient(c: &Case) -> Vec<f64> {
        let mut tape = echidna::tape::Tape::<f64>::new();
        let guard = echidna::tape::TapeGuard::new(&mut tape);
        let mut ids = Vec::new();
        let (x, xd, u) = lifted(c, |_, v| {
            let (i, v) = echidna::tape::with_active_tape(|t: &mut echidna::tape::Tape<f64>| {
                t.new_variable(v)
            });
            ids.push(i);
            Other(echidna::Reverse::from_tape(v, i))
        });
        let mut ws: ModelWorkspace<Rev> = c.heli.workspace();
        let out = contribution(c, &x, &xd, &u, &mut ws);
        drop(guard);
        let adj = tape.reverse(out.0.index());
        ids.iter().map(|&i| adj[i as usize]).collect()
    }

    #[divan::bench]
    fn echidna_reverse_gradient(b: Bencher) {
        let c = case();
        b.bench_local(|| echidna_gradient(black_box(&c)));
    }

    /// Forward-over-reverse: the tangent along one direction carried in a
    /// dual whose parts are echidna variables, then one reverse sweep of the
    /// tangent output: a Hessian–vector product.
    #[divan::bench]
    fn echidna_forward_over_reverse_hvp(b: Bencher) {
        let c = case();
        b.bench_local(|| {
            let mut tape = echidna::tape::Tape::<f64>::new();
            let guard = echidna::tape::TapeGuard::new(&mut tape);
            let mut ids = Vec::new();
            let (x, xd, u) = lifted(black_box(&c), |k, v| {
                let (i, v) = echidna::tape::with_active_tape(|t: &mut echidna::tape::Tape<f64>| {
                    t.new_variable(v)
                });
                ids.push(i);
                Dual::<1, Rev>::new(
                    Other(echidna::Reverse::from_tape(v, i)),
                    [Rev::constant(0.01 * (k as f64 + 1.0))],
                )
            });
            let mut ws: ModelWorkspace<Dual<1, Rev>> = c.heli.workspace();
            let out = contribution(&c, &x, &xd, &u, &mut ws);
            drop(guard);
            let adj = tape.reverse(out.eps()[0].0.index());
            ids.iter().map(|&i| adj[i as usize]).sum::<f64>()
        });
    }
}
