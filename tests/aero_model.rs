//! Shipped airfoil tables: checks of the generated tables against analytic limits of the
//! documented section models, and the shipped files against the generator.
//!
//! Regenerate the shipped files with
//! `ROTORSWEEP_REGENERATE_AIRFOILS=1 cargo test --release --test aero_model shipped_files`.

use std::path::PathBuf;

use rotorsweep::aero::airfoil::{AirfoilTable, load_airfoil, shipped_airfoils};
use rotorsweep::aero::airfoil_model::{
    AirfoilModel, MACH_GRID, NACA0012, NACA23012, SC1095, models_markdown, shipped_models,
    write_shipped_tables,
};

/// Largest printing error of a C81 value below 1 in magnitude (the format's bound, c81 docs).
const PRINT_ABS: f64 = 5e-6;

/// Printing bound of one C81 value, max(5e-6, 5e-5|x|) (c81 module docs).
fn print_tol(x: f64) -> f64 {
    PRINT_ABS.max(5e-5 * x.abs())
}

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/airfoils")
}

fn shipped(model: &AirfoilModel) -> AirfoilTable {
    load_airfoil(model.name, None).expect("shipped table loads")
}

fn at(table: &AirfoilTable, alpha_deg: f64, mach: f64) -> (f64, f64, f64) {
    table.coefficients(alpha_deg.to_radians(), mach)
}

