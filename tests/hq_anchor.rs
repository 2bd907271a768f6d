//! The phase anchor (docs/model.md §6, "Phase anchor") and the fragility flags.
//!
//! * Start independence: for analytic plants with an added low-frequency pair (unstable
//!   and stable, below 0.1 rad/s) and for the shipped configurations at every speed of
//!   their shipped sweeps (through the real binary: `linearize --state-space-out`, then
//!   `hq --omega-min`), ω180, ω_BW and τp are the same to 1e-9 relative for every start
//!   frequency in the documented band (0, ω_c] (ω_c = 1 rad/s).
//! * The branch is the physical one: the low pair is invisible in the short-term band, so
//!   the metrics equal those of the plant without it, solved independently (closed-form
//!   phase, bisection), to the pair's own small phase contribution.
//! * Zeros of the state-space path (`ChannelModel::zeros`, tests/hq_zeros.rs) equal the roots of the
//!   numerator of the transfer function realised.
//! * Fragility: a lightly damped dipole inside [ω180, 2ω180], with its zero on either side
//!   of the imaginary axis, sets the flags; the plant without it sets none.
mod sweep_dataset;

use faer::{Mat, c64};
use rotorsweep::hq::*;
use sweep_dataset::{run, stderr, temp_dir};

const PI: f64 = std::f64::consts::PI;

/// The documented band of start frequencies: (0, ω_c], sampled.
const STARTS: [f64; 7] = [1e-3, 3e-3, 1e-2, 0.03, 0.1, 0.3, 1.0];

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Quadratic s² + 2ζωs + ω² (ascending).
fn quad(w: f64, z: f64) -> [f64; 3] {
    [w * w, 2.0 * z * w, 1.0]
}

/// Short-term plant e^(−τs)·ωn²/[s(s² + 2ζωn s + ωn²)], times `low` = (zero pair)/(pole pair)
/// (a factor → 1 above both) when given.
fn plant(wn: f64, z: f64, tau: f64, low: Option<([f64; 3], [f64; 3])>) -> RationalDelay {
    let mut num = vec![wn * wn];
    let mut den = RationalDelay::poly_mul(&[0.0, 1.0], &quad(wn, z));
    if let Some((zn, pd)) = low {
        // normalised so the factor is 1 at high frequency (monic quadratics)
        num = RationalDelay::poly_mul(&num, &zn);
        den = RationalDelay::poly_mul(&den, &pd);
    }
    RationalDelay {
        num,
        den,
        delay: tau,
    }
}

/// Closed-form ω_BW,phase, ω180 and two-point τp of the plant without the low pair:
/// Φ(ω) = −π/2 − atan2(2ζωnω, ωn² − ω²) − ωτ, solved by bisection.
fn closed_form(wn: f64, z: f64, tau: f64) -> (f64, f64, f64) {
    let phase = |w: f64| -PI / 2.0 - (2.0 * z * wn * w).atan2(wn * wn - w * w) - w * tau;
    let solve = |target: f64| {
        let (mut a, mut b) = (0.5, 100.0);
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if phase(m) > target {
                a = m;
            } else {
                b = m;
            }
        }
        0.5 * (a + b)
    };
    let (wp, w180) = (solve(-0.75 * PI), solve(-PI));
    (wp, w180, -(phase(2.0 * w180) + PI) / (2.0 * w180))
}

/// ω180, ω_BW, τp of `m` (all present).
fn triple(m: &HqMetrics) -> [f64; 3] {
    [
        m.omega_180.expect("ω180"),
        m.omega_bw.expect("ω_BW"),
        m.tau_p.expect("τp"),
    ]
}

/// Metrics at every start of the band equal those at ω_c = 1 rad/s to 1e-9 relative.
fn assert_start_independent<M: FrequencyResponse + ?Sized>(g: &M, what: &str) -> HqMetrics {
    let at = |w: f64| {
        hq_metrics(
            g,
            ResponseType::Rate,
            &HqOptions {
                omega_min: w,
                ..HqOptions::default()
            },
        )
    };
    let reference = at(DEFAULT_SHORT_TERM_CUTOFF_RAD_S);
    for w in STARTS {
        let m = at(w);
        for (k, (a, b)) in triple(&m).iter().zip(triple(&reference)).enumerate() {
            assert!(
                rel(*a, b) < 1e-9,
                "{what}: metric {k} from ω_min {w}: {a} vs {b} (from ω_c)"
            );
        }
        assert_eq!(m.phase_anchor, reference.phase_anchor, "{what}: anchor");
        assert_eq!(m.smooth(), reference.smooth(), "{what}: smooth from {w}");
    }
    reference
}

