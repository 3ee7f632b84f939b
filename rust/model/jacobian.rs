//! The sparse Jacobian ∂f/∂y of the full right-hand side at any state, for
//! linear stability and modal analysis (docs/modal.md).
//!
//! A perturbation of station k (node k and element k) reaches only the rows
//! of stations k−1, k and k+1 (model.md §2: elements couple two nodes, nodes
//! two elements; every load is local to its node), so the columns are
//! coloured by (station mod 3, offset in the station): 3 × 19 = 57 colours,
//! each taken by one central difference, 114 evaluations in all. The
//! linearisation is exact up to O(h²) in the perturbation h of each unknown
//! and round-off of order ε|f|/h; h per field as for the IMEX operator.

use super::rhs::Model;
use super::state::*;

/// A sparse matrix as (row, column, value) triplets, rows and columns in the
/// state's layout (`state::node_offset`, `state::elem_offset`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Triplets {
    pub rows: Vec<usize>,
    pub cols: Vec<usize>,
    pub vals: Vec<f64>,
}

/// Perturbation of an unknown at `offset` in its station, in its SI unit:
/// small against physical values, large against round-off.
fn step_of(offset: usize) -> f64 {
    match offset {
        o if o < OMEGA => 1e-6,            // v, m/s
        o if o < Q => 1e-6,                // Ω, rad/s
        o if o < X => 1e-7,                // q
        o if o < NODE_DOF => 1e-6,         // X, m
        o if o < NODE_DOF + GAMMA => 1e-8, // κ, 1/m
        _ => 1e-9,                         // Γ
    }
}

impl Model {
    /// ∂f/∂y at time `t` (s) and state `y`, 1/s in the units of each pair of
    /// unknowns; entries that are exactly zero are left out.
    pub fn jacobian(&mut self, t: f64, y: &[f64]) -> Triplets {
        let n = self.n_elements();
        let dim = state_len(n);
        assert_eq!(y.len(), dim, "state of the wrong length");
        let exists = |station: usize, off: usize| station < n || off < NODE_DOF;
        let (mut yp, mut fp, mut fm) = (y.to_vec(), vec![0.0; dim], vec![0.0; dim]);
        let mut out = Triplets::default();
        for off in 0..STATION {
            let h = step_of(off);
            for colour in 0..3 {
                let columns: Vec<usize> = (colour..=n).step_by(3).filter(|&k| exists(k, off)).collect();
                if columns.is_empty() {
                    continue;
                }
                for sign in [1.0, -1.0] {
                    for &k in &columns {
                        let c = node_offset(k) + off;
                        yp[c] = y[c] + sign * h;
                    }
                    self.eval(t, &yp, if sign > 0.0 { &mut fp } else { &mut fm });
                }
                for &k in &columns {
                    let c = node_offset(k) + off;
                    yp[c] = y[c];
                    for row_station in k.saturating_sub(1)..=(k + 1).min(n) {
                        for roff in 0..STATION {
                            if !exists(row_station, roff) {
                                continue;
                            }
                            let r = node_offset(row_station) + roff;
                            let d = (fp[r] - fm[r]) / (2.0 * h);
                            if d != 0.0 {
                                out.rows.push(r);
                                out.cols.push(c);
                                out.vals.push(d);
                            }
                        }
                    }
                }
            }
        }
        // The differences leave the last evaluation's diagnostics behind:
        // restore those of the state itself.
        self.eval(t, y, &mut fp);
        out
    }
}
