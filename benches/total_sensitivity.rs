//! The cost of the total sensitivities as ratios measured in one run: all
//! total sensitivities (3 properties × every element plus the uniform
//! change, all poles, both ADS-33 axes) against the reference — the
//! baseline's finite-difference linearization + multiblade transform +
//! eigen-analysis + ADS-33 (the trim left out; finite differences so that a
//! faster linearization does not move the reference) — and `fd_retrim` for
//! the same parameter set; with the per-phase split, the exact linearization
//! the pipeline uses, and the wall time with the independent loops on a
//! 2-thread pool, as the sweep runs them; and the smaller requests: every
//! ADS-33 field of both axes, their three metrics (ω_BW, τp, D), D alone.
//! Medians of interleaved repetitions. `cargo bench --bench total_sensitivity [-- CONFIG SPEED_KT ELEMENTS]`
//! (ELEMENTS overrides `blade.elements`; FD_REPS=0 skips fd_retrim).
use rotorsweep::aero::airfoil::load_airfoil;
use rotorsweep::blade::Blade;
use rotorsweep::blade::modes::blade_modes;
use rotorsweep::blade::structure::StiffnessProperty;
use rotorsweep::config::{self, Override};
use rotorsweep::hq::{Axis, HqMetric};
use rotorsweep::independent::{InOrder, Independent};
use rotorsweep::linear::PoleDerivativeKernel;
use rotorsweep::linear::linearize::{
    LinearModel, LinearizationMethod, LinearizeOptions, linearize,
};
use rotorsweep::model::Helicopter;
use rotorsweep::model::aero::Airfoil;
use rotorsweep::sensitivity::DesignParameter;
use rotorsweep::sensitivity::finite_difference::{Baseline, Comparator, fd_derivatives};
use rotorsweep::sensitivity::outputs::{HqSetup, evaluate_outputs, hq_context};
use rotorsweep::sensitivity::total::{TotalMethod, TotalOptions, TotalSensitivity, TotalTimings};
use rotorsweep::sweep::OnPool;
use rotorsweep::trim::{FlightCondition, TrimOptions, TrimSolution, trim};
use std::hint::black_box;
use std::sync::Arc;
use std::time::Instant;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

/// The total sensitivities of `params` at the baseline, the independent
/// loops run by `run`.
fn build<'a>(
    heli: &'a Helicopter,
    condition: FlightCondition,
    sol: &TrimSolution,
    lin: &'a LinearModel,
    params: &[DesignParameter],
    options: TotalOptions,
    run: &impl Independent,
) -> TotalSensitivity<'a> {
    TotalSensitivity::new(
        heli,
        condition,
        TrimOptions::default(),
        sol,
        lin,
        params,
        options,
        run,
    )
    .unwrap()
}

/// The median of one phase over `phases`, in ms.
fn phase_ms(phases: &[TotalTimings], f: fn(&TotalTimings) -> f64) -> f64 {
    let mut v: Vec<f64> = phases.iter().map(f).collect();
    1e3 * median(&mut v)
}

/// The medians of the phases every route pays (the fixed part), in ms: the
/// trim's shape term by the forward duals (shape residuals) or by the
/// outputs' trim adjoints (λᵀR_Φ), whichever the route took.
fn fixed_phases(phases: &[TotalTimings]) -> String {
    let phase = |f| phase_ms(phases, f);
    format!(
        "semi-analytical setup {:.2} ms, mode derivatives {:.2} ms, trim Jacobian {:.2} ms, shape residuals {:.2} ms, λᵀR_Φ {:.2} ms, trim sensitivities {:.2} ms",
        phase(|t| t.semi_analytical_setup),
        phase(|t| t.modes),
        phase(|t| t.trim_jacobian),
        phase(|t| t.shape_residuals),
        phase(|t| t.shape_adjoint),
        phase(|t| t.trim_sensitivities),
    )
}

