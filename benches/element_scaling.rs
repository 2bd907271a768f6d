//! How the cost of one baseline grows with the blade's element count
//! (issue 14's targets: modes at 40 elements at most 3× their cost at 10;
//! trim and linearization at most linear in the element count). BO-105-like
//! rotor at 80 kt, `blade.elements` = 10, 20, 40, one thread, six modes, a
//! cold trim (the rigid-blade start: the warm start would hide the growth),
//! medians of interleaved repetitions.
//! `cargo bench --bench element_scaling [-- CONFIG SPEED_KT]` (REPS, default 15).
use rotorsweep::config::{self, Override};
use rotorsweep::linear::linearize::LinearizeOptions;
use rotorsweep::pipeline::{
    flight_condition, linearize_stage, load_airfoil, model_stage, modes_stage, trim_stage,
};
use rotorsweep::trim::TrimOptions;
use std::hint::black_box;
use std::time::Instant;

const ELEMENTS: [usize; 3] = [10, 20, 40];

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let name = args.first().map_or("bo105", |s| s.as_str());
    let speed: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(80.0);
    let reps: usize = std::env::var("REPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(15);
    let configs: Vec<_> = ELEMENTS
        .iter()
        .map(|e| {
            let o = Override::parse(&format!("blade.elements={e}")).unwrap();
            let mut cfg = config::load(name, &[o]).unwrap();
            cfg.flight.speed_kt = speed;
            cfg
        })
        .collect();
    // per element count: modes, trim, linearization (ms), and trim evaluations
    let mut times = vec![[Vec::new(), Vec::new(), Vec::new()]; ELEMENTS.len()];
    let mut evaluations = vec![0; ELEMENTS.len()];
    let load = || std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("load average before: {}", load().trim());
    for _ in 0..reps {
        for (k, cfg) in configs.iter().enumerate() {
            let airfoil = load_airfoil(cfg).unwrap();
            let t = Instant::now();
            let m = modes_stage(cfg, 6).unwrap();
            times[k][0].push(t.elapsed().as_secs_f64() * 1e3);
            let heli = model_stage(cfg, m.blade, &m.modes, &airfoil).unwrap();
            let t = Instant::now();
            let sol = trim_stage(&heli, flight_condition(cfg), TrimOptions::default()).unwrap();
            times[k][1].push(t.elapsed().as_secs_f64() * 1e3);
            evaluations[k] = sol.evaluations;
            let t = Instant::now();
            black_box(linearize_stage(&heli, &sol, LinearizeOptions::default()).unwrap());
            times[k][2].push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    println!("load average after: {}", load().trim());
    println!("{name} {speed} kt, one thread, medians of {reps} (ms; ratio to 10 elements)");
    let base: Vec<f64> = (0..3).map(|s| median(&times[0][s])).collect();
    for (k, e) in ELEMENTS.iter().enumerate() {
        let m: Vec<f64> = (0..3).map(|s| median(&times[k][s])).collect();
        println!(
            "  {e:>2} elements: modes {:7.2} ({:.2}×)  trim {:7.2} ({:.2}×, {} evaluations)  linearize {:7.2} ({:.2}×)",
            m[0],
            m[0] / base[0],
            m[1],
            m[1] / base[1],
            evaluations[k],
            m[2],
            m[2] / base[2]
        );
    }
}
