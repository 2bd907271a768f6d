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

use crate::ad::Scalar;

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
pub struct TailRotorState<S = f64> {
    pub ct: S,
    pub cq: S,
    /// Total inflow ratio λ = λ_c + λ_i.
    pub lambda: S,
}

impl TailRotorModel {
    /// Blade-element thrust coefficient at total inflow λ and pitch θ_0.75.
    #[inline]
    pub fn thrust_coefficient<S: Scalar>(&self, theta75: S, mu: S, lambda: S) -> S {
        let b = self.tip_loss;
        let root = theta75 - 0.75 * self.twist;
        (root * (mu * mu * b / 2.0 + b.powi(3) / 3.0)
            + (mu * mu * b * b / 4.0 + b.powi(4) / 4.0) * self.twist
            - lambda * b * b / 2.0)
            * (0.5 * self.solidity * self.lift_slope)
    }

    /// The momentum-theory residual R(λ) = λ − λ_c − C_T/(2√(μ² + λ²)) of the
    /// uniform inflow, and dR/dλ.
    fn inflow_residual<S: Scalar>(&self, theta75: S, mu: S, lambda_c: S, l: S) -> (S, S) {
        let ct = self.thrust_coefficient(theta75, mu, l);
        let root = (mu * mu + l * l).sqrt();
        let b = self.tip_loss;
        let dct = -(0.5 * self.solidity * self.lift_slope) * b * b / 2.0;
        let residual = l - lambda_c - ct / (root * 2.0).max_value(1e-9);
        let slope = if (root * 2.0).value() > 1e-9 {
            // d/dλ [C_T/(2r)] = C_T′/(2r) − C_T λ/(2r³)
            (ct * l / (root * root * root * 2.0) - (root * 2.0).div_from(dct)) + 1.0
        } else {
            S::constant(1.0 - dct / 1e-9)
        };
        (residual, slope)
    }

    /// Solves the uniform inflow by Newton's method (the residual is smooth and
    /// monotone in λ for the thrusts of interest). The iteration runs on the
    /// values; a scalar that carries derivatives then gets them by the
    /// implicit-function theorem, two Newton steps in its own arithmetic from
    /// the converged value (each step doubles the order of the derivatives
    /// that are exact, so second derivatives are exact too) with the value
    /// itself left as solved.
    pub fn solve<S: Scalar>(&self, theta75: S, mu: S, lambda_c: S) -> TailRotorState<S> {
        let (th, m, lc) = (theta75.value(), mu.value(), lambda_c.value());
        let residual = |l: f64| {
            let ct = self.thrust_coefficient(th, m, l);
            l - lc - ct / (2.0 * (m * m + l * l).sqrt().max(1e-9))
        };
        let ct0 = self.thrust_coefficient(th, m, lc);
        let mut lambda = lc + (ct0.abs() / 2.0).sqrt().copysign(ct0).clamp(-0.2, 0.2);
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
        let mut l = S::constant(lambda);
        if S::DERIVATIVES {
            for _ in 0..2 {
                let (r, slope) = self.inflow_residual(theta75, mu, lambda_c, l);
                // the value part of the correction is dropped: λ stays as solved
                l -= (r - r.value()) / slope;
            }
        }
        let ct = self.thrust_coefficient(theta75, mu, l);
        let cq = (mu * 4.65 * mu + 1.0) * (self.solidity * self.cd0) / 8.0 + l * ct;
        TailRotorState { ct, cq, lambda: l }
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
