//! Dormand–Prince 5(4) with FSAL, PI step control and 4th-order dense output,
//! after Hairer, Nørsett & Wanner, *Solving ODEs I* (2nd ed.), §II.4–II.6 and
//! their DOPRI5 code (error norm, PI controller with β = 0.04, `hinit`).

use super::control::{Controller, Trial};
use super::vecops::{error_norm, first_nonfinite, n_chunks, scaled_rms, stage, ErrorPart};
use super::{OdeSystem, Stats, StepLimits, Stepper, Tolerances};
use crate::error::IntegrationError;
use std::ops::Range;

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error estimate: 5th-order minus embedded 4th-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output (Hairer's CONTD5).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Hairer's DOPRI5 controller: largest decrease 5×, increase 10×, 1/(4+1) less the PI share.
const CONTROL: Controller =
    Controller { safety: 0.9, fac_min: 0.2, fac_max: 10.0, beta: 0.04, expo1: 0.2 - 0.04 * 0.75, grow_min: 1.0 };
/// Step reduction after a non-finite error estimate.
const NONFINITE_SHRINK: f64 = 0.25;

/// See [`DormandPrince::checkpoint`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepperCheckpoint {
    /// Time, s.
    pub t: f64,
    /// Next trial step, s.
    pub h: f64,
    /// Error estimate of the last accepted step (PI controller memory).
    pub err_old: f64,
    pub stats: Stats,
}

/// Adaptive Dormand–Prince 5(4). Owns all its buffers: a step allocates nothing.
#[derive(Debug, Clone)]
pub struct DormandPrince {
    pub tol: Tolerances,
    pub limits: StepLimits,
    t: f64,
    t_prev: f64,
    h: f64,
    h_prev: f64,
    y: Vec<f64>,
    y_prev: Vec<f64>,
    y_stage: Vec<f64>,
    k: [Vec<f64>; 7],
    err_parts: Vec<ErrorPart>,
    err_old: f64,
    stats: Stats,
}

impl DormandPrince {
    /// A stepper for systems of dimension `n`. Call [`Stepper::reset`] before stepping.
    pub fn new(n: usize, tol: Tolerances, limits: StepLimits) -> Self {
        assert_eq!(tol.atol.len(), n, "one absolute tolerance per state component");
        let z = || vec![0.0; n];
        DormandPrince {
            tol,
            limits,
            t: 0.0,
            t_prev: 0.0,
            h: 0.0,
            h_prev: 0.0,
            y: z(),
            y_prev: z(),
            y_stage: z(),
            k: [z(), z(), z(), z(), z(), z(), z()],
            err_parts: vec![(0.0, 0.0, 0); n_chunks(n)],
            err_old: 1e-4,
            stats: Stats::default(),
        }
    }

    /// Derivative at the current state (the FSAL stage), same units as y per s.
    pub fn derivative(&self) -> &[f64] {
        &self.k[0]
    }

    /// What, besides the state vector, a continuation needs to repeat this
    /// run bit for bit: time, next trial step, the controller's error memory
    /// and the counters.
    pub fn checkpoint(&self) -> StepperCheckpoint {
        StepperCheckpoint { t: self.t, h: self.h, err_old: self.err_old, stats: self.stats }
    }

    /// Continues from a checkpoint and its state `y`. The FSAL derivative is
    /// recomputed (bit-identical: the right-hand side is deterministic) and
    /// not counted, so the statistics match an uninterrupted run.
    pub fn restore<S: OdeSystem>(&mut self, sys: &mut S, cp: &StepperCheckpoint, y: &[f64]) {
        self.t = cp.t;
        self.t_prev = cp.t;
        self.y.copy_from_slice(y);
        self.y_prev.copy_from_slice(y);
        sys.rhs(cp.t, &self.y, &mut self.k[0]);
        self.h = cp.h;
        self.h_prev = 0.0;
        self.err_old = cp.err_old;
        self.stats = cp.stats;
    }

    /// Sets the size of the next trial step, s.
    pub fn set_next_step_size(&mut self, h: f64) {
        self.h = h;
    }

    /// Hairer's starting step (`hinit`): from the sizes of y, f and an
    /// estimate of the second derivative, so that the first step has an
    /// error near the tolerance.
    fn initial_step<S: OdeSystem>(&mut self, sys: &mut S) -> f64 {
        let (atol, rtol) = (&self.tol.atol, self.tol.rtol);
        let d0 = scaled_rms(&self.y, &self.y, atol, rtol);
        let d1 = scaled_rms(&self.k[0], &self.y, atol, rtol);
        let mut h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
        h0 = h0.min(self.limits.h_max);
        let (k0, rest) = self.k.split_first_mut().unwrap();
        let k1 = &mut rest[0];
        stage(&mut self.y_stage, &self.y, h0, [1.0], [k0.as_slice()]);
        sys.rhs(self.t + h0, &self.y_stage, k1);
        self.stats.rhs_evals += 1;
        let diff: f64 = {
            let s: f64 = k1
                .iter()
                .zip(k0.iter())
                .zip(self.y.iter())
                .zip(atol.iter())
                .map(|(((a, b), y), at)| {
                    let r = (a - b) / (at + rtol * y.abs());
                    r * r
                })
                .sum();
            (s / self.y.len() as f64).sqrt() / h0
        };
        let m = d1.max(diff);
        let h1 = if !m.is_finite() {
            h0 * 1e-3
        } else if m <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / m).powf(0.2)
        };
        (100.0 * h0).min(h1).min(self.limits.h_max).max(self.limits.h_min)
    }
}

