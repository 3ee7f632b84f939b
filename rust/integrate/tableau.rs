//! The ARK3(2)4L[2]SA method of Kennedy & Carpenter, *Appl. Numer. Math.*
//! 44 (2003) 139–181 (Table 5 of their appendix) for y' = L·y + N(y): its
//! tableaux, its step-size controller and ladder, and one trial step
//! ([`Stages::trial`]) on the whole state or on a window's span of it. The
//! steppers are [`super::ArkImex`] (the whole state) and its multirate
//! windows (`super::multirate`).

use super::chains::{ChainOperator, Factorization};
use super::control::Controller;
use super::vecops::CHUNK;
use rayon::prelude::*;
use std::ops::Range;

pub(super) const GAMMA: f64 = 1767732205903.0 / 4055673282236.0;
/// Explicit tableau A^E (strictly lower).
pub(super) const AE: [[f64; 4]; 4] = [
    [0.0; 4],
    [1767732205903.0 / 2027836641118.0, 0.0, 0.0, 0.0],
    [5535828885825.0 / 10492691773637.0, 788022342437.0 / 10882634858940.0, 0.0, 0.0],
    [6485989280629.0 / 16251701735622.0, -4246266847089.0 / 9704473918619.0, 10755448449292.0 / 10357097424841.0, 0.0],
];
/// Implicit tableau A^I (ESDIRK, diagonal γ from stage 2 on).
pub(super) const AI: [[f64; 4]; 4] = [
    [0.0; 4],
    [GAMMA, GAMMA, 0.0, 0.0],
    [2746238789719.0 / 10658868560708.0, -640167445237.0 / 6845629431997.0, GAMMA, 0.0],
    [B[0], B[1], B[2], GAMMA],
];
pub(super) const B: [f64; 4] =
    [1471266399579.0 / 7840856788654.0, -4482444167858.0 / 7529755066697.0, 11266239266428.0 / 11593286722821.0, GAMMA];
pub(super) const B_HAT: [f64; 4] = [
    2756255671327.0 / 12835298489170.0,
    -10771552573575.0 / 22201958757719.0,
    9247589265047.0 / 10645013368117.0,
    2193209047091.0 / 5459859503100.0,
];
pub(super) const C: [f64; 4] = [0.0, 2.0 * GAMMA, 3.0 / 5.0, 1.0];

/// The DOPRI5 controller with 1/(p̂+1) for the embedded order p̂ = 2 (less
/// the PI share), growth limited to 5× per step, and no growth below 1.2×
/// (as in RADAU5): a small rise would land on the next rung, cost a
/// factorisation and often fall back at the next step.
pub(super) const CONTROL: Controller =
    Controller { safety: 0.9, fac_min: 0.2, fac_max: 5.0, beta: 0.04, expo1: 1.0 / 3.0 - 0.04 * 0.75, grow_min: 1.2 };
pub(super) const NONFINITE_SHRINK: f64 = 0.25;
/// Rungs per octave of the step-size ladder.
pub(super) const LADDER: f64 = 8.0;
/// The largest ladder rung 2^(k/8) s not above `h`.
pub(super) fn on_ladder(h: f64) -> f64 {
    let k = (LADDER * h.log2() + 1e-9).floor();
    (k / LADDER).exp2()
}

/// The cubic Hermite interpolant of a step of size h (s) from (y0, f0) to
/// (y1, f1), at the fraction s ∈ [0, 1] of it, into `out`; with
/// `derivative`, its time derivative. The method's dense output (3rd order).
pub(super) fn hermite(s: f64, h: f64, [y0, y1, f0, f1]: [&[f64]; 4], out: &mut [f64], derivative: bool) {
    if derivative {
        let (d_secant, d0, d1) = (6.0 * s * (1.0 - s) / h, 1.0 + s * (3.0 * s - 4.0), s * (3.0 * s - 2.0));
        for i in 0..out.len() {
            out[i] = d_secant * (y1[i] - y0[i]) + d0 * f0[i] + d1 * f1[i];
        }
    } else {
        let (h00, h10, h01, h11) =
            (1.0 + s * s * (2.0 * s - 3.0), s * (1.0 - s) * (1.0 - s), s * s * (3.0 - 2.0 * s), s * s * (s - 1.0));
        for i in 0..out.len() {
            out[i] = h00 * y0[i] + h01 * y1[i] + h * (h10 * f0[i] + h11 * f1[i]);
        }
    }
}

