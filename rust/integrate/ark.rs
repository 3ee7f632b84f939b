//! The adaptive stepper of the additive (implicit–explicit) Runge–Kutta
//! ARK3(2)4L[2]SA (`super::tableau`): y' = f(y) = L·y + N(y) with the
//! constant linear operator L (a [`ChainOperator`]) taken implicitly by the
//! L-stable, stiffly accurate ESDIRK part and the rest N = f − L·y
//! explicitly.
//!
//! - Every implicit stage solves (I − hγL) Y_i = r_i with the same matrix;
//!   step sizes are kept on a ladder 2^(k/8) s so the block-tridiagonal
//!   factorisations are few and reused (a cache holds two octaves of rungs,
//!   and a step grows only when the controller asks for ≥ 1.2×).
//! - Both parts share b, so y_{n+1} = y_n + h Σ b_i f(Y_i) and the embedded
//!   2nd-order error estimate is h Σ (b_i − b̂_i) f(Y_i); it is filtered by
//!   (I − hγL)⁻¹ (Shampine's device, as in RADAU5) so that stiff, strongly
//!   damped components do not inflate it.
//! - The PI controller, error norm, non-finite handling and limits are those
//!   of the Dormand–Prince stepper, with the exponents of a 3(2) pair.
//! - A system's switching laws may be held over a step's stages as f(y_n)
//!   took them ([`OdeSystem::mark_branches`] after every f at a step point,
//!   [`OdeSystem::hold_branches`] around the stages; the wall friction's
//!   branches and directions under `numerics.hold_friction`,
//!   docs/integrators.md "Held friction"), so that no stage crosses a switch.
//! - With multirate stepping on (`numerics.multirate`, `super::multirate`) a
//!   step whose error sits on a few stations re-steps them in windows
//!   instead of being rejected.
//! - Dense output is the cubic Hermite interpolant of y_n, y_{n+1} and
//!   f(y_n), f(y_{n+1}) (3rd order, like the method); f(y_{n+1}) is the
//!   first stage of the next step, so it costs nothing extra. Its time
//!   derivative is the sampled y' ([`Stepper::dense_derivative`]).
//!
//! Work per step: 3 evaluations of f (and f at the new point, the next
//! step's first stage), 3 solves (4 with the filter), 1 product with L (the
//! other stages' L·Y_i follow from their stage equations); no allocation.

use super::chains::{ChainOperator, FactorCache};
use super::control::Trial;
use super::dopri5::StepperCheckpoint;
use super::multirate::Multirate;
use super::tableau::{hermite, on_ladder, Stages, CONTROL, GAMMA, NONFINITE_SHRINK};
use super::vecops::{error_norm, first_nonfinite, max_scaled_error, n_chunks, scaled_rms, ErrorPart};
use super::Abandon;
use super::{OdeSystem, Stats, StepLimits, Stepper, Tolerances};
use crate::error::IntegrationError;
use std::ops::Range;

/// Factorisations kept for reuse: two octaves of the ladder (rejections in
/// wall contact move the step by several rungs at once).
const CACHE: usize = 16;
/// Most stiff diagonal entries a system may hand over per step.
const MAX_TAIL: usize = 8;

/// Adaptive `ARK3(2)4L[2]SA`. Owns all its buffers: a step allocates nothing.
#[derive(Debug, Clone)]
pub struct ArkImex {
    pub tol: Tolerances,
    pub limits: StepLimits,
    /// Filter the error estimate through (I − hγL)⁻¹ (default on).
    pub filter_error: bool,
    op: ChainOperator,
    /// Factorisations of I − hγL for the rungs in use.
    cache: FactorCache,
    t: f64,
    t_prev: f64,
    h: f64,
    h_prev: f64,
    y: Vec<f64>,
    y_prev: Vec<f64>,
    /// The current step's stages; s.k[0] = f(y_n).
    s: Stages,
    /// f(y_{n}) of the last accepted step's start, for dense output.
    f_prev: Vec<f64>,
    err_parts: Vec<ErrorPart>,
    /// numerics.multirate: the windows of stations that took shorter steps
    /// within the last one (none: it was a single-rate step).
    pub(super) multirate: Option<Box<Multirate>>,
    err_old: f64,
    stats: Stats,
    /// Per component, the sum over accepted steps of the squared scaled
    /// error estimate (empty unless tracked; see [`Self::track_error_profile`]).
    error_profile: Vec<f64>,
    /// See [`Self::set_abandon_flag`].
    abandon: Abandon,
}

