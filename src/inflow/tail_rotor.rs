//! Tail rotor: blade-element thrust with uniform inflow solved with momentum
//! theory (the Bailey-type rotor-coefficient model of Padfield, Ch. 3;
//! docs/model.md §3.5). Azimuth-averaged strip theory with linear twist and tip
//! loss B:
//!
//! ```text
//! C_T = (σa/2) [ θ_r (B³/3 + μ²B/2) + θ_tw (B⁴/4 + μ²B²/4) − λ B²/2 ],  θ_r = θ_0.75 − 0.75 θ_tw
//! λ = λ_c + C_T / (2 √(μ² + λ²))
//! C_Q = σ c_d0 (1 + 4.65 μ²)/8 + λ C_T
//! ```
//!
//! (μ in-plane and λ_c normal free stream over Ω_T R_T, λ_c positive against
//! the thrust). The inflow is solved in trim and is quasi-static in the
//! dynamics.

/// Tail-rotor parameters in the model's form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TailRotorModel {
    pub solidity: f64,
    pub lift_slope: f64,
    pub cd0: f64,
    /// Linear twist root to tip, rad.
    pub twist: f64,
    pub tip_loss: f64,
}

/// Thrust and torque coefficients with their inflow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TailRotorState {
    pub ct: f64,
    pub cq: f64,
    /// Total inflow ratio λ = λ_c + λ_i.
    pub lambda: f64,
}

impl TailRotorModel {
    /// Blade-element thrust coefficient at total inflow λ and pitch θ_0.75.
    pub fn thrust_coefficient(&self, theta75: f64, mu: f64, lambda: f64) -> f64 {
        let b = self.tip_loss;
        let root = theta75 - 0.75 * self.twist;
        0.5 * self.solidity
            * self.lift_slope
            * (root * (b.powi(3) / 3.0 + mu * mu * b / 2.0)
                + self.twist * (b.powi(4) / 4.0 + mu * mu * b * b / 4.0)
                - lambda * b * b / 2.0)
    }

    /// Solves the uniform inflow by Newton's method (the residual is smooth and
    /// monotone in λ for the thrusts of interest).
    pub fn solve(&self, theta75: f64, mu: f64, lambda_c: f64) -> TailRotorState {
        let residual = |l: f64| {
            let ct = self.thrust_coefficient(theta75, mu, l);
            l - lambda_c - ct / (2.0 * (mu * mu + l * l).sqrt().max(1e-9))
        };
        let ct0 = self.thrust_coefficient(theta75, mu, lambda_c);
        let mut lambda = lambda_c + (ct0.abs() / 2.0).sqrt().copysign(ct0).clamp(-0.2, 0.2);
        if lambda.abs() < 1e-6 {
            lambda = 1e-3;
        }
        for _ in 0..60 {
            let h = 1e-8;
            let slope = (residual(lambda + h) - residual(lambda - h)) / (2.0 * h);
            let step = residual(lambda) / slope;
            lambda -= step.clamp(-0.05, 0.05);
            if step.abs() < 1e-14 {
                break;
            }
        }
        let ct = self.thrust_coefficient(theta75, mu, lambda);
        let cq = self.solidity * self.cd0 * (1.0 + 4.65 * mu * mu) / 8.0 + lambda * ct;
        TailRotorState { ct, cq, lambda }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hover, untwisted, no tip loss: the classical closed form
    /// λ = (σa/16)[√(1 + 64θ/(3σa)) − 1] (Leishman, Principles of Helicopter
    /// Aerodynamics, uniform-inflow BEMT) and momentum theory λ = √(C_T/2).
    #[test]
    fn hover_inflow_matches_the_closed_form() {
        let m = TailRotorModel {
            solidity: 0.1875,
            lift_slope: 5.73,
            cd0: 0.008,
            twist: 0.0,
            tip_loss: 1.0,
        };
        for theta in [0.05_f64, 0.1, 0.2] {
            let s = m.solve(theta, 0.0, 0.0);
            let sa = m.solidity * m.lift_slope;
            let closed = sa / 16.0 * ((1.0 + 64.0 * theta / (3.0 * sa)).sqrt() - 1.0);
            assert!(
                (s.lambda - closed).abs() < 1e-10,
                "{} vs {closed}",
                s.lambda
            );
            assert!((s.lambda - (s.ct / 2.0).sqrt()).abs() < 1e-10);
        }
    }

    /// Edgewise flight lowers the induced inflow toward Glauert's C_T/(2μ).
    #[test]
    fn forward_flight_inflow_follows_glauert() {
        let m = TailRotorModel {
            solidity: 0.12,
            lift_slope: 5.73,
            cd0: 0.008,
            twist: -0.1,
            tip_loss: 0.97,
        };
        let s = m.solve(0.15, 0.4, 0.0);
        let glauert = s.ct / (2.0 * (0.16 + s.lambda * s.lambda).sqrt());
        assert!((s.lambda - glauert).abs() < 1e-12);
        let hover = m.solve(0.15, 0.0, 0.0);
        assert!(s.lambda < hover.lambda && s.ct > hover.ct);
    }
}