/// The work vectors of one trial step, full length (a window of a
/// multirate step uses only its span of them).
#[derive(Debug, Clone)]
pub(super) struct Stages {
    /// f(Y_i); k[0] = f at the step's start.
    pub k: [Vec<f64>; 4],
    /// L·Y_i for the first three stages.
    pub g: [Vec<f64>; 3],
    /// Stage right-hand side r_i, stage value Y_i, error vector.
    pub rhs: Vec<f64>,
    pub stage: Vec<f64>,
    pub err: Vec<f64>,
}

impl Stages {
    pub fn new(n: usize) -> Stages {
        let z = || vec![0.0; n];
        Stages { k: [z(), z(), z(), z()], g: [z(), z(), z()], rhs: z(), stage: z(), err: z() }
    }

    /// One trial step of size h (s) from (t, y), k[0] = f(t, y) given, on
    /// the state indices `span` (all, or a window's, with `op` its
    /// operator): y_new = y_{n+1} and `err` the error estimate there
    /// (filtered if asked, except at the indices `raw`: see
    /// `OdeSystem::stiff_diagonal_switches`). `eval(τ, Y, out)` writes f(τ, Y) on the span; it
    /// may first complete Y outside the span (a window's neighbours).
    /// `force(τ, c, out)` adds c·g(τ) to `out`, g a given forcing of the
    /// implicit part (a window's couplings to its neighbours' values; none
    /// for the whole state): the stages then solve
    /// (I − hγL) Y_i = r_i + hγ g(t + c_i h).
    #[allow(clippy::too_many_arguments)]
    pub fn trial(
        &mut self,
        op: &mut ChainOperator,
        fact: &Factorization,
        filter: bool,
        t: f64,
        h: f64,
        y: &[f64],
        y_new: &mut [f64],
        span: Range<usize>,
        raw: &[usize],
        mut eval: impl FnMut(f64, &mut [f64], &mut [f64]),
        mut force: impl FnMut(f64, f64, &mut [f64]),
    ) {
        let base = span.start;
        // Stage 1 is y_n itself (k[0] = f(y_n) is known).
        awake(|| op.apply(y, &mut self.g[0]));
        force(t, 1.0, &mut self.g[0]);
        for i in 1..4 {
            stage_rhs(&mut self.rhs[span.clone()], base, y, h, &AE[i], &AI[i], &self.k, &self.g, i);
            self.stage[span.clone()].copy_from_slice(&self.rhs[span.clone()]);
            force(t + C[i] * h, h * GAMMA, &mut self.stage);
            awake(|| op.solve_in_place(fact, &mut self.stage));
            if i < 3 {
                // L·Y_i (+ g) from the stage equation Y_i = r_i + hγ (L·Y_i + g): no product with L.
                let inv = 1.0 / (h * GAMMA);
                let (g, y_i, r) = (&mut self.g[i][span.clone()], &self.stage, &self.rhs);
                g.par_chunks_mut(CHUNK).enumerate().for_each(|(c, gc)| {
                    let range = base + c * CHUNK..base + c * CHUNK + gc.len();
                    for ((v, &yv), &rv) in gc.iter_mut().zip(&y_i[range.clone()]).zip(&r[range]) {
                        *v = (yv - rv) * inv;
                    }
                });
            }
            let [_, k1, k2, k3] = &mut self.k;
            let out = [k1, k2, k3];
            eval(t + C[i] * h, &mut self.stage, out[i - 1]);
        }
        // y_{n+1} and the error vector.
        let k = &self.k;
        y_new[span.clone()]
            .par_chunks_mut(CHUNK)
            .zip(self.err[span.clone()].par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(c, (yn, e))| {
                let range = base + c * CHUNK..base + c * CHUNK + yn.len();
                // Stage by stage (vectorises); same summation order per element.
                yn.fill(0.0);
                e.fill(0.0);
                for j in 0..4 {
                    let (b, d) = (B[j], B[j] - B_HAT[j]);
                    for ((acc, err), &kv) in yn.iter_mut().zip(e.iter_mut()).zip(&k[j][range.clone()]) {
                        *acc += b * kv;
                        *err += d * kv;
                    }
                }
                for ((acc, err), &yv) in yn.iter_mut().zip(e.iter_mut()).zip(&y[range]) {
                    *acc = yv + h * *acc;
                    *err *= h;
                }
            });
        if filter {
            let mut kept = [0.0; 8];
            for (v, &i) in kept.iter_mut().zip(raw) {
                *v = self.err[i];
            }
            awake(|| op.solve_in_place(fact, &mut self.err));
            for (&v, &i) in kept.iter().zip(raw) {
                self.err[i] = v;
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
/// out = y + h Σ_j (ae_j k_j + ai_j g_j) over the first `m` stages, in
/// parallel chunks; `out` is the span of the full vectors that starts at `base`.
fn stage_rhs(
    out: &mut [f64],
    base: usize,
    y: &[f64],
    h: f64,
    ae: &[f64; 4],
    ai: &[f64; 4],
    k: &[Vec<f64>; 4],
    g: &[Vec<f64>; 3],
    m: usize,
) {
    out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, o)| {
        let range = base + c * CHUNK..base + c * CHUNK + o.len();
        // One stage at a time over the chunk, so that each pass vectorises;
        // per element the sums are formed in the same order as a scalar loop.
        o.fill(0.0);
        for j in 0..m {
            // f = N + L·Y: a^E on N = k − g, a^I on L·Y = g.
            let (a_n, a_l) = (ae[j], ai[j] - ae[j]);
            for ((v, &kv), &gv) in o.iter_mut().zip(&k[j][range.clone()]).zip(&g[j][range.clone()]) {
                *v += a_n * kv + a_l * gv;
            }
        }
        for (v, &yv) in o.iter_mut().zip(&y[range]) {
            *v = yv + h * *v;
        }
    });
}

/// Runs the serial `work` (a block sweep) while one other worker of the
/// pool, if there is one, spins instead of falling asleep: the next parallel
/// section then finds it awake, where waking it costs tens of µs on a VM
/// (two threads made an IMEX step slower than one before this). The same
/// work on the same thread: results do not change.
pub(super) fn awake<R: Send>(work: impl FnOnce() -> R + Send) -> R {
    use std::sync::atomic::{AtomicBool, Ordering};
    if rayon::current_num_threads() < 2 {
        return work();
    }
    let done = AtomicBool::new(false);
    let (r, ()) = rayon::join(
        || {
            let r = work();
            done.store(true, Ordering::Release);
            r
        },
        || {
            while !done.load(Ordering::Acquire) {
                std::hint::spin_loop();
            }
        },
    );
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Order conditions of ARK3(2)4L[2]SA up to order 3 (Kennedy & Carpenter
    /// 2003, §2.1) for each tableau and the coupling conditions between them,
    /// and order 2 of the embedded weights: residuals are round-off of the
    /// 13-digit rational coefficients (≤ 1e-12).
    #[test]
    fn tableau_satisfies_order_conditions() {
        let tol = 1e-12;
        let sum = |f: &dyn Fn(usize) -> f64| (0..4).map(f).sum::<f64>();
        for (name, a) in [("explicit", &AE), ("implicit", &AI)] {
            for i in 0..4 {
                let row: f64 = a[i].iter().sum();
                assert!((row - C[i]).abs() < tol, "{name} row {i}: Σa = {row} ≠ c = {}", C[i]);
            }
        }
        assert!((sum(&|i| B[i]) - 1.0).abs() < tol);
        assert!((sum(&|i| B[i] * C[i]) - 0.5).abs() < tol);
        assert!((sum(&|i| B[i] * C[i] * C[i]) - 1.0 / 3.0).abs() < tol);
        for a1 in [&AE, &AI] {
            // b·A1·c = 1/6 for both tableaux and (since c is shared) all couplings.
            let bac = sum(&|i| B[i] * (0..4).map(|j| a1[i][j] * C[j]).sum::<f64>());
            assert!((bac - 1.0 / 6.0).abs() < tol, "b A c = {bac}");
        }
        assert!((sum(&|i| B_HAT[i]) - 1.0).abs() < tol);
        assert!((sum(&|i| B_HAT[i] * C[i]) - 0.5).abs() < tol);
        // Stiffly accurate implicit part.
        assert_eq!(AI[3], B);
    }
}
