//! The table registry: every output table declared once — name, what one row
//! is, and its columns with arrow type, unit and description — and typed,
//! column-major row buffers that analyses fill. The key columns every table
//! carries (docs/interface.md, "Key columns") are added by the writer from the plan, so an
//! analysis only pushes its own columns.
//!
//! Adding a table (trim, poles, hq, …) = one `pub const NAME: TableDef` here
//! (or in the analysis' module) and returning it from
//! [`super::BaselineAnalysis::tables`].
use super::plan::Plan;
use arrow_array::{ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema};
use std::collections::HashMap;
use std::sync::Arc;

/// Storage type of a column (f64 for every measured quantity, i64 for
/// counts and indices, UTF-8 for labels).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnType {
    Int64,
    Float64,
    Utf8,
    /// Flags (`smooth`).
    Boolean,
}

impl ColumnType {
    pub fn arrow(self) -> DataType {
        match self {
            ColumnType::Int64 => DataType::Int64,
            ColumnType::Float64 => DataType::Float64,
            ColumnType::Utf8 => DataType::Utf8,
            ColumnType::Boolean => DataType::Boolean,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            ColumnType::Int64 => "int64",
            ColumnType::Float64 => "float64",
            ColumnType::Utf8 => "string",
            ColumnType::Boolean => "bool",
        }
    }
}

/// One column of a table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ColumnDef {
    pub name: &'static str,
    pub ty: ColumnType,
    /// May hold nulls (e.g. a timing of a step that did not run).
    pub nullable: bool,
    /// Unit (`rad/s`, `1/rev`, `s`, `-` for dimensionless, `` for labels).
    pub unit: &'static str,
    pub description: &'static str,
}

/// A column that is never null.
pub const fn col(
    name: &'static str,
    ty: ColumnType,
    unit: &'static str,
    description: &'static str,
) -> ColumnDef {
    ColumnDef {
        name,
        ty,
        nullable: false,
        unit,
        description,
    }
}

/// A column that may be null.
pub const fn nullable(
    name: &'static str,
    ty: ColumnType,
    unit: &'static str,
    description: &'static str,
) -> ColumnDef {
    ColumnDef {
        name,
        ty,
        nullable: true,
        unit,
        description,
    }
}

/// An output table: its folder name, what one row is, its own columns
/// (beyond the key columns).
#[derive(Debug, PartialEq, Eq)]
pub struct TableDef {
    pub name: &'static str,
    pub one_row_per: &'static str,
    pub columns: &'static [ColumnDef],
}

use ColumnType::{Boolean as B, Float64 as F, Int64 as I, Utf8 as S};

/// `baselines`: one row per baseline, written by the engine from the
/// [`super::BaselineRecord`] — the completion record of the baseline.
pub const BASELINES: TableDef = TableDef {
    name: "baselines",
    one_row_per: "baseline",
    columns: &[
        col("status", S, "", "ok / trim_failed / error"),
        nullable("message", S, "", "what went wrong (null when ok)"),
        nullable(
            "trim_iterations",
            I,
            "-",
            "trim iterations (null until trim runs)",
        ),
        nullable(
            "trim_evaluations",
            I,
            "-",
            "model evaluations spent by the trim",
        ),
        nullable(
            "trim_residual",
            F,
            "-",
            "largest entry of the scaled trim residual at the solution (the norm `[analysis] trim_tolerance` bounds)",
        ),
        nullable("t_modes_s", F, "s", "wall time of the blade modal analysis"),
        nullable("t_trim_s", F, "s", "wall time of the trim"),
        nullable("t_linearize_s", F, "s", "wall time of the linearization"),
        nullable(
            "t_hq_s",
            F,
            "s",
            "wall time of the handling-qualities metrics",
        ),
        nullable(
            "t_sensitivities_s",
            F,
            "s",
            "wall time of the sensitivities",
        ),
        nullable(
            "t_floquet_s",
            F,
            "s",
            "wall time of the Floquet analysis (its linearization, monodromy and exponents; null when `[analysis] stability` is averaged)",
        ),
    ],
};

/// `modes`: one row per baseline × rotating blade mode.
pub const MODES: TableDef = TableDef {
    name: "modes",
    one_row_per: "baseline × blade mode",
    columns: &[
        col("mode", I, "-", "mode number, 1 = lowest frequency"),
        col(
            "frequency_per_rev",
            F,
            "1/rev",
            "natural frequency over the nominal rotor speed",
        ),
        col("frequency_rad_s", F, "rad/s", "rotating natural frequency"),
        col(
            "kind",
            S,
            "",
            "flap / lag / torsion / mixed, from the participation",
        ),
        col(
            "participation_flap",
            F,
            "-",
            "fraction of modal kinetic energy in flap DOFs",
        ),
        col(
            "participation_lag",
            F,
            "-",
            "fraction of modal kinetic energy in lag DOFs",
        ),
        col(
            "participation_torsion",
            F,
            "-",
            "fraction of modal kinetic energy in torsion DOFs",
        ),
    ],
};

