use rotorsweep::config;
use rotorsweep::linear::linearize::{LinearizeOptions, linearize};
use rotorsweep::linear::{Frame, Poles};
use rotorsweep::model::Helicopter;
use rotorsweep::trim::{FlightCondition, TrimOptions, trim};

#[test]
fn explore() {
    for (name, v) in [("bo105", 0.0), ("uh60", 0.0)] {
        let c = config::load(name, &[]).unwrap();
        let h = Helicopter::from_config(&c, 6).unwrap();
        let s = trim(
            &h,
            FlightCondition {
                speed_kt: v,
                climb_rate_m_s: 0.0,
            },
            TrimOptions::default(),
        )
        .unwrap();
        let t0 = std::time::Instant::now();
        let lin = linearize(&h, &s, LinearizeOptions::default()).unwrap();
        let t1 = t0.elapsed().as_secs_f64() * 1e3;
        let poles = Poles::new(lin.a.as_ref(), &h.layout, Frame::Multiblade, h.omega).unwrap();
        println!(
            "{name} {v} kt: linearize {t1:.1} ms, evaluations {:.1}",
            lin.rotating.evaluations
        );
        for p in poles.poles.iter().filter(|p| p.lambda.im >= 0.0) {
            println!(
                "  {:>9.4} {:>9.4}  ω/Ω {:.4} ζ {:>7.4} {}",
                p.lambda.re, p.lambda.im, p.omega_per_rev, p.zeta, p.label
            );
        }
    }
}

#[test]
fn explore_hq() {
    use faer::Mat;
    use rotorsweep::hq::{Axis, EvaluationOptions, ResponseType, StateSpace, evaluate_channel};
    for (name, v) in [("bo105", 0.0), ("bo105", 80.0), ("uh60", 0.0), ("uh60", 120.0)] {
        let c = config::load(name, &[]).unwrap();
        let h = Helicopter::from_config(&c, 6).unwrap();
        let s = trim(&h, FlightCondition { speed_kt: v, climb_rate_m_s: 0.0 }, TrimOptions::default()).unwrap();
        let lin = linearize(&h, &s, LinearizeOptions::default()).unwrap();
        let n = lin.a.nrows();
        let mut b = lin.b.clone();
        for i in 0..n { b[(i, 1)] = -b[(i, 1)]; }
        let ss = StateSpace::new(lin.a.clone(), b, Mat::identity(n, n), Mat::zeros(n, 4)).unwrap();
        let regime = if v <= 45.0 { "hover_low_speed" } else { "forward_flight" };
        let wmin: f64 = std::env::var("WMIN").ok().and_then(|x| x.parse().ok()).unwrap_or(0.01);
        let mut opts = EvaluationOptions::default();
        opts.metrics.omega_min = wmin;
        for (axis, input, output) in [(Axis::Pitch, 2, 7), (Axis::Roll, 1, 6)] {
            let t0 = std::time::Instant::now();
            let e = evaluate_channel(&ss, input, output, ResponseType::Rate, axis, regime, Some("target_acquisition"), &opts).unwrap();
            let dt = t0.elapsed().as_secs_f64() * 1e3;
            for r in e.rows() {
                println!("{name} {v} kt {:?}: bw {:?} (phase {:?} gain {:?}) {:?} w180 {:?} tau {:?} {:?} D {:?} L {:?} [{dt:.1} ms]", axis, r.omega_bw_rad_s, r.omega_bw_phase_rad_s, r.omega_bw_gain_rad_s, r.limited_by, r.omega_180_rad_s, r.tau_p_s, r.phase_fit, r.distance_level1, r.level);
            }
        }
    }
}
