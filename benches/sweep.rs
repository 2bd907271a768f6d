//! Benchmarks of the sweep engine (`cargo bench --bench sweep`), printing the
//! three figures of issue 3:
//! 1. per-baseline overhead of planner + executor + writer (an analysis that
//!    pushes six constant mode rows and computes nothing), against the cost
//!    of the cheapest analysis (blade modes);
//! 2. throughput with 2 threads over 1 thread on a 200-baseline modes sweep —
//!    with the blade-modes analysis as it is, and with a 60×60 eigenvalue
//!    problem per baseline standing in for the finite-element modes;
//! 3. peak resident memory of the release binary on a 20 000-baseline modes
//!    sweep (`/usr/bin/time -v`, else polling `/proc/PID/status` VmHWM);
//! 4. the cost of the dataset's integrity checks (checksums of the parts as
//!    they are written, the chunk records, the survey of the folder before a
//!    run; the manifest, written before the records existed too, apart) as a
//!    share of the sweep's wall time, measured inside the run, for the main job
//!    (`sweeps/bo105-gj.toml`), a 200-baseline blade-modes sweep and the
//!    engine-only 20 000-baseline sweep (no physics: the worst case, where a
//!    chunk record's fsync is not hidden behind any computation); and what a
//!    `--resume` of the finished
//!    main job (every part read back and checksummed) and a `rotorsweep
//!    verify` of it (also every part's rows per baseline) cost against the
//!    sweep that wrote it.
use rotorsweep::blade::{ModeOptions, rotating_modes};
use rotorsweep::sweep::table::{Cell, MODES, TableDef};
use rotorsweep::sweep::*;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rotorsweep-bench-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `configurations × speeds × gj × eif` baselines.
fn spec_text(name: &str, speeds: usize, gj: usize, eif: usize) -> String {
    let list = |n: usize, step: f64| {
        (0..n)
            .map(|i| format!("{}", 0.5 + step * i as f64))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let speeds: Vec<String> = (0..speeds).map(|i| (10 * i).to_string()).collect();
    format!(
        "name = \"{name}\"\nconfigurations = [\"bo105\", \"uh60\"]\nspeeds_kt = [{}]\n[design]\ngj_scale = [{}]\nei_flap_scale = [{}]\n[analysis]\nthrough = \"modes\"\n",
        speeds.join(", "),
        list(gj, 0.01),
        list(eif, 0.05)
    )
}

/// No physics: six constant mode rows, so only the engine is timed.
struct NullModes;
impl BaselineAnalysis for NullModes {
    fn tables(&self, _spec: &Spec) -> Vec<&'static TableDef> {
        vec![&MODES]
    }
    fn analyse(
        &self,
        job: &BaselineJob<'_>,
        out: &mut BaselineOutput,
    ) -> Result<(), BaselineFailure> {
        let rows = out.rows(&MODES);
        for j in 0..6 {
            let x = j as f64 + 0.5;
            rows.push(
                job.baseline.index,
                &[
                    Cell::I64(j + 1),
                    Cell::F64(x),
                    Cell::F64(44.4 * x),
                    Cell::Str("mixed"),
                    Cell::F64(0.3),
                    Cell::F64(0.3),
                    Cell::F64(0.4),
                ],
            );
        }
        Ok(())
    }
}

/// Blade modes plus the eigenvalues and eigenvectors of a 60×60 matrix (≈ 1 ms,
/// the size of the finite-element modal problem), standing in for the real
/// analysis.
#[derive(Default)]
struct ComputeModes(StandardAnalysis);
impl BaselineAnalysis for ComputeModes {
    fn tables(&self, spec: &Spec) -> Vec<&'static TableDef> {
        self.0.tables(spec)
    }
    fn analyse(
        &self,
        job: &BaselineJob<'_>,
        out: &mut BaselineOutput,
    ) -> Result<(), BaselineFailure> {
        // A seeded pseudo-random dense matrix (no structure to exploit).
        let mut state = 0x9e37_79b9_7f4a_7c15u64 ^ job.baseline.index as u64;
        let a = faer::Mat::<f64>::from_fn(60, 60, |_, _| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        });
        let ev = a
            .eigen()
            .map_err(|e| BaselineFailure::error(format!("{e:?}")))?;
        std::hint::black_box(ev);
        self.0.analyse(job, out)
    }
}

