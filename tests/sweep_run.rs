//! `rotorsweep run` through the real binary: the dataset is the same whatever
//! the thread count, sharding or interruptions (the reference of every test
//! is another run of the same spec, never numbers of the placeholder
//! blade-modes analysis).
mod sweep_dataset;
use std::collections::HashSet;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use sweep_dataset::*;

fn assert_ok(o: &std::process::Output) {
    assert_eq!(o.status.code(), Some(0), "{}", stderr(o));
}

fn baseline_keys(t: &Table) -> Vec<String> {
    let k = t.column("baseline_key");
    t.rows.iter().map(|r| r[k].clone()).collect()
}

fn assert_no_duplicates(t: &Table) {
    let keys = baseline_keys(t);
    let unique: HashSet<&String> = keys.iter().collect();
    assert_eq!(unique.len(), keys.len(), "duplicate baselines");
}

#[test]
fn one_and_two_threads_write_identical_tables() {
    // 2 configurations × 5 speeds × 5 GJ × 2 EI_flap × 2 station GJ = 200 baselines.
    let dir = temp_dir("sweep-threads");
    std::fs::write(dir.join("s.toml"), spec_text("t", 5, 5, 2)).unwrap();
    for (out, threads) in [("one", "1"), ("two", "2")] {
        let o = run(
            &dir,
            &[
                "run",
                "s.toml",
                "--out",
                out,
                "--threads",
                threads,
                "--chunk-baselines",
                "17",
                "--quiet",
            ],
        );
        assert_ok(&o);
    }
    for table in ["baselines", "modes"] {
        let a = read_table(&dir.join("one/t"), table);
        let b = read_table(&dir.join("two/t"), table);
        assert_eq!(a.columns, b.columns);
        assert_eq!(a.content(), b.content(), "{table}");
    }
    let baselines = read_table(&dir.join("one/t"), "baselines");
    assert_eq!(baselines.rows.len(), 200);
    assert_no_duplicates(&baselines);
    // 4 modes per baseline ([analysis] modes = 4).
    assert_eq!(read_table(&dir.join("one/t"), "modes").rows.len(), 800);
}

#[test]
fn the_buffer_budget_splits_parts_and_changes_no_row() {
    // 2 configurations × 5 speeds × 20 GJ × 10 EI_flap × 2 station GJ =
    // 4000 baselines, 16 000 modes rows: several MiB of buffered rows, one
    // part per table within 64 MiB, several within 1 MiB (no commit by
    // baseline count or age), and the same rows either way
    let dir = temp_dir("sweep-buffer");
    std::fs::write(dir.join("s.toml"), spec_text("t", 5, 20, 10)).unwrap();
    for (out, mib) in [("big", "64"), ("small", "1")] {
        let o = run(
            &dir,
            &[
                "run",
                "s.toml",
                "--out",
                out,
                "--buffer-mib",
                mib,
                "--chunk-baselines",
                "1000000",
                "--flush-seconds",
                "86400",
                "--quiet",
            ],
        );
        assert_ok(&o);
    }
    let parts = |out: &str| {
        std::fs::read_dir(dir.join(out).join("t/modes"))
            .unwrap()
            .count()
    };
    assert_eq!(parts("big"), 1);
    assert!(parts("small") > 1, "{} parts", parts("small"));
    for table in ["baselines", "modes"] {
        let a = read_table(&dir.join("big/t"), table);
        let b = read_table(&dir.join("small/t"), table);
        assert_eq!(a.content(), b.content(), "{table}");
    }
}

#[test]
fn full_analysis_is_identical_with_one_and_two_threads() {
    // trim, linearization, poles and ADS-33 for 2 configurations × 2 speeds ×
    // 2 GJ scales: the physics is sequential inside a baseline, so the thread
    // count cannot change a single bit of any table
    let dir = temp_dir("sweep-full-threads");
    std::fs::write(
        dir.join("s.toml"),
        "name = \"full\"\nconfigurations = [\"bo105\", \"uh60\"]\nspeeds_kt = [0, 80]\n[design]\ngj_scale = [0.9, 1.1]\n",
    )
    .unwrap();
    for (out, threads) in [("one", "1"), ("two", "2")] {
        let o = run(
            &dir,
            &[
                "run",
                "s.toml",
                "--out",
                out,
                "--threads",
                threads,
                "--quiet",
            ],
        );
        assert_ok(&o);
    }
    for (table, per_baseline) in [
        ("baselines", 1),
        ("modes", 6),
        ("trim", 1),
        ("poles", 60),
        ("hq", 2),
    ] {
        let a = read_table(&dir.join("one/full"), table);
        let b = read_table(&dir.join("two/full"), table);
        assert_eq!(a.columns, b.columns, "{table}");
        assert_eq!(a.content(), b.content(), "{table}");
        assert_eq!(a.rows.len(), 8 * per_baseline, "{table}");
    }
    let b = read_table(&dir.join("one/full"), "baselines");
    let status = b.column("status");
    assert!(b.rows.iter().all(|r| r[status] == "ok"), "{:?}", b.rows);
}