/// `trim`: one row per baseline, the harmonic-balance trim.
pub const TRIM: TableDef = TableDef {
    name: "trim",
    one_row_per: "baseline",
    columns: &[
        col(
            "collective_deg",
            F,
            "deg",
            "main-rotor collective θ0 (pitch at zero twist, i.e. at the station where twist is 0)",
        ),
        col(
            "lateral_cyclic_deg",
            F,
            "deg",
            "lateral cyclic θ1c (pitch ∝ cos ψ, ψ = 0 over the tail)",
        ),
        col(
            "longitudinal_cyclic_deg",
            F,
            "deg",
            "longitudinal cyclic θ1s (pitch ∝ sin ψ, ψ = 90° on the advancing side)",
        ),
        col(
            "tail_rotor_collective_deg",
            F,
            "deg",
            "tail-rotor collective at 0.75 R",
        ),
        col(
            "pitch_deg",
            F,
            "deg",
            "fuselage pitch attitude θ (nose up +)",
        ),
        col(
            "roll_deg",
            F,
            "deg",
            "fuselage roll attitude φ (right side down +)",
        ),
        col("lambda0", F, "-", "Pitt–Peters uniform inflow ν0 over ΩR"),
        col("lambda_s", F, "-", "Pitt–Peters lateral inflow ν_s (sin ψ)"),
        col(
            "lambda_c",
            F,
            "-",
            "Pitt–Peters longitudinal inflow ν_c (cos ψ)",
        ),
        col(
            "thrust_n",
            F,
            "N",
            "main-rotor aerodynamic thrust along the shaft",
        ),
        col(
            "power_kw",
            F,
            "kW",
            "main-rotor plus tail-rotor shaft power",
        ),
    ],
};

/// `poles`: one row per baseline × stability model × eigenvalue (the averaged linear
/// model's, the Floquet exponents of the periodic one).
pub const POLES: TableDef = TableDef {
    name: "poles",
    one_row_per: "baseline × stability × pole (each eigenvalue or exponent; a complex pair is two rows)",
    columns: &[
        col(
            "pole",
            I,
            "-",
            "pole number, ascending ω (a label, not an identity: use `label`)",
        ),
        col("real_rad_s", F, "rad/s", "real part of the eigenvalue"),
        col("imag_rad_s", F, "rad/s", "imaginary part of the eigenvalue"),
        col("omega_rad_s", F, "rad/s", "natural frequency |λ|"),
        col(
            "omega_per_rev",
            F,
            "1/rev",
            "natural frequency over the rotor speed",
        ),
        col(
            "zeta",
            F,
            "-",
            "damping ratio −Re λ/|λ| (±1 for real poles, 0 for λ = 0 exactly)",
        ),
        col(
            "label",
            S,
            "",
            "mode name, the same physical mode at every design point: carried from the nominal design of the configuration and speed by eigenvector correlation, else from the participation; body.<states>, inflow.<state>, rotor.<blade mode>.<multiblade component>, #k for repeats",
        ),
        col(
            "stability",
            S,
            "",
            "averaged (eigenvalue of the averaged constant-coefficient model) or floquet (characteristic exponent of the periodic model, labelled after the averaged pole it continues)",
        ),
    ],
};

