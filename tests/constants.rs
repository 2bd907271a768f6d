//! The numerical core's constants against values typed from their published
//! sources (not computed from the code's own expressions), so that a changed
//! constant fails here even though every other test reads it from the code:
//! the Pitt–Peters apparent-mass and hover L matrices (Pitt & Peters 1981;
//! Peters & HaQuang 1988), the 5-point Gauss–Legendre rule (Abramowitz &
//! Stegun, Table 25.4), the ICAO standard atmosphere (ICAO Doc 7488 tables)
//! and the knot (1 kt = 1852 m/h, exact).

use rotorsweep::blade::shape::{GAUSS_POINTS, GAUSS_W, GAUSS_XI};
use rotorsweep::inflow::pitt_peters::{APPARENT_MASS, DiscFlow, inverse_l};
use rotorsweep::model::aero::isa;
use rotorsweep::trim::KNOT;

fn close(got: f64, want: f64, rel: f64, what: &str) {
    assert!(
        (got - want).abs() <= rel * want.abs(),
        "{what}: {got} vs the published {want} (relative tolerance {rel:e})"
    );
}

/// Pitt & Peters (1981): M = diag(128/(75π), 16/(45π), 16/(45π)) =
/// diag(0.543248872, 0.113176848, 0.113176848), typed to nine digits. (Peters' later
/// impermeable-disc value 8/(3π) = 0.848826 for M₁₁ is the documented
/// alternative the code does not use.)
#[test]
fn pitt_peters_apparent_mass_is_the_published_matrix() {
    let published = [0.543_248_872, 0.113_176_848, 0.113_176_848];
    for (i, (&m, &p)) in APPARENT_MASS.iter().zip(&published).enumerate() {
        close(m, p, 1e-8, &format!("M[{i}][{i}]"));
    }
}

/// In hover (χ = 0, X = 0) the Pitt–Peters L̃ is diag(1/2, 2, 2) and
/// L = L̃·diag(1/V_T, 1/V_m, 1/V_m) with V_T = ν₀, V_m = 2ν₀, so
/// L⁻¹ = diag(2ν₀, ν₀, ν₀) (Peters & HaQuang 1988).
#[test]
fn pitt_peters_hover_l_matrix_is_the_published_one() {
    let flow = DiscFlow {
        mu: 0.0,
        lambda_c: 0.0,
    };
    for nu0 in [0.03, 0.0483, 0.06] {
        let li = inverse_l(flow, nu0);
        let want = [[2.0 * nu0, 0.0, 0.0], [0.0, nu0, 0.0], [0.0, 0.0, nu0]];
        for i in 0..3 {
            for j in 0..3 {
                assert!(
                    (li[i][j] - want[i][j]).abs() < 1e-14,
                    "ν₀ = {nu0}: L⁻¹[{i}][{j}] = {} vs {}",
                    li[i][j],
                    want[i][j]
                );
            }
        }
    }
    // edgewise flight (χ = 90°, X = 1): L̃ = [[1/2, 0, −15π/64], [0, 4, 0],
    // [15π/64, 0, 0]] times diag(1/V_T, 1/V_m, 1/V_m); check L·L⁻¹ = I with the
    // published skew coefficient 15π/64 = 0.736311
    let (mu, nu0) = (0.3, 0.01);
    let flow = DiscFlow { mu, lambda_c: -nu0 };
    // λ = λ_c + ν₀ = 0: χ = 90°, V_T = μ, V_m = μ
    let li = inverse_l(flow, nu0);
    let skew = 0.736_311;
    let l = [
        [0.5 / mu, 0.0, -skew / mu],
        [0.0, 4.0 / mu, 0.0],
        [skew / mu, 0.0, 0.0],
    ];
    for (i, j) in (0..3).flat_map(|i| (0..3).map(move |j| (i, j))) {
        let p: f64 = (0..3).map(|k| l[i][k] * li[k][j]).sum();
        let want = if i == j { 1.0 } else { 0.0 };
        assert!((p - want).abs() < 1e-5, "(L·L⁻¹)[{i}][{j}] = {p}");
    }
}

/// Abramowitz & Stegun Table 25.4, n = 5 on [−1, 1]: abscissae 0,
/// ±0.538469310105683, ±0.906179845938664; weights 0.568888888888889,
/// 0.478628670499366, 0.236926885056189; mapped to [0, 1].
#[test]
fn gauss_legendre_rule_is_the_tabulated_one() {
    assert_eq!(GAUSS_POINTS, 5);
    let x = [
        -0.906_179_845_938_664,
        -0.538_469_310_105_683,
        0.0,
        0.538_469_310_105_683,
        0.906_179_845_938_664,
    ];
    let w = [
        0.236_926_885_056_189,
        0.478_628_670_499_366,
        0.568_888_888_888_889,
        0.478_628_670_499_366,
        0.236_926_885_056_189,
    ];
    for g in 0..5 {
        assert!((GAUSS_XI[g] - (1.0 + x[g]) / 2.0).abs() < 1e-14, "ξ[{g}]");
        assert!((GAUSS_W[g] - w[g] / 2.0).abs() < 1e-14, "w[{g}]");
    }
}

/// ICAO standard atmosphere (Doc 7488) at 0, 1000, 2000 and 3000 m, to the
/// four digits of the usual tables: density 1.225, 1.112, 1.007, 0.9093
/// kg/m³ and speed of sound 340.3, 336.4, 332.5, 328.6 m/s.
#[test]
fn isa_matches_the_standard_atmosphere_tables() {
    for (h, rho, a) in [
        (0.0, 1.225, 340.3),
        (1000.0, 1.112, 336.4),
        (2000.0, 1.007, 332.5),
        (3000.0, 0.9093, 328.6),
    ] {
        let (r, s) = isa(h);
        // half a unit of the fourth digit
        close(r, rho, 6e-4, &format!("density at {h} m"));
        close(s, a, 2e-4, &format!("speed of sound at {h} m"));
    }
}

/// The international knot is 1852 m per hour: 0.514444… m/s.
#[test]
fn knot_is_1852_metres_per_hour() {
    close(KNOT, 0.514_444_444_444, 1e-12, "knot");
}
