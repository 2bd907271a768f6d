use rotorsweep::config;
use rotorsweep::model::Helicopter;
use rotorsweep::model::aero::ThinAirfoil;
use rotorsweep::trim::{FlightCondition, TrimOptions, trim};

#[test]
fn explore() {
    for name in ["bo105", "uh60"] {
        let c = config::load(name, &[]).unwrap();
        let h = Helicopter::new(
            &c,
            6,
            Box::new(ThinAirfoil {
                lift_slope: 5.73,
                cd0: 0.008,
                cm0: 0.0,
            }),
        )
        .unwrap();
        for v in [0.0, 40.0, 80.0, 120.0] {
            let t0 = std::time::Instant::now();
            match trim(
                &h,
                FlightCondition {
                    speed_kt: v,
                    climb_rate_m_s: 0.0,
                },
                TrimOptions::default(),
            ) {
                Ok(s) => println!(
                    "{name} {v} kt: {:?} iters {} evals {} res {:.2e} t {:.1} ms",
                    s.row(),
                    s.iterations,
                    s.evaluations,
                    s.residual_norm,
                    t0.elapsed().as_secs_f64() * 1e3
                ),
                Err(e) => println!("{name} {v}: {e}"),
            }
        }
    }
}
