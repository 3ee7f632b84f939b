//! Time integration, independent of the model: the [`OdeSystem`] a model
//! offers, the [`Stepper`] interface, the adaptive Dormand–Prince 5(4)
//! stepper ([`DormandPrince`]) and the implicit–explicit `ARK3(2)4L[2]SA`
//! ([`ArkImex`]) for systems whose stiff part is a constant linear operator
//! made of block-tridiagonal chains ([`ChainOperator`]), optionally
//! multirate (windows of stations re-stepped with steps of their own:
//! `multirate`; the method's tableau and trial step: `tableau`).
//! [`Integrator`] is either, chosen at run time.

mod abandon;
mod ark;
mod chains;
mod control;
mod dopri5;
mod multirate;
mod tableau;
mod vecops;

pub use abandon::Abandon;
pub use ark::ArkImex;
pub use chains::{Chain, ChainOperator, FactorCache, Factorization, SingularBlock, ABSENT};
pub use dopri5::{DormandPrince, StepperCheckpoint};

use crate::error::{IntegrationError, Location};
use std::ops::Range;

/// A first-order system y' = f(t, y).
pub trait OdeSystem {
    /// Length of the state vector.
    fn dim(&self) -> usize;
    /// Writes f(t, y) into `dy`. Must not allocate (called in the hot loop).
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]);
    /// Where a state index lies (for error messages).
    fn locate(&self, index: usize) -> Location;
    /// For IMEX steppers: stiff diagonal Jacobian entries ∂f_i/∂y_i at (t, y)
    /// (1/s) that a constant linear part cannot hold, as (i, value) pairs in
    /// `out`; returns how many. They are taken implicitly, frozen over a step.
    /// Each i must be in the last block of a chain of the linear part.
    fn stiff_diagonal(&self, _t: f64, _y: &[f64], _out: &mut [(usize, f64)]) -> usize {
        0
    }
    /// Whether the stiff diagonal entries are the slope of a steep switch
    /// (a regularised stick–slip law whose slope changes by orders of
    /// magnitude within its width): their components' error estimates are
    /// then taken unfiltered. Filtered through (I − hγL)⁻¹ with the slope
    /// frozen at the step's start, a component chattering across the switch
    /// at the step's period would look accurate.
    fn stiff_diagonal_switches(&self) -> bool {
        false
    }
    /// For multirate stepping: the state is a 1-D grid of `(stations, len)`
    /// — station k holds components k·len .. min((k+1)·len, dim) — and f on
    /// a station depends on its own and its two neighbours' components only.
    /// `None` (the default): no such layout, no multirate stepping.
    fn stations(&self) -> Option<(usize, usize)> {
        None
    }
    /// For multirate stepping: writes f(t, y) on the stations `stations`
    /// only (the rest of `dy` is left alone); y must hold valid values on
    /// those stations and the one either side. Must not allocate.
    fn rhs_stations(&mut self, t: f64, y: &[f64], dy: &mut [f64], _stations: std::ops::Range<usize>) {
        self.rhs(t, y, dy)
    }
    /// For IMEX steppers: the last `rhs` call was at an accepted step point
    /// (or the start): remember the branches of any switching law it took.
    fn mark_branches(&mut self) {}
    /// As [`Self::mark_branches`], after an `rhs_stations` call on `stations`
    /// (a window's own step point): only their branches.
    fn mark_branches_stations(&mut self, _stations: std::ops::Range<usize>) {
        self.mark_branches()
    }
    /// For IMEX steppers: evaluate with the marked branches held (true) over
    /// a step's stages, or let the laws decide again (false).
    fn hold_branches(&mut self, _on: bool) {}
}

/// Error control: per-component absolute tolerance plus a relative one.
#[derive(Debug, Clone, PartialEq)]
pub struct Tolerances {
    pub rtol: f64,
    pub atol: Vec<f64>,
}

/// Step limits. Times in s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepLimits {
    pub h_min: f64,
    pub h_max: f64,
    /// Largest number of accepted + rejected steps per `advance` call.
    pub max_steps: u64,
}

impl Default for StepLimits {
    fn default() -> Self {
        StepLimits { h_min: 1e-14, h_max: f64::INFINITY, max_steps: u64::MAX }
    }
}

/// Work counters of a stepper.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Stats {
    pub accepted: u64,
    pub rejected: u64,
    /// Rejections caused by a non-finite error estimate (subset of `rejected`).
    pub rejected_nonfinite: u64,
    pub rhs_evals: u64,
    /// Factorisations of I − hγL and linear solves with them (IMEX only).
    pub factorizations: u64,
    pub solves: u64,
    /// Size of the last accepted step, s.
    pub h_last: f64,
    /// Multirate stepping (IMEX): accepted and rejected steps of windows,
    /// and Σ over window trial steps of the stations stepped (a window step
    /// of m stations costs about m/(all stations) of a step).
    pub window_steps: u64,
    pub window_rejected: u64,
    pub window_station_steps: u64,
}

