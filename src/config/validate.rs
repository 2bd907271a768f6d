//! Checks a deserialized configuration for values that parse but make no
//! physical sense (non-positive stiffness or mass, stations out of order,
//! zero elements, NaN, …). Each problem is reported with its key path.

use super::schema::*;

/// A validation problem: the dotted key path and the reason.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub key: String,
    pub reason: String,
}

struct Checker {
    problems: Vec<Problem>,
}

impl Checker {
    fn fail(&mut self, key: impl Into<String>, reason: impl Into<String>) {
        self.problems.push(Problem {
            key: key.into(),
            reason: reason.into(),
        });
    }

    fn finite(&mut self, key: &str, v: f64) -> bool {
        if v.is_finite() {
            true
        } else {
            self.fail(key, format!("must be a finite number, got {v}"));
            false
        }
    }

    fn positive(&mut self, key: &str, v: f64) {
        if self.finite(key, v) && v <= 0.0 {
            self.fail(key, format!("must be positive, got {v}"));
        }
    }

    fn non_negative(&mut self, key: &str, v: f64) {
        if self.finite(key, v) && v < 0.0 {
            self.fail(key, format!("must not be negative, got {v}"));
        }
    }

    fn within(&mut self, key: &str, v: f64, lo: f64, hi: f64) {
        if self.finite(key, v) && !(lo..=hi).contains(&v) {
            self.fail(key, format!("must lie in [{lo}, {hi}], got {v}"));
        }
    }

    fn all_finite(&mut self, key: &str, v: &[f64]) {
        for (i, x) in v.iter().enumerate() {
            self.finite(&format!("{key}[{i}]"), *x);
        }
    }

    fn increasing(&mut self, key: &str, v: &[f64]) {
        for i in 1..v.len() {
            if v[i].is_finite() && v[i - 1].is_finite() && v[i] <= v[i - 1] {
                self.fail(
                    format!("{key}[{i}]"),
                    format!(
                        "values must be strictly increasing: {} follows {}",
                        v[i],
                        v[i - 1]
                    ),
                );
            }
        }
    }

    fn table(&mut self, key_x: &str, x: &[f64], columns: &[(&str, &[f64])]) {
        if x.len() < 2 {
            self.fail(key_x, "a table needs at least two points");
        }
        self.all_finite(key_x, x);
        self.increasing(key_x, x);
        for (key, col) in columns {
            if col.len() != x.len() {
                self.fail(
                    *key,
                    format!("has {} values but `{key_x}` has {}", col.len(), x.len()),
                );
            }
            self.all_finite(key, col);
        }
    }
}

