//! Fixtures shared by the integration tests and the benchmarks: the paper's
//! Table 2 string and a short string, and a representative "whirling" state.
//! Not part of the modelling API.

use crate::model::state::*;
use crate::model::{GridRefinement, GridSpec, Hole, Model, SectionSpec, StabilizerSpec};

fn section(length: f64, od: f64, id: f64, e: f64, h: f64) -> SectionSpec {
    SectionSpec { length, od, id, eccentricity_ratio: e, element_length: h }
}

/// Table 2 of the paper (drill pipe #1, #2, collar, 0.25 m full-gauge bit),
/// 5 m elements in the pipe, 1 m in the collar.
pub fn table2_spec(stabilizer: Option<StabilizerSpec>) -> GridSpec {
    GridSpec {
        sections: vec![
            section(6800.0, 0.1492, 0.127, 0.003, 5.0),
            section(2980.0, 0.1270, 0.109, 0.003, 5.0),
            section(220.0, 0.1778, 0.0714, 0.013, 1.0),
            section(0.25, 0.2413, 0.0, 0.013, 0.25),
        ],
        stabilizers: stabilizer.into_iter().collect(),
        refinement: GridRefinement::default(),
        hole: Hole::default(),
        hole_intervals: vec![],
        survey: vec![],
    }
}

/// A short string: `pipe` m of drill pipe #2 over `collar` m of collar and the bit.
pub fn short_spec(pipe: f64, collar: f64) -> GridSpec {
    let mut s = table2_spec(None);
    s.sections = vec![
        section(pipe, 0.1270, 0.109, 0.003, 5.0),
        section(collar, 0.1778, 0.0714, 0.013, 1.0),
        section(0.25, 0.2413, 0.0, 0.013, 0.25),
    ];
    s
}

/// The static initial state, spun at 100 rpm, with the lower 200 m bowed
/// sideways so that part of the BHA presses into the wall (some nodes slide,
/// some roll) and a little lateral velocity and curvature everywhere: the
/// work of a right-hand-side evaluation in a whirling run.
pub fn whirling_state(model: &Model) -> Vec<f64> {
    let mut y = model.initial_state();
    let n = model.n_elements();
    let s = &model.grid.s_nodes;
    let l = model.grid.length();
    for (i, s_i) in s.iter().enumerate().take(n + 1) {
        let o = node_offset(i);
        y[o + OMEGA + 2] = 10.47;
        let above_bit = l - s_i;
        if above_bit > 1.0 && above_bit < 200.0 {
            let shape = (std::f64::consts::PI * above_bit / 200.0).sin();
            y[o + X] = 0.034 * shape;
            y[o + X + 1] = 0.004 * shape;
            y[o + V] = if i % 2 == 0 { 0.3 } else { 0.0 };
            y[o + V + 1] = 0.05 * shape;
        }
    }
    for j in 0..n {
        let e = elem_offset(j);
        y[e + KAPPA] = 1e-4 * ((j as f64) * 0.1).sin();
        y[e + KAPPA + 1] = 1e-4 * ((j as f64) * 0.13).cos();
        y[e + KAPPA + 2] = -1e-4;
    }
    y
}
