//! State-space JSON reader errors, boundary files (shipped and user), Level/D geometry against
//! hand-computed distances, and the end-to-end `evaluate_state_space_file` rows.

use std::path::PathBuf;

use rotorsweep::hq::*;

fn tmp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hq_io_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Integrator + lag (T = 0.1) + 1st-order Padé (τ = 0.1): A, B, C, D in companion form.
const GOOD: &str = r#"{"a": [[0, 1, 0], [0, 0, 1], [0, -200, -30]],
 "b": [[0], [0], [1]], "c": [[200, -10, 0]], "d": [[0]],
 "input": 0, "output": 0, "response": "rate"}"#;

fn err_of(text: &str) -> String {
    parse_state_space_json(text, "model.json")
        .unwrap_err()
        .to_string()
}

#[test]
fn json_reader_errors_name_file_key_reason() {
    assert!(parse_state_space_json(GOOD, "model.json").is_ok());
    let e = err_of(&GOOD.replace("[0, 0, 1], [0, -200, -30]", "[0, 0], [0, -200, -30]"));
    assert!(
        e.contains("model.json") && e.contains("a[1]") && e.contains("shape mismatch"),
        "{e}"
    );
    let e = err_of(&GOOD.replace(r#""b": [[0], [0], [1]]"#, r#""b": [[0], [1]]"#));
    assert!(e.contains("`b`") && e.contains("must be 3xm"), "{e}");
    let e = err_of(&GOOD.replace("[[200, -10, 0]]", r#"[[200, "NaN", 0]]"#));
    assert!(e.contains("c[0][1]") && e.contains("finite"), "{e}");
    let e = err_of(&GOOD.replace("[[200, -10, 0]]", "[[200, null, 0]]"));
    assert!(e.contains("c[0][1]"), "{e}");
    let e = err_of(&GOOD.replace(r#""input": 0"#, r#""input": 3"#));
    assert!(e.contains("`input`") && e.contains("out of range"), "{e}");
    let e = err_of(&GOOD.replace(r#""output": 0"#, r#""output": -1"#));
    assert!(
        e.contains("`output`") && e.contains("non-negative integer"),
        "{e}"
    );
    let e = err_of(&GOOD.replace(r#""rate""#, r#""acah""#));
    assert!(e.contains("`response`") && e.contains("rate"), "{e}");
    let e = err_of(&GOOD.replace(r#""d": [[0]]"#, r#""d": [[0]], "e": 1"#));
    assert!(e.contains("`e`") && e.contains("unknown key"), "{e}");
    let e = err_of(&GOOD.replace(r#""d": [[0]],"#, ""));
    assert!(e.contains("`d`") && e.contains("missing"), "{e}");
    let e = err_of("{not json");
    assert!(
        e.contains("model.json") && e.contains("invalid JSON"),
        "{e}"
    );
    let e = read_state_space_file(std::path::Path::new("/nonexistent/x.json"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nonexistent/x.json"), "{e}");
}

#[test]
fn shipped_boundaries_have_provenance() {
    let sets = BoundarySet::shipped().unwrap();
    assert_eq!(sets.len(), 2);
    for s in &sets {
        assert!(
            !s.verified,
            "shipped sets are recollection anchors, not digitised"
        );
        assert!(s.provenance.contains("UNVERIFIED"));
        assert_eq!(s.distance_scaling.tau_p, 10.0);
        for b in &s.boundaries {
            assert!(!b.provenance.is_empty());
            assert!(b.points.iter().all(|p| !p.source.is_empty()));
        }
    }
    // Every hover (axis, mte) has a Level 1 and a Level 2 boundary.
    let hover = &sets[0];
    for axis in [Axis::Pitch, Axis::Roll] {
        let names = hover.mte_names(axis, "hover_low_speed");
        assert_eq!(
            names,
            vec![
                "all_other_divided_attention",
                "all_other_uce1_attended",
                "target_acquisition"
            ]
        );
        for n in names {
            let (_, l2) = hover.find(axis, "hover_low_speed", &n).unwrap();
            assert!(l2.is_some());
        }
    }
}

const USER: &str = r#"
name = "user"
provenance = "test square corner"
verified = true
[distance_scaling]
omega = 1.0
tau_p = 10.0
[[boundary]]
axis = "pitch"
regime = "hover_low_speed"
mte = "tat"
level = 1
provenance = "test"
points = [ { omega = 2.0, tau_p = 0.0, source = "t" }, { omega = 2.0, tau_p = 0.1, source = "t" }, { omega = 3.0, tau_p = 0.2, source = "t" } ]
[[boundary]]
axis = "pitch"
regime = "hover_low_speed"
mte = "tat"
level = 2
provenance = "test"
points = [ { omega = 1.0, tau_p = 0.3, source = "t" } ]
"#;

/// Hand-computed geometry (scaled coordinates X = ω, Y = 10τp): vertical segment, ray down,
/// sloped segment, vertex, horizontal ray; Levels.
#[test]
fn user_boundary_geometry_and_levels() {
    let set = BoundarySet::from_path(&tmp("user.toml", USER)).unwrap();
    let (l1, l2) = set.find(Axis::Pitch, "hover_low_speed", "tat").unwrap();
    let sc = set.distance_scaling;
    // Left of the vertical segment: D = −(2 − 1.5) = −0.5, closest (2, 0.05).
    let d = l1.distance(1.5, 0.05, sc);
    assert!((d.distance + 0.5).abs() < 1e-14 && d.closest == (2.0, 0.05));
    assert_eq!(d.feature, ClosestFeature::Segment { index: 0 });
    // Negative τp right of the ray down: inside, D = +0.5.
    let d = l1.distance(2.5, -0.1, sc);
    assert!((d.distance - 0.5).abs() < 1e-14);
    assert_eq!(d.feature, ClosestFeature::RayDown);
    // Sloped segment (2,1)-(3,2) in scaled coords; point (3, 1) → distance √2/2, inside.
    let d = l1.distance(3.0, 0.1, sc);
    assert!((d.distance - 0.5f64.sqrt()).abs() < 1e-14, "{d:?}");
    assert_eq!(d.feature, ClosestFeature::Segment { index: 1 });
    // Above-left of the last vertex: point (3, 3) scaled → vertex (3, 2), D = −1.
    let d = l1.distance(3.0, 0.3, sc);
    assert!((d.distance + 1.0).abs() < 1e-14);
    // Above the horizontal ray: (5, 0.25) → −0.5.
    let d = l1.distance(5.0, 0.25, sc);
    assert!((d.distance + 0.5).abs() < 1e-14);
    assert_eq!(d.feature, ClosestFeature::RayRight);
    assert_eq!(assess_level(3.0, 0.1, l1, l2, sc).level, Some(1));
    assert_eq!(assess_level(1.5, 0.1, l1, l2, sc).level, Some(2));
    assert_eq!(assess_level(0.5, 0.1, l1, l2, sc).level, Some(3));
    assert_eq!(assess_level(5.0, 0.35, l1, l2, sc).level, Some(3));
}

#[test]
fn boundary_file_errors() {
    let bad = USER.replace("{ omega = 3.0, tau_p = 0.2", "{ omega = 1.0, tau_p = 0.2");
    let e = BoundarySet::from_toml(&bad, "b.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("b.toml") && e.contains("points[2]") && e.contains("non-decreasing"),
        "{e}"
    );
    let e = BoundarySet::from_toml(
        &USER.replace("verified = true", "verified = true\ncolour = 1"),
        "b.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("b.toml") && e.contains("colour"), "{e}");
}

#[test]
fn evaluate_file_rows() {
    let p = tmp("good.json", GOOD);
    let rows =
        evaluate_state_space_file(&p, Axis::Pitch, None, &EvaluationOptions::default()).unwrap();
    assert_eq!(rows.len(), 3);
    for r in &rows {
        assert_eq!(r.axis, "pitch");
        assert!(r.omega_bw_rad_s.unwrap() > 0.0 && r.tau_p_s.is_some() && r.level.is_some());
        assert!(r.status.contains("boundaries_unverified"));
    }
    let one = evaluate_state_space_file(
        &p,
        Axis::Roll,
        Some("target_acquisition"),
        &EvaluationOptions::default(),
    )
    .unwrap();
    assert_eq!(one.len(), 1);
    let json = serde_json::to_string(&HqRows { rows: one }).unwrap();
    assert!(json.starts_with("{\"rows\":[{\"axis\":\"roll\""), "{json}");
    let e = evaluate_state_space_file(&p, Axis::Roll, Some("nope"), &EvaluationOptions::default())
        .unwrap_err();
    assert!(e.to_string().contains("target_acquisition"), "{e}");
    // User boundary file by path.
    let opts = EvaluationOptions {
        boundary_file: Some(tmp("u.toml", USER)),
        ..Default::default()
    };
    let rows = evaluate_state_space_file(&p, Axis::Pitch, Some("tat"), &opts).unwrap();
    assert_eq!(rows[0].status, "ok");
}