/// `hq`: one row per baseline × ADS-33 axis.
pub const HQ: TableDef = TableDef {
    name: "hq",
    one_row_per: "baseline × axis",
    columns: &[
        col("axis", S, "", "pitch (θ/θ1s) or roll (φ/−θ1c)"),
        col(
            "mte",
            S,
            "",
            "mission-task-element class of the Level boundaries",
        ),
        col(
            "regime",
            S,
            "",
            "hover_low_speed (≤ 45 kt) or forward_flight",
        ),
        nullable(
            "omega_bw_rad_s",
            F,
            "rad/s",
            "ADS-33 bandwidth: the lesser of phase and gain bandwidth (rate response)",
        ),
        nullable(
            "omega_bw_phase_rad_s",
            F,
            "rad/s",
            "phase bandwidth (phase = −135°)",
        ),
        nullable(
            "omega_bw_gain_rad_s",
            F,
            "rad/s",
            "gain bandwidth (gain = gain(ω180) + 6 dB)",
        ),
        nullable("limited_by", S, "", "phase / gain: which bandwidth is ω_BW"),
        nullable("omega_180_rad_s", F, "rad/s", "frequency of −180° phase"),
        nullable(
            "tau_p_s",
            F,
            "s",
            "phase delay (negative values kept, as in the paper)",
        ),
        nullable(
            "phase_fit",
            S,
            "",
            "linear (two-point rule) or least_squares (nonlinear phase)",
        ),
        nullable(
            "distance_level1",
            F,
            "-",
            "signed distance D from the Level 1 boundary, scaled axes, positive inside",
        ),
        nullable(
            "level",
            F,
            "-",
            "ADS-33 Level 1, 2 or 3 on the shipped (unverified) boundaries",
        ),
        col(
            "phase_anchor_rad_s",
            F,
            "rad/s",
            "ω_a, where the phase branch is fixed (docs/model.md, phase anchor)",
        ),
        col(
            "fragile_poles_zeros",
            S,
            "",
            "poles and zeros with ω_n in [ω180, 2ω180] and ζ below 0.05 (lightly damped or right half plane), `; `-separated as `pole|zero re+imi (zeta ζ)`; empty: none",
        ),
        col(
            "n_fragile_poles_zeros",
            I,
            "-",
            "number of entries of fragile_poles_zeros",
        ),
        col(
            "near_switch",
            S,
            "",
            "switches a metric sits within the stated margin of, `;`-separated: gain_phase, fit_rule, crossing, branch; empty: none",
        ),
        nullable(
            "switch_margin_rel",
            F,
            "-",
            "signed first-order relative change of switch_margin_parameter of switch_margin_element that brings the nearest switch of a metric (gain_phase, fit_rule, crossing or branch) to zero, from the derivatives of switch_margin_method; null without sensitivities or without a switch the parameters move",
        ),
        nullable(
            "switch_margin_switch",
            S,
            "",
            "which switch switch_margin_rel reaches: gain_phase, fit_rule, crossing, branch",
        ),
        nullable(
            "switch_margin_parameter",
            S,
            "",
            "GJ / EI_flap / EI_lag: the parameter whose change reaches the switch first",
        ),
        nullable(
            "switch_margin_element",
            I,
            "-",
            "its element (1…N_E; 0 = uniform change of the whole blade)",
        ),
        nullable(
            "switch_margin_method",
            S,
            "",
            "sensitivity method of the derivatives: total where the spec asks for it, else semi_analytical",
        ),
        nullable(
            "switch_margin_design_rel",
            F,
            "-",
            "signed first-order relative change of the design scale switch_margin_design (one the sweep varies) that reaches the nearest switch along it; null where the sweep varies no design scale",
        ),
        nullable(
            "switch_margin_design",
            S,
            "",
            "that scale's design column (gj_scale, station2_ei_flap_scale, …)",
        ),
        col(
            "smooth",
            B,
            "",
            "false when a switch of a metric lies within the sweep's own step along a design scale it varies (first order, from the sensitivities; ±10 % of every parameter where it varies none); without sensitivities, when near_switch is not empty. A non-smooth value may jump between neighbouring designs and its derivative describes one side only",
        ),
        col(
            "status",
            S,
            "",
            "ok, or what is missing (no_omega_180, boundaries_unverified, …)",
        ),
        col(
            "linear_model",
            S,
            "",
            "the linear model the metrics come from: averaged (the averaged multiblade model, Eq. 13-14) or time_averaged (a two-bladed rotor: the time-averaged non-rotating model of its constant-coefficient equivalent, docs/model.md §5.5)",
        ),
    ],
};

