//! Airfoil tables generated from documented section models (docs/model.md §3.4): compressible
//! thin-airfoil lift slope, stall, flat plate beyond stall, drag polar with drag divergence,
//! quarter-chord moment. The shipped C81 files `data/airfoils/*.c81` are exactly what
//! [`write_shipped_tables`] produces from the parameter sets below (a test checks this).
//!
//! # Model (α in degrees, α_e = wrap(α − α₀), s = lift slope per degree at Mach M)
//! * Lift slope: Prandtl–Glauert s(M) = a₀/√(1−M²) up to `pg_mach_limit` (0.8, where the
//!   factor is 1/0.6); above it the slope falls linearly to a₀ at M = 1 (transonic lift loss;
//!   the reference NACA 0012 table has about a₀ at M 0.9–1.0, docs/data-provenance.md
//!   §3.2). This keeps the table finite at M = 1.
//! * Attached lift with a rounded peak: with c = CL_max(M), r = `linear_fraction`,
//!   x₁ = r c/s and x_p = (2 − r) c/s,
//!   CL_att = s α_e for |α_e| ≤ x₁; c − (1−r) c ((x_p − |α_e|)/(x_p − x₁))² (sign of α_e) up to
//!   x_p; ±c beyond. This is C¹, reaches exactly CL_max at the stall angle α₀ ± x_p, and the
//!   stall angle falls with Mach because c falls and s rises.
//! * Post-stall blend to the flat plate over a width Δ(M): σ = smoothstep((|α_e| − x_p)/Δ)
//!   (3t² − 2t³), coefficient = (1 − σ)·attached + σ·flat plate. Δ grows linearly from
//!   `stall_width_low_mach_deg` at M ≤ 0.3 to `stall_width_high_mach_deg` at M ≥ 0.8: at high
//!   subsonic Mach the lift plateaus instead of dropping (reference NACA 0012 table: within
//!   15 % of its maximum over 8–16.5° at M 0.6–0.8, but 1.33 → 0.8 between 13° and 21° at M 0).
//! * Flat plate (Hoerner normal-force model, geometric α): C_N = CD90 sin α,
//!   CL_fp = C_N cos α = (CD90/2) sin 2α, CD_fp = CD_edge cos²α + CD90 sin²α,
//!   CM_fp = −C_N (x_cp − ¼), centre of pressure x_cp = ¼ + ¼ |α|/90° (quarter chord at 0°,
//!   mid-chord at 90°, three-quarter chord at 180° — reversed flow).
//! * Attached drag: CD_att = CD₀ + k CL_att² + CD_wave, CD_wave = 20 (M_w − M_crit)⁴ for
//!   M_w > M_crit (Lock's fourth-power law), M_crit = M_dd − (0.1/80)^{1/3} so that
//!   dCD/dM = 0.1 at M_dd (the drag-divergence definition), Korn's M_dd = κ_A − t/c − |CL_att|/10
//!   (two-dimensional, unswept). The quartic is a fit near divergence only: M_w = min(M,
//!   M_dd + `wave_drag_mach_span`) freezes the wave drag beyond (the NACA 0012 table's CD(0°)
//!   grows only from .078 to .095 between M .9 and 1.0, docs/data-provenance.md §3.2).
//! * Attached moment: constant CM₀ (no Mach tuck — an approximation above M_dd).
//! * Stall is symmetric about α₀ (same CL_max magnitude for negative lift), α₀ and CM₀ do not
//!   vary with Mach, the flat plate does not vary with Mach: approximations.

use std::fmt::Write as _;
use std::path::Path;

use ndarray::Array2;

use super::airfoil::{AirfoilTable, CoefficientGrid, wrap_alpha_deg};
use super::c81::{self, C81Error};