/// (zero quadratic, pole quadratic), ascending coefficients.
type LowPair = ([f64; 3], [f64; 3]);

/// Low-frequency pairs: an unstable phugoid-type pole pair (0.05 rad/s, ζ = −0.1) with a
/// zero pair at 0.07 rad/s, and a stable one.
fn low_pairs() -> Vec<(&'static str, LowPair)> {
    vec![
        ("unstable pair", (quad(0.07, 0.5), quad(0.05, -0.1))),
        ("stable pair", (quad(0.07, 0.5), quad(0.05, 0.2))),
    ]
}

#[test]
fn analytic_plants_with_a_low_frequency_pair_are_start_independent() {
    let (wn, z, tau) = (8.0, 0.5, 0.04);
    let (wp_ref, w180_ref, tau_ref) = closed_form(wn, z, tau);
    let base = plant(wn, z, tau, None);
    let m = assert_start_independent(&base, "base plant");
    // the base plant against its closed form (the existing-tests standard, 1e-6)
    assert!(rel(m.omega_bw_phase.unwrap(), wp_ref) < 1e-6);
    assert!(rel(m.omega_180.unwrap(), w180_ref) < 1e-6);
    assert!(rel(m.tau_p_two_point.unwrap(), tau_ref) < 1e-6);
    for (name, low) in low_pairs() {
        let g = plant(wn, z, tau, Some(low));
        let m = assert_start_independent(&g, name);
        // the physical branch: the low pair's phase above 3 rad/s is below 2° — the metrics
        // are those of the short-term plant to that
        assert!(rel(m.omega_bw_phase.unwrap(), wp_ref) < 2e-2, "{name}");
        assert!(rel(m.omega_180.unwrap(), w180_ref) < 2e-2, "{name}");
        // the old rule (branch nearest −90° at the start frequency, no factors) from
        // 0.01 rad/s reads the unstable pair's +180° and so another branch
        if name == "unstable pair" {
            let blind = FnResponse(|w: f64| g.response(w));
            let old = hq_metrics(
                &blind,
                ResponseType::Rate,
                &HqOptions {
                    omega_min: 0.01,
                    ..HqOptions::default()
                },
            );
            assert!(
                old.omega_bw_phase
                    .is_none_or(|w| rel(w, m.omega_bw_phase.unwrap()) > 0.1),
                "the start-frequency rule was start dependent here: {:?}",
                old.omega_bw_phase
            );
        }
    }
}

/// A real unstable pole with the pair: the same start independence through the state-space
/// path (controllable canonical realisation, direct solves), whose zeros come from the
/// state-space model (`ChannelModel::zeros`).
#[test]
fn state_space_plant_with_unstable_low_modes_is_start_independent() {
    let (wn, z) = (8.0, 0.5);
    // G = ωn²(s + 0.03)(s + 0.05)(s + 0.07) / [s(s² + 2ζωn s + ωn²)(s − 0.02)(s² − 0.01 s + 0.0025)]
    let num = RationalDelay::poly_mul(
        &[wn * wn],
        &RationalDelay::poly_mul(
            &[0.03, 1.0],
            &RationalDelay::poly_mul(&[0.05, 1.0], &[0.07, 1.0]),
        ),
    );
    let den = RationalDelay::poly_mul(
        &RationalDelay::poly_mul(&[0.0, 1.0], &quad(wn, z)),
        &RationalDelay::poly_mul(&[-0.02, 1.0], &[0.0025, -0.01, 1.0]),
    );
    let tf = RationalDelay {
        num: num.clone(),
        den: den.clone(),
        delay: 0.0,
    };
    let ss = companion(&num, &den);
    let ch = ChannelModel::new(&ss, 0, 0, &ModalOptions::default()).unwrap();
    let m_ss = assert_start_independent(&ch, "state space");
    let m_tf = assert_start_independent(&tf, "transfer function");
    for (a, b) in triple(&m_ss).iter().zip(triple(&m_tf)) {
        assert!(
            rel(*a, b) < 1e-8,
            "state space {a} vs transfer function {b}"
        );
    }
    let (_, w180_ref, _) = closed_form(wn, z, 0.0);
    assert!(rel(m_ss.omega_180.unwrap(), w180_ref) < 2e-2);
    // state-space zeros = the numerator's roots −0.07, −0.05, −0.03
    let mut zs: Vec<c64> = ch.zeros();
    zs.sort_by(|a, b| a.re.total_cmp(&b.re));
    assert_eq!(zs.len(), 3, "{zs:?}");
    for (z, r) in zs.iter().zip([-0.07, -0.05, -0.03]) {
        assert!((z - c64::new(r, 0.0)).norm() < 1e-9, "{zs:?}");
    }
}