/// `pole_sensitivities`: derivatives of every pole (paper Eq. 10-11, 30).
pub const POLE_SENSITIVITIES: TableDef = TableDef {
    name: "pole_sensitivities",
    one_row_per: "baseline × stability × pole × parameter × element × method × step",
    columns: &[
        col("pole", I, "-", "pole number of the `poles` table"),
        col("label", S, "", "the pole's label in the `poles` table"),
        col("parameter", S, "", "GJ, EI_flap or EI_lag"),
        col(
            "element",
            I,
            "-",
            "blade element (1 at the root), a span's first element; 0 = uniform increment of the property along the span",
        ),
        col(
            "element_last",
            I,
            "-",
            "last element of a span (`[sensitivities] elements` entry \"a-b\": the same relative change on elements a…b); equal to `element` otherwise",
        ),
        col(
            "element_r_start",
            F,
            "-",
            "inboard end of the element, r/R (element 0: the blade's structural root)",
        ),
        col(
            "element_r_end",
            F,
            "-",
            "outboard end of the element, r/R (element 0: the tip, 1)",
        ),
        col(
            "method",
            S,
            "",
            "semi_analytical, total, fd_no_retrim or fd_retrim",
        ),
        nullable(
            "step",
            F,
            "-",
            "relative step of the finite difference (null for semi_analytical)",
        ),
        col(
            "parameter_value",
            F,
            "N·m²",
            "p: the element's value, or for element 0 the value at 75 % radius",
        ),
        col("d_real", F, "rad/s/(N·m²)", "∂Re λ/∂p"),
        col("d_imag", F, "rad/s/(N·m²)", "∂Im λ/∂p"),
        col("d_omega_per_rev", F, "1/rev/(N·m²)", "∂(ω/Ω)/∂p"),
        col("d_zeta", F, "1/(N·m²)", "∂ζ/∂p"),
        col(
            "d_real_rel",
            F,
            "rad/s",
            "p·∂Re λ/∂p (per unit relative change)",
        ),
        col("d_imag_rel", F, "rad/s", "p·∂Im λ/∂p"),
        col("d_omega_per_rev_rel", F, "1/rev", "p·∂(ω/Ω)/∂p"),
        col("d_zeta_rel", F, "-", "p·∂ζ/∂p"),
        col(
            "stability",
            S,
            "",
            "the pole's stability model in the `poles` table: averaged (every method) or floquet (fd_no_retrim and fd_retrim)",
        ),
    ],
};

/// `hq_sensitivities`: derivatives of the ADS-33 metrics (paper Eq. 3-6).
pub const HQ_SENSITIVITIES: TableDef = TableDef {
    name: "hq_sensitivities",
    one_row_per: "baseline × axis × parameter × element × method × step",
    columns: &[
        col("axis", S, "", "pitch or roll"),
        col("parameter", S, "", "GJ, EI_flap or EI_lag"),
        col(
            "element",
            I,
            "-",
            "blade element (1 at the root), a span's first element; 0 = uniform increment of the property along the span",
        ),
        col(
            "element_last",
            I,
            "-",
            "last element of a span (`[sensitivities] elements` entry \"a-b\": the same relative change on elements a…b); equal to `element` otherwise",
        ),
        col(
            "element_r_start",
            F,
            "-",
            "inboard end of the element, r/R (element 0: the blade's structural root)",
        ),
        col(
            "element_r_end",
            F,
            "-",
            "outboard end of the element, r/R (element 0: the tip, 1)",
        ),
        col(
            "method",
            S,
            "",
            "semi_analytical, total, fd_no_retrim or fd_retrim",
        ),
        nullable(
            "step",
            F,
            "-",
            "relative step of the finite difference (null for semi_analytical)",
        ),
        col(
            "parameter_value",
            F,
            "N·m²",
            "p: the element's value, or for element 0 the value at 75 % radius",
        ),
        nullable(
            "d_omega_bw",
            F,
            "rad/s/(N·m²)",
            "∂ω_BW/∂p (limiting bandwidth)",
        ),
        nullable("d_omega_bw_phase", F, "rad/s/(N·m²)", "∂ω_BW,phase/∂p"),
        nullable("d_omega_bw_gain", F, "rad/s/(N·m²)", "∂ω_BW,gain/∂p"),
        nullable("d_omega_180", F, "rad/s/(N·m²)", "∂ω180/∂p"),
        nullable(
            "d_tau_p",
            F,
            "s/(N·m²)",
            "∂τp/∂p of the phase-fit branch in use",
        ),
        nullable("d_tau_p_two_point", F, "s/(N·m²)", "∂τp/∂p, two-point rule"),
        nullable(
            "d_tau_p_least_squares",
            F,
            "s/(N·m²)",
            "∂τp/∂p, least-squares branch",
        ),
        nullable("d_distance", F, "1/(N·m²)", "∂D/∂p (Eq. 6)"),
        nullable("d_omega_bw_rel", F, "rad/s", "p·∂ω_BW/∂p"),
        nullable("d_omega_bw_phase_rel", F, "rad/s", "p·∂ω_BW,phase/∂p"),
        nullable("d_omega_bw_gain_rel", F, "rad/s", "p·∂ω_BW,gain/∂p"),
        nullable("d_omega_180_rel", F, "rad/s", "p·∂ω180/∂p"),
        nullable("d_tau_p_rel", F, "s", "p·∂τp/∂p"),
        nullable("d_tau_p_two_point_rel", F, "s", "p·∂τp/∂p, two-point rule"),
        nullable(
            "d_tau_p_least_squares_rel",
            F,
            "s",
            "p·∂τp/∂p, least-squares branch",
        ),
        nullable("d_distance_rel", F, "-", "p·∂D/∂p"),
        col(
            "smooth",
            B,
            "",
            "the `smooth` flag of the axis' `hq` row: false when a switch of a metric lies within the sweep's step, so a derivative describes one side only",
        ),
    ],
};

