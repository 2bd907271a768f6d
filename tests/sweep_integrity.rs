//! A dataset that checks itself (issue 25), through the real binary: every
//! single deletion, truncation, duplication or corruption of a part, in every
//! table, is found by `rotorsweep verify` (exit 1, naming the file) and
//! `--resume` ends with the dataset of a clean run (re-running exactly the
//! damaged chunk's baselines) or refuses with exit 2 naming the file; a killed
//! `--overwrite`, a lost or corrupt manifest, a changed spec and damage in
//! another shard's chunk are handled as docs/interface.md says. The reference
//! is always a clean run of the same spec, never numbers copied from one.
mod sweep_dataset;
use std::path::{Path, PathBuf};
use std::process::Output;
use sweep_dataset::*;

fn out_text(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The exit code of `rotorsweep verify root`.
fn verify_code(dir: &Path, root: &Path) -> Option<i32> {
    run(dir, &["verify", root.to_str().unwrap()]).status.code()
}

/// 2 configurations × 3 speeds × 2 GJ × 2 station GJ = 24 baselines (modes only).
fn modes_spec() -> String {
    spec_text("t", 3, 2, 1)
}

/// 2 × 5 × 5 × 2 × 2 = 200 baselines: at least 7 chunks (a worker hands the
/// writer at most 32 baselines at a time).
fn many_chunks_spec() -> String {
    spec_text("t", 5, 5, 2)
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), &target).unwrap();
        }
    }
}

/// The content of every table of a dataset (timings aside), for equality.
fn content(root: &Path, tables: &[&str]) -> Vec<Vec<Vec<String>>> {
    tables
        .iter()
        .map(|t| read_table(root, t).content())
        .collect()
}

/// Baselines of the chunk a part belongs to, from its record.
fn chunk_size(root: &Path, part: &Path) -> usize {
    let stem = part.file_stem().unwrap().to_string_lossy();
    let record: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root.join("_records").join(format!("{stem}.json"))).unwrap(),
    )
    .unwrap();
    record["baselines"].as_array().unwrap().len()
}

#[derive(Debug, Clone, Copy)]
enum Damage {
    Delete,
    Truncate,
    Duplicate,
    Corrupt,
}

/// Damages `part`; returns the file a message must name.
fn damage(part: &Path, how: Damage) -> PathBuf {
    match how {
        Damage::Delete => std::fs::remove_file(part).unwrap(),
        Damage::Truncate => {
            let len = std::fs::metadata(part).unwrap().len();
            let f = std::fs::OpenOptions::new().write(true).open(part).unwrap();
            f.set_len(len / 2).unwrap();
        }
        Damage::Duplicate => {
            let copy = part.with_file_name(format!(
                "{}-copy.parquet",
                part.file_stem().unwrap().to_string_lossy()
            ));
            std::fs::copy(part, &copy).unwrap();
            return copy;
        }
        Damage::Corrupt => {
            // 200 bytes of the first data page zeroed, the footer intact
            let mut bytes = std::fs::read(part).unwrap();
            let n = bytes.len();
            assert!(n > 400, "{n} bytes");
            bytes[8..208].iter_mut().for_each(|b| *b = 0);
            std::fs::write(part, bytes).unwrap();
        }
    }
    part.to_path_buf()
}

fn file_name(p: &Path) -> String {
    p.file_name().unwrap().to_string_lossy().into_owned()
}

