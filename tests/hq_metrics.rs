//! ADS-33 metrics against analytic plants (docs/data-provenance.md §4.1 table and closed
//! forms), the least-squares branch against an independent dense least-squares fit, state-space
//! realisations against their analytic transfer functions, and the gain bandwidth below
//! 1 rad/s found from every start frequency (or said unresolved below the search floor).

use faer::{Mat, c64};
use rotorsweep::hq::*;

const PI: f64 = std::f64::consts::PI;

/// G(s) = e^(−τs) / [s(Ts+1)] · [ωn²/(s²+2ζωn s+ωn²)] as a RationalDelay.
fn plant(t: f64, tau: f64, second: Option<(f64, f64)>) -> RationalDelay {
    let mut den = vec![0.0, 1.0]; // s
    den = RationalDelay::poly_mul(&den, &[1.0, t]);
    let mut num = vec![1.0];
    if let Some((wn, z)) = second {
        num = vec![wn * wn];
        den = RationalDelay::poly_mul(&den, &[wn * wn, 2.0 * z * wn, 1.0]);
    }
    RationalDelay {
        num,
        den,
        delay: tau,
    }
}

/// Independent closed-form unwrapped phase of that plant [rad].
fn phase_closed_form(w: f64, t: f64, tau: f64, second: Option<(f64, f64)>) -> f64 {
    let mut p = -PI / 2.0 - (w * t).atan() - w * tau;
    if let Some((wn, z)) = second {
        p -= (2.0 * z * wn * w).atan2(wn * wn - w * w);
    }
    p
}

fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let fa = f(a);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if (f(m) > 0.0) == (fa > 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// docs/data-provenance.md §4.1 table (derived there): printed values to their printed
/// precision, and the same quantities from the closed-form phase/gain solved by bisection to
/// 1e-6 relative.
#[test]
fn ads33_analytic_table() {
    type Row = (f64, f64, Option<(f64, f64)>, [f64; 4]);
    let rows: [Row; 4] = [
        (0.0, 0.10, None, [15.70796, 7.85398, 7.87263, 0.05000]),
        (0.10, 0.05, None, [13.06542, 5.55968, 8.29310, 0.03601]),
        (0.20, 0.02, None, [15.55264, 4.21998, 10.74488, 0.01488]),
        (
            0.10,
            0.05,
            Some((15.0, 0.5)),
            [7.33490, 3.64916, 3.96422, 0.11326],
        ),
    ];
    let opts = HqOptions::default();
    for (t, tau, sec, table) in rows {
        let g = plant(t, tau, sec);
        let m = hq_metrics(&g, ResponseType::Rate, &opts);
        let w180 = m.omega_180.unwrap();
        let wp = m.omega_bw_phase.unwrap();
        let wg = m.omega_bw_gain.unwrap();
        let tp = m.tau_p.unwrap();
        assert_eq!(
            m.phase_fit,
            Some(PhaseFit::Linear),
            "row T={t}: phase is near-linear"
        );
        // Printed table (5-6 significant digits).
        for (x, y, digits) in [
            (w180, table[0], 5e-6),
            (wp, table[1], 5e-6),
            (wg, table[2], 5e-6),
            (tp, table[3], 5e-5),
        ] {
            assert!((x - y).abs() <= digits * 1.01, "T={t}: {x} vs table {y}");
        }
        // Independent closed form.
        let ph = |w: f64| phase_closed_form(w, t, tau, sec);
        let w180_ref = bisect(|w| ph(w) + PI, 0.5, 60.0);
        let wp_ref = bisect(|w| ph(w) + 0.75 * PI, 0.05, w180_ref);
        let gain = |w: f64| {
            let mut a = 1.0 / (w * (1.0 + (w * t).powi(2)).sqrt());
            if let Some((wn, z)) = sec {
                a *= wn * wn / ((wn * wn - w * w).powi(2) + (2.0 * z * wn * w).powi(2)).sqrt();
            }
            a
        };
        let target = gain(w180_ref) * 10f64.powf(6.0 / 20.0);
        let wg_ref = bisect(|w| gain(w) - target, 0.05, w180_ref);
        let tp_ref = -(ph(2.0 * w180_ref) + PI) / (2.0 * w180_ref);
        assert!(rel(w180, w180_ref) < 1e-6, "{w180} {w180_ref}");
        assert!(rel(wp, wp_ref) < 1e-6, "{wp} {wp_ref}");
        assert!(rel(wg, wg_ref) < 1e-6, "{wg} {wg_ref}");
        assert!(rel(tp, tp_ref) < 1e-6, "{tp} {tp_ref}");
        // Rate response: ω_BW is the lesser (phase here, as in the table).
        assert_eq!(m.limited_by, Some(BandwidthLimit::Phase));
        assert_eq!(m.omega_bw, Some(wp));
    }
}

/// Integrator + pure delay: τp = τ/2 exactly (docs/data-provenance.md §4.1 identity),
/// ω180 = π/(2τ).
#[test]
fn integrator_delay_half_delay() {
    for tau in [0.01, 0.07, 0.2, 0.5] {
        let g = plant(0.0, tau, None);
        let m = hq_metrics(&g, ResponseType::Rate, &HqOptions::default());
        assert!(
            rel(m.tau_p.unwrap(), tau / 2.0) < 1e-10,
            "tau {tau}: {:?}",
            m.tau_p
        );
        assert!(rel(m.omega_180.unwrap(), PI / (2.0 * tau)) < 1e-10);
        assert!(rel(m.omega_bw_phase.unwrap(), PI / (4.0 * tau)) < 1e-10);
        // Both least-squares readings equal τ/2 for an exactly linear phase.
        assert!(rel(m.tau_p_ls_fit_at_2w180.unwrap(), tau / 2.0) < 1e-10);
        assert!(rel(m.tau_p_ls_half_slope.unwrap(), tau / 2.0) < 1e-10);
        assert!(m.phase_nonlinearity_deg.unwrap() < 1e-8);
    }
}

/// Integrator + delay + lightly damped dipole between ω180 and 2ω180 (a "rotor-body mode").
fn dipole_plant() -> RationalDelay {
    // ω180 ≈ 16.3; zero pair at 24, pole pair at 28 rad/s: the phase rises back above −180°
    // between ω180 and 2ω180 ≈ 32.6.
    let (wz, zz, wp, zp) = (24.0, 0.08, 28.0, 0.08);
    let num = RationalDelay::poly_mul(&[wz * wz, 2.0 * zz * wz, 1.0], &[wp * wp / (wz * wz)]);
    let den = RationalDelay::poly_mul(&[0.0, 1.0], &[wp * wp, 2.0 * zp * wp, 1.0]);
    RationalDelay {
        num,
        den,
        delay: 0.1,
    }
}

/// Nonlinear phase takes the least-squares branch; τp equals an independent least-squares
/// line fitted to the closed-form phase on 200 001 uniform points (trapezoid normal equations).
#[test]
fn nonlinear_phase_takes_least_squares() {
    let g = dipole_plant();
    let phase = |w: f64| {
        -PI / 2.0 - 0.1 * w + (2.0 * 0.08 * 24.0 * w).atan2(576.0 - w * w)
            - (2.0 * 0.08 * 28.0 * w).atan2(784.0 - w * w)
    };
    for reading in [
        LeastSquaresReading::FitAt2w180,
        LeastSquaresReading::HalfSlope,
    ] {
        let opts = HqOptions {
            least_squares_reading: reading,
            ..HqOptions::default()
        };
        let m = hq_metrics(&g, ResponseType::Rate, &opts);
        assert_eq!(m.phase_fit, Some(PhaseFit::LeastSquares));
        assert!(m.phase_nonlinearity_deg.unwrap() > 5.0);
        let w180 = m.omega_180.unwrap();
        let w180_ref = bisect(|w| phase(w) + PI, 5.0, 17.5);
        assert!(rel(w180, w180_ref) < 1e-9);
        // Dense discrete LS of φ ≈ c0 + c1 ω on [ω180, 2ω180].
        let n = 200_000;
        let (mut s0, mut s1, mut s2, mut t0, mut t1) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for k in 0..=n {
            let w = w180 * (1.0 + k as f64 / n as f64);
            let wt = if k == 0 || k == n { 0.5 } else { 1.0 };
            let p = phase(w);
            s0 += wt;
            s1 += wt * w;
            s2 += wt * w * w;
            t0 += wt * p;
            t1 += wt * w * p;
        }
        let det = s0 * s2 - s1 * s1;
        let c1 = (s0 * t1 - s1 * t0) / det;
        let c0 = (t0 - c1 * s1) / s0;
        let expect = match reading {
            LeastSquaresReading::FitAt2w180 => -(c0 + c1 * 2.0 * w180 + PI) / (2.0 * w180),
            LeastSquaresReading::HalfSlope => -c1 / 2.0,
        };
        let tp = m.tau_p.unwrap();
        assert!((tp - expect).abs() < 1e-7, "{reading:?}: {tp} vs {expect}");
        assert!(
            (m.tau_p_two_point.unwrap() - (-(phase(2.0 * w180) + PI) / (2.0 * w180))).abs() < 1e-10
        );
    }
    // Forcing the linear rule gives the two-point value.
    let opts = HqOptions {
        phase_fit_rule: PhaseFitRule::AlwaysLinear,
        ..HqOptions::default()
    };
    let m = hq_metrics(&g, ResponseType::Rate, &opts);
    assert_eq!(m.phase_fit, Some(PhaseFit::Linear));
    assert_eq!(m.tau_p, m.tau_p_two_point);
}

/// Lightly damped second-order factor: gain bandwidth (|G| peak at ω180) is far below the
/// phase bandwidth. Rate: ω_BW = gain BW; attitude: ω_BW = phase BW (ADS-33 response-type rule).
/// Reference: closed forms — phase BW solves ω² + 2ζωnω − ωn² = 0, gain BW by bisection.
#[test]
fn response_type_rule() {
    let (wn, z) = (5.0, 0.1);
    let g = plant(0.0, 0.0, Some((wn, z)));
    // the gain bandwidth of this plant lies below the default ω_min (1 rad/s): search from 0.01
    let opts = HqOptions {
        omega_min: 0.01,
        ..HqOptions::default()
    };
    let rate = hq_metrics(&g, ResponseType::Rate, &opts);
    let att = hq_metrics(&g, ResponseType::Attitude, &opts);
    let wp_ref = -z * wn + ((z * wn).powi(2) + wn * wn).sqrt();
    assert!(rel(rate.omega_bw_phase.unwrap(), wp_ref) < 1e-9);
    assert!(rel(rate.omega_180.unwrap(), wn) < 1e-9);
    let gain =
        |w: f64| wn * wn / (w * ((wn * wn - w * w).powi(2) + (2.0 * z * wn * w).powi(2)).sqrt());
    let target = gain(wn) * 10f64.powf(0.3);
    let wg_ref = bisect(|w| gain(w) - target, 0.05, 4.0);
    assert!(rel(rate.omega_bw_gain.unwrap(), wg_ref) < 1e-9);
    assert_eq!(rate.limited_by, Some(BandwidthLimit::Gain));
    assert_eq!(rate.omega_bw, rate.omega_bw_gain);
    assert_eq!(att.limited_by, Some(BandwidthLimit::Phase));
    assert_eq!(att.omega_bw, att.omega_bw_phase);
}

/// A first-order plant never reaches −180°: clear notes, no panic.
#[test]
fn missing_crossings_are_reported() {
    let g = RationalDelay {
        num: vec![1.0],
        den: vec![1.0, 1.0],
        delay: 0.0,
    };
    let m = hq_metrics(&g, ResponseType::Rate, &HqOptions::default());
    assert!(m.omega_180.is_none() && m.tau_p.is_none() && m.omega_bw.is_none());
    assert!(m.notes.contains(&HqNote::NoOmega180));
    assert!(m.notes.contains(&HqNote::NoPhaseBandwidth));
}

/// Controllable canonical realisation of N(s)/D(s) (ascending coefficients, deg N ≤ deg D).
pub fn companion(num: &[f64], den: &[f64]) -> StateSpace {
    let n = den.len() - 1;
    let lead = den[n];
    let a_coef: Vec<f64> = den.iter().map(|x| x / lead).collect();
    let mut b_coef: Vec<f64> = num.iter().map(|x| x / lead).collect();
    b_coef.resize(n + 1, 0.0);
    let d = b_coef[n];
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
    let c = Mat::from_fn(1, n, |_, j| b_coef[j] - d * a_coef[j]);
    StateSpace::new(a, b, c, Mat::from_fn(1, 1, |_, _| d)).unwrap()
}

/// Integrator + first-order lag + 2nd-order Padé delay: the state-space model (modal and
/// direct paths) agrees with the rational transfer function, value, slope and metrics.
#[test]
fn state_space_matches_transfer_function() {
    let (t, tau) = (0.1, 0.05);
    let pade_num = [1.0, -tau / 2.0, tau * tau / 12.0];
    let pade_den = [1.0, tau / 2.0, tau * tau / 12.0];
    let den = RationalDelay::poly_mul(&RationalDelay::poly_mul(&[0.0, 1.0], &[1.0, t]), &pade_den);
    let tf = RationalDelay {
        num: pade_num.to_vec(),
        den: den.clone(),
        delay: 0.0,
    };
    let ss = companion(&pade_num, &den);
    let modal = ChannelModel::new(&ss, 0, 0, &ModalOptions::default()).unwrap();
    let direct = ChannelModel::new(
        &ss,
        0,
        0,
        &ModalOptions {
            force_direct: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(modal.method(), ResponseMethod::Modal);
    assert_eq!(direct.method(), ResponseMethod::DirectLu);
    for k in 0..50 {
        let w = 0.01 * 10f64.powf(k as f64 * 0.1);
        let g = tf.response(w);
        for m in [&modal, &direct] {
            assert!((m.response(w) - g).norm() < 1e-11 * g.norm(), "w={w}");
            let s = tf.response_slope(w);
            assert!(
                (m.response_slope(w) - s).norm() < 1e-9 * s.norm(),
                "slope w={w}"
            );
        }
    }
    let opts = HqOptions::default();
    let mt = hq_metrics(&tf, ResponseType::Rate, &opts);
    for m in [&modal, &direct] {
        let ms = hq_metrics(m, ResponseType::Rate, &opts);
        for (a, b) in [
            (ms.omega_180, mt.omega_180),
            (ms.omega_bw_phase, mt.omega_bw_phase),
            (ms.omega_bw_gain, mt.omega_bw_gain),
            (ms.tau_p, mt.tau_p),
        ] {
            assert!(rel(a.unwrap(), b.unwrap()) < 1e-9);
        }
    }
}

/// A defective A (double-integrator Jordan block) is routed to the direct path and stays exact.
#[test]
fn defective_matrix_falls_back() {
    let a = Mat::from_fn(3, 3, |i, j| match (i, j) {
        (0, 1) => 1.0,
        (2, 2) => -2.0,
        _ => 0.0,
    });
    let b = Mat::from_fn(3, 1, |i, _| [0.0, 1.0, 1.0][i]);
    let c = Mat::from_fn(1, 3, |_, j| [1.0, 0.0, 1.0][j]);
    let ss = StateSpace::new(a, b, c, Mat::zeros(1, 1)).unwrap();
    let m = ChannelModel::new(&ss, 0, 0, &ModalOptions::default()).unwrap();
    assert_eq!(m.method(), ResponseMethod::DirectLu);
    for w in [0.1, 1.0, 7.0] {
        let s = c64::new(0.0, w);
        let g = (s * s).inv() + (s + 2.0).inv();
        assert!((m.response(w) - g).norm() < 1e-13 * g.norm());
    }
}

/// |G(iω)| of [`plant`] in closed form.
fn gain_closed_form(w: f64, t: f64, second: Option<(f64, f64)>) -> f64 {
    let mut g = 1.0 / (w * (1.0 + (w * t).powi(2)).sqrt());
    if let Some((wn, z)) = second {
        g *= wn * wn / ((wn * wn - w * w).powi(2) + (2.0 * z * wn * w).powi(2)).sqrt();
    }
    g
}

/// ω_min values spanning (0, 1], below and above the gain search's floor.
const GAIN_STARTS: [f64; 9] = [1e-6, 1e-4, 1e-3, 3e-3, 1e-2, 0.03, 0.1, 0.3, 1.0];

fn rate_metrics_from(g: &RationalDelay, omega_min: f64) -> HqMetrics {
    hq_metrics(
        g,
        ResponseType::Rate,
        &HqOptions {
            omega_min,
            ..HqOptions::default()
        },
    )
}

/// Issue 25: a lightly damped mode at ω180 (ωn = 4 rad/s, ζ = 0.05) lifts
/// gain(ω180), so gain(ω180) + 6 dB is reached below 1 rad/s. Every ω_min in
/// (0, 1] gives the crossing of the closed-form gain (bisection), and the
/// gain-limited bandwidth.
#[test]
fn a_gain_crossing_below_one_rad_s_is_found_from_every_start() {
    let (t, tau, second) = (0.1, 0.02, Some((4.0, 0.05)));
    let w180 = bisect(|w| phase_closed_form(w, t, tau, second) + PI, 1.0, 4.0);
    let phase_bw = bisect(
        |w| phase_closed_form(w, t, tau, second) + 0.75 * PI,
        1.0,
        w180,
    );
    let level = gain_closed_form(w180, t, second) * 10f64.powf(6.0 / 20.0);
    let gain_bw = bisect(|w| gain_closed_form(w, t, second) - level, 1e-3, 1.0);
    assert!(
        gain_bw < 1.0,
        "the plant must put the crossing below 1 rad/s: {gain_bw}"
    );
    let g = plant(t, tau, second);
    for w in GAIN_STARTS {
        let m = rate_metrics_from(&g, w);
        let what = format!("ω_min {w}");
        assert!(rel(m.omega_180.expect("ω180"), w180) < 1e-9, "{what}");
        assert!(
            rel(m.omega_bw_phase.expect("phase bw"), phase_bw) < 1e-9,
            "{what}"
        );
        let got = m.omega_bw_gain.expect("gain bandwidth found");
        assert!(rel(got, gain_bw) < 1e-9, "{what}: {got} vs {gain_bw}");
        assert_eq!(m.limited_by, Some(BandwidthLimit::Gain), "{what}");
        assert_eq!(m.omega_bw, Some(got), "{what}");
        assert!(m.notes.is_empty(), "{what}: {:?}", m.notes);
    }
}

/// ζ = 1e-4: the resonance lifts gain(ω180) so high that the integrator's
/// gain reaches it + 6 dB only below the search floor: the row says so and a
/// rate response has no ω_BW (never the phase bandwidth in silence).
#[test]
fn a_gain_crossing_below_the_search_floor_is_said_so_in_the_row() {
    let (t, tau, second) = (0.1, 0.02, Some((4.0, 1e-4)));
    let w180 = bisect(|w| phase_closed_form(w, t, tau, second) + PI, 1.0, 4.0);
    let level = gain_closed_form(w180, t, second) * 10f64.powf(6.0 / 20.0);
    assert!(gain_closed_form(GAIN_SEARCH_FLOOR_RAD_S, t, second) < level);
    let g = plant(t, tau, second);
    for w in GAIN_STARTS {
        let m = rate_metrics_from(&g, w);
        assert_eq!(m.omega_bw_gain, None, "ω_min {w}");
        assert!(
            m.notes.contains(&HqNote::GainBandwidthBelowFloor),
            "ω_min {w}: {:?}",
            m.notes
        );
        assert_eq!((m.omega_bw, m.limited_by), (None, None), "ω_min {w}");
    }
    assert_eq!(
        HqNote::GainBandwidthBelowFloor.to_string(),
        "gain_bandwidth_below_search_floor"
    );
}

/// Without the integrator (1/(s + 1) instead of 1/s) the gain is flat below
/// the lag and never reaches gain(ω180) + 6 dB: no gain crossing, and the
/// bandwidth is the phase bandwidth, from every start.
#[test]
fn a_plant_whose_gain_never_reaches_the_level_is_phase_limited() {
    let integrator_free = RationalDelay {
        num: vec![16.0],
        den: RationalDelay::poly_mul(
            &RationalDelay::poly_mul(&[1.0, 1.0], &[1.0, 0.1]),
            &[16.0, 0.4, 1.0],
        ),
        delay: 0.02,
    };
    for w in GAIN_STARTS {
        let m = rate_metrics_from(&integrator_free, w);
        assert_eq!(m.omega_bw_gain, None, "ω_min {w}");
        assert_eq!(m.notes, vec![HqNote::NoGainBandwidth], "ω_min {w}");
        assert_eq!(m.limited_by, Some(BandwidthLimit::Phase), "ω_min {w}");
        assert_eq!(m.omega_bw, m.omega_bw_phase, "ω_min {w}");
    }
}