/// Poles linearly extrapolated to p + Δp the paper's way (Eq. 30-31): the
/// eigenvalues of A + (∂A/∂p)Δp with trim and modes frozen, for the uniform
/// change (element 0) of each parameter and each `extrapolation_steps` Δ.
pub const EXTRAPOLATED_POLES: TableDef = TableDef {
    name: "extrapolated_poles",
    one_row_per: "baseline × parameter × relative step × pole",
    columns: &[
        col(
            "pole",
            I,
            "-",
            "the baseline pole it continues (pole number of the `poles` table)",
        ),
        col(
            "label",
            S,
            "",
            "the baseline pole's label in the `poles` table",
        ),
        col("parameter", S, "", "GJ, EI_flap or EI_lag"),
        col(
            "element",
            I,
            "-",
            "0: the uniform increment of the property along the span",
        ),
        col(
            "element_r_start",
            F,
            "-",
            "inboard end of the element, r/R (element 0: the blade's structural root)",
        ),
        col(
            "element_r_end",
            F,
            "-",
            "outboard end of the element, r/R (element 0: the tip, 1)",
        ),
        col(
            "method",
            S,
            "",
            "semi_analytical (∂A/∂p with trim and modes frozen, the paper's) or total (dA/dp with the trim and modes moving)",
        ),
        col(
            "relative_step",
            F,
            "-",
            "Δ: the change is Δp = Δ·p (p = parameter_value)",
        ),
        col(
            "parameter_value",
            F,
            "N·m²",
            "p: the property's value at 75 % radius",
        ),
        col("real", F, "rad/s", "Re λ of A + (∂A/∂p)Δp"),
        col("imag", F, "rad/s", "Im λ of A + (∂A/∂p)Δp"),
        col("omega_rad_s", F, "rad/s", "|λ|"),
        col("omega_per_rev", F, "1/rev", "|λ|/Ω"),
        col("zeta", F, "-", "−Re λ/|λ|"),
    ],
};

/// `trim_sensitivities`: the trim's change per parameter (method `total`).
pub const TRIM_SENSITIVITIES: TableDef = TableDef {
    name: "trim_sensitivities",
    one_row_per: "baseline × parameter × element",
    columns: &[
        col("parameter", S, "", "GJ, EI_flap or EI_lag"),
        col(
            "element",
            I,
            "-",
            "blade element (1 at the root), a span's first element; 0 = uniform increment of the property along the span",
        ),
        col(
            "element_last",
            I,
            "-",
            "last element of a span (`[sensitivities] elements` entry \"a-b\": the same relative change on elements a…b); equal to `element` otherwise",
        ),
        col(
            "element_r_start",
            F,
            "-",
            "inboard end of the element, r/R (element 0: the blade's structural root)",
        ),
        col(
            "element_r_end",
            F,
            "-",
            "outboard end of the element, r/R (element 0: the tip, 1)",
        ),
        col(
            "parameter_value",
            F,
            "N·m²",
            "p: the element's value, or for element 0 the value at 75 % radius",
        ),
        col(
            "d_collective",
            F,
            "rad/(N·m²)",
            "dθ0/dp (implicit-function theorem on the trim equations)",
        ),
        col("d_lateral_cyclic", F, "rad/(N·m²)", "dθ1c/dp"),
        col("d_longitudinal_cyclic", F, "rad/(N·m²)", "dθ1s/dp"),
        col("d_tail_rotor_collective", F, "rad/(N·m²)", "dθ0_TR/dp"),
        col("d_pitch", F, "rad/(N·m²)", "dΘ/dp"),
        col("d_roll", F, "rad/(N·m²)", "dΦ/dp"),
        col("d_lambda0", F, "1/(N·m²)", "dν₀/dp"),
        col("d_lambda_s", F, "1/(N·m²)", "dν_s/dp"),
        col("d_lambda_c", F, "1/(N·m²)", "dν_c/dp"),
        col("d_power_w", F, "W/(N·m²)", "dP/dp of the total power"),
        col("d_collective_rel", F, "rad", "p·dθ0/dp"),
        col("d_lateral_cyclic_rel", F, "rad", "p·dθ1c/dp"),
        col("d_longitudinal_cyclic_rel", F, "rad", "p·dθ1s/dp"),
        col("d_tail_rotor_collective_rel", F, "rad", "p·dθ0_TR/dp"),
        col("d_pitch_rel", F, "rad", "p·dΘ/dp"),
        col("d_roll_rel", F, "rad", "p·dΦ/dp"),
        col("d_lambda0_rel", F, "-", "p·dν₀/dp"),
        col("d_lambda_s_rel", F, "-", "p·dν_s/dp"),
        col("d_lambda_c_rel", F, "-", "p·dν_c/dp"),
        col("d_power_w_rel", F, "W", "p·dP/dp"),
    ],
};