/// Parameters of one section model. Every value is documented at its definition below.
#[derive(Debug, Clone, PartialEq)]
pub struct AirfoilModel {
    /// Shipped name (file `data/airfoils/<name>.c81`).
    pub name: &'static str,
    /// C81 title (≤ 30 characters).
    pub title: &'static str,
    /// Incompressible lift-curve slope a₀ (1/rad).
    pub lift_slope_per_rad: f64,
    /// Zero-lift angle α₀ (deg).
    pub zero_lift_alpha_deg: f64,
    /// CL_max versus Mach: (Mach, CL_max) points, interpolated linearly, clamped at the ends.
    pub cl_max_by_mach: &'static [(f64, f64)],
    /// Fraction r of CL_max up to which lift is linear in α.
    pub linear_fraction: f64,
    /// Width Δ (deg) of the blend from the stall peak to the flat plate at M ≤ 0.3.
    pub stall_width_low_mach_deg: f64,
    /// Width Δ (deg) of that blend at M ≥ 0.8 (linear in Mach between).
    pub stall_width_high_mach_deg: f64,
    /// Mach up to which Prandtl–Glauert scaling of the lift slope is used.
    pub pg_mach_limit: f64,
    /// Minimum profile drag CD₀.
    pub cd0: f64,
    /// Induced-type polar factor k in CD₀ + k CL².
    pub drag_polar_k: f64,
    /// Korn technology factor κ_A.
    pub korn_factor: f64,
    /// Thickness ratio t/c.
    pub thickness_ratio: f64,
    /// Mach span beyond M_dd over which the quartic wave-drag law is applied.
    pub wave_drag_mach_span: f64,
    /// Flat-plate drag normal to the flow, CD at α = 90°.
    pub cd90: f64,
    /// Flat-plate (edgewise / reversed-flow) drag at α = 0°, 180°.
    pub cd_edgewise: f64,
    /// Attached-flow quarter-chord moment CM₀ (positive nose-up).
    pub cm0: f64,
}

/// Common values, with sources:
/// * r = 0.9: the NACA 0012 table (docs/data-provenance.md §3.2) is linear to CL ≈ 1.25 of
///   CL_max 1.334.
/// * Δ = 8° at M ≤ 0.3: that table falls from its peak at 13–14° to 0.8 at 21° (≈ the flat
///   plate); Δ = 20° at M ≥ 0.8: at M 0.8 it falls only from .82 (12°) to .68 (21°).
/// * PG limit 0.8: slope factor capped at 1/0.6 (the table's CL(2°) slope at M 0.8 is ≈ 1.9 a₀,
///   at M 0.9 ≈ a₀; a cap keeps the model finite and monotone until transonic lift loss).
/// * k = 0.0085: fit to that table at M = 0: (CD − .008)/CL² = .0081 at 8°, .0089 at 12°.
/// * wave-drag span 0.15: quartic frozen at M_dd + 0.15 (module docs).
/// * CD90 = 2.0: two-dimensional flat plate normal to the flow (Hoerner, *Fluid-Dynamic Drag*,
///   1965, ≈ 1.98–2.0; UNVERIFIED-RECOLLECTION); the NACA 0012 table has 2.022 at 90°.
/// * CD_edge = 0.02: the NACA 0012 table gives .022 at ±180°.
const LINEAR_FRACTION: f64 = 0.9;
const STALL_WIDTH_LOW_MACH_DEG: f64 = 8.0;
const STALL_WIDTH_HIGH_MACH_DEG: f64 = 20.0;
const PG_MACH_LIMIT: f64 = 0.8;
const DRAG_POLAR_K: f64 = 0.0085;
const WAVE_DRAG_MACH_SPAN: f64 = 0.15;
const CD90: f64 = 2.0;
const CD_EDGEWISE: f64 = 0.02;