/// Every problem found in `c`; empty when the configuration is usable.
pub fn problems(c: &Configuration) -> Vec<Problem> {
    let mut k = Checker {
        problems: Vec::new(),
    };
    if c.name.trim().is_empty() {
        k.fail("name", "must not be empty");
    }
    let r = &c.rotor;
    if r.blades < 2 {
        k.fail(
            "rotor.blades",
            format!("needs at least 2 blades, got {}", r.blades),
        );
    }
    k.positive("rotor.radius_m", r.radius_m);
    k.positive("rotor.omega_rad_s", r.omega_rad_s);
    k.within("rotor.precone_deg", r.precone_deg, -10.0, 10.0);
    k.within("rotor.shaft_tilt_deg", r.shaft_tilt_deg, -20.0, 20.0);
    k.all_finite("rotor.hub_position_m", &r.hub_position_m);
    k.within(
        "rotor.reference_collective_deg",
        r.reference_collective_deg,
        -30.0,
        30.0,
    );

    let root = &c.root;
    k.within("root.offset", root.offset, 0.0, 0.5);
    k.non_negative("root.flap_spring_nm_rad", root.flap_spring_nm_rad);
    k.non_negative("root.lag_spring_nm_rad", root.lag_spring_nm_rad);
    k.non_negative("root.lag_damper_nms_rad", root.lag_damper_nms_rad);
    if let Some(kp) = root.pitch_link_stiffness_nm_rad {
        k.positive("root.pitch_link_stiffness_nm_rad", kp);
    }

    let b = &c.blade;
    match (&b.element_boundaries, b.elements) {
        (Some(bounds), _) => {
            if bounds.len() < 2 {
                k.fail(
                    "blade.element_boundaries",
                    "needs at least two boundaries (one element)",
                );
            }
            k.all_finite("blade.element_boundaries", bounds);
            k.increasing("blade.element_boundaries", bounds);
            if let (Some(first), Some(last)) = (bounds.first(), bounds.last()) {
                if (first - root.offset).abs() > 1e-9 {
                    k.fail(
                        "blade.element_boundaries[0]",
                        format!("must equal root.offset = {}, got {first}", root.offset),
                    );
                }
                if (last - 1.0).abs() > 1e-9 {
                    k.fail(
                        format!("blade.element_boundaries[{}]", bounds.len() - 1),
                        format!("must be 1 (the tip), got {last}"),
                    );
                }
            }
        }
        (None, Some(0)) => k.fail("blade.elements", "must be at least 1, got 0"),
        (None, Some(n)) if n > 200 => k.fail("blade.elements", format!("at most 200, got {n}")),
        (None, Some(_)) => {}
        (None, None) => k.fail(
            "blade.elements",
            "missing: give `elements` or `element_boundaries`",
        ),
    }
    if b.airfoil.trim().is_empty() {
        k.fail("blade.airfoil", "must name a shipped airfoil or a C81 file");
    }
    k.within("blade.aero_root_cutout", b.aero_root_cutout, 0.0, 0.9);
    k.within("blade.tip_loss", b.tip_loss, 0.8, 1.0);
    k.within(
        "blade.aero_center_offset_chord",
        b.aero_center_offset_chord,
        -0.5,
        0.5,
    );
    let zs = b.structural_damping_ratio;
    if k.finite("blade.structural_damping_ratio", zs) && !(0.0..1.0).contains(&zs) {
        k.fail(
            "blade.structural_damping_ratio",
            format!("must lie in [0, 1) (a fraction of critical damping), got {zs}"),
        );
    }
    if b.station.len() < 2 {
        k.fail(
            "blade.station",
            "needs at least two stations (root and tip)",
        );
    }
    for (i, s) in b.station.iter().enumerate() {
        let p = |f: &str| format!("blade.station[{i}].{f}");
        k.within(&p("r"), s.r, 0.0, 1.0);
        k.positive(&p("mass_kg_m"), s.mass_kg_m);
        k.positive(&p("gj_nm2"), s.gj_nm2);
        k.positive(&p("ei_flap_nm2"), s.ei_flap_nm2);
        k.positive(&p("ei_lag_nm2"), s.ei_lag_nm2);
        k.non_negative(&p("k_m1_m"), s.k_m1_m);
        k.positive(&p("k_m2_m"), s.k_m2_m);
        k.finite(&p("cg_offset_m"), s.cg_offset_m);
        if s.k_m2_m.is_finite() && s.cg_offset_m.is_finite() && s.cg_offset_m.abs() > s.k_m2_m {
            k.fail(
                p("cg_offset_m"),
                format!(
                    "|e_g| = {} exceeds the chord-wise radius of gyration k_m2 = {} about the same axis (impossible mass distribution)",
                    s.cg_offset_m.abs(),
                    s.k_m2_m
                ),
            );
        }
        k.within(&p("twist_deg"), s.twist_deg, -45.0, 45.0);
        k.positive(&p("chord_m"), s.chord_m);
        if i > 0 && s.r.is_finite() && b.station[i - 1].r.is_finite() && s.r <= b.station[i - 1].r {
            k.fail(
                p("r"),
                format!(
                    "stations out of order: r = {} does not exceed the previous station's r = {}",
                    s.r,
                    b.station[i - 1].r
                ),
            );
        }
    }
    if let (Some(first), Some(last)) = (b.station.first(), b.station.last()) {
        if first.r > root.offset + 1e-9 {
            k.fail(
                "blade.station[0].r",
                format!(
                    "stations must start at or inboard of root.offset = {}, got {}",
                    root.offset, first.r
                ),
            );
        }
        if last.r < 1.0 - 1e-9 {
            k.fail(
                format!("blade.station[{}].r", b.station.len() - 1),
                format!("stations must reach the tip (r = 1), got {}", last.r),
            );
        }
    }

    let f = &c.fuselage;
    k.positive("fuselage.mass_kg", f.mass_kg);
    k.positive("fuselage.ixx_kgm2", f.ixx_kgm2);
    k.positive("fuselage.iyy_kgm2", f.iyy_kgm2);
    k.positive("fuselage.izz_kgm2", f.izz_kgm2);
    k.finite("fuselage.ixz_kgm2", f.ixz_kgm2);
    if f.ixz_kgm2.is_finite() && f.ixz_kgm2 * f.ixz_kgm2 >= f.ixx_kgm2 * f.izz_kgm2 {
        k.fail(
            "fuselage.ixz_kgm2",
            "inertia tensor is not positive definite (Ixz² ≥ Ixx·Izz)",
        );
    }
    let a = &f.aero;
    k.table(
        "fuselage.aero.alpha_deg",
        &a.alpha_deg,
        &[
            ("fuselage.aero.drag_m2", &a.drag_m2),
            ("fuselage.aero.lift_m2", &a.lift_m2),
            ("fuselage.aero.pitch_moment_m3", &a.pitch_moment_m3),
        ],
    );
    k.table(
        "fuselage.aero.beta_deg",
        &a.beta_deg,
        &[
            ("fuselage.aero.side_force_m2", &a.side_force_m2),
            ("fuselage.aero.roll_moment_m3", &a.roll_moment_m3),
            ("fuselage.aero.yaw_moment_m3", &a.yaw_moment_m3),
        ],
    );
    for (name, s) in [
        ("horizontal_tail", &c.horizontal_tail),
        ("vertical_fin", &c.vertical_fin),
    ] {
        k.non_negative(&format!("{name}.area_m2"), s.area_m2);
        k.all_finite(&format!("{name}.position_m"), &s.position_m);
        k.within(
            &format!("{name}.incidence_deg"),
            s.incidence_deg,
            -45.0,
            45.0,
        );
        k.non_negative(&format!("{name}.cd0"), s.cd0);
        k.table(
            &format!("{name}.alpha_deg"),
            &s.alpha_deg,
            &[(&format!("{name}.cl"), &s.cl)],
        );
    }
    let t = &c.tail_rotor;
    if t.blades < 2 {
        k.fail(
            "tail_rotor.blades",
            format!("needs at least 2 blades, got {}", t.blades),
        );
    }
    k.positive("tail_rotor.radius_m", t.radius_m);
    k.positive("tail_rotor.chord_m", t.chord_m);
    k.positive("tail_rotor.omega_rad_s", t.omega_rad_s);
    k.all_finite("tail_rotor.position_m", &t.position_m);
    k.within("tail_rotor.cant_deg", t.cant_deg, -60.0, 60.0);
    k.positive("tail_rotor.lift_slope_per_rad", t.lift_slope_per_rad);
    k.non_negative("tail_rotor.cd0", t.cd0);
    k.within("tail_rotor.twist_deg", t.twist_deg, -45.0, 45.0);
    k.within("tail_rotor.tip_loss", t.tip_loss, 0.8, 1.0);

    let fl = &c.flight;
    k.within("flight.speed_kt", fl.speed_kt, 0.0, 250.0);
    k.within(
        "flight.density_altitude_m",
        fl.density_altitude_m,
        -500.0,
        11000.0,
    );
    k.within("flight.climb_rate_m_s", fl.climb_rate_m_s, -30.0, 30.0);
    k.positive("flight.gravity_m_s2", fl.gravity_m_s2);

    const STATES: [&str; 9] = ["u", "v", "w", "p", "q", "r", "phi", "theta", "psi"];
    const CONTROLS: [&str; 4] = ["theta0", "theta1c", "theta1s", "theta0_tr"];
    for (i, g) in c.feedback.iter().enumerate() {
        if !STATES.contains(&g.state.as_str()) {
            k.fail(
                format!("feedback[{i}].state"),
                format!("unknown state `{}`; one of {}", g.state, STATES.join(" ")),
            );
        }
        if !CONTROLS.contains(&g.control.as_str()) {
            k.fail(
                format!("feedback[{i}].control"),
                format!(
                    "unknown control `{}`; one of {}",
                    g.control,
                    CONTROLS.join(" ")
                ),
            );
        }
        k.finite(&format!("feedback[{i}].gain"), g.gain);
    }

    let d = &c.design;
    k.positive("design.gj_scale", d.gj_scale);
    k.positive("design.ei_flap_scale", d.ei_flap_scale);
    k.positive("design.ei_lag_scale", d.ei_lag_scale);
    let n_elements = element_count(c);
    for (i, s) in d.station.iter().enumerate() {
        let p = |f: &str| format!("design.station[{i}].{f}");
        if s.elements.is_empty() {
            k.fail(p("elements"), "must list at least one element");
        }
        for (j, &e) in s.elements.iter().enumerate() {
            if e == 0 || e > n_elements {
                k.fail(
                    format!("design.station[{i}].elements[{j}]"),
                    format!("element {e} is outside the blade (elements are 1…{n_elements}, 1 at the root)"),
                );
            }
        }
        k.positive(&p("gj_scale"), s.gj_scale);
        k.positive(&p("ei_flap_scale"), s.ei_flap_scale);
        k.positive(&p("ei_lag_scale"), s.ei_lag_scale);
    }
    k.problems
}

/// Number of finite elements the blade is divided into.
pub fn element_count(c: &Configuration) -> usize {
    match (&c.blade.element_boundaries, c.blade.elements) {
        (Some(b), _) => b.len().saturating_sub(1),
        (None, Some(n)) => n,
        (None, None) => 0,
    }
}