/// Every table rotorsweep knows, in write order (`baselines` last: it is the
/// completion record).
pub const REGISTRY: &[&TableDef] = &[
    &MODES,
    &TRIM,
    &POLES,
    &HQ,
    &POLE_SENSITIVITIES,
    &HQ_SENSITIVITIES,
    &EXTRAPOLATED_POLES,
    &TRIM_SENSITIVITIES,
    &BASELINES,
];

/// One cell pushed into a [`Rows`]; its variant must match the column type.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cell<'a> {
    I64(i64),
    F64(f64),
    Str(&'a str),
    Bool(bool),
    Null,
}

#[derive(Debug, Clone)]
enum Buffer {
    I64(Vec<Option<i64>>),
    F64(Vec<Option<f64>>),
    Str(Vec<Option<String>>),
    Bool(Vec<Option<bool>>),
}

impl Buffer {
    fn new(ty: ColumnType) -> Buffer {
        match ty {
            ColumnType::Int64 => Buffer::I64(Vec::new()),
            ColumnType::Float64 => Buffer::F64(Vec::new()),
            ColumnType::Utf8 => Buffer::Str(Vec::new()),
            ColumnType::Boolean => Buffer::Bool(Vec::new()),
        }
    }
}

/// Column-major rows of one table for one or more baselines, with the plan
/// index of the baseline each row belongs to.
#[derive(Debug, Clone)]
pub struct Rows {
    def: &'static TableDef,
    buffers: Vec<Buffer>,
    baseline: Vec<u32>,
}

impl Rows {
    pub fn new(def: &'static TableDef) -> Rows {
        Rows {
            def,
            buffers: def.columns.iter().map(|c| Buffer::new(c.ty)).collect(),
            baseline: Vec::new(),
        }
    }

    pub fn def(&self) -> &'static TableDef {
        self.def
    }

    pub fn len(&self) -> usize {
        self.baseline.len()
    }

    pub fn is_empty(&self) -> bool {
        self.baseline.is_empty()
    }

    /// Appends one row of `baseline`, cells in the table's column order.
    /// A wrong number or type of cells, or a null in a non-null column, is a
    /// programming error and panics.
    #[track_caller]
    pub fn push(&mut self, baseline: usize, cells: &[Cell<'_>]) {
        assert_eq!(
            cells.len(),
            self.def.columns.len(),
            "table `{}` has {} columns",
            self.def.name,
            self.def.columns.len()
        );
        for ((buffer, cell), column) in self.buffers.iter_mut().zip(cells).zip(self.def.columns) {
            assert!(
                column.nullable || *cell != Cell::Null,
                "column `{}.{}` is not nullable",
                self.def.name,
                column.name
            );
            match (buffer, *cell) {
                (Buffer::I64(v), Cell::I64(x)) => v.push(Some(x)),
                (Buffer::I64(v), Cell::Null) => v.push(None),
                (Buffer::F64(v), Cell::F64(x)) => v.push(Some(x)),
                (Buffer::F64(v), Cell::Null) => v.push(None),
                (Buffer::Str(v), Cell::Str(s)) => v.push(Some(s.to_string())),
                (Buffer::Str(v), Cell::Null) => v.push(None),
                (Buffer::Bool(v), Cell::Bool(x)) => v.push(Some(x)),
                (Buffer::Bool(v), Cell::Null) => v.push(None),
                (_, cell) => panic!(
                    "column `{}.{}` is {}, got {cell:?}",
                    self.def.name,
                    column.name,
                    column.ty.name()
                ),
            }
        }
        self.baseline.push(baseline as u32);
    }

    /// Moves all rows of `other` (same table) to the end of `self`.
    pub fn append(&mut self, other: &mut Rows) {
        assert!(std::ptr::eq(self.def, other.def) || self.def == other.def);
        for (a, b) in self.buffers.iter_mut().zip(other.buffers.iter_mut()) {
            match (a, b) {
                (Buffer::I64(a), Buffer::I64(b)) => a.append(b),
                (Buffer::F64(a), Buffer::F64(b)) => a.append(b),
                (Buffer::Str(a), Buffer::Str(b)) => a.append(b),
                (Buffer::Bool(a), Buffer::Bool(b)) => a.append(b),
                _ => unreachable!("same table, same column types"),
            }
        }
        self.baseline.append(&mut other.baseline);
    }

    /// The plan index of the baseline of every row.
    pub fn baselines(&self) -> &[u32] {
        &self.baseline
    }

    /// Heap bytes the buffered rows hold (lengths, not capacities; strings
    /// at their lengths): what a chunk of rows costs in memory, for the
    /// writer's buffer budget.
    pub fn heap_bytes(&self) -> usize {
        let cells: usize = self
            .buffers
            .iter()
            .map(|b| match b {
                Buffer::I64(v) => v.len() * std::mem::size_of::<Option<i64>>(),
                Buffer::F64(v) => v.len() * std::mem::size_of::<Option<f64>>(),
                Buffer::Bool(v) => v.len() * std::mem::size_of::<Option<bool>>(),
                Buffer::Str(v) => {
                    v.len() * std::mem::size_of::<Option<String>>()
                        + v.iter().flatten().map(String::len).sum::<usize>()
                }
            })
            .sum();
        cells + self.baseline.len() * std::mem::size_of::<u32>()
    }

    /// Removes every row.
    pub fn clear(&mut self) {
        for b in &mut self.buffers {
            match b {
                Buffer::I64(v) => v.clear(),
                Buffer::F64(v) => v.clear(),
                Buffer::Str(v) => v.clear(),
                Buffer::Bool(v) => v.clear(),
            }
        }
        self.baseline.clear();
    }

    /// The first non-finite float (column name, value), if any: a NaN or an
    /// infinity in results is a failed baseline.
    pub fn first_non_finite(&self) -> Option<(&'static str, f64)> {
        self.buffers
            .iter()
            .zip(self.def.columns)
            .find_map(|(b, c)| match b {
                Buffer::F64(v) => v
                    .iter()
                    .flatten()
                    .find(|x| !x.is_finite())
                    .map(|&x| (c.name, x)),
                _ => None,
            })
    }

    /// Reorders rows by baseline index (stable within a baseline).
    pub fn sort_by_baseline(&mut self) {
        if self.baseline.windows(2).all(|w| w[0] <= w[1]) {
            return;
        }
        let mut order: Vec<usize> = (0..self.len()).collect();
        order.sort_by_key(|&i| self.baseline[i]);
        fn gather<T: Clone>(v: &mut Vec<T>, order: &[usize]) {
            *v = order.iter().map(|&i| v[i].clone()).collect();
        }
        for b in &mut self.buffers {
            match b {
                Buffer::I64(v) => gather(v, &order),
                Buffer::F64(v) => gather(v, &order),
                Buffer::Str(v) => gather(v, &order),
                Buffer::Bool(v) => gather(v, &order),
            }
        }
        gather(&mut self.baseline, &order);
    }
}