impl ArkImex {
    /// A stepper for y' = L·y + N(y) with the given L (dimension `op.dim`).
    pub fn new(op: ChainOperator, tol: Tolerances, limits: StepLimits) -> Self {
        let n = op.dim;
        assert_eq!(tol.atol.len(), n, "one absolute tolerance per state component");
        let z = || vec![0.0; n];
        let cache = FactorCache::new(&op, CACHE);
        ArkImex {
            tol,
            limits,
            filter_error: true,
            cache,
            op,
            t: 0.0,
            t_prev: 0.0,
            h: 0.0,
            h_prev: 0.0,
            y: z(),
            y_prev: z(),
            s: Stages::new(n),
            f_prev: z(),
            multirate: None,
            err_parts: vec![(0.0, 0.0, 0); n_chunks(n)],
            err_old: 1e-4,
            stats: Stats::default(),
            error_profile: Vec::new(),
            abandon: Abandon::default(),
        }
    }

    /// A flag that, once set (by another thread: an interrupt), makes a
    /// multirate step give itself up between two window steps with
    /// [`IntegrationError::Abandoned`], the state left at the last accepted
    /// step: a long step whose windows crawl would otherwise hold an
    /// interrupt until it ends. The caller clears it.
    pub fn set_abandon_flag(&mut self, flag: Abandon) {
        if let Some(mr) = self.multirate.as_deref_mut() {
            mr.set_abandon_flag(flag.clone());
        }
        self.abandon = flag;
    }

    /// Starts (zeroed) or stops accumulating the error profile: per state
    /// component, Σ over accepted steps of (e_i / (atol_i + rtol·|y_i|))²,
    /// e the filtered error estimate — which unknowns hold the step. Off by
    /// default; when on, one extra pass over the state per accepted step.
    pub fn track_error_profile(&mut self, on: bool) {
        self.error_profile = if on { vec![0.0; self.y.len()] } else { Vec::new() };
    }

    /// The accumulated error profile, if tracked (dimensionless, per component).
    pub fn error_profile(&self) -> Option<&[f64]> {
        (!self.error_profile.is_empty()).then_some(&self.error_profile[..])
    }

    /// Derivative f at the current state, same units as y per s.
    pub fn derivative(&self) -> &[f64] {
        &self.s.k[0]
    }

    /// What a continuation needs besides y (see [`super::DormandPrince::checkpoint`]).
    pub fn checkpoint(&self) -> StepperCheckpoint {
        StepperCheckpoint { t: self.t, h: self.h, err_old: self.err_old, stats: self.stats }
    }

    /// Continues from a checkpoint and its state `y`: f(y) and the
    /// factorisations are recomputed (deterministic, so bit-identical) and
    /// not counted.
    pub fn restore<S: OdeSystem>(&mut self, sys: &mut S, cp: &StepperCheckpoint, y: &[f64]) {
        self.t = cp.t;
        self.t_prev = cp.t;
        self.y.copy_from_slice(y);
        self.y_prev.copy_from_slice(y);
        sys.rhs(cp.t, &self.y, &mut self.s.k[0]);
        sys.mark_branches();
        self.h = cp.h;
        self.h_prev = 0.0;
        self.err_old = cp.err_old;
        self.stats = cp.stats;
        if let Some(mr) = self.multirate.as_deref_mut() {
            mr.clear();
        }
    }

    /// Sets the size of the next trial step, s (it is put on the ladder).
    pub fn set_next_step_size(&mut self, h: f64) {
        self.h = h;
    }

    /// Turns multirate stepping on for a state of `stations` stations of
    /// `len` components each (the last may be shorter), or off (None); see
    /// the `multirate` module.
    pub fn set_multirate(&mut self, layout: Option<(usize, usize)>) {
        self.multirate = layout.map(|(n, len)| Box::new(Multirate::new(n, len, self.y.len(), self.abandon.clone())));
    }