/// NACA 0012-like symmetric section.
/// * a₀ = 6.05/rad: the reference NACA 0012 table's CL(2°) = .211 at M ≤ 0.2
///   (docs/data-provenance.md §3.2).
/// * α₀ = 0, CM₀ = 0: symmetric section.
/// * CL_max(M): maxima of that table's columns (1.334 at M 0–0.2, 1.28 at 0.3, 1.13 at 0.4,
///   1.0 at 0.5, ≈ .97 at 0.6–0.7, .85 at 0.75, .82 at 0.8, .74 at 0.9–1.0).
/// * CD₀ = 0.008: that table at α = 0, M ≤ 0.7.
/// * t/c = 0.12, κ_A = 0.90 ⇒ M_dd(CL = 0) = 0.78: calibrated to that table, whose CD(0°) is
///   .008 at M .75 and .0137 at M .8 (the Lock law with M_dd 0.78 gives .0087 and .0134).
///   Korn's textbook κ_A = 0.87 for conventional sections would give 0.75.
pub const NACA0012: AirfoilModel = AirfoilModel {
    name: "naca0012",
    title: "NACA 0012-LIKE ROTORSWEEP V1",
    lift_slope_per_rad: 6.05,
    zero_lift_alpha_deg: 0.0,
    cl_max_by_mach: &[
        (0.0, 1.334),
        (0.2, 1.334),
        (0.3, 1.28),
        (0.4, 1.13),
        (0.5, 1.0),
        (0.7, 0.97),
        (0.75, 0.85),
        (0.8, 0.82),
        (0.9, 0.74),
    ],
    linear_fraction: LINEAR_FRACTION,
    stall_width_low_mach_deg: STALL_WIDTH_LOW_MACH_DEG,
    stall_width_high_mach_deg: STALL_WIDTH_HIGH_MACH_DEG,
    pg_mach_limit: PG_MACH_LIMIT,
    cd0: 0.008,
    drag_polar_k: DRAG_POLAR_K,
    korn_factor: 0.90,
    thickness_ratio: 0.12,
    wave_drag_mach_span: WAVE_DRAG_MACH_SPAN,
    cd90: CD90,
    cd_edgewise: CD_EDGEWISE,
    cm0: 0.0,
};

/// NACA 23012-like cambered section (BO-105-like rotor; the HART II / BO-105 blade uses the
/// NACA 23012, docs/data-provenance.md §2.1).
/// * a₀ = 6.0/rad, α₀ = −1.2°, CM₀ = −0.01: NACA 23012 low-speed values (Abbott & von
///   Doenhoff, *Theory of Wing Sections*, 1959: ≈ 0.105/deg, −1.2°, ≈ −0.01;
///   UNVERIFIED-RECOLLECTION), inside the planning ranges of docs/data-provenance.md §3.1
///   (a₀ 5.73–6.1, α₀ ≈ −1.2°, CM₀ ≈ −0.01).
/// * CL_max(M): 1.45 at M 0.3 (planning range 1.4–1.5); the Mach trend is the NACA 0012 table's,
///   raised by a camber increment of 0.15 at low Mach tapering to 0.04 at M 0.9.
/// * CD₀ = 0.008, κ_A = 0.90, t/c = 0.12 (as the NACA 0012-like set; same thickness).
pub const NACA23012: AirfoilModel = AirfoilModel {
    name: "naca23012",
    title: "NACA 23012-LIKE ROTORSWEEP V1",
    lift_slope_per_rad: 6.0,
    zero_lift_alpha_deg: -1.2,
    cl_max_by_mach: &[
        (0.0, 1.50),
        (0.3, 1.45),
        (0.4, 1.30),
        (0.5, 1.15),
        (0.7, 1.05),
        (0.75, 0.92),
        (0.8, 0.87),
        (0.9, 0.78),
    ],
    linear_fraction: LINEAR_FRACTION,
    stall_width_low_mach_deg: STALL_WIDTH_LOW_MACH_DEG,
    stall_width_high_mach_deg: STALL_WIDTH_HIGH_MACH_DEG,
    pg_mach_limit: PG_MACH_LIMIT,
    cd0: 0.008,
    drag_polar_k: DRAG_POLAR_K,
    korn_factor: 0.90,
    thickness_ratio: 0.12,
    wave_drag_mach_span: WAVE_DRAG_MACH_SPAN,
    cd90: CD90,
    cd_edgewise: CD_EDGEWISE,
    cm0: -0.01,
};