/// The key columns every table carries, for a plan with `station_blocks`
/// station blocks: `baseline`, `baseline_key`, `configuration`, `speed_kt`,
/// `gj_scale`, `ei_flap_scale`, `ei_lag_scale`, then per block b (from 1)
/// `station{b}_gj_scale`, `station{b}_ei_flap_scale`, `station{b}_ei_lag_scale`.
pub fn key_fields(plan: &Plan) -> Vec<(String, ColumnType, &'static str, String)> {
    let mut f = vec![
        (
            "baseline".into(),
            I,
            "-",
            "baseline number, plan order from 0".into(),
        ),
        (
            "baseline_key".into(),
            S,
            "",
            "stable key from configuration, speed and design values".into(),
        ),
        ("configuration".into(), S, "", "configuration name".into()),
        ("speed_kt".into(), F, "kt", "forward speed".into()),
        (
            "gj_scale".into(),
            F,
            "-",
            "multiplier of GJ of every element".into(),
        ),
        (
            "ei_flap_scale".into(),
            F,
            "-",
            "multiplier of flap EI of every element".into(),
        ),
        (
            "ei_lag_scale".into(),
            F,
            "-",
            "multiplier of lag EI of every element".into(),
        ),
    ];
    for (b, elements) in plan.station_elements.iter().enumerate() {
        let list: Vec<String> = elements.iter().map(|e| e.to_string()).collect();
        let list = list.join(", ");
        for (what, label) in [("gj", "GJ"), ("ei_flap", "flap EI"), ("ei_lag", "lag EI")] {
            f.push((
                format!("station{}_{what}_scale", b + 1),
                F,
                "-",
                format!(
                    "station block {}: multiplier of {label} of elements {list} (on top of the uniform scale)",
                    b + 1
                ),
            ));
        }
    }
    f
}

