//! Transmission zeros of a SISO channel by the reduced ordinary eigenvalue problem
//! (`hq::zeros_by_reduction`, size n − r, eigenvalues only) against two independent
//! references:
//!
//! * zeros placed by hand: rational plants N(s)/D(s) (+ d) with chosen roots, realised in
//!   controllable canonical form and moved to dense random coordinates, with relative
//!   degree 1, 2 and 3 and with a direct term d ≠ 0;
//! * the QZ of the (n+1)-pencil ([[A, b], [c, d]], diag(I, 0)) (`hq::zeros_by_qz`,
//!   `ChannelModel::zeros_qz`; for the shipped channels in three coordinate systems, the
//!   closest one counting), on those plants and on the ADS-33 channels of the shipped
//!   configurations (default 6 modes at every speed of their shipped sweeps, and the
//!   nightly sweep's 8 modes at 80 kt), written by the real binary (`linearize
//!   --state-space-out`) and decomposed as the sweep decomposes them.
//!
//! Matching: every zero of one list is paired with the nearest unused zero of the other
//! (the lists must have equal length); a pair agrees when |z − z_ref| ≤ 1e-8·max(|z_ref|,
//! 1 rad/s) (relative, with a floor of 1 rad/s for zeros near the origin).
mod sweep_dataset;

use faer::linalg::solvers::DenseSolveCore;
use faer::{Mat, c64};
use rotorsweep::hq::*;
use rotorsweep::linear::EigenAnalysis;
use sweep_dataset::{run, stderr, temp_dir};

/// Relative agreement of two zero lists, and its floor [rad/s].
const REL_TOL: f64 = 1e-8;
const FLOOR: f64 = 1.0;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// Monic polynomial with the given roots (complex ones with their conjugates: pass
/// Im > 0 only), ascending coefficients.
fn poly(roots: &[c64]) -> Vec<f64> {
    let mut p = vec![1.0];
    for r in roots {
        let f: Vec<f64> = if r.im == 0.0 {
            vec![-r.re, 1.0]
        } else {
            vec![r.norm_sqr(), -2.0 * r.re, 1.0]
        };
        p = RationalDelay::poly_mul(&p, &f);
    }
    p
}

/// Every root with its conjugate.
fn with_conjugates(roots: &[c64]) -> Vec<c64> {
    roots
        .iter()
        .flat_map(|r| {
            if r.im == 0.0 {
                vec![*r]
            } else {
                vec![*r, r.conj()]
            }
        })
        .collect()
}

/// Controllable canonical realisation of N(s)/D(s) + d (ascending coefficients,
/// deg N < deg D, D monic), in dense random coordinates x = T x_c.
fn realise(num: &[f64], den: &[f64], d: f64, seed: u64) -> StateSpace {
    let n = den.len() - 1;
    assert!(num.len() <= n && den[n] == 1.0);
    let mut c_coef = num.to_vec();
    c_coef.resize(n, 0.0);
    let a = Mat::from_fn(n, n, |i, j| {
        if i + 1 == j {
            1.0
        } else if i == n - 1 {
            -den[j]
        } else {
            0.0
        }
    });
    let b = Mat::from_fn(n, 1, |i, _| if i == n - 1 { 1.0 } else { 0.0 });
    let c = Mat::from_fn(1, n, |_, j| c_coef[j]);
    let mut rng = Rng(seed);
    let t = Mat::<f64>::identity(n, n)
        + Mat::from_fn(n, n, |_, _| 0.3 * rng.next() / (n as f64).sqrt());
    let ti = t.partial_piv_lu().inverse();
    StateSpace::new(
        &t * &a * &ti,
        &t * &b,
        &c * &ti,
        Mat::from_fn(1, 1, |_, _| d),
    )
    .unwrap()
}

