//! Whole-sweep throughput with cold and warm-started trims (`cargo bench
//! --bench throughput`): a nightly-like grid — both shipped rotors × 0, 40 and
//! 80 kt × GJ ×0.8…1.2 × EI_flap ×0.9/1.1, 48 baselines through the ADS-33
//! metrics (the sensitivities are left out: they cost the same either way) —
//! run with `[analysis] warm_start = false` (every trim from the rigid-blade
//! estimate) and `true` (from the nominal design's trim), on one and two
//! threads, interleaved, median of three runs each. Each run starts from an
//! empty reference cache, so the nominal designs' trims are counted.
use rotorsweep::sweep::*;
use std::time::Instant;

fn spec(warm: bool) -> Spec {
    let text = format!(
        "name = \"throughput\"\nconfigurations = [\"bo105\", \"uh60\"]\nspeeds_kt = [0, 40, 80]\n\
         [design]\ngj_scale = [0.8, 0.9, 1.1, 1.2]\nei_flap_scale = [0.9, 1.1]\n\
         [analysis]\nthrough = \"hq\"\nwarm_start = {warm}\n"
    );
    Spec::parse("throughput.toml", &text, None).unwrap()
}

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    let load = || std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("load average before: {}", load().trim());
    let dir = std::env::temp_dir().join(format!("rotorsweep-throughput-{}", std::process::id()));
    let mut times: std::collections::BTreeMap<(bool, usize), Vec<f64>> = Default::default();
    let mut n = 0;
    for _ in 0..3 {
        for threads in [1, 2] {
            for warm in [false, true] {
                let spec = spec(warm);
                let plan = Plan::new(&spec);
                n = plan.baselines.len();
                let out = dir.join(format!("{warm}-{threads}"));
                let _ = std::fs::remove_dir_all(&out);
                let mut options = RunOptions::new(&out);
                options.threads = threads;
                let analysis = StandardAnalysis::new();
                let t0 = Instant::now();
                let s = run_sweep(&spec, &plan, &analysis, &options, &NoProgress).unwrap();
                assert_eq!(s.ok, n);
                times
                    .entry((warm, threads))
                    .or_default()
                    .push(t0.elapsed().as_secs_f64());
            }
        }
    }
    let median = |v: &Vec<f64>| {
        let mut v = v.clone();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    for threads in [1, 2] {
        let (cold, warm) = (
            median(&times[&(false, threads)]),
            median(&times[&(true, threads)]),
        );
        println!(
            "{n} baselines through hq, {threads} thread(s): cold trims {:.2} baselines/s, warm {:.2} baselines/s → {:.2}×",
            n as f64 / cold,
            n as f64 / warm,
            cold / warm
        );
    }
    let (w1, w2) = (median(&times[&(true, 1)]), median(&times[&(true, 2)]));
    println!("warm starts, 2 threads over 1: {:.2}×", w1 / w2);
    println!("load average after: {}", load().trim());
    let _ = std::fs::remove_dir_all(&dir);
}
