//! The exact trim Jacobian R_y and power gradient P_y (dual numbers through
//! the harmonic balance, `TrimProblem::exact_jacobian`) against central
//! differences of the trim residual and power (the comparator
//! `TrimEquations::jacobian_finite_difference`), column by column, on both
//! configurations in hover and forward flight.

use rotorsweep::config;
use rotorsweep::independent::InOrder;
use rotorsweep::model::Helicopter;
use rotorsweep::trim::sensitivity::TrimEquations;
use rotorsweep::trim::{FlightCondition, TrimOptions, trim};

#[test]
fn exact_trim_jacobian_matches_central_differences() {
    for (name, v) in [
        ("bo105", 0.0),
        ("bo105", 80.0),
        ("uh60", 0.0),
        ("uh60", 120.0),
    ] {
        let c = config::load(name, &[]).unwrap();
        let h = Helicopter::from_config(&c, 6).unwrap();
        let condition = FlightCondition {
            speed_kt: v,
            climb_rate_m_s: 0.0,
        };
        let options = TrimOptions::default();
        let sol = trim(&h, condition, options).unwrap();
        let eq = TrimEquations::new(&h, condition, options);
        let y = eq.unknowns(&sol);
        let exact = eq.jacobian(&y);
        let n = y.len();
        // central differences at three steps, the best of them: truncation
        // shows at the larger, rounding at the smaller (small entries)
        let fds = [1e-4, 1e-5, 1e-6].map(|s| eq.jacobian_finite_difference(&y, s, &InOrder));
        let (mut worst, mut at): (f64, (usize, usize)) = (0.0, (0, 0));
        for c in 0..n {
            let scale = (0..n)
                .map(|r| exact.jacobian[(r, c)].abs())
                .fold(0.0, f64::max);
            for r in 0..n {
                let d = fds
                    .iter()
                    .map(|fd| (exact.jacobian[(r, c)] - fd.jacobian[(r, c)]).abs())
                    .fold(f64::INFINITY, f64::min)
                    / scale;
                if d > worst {
                    (worst, at) = (d, (r, c));
                }
            }
        }
        let pscale = exact
            .power_gradient
            .iter()
            .fold(0.0_f64, |m, x| m.max(x.abs()));
        let pworst = (0..n)
            .map(|c| {
                fds.iter()
                    .map(|fd| (exact.power_gradient[c] - fd.power_gradient[c]).abs())
                    .fold(f64::INFINITY, f64::min)
                    / pscale
            })
            .fold(0.0, f64::max);
        eprintln!(
            "{name} {v} kt: R_y worst column-relative difference {worst:.1e} at {at:?}, P_y {pworst:.1e}"
        );
        assert!(worst < 1e-7, "{name} {v} kt: {worst}");
        assert!(pworst < 1e-7, "{name} {v} kt: {pworst}");
    }
}
