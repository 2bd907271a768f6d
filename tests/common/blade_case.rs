//! The differentiation case shared by the differentiation bench and the tape
//! tests (included with `#[path]`): the real blade contribution
//! (`Helicopter::contribution_of`, BO-105 trimmed at 80 kt, blade 1 at
//! ψ = 0.3 rad) with the 38 inputs it reads — its modal positions, rates and
//! accelerations, the body's velocity, rates, attitude and accelerations, the
//! inflow and the controls.
#![allow(dead_code)]

use rotorsweep::ad::Scalar;
use rotorsweep::config;
use rotorsweep::model::{Helicopter, ModelWorkspace};
use rotorsweep::pipeline::{PipelineOptions, load_airfoil, model_stage, modes_stage, trim_stage};
use rotorsweep::trim::{FlightCondition, periodic_state};

pub const PSI: f64 = 0.3;

pub struct Case {
    pub heli: Helicopter,
    pub x: Vec<f64>,
    pub xd: Vec<f64>,
    pub u: [f64; 4],
    /// The inputs blade 1's contribution reads: (in ẋ?, index) of x / ẋ, or u.
    pub inputs: Vec<Input>,
}

#[derive(Clone, Copy)]
pub enum Input {
    State(usize),
    Rate(usize),
    Control(usize),
}

pub fn case() -> Case {
    let cfg = config::load("bo105", &[]).unwrap();
    let opts = PipelineOptions::default();
    let m = modes_stage(&cfg, opts.modes).unwrap();
    let heli = model_stage(&cfg, m.blade, &m.modes, &load_airfoil(&cfg).unwrap()).unwrap();
    let cond = FlightCondition {
        speed_kt: 80.0,
        climb_rate_m_s: 0.0,
    };
    let sol = trim_stage(&heli, cond, opts.trim).unwrap();
    let (x, xd, u) = periodic_state(&heli, &sol, PSI);
    let lay = &heli.layout;
    let mut inputs: Vec<Input> = (0..12).filter(|&i| i != 8).map(Input::State).collect();
    inputs.extend((0..6).map(Input::Rate));
    for j in 0..lay.n_modes() {
        inputs.push(Input::State(lay.blade_position(0, j)));
        inputs.push(Input::State(lay.blade_rate(0, j)));
        inputs.push(Input::Rate(lay.blade_rate(0, j)));
    }
    inputs.extend((0..3).map(Input::Control));
    Case {
        heli,
        x,
        xd,
        u,
        inputs,
    }
}

/// The case's state with input k seeded by `seed(k, value)`.
pub fn lifted<S: Scalar>(
    c: &Case,
    mut seed: impl FnMut(usize, f64) -> S,
) -> (Vec<S>, Vec<S>, [S; 4]) {
    let mut x: Vec<S> = c.x.iter().map(|v| S::constant(*v)).collect();
    let mut xd: Vec<S> = c.xd.iter().map(|v| S::constant(*v)).collect();
    let mut u: [S; 4] = c.u.map(S::constant);
    for (k, input) in c.inputs.iter().enumerate() {
        match *input {
            Input::State(i) => x[i] = seed(k, c.x[i]),
            Input::Rate(i) => xd[i] = seed(k, c.xd[i]),
            Input::Control(i) => u[i] = seed(k, c.u[i]),
        }
    }
    (x, xd, u)
}

/// One scalar output of the contribution: its first modal residual plus the
/// vertical force on the body.
pub fn contribution<S: Scalar>(
    c: &Case,
    x: &[S],
    xd: &[S],
    u: &[S; 4],
    ws: &mut ModelWorkspace<S>,
) -> S {
    let b = c.heli.contribution_of(x, xd, u, PSI, 0, ws);
    b.modal[0] + b.on_body.force[2]
}
