//! Benchmarks of the ADS-33 metrics of a 60-state model (random stable A from chosen
//! eigenvalues) and of the per-parameter derivative path.

use divan::Bencher;
use faer::Mat;
use faer::linalg::solvers::DenseSolveCore;
use rotorsweep::hq::*;

fn main() {
    divan::main();
}

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// 60 states: an integrator + lag + 2nd-order Padé core (crossings exist) and 28 lightly
/// damped pairs between 1 and 300 rad/s, in random coordinates T = I + 0.1 R.
fn model60() -> StateSpace {
    let mut rng = Rng(2024);
    let n = 60;
    let mut a = Mat::<f64>::zeros(n, n);
    // Core: s(0.1s+1)(1 + 0.025 s + τ²/12 s²) companion (4 states).
    let tau: f64 = 0.05;
    let den = [
        0.0,
        1.0,
        0.1 + tau / 2.0,
        0.1 * tau / 2.0 + tau * tau / 12.0,
        0.1 * tau * tau / 12.0,
    ];
    let num = [1.0, -tau / 2.0, tau * tau / 12.0];
    let lead = den[4];
    for i in 0..3 {
        a[(i, i + 1)] = 1.0;
    }
    for j in 0..4 {
        a[(3, j)] = -den[j] / lead;
    }
    let mut b = Mat::<f64>::zeros(n, 4);
    let mut c = Mat::<f64>::zeros(6, n);
    b[(3, 0)] = 1.0;
    for j in 0..3 {
        c[(0, j)] = num[j] / lead;
    }
    for k in 0..28 {
        let w = 10f64.powf(2.5 * k as f64 / 27.0);
        let z = 0.02 + 0.3 * (rng.next() + 1.0);
        let i = 4 + 2 * k;
        a[(i, i)] = -z * w;
        a[(i, i + 1)] = w;
        a[(i + 1, i)] = -w;
        a[(i + 1, i + 1)] = -z * w;
        b[(i, 0)] = 0.02 * rng.next();
        c[(0, i + 1)] = 0.02 * rng.next();
    }
    let t = Mat::<f64>::identity(n, n)
        + Mat::from_fn(n, n, |_, _| 0.1 * rng.next() / (n as f64).sqrt());
    let ti = t.partial_piv_lu().inverse();
    StateSpace::new(&t * &a * &ti, &t * &b, &c * &ti, Mat::zeros(6, 4)).unwrap()
}

#[divan::bench(sample_count = 30)]
fn metrics_60_states(bencher: Bencher) {
    let model = model60();
    bencher.bench(|| {
        let ch = ChannelModel::new(&model, 0, 0, &ModalOptions::default()).unwrap();
        hq_metrics(&ch, ResponseType::Rate, &HqOptions::default())
    });
}

/// One channel of a model decomposed once (`ModalStateSpace`): the per-channel cost when
/// several channels share A.
#[divan::bench(sample_count = 30)]
fn metrics_60_states_shared_decomposition(bencher: Bencher) {
    let model = ModalStateSpace::new(model60(), &ModalOptions::default()).unwrap();
    bencher.bench(|| {
        let ch = model.channel(0, 0).unwrap();
        hq_metrics(&ch, ResponseType::Rate, &HqOptions::default())
    });
}

#[divan::bench(sample_count = 30)]
fn metrics_60_states_direct_lu(bencher: Bencher) {
    let model = model60();
    let opts = ModalOptions {
        force_direct: true,
        ..Default::default()
    };
    bencher.bench(|| {
        let ch = ChannelModel::new(&model, 0, 0, &opts).unwrap();
        hq_metrics(&ch, ResponseType::Rate, &HqOptions::default())
    });
}

#[divan::bench(sample_count = 30)]
fn sensitivity_context_60_states(bencher: Bencher) {
    let model = model60();
    let ch = ChannelModel::new(&model, 0, 0, &ModalOptions::default()).unwrap();
    let m = hq_metrics(&ch, ResponseType::Rate, &HqOptions::default());
    bencher.bench(|| HqSensitivityContext::new(&ch, &m, None));
}

#[divan::bench(sample_count = 100)]
fn derivatives_one_parameter_60_states(bencher: Bencher) {
    let model = model60();
    let ch = ChannelModel::new(&model, 0, 0, &ModalOptions::default()).unwrap();
    let m = hq_metrics(&ch, ResponseType::Rate, &HqOptions::default());
    let ctx = HqSensitivityContext::new(&ch, &m, None);
    let mut rng = Rng(7);
    let da = Mat::from_fn(60, 60, |_, _| rng.next());
    let db = Mat::from_fn(60, 4, |_, _| rng.next());
    bencher.bench(|| ctx.derivatives(da.as_ref(), db.as_ref()));
}