/// SC1095-like section (UH-60-like rotor; the UH-60A blade uses SC1095 / SC1094R8,
/// docs/data-provenance.md §2.2, UNVERIFIED-RECOLLECTION).
/// * a₀ = 6.3/rad, α₀ = −1.5°: mid-points of the planning ranges of docs/data-provenance.md
///   §3.1 (5.9–6.5/rad, −1…−2°); J-GenHel's simple UH-60 model codes 6.5/rad and −2°.
/// * CD₀ = 0.008: the planning range and J-GenHel.
/// * CM₀ = −0.01: chosen (a low-moment rotor section with trailing-edge tab; not sourced).
/// * CL_max(M): 1.45 at M 0.3 (SC1095 static CL_max ≈ 1.4–1.5 at M 0.3, e.g. Bousman, NASA
///   TM-2000-209601; UNVERIFIED-RECOLLECTION); Mach trend as the NACA 23012-like set, slightly
///   higher above M 0.4 for the thinner section.
/// * t/c = 0.095 (SC1095), κ_A = 0.905 ⇒ M_dd(CL = 0) = 0.81: chosen 0.03 above the NACA
///   0012-like set, for a thinner rotor section designed for the advancing tip (not sourced).
pub const SC1095: AirfoilModel = AirfoilModel {
    name: "sc1095",
    title: "SC1095-LIKE ROTORSWEEP V1",
    lift_slope_per_rad: 6.3,
    zero_lift_alpha_deg: -1.5,
    cl_max_by_mach: &[
        (0.0, 1.50),
        (0.3, 1.45),
        (0.4, 1.33),
        (0.5, 1.20),
        (0.7, 1.08),
        (0.75, 0.98),
        (0.8, 0.90),
        (0.9, 0.80),
    ],
    linear_fraction: LINEAR_FRACTION,
    stall_width_low_mach_deg: STALL_WIDTH_LOW_MACH_DEG,
    stall_width_high_mach_deg: STALL_WIDTH_HIGH_MACH_DEG,
    pg_mach_limit: PG_MACH_LIMIT,
    cd0: 0.008,
    drag_polar_k: DRAG_POLAR_K,
    korn_factor: 0.905,
    thickness_ratio: 0.095,
    wave_drag_mach_span: WAVE_DRAG_MACH_SPAN,
    cd90: CD90,
    cd_edgewise: CD_EDGEWISE,
    cm0: -0.01,
};

/// Number of shipped models (checked against the embedded names in `airfoil`).
pub const SHIPPED_MODEL_COUNT: usize = 3;

/// The shipped section models, in the order of `airfoil::shipped_airfoils()`.
pub fn shipped_models() -> [&'static AirfoilModel; SHIPPED_MODEL_COUNT] {
    [&NACA0012, &NACA23012, &SC1095]
}

/// Mach grid of the generated tables: 0.1 steps to 0.5, 0.05 to 0.6, 0.025 through the
/// drag-divergence range 0.6–0.9, then 0.95, 1.0.
pub const MACH_GRID: [f64; 22] = [
    0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.55, 0.6, 0.625, 0.65, 0.675, 0.7, 0.725, 0.75, 0.775, 0.8,
    0.825, 0.85, 0.875, 0.9, 0.95, 1.0,
];

/// α grid (deg) of the generated tables, symmetric about 0: 1° steps for |α| ≤ 20° (all stall
/// angles of the models lie inside), 2° to 30°, 5° to 50°, 10° to 180°. 85 values (the C81
/// I2 count allows at most 99).
pub fn alpha_grid_deg() -> Vec<f64> {
    let mut positive: Vec<f64> = (0..=20).map(f64::from).collect();
    positive.extend([22.0, 24.0, 26.0, 28.0]);
    positive.extend([30.0, 35.0, 40.0, 45.0]);
    positive.extend((5..=18).map(|k| 10.0 * f64::from(k)));
    let mut grid: Vec<f64> = positive.iter().skip(1).rev().map(|a| -a).collect();
    grid.extend(positive);
    grid
}

