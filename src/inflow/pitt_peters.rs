//! Pitt–Peters 3-state dynamic inflow (Pitt & Peters 1981; Peters & HaQuang
//! 1988; docs/model.md §3.5):
//!
//! ```text
//! M ν′ + L⁻¹ ν = {C_T, −C_L, −C_M}_aero,      ′ = d/dψ = (1/Ω) d/dt
//! λ_i(r, ψ) = ν₀ + r (ν_s sin ψ + ν_c cos ψ),  ψ = 0 over the tail
//! M = diag(128/(75π), 16/(45π), 16/(45π))
//! L = L̃ · diag(1/V_T, 1/V_m, 1/V_m),  X = tan(χ/2)
//!      | 1/2          0          −(15π/64) X |
//! L̃ =  | 0         2(1 + X²)       0          |
//!      | (15π/64) X   0          2(1 − X²)    |
//! λ = λ_c + ν₀,  V_T = √(μ² + λ²),  V_m = (μ² + λ(λ + ν₀))/V_T,  χ = atan2(μ, λ)
//! ```
//!
//! The residual is written with V_T and V_m evaluated at the current ν, so its
//! steady solution in hover is the momentum value ν₀ = √(C_T/2) (V_T, not V_m,
//! in the C_T column) and its derivative is the perturbation model's
//! d(2V_Tν₀)/dν₀ = 2V_m — numerical linearization gets both right.
//! Forcing: C_T thrust (along the shaft, up), C_L the aerodynamic roll moment
//! (positive right side down) and C_M the pitch moment (positive nose up), in
//! shaft axes, all over ρπR²(ΩR)² (·R for moments). The wake-skew direction is
//! taken along the hub's longitudinal axis (sideslip is not rotated into the
//! harmonics).
//!
//! Apparent mass M₁₁: 128/(75π) as in Pitt & Peters (1981); Peters (2009) gives
//! 8/(3π) for the impermeable disc (see the reference file).

use crate::ad::Scalar;
use std::f64::consts::PI;

/// Apparent-mass diagonal M (nondimensional).
pub const APPARENT_MASS: [f64; 3] = [128.0 / (75.0 * PI), 16.0 / (45.0 * PI), 16.0 / (45.0 * PI)];

const SKEW: f64 = 15.0 * PI / 64.0;

/// Flow through the disc: advance ratio μ and the free-stream component
/// normal to the disc λ_c (positive down through the disc), both over ΩR.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscFlow<S = f64> {
    pub mu: S,
    pub lambda_c: S,
}

/// Mass-flow quantities at inflow ν₀.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassFlow<S = f64> {
    pub v_t: S,
    pub v_m: S,
    /// tan(χ/2).
    pub x: S,
}

pub fn mass_flow<S: Scalar>(flow: DiscFlow<S>, nu0: S) -> MassFlow<S> {
    let lambda = flow.lambda_c + nu0;
    let v_t = (flow.mu * flow.mu + lambda * lambda)
        .sqrt()
        .max_value(1e-12);
    let v_m = (flow.mu * flow.mu + lambda * (lambda + nu0)) / v_t;
    // tan(χ/2) = μ / (V_T + λ), χ = atan2(μ, λ)
    let x = flow.mu / (v_t + lambda).max_value(1e-12);
    MassFlow { v_t, v_m, x }
}

/// L⁻¹ = diag(V_T, V_m, V_m) · L̃⁻¹ at inflow ν₀.
pub fn inverse_l<S: Scalar>(flow: DiscFlow<S>, nu0: S) -> [[S; 3]; 3] {
    let MassFlow { v_t, v_m, x } = mass_flow(flow, nu0);
    // L̃ blocks: (0,2) rows/cols [[1/2, −aX], [aX, 2(1 − X²)]], middle 2(1 + X²)
    let a = x * SKEW;
    let det = (x * x).sub_from(1.0) * (0.5 * 2.0) + a * a;
    let inv00 = (x * x).sub_from(1.0) * 2.0 / det;
    let inv02 = a / det;
    let inv20 = -a / det;
    let inv22 = det.div_from(0.5);
    let inv11 = ((x * x + 1.0) * 2.0).div_from(1.0);
    let o = S::zero();
    [
        [v_t * inv00, o, v_t * inv02],
        [o, v_m * inv11, o],
        [v_m * inv20, o, v_m * inv22],
    ]
}

/// Residual M ν′ + L⁻¹ν − {C_T, −C_L, −C_M}; `nu_prime` = dν/dψ.
pub fn inflow_residual(
    nu: [f64; 3],
    nu_prime: [f64; 3],
    forcing: [f64; 3],
    flow: DiscFlow,
) -> [f64; 3] {
    let li = inverse_l(flow, nu[0]);
    let rhs = [forcing[0], -forcing[1], -forcing[2]];
    std::array::from_fn(|i| {
        APPARENT_MASS[i] * nu_prime[i] + li[i][0] * nu[0] + li[i][1] * nu[1] + li[i][2] * nu[2]
            - rhs[i]
    })
}