/// A one-step method with dense output.
pub trait Stepper {
    /// (Re)starts at time `t` (s) from state `y`; the next step chooses its size afresh.
    fn reset<S: OdeSystem>(&mut self, sys: &mut S, t: f64, y: &[f64]);
    /// Takes one accepted step, rejecting and retrying internally, never
    /// beyond `t_stop`. Errors when the step falls below `h_min` or the
    /// solution goes non-finite.
    fn step<S: OdeSystem>(&mut self, sys: &mut S, t_stop: f64) -> Result<(), IntegrationError>;
    /// Current time, s.
    fn t(&self) -> f64;
    /// Start of the last accepted step, s.
    fn t_prev(&self) -> f64;
    /// Current state.
    fn y(&self) -> &[f64];
    /// Dense output at `t` within the last accepted step (after a failed
    /// `step`, the current state), on the state indices `span` of `out`
    /// (the rest is left alone; each component is interpolated on its own,
    /// so a span's values are those of the whole, bit for bit).
    fn interpolate(&self, t: f64, out: &mut [f64], span: Range<usize>);
    fn stats(&self) -> Stats;
    /// Step size the next step will try, s.
    fn next_step_size(&self) -> f64;
    /// Time derivative of the dense output at `t` within the last accepted
    /// step, if the stepper has one that is a better estimate of y'(t) than
    /// f(t, y(t)) at the interpolated state; returns whether it wrote `out`
    /// (on `span`, as [`Self::interpolate`]).
    fn dense_derivative(&self, _t: f64, _out: &mut [f64], _span: Range<usize>) -> bool {
        false
    }
}

/// Advances `stepper` until `t_end`, calling `on_step` after every accepted step.
/// `on_step` returns `false` to stop early. Counts steps against `max_steps`.
pub fn advance<S: OdeSystem, T: Stepper>(
    stepper: &mut T,
    sys: &mut S,
    t_end: f64,
    max_steps: u64,
    mut on_step: impl FnMut(&T, &mut S) -> bool,
) -> Result<(), IntegrationError> {
    let start = stepper.stats();
    while stepper.t() < t_end {
        let s = stepper.stats();
        if (s.accepted + s.rejected) - (start.accepted + start.rejected) >= max_steps {
            return Err(IntegrationError::TooManySteps { t: stepper.t(), max_steps });
        }
        stepper.step(sys, t_end)?;
        if !on_step(stepper, sys) {
            break;
        }
    }
    Ok(())
}

/// The stepper of a run: explicit Dormand–Prince or IMEX ARK.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
pub enum Integrator {
    Dopri5(DormandPrince),
    Imex(Box<ArkImex>),
}

macro_rules! each {
    ($self:expr, $s:ident => $e:expr) => {
        match $self {
            Integrator::Dopri5($s) => $e,
            Integrator::Imex($s) => $e,
        }
    };
}

impl Integrator {
    /// See [`DormandPrince::checkpoint`].
    pub fn checkpoint(&self) -> StepperCheckpoint {
        each!(self, s => s.checkpoint())
    }
    /// See [`DormandPrince::restore`].
    pub fn restore<S: OdeSystem>(&mut self, sys: &mut S, cp: &StepperCheckpoint, y: &[f64]) {
        each!(self, s => s.restore(sys, cp, y))
    }
    /// Tracks the IMEX stepper's error profile ([`ArkImex::track_error_profile`]);
    /// false (nothing tracked) for Dormand–Prince.
    pub fn track_error_profile(&mut self, on: bool) -> bool {
        match self {
            Integrator::Imex(s) => {
                s.track_error_profile(on);
                true
            }
            Integrator::Dopri5(_) => false,
        }
    }
    /// See [`ArkImex::error_profile`].
    pub fn error_profile(&self) -> Option<&[f64]> {
        match self {
            Integrator::Imex(s) => s.error_profile(),
            Integrator::Dopri5(_) => None,
        }
    }
    /// `"dopri5"` or `"imex"`.
    pub fn name(&self) -> &'static str {
        match self {
            Integrator::Dopri5(_) => "dopri5",
            Integrator::Imex(_) => "imex",
        }
    }
}

impl Stepper for Integrator {
    fn reset<S: OdeSystem>(&mut self, sys: &mut S, t: f64, y: &[f64]) {
        each!(self, s => s.reset(sys, t, y))
    }
    fn step<S: OdeSystem>(&mut self, sys: &mut S, t_stop: f64) -> Result<(), IntegrationError> {
        each!(self, s => s.step(sys, t_stop))
    }
    fn t(&self) -> f64 {
        each!(self, s => s.t())
    }
    fn t_prev(&self) -> f64 {
        each!(self, s => s.t_prev())
    }
    fn y(&self) -> &[f64] {
        each!(self, s => s.y())
    }
    fn interpolate(&self, t: f64, out: &mut [f64], span: Range<usize>) {
        each!(self, s => s.interpolate(t, out, span))
    }
    fn stats(&self) -> Stats {
        each!(self, s => s.stats())
    }
    fn next_step_size(&self) -> f64 {
        each!(self, s => s.next_step_size())
    }
    fn dense_derivative(&self, t: f64, out: &mut [f64], span: Range<usize>) -> bool {
        each!(self, s => s.dense_derivative(t, out, span))
    }
}