/// Pairs every zero of `got` with the nearest unused one of `want` (greedy, in the order of
/// `got`); the worst |z − z_ref| / max(|z_ref|, FLOOR) and the unpaired zeros of `want`.
fn pair(got: &[c64], want: &[c64]) -> (f64, Vec<c64>) {
    assert!(got.len() <= want.len(), "{got:?}\n{want:?}");
    let mut used = vec![false; want.len()];
    let mut worst: f64 = 0.0;
    for z in got {
        let (k, _) = want
            .iter()
            .enumerate()
            .filter(|(k, _)| !used[*k])
            .min_by(|(_, a), (_, b)| (*a - z).norm().total_cmp(&(*b - z).norm()))
            .unwrap();
        used[k] = true;
        worst = worst.max((z - want[k]).norm() / want[k].norm().max(FLOOR));
    }
    let rest = want
        .iter()
        .zip(&used)
        .filter(|(_, u)| !**u)
        .map(|(z, _)| *z)
        .collect();
    (worst, rest)
}

/// [`pair`] against a list of the same length (the placed zeros, or two runs of the
/// reduction).
fn mismatch(got: &[c64], want: &[c64], what: &str) -> f64 {
    assert_eq!(got.len(), want.len(), "{what}: {got:?}\nvs {want:?}");
    pair(got, want).0
}

/// [`pair`] against the QZ zeros. The QZ may keep some of the pencil's infinite
/// eigenvalues (a Jordan block of size r + 1 at ∞ for relative degree r, which rounding
/// moves to |z| ~ ‖A‖·ε^(−1/(r+1)), past the 1e-12 |β|/|α| test) as huge finite values: an
/// unpaired QZ zero is accepted only when |z| ≥ 1e3·(1 + max|λ(A)|), far above every pole.
fn mismatch_qz(got: &[c64], qz: &[c64], poles: &[c64], what: &str) -> f64 {
    let (worst, rest) = pair(got, qz);
    let bound = 1e3 * (1.0 + poles.iter().map(|l| l.norm()).fold(0.0, f64::max));
    for z in &rest {
        assert!(
            z.norm() >= bound,
            "{what}: QZ zero {z} not among the reduction's zeros (bound {bound:.3e})"
        );
    }
    worst
}

/// One analytic plant: zeros by reduction equal the placed zeros and the QZ zeros, through
/// the free functions on (A, b, c, d) and through `ChannelModel` (balanced Hessenberg form).
fn check_plant(poles: &[c64], zeros: &[c64], gain: f64, d: f64, what: &str) {
    let p = with_conjugates(poles);
    let z = with_conjugates(zeros);
    let den = poly(poles);
    let n = den.len() - 1;
    // numerator of the strictly proper part: gain·Π(s − z), or with d ≠ 0 the zeros of
    // d·Π(s − z)/Π(s − p), i.e. N = d·(Π(s − z) − Π(s − p)) (degree < n)
    let num: Vec<f64> = if d == 0.0 {
        poly(zeros).iter().map(|x| gain * x).collect()
    } else {
        assert_eq!(z.len(), n);
        let zn = poly(zeros);
        let mut v: Vec<f64> = zn.iter().zip(&den).map(|(a, b)| d * (a - b)).collect();
        v.truncate(n);
        v
    };
    assert_eq!(p.len(), n);
    let model = realise(&num, &den, d, 7 + n as u64);
    let b: Vec<f64> = (0..n).map(|i| model.b[(i, 0)]).collect();
    let c: Vec<f64> = (0..n).map(|j| model.c[(0, j)]).collect();
    let reduced = zeros_by_reduction(model.a.as_ref(), &b, &c, d).expect("a relative degree");
    let qz = zeros_by_qz(model.a.as_ref(), &b, &c, d).expect("QZ");
    let poles_a = model.a.eigenvalues().unwrap();
    let e_placed = mismatch(&reduced, &z, &format!("{what}: reduction vs placed"));
    let e_qz = mismatch_qz(&reduced, &qz, &poles_a, &format!("{what}: reduction vs QZ"));
    let ch = ChannelModel::new(&model, 0, 0, &ModalOptions::default()).unwrap();
    let e_ch = mismatch(&ch.zeros(), &z, &format!("{what}: channel vs placed"));
    let e_ch_qz = mismatch_qz(
        &ch.zeros(),
        &ch.zeros_qz(),
        &poles_a,
        &format!("{what}: channel"),
    );
    println!(
        "{what}: n {n}, {} zeros; reduction vs placed {e_placed:.1e}, vs QZ {e_qz:.1e}; \
         channel vs placed {e_ch:.1e}, vs its QZ {e_ch_qz:.1e}",
        z.len()
    );
    for (e, against) in [
        (e_placed, "placed"),
        (e_qz, "QZ"),
        (e_ch, "placed (channel)"),
        (e_ch_qz, "QZ (channel)"),
    ] {
        assert!(e <= REL_TOL, "{what}: {e:.2e} against the {against} zeros");
    }
}