/// Smoothstep 3t² − 2t³ on [0, 1], clamped.
fn smoothstep(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

impl AirfoilModel {
    /// Lift-curve slope (1/rad): a₀/√(1−M²) up to the PG limit, then linear to a₀ at M = 1.
    pub fn lift_slope(&self, mach: f64) -> f64 {
        let m = mach.abs();
        let pg = |m: f64| self.lift_slope_per_rad / (1.0 - m * m).sqrt();
        let ml = self.pg_mach_limit;
        if m <= ml {
            pg(m)
        } else {
            let f = ((m - ml) / (1.0 - ml)).min(1.0);
            pg(ml) + (self.lift_slope_per_rad - pg(ml)) * f
        }
    }

    /// CL_max at Mach `mach` (piecewise linear in the (Mach, CL_max) points, clamped).
    pub fn cl_max(&self, mach: f64) -> f64 {
        let pts = self.cl_max_by_mach;
        if mach <= pts[0].0 {
            return pts[0].1;
        }
        for w in pts.windows(2) {
            if mach <= w[1].0 {
                let t = (mach - w[0].0) / (w[1].0 - w[0].0);
                return w[0].1 + t * (w[1].1 - w[0].1);
            }
        }
        pts[pts.len() - 1].1
    }

    /// Angle of attack (deg) of the positive stall peak, α₀ + (2 − r) CL_max/s.
    pub fn stall_alpha_deg(&self, mach: f64) -> f64 {
        self.zero_lift_alpha_deg + self.peak_offset_deg(mach)
    }

    fn peak_offset_deg(&self, mach: f64) -> f64 {
        let s = self.lift_slope(mach).to_radians(); // per degree
        (2.0 - self.linear_fraction) * self.cl_max(mach) / s
    }

    /// Post-stall blend width Δ(M) (deg): linear from the low-Mach width at M 0.3 to the
    /// high-Mach width at M 0.8, constant outside.
    pub fn stall_width_deg(&self, mach: f64) -> f64 {
        let t = ((mach - 0.3) / 0.5).clamp(0.0, 1.0);
        self.stall_width_low_mach_deg
            + t * (self.stall_width_high_mach_deg - self.stall_width_low_mach_deg)
    }

    /// Korn drag-divergence Mach M_dd = κ_A − t/c − |CL|/10.
    pub fn drag_divergence_mach(&self, cl: f64) -> f64 {
        self.korn_factor - self.thickness_ratio - cl.abs() / 10.0
    }

    /// Critical Mach of Lock's law, M_dd − (0.1/80)^{1/3} (dCD_wave/dM = 0.1 at M_dd).
    pub fn critical_mach(&self, cl: f64) -> f64 {
        self.drag_divergence_mach(cl) - (0.1f64 / 80.0).cbrt()
    }

    /// Wave drag 20 (M_w − M_crit)⁴ with M_w = min(M, M_dd + span).
    pub fn wave_drag(&self, mach: f64, cl: f64) -> f64 {
        let mw = mach.min(self.drag_divergence_mach(cl) + self.wave_drag_mach_span);
        let dm = mw - self.critical_mach(cl);
        if dm > 0.0 { 20.0 * dm.powi(4) } else { 0.0 }
    }

    /// Attached-flow lift (rounded peak) at effective angle `alpha_e_deg` = α − α₀.
    fn attached_lift(&self, alpha_e_deg: f64, mach: f64) -> f64 {
        let s = self.lift_slope(mach).to_radians();
        let c = self.cl_max(mach);
        let r = self.linear_fraction;
        let x1 = r * c / s;
        let xp = (2.0 - r) * c / s;
        let x = alpha_e_deg.abs();
        let magnitude = if x <= x1 {
            s * x
        } else if x <= xp {
            let u = (xp - x) / (xp - x1);
            c - (1.0 - r) * c * u * u
        } else {
            c
        };
        magnitude.copysign(alpha_e_deg)
    }

    /// Model (c_l, c_d, c_m) at α (deg, any value) and Mach.
    pub fn coefficients(&self, alpha_deg: f64, mach: f64) -> (f64, f64, f64) {
        let alpha = wrap_alpha_deg(alpha_deg);
        let alpha_e = wrap_alpha_deg(alpha - self.zero_lift_alpha_deg);
        let sigma =
            smoothstep((alpha_e.abs() - self.peak_offset_deg(mach)) / self.stall_width_deg(mach));

        let cl_att = self.attached_lift(alpha_e, mach);
        let cd_att = self.cd0 + self.drag_polar_k * cl_att * cl_att + self.wave_drag(mach, cl_att);
        let cm_att = self.cm0;

        let a = alpha.to_radians();
        let (sin_a, cos_a) = a.sin_cos();
        let cn = self.cd90 * sin_a;
        let cl_fp = cn * cos_a;
        let cd_fp = self.cd_edgewise * cos_a * cos_a + self.cd90 * sin_a * sin_a;
        let cm_fp = -cn * 0.25 * alpha.abs() / 90.0;

        (
            (1.0 - sigma) * cl_att + sigma * cl_fp,
            (1.0 - sigma) * cd_att + sigma * cd_fp,
            (1.0 - sigma) * cm_att + sigma * cm_fp,
        )
    }

    /// The model tabulated on [`alpha_grid_deg`] × [`MACH_GRID`] (full f64 precision).
    pub fn table(&self) -> AirfoilTable {
        let alpha = alpha_grid_deg();
        let shape = (alpha.len(), MACH_GRID.len());
        let mut cl = Array2::zeros(shape);
        let mut cd = Array2::zeros(shape);
        let mut cm = Array2::zeros(shape);
        for (i, &a) in alpha.iter().enumerate() {
            for (j, &m) in MACH_GRID.iter().enumerate() {
                // Round-off (e.g. sin 2α at ±180°) is written as an exact zero.
                let clean = |x: f64| if x.abs() < 1e-12 { 0.0 } else { x };
                let (l, d, q) = self.coefficients(a, m);
                cl[[i, j]] = clean(l);
                cd[[i, j]] = clean(d);
                cm[[i, j]] = clean(q);
            }
        }
        let grid = |v| {
            CoefficientGrid::new(alpha.clone(), MACH_GRID.to_vec(), v)
                .expect("model grids are finite and strictly increasing")
        };
        AirfoilTable::new(self.title, grid(cl), grid(cd), grid(cm))
    }

    /// One Markdown table row of the parameters.
    fn parameter_row(&self) -> String {
        let clmax: Vec<String> = self
            .cl_max_by_mach
            .iter()
            .map(|(m, c)| format!("{m}:{c}"))
            .collect();
        format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.3} |\n",
            self.name,
            self.lift_slope_per_rad,
            self.zero_lift_alpha_deg,
            clmax.join(" "),
            self.cd0,
            self.cm0,
            self.korn_factor,
            self.thickness_ratio,
            self.cd90,
            self.drag_divergence_mach(0.0),
        )
    }
}

