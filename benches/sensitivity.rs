//! The cost of the sensitivities as a ratio, measured in one run (issue 6):
//! all semi-analytical sensitivities (3 properties × every element plus the
//! uniform change, all poles, both ADS-33 axes) against the baseline's
//! linearization + multiblade transform + eigen-analysis + ADS-33, and
//! `fd_no_retrim` for the same parameter set. The phases are interleaved
//! repetition by repetition so machine noise hits them alike; medians are
//! reported. `cargo bench --bench sensitivity [-- CONFIG SPEED_KT]`.
use rotorsweep::blade::structure::StiffnessProperty;
use rotorsweep::config;
use rotorsweep::linear::PoleDerivativeKernel;
use rotorsweep::pipeline::{
    BaselinePipeline, ModelStage, PipelineOptions, Stage, flight_condition, linearize_stage,
};
use rotorsweep::sensitivity::finite_difference::{Baseline, Comparator, fd_derivatives};
use rotorsweep::sensitivity::outputs::{evaluate_outputs, hq_context};
use rotorsweep::sensitivity::{DesignParameter, SemiAnalytical};
use std::hint::black_box;
use std::time::Instant;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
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
    let mut cfg = config::load(name, &[]).unwrap();
    cfg.flight.speed_kt = speed;
    // the sweep's baseline: the pipeline's stages with its default options
    let options = PipelineOptions::default();
    let mut run = BaselinePipeline::new(options.clone())
        .run(&cfg, Stage::Trim)
        .unwrap();
    let ModelStage { heli, airfoil } = run.model.take().unwrap();
    let modes = run.modes.take().unwrap().modes;
    let sol = run.trim.take().unwrap();
    let condition = flight_condition(&cfg);
    let setup = options.hq.setup(speed);
    let n_el = heli.blade.elements.len();
    let params: Vec<DesignParameter> = StiffnessProperty::ALL
        .iter()
        .flat_map(|p| (0..=n_el).map(|e| DesignParameter::new(*p, e)))
        .collect();
    let opts = options.linearize;
    if let Some(n) = std::env::var("SEMI_ONLY")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    {
        // profiling aid: the semi-analytical step alone, n times
        let lin = linearize_stage(&heli, &sol, opts).unwrap();
        let eval = evaluate_outputs(&heli, &lin, &setup).unwrap();
        for _ in 0..n {
            let sa = SemiAnalytical::new(&heli, &sol, &lin);
            let kernel = PoleDerivativeKernel::new(&eval.outputs.poles.eigen);
            let contexts: Vec<_> = eval
                .evaluations
                .iter()
                .map(|e| e.as_ref().map(hq_context))
                .collect();
            black_box(sa.all_derivatives(&params, &kernel, &contexts).unwrap());
        }
        return;
    }
    let reps: usize = std::env::var("REPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(21);
    let fd_reps = std::env::var("FD_REPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3);
    let (mut t_lin, mut t_out, mut t_semi) = (Vec::new(), Vec::new(), Vec::new());
    // the semi-analytical phases: SemiAnalytical::new, pole kernel, HQ contexts, all_derivatives
    let mut t_phase: [Vec<f64>; 4] = Default::default();
    let mut t_fd = Vec::new();
    for r in 0..reps {
        let t0 = Instant::now();
        let lin = linearize_stage(&heli, &sol, opts).unwrap();
        let t1 = Instant::now();
        let eval = evaluate_outputs(&heli, &lin, &setup).unwrap();
        let t2 = Instant::now();
        let sa = SemiAnalytical::new(&heli, &sol, &lin);
        let ts = Instant::now();
        let kernel = PoleDerivativeKernel::new(&eval.outputs.poles.eigen);
        let tk = Instant::now();
        let contexts: Vec<_> = eval
            .evaluations
            .iter()
            .map(|e| e.as_ref().map(hq_context))
            .collect();
        let ta = Instant::now();
        let all = sa.all_derivatives(&params, &kernel, &contexts).unwrap();
        black_box(&all);
        let t3 = Instant::now();
        for (v, (a, b)) in t_phase
            .iter_mut()
            .zip([(t2, ts), (ts, tk), (tk, ta), (ta, t3)])
        {
            v.push((b - a).as_secs_f64());
        }
        if r == 0 {
            for e in eval.evaluations.iter().flatten() {
                eprintln!(
                    "  channel: {:?}, cond(V) {:.3e}",
                    e.evaluation.model.method(),
                    e.evaluation.model.eigenvector_condition()
                );
            }
            let tb = Instant::now();
            for p in &params {
                black_box(sa.state_space_derivative(*p));
            }
            eprintln!(
                "  (for comparison: the explicit ∂A, ∂B of all parameters take {:.2} ms, not needed by all_derivatives)",
                1e3 * tb.elapsed().as_secs_f64()
            );
        }
        t_lin.push((t1 - t0).as_secs_f64());
        t_out.push((t2 - t1).as_secs_f64());
        t_semi.push((t3 - t2).as_secs_f64());
        if r < fd_reps {
            let base = Baseline {
                config: &cfg,
                heli: &heli,
                modes: &modes,
                trim: &sol,
                poles: &eval.outputs.poles,
                airfoil: airfoil.clone(),
                condition,
                trim_options: options.trim,
                linearize_options: opts,
                hq: &setup,
            };
            let t4 = Instant::now();
            for p in &params {
                black_box(fd_derivatives(&base, Comparator::NoRetrim, *p, 1e-4).unwrap());
            }
            t_fd.push(t4.elapsed().as_secs_f64());
        }
    }
    let lin = median(&mut t_lin);
    let out = median(&mut t_out);
    let semi = median(&mut t_semi);
    let fd = if t_fd.is_empty() {
        f64::NAN
    } else {
        median(&mut t_fd)
    };
    let baseline = lin + out;
    let phase: Vec<f64> = t_phase.iter_mut().map(|v| 1e3 * median(v)).collect();
    println!(
        "{name} {speed} kt, {} parameters (3 properties × {n_el} elements + 3 uniform), {} poles, 2 axes; medians of {reps} (fd: {fd_reps}) interleaved repetitions",
        params.len(),
        heli.layout.n_states()
    );
    println!(
        "  linearization + multiblade transform  {:8.2} ms",
        1e3 * lin
    );
    println!(
        "  eigen-analysis + ADS-33 (both axes)   {:8.2} ms",
        1e3 * out
    );
    println!(
        "  baseline total                        {:8.2} ms",
        1e3 * baseline
    );
    println!(
        "  semi-analytical, all parameters       {:8.2} ms  = {:.1} % of the baseline ({:.3} ms per parameter)",
        1e3 * semi,
        100.0 * semi / baseline,
        1e3 * semi / params.len() as f64
    );
    println!(
        "    of which SemiAnalytical::new {:.3} ms, pole kernel {:.3} ms, HQ contexts {:.3} ms, all_derivatives {:.3} ms (medians)",
        phase[0], phase[1], phase[2], phase[3]
    );
    println!(
        "  fd_no_retrim, all parameters          {:8.2} ms  = {:.1} × the baseline",
        1e3 * fd,
        fd / baseline
    );
}