fn sweep(spec: &Spec, analysis: &dyn BaselineAnalysis, threads: usize, out: &Path) -> f64 {
    sweep_summary(spec, analysis, threads, out).wall_s
}

fn sweep_summary(
    spec: &Spec,
    analysis: &dyn BaselineAnalysis,
    threads: usize,
    out: &Path,
) -> RunSummary {
    let _ = std::fs::remove_dir_all(out);
    let plan = Plan::new(spec);
    let mut options = RunOptions::new(out);
    options.threads = threads;
    let s = run_sweep(spec, &plan, analysis, &options, &NoProgress).unwrap();
    assert_eq!(s.ok, plan.baselines.len());
    s
}

/// The integrity checks' share of a run, one line.
fn integrity_line(label: &str, s: &RunSummary) {
    let i = s.integrity;
    println!(
        "  {label}: {:.3} s wall; integrity checks {:.1} ms = {:.3} % (hashing {:.1} ms, records {:.1} ms, survey {:.1} ms); manifest {:.1} ms",
        s.wall_s,
        i.total_s() * 1e3,
        100.0 * i.total_s() / s.wall_s,
        i.hashing_s * 1e3,
        i.records_s * 1e3,
        i.survey_s * 1e3,
        i.manifest_s * 1e3
    );
}

fn best_of(n: usize, mut f: impl FnMut() -> f64) -> f64 {
    (0..n).map(|_| f()).fold(f64::INFINITY, f64::min)
}