/// Every kind of damage to a part of `table` of a copy of `clean`, then
/// `verify` and `--resume` (`resume_args` after the spec).
fn damage_and_resume(dir: &Path, clean: &Path, tables: &[&str], table: &str, resume_args: &[&str]) {
    let reference = content(clean, tables);
    for how in [
        Damage::Delete,
        Damage::Truncate,
        Damage::Duplicate,
        Damage::Corrupt,
    ] {
        let tag = format!("{table}-{how:?}");
        let out = dir.join(&tag);
        let root = out.join("t");
        copy_dir(clean, &root);
        let victim = parts(&root.join(table)).remove(1);
        let chunk = chunk_size(&root, &victim);
        let named = damage(&victim, how);
        let v = run(dir, &["verify", root.to_str().unwrap()]);
        assert_eq!(v.status.code(), Some(1), "{tag}: {}", out_text(&v));
        assert!(
            out_text(&v).contains(&file_name(&named)),
            "{tag}: {}",
            out_text(&v)
        );
        let mut args = vec!["run", "s.toml", "--out", out.to_str().unwrap(), "--resume"];
        args.extend_from_slice(resume_args);
        let o = run(dir, &args);
        match how {
            Damage::Duplicate => {
                // a part it did not write: refused, naming it, nothing touched
                assert_eq!(o.status.code(), Some(2), "{tag}: {}", stderr(&o));
                assert!(
                    stderr(&o).contains(&file_name(&named)),
                    "{tag}: {}",
                    stderr(&o)
                );
                std::fs::remove_file(&named).unwrap();
                let o = run(dir, &args);
                assert_eq!(o.status.code(), Some(0), "{tag}: {}", stderr(&o));
                assert!(
                    out_text(&o).contains("0 ok, 0 failed"),
                    "{tag}: {}",
                    out_text(&o)
                );
            }
            _ => {
                assert_eq!(o.status.code(), Some(0), "{tag}: {}", stderr(&o));
                // the damaged chunk's baselines were re-run, and only those
                assert!(
                    out_text(&o).contains(&format!("{chunk} ok, 0 failed")),
                    "{tag}: {chunk} baselines in the chunk: {}",
                    out_text(&o)
                );
                assert!(
                    stderr(&o).contains(&file_name(&victim)),
                    "{tag}: {}",
                    stderr(&o)
                );
            }
        }
        assert_eq!(content(&root, tables), reference, "{tag}");
        let v = run(dir, &["verify", root.to_str().unwrap()]);
        assert_eq!(v.status.code(), Some(0), "{tag}: {}", out_text(&v));
    }
}