/// Controllable canonical realisation of N(s)/D(s) (ascending coefficients, deg N < deg D).
fn companion(num: &[f64], den: &[f64]) -> StateSpace {
    let n = den.len() - 1;
    let lead = den[n];
    let a_coef: Vec<f64> = den.iter().map(|x| x / lead).collect();
    let mut b_coef: Vec<f64> = num.iter().map(|x| x / lead).collect();
    b_coef.resize(n, 0.0);
    let a = Mat::from_fn(n, n, |i, j| {
        if i + 1 == j {
            1.0
        } else if i == n - 1 {
            -a_coef[j]
        } else {
            0.0
        }
    });
    let b = Mat::from_fn(n, 1, |i, _| if i == n - 1 { 1.0 } else { 0.0 });
    let c = Mat::from_fn(1, n, |_, j| b_coef[j]);
    StateSpace::new(a, b, c, Mat::zeros(1, 1)).unwrap()
}

/// The short-term plant with a dipole at ω_d = 1.5·ω180: zero pair (ζ_z) at ω_d, pole pair
/// (ζ = 0.02) at 1.04·ω_d.
fn dipole(zeta_zero: f64) -> (RationalDelay, f64) {
    let (wn, z, tau) = (8.0, 0.5, 0.04);
    let (_, w180, _) = closed_form(wn, z, tau);
    let wd = 1.5 * w180;
    let wp = 1.04 * wd;
    let mut g = plant(wn, z, tau, None);
    // unit gain at DC and at high frequency: (s² + 2ζ_z ω_d s + ω_d²)·(ω_p/ω_d)² / (…)
    g.num = RationalDelay::poly_mul(
        &g.num,
        &quad(wd, zeta_zero).map(|x| x * (wp * wp) / (wd * wd)),
    );
    g.den = RationalDelay::poly_mul(&g.den, &quad(wp, 0.02));
    (g, wd)
}

#[test]
fn lightly_damped_dipoles_in_the_fit_window_are_flagged() {
    let (wn, z, tau) = (8.0, 0.5, 0.04);
    let clean = hq_metrics(
        &plant(wn, z, tau, None),
        ResponseType::Rate,
        &HqOptions::default(),
    );
    assert!(clean.fragile.is_empty(), "{:?}", clean.fragile);
    assert!(clean.near_switch.is_empty(), "{:?}", clean.near_switch);
    assert!(clean.smooth());
    for zeta_zero in [0.004, -0.004] {
        let (g, wd) = dipole(zeta_zero);
        for (what, m) in [
            (
                "transfer function",
                hq_metrics(&g, ResponseType::Rate, &HqOptions::default()),
            ),
            (
                "state space",
                hq_metrics(
                    &ChannelModel::new(&companion(&g.num, &g.den), 0, 0, &ModalOptions::default())
                        .unwrap(),
                    ResponseType::Rate,
                    // the realisation has no delay: flags compared, not values
                    &HqOptions::default(),
                ),
            ),
        ] {
            let w180 = m.omega_180.unwrap();
            assert!(
                wd > w180 && wd < 2.0 * w180,
                "{what}: dipole inside the window"
            );
            let zero = m.fragile.iter().find(|r| !r.pole).unwrap_or_else(|| {
                panic!("{what} ζ_z {zeta_zero}: no fragile zero {:?}", m.fragile)
            });
            assert!((zero.value.norm() - wd).abs() < 1e-6 * wd, "{what}: {zero}");
            assert!((zero.zeta() - zeta_zero).abs() < 1e-6, "{what}: {zero}");
            let pole = m.fragile.iter().find(|r| r.pole).expect("fragile pole");
            assert!((pole.zeta() - 0.02).abs() < 1e-6, "{what}: {pole}");
            assert!(
                m.near_switch.contains(&Switch::Branch),
                "{what}: {:?}",
                m.near_switch
            );
            assert!(!m.smooth());
        }
    }
}