/// The medians of the adjoint route's phases, in ms: the whole (recordings,
/// the functionals' plan, the passes and λᵀR_Φ) and its recordings and plan.
fn adjoint_phases(phases: &[TotalTimings]) -> String {
    let phase = |f| phase_ms(phases, f);
    format!(
        "adjoint (recordings, plan, passes and λᵀR_Φ) {:.2} ms, of which recordings {:.2} ms and the functionals' plan {:.2} ms",
        phase(|t| t.adjoint),
        phase(|t| t.recording),
        phase(|t| t.functional_plan),
    )
}

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let name = args.first().map_or("bo105", |s| s.as_str());
    let speed: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(80.0);
    let mut overrides = Vec::new();
    if let Some(e) = args.get(2) {
        overrides.push(Override::parse(&format!("blade.elements={e}")).unwrap());
    }
    let mut cfg = config::load(name, &overrides).unwrap();
    cfg.flight.speed_kt = speed;
    let blade = Blade::from_config(&cfg);
    let modes = blade_modes(
        &blade,
        cfg.rotor.omega_rad_s,
        cfg.rotor.reference_collective_deg.to_radians(),
        6,
    )
    .unwrap();
    let airfoil: Arc<dyn Airfoil> =
        Arc::new(load_airfoil(&cfg.blade.airfoil, cfg.source_dir.as_deref()).unwrap());
    let heli = Helicopter::with_modes(&cfg, blade, &modes, Box::new(airfoil.clone())).unwrap();
    let condition = FlightCondition {
        speed_kt: speed,
        climb_rate_m_s: 0.0,
    };
    let sol = trim(&heli, condition, TrimOptions::default()).unwrap();
    let setup = HqSetup {
        axes: vec![Axis::Pitch, Axis::Roll],
        regime: if speed <= 45.0 {
            "hover_low_speed".into()
        } else {
            "forward_flight".into()
        },
        mte: "target_acquisition".into(),
        options: Default::default(),
    };
    let n_el = heli.blade.elements.len();
    let params: Vec<DesignParameter> = StiffnessProperty::ALL
        .iter()
        .flat_map(|p| (0..=n_el).map(|e| DesignParameter::new(*p, e)))
        .collect();
    // five stations of equal element count (the worked optimization's design
    // variables): one span per station and property
    let stations: Vec<DesignParameter> = StiffnessProperty::ALL
        .iter()
        .flat_map(|p| {
            let per = n_el.div_ceil(5);
            (0..n_el.div_ceil(per))
                .map(move |k| DesignParameter::span(*p, k * per + 1, ((k + 1) * per).min(n_el)))
        })
        .collect();
    let opts = LinearizeOptions::default();
    let fd_opts = LinearizeOptions {
        method: LinearizationMethod::FiniteDifference,
        ..opts
    };
    let env = |k: &str, d: usize| {
        std::env::var(k)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(d)
    };
    let (reps, fd_reps) = (env("REPS", 7), env("FD_REPS", 1));
    let (mut t_lin, mut t_out, mut t_total) = (Vec::new(), Vec::new(), Vec::new());
    let mut t_lin_exact = Vec::new();
    let mut t_fd = Vec::new();
    let mut t_parallel = Vec::new();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let mut phases: Vec<TotalTimings> = Vec::new();
    let mut t_outputs = Vec::new();
    let (mut directions, mut evaluations) = (0, 0);
    let options = TotalOptions::default();
    // the two routes of the trim and shape term, and the HQ metrics alone
    let routes = [TotalMethod::Forward, TotalMethod::Adjoint];
    let mut t_route: Vec<Vec<f64>> = vec![Vec::new(); routes.len()];
    let mut t_hq_only = Vec::new();
    let mut hq_route = None;
    // the poles alone on the adjoint route: one pass each
    let mut pole_passes: Vec<f64> = Vec::new();
    let mut pole_count = 0;
    let mut t_stations = Vec::new();
    let mut t_distance = Vec::new();
    let mut t_metrics = Vec::new();
    let mut metrics_route = None;
    let mut distance_phases: Vec<TotalTimings> = Vec::new();
    let mut distance_route = None;
    let (mut t_optimization, mut optimization_phases) = (Vec::new(), Vec::new());
    let mut functionals = 0;
    let mut route_phases: Vec<Vec<TotalTimings>> = vec![Vec::new(); routes.len()];
    let mut chosen = None;
    let mut outputs_count = 0;
    for r in 0..reps {
        let t0 = Instant::now();
        black_box(linearize(&heli, &sol, fd_opts).unwrap());
        let t1 = Instant::now();
        let lin = linearize(&heli, &sol, opts).unwrap();
        t_lin_exact.push(t1.elapsed().as_secs_f64());
        let t1 = Instant::now();
        let eval = evaluate_outputs(&heli, &lin, &setup).unwrap();
        let t2 = Instant::now();
        let total = build(&heli, condition, &sol, &lin, &params, options, &InOrder);
        let t3 = Instant::now();
        let kernel = PoleDerivativeKernel::new(&eval.outputs.poles.eigen);
        let contexts: Vec<_> = eval
            .evaluations
            .iter()
            .map(|e| e.as_ref().map(hq_context))
            .collect();
        outputs_count = rotorsweep::sensitivity::output_count(&kernel, &contexts, None);
        black_box(total.derivatives(&kernel, &contexts).unwrap());
        let t4 = Instant::now();
        t_lin.push((t1 - t0).as_secs_f64());
        t_out.push((t2 - t1).as_secs_f64());
        t_total.push((t4 - t2).as_secs_f64());
        t_outputs.push((t4 - t3).as_secs_f64());
        phases.push(total.timings());
        (directions, evaluations) = (total.direction_count(), total.direction_evaluations);
        // the same with the independent loops on a 2-thread pool, as the
        // sweep runs them (wall time)
        let t6 = Instant::now();
        pool.install(|| {
            let total = build(&heli, condition, &sol, &lin, &params, options, &OnPool);
            black_box(total.derivatives_on(&kernel, &contexts, &OnPool).unwrap());
        });
        t_parallel.push(t6.elapsed().as_secs_f64());
        chosen = total.route();
        // each request's recordings are dropped before the next request is
        // made, as a sweep's baseline drops its own before the next: kept
        // per thread (`ad::kept`), the next one records on them
        drop(total);
        // all parameters, in order, by one route
        let by_route = |method| {
            build(
                &heli,
                condition,
                &sol,
                &lin,
                &params,
                TotalOptions { method, ..options },
                &InOrder,
            )
        };
        for (k, &method) in routes.iter().enumerate() {
            let t7 = Instant::now();
            let t = by_route(method);
            black_box(t.derivatives(&kernel, &contexts).unwrap());
            t_route[k].push(t7.elapsed().as_secs_f64());
            route_phases[k].push(t.timings());
        }
        let t8 = Instant::now();
        let t = build(&heli, condition, &sol, &lin, &params, options, &InOrder);
        black_box(t.hq_derivatives(&kernel, &contexts, &InOrder).unwrap());
        t_hq_only.push(t8.elapsed().as_secs_f64());
        hq_route = t.route();
        drop(t);
        let no_axes: Vec<_> = contexts.iter().map(|_| None).collect();
        pole_count = rotorsweep::sensitivity::output_count(&kernel, &no_axes, None);
        let t = by_route(TotalMethod::Adjoint);
        black_box(t.derivatives(&kernel, &no_axes).unwrap());
        pole_passes.push(t.timings().adjoint / pole_count.max(1) as f64);
        drop(t);
        let t9 = Instant::now();
        let t = build(&heli, condition, &sol, &lin, &stations, options, &InOrder);
        black_box(t.derivatives(&kernel, &contexts).unwrap());
        t_stations.push(t9.elapsed().as_secs_f64());
        drop(t);
        // some metrics of every axis, no pole: the wall time, phases and route
        let none = vec![false; kernel.len()];
        let metrics_alone = |metrics: &[HqMetric]| {
            let request: Vec<_> = contexts.iter().map(|_| Some(metrics.to_vec())).collect();
            let t0 = Instant::now();
            let t = build(&heli, condition, &sol, &lin, &params, options, &InOrder);
            black_box(
                t.derivatives_of_metrics(&kernel, &contexts, &request, Some(&none), &InOrder)
                    .unwrap(),
            );
            (t0.elapsed().as_secs_f64(), t.timings(), t.route())
        };
        // D of every axis alone: one functional per axis on the adjoint route
        functionals = contexts.iter().flatten().count();
        let (time, phases, route) = metrics_alone(&[HqMetric::Distance]);
        t_distance.push(time);
        distance_phases.push(phases);
        distance_route = route;
        // the worked optimization's request (scripts/optimize_rotor.py): the
        // least-damped lag pole and D of both axes
        let lag: Vec<bool> = eval
            .outputs
            .poles
            .poles
            .iter()
            .map(|p| p.label == "rotor.lag1.advancing")
            .collect();
        let request: Vec<_> = contexts
            .iter()
            .map(|_| Some(vec![HqMetric::Distance]))
            .collect();
        let t0 = Instant::now();
        let t = build(&heli, condition, &sol, &lin, &params, options, &InOrder);
        black_box(
            t.derivatives_of_metrics(&kernel, &contexts, &request, Some(&lag), &InOrder)
                .unwrap(),
        );
        t_optimization.push(t0.elapsed().as_secs_f64());
        optimization_phases.push(t.timings());
        drop(t);
        // the three ADS-33 metrics of every axis (bandwidth, phase delay,
        // distance): what "HQ metrics only" names, against the every-field
        // request of `hq_derivatives` above
        let (time, _, route) =
            metrics_alone(&[HqMetric::OmegaBw, HqMetric::TauP, HqMetric::Distance]);
        t_metrics.push(time);
        metrics_route = route;
        if r < fd_reps {
            let base = Baseline {
                config: &cfg,
                heli: &heli,
                modes: &modes,
                trim: &sol,
                poles: &eval.outputs.poles,
                airfoil: airfoil.clone(),
                condition,
                trim_options: TrimOptions::default(),
                linearize_options: opts,
                hq: &setup,
            };
            let t5 = Instant::now();
            for p in &params {
                black_box(fd_derivatives(&base, Comparator::Retrim, *p, 1e-3).unwrap());
            }
            t_fd.push(t5.elapsed().as_secs_f64());
        }
    }
    let lin = median(&mut t_lin);
    let out = median(&mut t_out);
    let total = median(&mut t_total);
    let baseline = lin + out;
    let phase = |f| phase_ms(&phases, f);
    println!(
        "{name} {speed} kt, {n_el} elements, {} parameters, {} poles, 2 axes; medians of {reps} (fd_retrim: {fd_reps})",
        params.len(),
        heli.layout.n_states()
    );
    println!(
        "  reference: finite-difference linearization + MBC {:9.2} ms",
        1e3 * lin
    );
    println!(
        "  reference: eigen + ADS-33                        {:9.2} ms",
        1e3 * out
    );
    println!(
        "  (the exact linearization + MBC the pipeline uses  {:9.2} ms = {:.2} × the finite-difference one)",
        1e3 * median(&mut t_lin_exact),
        median(&mut t_lin_exact) / lin
    );
    println!(
        "  total sensitivities, all parameters {:9.2} ms = {:.2} × the baseline",
        1e3 * total,
        total / baseline
    );
    println!("    {}", fixed_phases(&phases));
    println!(
        "    {directions} exact directions {:.2} ms ({evaluations} dual blade evaluations); outputs {:.2} ms",
        phase(|t| t.directions),
        1e3 * median(&mut t_outputs),
    );
    println!(
        "  the same, loops on 2 threads         {:9.2} ms wall = {:.2} × the baseline",
        1e3 * median(&mut t_parallel),
        median(&mut t_parallel) / baseline
    );
    if !t_fd.is_empty() {
        let fd = median(&mut t_fd);
        println!(
            "  fd_retrim, same parameters          {:9.2} ms = {:.1} × the total sensitivities",
            1e3 * fd,
            fd / total
        );
    }
    for (k, method) in routes.iter().enumerate() {
        let t = median(&mut t_route[k]);
        let mut d: Vec<f64> = route_phases[k]
            .iter()
            .map(|p| p.directions + p.adjoint)
            .collect();
        println!(
            "  route {method:?}: all total sensitivities {:9.2} ms = {:.2} × the baseline (trim and shape term {:.2} ms)",
            1e3 * t,
            t / baseline,
            1e3 * median(&mut d)
        );
    }
    println!("  (the default route chose {chosen:?})");
    // one pass per output against one direction per own parameter
    let per = |k: usize, count: usize| {
        let mut d: Vec<f64> = route_phases[k]
            .iter()
            .map(|p| p.directions + p.adjoint)
            .collect();
        median(&mut d) / count as f64
    };
    let (per_direction, per_pass) = (per(0, directions), median(&mut pole_passes));
    println!(
        "  pass / direction: {:.2} ms per pass (the {pole_count} poles alone, adjoint; all {outputs_count} outputs {:.2} ms each) / {:.2} ms per direction ({directions}) = {:.2}",
        1e3 * per_pass,
        1e3 * per(1, outputs_count),
        1e3 * per_direction,
        per_pass / per_direction
    );
    let hq = median(&mut t_hq_only);
    println!(
        "  HQ metrics only (both axes), all parameters ({hq_route:?}) {:9.2} ms = {:.2} × the baseline",
        1e3 * hq,
        hq / baseline
    );
    let tm = median(&mut t_metrics);
    println!(
        "  ω_BW, τp and D of both axes, all parameters ({metrics_route:?}) {:9.2} ms = {:.2} × the baseline",
        1e3 * tm,
        tm / baseline
    );
    let dt = median(&mut t_distance);
    let mut per_functional: Vec<f64> = distance_phases
        .iter()
        .map(|p| p.adjoint / functionals.max(1) as f64)
        .collect();
    let per_functional = median(&mut per_functional);
    println!(
        "  D of both axes alone, all parameters ({distance_route:?}) {:9.2} ms = {:.2} × the baseline",
        1e3 * dt,
        dt / baseline
    );
    println!(
        "    its phases: {}, {}",
        fixed_phases(&distance_phases),
        adjoint_phases(&distance_phases)
    );
    let to = median(&mut t_optimization);
    println!(
        "  the worked optimization's request (rotor.lag1.advancing and D of both axes) {:9.2} ms = {:.2} × the baseline",
        1e3 * to,
        to / baseline
    );
    println!(
        "    its phases: {}, {}",
        fixed_phases(&optimization_phases),
        adjoint_phases(&optimization_phases)
    );
    println!(
        "  functional / pass: {:.2} ms per functional ({functionals}) / {:.2} ms per output = {:.2}",
        1e3 * per_functional,
        1e3 * per_pass,
        per_functional / per_pass
    );
    let st = median(&mut t_stations);
    println!(
        "  all outputs, {} station spans (5 per property)  {:9.2} ms = {:.2} × the baseline",
        stations.len(),
        1e3 * st,
        st / baseline
    );
}