/// The arrow schema of `def` for `plan`: key columns then the table's own,
/// units and descriptions in each field's metadata and, as JSON maps, in the
/// schema metadata (`units`, `descriptions`) where polars/pandas users find
/// them through pyarrow.
pub fn schema(def: &TableDef, plan: &Plan) -> Arc<Schema> {
    let mut fields = Vec::new();
    let mut units = serde_json::Map::new();
    let mut descriptions = serde_json::Map::new();
    let mut add = |name: &str, ty: ColumnType, nullable: bool, unit: &str, description: &str| {
        let meta = HashMap::from([
            ("unit".to_string(), unit.to_string()),
            ("description".to_string(), description.to_string()),
        ]);
        fields.push(Field::new(name, ty.arrow(), nullable).with_metadata(meta));
        units.insert(name.into(), unit.into());
        descriptions.insert(name.into(), description.into());
    };
    for (name, ty, unit, description) in key_fields(plan) {
        add(&name, ty, false, unit, &description);
    }
    for c in def.columns {
        add(c.name, c.ty, c.nullable, c.unit, c.description);
    }
    let station_elements = serde_json::to_string(&plan.station_elements).unwrap_or_default();
    let metadata = HashMap::from([
        ("rotorsweep.table".to_string(), def.name.to_string()),
        (
            "rotorsweep.one_row_per".to_string(),
            def.one_row_per.to_string(),
        ),
        (
            "rotorsweep.version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
        ("rotorsweep.station_elements".to_string(), station_elements),
        (
            "units".to_string(),
            serde_json::Value::Object(units).to_string(),
        ),
        (
            "descriptions".to_string(),
            serde_json::Value::Object(descriptions).to_string(),
        ),
    ]);
    Arc::new(Schema::new_with_metadata(fields, metadata))
}

/// The record batch of `rows`: key columns gathered from the plan, then the
/// table's own columns.
pub fn record_batch(
    rows: &Rows,
    plan: &Plan,
    schema: Arc<Schema>,
) -> Result<RecordBatch, arrow_schema::ArrowError> {
    let bs: Vec<&super::plan::Baseline> = rows
        .baseline
        .iter()
        .map(|&i| &plan.baselines[i as usize])
        .collect();
    let mut columns: Vec<ArrayRef> = vec![
        Arc::new(Int64Array::from_iter_values(
            bs.iter().map(|b| b.index as i64),
        )),
        Arc::new(StringArray::from_iter_values(
            bs.iter().map(|b| b.key.as_str()),
        )),
        Arc::new(StringArray::from_iter_values(
            bs.iter()
                .map(|b| plan.configuration_names[b.configuration].as_str()),
        )),
        Arc::new(Float64Array::from_iter_values(
            bs.iter().map(|b| b.speed_kt),
        )),
        Arc::new(Float64Array::from_iter_values(
            bs.iter().map(|b| b.gj_scale),
        )),
        Arc::new(Float64Array::from_iter_values(
            bs.iter().map(|b| b.ei_flap_scale),
        )),
        Arc::new(Float64Array::from_iter_values(
            bs.iter().map(|b| b.ei_lag_scale),
        )),
    ];
    for block in 0..plan.station_elements.len() {
        for k in 0..3 {
            columns.push(Arc::new(Float64Array::from_iter_values(
                bs.iter().map(|b| b.stations[block][k]),
            )));
        }
    }
    for b in &rows.buffers {
        columns.push(match b {
            Buffer::I64(v) => Arc::new(Int64Array::from(v.clone())),
            Buffer::F64(v) => Arc::new(Float64Array::from(v.clone())),
            Buffer::Str(v) => Arc::new(StringArray::from(v.clone())),
            Buffer::Bool(v) => Arc::new(BooleanArray::from(v.clone())),
        });
    }
    RecordBatch::try_new(schema, columns)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registry_names_are_distinct_and_columns_do_not_clash_with_keys() {
        let plan = Plan {
            baselines: vec![],
            configuration_names: vec![],
            station_elements: vec![vec![1, 2]],
        };
        let keys: Vec<String> = key_fields(&plan).into_iter().map(|k| k.0).collect();
        for (i, t) in REGISTRY.iter().enumerate() {
            assert!(REGISTRY[..i].iter().all(|o| o.name != t.name));
            for c in t.columns {
                assert!(!keys.iter().any(|k| k == c.name), "{}.{}", t.name, c.name);
            }
        }
        assert_eq!(REGISTRY.last().unwrap().name, "baselines");
    }

    #[test]
    #[should_panic(expected = "is float64")]
    fn a_cell_of_the_wrong_type_is_refused() {
        let mut r = Rows::new(&MODES);
        r.push(
            0,
            &[
                Cell::I64(1),
                Cell::Str("x"),
                Cell::F64(1.0),
                Cell::Str("flap"),
                Cell::F64(0.0),
                Cell::F64(0.0),
                Cell::F64(0.0),
            ],
        );
    }
}