    /// Starting step as in Hairer's `hinit`, for order 3, then on the ladder.
    fn initial_step<S: OdeSystem>(&mut self, sys: &mut S) -> f64 {
        let (atol, rtol) = (&self.tol.atol, self.tol.rtol);
        let d0 = scaled_rms(&self.y, &self.y, atol, rtol);
        let d1 = scaled_rms(&self.s.k[0], &self.y, atol, rtol);
        let h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
        let h0 = h0.min(self.limits.h_max);
        let s = &mut self.s;
        for i in 0..self.y.len() {
            s.stage[i] = self.y[i] + h0 * s.k[0][i];
        }
        sys.rhs(self.t + h0, &s.stage, &mut s.k[1]);
        self.stats.rhs_evals += 1;
        for i in 0..self.y.len() {
            s.err[i] = s.k[1][i] - s.k[0][i];
        }
        let d2 = scaled_rms(&s.err, &self.y, atol, rtol) / h0;
        let m = d1.max(d2);
        let h1 = if !m.is_finite() {
            h0 * 1e-3
        } else if m <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / m).powf(1.0 / 3.0)
        };
        let h = (100.0 * h0).min(h1).min(self.limits.h_max).max(self.limits.h_min);
        on_ladder(h).max(self.limits.h_min)
    }

    /// The dense output (or with `derivative` its time derivative) at t on
    /// the indices `span` of `out`: the whole step's cubic Hermite
    /// interpolant, overlaid by the multirate windows' own.
    fn dense(&self, t: f64, out: &mut [f64], span: Range<usize>, derivative: bool) {
        if self.h_prev == 0.0 || t == self.t {
            let end = if derivative { &self.s.k[0] } else { &self.y };
            out[span.clone()].copy_from_slice(&end[span]);
            return;
        }
        let h = self.h_prev;
        let ends = [&self.y_prev, &self.y, &self.f_prev, &self.s.k[0]].map(|v| &v[span.clone()]);
        hermite((t - self.t_prev) / h, h, ends, &mut out[span.clone()], derivative);
        if let Some(mr) = &self.multirate {
            mr.interpolate(t, out, span, derivative);
        }
    }

    /// [`Stepper::step`] with the branches held (see there).
    fn attempt<S: OdeSystem>(&mut self, sys: &mut S, t_stop: f64) -> Result<(), IntegrationError> {
        // What a step given up (Abandoned) must leave as it found: the step
        // size its rejected trials shrank and the counters, so that the step
        // taken again is the same step, bit for bit, whenever it was given
        // up. (The last accepted step's dense output is not read again: its
        // samples were taken when it was accepted.)
        let (h_start, stats_start) = (self.h, self.stats);
        let result = self.attempt_from_here(sys, t_stop);
        if let Err(IntegrationError::Abandoned { .. }) = result {
            (self.h, self.stats) = (h_start, stats_start);
        }
        result
    }

    fn attempt_from_here<S: OdeSystem>(&mut self, sys: &mut S, t_stop: f64) -> Result<(), IntegrationError> {
        let mut rejected_last = false;
        // Stiff diagonal terms at the chain ends, frozen at the step's start.
        let mut tail = [(0usize, 0.0f64); MAX_TAIL];
        let n_tail = sys.stiff_diagonal(self.t, &self.y, &mut tail);
        assert!(self.op.set_tail(&tail[..n_tail]), "stiff diagonal entries must lie at the end of a chain");
        let raw = if sys.stiff_diagonal_switches() { n_tail } else { 0 };
        let raw_at: [usize; MAX_TAIL] = std::array::from_fn(|k| tail[k].0);
        loop {
            let proposal = on_ladder(self.h.min(self.limits.h_max)).max(self.limits.h_min);
            let trial = Trial::towards(proposal, self.t, t_stop);
            let (t, h) = (self.t, trial.h);
            let slot = match self.cache.get(&self.op, h * GAMMA, &mut self.stats.factorizations) {
                Ok(s) if self.op.refresh_tail(self.cache.slot_mut(s)).is_ok() => s,
                _ => {
                    // I − hγL singular: cannot happen for a damped L, but never panic.
                    self.h = h * NONFINITE_SHRINK;
                    self.stats.rejected += 1;
                    if self.h < self.limits.h_min {
                        return Err(IntegrationError::StepTooSmall {
                            t,
                            h: self.h,
                            h_min: self.limits.h_min,
                            location: sys.locate(0),
                        });
                    }
                    continue;
                }
            };
            let dim = self.y.len();
            self.s.trial(
                &mut self.op,
                self.cache.slot(slot),
                self.filter_error,
                t,
                h,
                &self.y,
                &mut self.y_prev,
                0..dim,
                &raw_at[..raw],
                |tau, y, dy| sys.rhs(tau, y, dy),
                |_, _, _| {},
            );
            self.stats.rhs_evals += 3;
            self.stats.solves += 3 + self.filter_error as u64;
            let (atol, rtol) = (&self.tol.atol, self.tol.rtol);
            let (err, worst) =
                error_norm(1.0, [1.0], [&self.s.err], &self.y, &self.y_prev, atol, rtol, &mut self.err_parts);
            let err = err.max(max_scaled_error(&raw_at[..raw], &self.s.err, &self.y, &self.y_prev, atol, rtol));

            if !err.is_finite() {
                self.stats.rejected += 1;
                self.stats.rejected_nonfinite += 1;
                self.h = h * NONFINITE_SHRINK;
                if self.h < self.limits.h_min {
                    // Locate the source in f(y_n): the block solves spread a blow-up
                    // along a whole chain at once, so later stages point anywhere in
                    // it. A non-finite entry of f(y_n), else its largest scaled one.
                    let bad = first_nonfinite(&self.s.k[0]).unwrap_or_else(|| {
                        let scaled = |i: usize| self.s.k[0][i].abs() / (atol[i] + rtol * self.y[i].abs());
                        (0..self.y.len()).max_by(|&a, &b| scaled(a).total_cmp(&scaled(b))).unwrap_or(worst)
                    });
                    self.h_prev = 0.0;
                    return Err(IntegrationError::NonFinite { t, h, location: sys.locate(bad) });
                }
                rejected_last = true;
                continue;
            }

            // Multirate: a step whose error sits on a few stations re-steps
            // them in windows instead of being rejected.
            let mut err_ctrl = err;
            let mut refined = false;
            if err > 1.0 {
                if let Some(mr) = self.multirate.as_deref_mut() {
                    let t_end = trial.end(t, t_stop);
                    if let Some(e) = mr.refine(
                        sys,
                        &self.op,
                        &self.tol,
                        &self.limits,
                        t,
                        t_end,
                        &self.y,
                        &self.s.k[0],
                        &mut self.y_prev,
                        &mut self.s.err,
                        &mut self.stats,
                        !self.error_profile.is_empty(),
                        &raw_at[..raw],
                    )? {
                        err_ctrl = e;
                        refined = true;
                    }
                }
            }
            if err_ctrl <= 1.0 {
                if !refined {
                    if let Some(mr) = self.multirate.as_deref_mut() {
                        mr.clear();
                        // Grow on the error outside would-be windows: the next,
                        // longer step re-steps them.
                        if let Some(e) = mr.slow_error(&self.tol, &self.y, &self.y_prev, &self.s.err) {
                            err_ctrl = err_ctrl.min(e);
                        }
                    }
                }
                if !self.error_profile.is_empty() {
                    for (i, acc) in self.error_profile.iter_mut().enumerate() {
                        let r = self.s.err[i] / (atol[i] + rtol * self.y[i].abs().max(self.y_prev[i].abs()));
                        *acc += r * r;
                    }
                    if let (true, Some(mr)) = (refined, self.multirate.as_deref()) {
                        mr.add_profile(&mut self.error_profile);
                    }
                }
                let h_new = CONTROL.accepted(&trial, err_ctrl, self.err_old, rejected_last);
                self.err_old = err_ctrl.max(1e-4);
                std::mem::swap(&mut self.y, &mut self.y_prev);
                // f(y_{n+1}): the next step's first stage and the dense output's end slope.
                std::mem::swap(&mut self.f_prev, &mut self.s.k[0]);
                self.t_prev = t;
                self.t = trial.end(t, t_stop);
                sys.hold_branches(false);
                sys.rhs(self.t, &self.y, &mut self.s.k[0]);
                sys.mark_branches();
                self.stats.rhs_evals += 1;
                self.h_prev = h;
                self.h = h_new;
                self.stats.accepted += 1;
                self.stats.h_last = h;
                return Ok(());
            }
            self.stats.rejected += 1;
            self.h = CONTROL.rejected(h, err_ctrl);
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
}

impl Stepper for ArkImex {
    fn reset<S: OdeSystem>(&mut self, sys: &mut S, t: f64, y: &[f64]) {
        self.t = t;
        self.t_prev = t;
        self.y.copy_from_slice(y);
        self.y_prev.copy_from_slice(y);
        sys.rhs(t, &self.y, &mut self.s.k[0]);
        sys.mark_branches();
        self.stats.rhs_evals += 1;
        self.err_old = 1e-4;
        if let Some(mr) = self.multirate.as_deref_mut() {
            mr.clear();
        }
        self.h = self.initial_step(sys);
        self.h_prev = 0.0;
    }

    /// One accepted step. A system's switching laws are held over its stages
    /// as f(y_n) took them ([`OdeSystem::hold_branches`]) and decided afresh
    /// at y_{n+1}.
    fn step<S: OdeSystem>(&mut self, sys: &mut S, t_stop: f64) -> Result<(), IntegrationError> {
        sys.hold_branches(true);
        let result = self.attempt(sys, t_stop);
        sys.hold_branches(false);
        result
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
    /// Cubic Hermite interpolation over the last accepted step.
    fn interpolate(&self, t: f64, out: &mut [f64], span: Range<usize>) {
        self.dense(t, out, span, false);
    }
    fn stats(&self) -> Stats {
        self.stats
    }
    fn next_step_size(&self) -> f64 {
        self.h
    }
    /// Derivative of the Hermite interpolant. Between steps it is the better
    /// estimate of y': f at an interpolated state multiplies the
    /// interpolation error of the stiff components (shear strain, say) by
    /// their stiffness, while f(y_n), f(y_{n+1}) and the secant are clean.
    fn dense_derivative(&self, t: f64, out: &mut [f64], span: Range<usize>) -> bool {
        self.dense(t, out, span, true);
        true
    }
}
