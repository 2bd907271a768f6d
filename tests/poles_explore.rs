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
