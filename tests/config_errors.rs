//! Bad configuration input is an error naming the file, the key, its line and
//! column and the reason — one test per kind of mistake.

use rotorsweep::config::{self, ConfigError, Override};
use std::path::PathBuf;

/// Writes `text` to a fresh temporary file and returns its path.
fn temp_config(tag: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rotorsweep-config-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("heli.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn bo105() -> String {
    config::shipped_text("bo105").unwrap().to_string()
}

/// Loads `text` from a file and returns the error message and key.
fn error_of(tag: &str, text: &str) -> (String, Option<String>) {
    let path = temp_config(tag, text);
    let err = config::load(path.to_str().unwrap(), &[]).expect_err("must be rejected");
    let key = err.key().map(str::to_string);
    (err.to_string(), key)
}

/// Line (1-based) of the first line of `text` containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn unknown_key_is_named_with_a_suggestion() {
    let text = bo105().replace("precone_deg = 2.5", "precone_dge = 2.5");
    let (msg, _) = error_of("unknown", &text);
    let line = line_of(&text, "precone_dge");
    assert!(msg.contains("heli.toml"), "{msg}");
    assert!(msg.contains(&format!(":{line}:")), "{msg}");
    assert!(msg.contains("unknown key `precone_dge`"), "{msg}");
    assert!(msg.contains("did you mean `precone_deg`?"), "{msg}");
}

#[test]
fn negative_stiffness_is_rejected_at_its_line() {
    let text = bo105().replacen("gj_nm2 = 4572.0", "gj_nm2 = -4572.0", 1);
    let (msg, key) = error_of("negative", &text);
    assert_eq!(key.as_deref(), Some("blade.station[0].gj_nm2"));
    let line = line_of(&text, "gj_nm2 = -4572.0");
    assert!(msg.contains(&format!("heli.toml:{line}:")), "{msg}");
    assert!(msg.contains("must be positive"), "{msg}");
}

#[test]
fn zero_mass_is_rejected() {
    let text = bo105().replace("mass_kg = 2100.0", "mass_kg = 0.0");
    let (msg, key) = error_of("zero-mass", &text);
    assert_eq!(key.as_deref(), Some("fuselage.mass_kg"));
    assert!(
        msg.contains(&format!(":{}:", line_of(&text, "mass_kg = 0.0"))),
        "{msg}"
    );
    assert!(msg.contains("must be positive, got 0"), "{msg}");
}

#[test]
fn stations_out_of_order_are_rejected() {
    let text = bo105().replacen("r = 1.0", "r = 0.05", 1);
    let (msg, key) = error_of("order", &text);
    assert_eq!(key.as_deref(), Some("blade.station[1].r"));
    assert!(msg.contains("out of order"), "{msg}");
    assert!(
        msg.contains(&format!(":{}:", line_of(&text, "r = 0.05"))),
        "{msg}"
    );
}

#[test]
fn zero_elements_are_rejected() {
    let text = bo105().replace("elements = 10", "elements = 0");
    let (msg, key) = error_of("zero-elements", &text);
    assert_eq!(key.as_deref(), Some("blade.elements"));
    assert!(msg.contains("must be at least 1"), "{msg}");
    assert!(
        msg.contains(&format!(":{}:", line_of(&text, "elements = 0"))),
        "{msg}"
    );
}

#[test]
fn nan_is_rejected() {
    let text = bo105().replacen("ei_lag_nm2 = 58200.0", "ei_lag_nm2 = nan", 1);
    let (msg, key) = error_of("nan", &text);
    assert_eq!(key.as_deref(), Some("blade.station[0].ei_lag_nm2"));
    assert!(msg.contains("finite"), "{msg}");
    assert!(
        msg.contains(&format!(":{}:", line_of(&text, "= nan"))),
        "{msg}"
    );
}

#[test]
fn wrong_type_is_named() {
    let text = bo105().replace("blades = 4", "blades = \"four\"");
    let (msg, _) = error_of("type", &text);
    assert!(
        msg.contains(&format!(":{}:", line_of(&text, "\"four\""))),
        "{msg}"
    );
}

#[test]
fn bad_override_names_the_set_key() {
    let o = Override::parse("design.gj_scale=-1").unwrap();
    let err = config::load("bo105", &[o]).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("design.gj_scale") && msg.contains("--set"),
        "{msg}"
    );
    let o = Override::parse("rotor.blade=3").unwrap();
    let msg = config::load("bo105", &[o]).unwrap_err().to_string();
    assert!(msg.contains("did you mean `blades`?"), "{msg}");
}

#[test]
fn unknown_configuration_lists_the_shipped_ones() {
    let err = config::load("bo106", &[]).unwrap_err();
    assert!(matches!(err, ConfigError::Unknown { .. }));
    assert!(err.to_string().contains("bo105, uh60"), "{err}");
}
