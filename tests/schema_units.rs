//! Units in the dataset's schema, checked against sources they are not taken
//! from (issue 25: the dataset code had no test that catches wrong units):
//! - docs/interface.md, the contract users read: every column's unit there
//!   equals the unit in the Parquet field metadata and in the schema's `units`
//!   map, for every table of the registry and the key columns;
//! - identities of the names: `_rad_s` is rad/s, `_deg` deg, `_kt` kt, a
//!   `t_…_s` timing s; a derivative `d_x` per N·m² has the unit of its
//!   relative form `d_x_rel` divided by N·m²;
//! - the files: a real run's Parquet schema carries the registry's units.
mod sweep_dataset;
use rotorsweep::sweep::table::{self, REGISTRY};
use rotorsweep::sweep::{Plan, Spec};
use std::collections::HashMap;
use sweep_dataset::*;

/// Cells of a markdown table row, `\|` kept inside a cell.
fn cells(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cell = String::new();
    let mut chars = line.trim().trim_start_matches('|').chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' if chars.peek() == Some(&'|') => {
                cell.push('|');
                chars.next();
            }
            '|' => {
                out.push(cell.trim().to_string());
                cell.clear();
            }
            _ => cell.push(c),
        }
    }
    out
}

/// Table name → column → unit, as docs/interface.md's "Tables" section writes them.
fn documented_units() -> HashMap<String, HashMap<String, String>> {
    let doc = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/interface.md"),
    )
    .unwrap();
    let mut out: HashMap<String, HashMap<String, String>> = HashMap::new();
    let mut table: Option<String> = None;
    for line in doc.lines() {
        if let Some(name) = line.strip_prefix("### ") {
            table = Some(name.trim().to_lowercase());
            continue;
        }
        let Some(t) = &table else { continue };
        if !line.starts_with("| `") {
            continue;
        }
        let c = cells(line);
        // column tables: column | type | unit | … (other tables have fewer cells)
        if c.len() < 4 {
            continue;
        }
        let column = c[0].trim_matches('`').to_string();
        // column | type | unit | …
        out.entry(t.clone())
            .or_default()
            .insert(column, c[2].clone());
    }
    out
}

fn spec() -> Spec {
    Spec::parse(
        "t.toml",
        "name = \"t\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [0]\n[[design.station]]\nelements = [2]\n",
        None,
    )
    .unwrap()
}

#[test]
fn every_unit_in_the_schema_is_the_documented_one() {
    let docs = documented_units();
    let plan = Plan::new(&spec());
    let keys = &docs["key columns"];
    let mut wrong = Vec::new();
    for def in REGISTRY {
        let schema = table::schema(def, &plan);
        let map: serde_json::Value = serde_json::from_str(&schema.metadata()["units"]).unwrap();
        let documented = docs
            .get(def.name)
            .unwrap_or_else(|| panic!("no `### {}` table in docs/interface.md", def.name));
        for field in schema.fields() {
            let unit = &field.metadata()["unit"];
            assert_eq!(
                map[field.name()].as_str(),
                Some(unit.as_str()),
                "{}",
                field.name()
            );
            // station columns are documented once, as a pattern
            let name = field.name().replace("station1_", "station{b}_");
            let doc = documented
                .get(&name)
                .or_else(|| keys.get(&name))
                .or_else(|| {
                    keys.iter()
                        .find(|(k, _)| k.contains("station{b}_") && k.contains(&name))
                        .map(|(_, u)| u)
                });
            match doc {
                Some(d) if d == unit => {}
                Some(d) => wrong.push(format!(
                    "{}.{}: schema `{unit}`, docs `{d}`",
                    def.name,
                    field.name()
                )),
                None => wrong.push(format!("{}.{}: not documented", def.name, field.name())),
            }
        }
    }
    assert!(wrong.is_empty(), "{wrong:#?}");
}

#[test]
fn units_follow_the_names_and_the_derivatives() {
    let plan = Plan::new(&spec());
    for def in REGISTRY {
        let units: HashMap<String, String> = table::schema(def, &plan)
            .fields()
            .iter()
            .map(|f| (f.name().clone(), f.metadata()["unit"].clone()))
            .collect();
        for (name, unit) in &units {
            let by_suffix = [
                ("_rad_s", "rad/s"),
                ("_deg", "deg"),
                ("_kt", "kt"),
                ("_kw", "kW"),
                ("_scale", "-"),
            ]
            .iter()
            .find(|(s, _)| name.ends_with(s) && !name.starts_with("d_"));
            if let Some((_, expect)) = by_suffix {
                assert_eq!(unit, expect, "{}.{name}", def.name);
            }
            if name.starts_with("t_") && name.ends_with("_s") {
                assert_eq!(unit, "s", "{}.{name}", def.name);
            }
            if let Some(base) = name.strip_prefix("d_")
                && !name.ends_with("_rel")
            {
                let rel = &units[&format!("d_{base}_rel")];
                let expect = if rel == "-" {
                    "1/(N·m²)".to_string()
                } else {
                    format!("{rel}/(N·m²)")
                };
                assert_eq!(unit, &expect, "{}.{name} against d_{base}_rel", def.name);
            }
        }
    }
}

#[test]
fn the_files_carry_the_registry_s_units() {
    let dir = temp_dir("schema-units");
    std::fs::write(dir.join("s.toml"), spec_text("t", 1, 2, 1)).unwrap();
    let o = run(&dir, &["run", "s.toml", "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let spec = Spec::load(&dir.join("s.toml")).unwrap();
    let plan = Plan::new(&spec);
    for def in [&table::BASELINES, &table::MODES] {
        let file = std::fs::File::open(&parts(&dir.join("out/t").join(def.name))[0]).unwrap();
        let builder =
            parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
        let written = builder.schema().clone();
        let registry = table::schema(def, &plan);
        for (w, r) in written.fields().iter().zip(registry.fields()) {
            assert_eq!(w.name(), r.name());
            assert_eq!(w.metadata()["unit"], r.metadata()["unit"], "{}", w.name());
        }
        assert_eq!(written.metadata()["units"], registry.metadata()["units"]);
    }
}