fn cx(re: f64, im: f64) -> c64 {
    c64::new(re, im)
}

/// Poles: an integrator, a stable real pole, a lightly damped pair, an unstable real pole,
/// a fast pair (7 states).
fn poles7() -> Vec<c64> {
    vec![
        cx(0.0, 0.0),
        cx(-0.6, 0.0),
        cx(-0.15, 3.0),
        cx(0.08, 0.0),
        cx(-4.0, 9.0),
    ]
}

#[test]
fn placed_zeros_relative_degree_1() {
    // 6 zeros: a low real one, a lightly damped pair, an RHP real one, a fast stable pair
    let zeros = [cx(-0.05, 0.0), cx(-0.02, 2.0), cx(1.5, 0.0), cx(-3.0, 6.0)];
    check_plant(&poles7(), &zeros, 2.5, 0.0, "relative degree 1");
}

#[test]
fn placed_zeros_relative_degree_2() {
    // 5 zeros, one a lightly damped RHP pair
    let zeros = [cx(-0.3, 0.0), cx(0.01, 4.0), cx(-2.0, 1.0)];
    check_plant(&poles7(), &zeros, -0.7, 0.0, "relative degree 2");
}

#[test]
fn placed_zeros_relative_degree_3() {
    let zeros = [cx(-0.8, 0.0), cx(-1.0, 5.0)];
    check_plant(&poles7(), &zeros, 12.0, 0.0, "relative degree 3");
}

#[test]
fn placed_zeros_with_a_direct_term() {
    // d ≠ 0: as many zeros as poles
    let zeros = [
        cx(-0.2, 0.0),
        cx(-0.05, 1.2),
        cx(2.0, 0.0),
        cx(-1.0, 0.0),
        cx(-6.0, 3.0),
    ];
    check_plant(&poles7(), &zeros, 0.0, 0.4, "d = 0.4");
    check_plant(&poles7(), &zeros, 0.0, -3.0, "d = −3");
}

/// G ≡ 0 (the output reads a block the input does not reach): no relative degree, so the
/// reduction declines and leaves the answer to the QZ fallback.
#[test]
fn identically_zero_channel_has_no_relative_degree() {
    let a = Mat::from_fn(4, 4, |i, j| match (i, j) {
        (0, 0) => -1.0,
        (0, 1) => 2.0,
        (1, 0) => -2.0,
        (1, 1) => -1.0,
        (2, 2) => -3.0,
        (2, 3) => 1.0,
        (3, 3) => -0.5,
        _ => 0.0,
    });
    let b = [1.0, 0.5, 0.0, 0.0];
    let c = [0.0, 0.0, 1.0, -2.0];
    assert_eq!(zeros_by_reduction(a.as_ref(), &b, &c, 0.0), None);
}