#[test]
fn concurrent_shards_form_the_unsharded_dataset() {
    let dir = temp_dir("sweep-shards");
    std::fs::write(dir.join("s.toml"), spec_text("t", 4, 5, 3)).unwrap(); // 240 baselines
    assert_ok(&run(&dir, &["run", "s.toml", "--out", "whole", "--quiet"]));
    // Three separate processes at once, into one folder.
    let children: Vec<_> = (0..3)
        .map(|k| {
            Command::new(bin())
                .args([
                    "run",
                    "s.toml",
                    "--out",
                    "sharded",
                    "--threads",
                    "1",
                    "--chunk-baselines",
                    "7",
                ])
                .arg("--shard")
                .arg(format!("{k}/3"))
                .current_dir(&dir)
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for c in children {
        assert_ok(&c.wait_with_output().unwrap());
    }
    for table in ["baselines", "modes"] {
        let whole = read_table(&dir.join("whole/t"), table);
        let sharded = read_table(&dir.join("sharded/t"), table);
        // Same rows exactly: equal sorted multisets (so no duplicates either).
        assert_eq!(whole.content(), sharded.content(), "{table}");
    }
    assert_no_duplicates(&read_table(&dir.join("sharded/t"), "baselines"));
    // Each shard wrote its own part files.
    let names: Vec<String> = parts(&dir.join("sharded/t/modes"))
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    for k in 0..3 {
        assert!(
            names
                .iter()
                .any(|n| n.starts_with(&format!("part-s{k}of3-")))
        );
    }
    // The manifest counts the whole folder (the last shard to finish wrote it).
    let m: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("sharded/t/manifest.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(m["counts"]["baselines_complete"], 240);
    assert_eq!(m["tables"]["modes"]["rows"], 960);
}

/// The killed process of `killed_run_resumes_to_the_complete_dataset`: the
/// sweep engine with an analysis slowed down to 3 ms per baseline (the
/// standard analysis plus a sleep, so its rows are those of the binary). Does
/// nothing unless the parent test sets the environment variable.
#[test]
fn child_slow_sweep_for_the_kill_test() {
    use rotorsweep::sweep::*;
    let Ok(spec_path) = std::env::var("ROTORSWEEP_TEST_SLOW_SPEC") else {
        return;
    };
    struct Slow(StandardAnalysis);
    impl BaselineAnalysis for Slow {
        fn tables(&self, spec: &rotorsweep::sweep::Spec) -> Vec<&'static TableDef> {
            self.0.tables(spec)
        }
        fn analyse(
            &self,
            job: &BaselineJob<'_>,
            out: &mut BaselineOutput,
        ) -> Result<(), BaselineFailure> {
            std::thread::sleep(Duration::from_millis(3));
            self.0.analyse(job, out)
        }
    }
    let spec = Spec::load(Path::new(&spec_path)).unwrap();
    let plan = Plan::new(&spec);
    let mut options = RunOptions::new(std::env::var("ROTORSWEEP_TEST_SLOW_OUT").unwrap());
    options.threads = 2;
    options.chunk_baselines = 20;
    run_sweep(
        &spec,
        &plan,
        &Slow(StandardAnalysis::new()),
        &options,
        &NoProgress,
    )
    .unwrap();
}

#[test]
fn killed_run_resumes_to_the_complete_dataset() {
    let dir = temp_dir("sweep-kill");
    let spec = dir.join("s.toml");
    std::fs::write(&spec, spec_text("t", 5, 10, 4)).unwrap(); // 800 baselines, ≈1.2 s slowed
    assert_ok(&run(&dir, &["run", "s.toml", "--out", "whole", "--quiet"]));

    let mut child = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "child_slow_sweep_for_the_kill_test",
            "--nocapture",
            "--test-threads",
            "1",
        ])
        .env("ROTORSWEEP_TEST_SLOW_SPEC", &spec)
        .env("ROTORSWEEP_TEST_SLOW_OUT", dir.join("killed"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let baselines_dir = dir.join("killed/t/baselines");
    let start = Instant::now();
    while parts(&baselines_dir).len() < 5 {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no parts appeared"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before it could be killed"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();

    // What the kill left is readable and holds only whole baselines.
    let before = read_table(&dir.join("killed/t"), "baselines");
    assert!(
        before.rows.len() >= 100 && before.rows.len() < 800,
        "{}",
        before.rows.len()
    );
    assert_no_duplicates(&before);
    let first_run_parts = parts(&baselines_dir);

    // a partial dataset is not resumed (or overwritten) without being asked
    let refused = run(&dir, &["run", "s.toml", "--out", "killed", "--quiet"]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(
        stderr(&refused).contains("--resume"),
        "{}",
        stderr(&refused)
    );
    assert_eq!(parts(&baselines_dir), first_run_parts);

    let o = run(&dir, &["run", "s.toml", "--out", "killed", "--resume"]);
    assert_ok(&o);
    let summary = String::from_utf8_lossy(&o.stdout);
    assert!(
        summary.contains(&format!("{} ok", 800 - before.rows.len()))
            && summary.contains(&format!("{} already complete", before.rows.len())),
        "{summary}"
    );
    for table in ["baselines", "modes"] {
        let whole = read_table(&dir.join("whole/t"), table);
        let resumed = read_table(&dir.join("killed/t"), table);
        assert_eq!(whole.content(), resumed.content(), "{table}");
    }
    // Finished baselines were not redone: the first run's parts are intact
    // and the resumed run's parts hold none of their baselines.
    let first: HashSet<String> = first_run_parts
        .iter()
        .flat_map(|p| baseline_keys(&read_file(p)))
        .collect();
    for p in parts(&baselines_dir) {
        if !first_run_parts.contains(&p) {
            assert!(
                baseline_keys(&read_file(&p))
                    .iter()
                    .all(|k| !first.contains(k))
            );
        }
    }
    assert_eq!(first.len(), before.rows.len());
}

#[test]
fn orphan_parts_of_a_half_committed_chunk_are_removed_on_resume() {
    // A kill between the rename of a `modes` part and that of its `baselines`
    // part (its completion record) leaves an orphan; simulated by deleting
    // the completion record of the last chunk.
    let dir = temp_dir("sweep-orphan");
    std::fs::write(dir.join("s.toml"), spec_text("t", 2, 3, 2)).unwrap(); // 48 baselines
    assert_ok(&run(
        &dir,
        &[
            "run",
            "s.toml",
            "--out",
            "o",
            "--chunk-baselines",
            "10",
            "--quiet",
        ],
    ));
    let reference = read_table(&dir.join("o/t"), "modes").content();
    let last = parts(&dir.join("o/t/baselines")).pop().unwrap();
    std::fs::remove_file(&last).unwrap();
    // A stale temporary file of this shard is removed too.
    std::fs::write(
        dir.join("o/t/modes/.part-s0of1-r001-00009.parquet.tmp"),
        b"half",
    )
    .unwrap();
    let o = run(
        &dir,
        &["run", "s.toml", "--out", "o", "--resume", "--quiet"],
    );
    assert_ok(&o);
    assert_eq!(read_table(&dir.join("o/t"), "modes").content(), reference);
    assert_eq!(read_table(&dir.join("o/t"), "baselines").rows.len(), 48);
    assert!(
        !dir.join("o/t/modes/.part-s0of1-r001-00009.parquet.tmp")
            .exists()
    );
}

#[test]
fn existing_results_need_resume_or_overwrite_and_other_sweeps_are_refused() {
    let dir = temp_dir("sweep-conflict");
    std::fs::write(dir.join("s.toml"), spec_text("t", 1, 2, 1)).unwrap();
    assert_ok(&run(&dir, &["run", "s.toml", "--quiet"]));
    // a complete sweep run again without --resume is refused (docs/cluster.md),
    // touching nothing; with --resume it has nothing to do
    let before = parts(&dir.join("out/t/baselines"));
    let again = run(&dir, &["run", "s.toml"]);
    assert_eq!(again.status.code(), Some(2), "{}", stderr(&again));
    assert!(
        stderr(&again).contains("complete") && stderr(&again).contains("--resume"),
        "{}",
        stderr(&again)
    );
    assert_eq!(parts(&dir.join("out/t/baselines")), before);
    let resumed = run(&dir, &["run", "s.toml", "--resume"]);
    assert_ok(&resumed);
    assert!(
        String::from_utf8_lossy(&resumed.stdout)
            .contains("0 ok, 0 failed of 8 baselines, 8 already complete"),
        "{}",
        String::from_utf8_lossy(&resumed.stdout)
    );
    assert_eq!(parts(&dir.join("out/t/baselines")), before);
    assert_eq!(read_table(&dir.join("out/t"), "baselines").rows.len(), 8);
    assert_ok(&run(&dir, &["run", "s.toml", "--overwrite", "--quiet"]));
    assert_eq!(read_table(&dir.join("out/t"), "baselines").rows.len(), 8);
    // Same name, different plan: refused, nothing touched.
    std::fs::write(dir.join("s2.toml"), spec_text("t", 2, 2, 1)).unwrap();
    let other = run(&dir, &["run", "s2.toml", "--resume", "--quiet"]);
    assert_eq!(other.status.code(), Some(2));
    assert!(
        stderr(&other).contains("different sweep"),
        "{}",
        stderr(&other)
    );
    assert_eq!(read_table(&dir.join("out/t"), "baselines").rows.len(), 8);
    // Same grid, other analysis settings (5 modes instead of 4): refused too.
    std::fs::write(
        dir.join("s3.toml"),
        spec_text("t", 1, 2, 1).replace("modes = 4", "modes = 5"),
    )
    .unwrap();
    let other = run(&dir, &["run", "s3.toml", "--resume", "--quiet"]);
    assert_eq!(other.status.code(), Some(2));
    assert!(
        stderr(&other).contains("different sweep"),
        "{}",
        stderr(&other)
    );
}

#[test]
fn schema_carries_key_columns_float64_units_and_a_manifest() {
    let dir = temp_dir("sweep-schema");
    std::fs::write(dir.join("s.toml"), spec_text("t", 1, 2, 1)).unwrap();
    assert_ok(&run(&dir, &["run", "s.toml", "--quiet"]));
    let root = dir.join("out/t");
    let keys = [
        "baseline",
        "baseline_key",
        "configuration",
        "speed_kt",
        "gj_scale",
        "ei_flap_scale",
        "ei_lag_scale",
        "station1_gj_scale",
        "station1_ei_flap_scale",
        "station1_ei_lag_scale",
    ];
    for (table, own) in [
        (
            "baselines",
            &[
                "status",
                "message",
                "trim_iterations",
                "t_modes_s",
                "t_sensitivities_s",
            ][..],
        ),
        (
            "modes",
            &[
                "mode",
                "frequency_per_rev",
                "frequency_rad_s",
                "kind",
                "participation_torsion",
            ][..],
        ),
    ] {
        let file = std::fs::File::open(&parts(&root.join(table))[0]).unwrap();
        let builder =
            parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
        let schema = builder.schema().clone();
        let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
        assert_eq!(&names[..keys.len()], &keys, "{table}");
        for c in own {
            assert!(names.contains(c), "{table}.{c}");
        }
        for f in schema.fields() {
            assert!(f.metadata().contains_key("unit") && f.metadata().contains_key("description"));
            if f.name().ends_with("_scale")
                || f.name().ends_with("_kt")
                || f.name().starts_with("frequency")
            {
                assert_eq!(
                    f.data_type(),
                    &arrow_schema::DataType::Float64,
                    "{}",
                    f.name()
                );
            }
        }
        assert_eq!(
            schema.field_with_name("speed_kt").unwrap().metadata()["unit"],
            "kt"
        );
        let units: serde_json::Value = serde_json::from_str(&schema.metadata()["units"]).unwrap();
        assert_eq!(units["speed_kt"], "kt");
        // zstd compression.
        let rg = builder.metadata().row_group(0);
        assert!(matches!(
            rg.column(0).compression(),
            parquet::basic::Compression::ZSTD(_)
        ));
    }
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("manifest.json")).unwrap())
            .unwrap();
    assert_eq!(m["rotorsweep_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(m["counts"]["baselines_planned"], 8);
    assert_eq!(m["counts"]["baselines_ok"], 8);
    assert_eq!(
        m["station_blocks"][0]["elements"],
        serde_json::json!([2, 3])
    );
    assert!(m["spec_text"].as_str().unwrap().contains("gj_scale"));
    // A null `message` for ok baselines, status ok.
    let b = read_table(&root, "baselines");
    let (s, msg) = (b.column("status"), b.column("message"));
    assert!(b.rows.iter().all(|r| r[s] == "ok" && r[msg] == "null"));
}

#[test]
fn a_failing_baseline_is_a_row_and_the_exit_code_is_1() {
    // At 250 kt (the top of the accepted speeds) the BO-105's trim does not
    // converge: a valid input whose analysis fails; the other baselines must
    // still complete. (Absurd inputs such as GJ ×1e308 are refused before
    // anything runs: tests/input_errors.rs.)
    let dir = temp_dir("sweep-fail");
    std::fs::write(
        dir.join("s.toml"),
        "name = \"f\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [0, 250, 40]\n[analysis]\nthrough = \"trim\"\n",
    )
    .unwrap();
    let o = run(&dir, &["run", "s.toml", "--quiet"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("1 baseline(s) failed"),
        "{}",
        stderr(&o)
    );
    let b = read_table(&dir.join("out/f"), "baselines");
    let (s, k, msg) = (
        b.column("status"),
        b.column("baseline_key"),
        b.column("message"),
    );
    assert_eq!(b.rows.len(), 3);
    for r in &b.rows {
        let failed = r[k].contains("/250kt/");
        if failed {
            assert_eq!(r[s], "trim_failed", "{r:?}");
        }
        assert_eq!(r[s] != "ok", failed, "{r:?}");
        assert_eq!(r[msg] != "null", failed, "{r:?}");
    }
}
