//! Benchmarks of the coupled model: one residual evaluation of the whole
//! helicopter, one full trim of each shipped configuration at 0 and 80 kt,
//! and the linear-model chain of `bo105` at 80 kt, per phase and whole:
//! - `linearize_rotating_frame` (rotating-frame Jacobians at N_ψ = 8, with the
//!   blade-relabelling / heading / tail-rotor shortcuts; exact by dual numbers
//!   and by finite differences) and
//!   `linearize_rotating_reference` (every column at every azimuth, the
//!   former method, for comparison);
//! - `multiblade_average` (Eq. 13-14 average of the 8 rotating-frame models);
//! - `eigen_analysis` (`Poles::new`: left/right eigenvectors, labels);
//! - `ads33_both_axes` (pitch and roll by `hq::evaluate_channel`, each
//!   decomposing A itself) and `ads33_shared` (`hq::evaluate_axes` on the
//!   poles' eigen-decomposition, as the sweep does);
//! - `chain`: the pipeline's linear stage (linearize with the multiblade transform,
//!   `Poles::new`) and hq stage, the per-baseline linear-model cost of a sweep.
//!
//! `cargo bench --bench model` (all), `cargo bench --bench model -- chain`,
//! or e.g. `-- linearize multiblade eigen ads33 chain` for the chain phases.
use divan::{Bencher, black_box};
use rotorsweep::config;
use rotorsweep::hq::{
    Axis, EvaluationOptions, ResponseType, attitude_channel, attitude_model, evaluate_axes,
    evaluate_channel,
};
use rotorsweep::linear::linearize::{
    LinearizationMethod, LinearizeOptions, linearize_rotating, linearize_rotating_reference,
};
use rotorsweep::linear::{Frame, Poles, multiblade_transform};
use rotorsweep::model::Helicopter;
use rotorsweep::pipeline::{
    PipelineOptions, hq_stage, linear_stage, linearize_stage, load_airfoil, model_stage,
    modes_stage, trim_stage,
};
use rotorsweep::trim::{FlightCondition, TrimSolution, periodic_state};

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    divan::main();
}

/// The pipeline's modes and model stages with its default options.
fn helicopter(name: &str) -> Helicopter {
    let cfg = config::load(name, &[]).unwrap();
    let m = modes_stage(&cfg, PipelineOptions::default().modes).unwrap();
    model_stage(&cfg, m.blade, &m.modes, &load_airfoil(&cfg).unwrap()).unwrap()
}

/// The pipeline's trim stage in level flight at `v` kt.
fn trimmed(h: &Helicopter, v: f64) -> TrimSolution {
    let condition = FlightCondition {
        speed_kt: v,
        climb_rate_m_s: 0.0,
    };
    trim_stage(h, condition, PipelineOptions::default().trim).unwrap()
}

#[divan::bench(args = ["bo105", "uh60"])]
fn residual_evaluation(b: Bencher, name: &str) {
    let h = helicopter(name);
    let s = trimmed(&h, 80.0);
    let (x, xd, u) = periodic_state(&h, &s, 0.3);
    let mut ws = h.workspace();
    let mut f = vec![0.0; x.len()];
    b.bench_local(|| h.residual(black_box(&x), &xd, &u, 0.3, &mut ws, &mut f));
}

#[divan::bench(args = [("bo105", 0.0), ("bo105", 80.0), ("uh60", 0.0), ("uh60", 80.0)], sample_count = 20)]
fn full_trim(b: Bencher, (name, v): (&str, f64)) {
    let h = helicopter(name);
    let s = trimmed(&h, v);
    eprintln!(
        "{name} {v} kt: {} residual evaluations, {} iterations",
        s.evaluations, s.iterations
    );
    b.bench(|| trimmed(black_box(&h), v));
}