impl Stepper for DormandPrince {
    fn reset<S: OdeSystem>(&mut self, sys: &mut S, t: f64, y: &[f64]) {
        self.t = t;
        self.t_prev = t;
        self.y.copy_from_slice(y);
        self.y_prev.copy_from_slice(y);
        sys.rhs(t, &self.y, &mut self.k[0]);
        self.stats.rhs_evals += 1;
        self.err_old = 1e-4;
        self.h = self.initial_step(sys);
        self.h_prev = 0.0;
    }

    fn step<S: OdeSystem>(&mut self, sys: &mut S, t_stop: f64) -> Result<(), IntegrationError> {
        let mut rejected_last = false;
        loop {
            let trial = Trial::towards(self.h.min(self.limits.h_max), self.t, t_stop);
            let (t, h) = (self.t, trial.h);
            let (atol, rtol) = (&self.tol.atol, self.tol.rtol);
            let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
            let (y, ys) = (&self.y, &mut self.y_stage);
            stage(ys, y, h, [A21], [k1]);
            sys.rhs(t + C2 * h, ys, k2);
            stage(ys, y, h, [A31, A32], [k1, k2]);
            sys.rhs(t + C3 * h, ys, k3);
            stage(ys, y, h, [A41, A42, A43], [k1, k2, k3]);
            sys.rhs(t + C4 * h, ys, k4);
            stage(ys, y, h, [A51, A52, A53, A54], [k1, k2, k3, k4]);
            sys.rhs(t + C5 * h, ys, k5);
            stage(ys, y, h, [A61, A62, A63, A64, A65], [k1, k2, k3, k4, k5]);
            sys.rhs(t + h, ys, k6);
            // 5th-order solution into y_prev's buffer (swapped in on acceptance).
            let y_new = &mut self.y_prev;
            stage(y_new, y, h, [A71, A73, A74, A75, A76], [k1, k3, k4, k5, k6]);
            sys.rhs(t + h, y_new, k7);
            self.stats.rhs_evals += 6;
            let (err, worst) = error_norm(
                h,
                [E1, E3, E4, E5, E6, E7],
                [k1, k3, k4, k5, k6, k7],
                y,
                y_new,
                atol,
                rtol,
                &mut self.err_parts,
            );

            if !err.is_finite() {
                self.stats.rejected += 1;
                self.stats.rejected_nonfinite += 1;
                self.h = h * NONFINITE_SHRINK;
                if self.h < self.limits.h_min {
                    // The earliest stage holding a non-finite value locates its source
                    // best: every later stage spreads it to neighbouring stations.
                    let bad = [&*k1, &*k2, &*k3, &*k4, &*k5, &*k6, &*k7, &*y_new]
                        .iter()
                        .find_map(|k| first_nonfinite(k))
                        .unwrap_or(worst);
                    return Err(IntegrationError::NonFinite { t, h, location: sys.locate(bad) });
                }
                rejected_last = true;
                continue;
            }

            if err <= 1.0 {
                let h_new = CONTROL.accepted(&trial, err, self.err_old, rejected_last);
                self.err_old = err.max(1e-4);
                // Dense output needs y_old, y_new, k1, k3..k7 of this step: after
                // the swaps they sit in y_prev, y, k[6] (old k1), k[2..6], k[0].
                std::mem::swap(&mut self.y, &mut self.y_prev);
                std::mem::swap(k1, k7); // FSAL
                self.t_prev = t;
                self.t = trial.end(t, t_stop);
                self.h_prev = h;
                self.h = h_new;
                self.stats.accepted += 1;
                self.stats.h_last = h;
                return Ok(());
            }
            // Reject.
            self.stats.rejected += 1;
            self.h = CONTROL.rejected(h, err);
            rejected_last = true;
            if self.h < self.limits.h_min {
                self.h_prev = 0.0;
                return Err(IntegrationError::StepTooSmall {
                    t,
                    h: self.h,
                    h_min: self.limits.h_min,
                    location: sys.locate(worst),
                });
            }
        }
    }

    fn t(&self) -> f64 {
        self.t
    }
    fn t_prev(&self) -> f64 {
        self.t_prev
    }
    fn y(&self) -> &[f64] {
        &self.y
    }
    /// Hairer's CONTD5 from the stored stages (computed on demand: most steps
    /// are never sampled).
    fn interpolate(&self, t: f64, out: &mut [f64], span: Range<usize>) {
        if self.h_prev == 0.0 || t == self.t {
            out[span.clone()].copy_from_slice(&self.y[span]);
            return;
        }
        let h = self.h_prev;
        let s = (t - self.t_prev) / h;
        let s1 = 1.0 - s;
        let (y0, y1) = (&self.y_prev, &self.y);
        let [k7, _, k3, k4, k5, k6, k1] = &self.k;
        for i in span {
            let dy = y1[i] - y0[i];
            let bspl = h * k1[i] - dy;
            let r4 = dy - h * k7[i] - bspl;
            let r5 = h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
            out[i] = y0[i] + s * (dy + s1 * (bspl + s * (r4 + s1 * r5)));
        }
    }
    fn stats(&self) -> Stats {
        self.stats
    }
    fn next_step_size(&self) -> f64 {
        self.h
    }
}
