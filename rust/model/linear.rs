//! The stiff linear part L of the right-hand side, for implicit–explicit
//! time stepping (f(y) = L·y + N(y), L implicit).
//!
//! L is the Jacobian of the model's own right-hand side with respect to the
//! (v, Ω, κ, Γ) unknowns at the static initial state of the vertical hole
//! (model.md §5: straight, at rest, with the axial prestress Γ_z = F_z/ES of buoyed weight and WOB),
//! with contact, friction, fluid torque, eccentric load, bit torque and rotary
//! speed switched off. It therefore holds exactly the terms of Eqs. 4a–4l
//! that are linear about that state: the Timoshenko wave operator, the
//! Kelvin–Voigt damping (Eqs. 5–6) and the prestress couplings ω×F, Γ×F.
//! Quaternions and positions have zero rows and columns (they stay explicit).
//!
//! About the straight state L splits into four independent chains along the
//! string, each coupling a station only to its two neighbours: axial
//! (v_z, Γ_z), torsion (Ω_z, κ_z) and the two bending planes (v_x, Ω_y, κ_y,
//! Γ_x) and (v_y, Ω_x, κ_x, Γ_y). Their entries are computed by central
//! differences of [`Model::eval`] with the stations coloured modulo 3 (a
//! perturbation of station k reaches only the rows of stations k−1, k, k+1),
//! so 72 evaluations give all of L. The right-hand side is at most quadratic
//! in these unknowns except for small cubic couple terms, so the differences
//! are exact up to round-off and O(ε²) relative errors.

use super::rhs::Model;
use super::state::*;
use crate::integrate::{Chain, ChainOperator, ABSENT};

/// Offsets inside a station of the unknowns of each chain; node unknowns
/// first, element unknowns after (absent at the bit station). Order: axial,
/// bending plane x, torsion, bending plane y, so that the two halves a
/// parallel split makes carry equal work (one 4-component chain each).
pub const CHAINS: [&[usize]; 4] = [
    &[V + 2, NODE_DOF + GAMMA + 2],
    &[V, OMEGA + 1, NODE_DOF + KAPPA + 1, NODE_DOF + GAMMA],
    &[OMEGA + 2, NODE_DOF + KAPPA + 2],
    &[V + 1, OMEGA, NODE_DOF + KAPPA, NODE_DOF + GAMMA + 1],
];
/// Index in [`CHAINS`] of the axial and torsion chains.
pub const AXIAL_CHAIN: usize = 0;
pub const TORSION_CHAIN: usize = 2;

/// Perturbation size per unknown for the central differences, in its SI
/// unit: small against any physical value, large against round-off.
fn step_of(offset: usize) -> f64 {
    match offset {
        o if o < OMEGA => 1e-6,            // v, m/s
        o if o < Q => 1e-6,                // Ω, rad/s
        o if o < NODE_DOF + GAMMA => 1e-8, // κ, 1/m
        _ => 1e-9,                         // Γ
    }
}

impl Model {
    /// The stiff linear part L of the right-hand side (see the module docs), 1/s.
    pub fn linear_operator(&self) -> ChainOperator {
        let n = self.n_elements();
        let dim = state_len(n);
        let mut reference = self.clone();
        reference.params = self.params.linear_reference();
        // Always about the straight string: in a deviated hole the body-frame
        // operator differs only by the prestress couplings of a weaker axial
        // load and the hole's small curvature, which stay in the explicit
        // remainder N = f − L·y.
        reference.grid.hole = None;
        reference.settle_damping = 0.0;
        let y0 = reference.initial_state();
        let exists = |station: usize, off: usize| station < n || off < NODE_DOF;
        let mut chains: Vec<Chain> = CHAINS
            .iter()
            .map(|slots| {
                let index = (0..=n)
                    .flat_map(|k| {
                        slots.iter().map(move |&off| if exists(k, off) { node_offset(k) + off } else { ABSENT })
                    })
                    .collect();
                Chain::zeros(slots.len(), index)
            })
            .collect();
        let (mut y, mut fp, mut fm) = (y0.clone(), vec![0.0; dim], vec![0.0; dim]);
        for (ci, slots) in CHAINS.iter().enumerate() {
            for (col, &off) in slots.iter().enumerate() {
                let eps = step_of(off);
                for colour in 0..3 {
                    let perturbed = (colour..=n).step_by(3).filter(|&k| exists(k, off));
                    let set = |y: &mut Vec<f64>, sign: f64| {
                        for k in (colour..=n).step_by(3).filter(|&k| exists(k, off)) {
                            y[node_offset(k) + off] = y0[node_offset(k) + off] + sign * eps;
                        }
                    };
                    set(&mut y, 1.0);
                    reference.eval(0.0, &y, &mut fp);
                    set(&mut y, -1.0);
                    reference.eval(0.0, &y, &mut fm);
                    set(&mut y, 0.0);
                    let chain = &mut chains[ci];
                    for k in perturbed {
                        // Rows of stations k−1 (upper block), k (diagonal), k+1 (lower).
                        for (part, row_station) in [(2, k.wrapping_sub(1)), (1, k), (0, k + 1)] {
                            if row_station > n {
                                continue;
                            }
                            for (row, &roff) in slots.iter().enumerate() {
                                if !exists(row_station, roff) {
                                    continue;
                                }
                                let i = node_offset(row_station) + roff;
                                *chain.entry(part, row_station, row, col) = (fp[i] - fm[i]) / (2.0 * eps);
                            }
                        }
                    }
                }
            }
        }
        ChainOperator::new(dim, chains)
    }
}