/// Text of `data/airfoils/MODELS.md`: the parameter sets of the shipped tables.
pub fn models_markdown() -> String {
    let mut s = String::from(
        "# Shipped airfoil tables (generated — do not edit)\n\n\
         Written by `rotorsweep::aero::airfoil_model::write_shipped_tables`; the model, every\n\
         parameter and its source are documented in `src/aero/airfoil_model.rs`.\n\
         Grids: α (deg) ",
    );
    let alpha: Vec<String> = alpha_grid_deg().iter().map(|a| format!("{a}")).collect();
    let mach: Vec<String> = MACH_GRID.iter().map(|m| format!("{m}")).collect();
    write!(s, "{}; Mach {}.\n\n", alpha.join(" "), mach.join(" ")).expect("String write");
    write!(
        s,
        "Common: linear to {LINEAR_FRACTION}·CL_max, stall blend {STALL_WIDTH_LOW_MACH_DEG}° (M ≤ 0.3) to \
         {STALL_WIDTH_HIGH_MACH_DEG}° (M ≥ 0.8), \
         Prandtl–Glauert to M {PG_MACH_LIMIT}, k = {DRAG_POLAR_K}, wave-drag span \
         {WAVE_DRAG_MACH_SPAN}, CD90 = {CD90}, CD_edge = {CD_EDGEWISE}.\n\n"
    )
    .expect("String write");
    s.push_str(
        "| name | a0 (1/rad) | alpha0 (deg) | CL_max (Mach:value) | CD0 | CM0 | Korn kappa | t/c | CD90 | M_dd(CL=0) |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for model in shipped_models() {
        s.push_str(&model.parameter_row());
    }
    s
}

/// Write the shipped tables (`<name>.c81`) and `MODELS.md` into `dir` (created if needed).
/// `data/airfoils/` holds exactly this output.
pub fn write_shipped_tables(dir: &Path) -> Result<(), C81Error> {
    let io = |source| C81Error::Io {
        file: dir.display().to_string(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(io)?;
    for model in shipped_models() {
        c81::write_c81_file(&model.table(), &dir.join(format!("{}.c81", model.name)))?;
    }
    let path = dir.join("MODELS.md");
    std::fs::write(&path, models_markdown()).map_err(|source| C81Error::Io {
        file: path.display().to_string(),
        source,
    })
}