/// The rotating-frame Jacobians by each method (`exact`: dual numbers, the
/// default; `finite_difference`: central differences): their ratio is the
/// exact linearization's cost.
#[divan::bench(args = [("bo105", "exact"), ("bo105", "finite_difference"), ("uh60", "exact"), ("uh60", "finite_difference")], sample_count = 20)]
fn linearize_rotating_frame(b: Bencher, (name, method): (&str, &str)) {
    let h = helicopter(name);
    let s = trimmed(&h, 80.0);
    let options = LinearizeOptions {
        method: LinearizationMethod::from_name(method).unwrap(),
        ..LinearizeOptions::default()
    };
    b.bench(|| linearize_rotating(&h, &s, options).unwrap());
}

#[divan::bench(args = ["bo105"], sample_count = 10)]
fn linearize_rotating_reference_frame(b: Bencher, name: &str) {
    let h = helicopter(name);
    let s = trimmed(&h, 80.0);
    b.bench(|| linearize_rotating_reference(&h, &s, LinearizeOptions::default()).unwrap());
}

#[divan::bench(args = ["bo105"], sample_count = 50)]
fn multiblade_average(b: Bencher, name: &str) {
    let h = helicopter(name);
    let s = trimmed(&h, 80.0);
    let r = linearize_rotating(&h, &s, LinearizeOptions::default()).unwrap();
    b.bench(|| multiblade_transform(&r.a, &r.b, &r.azimuths, h.omega, &h.layout).unwrap());
}

#[divan::bench(args = ["bo105"], sample_count = 50)]
fn eigen_analysis(b: Bencher, name: &str) {
    let h = helicopter(name);
    let s = trimmed(&h, 80.0);
    let lin = linearize_stage(&h, &s, LinearizeOptions::default()).unwrap();
    b.bench(|| Poles::new(lin.a.as_ref(), &h.layout, Frame::Multiblade, h.omega).unwrap());
}

#[divan::bench(args = ["bo105"], sample_count = 50)]
fn ads33_both_axes(b: Bencher, name: &str) {
    let h = helicopter(name);
    let s = trimmed(&h, 80.0);
    let lin = linearize_stage(&h, &s, LinearizeOptions::default()).unwrap();
    let ss = attitude_model(&lin.a, &lin.b).unwrap();
    let opts = ads33_options();
    b.bench(|| {
        for axis in [Axis::Pitch, Axis::Roll] {
            let (input, output) = attitude_channel(axis);
            black_box(
                evaluate_channel(
                    &ss,
                    input,
                    output,
                    ResponseType::Rate,
                    axis,
                    "forward_flight",
                    Some("target_acquisition"),
                    &opts,
                )
                .unwrap(),
            );
        }
    });
}

/// The ADS-33 options of these benches (the sweep's defaults).
fn ads33_options() -> EvaluationOptions {
    EvaluationOptions::default()
}

#[divan::bench(args = ["bo105"], sample_count = 50)]
fn ads33_shared(b: Bencher, name: &str) {
    let h = helicopter(name);
    let s = trimmed(&h, 80.0);
    let lin = linearize_stage(&h, &s, LinearizeOptions::default()).unwrap();
    let poles = Poles::new(lin.a.as_ref(), &h.layout, Frame::Multiblade, h.omega).unwrap();
    let opts = ads33_options();
    b.bench(|| {
        evaluate_axes(
            &poles.eigen,
            &lin.a,
            &lin.b,
            &[Axis::Pitch, Axis::Roll],
            ResponseType::Rate,
            "forward_flight",
            Some("target_acquisition"),
            &opts,
        )
        .unwrap()
    });
}

#[divan::bench(args = ["bo105"], sample_count = 30)]
fn chain(b: Bencher, name: &str) {
    let h = helicopter(name);
    let s = trimmed(&h, 80.0);
    let options = PipelineOptions::default();
    let setup = options.hq.setup(80.0);
    b.bench(|| {
        let linear = linear_stage(&h, &s, options.linearize).unwrap();
        let hq = hq_stage(&linear.lin, &linear.poles.eigen, &setup).unwrap();
        (linear, hq)
    });
}