fn clean_run(dir: &Path, spec: &str, out: &str, extra: &[&str]) -> PathBuf {
    std::fs::write(dir.join("s.toml"), spec).unwrap();
    let mut args = vec!["run", "s.toml", "--out", out, "--quiet"];
    args.extend_from_slice(extra);
    if !extra.contains(&"--chunk-baselines") {
        args.extend_from_slice(&["--chunk-baselines", "5"]);
    }
    let o = run(dir, &args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let root = dir.join(out).join("t");
    let v = run(dir, &["verify", root.to_str().unwrap()]);
    assert_eq!(v.status.code(), Some(0), "{}", out_text(&v));
    assert!(out_text(&v).contains("ok: "), "{}", out_text(&v));
    root
}

#[test]
fn every_damage_to_a_part_is_found_and_resumed() {
    let dir = temp_dir("integrity-modes");
    let clean = clean_run(&dir, &many_chunks_spec(), "clean", &[]);
    for table in ["baselines", "modes"] {
        assert!(
            parts(&clean.join(table)).len() >= 3,
            "{table}: need several chunks"
        );
        damage_and_resume(&dir, &clean, &["baselines", "modes"], table, &[]);
    }
}

#[test]
fn damage_to_the_trim_table_is_resumed_too() {
    let dir = temp_dir("integrity-trim");
    let spec = "name = \"t\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [0, 40, 80]\n[design]\ngj_scale = [0.9, 1.1]\n[analysis]\nthrough = \"trim\"\n";
    let clean = clean_run(
        &dir,
        spec,
        "clean",
        &["--threads", "1", "--chunk-baselines", "2"],
    );
    damage_and_resume(
        &dir,
        &clean,
        &["baselines", "modes", "trim"],
        "trim",
        &["--chunk-baselines", "2"],
    );
}

#[test]
fn a_killed_overwrite_is_finished_by_the_next_run() {
    let dir = temp_dir("integrity-overwrite");
    let clean = clean_run(&dir, &modes_spec(), "clean", &[]);
    let reference = content(&clean, &["baselines", "modes"]);
    // what a kill a few ms into `run --overwrite` leaves: the marker, `modes`
    // and the records removed, `baselines` not yet
    let root = dir.join("killed/t");
    copy_dir(&clean, &root);
    std::fs::write(root.join(".overwrite-unfinished"), "").unwrap();
    std::fs::remove_dir_all(root.join("modes")).unwrap();
    std::fs::remove_dir_all(root.join("_records")).unwrap();
    let v = run(&dir, &["verify", root.to_str().unwrap()]);
    assert_eq!(v.status.code(), Some(1));
    assert!(out_text(&v).contains("--overwrite"), "{}", out_text(&v));
    let o = run(&dir, &["run", "s.toml", "--out", "killed", "--resume"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("--overwrite"), "{}", stderr(&o));
    assert!(out_text(&o).contains("24 ok"), "{}", out_text(&o));
    assert_eq!(content(&root, &["baselines", "modes"]), reference);
    assert!(!root.join(".overwrite-unfinished").exists());
    let v = run(&dir, &["verify", root.to_str().unwrap()]);
    assert_eq!(v.status.code(), Some(0), "{}", out_text(&v));
}

#[test]
fn a_damaged_chunk_record_is_named() {
    let dir = temp_dir("integrity-records");
    let clean = clean_run(&dir, &modes_spec(), "clean", &[]);
    let reference = content(&clean, &["baselines", "modes"]);
    let first_record = |root: &Path| {
        let mut v: Vec<PathBuf> = std::fs::read_dir(root.join("_records"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        v.sort();
        v.remove(0)
    };
    // unreadable: its parts are listed by no record because of it, so the
    // refusal names the record itself
    let root = dir.join("unreadable/t");
    copy_dir(&clean, &root);
    let record = first_record(&root);
    std::fs::write(&record, "{\"format\": ").unwrap();
    let v = run(&dir, &["verify", root.to_str().unwrap()]);
    assert_eq!(v.status.code(), Some(1));
    assert!(
        out_text(&v).contains(&file_name(&record)),
        "{}",
        out_text(&v)
    );
    let o = run(&dir, &["run", "s.toml", "--out", "unreadable", "--resume"]);
    assert_bad(
        &o,
        &[
            "_records",
            &file_name(&record),
            "not a readable chunk record",
        ],
    );
    // inconsistent (a row count edited): the warning names the record, the
    // chunk is run again and the dataset is the clean run's
    let root = dir.join("edited/t");
    copy_dir(&clean, &root);
    let record = first_record(&root);
    let mut r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&record).unwrap()).unwrap();
    let rows = &mut r["parts"][0]["rows"];
    *rows = (rows.as_u64().unwrap() + 1).into();
    std::fs::write(&record, r.to_string()).unwrap();
    assert_eq!(verify_code(&dir, &root), Some(1));
    let o = run(&dir, &["run", "s.toml", "--out", "edited", "--resume"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!("{}: its rows per baseline", file_name(&record))),
        "{}",
        stderr(&o)
    );
    assert_eq!(content(&root, &["baselines", "modes"]), reference);
    assert_eq!(verify_code(&dir, &root), Some(0));
}

#[test]
fn a_part_copied_into_a_folder_of_its_own_is_reported() {
    let dir = temp_dir("integrity-foreign");
    let clean = clean_run(&dir, &modes_spec(), "clean", &[]);
    let copy = clean.join("modes-old");
    std::fs::create_dir(&copy).unwrap();
    let part = parts(&clean.join("modes")).remove(0);
    std::fs::copy(&part, copy.join(part.file_name().unwrap())).unwrap();
    let v = run(&dir, &["verify", clean.to_str().unwrap()]);
    assert_eq!(v.status.code(), Some(1), "{}", out_text(&v));
    assert!(
        out_text(&v).contains("modes-old: 1 Parquet file(s) in a folder that is no table"),
        "{}",
        out_text(&v)
    );
    std::fs::remove_dir_all(&copy).unwrap();
    assert_eq!(verify_code(&dir, &clean), Some(0));
}

#[test]
fn the_manifest_lost_or_corrupt() {
    let dir = temp_dir("integrity-manifest");
    let clean = clean_run(&dir, &modes_spec(), "clean", &[]);
    // corrupt: --resume writes it again from the spec (the records agree)
    std::fs::write(clean.join("manifest.json"), "{ not json").unwrap();
    let v = run(&dir, &["verify", clean.to_str().unwrap()]);
    assert_eq!(v.status.code(), Some(1));
    assert!(
        out_text(&v).contains("manifest.json: not valid JSON"),
        "{}",
        out_text(&v)
    );
    let o = run(&dir, &["run", "s.toml", "--out", "clean", "--resume"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("manifest.json"), "{}", stderr(&o));
    assert_eq!(
        run(&dir, &["verify", clean.to_str().unwrap()])
            .status
            .code(),
        Some(0)
    );
    // deleted, and the spec changed (5 modes, not 4): the records say whose
    // results the folder holds, naming one
    std::fs::remove_file(clean.join("manifest.json")).unwrap();
    std::fs::write(
        dir.join("s.toml"),
        modes_spec().replace("modes = 4", "modes = 5"),
    )
    .unwrap();
    let o = run(&dir, &["run", "s.toml", "--out", "clean", "--resume"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("different sweep") && stderr(&o).contains("_records/part-s0of1-r001-"),
        "{}",
        stderr(&o)
    );
    assert!(!clean.join("manifest.json").exists());
    // with the manifest there, the message names what differs
    std::fs::write(dir.join("s.toml"), modes_spec()).unwrap();
    assert_eq!(
        run(&dir, &["run", "s.toml", "--out", "clean", "--resume"])
            .status
            .code(),
        Some(0)
    );
    std::fs::write(
        dir.join("s.toml"),
        modes_spec().replace("modes = 4", "modes = 5"),
    )
    .unwrap();
    let o = run(&dir, &["run", "s.toml", "--out", "clean", "--resume"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("`analysis`"), "{}", stderr(&o));
}

#[test]
fn damage_in_another_shard_is_left_to_that_shard() {
    let dir = temp_dir("integrity-shards");
    std::fs::write(dir.join("s.toml"), modes_spec()).unwrap();
    for k in ["0/2", "1/2"] {
        let o = run(
            &dir,
            &[
                "run",
                "s.toml",
                "--shard",
                k,
                "--chunk-baselines",
                "4",
                "--quiet",
            ],
        );
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    let root = dir.join("out/t");
    let reference = content(&root, &["baselines", "modes"]);
    let victim = parts(&root.join("modes"))
        .into_iter()
        .find(|p| file_name(p).starts_with("part-s1of2-"))
        .unwrap();
    std::fs::remove_file(&victim).unwrap();
    // shard 0's resume: not its chunk, a warning and nothing to do
    let o = run(&dir, &["run", "s.toml", "--shard", "0/2", "--resume"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&file_name(&victim)) && out_text(&o).contains("0 ok"),
        "{}{}",
        stderr(&o),
        out_text(&o)
    );
    assert_eq!(verify_code(&dir, &root), Some(1));
    // shard 1's repairs it
    let o = run(&dir, &["run", "s.toml", "--shard", "1/2", "--resume"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(content(&root, &["baselines", "modes"]), reference);
    assert_eq!(verify_code(&dir, &root), Some(0));
    // a chunk of the unsharded run holds every shard's baselines: a shard
    // cannot re-run it alone and says so
    let dir = temp_dir("integrity-unsharded-chunk");
    let clean = clean_run(&dir, &modes_spec(), "out", &[]);
    let victim = parts(&clean.join("modes")).remove(0);
    std::fs::remove_file(&victim).unwrap();
    let o = run(&dir, &["run", "s.toml", "--shard", "0/2", "--resume"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&file_name(&victim)) && stderr(&o).contains("unsharded"),
        "{}",
        stderr(&o)
    );
    let o = run(&dir, &["run", "s.toml", "--resume"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn records_of_the_parts_agree_with_the_files() {
    // a second computation of what the record says: the checksum of the file's
    // bytes (xxHash64, computed here from the bytes read back), its size, and
    // the rows of each baseline counted from the Parquet file itself
    let dir = temp_dir("integrity-records");
    let root = clean_run(&dir, &modes_spec(), "out", &[]);
    let mut baselines_seen = std::collections::HashSet::new();
    for e in std::fs::read_dir(root.join("_records")).unwrap() {
        let r: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(e.unwrap().path()).unwrap()).unwrap();
        let chunk: Vec<u64> = r["baselines"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| b.as_u64().unwrap())
            .collect();
        for b in &chunk {
            assert!(baselines_seen.insert(*b), "baseline {b} in two chunks");
        }
        for p in r["parts"].as_array().unwrap() {
            let path = root
                .join(p["table"].as_str().unwrap())
                .join(p["file"].as_str().unwrap());
            let bytes = std::fs::read(&path).unwrap();
            assert_eq!(p["bytes"].as_u64().unwrap(), bytes.len() as u64);
            assert_eq!(
                p["checksum"].as_str().unwrap(),
                format!("{:016x}", xxh64(&bytes)),
                "{}",
                path.display()
            );
            let t = read_file(&path);
            let col = t.column("baseline");
            let per: Vec<u64> = chunk
                .iter()
                .map(|b| t.rows.iter().filter(|r| r[col] == b.to_string()).count() as u64)
                .collect();
            let recorded: Vec<u64> = p["rows_per_baseline"]
                .as_array()
                .unwrap()
                .iter()
                .map(|n| n.as_u64().unwrap())
                .collect();
            assert_eq!(per, recorded, "{}", path.display());
            assert_eq!(p["rows"].as_u64().unwrap(), t.rows.len() as u64);
        }
    }
    assert_eq!(baselines_seen.len(), 24);
}

/// xxHash64 with seed 0, written out from the specification (Collet, xxHash
/// spec v0.1.1), independent of the crate the writer uses.
fn xxh64(data: &[u8]) -> u64 {
    const P1: u64 = 0x9E37_79B1_85EB_CA87;
    const P2: u64 = 0xC2B2_AE3D_27D4_EB4F;
    const P3: u64 = 0x1656_67B1_9E37_79F9;
    const P4: u64 = 0x85EB_CA77_C2B2_AE63;
    const P5: u64 = 0x27D4_EB2F_1656_67C5;
    let read64 = |b: &[u8]| u64::from_le_bytes(b[..8].try_into().unwrap());
    let read32 = |b: &[u8]| u32::from_le_bytes(b[..4].try_into().unwrap()) as u64;
    let round = |acc: u64, lane: u64| {
        acc.wrapping_add(lane.wrapping_mul(P2))
            .rotate_left(31)
            .wrapping_mul(P1)
    };
    let merge = |acc: u64, v: u64| (acc ^ round(0, v)).wrapping_mul(P1).wrapping_add(P4);
    let mut rest = data;
    let mut h = if data.len() >= 32 {
        let mut v = [P1.wrapping_add(P2), P2, 0, 0u64.wrapping_sub(P1)];
        while rest.len() >= 32 {
            for (i, lane) in v.iter_mut().enumerate() {
                *lane = round(*lane, read64(&rest[8 * i..]));
            }
            rest = &rest[32..];
        }
        let mut h = v[0]
            .rotate_left(1)
            .wrapping_add(v[1].rotate_left(7))
            .wrapping_add(v[2].rotate_left(12))
            .wrapping_add(v[3].rotate_left(18));
        for lane in v {
            h = merge(h, lane);
        }
        h
    } else {
        P5
    };
    h = h.wrapping_add(data.len() as u64);
    while rest.len() >= 8 {
        h ^= round(0, read64(rest));
        h = h.rotate_left(27).wrapping_mul(P1).wrapping_add(P4);
        rest = &rest[8..];
    }
    if rest.len() >= 4 {
        h ^= read32(rest).wrapping_mul(P1);
        h = h.rotate_left(23).wrapping_mul(P2).wrapping_add(P3);
        rest = &rest[4..];
    }
    for &b in rest {
        h ^= (b as u64).wrapping_mul(P5);
        h = h.rotate_left(11).wrapping_mul(P1);
    }
    h ^= h >> 33;
    h = h.wrapping_mul(P2);
    h ^= h >> 29;
    h = h.wrapping_mul(P3);
    h ^ (h >> 32)
}

#[test]
fn the_independent_xxh64_matches_the_reference_values() {
    // the published test vectors of xxHash64 (seed 0)
    assert_eq!(xxh64(b""), 0xEF46_DB37_51D8_E999);
    assert_eq!(xxh64(b"a"), 0xD24E_C4F1_A98C_6E5B);
    assert_eq!(xxh64(b"abc"), 0x44BC_2CF5_AD77_0999);
}

#[test]
fn shard_parts_and_plans_hold_exactly_their_slice() {
    // baseline i belongs to shard i mod N (docs/cluster.md), computed here
    // from the index, not by the code under test
    let dir = temp_dir("integrity-slices");
    std::fs::write(dir.join("s.toml"), modes_spec()).unwrap();
    for (k, n) in [(0, 3), (1, 3), (2, 3)] {
        let shard = format!("{k}/{n}");
        let o = run(&dir, &["run", "s.toml", "--shard", &shard, "--quiet"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let p = run(
            &dir,
            &["plan", "s.toml", "--shard", &shard, "--format", "json"],
        );
        let v: serde_json::Value = serde_json::from_slice(&p.stdout).unwrap();
        let listed: Vec<u64> = v["rows"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["baseline"].as_u64().unwrap())
            .collect();
        let want: Vec<u64> = (0..24u64).filter(|i| i % n == k).collect();
        assert_eq!(listed, want, "plan --shard {shard}");
        assert_eq!(v["count"], want.len());
    }
    let root = dir.join("out/t");
    for table in ["baselines", "modes"] {
        for part in parts(&root.join(table)) {
            let name = file_name(&part);
            let (k, n): (u64, u64) = {
                let tag = name.strip_prefix("part-s").unwrap();
                let (k, rest) = tag.split_once("of").unwrap();
                (
                    k.parse().unwrap(),
                    rest.split('-').next().unwrap().parse().unwrap(),
                )
            };
            let t = read_file(&part);
            let col = t.column("baseline");
            for r in &t.rows {
                let i: u64 = r[col].parse().unwrap();
                assert_eq!(i % n, k, "{name} holds baseline {i}");
            }
        }
    }
    assert_eq!(read_table(&root, "baselines").rows.len(), 24);
    let v = run(&dir, &["verify", root.to_str().unwrap()]);
    assert_eq!(v.status.code(), Some(0), "{}", out_text(&v));
}