/// Start independence of the shipped configurations at every speed of their shipped sweeps,
/// through the binary.
#[test]
fn shipped_configurations_are_start_independent() {
    let dir = temp_dir("hq-anchor");
    for (config, speeds) in [("bo105", "0,40,80"), ("uh60", "0,60,120")] {
        let o = run(
            &dir,
            &[
                "linearize",
                "--config",
                config,
                "--speed-kt",
                speeds,
                "--out",
                &format!("{config}.parquet"),
                "--state-space-out",
                "ss",
            ],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        for speed in speeds.split(',') {
            for axis in ["pitch", "roll"] {
                let file = format!("ss/{config}-{speed}kt-{axis}.json");
                let rows = |w: f64| -> serde_json::Value {
                    let o = run(
                        &dir,
                        &[
                            "hq",
                            "--state-space",
                            &file,
                            "--axis",
                            axis,
                            "--omega-min",
                            &w.to_string(),
                            "--format",
                            "json",
                        ],
                    );
                    assert!(o.status.success(), "{file}: {}", stderr(&o));
                    serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()["rows"][0]
                        .clone()
                };
                let reference = rows(1.0);
                for w in STARTS {
                    let r = rows(w);
                    for key in ["omega_180_rad_s", "omega_bw_rad_s", "tau_p_s"] {
                        let (a, b) = (r[key].as_f64(), reference[key].as_f64());
                        let (Some(a), Some(b)) = (a, b) else {
                            panic!("{file} {key} from {w}: {a:?} vs {b:?}");
                        };
                        assert!(rel(a, b) < 1e-9, "{file} {key} from {w}: {a} vs {b}");
                    }
                    for key in ["smooth", "near_switch", "phase_anchor_rad_s"] {
                        assert_eq!(r[key], reference[key], "{file} {key} from {w}");
                    }
                }
            }
        }
    }
}

/// The anchor's rule ω_a = max(ω_c, 3·max|λ_low|) (`ANCHOR_FACTOR`) with roots just below
/// the cut-off, where it matters: three real poles at 0.8, 0.9, 0.95 rad/s and a pair at
/// 6 rad/s. At ω_c = 1 rad/s their phase is still 124° from the s-asymptotes the short-term
/// phase takes for them (more than the 90° the branch rule tolerates, so the branch there
/// is 360° off); at 3 × 0.95 rad/s it is 52°. The anchor sits at 2.85 rad/s and the metrics
/// follow the closed-form phase −Σ atan(ω/a) − arg(pair): ω180 by bisection.
#[test]
fn anchor_of_low_roots_near_the_cut_off_is_three_times_the_fastest_and_picks_the_branch() {
    let low = [0.8, 0.9, 0.95];
    let (wn, z) = (6.0, 0.5);
    let mut den = quad(wn, z).to_vec();
    for a in low {
        den = RationalDelay::poly_mul(&den, &[a, 1.0]);
    }
    let g = RationalDelay {
        num: vec![10.0],
        den,
        delay: 0.0,
    };
    let m = hq_metrics(&g, ResponseType::Rate, &HqOptions::default());
    let expected = ANCHOR_FACTOR * 0.95;
    assert!(
        (m.phase_anchor - expected).abs() < 1e-9,
        "anchor {} rad/s, the rule gives {expected}",
        m.phase_anchor
    );
    assert!(m.anchored_by_factors);
    let phase = |w: f64| {
        -low.iter().map(|a| (w / a).atan()).sum::<f64>() - (2.0 * z * wn * w).atan2(wn * wn - w * w)
    };
    let (mut lo, mut hi) = (1.0, 10.0);
    assert!(phase(lo) > -PI && phase(hi) < -PI);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if phase(mid) > -PI { lo = mid } else { hi = mid }
    }
    let w180 = m.omega_180.expect("ω180 on the physical branch");
    assert!(
        rel(w180, lo) < 1e-9,
        "ω180 {w180} against the closed form {lo}"
    );
}