/// Reference: the generator output written now (the files must never drift from the models).
#[test]
fn shipped_files_are_exactly_the_generator_output() {
    if std::env::var_os("ROTORSWEEP_REGENERATE_AIRFOILS").is_some() {
        write_shipped_tables(&data_dir()).unwrap();
    }
    let dir = std::env::temp_dir().join(format!("rotorsweep-airfoils-{}", std::process::id()));
    write_shipped_tables(&dir).unwrap();
    let mut names: Vec<String> = shipped_airfoils()
        .iter()
        .map(|n| format!("{n}.c81"))
        .collect();
    names.push("MODELS.md".to_string());
    for name in names {
        let generated = std::fs::read_to_string(dir.join(&name)).unwrap();
        let shipped = std::fs::read_to_string(data_dir().join(&name)).unwrap();
        assert!(
            generated == shipped,
            "data/airfoils/{name} differs from the generator output"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
    assert!(models_markdown().contains("naca23012"));
    let names: Vec<&str> = shipped_models().iter().map(|m| m.name).collect();
    assert_eq!(names, shipped_airfoils());
}

/// Reference: the embedded (parsed) table equals the model evaluated directly, to the C81
/// printing precision max(5e-6, 5e-5|x|).
#[test]
fn embedded_tables_match_the_models_to_print_precision() {
    for model in shipped_models() {
        let table = shipped(model);
        let exact = model.table();
        for (grid, exact_grid) in [
            (table.cl(), exact.cl()),
            (table.cd(), exact.cd()),
            (table.cm(), exact.cm()),
        ] {
            assert_eq!(grid.alpha_deg(), exact_grid.alpha_deg());
            assert_eq!(grid.mach(), exact_grid.mach());
            for (a, b) in grid.values().iter().zip(exact_grid.values().iter()) {
                assert!(
                    (a - b).abs() <= PRINT_ABS.max(5e-5 * b.abs()),
                    "{}: {a} vs {b}",
                    model.name
                );
            }
        }
    }
}

/// Reference: compressible thin-airfoil theory, dCL/dα = a₀/√(1−M²) (Prandtl–Glauert), at the
/// table's Mach nodes up to the documented PG limit 0.8. Tolerance: two printed values each
/// within 5e-6 over a 4° span ⇒ 2.5e-6/deg ≈ 3e-5 relative.
#[test]
fn small_alpha_lift_slope_is_prandtl_glauert() {
    for model in shipped_models() {
        let table = shipped(model);
        for &m in MACH_GRID.iter().filter(|&&m| m <= 0.8) {
            let a0 = model.zero_lift_alpha_deg;
            let slope_per_deg = (at(&table, a0 + 2.0, m).0 - at(&table, a0 - 2.0, m).0) / 4.0;
            let expected = model.lift_slope_per_rad / (1.0 - m * m).sqrt();
            let rel = (slope_per_deg.to_degrees() - expected).abs() / expected;
            assert!(
                rel < 1e-4,
                "{} M {m}: {} vs {expected}",
                model.name,
                slope_per_deg.to_degrees()
            );
        }
    }
}

/// Reference: definition of the zero-lift angle, at every Mach node.
#[test]
fn zero_lift_at_zero_lift_angle() {
    for model in shipped_models() {
        let table = shipped(model);
        for &m in &MACH_GRID {
            let cl = at(&table, model.zero_lift_alpha_deg, m).0;
            assert!(
                cl.abs() <= 2.0 * PRINT_ABS,
                "{} M {m}: CL(α0) = {cl}",
                model.name
            );
        }
    }
}

/// Reference: symmetry of a symmetric section: CL and CM odd, CD even in α.
#[test]
fn symmetric_section_is_odd_and_even() {
    let table = shipped(&NACA0012);
    for k in 0..=720 {
        let a = -179.75 + 0.5 * k as f64;
        if a >= 180.0 {
            break;
        }
        for m in [0.0, 0.33, 0.7, 0.86, 1.0] {
            let p = at(&table, a, m);
            let n = at(&table, -a, m);
            // Both sides are printed separately (negatives carry one digit less).
            assert!(
                (p.0 + n.0).abs() <= 2.0 * print_tol(p.0),
                "CL odd at {a}, M {m}"
            );
            assert!((p.1 - n.1).abs() <= 2.0 * print_tol(p.1), "CD even at {a}");
            assert!((p.2 + n.2).abs() <= 2.0 * print_tol(p.2), "CM odd at {a}");
        }
    }
}

/// Reference: flat plate normal to the flow: CL = 0, CD = CD90, and the normal force at
/// mid-chord, CM(c/4) = ∓CD90/4 at α = ±90° (Hoerner flat plate; the reference NACA 0012
/// table has CD 2.022 and CM ∓0.5 there, docs/data-provenance.md §3.2).
#[test]
fn flat_plate_values_at_ninety_degrees() {
    for model in shipped_models() {
        let table = shipped(model);
        for &m in &MACH_GRID {
            let (cl, cd, cm) = at(&table, 90.0, m);
            assert!(cl.abs() <= PRINT_ABS, "{}", model.name);
            assert!((cd - model.cd90).abs() <= PRINT_ABS);
            assert!((cm + model.cd90 / 4.0).abs() <= PRINT_ABS);
            let (cl, _, cm) = at(&table, -90.0, m);
            assert!(cl.abs() <= PRINT_ABS);
            assert!((cm - model.cd90 / 4.0).abs() <= PRINT_ABS);
        }
    }
}

/// Reference: the drag-divergence definition dCD/dM = 0.1 at M_dd (Lock/Korn), by a central
/// difference of the table over ±h = ±0.025 (the grid spacing) at the α node nearest α₀ (CL
/// there read from the table, M_dd = Korn at that CL). Error budget: for a quartic the central
/// difference exceeds the derivative by f‴h²/6 = 480 ΔM h²/6 ≈ 0.0054 (ΔM = M_dd − M_crit =
/// 0.108); where M_dd ± h are not Mach nodes, linear interpolation of the (convex) quartic
/// raises the upper value by up to h²/8 · f″(M_dd + h) = 7.8e-5 · 240 · 0.133² = 3.3e-4, i.e.
/// the slope by up to 0.0066. Hence +0.0055 on grid nodes, +0.0121 otherwise.
/// Below M_crit the drag is Mach independent.
#[test]
fn drag_rises_steeply_past_divergence() {
    for model in shipped_models() {
        let table = shipped(model);
        let alpha = *table
            .cd()
            .alpha_deg()
            .iter()
            .min_by(|a, b| {
                let da = (*a - model.zero_lift_alpha_deg).abs();
                let db = (*b - model.zero_lift_alpha_deg).abs();
                da.total_cmp(&db)
            })
            .unwrap();
        let cl = at(&table, alpha, 0.75).0;
        let mdd = model.drag_divergence_mach(cl);
        let h = 0.025;
        let on_nodes = MACH_GRID.iter().any(|m| (m - mdd).abs() < 1e-12);
        let tol = if on_nodes { 0.0055 } else { 0.0121 };
        let slope = (at(&table, alpha, mdd + h).1 - at(&table, alpha, mdd - h).1) / (2.0 * h);
        assert!(
            slope > 0.1 && slope - 0.1 < tol,
            "{}: dCD/dM at α {alpha}, M_dd {mdd} = {slope}",
            model.name
        );
        let (cl_low, low, _) = at(&table, alpha, 0.3);
        let cd_att = model.cd0 + model.drag_polar_k * cl_low * cl_low;
        assert!(
            (low - cd_att).abs() <= 2.0 * PRINT_ABS,
            "{}: CD {low} vs {cd_att}",
            model.name
        );
        // Steep: well above M_dd the drag is many times CD0.
        assert!(at(&table, alpha, 0.9).1 > 5.0 * model.cd0);
    }
}

/// Reference: the stall-model definitions: CL reaches CL_max(M) at the stall angle and the
/// stall angle falls with Mach up to the Prandtl–Glauert limit (above it the lift slope
/// collapses faster than CL_max and the stall angle may rise again — documented); plus the
/// planning ranges of the cambered sections (docs/data-provenance.md §3.1).
#[test]
fn stall_peak_and_targets() {
    for model in shipped_models() {
        let mut previous = f64::INFINITY;
        for &m in &MACH_GRID {
            let stall = model.stall_alpha_deg(m);
            let peak = model.coefficients(stall, m).0;
            assert!((peak - model.cl_max(m)).abs() < 1e-12);
            // The analytic curve's maximum over α is at the stall angle.
            let max = (0..4000)
                .map(|k| model.coefficients(-20.0 + 0.01 * k as f64, m).0)
                .fold(f64::NEG_INFINITY, f64::max);
            assert!(max <= model.cl_max(m) + 1e-12 && max >= model.cl_max(m) - 1e-3);
            if m <= model.pg_mach_limit {
                assert!(
                    stall <= previous + 1e-12,
                    "{} stall angle rises at M {m}",
                    model.name
                );
                previous = stall;
            }
        }
    }
    assert!((1.4..=1.5).contains(&NACA23012.cl_max(0.3)));
    assert!((5.73..=6.1).contains(&NACA23012.lift_slope_per_rad));
    assert!((5.9..=6.5).contains(&SC1095.lift_slope_per_rad));
    assert!((-2.0..=-1.0).contains(&SC1095.zero_lift_alpha_deg));
    // Tables resolve the stall region with ≤ 1° spacing.
    let table = shipped(&NACA23012);
    for w in table.cl().alpha_deg().windows(2) {
        if w[0].abs() <= 20.0 && w[1].abs() <= 20.0 {
            assert!(w[1] - w[0] <= 1.0);
        }
    }
}

/// Reference: continuity of the tables across α = ±180° (periodic data) and lookups with
/// out-of-range Mach (clamped).
#[test]
fn tables_are_periodic_and_clamped() {
    for model in shipped_models() {
        let table = shipped(model);
        for m in [0.0, 0.5, 1.0] {
            let lo = at(&table, -180.0, m);
            let hi = table.cl().value(180.0, m);
            assert!((lo.0 - hi).abs() <= PRINT_ABS);
        }
        assert_eq!(at(&table, 5.0, 1.3), at(&table, 5.0, 1.0));
    }
}