/// Steady inflow for given aerodynamic forcing: solves L⁻¹(ν)ν = F by Newton
/// iteration on ν₀ (the harmonics follow linearly).
pub fn steady_inflow(forcing: [f64; 3], flow: DiscFlow) -> [f64; 3] {
    let rhs = [forcing[0], -forcing[1], -forcing[2]];
    // uniform part: ν₀ = C_T/(2V_T) with the skew coupling to ν_c handled by
    // solving the 3×3 linear system at each ν₀
    let solve_at = |nu0: f64| -> [f64; 3] {
        let li = inverse_l(flow, nu0);
        // 2×2 system in (ν₀, ν_c), ν_s separate
        let det = li[0][0] * li[2][2] - li[0][2] * li[2][0];
        let n0 = (rhs[0] * li[2][2] - li[0][2] * rhs[2]) / det;
        let nc = (li[0][0] * rhs[2] - li[2][0] * rhs[0]) / det;
        [n0, rhs[1] / li[1][1], nc]
    };
    // Newton on g(ν₀) = ν₀(ν₀) − ν₀, derivative by central differences
    let g = |n: f64| solve_at(n)[0] - n;
    let mut nu0 = (forcing[0].abs() / 2.0)
        .sqrt()
        .max(1e-4)
        .copysign(forcing[0]);
    for _ in 0..100 {
        let h = 1e-7 * nu0.abs().max(1e-3);
        let slope = (g(nu0 + h) - g(nu0 - h)) / (2.0 * h);
        let next = nu0 - g(nu0) / slope;
        let done = (next - nu0).abs() < 1e-15;
        nu0 = next;
        if done {
            break;
        }
    }
    solve_at(nu0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hover: momentum theory ν₀ = √(C_T/2) (docs/data-provenance.md §7) for the BO-105
    /// and UH-60 thrust coefficients.
    #[test]
    fn hover_inflow_is_momentum_theory() {
        for ct in [0.004661, 0.005814, 0.01] {
            let nu = steady_inflow(
                [ct, 0.0, 0.0],
                DiscFlow {
                    mu: 0.0,
                    lambda_c: 0.0,
                },
            );
            assert!((nu[0] - (ct / 2.0).sqrt()).abs() < 1e-10, "{nu:?}");
            assert!(nu[1].abs() < 1e-14 && nu[2].abs() < 1e-12);
        }
    }

    /// High-speed limit: Glauert's ν₀ → C_T/(2μ); the longitudinal gradient is
    /// positive (more inflow over the tail).
    #[test]
    fn forward_flight_tends_to_glauert() {
        let ct: f64 = 0.005;
        let nu = steady_inflow(
            [ct, 0.0, 0.0],
            DiscFlow {
                mu: 0.35,
                lambda_c: 0.0,
            },
        );
        let glauert = ct / (2.0 * (0.35_f64 * 0.35 + nu[0] * nu[0]).sqrt());
        assert!(
            (nu[0] - glauert).abs() / glauert < 0.05,
            "{nu:?} vs {glauert}"
        );
        assert!(nu[2] > 0.0);
        let r = inflow_residual(
            nu,
            [0.0; 3],
            [ct, 0.0, 0.0],
            DiscFlow {
                mu: 0.35,
                lambda_c: 0.0,
            },
        );
        assert!(r.iter().all(|x| x.abs() < 1e-12), "{r:?}");
    }

    /// The perturbation derivative in hover is 2V_m = 4ν₀, so the quasi-steady
    /// ∂ν₀/∂C_T = 1/(4ν₀) (docs/data-provenance.md §7), by central differences.
    #[test]
    fn hover_inflow_derivative_is_one_over_four_lambda() {
        let ct: f64 = 0.005;
        let flow = DiscFlow {
            mu: 0.0,
            lambda_c: 0.0,
        };
        let nu0 = (ct / 2.0_f64).sqrt();
        let h = 1e-7;
        let d = (inflow_residual([nu0 + h, 0.0, 0.0], [0.0; 3], [ct, 0.0, 0.0], flow)[0]
            - inflow_residual([nu0 - h, 0.0, 0.0], [0.0; 3], [ct, 0.0, 0.0], flow)[0])
            / (2.0 * h);
        assert!((d - 4.0 * nu0).abs() < 1e-6, "{d} vs {}", 4.0 * nu0);
        // and the time constant τ₀ = M₁₁/(4ν₀Ω) follows from M / d
        let tau0 = APPARENT_MASS[0] / d / 44.4;
        assert!((tau0 - APPARENT_MASS[0] / (4.0 * nu0 * 44.4)).abs() < 1e-9);
    }

    /// Moment forcing: a nose-up pitch moment lowers the inflow at the front
    /// (ν_c from −C_M), a right-side-down roll moment raises it on the left.
    #[test]
    fn moment_forcing_tilts_the_inflow_as_momentum_says() {
        let flow = DiscFlow {
            mu: 0.0,
            lambda_c: 0.0,
        };
        let nu = steady_inflow([0.005, 0.0, 1e-4], flow);
        // λ_i(ψ = 180°, front) = ν₀ − ν_c: a nose-up moment means more lift in front
        assert!(nu[2] < 0.0);
        let nu = steady_inflow([0.005, 1e-4, 0.0], flow);
        assert!(nu[1] < 0.0, "more lift on the left (ψ = 270°): {nu:?}");
    }
}