fn peak_rss_kb(args: &[&str], dir: &Path) -> Option<u64> {
    let bin = env!("CARGO_BIN_EXE_rotorsweep");
    if Path::new("/usr/bin/time").exists() {
        let o = Command::new("/usr/bin/time")
            .arg("-v")
            .arg(bin)
            .args(args)
            .current_dir(dir)
            .output()
            .ok()?;
        let err = String::from_utf8_lossy(&o.stderr);
        return err
            .lines()
            .find_map(|l| l.trim().strip_prefix("Maximum resident set size (kbytes):"))
            .and_then(|v| v.trim().parse().ok());
    }
    let mut child = Command::new(bin).args(args).current_dir(dir).spawn().ok()?;
    let status = format!("/proc/{}/status", child.id());
    let mut hwm = 0;
    while child.try_wait().ok()?.is_none() {
        if let Ok(s) = std::fs::read_to_string(&status)
            && let Some(v) = s.lines().find_map(|l| l.strip_prefix("VmHWM:"))
        {
            hwm = hwm.max(v.trim().trim_end_matches("kB").trim().parse().unwrap_or(0));
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    Some(hwm)
}

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    // Figures are only meaningful on an otherwise idle machine.
    let load = || std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("load average before: {}", load().trim());
    let dir = temp_dir("sweep");

    // 1. Overhead per baseline: 20 000 baselines, one thread, no physics.
    let big = Spec::parse("big.toml", &spec_text("big", 10, 100, 10), None).unwrap();
    let t_plan = best_of(3, || {
        let t0 = Instant::now();
        std::hint::black_box(Plan::new(&big));
        t0.elapsed().as_secs_f64()
    });
    let n = 20_000.0;
    let t_engine = best_of(3, || sweep(&big, &NullModes, 1, &dir.join("null")));
    let config = &big.configurations[0].config;
    let reps = 1_000;
    let t0 = Instant::now();
    for _ in 0..reps {
        std::hint::black_box(
            rotating_modes(std::hint::black_box(config), &ModeOptions::default()).unwrap(),
        );
    }
    let t_modes = t0.elapsed().as_secs_f64() / reps as f64;
    let overhead = (t_plan + t_engine) / n;
    let standin = best_of(3, || {
        let one = Spec::parse("one.toml", &spec_text("one", 1, 1, 1), None).unwrap();
        let plan = Plan::new(&one);
        let config = &one.configurations[0].config;
        let job = BaselineJob {
            baseline: &plan.baselines[0],
            config,
            spec: &one,
        };
        let compute_modes = ComputeModes::default();
        let mut out = BaselineOutput::new(&compute_modes.tables(&one));
        let t0 = Instant::now();
        for _ in 0..200 {
            compute_modes.analyse(&job, &mut out).unwrap();
            out.tables.iter_mut().for_each(|r| r.clear());
        }
        t0.elapsed().as_secs_f64() / 200.0
    });
    println!(
        "overhead per baseline (planner + executor + writer, 6 mode rows, 1 thread, 20 000 baselines):"
    );
    println!(
        "  planner {:.2} µs, planner+executor+writer {:.2} µs/baseline",
        t_plan / n * 1e6,
        overhead * 1e6
    );
    println!(
        "  blade modes (current analysis) {:.3} µs/call → overhead = {:.1} % of it; 1 % needs an analysis ≥ {:.2} ms",
        t_modes * 1e6,
        100.0 * overhead / t_modes,
        overhead * 100.0 * 1e3
    );
    println!(
        "  stand-in modal analysis (60×60 eigen with vectors) {:.3} ms/baseline → overhead = {:.2} % of it",
        standin * 1e3,
        100.0 * overhead / standin
    );

    // 2. Thread scaling on 200 baselines.
    let small = Spec::parse("s.toml", &spec_text("s", 5, 10, 2), None).unwrap();
    let (standard, compute_modes) = (StandardAnalysis::new(), ComputeModes::default());
    for (label, analysis) in [
        (
            "blade modes as they are",
            &standard as &dyn BaselineAnalysis,
        ),
        ("blade modes + 60×60 eigen stand-in", &compute_modes),
    ] {
        let t1 = best_of(5, || sweep(&small, analysis, 1, &dir.join("t1")));
        let t2 = best_of(5, || sweep(&small, analysis, 2, &dir.join("t2")));
        println!(
            "200 baselines, {label}: 1 thread {:.1} ms, 2 threads {:.1} ms → speed-up {:.2}×",
            t1 * 1e3,
            t2 * 1e3,
            t1 / t2
        );
    }

    // 3. Peak memory of the binary on 20 000 baselines.
    std::fs::write(dir.join("big.toml"), spec_text("big", 10, 100, 10)).unwrap();
    let _ = std::fs::remove_dir_all(dir.join("mem"));
    match peak_rss_kb(&["run", "big.toml", "--out", "mem", "--quiet"], &dir) {
        Some(kb) => println!(
            "20 000-baseline modes sweep (release binary): peak RSS {:.1} MB",
            kb as f64 / 1024.0
        ),
        None => println!("20 000-baseline modes sweep: peak RSS not measurable here"),
    }
    // 4. Integrity checks: their share of the main job and of the engine-only sweep.
    println!("integrity checks (measured inside the run; target ≤ 2 % of the wall time):");
    let main_job =
        Spec::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/bo105-gj.toml")).unwrap();
    let s = sweep_summary(&main_job, &standard, 2, &dir.join("main"));
    integrity_line("sweeps/bo105-gj.toml, 21 baselines, 2 threads", &s);
    let resume = {
        let plan = Plan::new(&main_job);
        let mut options = RunOptions::new(dir.join("main"));
        options.threads = 2;
        options.resume = true;
        let t0 = Instant::now();
        let r = run_sweep(&main_job, &plan, &standard, &options, &NoProgress).unwrap();
        assert_eq!(r.skipped, plan.baselines.len());
        (t0.elapsed().as_secs_f64(), r.integrity.survey_s)
    };
    let t0 = Instant::now();
    let v = verify(&dir.join("main").join("bo105-gj")).unwrap();
    let t_verify = t0.elapsed().as_secs_f64();
    assert!(v.problems.is_empty(), "{:?}", v.problems);
    println!(
        "  --resume of the finished main job: {:.1} ms ({:.1} ms checking {} parts) = {:.2} % of the sweep; verify {:.1} ms = {:.2} %",
        resume.0 * 1e3,
        resume.1 * 1e3,
        v.parts(),
        100.0 * resume.0 / s.wall_s,
        t_verify * 1e3,
        100.0 * t_verify / s.wall_s
    );
    let s = sweep_summary(&small, &standard, 2, &dir.join("t2"));
    integrity_line("200 baselines through the blade modes, 2 threads", &s);
    let s = sweep_summary(&big, &NullModes, 1, &dir.join("null"));
    integrity_line(
        "engine only (NullModes: no physics, the worst case), 20 000 baselines, 1 thread",
        &s,
    );
    println!("load average after: {}", load().trim());
    let _ = std::fs::remove_dir_all(&dir);
}