/// The shipped configurations' ADS-33 channels (pitch θ/θ1s, roll φ/(−θ1c)): reduction vs
/// QZ on the model the sweep evaluates, through the binary's state-space files.
#[test]
fn shipped_channels_zeros_equal_the_qz_zeros() {
    let dir = temp_dir("hq-zeros");
    let cases = [
        ("bo105", "0,40,80", "6"),
        ("uh60", "0,60,120", "6"),
        ("bo105", "80", "8"),
        ("uh60", "80", "8"),
    ];
    let mut worst: f64 = 0.0;
    let mut count = 0;
    for (config, speeds, modes) in cases {
        let out = format!("ss-{modes}");
        let o = run(
            &dir,
            &[
                "linearize",
                "--config",
                config,
                "--speed-kt",
                speeds,
                "--modes",
                modes,
                "--out",
                &format!("{config}-{modes}.parquet"),
                "--state-space-out",
                &out,
            ],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        for speed in speeds.split(',') {
            for axis in ["pitch", "roll"] {
                let file = dir.join(format!("{out}/{config}-{speed}kt-{axis}.json"));
                let f = read_state_space_file(&file).unwrap();
                let eigen = EigenAnalysis::new(f.model.a.as_ref()).unwrap();
                let n = f.model.n_states();
                let model =
                    ModalStateSpace::from_eigen(f.model, &eigen, &ModalOptions::default()).unwrap();
                let ch = model.channel(f.input, f.output).unwrap();
                let z = ch.zeros();
                let what = format!("{config} {speed} kt {axis}, {modes} modes");
                // relative degree 2 (θ̇ = q, φ̇ ≈ p: the controls reach the attitude
                // through the rates), so n − 2 zeros
                assert_eq!(z.len(), n - 2, "{what}");
                // the references: the QZ of the pencil in three coordinate systems, the
                // channel's balanced Hessenberg form, the original one and the dual system
                // (Aᵀ, cᵀ, bᵀ, d), which has the same zeros. A route alone is accurate to
                // about 2e-8 on the 76-state plants: with 8 modes at 80 kt the channel's is
                // off by 2.0e-8 on the BO-105 pitch and the original one by 2.3e-8 on the
                // UH-60 pitch, where the other two agree with the reduction within 3.5e-9
                // and 4.5e-10; so the reduction must agree with one of them on every zero
                let m = model.model();
                let b: Vec<f64> = (0..n).map(|i| m.b[(i, f.input)]).collect();
                let c: Vec<f64> = (0..n).map(|j| m.c[(f.output, j)]).collect();
                let d = m.d[(f.output, f.input)];
                let dual = m.a.transpose().to_owned();
                // the routes in turn until one agrees (each QZ of these pencils takes
                // seconds; the channel's agrees on most channels)
                let route = |k: usize| match k {
                    0 => ch.zeros_qz(),
                    1 => zeros_by_qz(m.a.as_ref(), &b, &c, d).expect("QZ"),
                    _ => zeros_by_qz(dual.as_ref(), &c, &b, d).expect("QZ of the dual"),
                };
                let mut e_routes = Vec::new();
                for k in 0..3 {
                    e_routes.push(mismatch_qz(&z, &route(k), &eigen.values, &what));
                    if e_routes[k] <= REL_TOL {
                        break;
                    }
                }
                let e = e_routes.iter().copied().fold(f64::INFINITY, f64::min);
                // the reduction in the original coordinates (no balancing, no Hessenberg
                // form) takes its own route to the same zeros
                let raw = zeros_by_reduction(m.a.as_ref(), &b, &c, d).expect("a relative degree");
                let e_raw = mismatch(&raw, &z, &format!("{what}: original coordinates"));
                println!(
                    "{what}: n {n}, {} zeros; vs QZ {e:.1e} (routes in turn: channel, original, dual: {}), vs original coordinates {e_raw:.1e}",
                    z.len(),
                    e_routes
                        .iter()
                        .map(|e| format!("{e:.1e}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
                assert!(e <= REL_TOL, "{what}: {e:.2e} against QZ");
                assert!(
                    e_raw <= REL_TOL,
                    "{what}: {e_raw:.2e} against the original coordinates"
                );
                worst = worst.max(e).max(e_raw);
                count += 1;
            }
        }
    }
    println!("{count} channels, worst relative mismatch {worst:.1e}");
}
