//! Multirate stepping for the IMEX stepper (`numerics.multirate`): when a
//! step's error sits on a few stations (the nodes on the wall, whose friction
//! switches branch), those stations take shorter steps inside it and the
//! rest of the string keeps the long one. The strategy is that of Savcenco,
//! Hundsdorfer & Verwer, *BIT* 47 (2007) 137–155, with the ARK3(2)4L[2]SA
//! step on both levels:
//!
//! 1. the whole state takes a step H (the ordinary trial step);
//! 2. if its error norm exceeds 1, the stations with the largest shares of
//!    the squared error are marked until the rest holds at most
//!    [`REFINE_TARGET`] of its half of the budget; the marked stations,
//!    widened by [`BUFFER`] stations and snapped to multiples of [`SNAP`],
//!    make the windows;
//! 3. each window is stepped again over [t, t + H] with its own adaptive
//!    steps, its implicit part the chains restricted to it, and its two
//!    neighbour stations' values taken from the long step's cubic Hermite
//!    interpolant (their stiff couplings a forcing of the implicit stages).
//!    A window's error norm counts its squared errors against the other half
//!    of the budget of the whole state, so a window step is held to the
//!    share of the norm it would have had in a step of the whole state;
//! 4. the windows' edge mismatch with the long step's values is added to
//!    the error of the rest; the step is accepted with the windows' values
//!    if that is ≤ 1 (else rejected), and the next H follows from it.
//!
//! A step whose windows would hold more than [`MAX_SHARE`] of the stations
//! (or more than [`MAX_WINDOWS`] windows) is rejected as in single-rate
//! stepping. Dense output inside a window comes from its own steps. All of
//! it is deterministic: windows, their step sizes (the first from the long
//! step's error on the window, not from history) and every sum are fixed by
//! the state, so a checkpoint resumes bit for bit and any thread count gives
//! the same result.

use super::chains::{ChainOperator, FactorCache};
use super::control::Trial;
use super::tableau::{hermite, on_ladder, Stages, CONTROL, GAMMA, NONFINITE_SHRINK};
use super::vecops::{error_norm, first_nonfinite, max_scaled_error, n_chunks, ErrorPart};
use super::Abandon;
use super::{OdeSystem, Stats, StepLimits, Tolerances};
use crate::error::IntegrationError;
use rayon::prelude::*;
use std::ops::Range;

/// Moves the entries of `entries` whose index lies in `span` to its front;
/// returns how many.
fn keep_in(span: &Range<usize>, entries: &mut [(usize, f64)]) -> usize {
    let mut n = 0;
    for k in 0..entries.len() {
        if span.contains(&entries[k].0) {
            entries[n] = entries[k];
            n += 1;
        }
    }
    n
}

/// Stations a window reaches beyond the stations whose error it takes. The
/// rest of the string steps with the long step's values of the window's
/// edge, which are off near the contact; that mismatch counts as the rest's
/// error ([`Multirate::refine`]) and, measured on the paper's collar in
/// rolling whirl, held the long step to 5·10⁻⁴ s with the edge 36 stations
/// (180 m of pipe) above the contact, 8·10⁻⁴ s at 68.
const BUFFER: usize = 64;
/// Window edges lie on multiples of this many stations, so that a window
/// (and its operator and factorisations) changes only when the stations
/// carrying the error move this far.
const SNAP: usize = 32;
/// Most windows in one step.
const MAX_WINDOWS: usize = 4;
/// A step is refined only if its windows hold at most this share of the
/// stations: beyond it a shorter step of the whole state costs about as much.
const MAX_SHARE: f64 = 0.75;
/// Share of the squared error budget left to the stations outside the windows.
const SLOW_SHARE: f64 = 0.5;
/// Share of the slow budget the stations outside a step's windows may hold:
/// windows are taken only where the error is concentrated enough that the
/// rest could take a clearly longer step (norm ≤ √0.1 ≈ 0.32: ≥ 1.4× at
/// order 3). With the budget itself as the target (the first release) the
/// whole string on the wall took windows at err 1.0–1.5, the rest sat at
/// 0.5–0.9 of its budget and the edge mismatch (up to 25× the budget)
/// rejected one long step in five; in collar whirl the rest holds 10⁻⁵ of
/// it, and any target from 10⁻⁴ to 1 takes the same windows.
const REFINE_TARGET: f64 = 0.1;
/// The same for an accepted single-rate step to grow on the error outside
/// would-be windows ([`Multirate::slow_error`]): a tenth of the above, so
/// that the grown step's rest still meets it.
const GROW_TARGET: f64 = 0.01;
/// Window operators kept (with their factorisations), and factorisations each.
const MAX_OPS: usize = 8;
const WINDOW_CACHE: usize = 6;

/// The long step a window re-steps: from (t, y), f0 = f(t, y), to t_end (s).
#[derive(Clone, Copy)]
struct LongStep<'a> {
    t: f64,
    t_end: f64,
    y: &'a [f64],
    f0: &'a [f64],
}

/// The operator of one window of stations and its factorisations.
#[derive(Debug, Clone)]
struct WindowOp {
    stations: Range<usize>,
    op: ChainOperator,
    cache: FactorCache,
    /// When this operator was last used (for eviction).
    used: u64,
}

/// A window of the last accepted step, with the points of its own steps
/// (time, state and derivative on its span) for dense output.
#[derive(Debug, Clone, Default)]
struct Window {
    span: Range<usize>,
    times: Vec<f64>,
    ys: Vec<f64>,
    fs: Vec<f64>,
}

/// The multirate part of [`super::ArkImex`]: its buffers and window operators.
#[derive(Debug, Clone)]
pub struct Multirate {
    /// (stations, components per station).
    stations: usize,
    len: usize,
    /// Per station, the sum of its squared scaled errors in the long step.
    station_err: Vec<f64>,
    order: Vec<usize>,
    marked: Vec<bool>,
    /// The windows (stations) [`Self::select`] found.
    found: [Range<usize>; MAX_WINDOWS],
    windows: Vec<Window>,
    /// Windows of the last accepted step (0: it was single-rate).
    active: usize,
    ops: Vec<WindowOp>,
    /// A counter of window-operator uses (for evicting the least recent).
    uses: u64,
    s: Stages,
    y: Vec<f64>,
    y_new: Vec<f64>,
    /// f at the long step's end, on the windows' neighbour stations.
    f_end: Vec<f64>,
    /// The neighbours' values at a stage time (only their spans are used).
    ghost: Vec<f64>,
    /// The windows' own error profile of the last refined step (if tracked).
    profile: Vec<f64>,
    err_parts: Vec<ErrorPart>,
    /// Set from outside (an interrupt): give the long step up between two
    /// window steps, leaving the state at the last accepted step.
    abandon: Abandon,
}

impl Multirate {
    /// For a state of `stations` stations of `len` components (the last may
    /// be shorter), dimension `dim`; `abandon` as in [`super::ArkImex::set_abandon_flag`].
    pub fn new(stations: usize, len: usize, dim: usize, abandon: Abandon) -> Multirate {
        let z = || vec![0.0; dim];
        Multirate {
            stations,
            len,
            station_err: vec![0.0; stations],
            order: (0..stations).collect(),
            marked: vec![false; stations],
            found: std::array::from_fn(|_| 0..0),
            windows: (0..MAX_WINDOWS).map(|_| Window::default()).collect(),
            active: 0,
            ops: Vec::with_capacity(MAX_OPS),
            uses: 0,
            s: Stages::new(dim),
            y: z(),
            y_new: z(),
            f_end: z(),
            ghost: z(),
            profile: z(),
            err_parts: vec![(0.0, 0.0, 0); n_chunks(dim)],
            abandon,
        }
    }

    /// State indices of stations `st`.
    fn span(&self, st: Range<usize>, dim: usize) -> Range<usize> {
        st.start * self.len..(st.end * self.len).min(dim)
    }

    /// See [`super::ArkImex::set_abandon_flag`].
    pub fn set_abandon_flag(&mut self, flag: Abandon) {
        self.abandon = flag;
    }

    /// Forgets the last step's windows (a restart, or a single-rate step).
    pub fn clear(&mut self) {
        self.active = 0;
    }

    /// The windows for a trial step from y to `y_new` with error vector
    /// `err` (into `self.found`), taking the largest stations' errors until
    /// the rest is at most `target` of the slow share of the budget: how
    /// many windows, and the error norm of the stations outside them against
    /// that share (≤ √target); None if no windows are needed (the rest is
    /// within the target already) or the error is spread too wide for them.
    #[allow(clippy::too_many_arguments)]
    fn select(
        &mut self,
        tol: &Tolerances,
        y: &[f64],
        y_new: &[f64],
        err: &[f64],
        target: f64,
        switches: &[usize],
    ) -> Option<(usize, f64)> {
        let dim = y.len();
        let (ns, len) = (self.stations, self.len);
        let (atol, rtol) = (&tol.atol, tol.rtol);
        let scale = |i: usize| atol[i] + rtol * y[i].abs().max(y_new[i].abs());
        self.station_err.par_chunks_mut(64).enumerate().for_each(|(c, se)| {
            for (k, e) in se.iter_mut().enumerate() {
                let st = c * 64 + k;
                *e = (st * len..((st + 1) * len).min(dim))
                    .map(|i| {
                        let r = err[i] / scale(i);
                        r * r
                    })
                    .sum();
            }
        });
        // Mark the largest shares until the rest fits its budget.
        let budget = SLOW_SHARE * dim as f64;
        // A steep switch's component above its own tolerance (the long step
        // failed on it, see `max_scaled_error`) claims a window by itself.
        for &i in switches {
            let r = err[i] / scale(i);
            if r * r > 1.0 {
                self.station_err[i / len] += r * r * budget;
            }
        }
        let se = &self.station_err;
        let total: f64 = se.iter().sum();
        if total <= target * budget {
            return None;
        }
        // Largest first, ties by station (a total order: the same marks
        // whatever the order held before, so a resumed run marks alike).
        // Only the share of stations windows may hold can be marked: if the
        // rest of them holds too much, no windows (O(n), no sort).
        for (i, o) in self.order.iter_mut().enumerate() {
            *o = i;
        }
        let first = |a: &usize, b: &usize| se[*b].total_cmp(&se[*a]).then(a.cmp(b));
        let most = ((MAX_SHARE * ns as f64) as usize).min(ns);
        if most < ns {
            self.order.select_nth_unstable_by(most, first);
            let top: f64 = self.order[..most].iter().map(|&k| se[k]).sum();
            if total - top > target * budget {
                return None;
            }
        }
        self.order[..most].sort_unstable_by(first);
        self.marked.fill(false);
        let mut rest = total;
        for &k in &self.order[..most] {
            if rest <= target * budget {
                break;
            }
            rest -= se[k];
            self.marked[k] = true;
        }
        if rest > target * budget {
            return None;
        }
        // Windows: marked stations widened and snapped, overlapping ones merged.
        let found = &mut self.found;
        let mut count = 0;
        for k in (0..ns).filter(|&k| self.marked[k]) {
            // No stretch of the rest shorter than SNAP stations, at the ends
            // or between windows: all of it would be edge.
            let lo = k.saturating_sub(BUFFER) / SNAP * SNAP;
            let lo = if lo < SNAP { 0 } else { lo };
            let hi = ((k + BUFFER + 1).div_ceil(SNAP) * SNAP).min(ns);
            let hi = if ns - hi < SNAP { ns } else { hi };
            if count > 0 && lo < found[count - 1].end + SNAP {
                found[count - 1].end = found[count - 1].end.max(hi);
                continue;
            }
            if count == MAX_WINDOWS {
                return None;
            }
            found[count] = lo..hi;
            count += 1;
        }
        let in_windows: usize = found[..count].iter().map(|w| w.len()).sum();
        if count == 0 || in_windows as f64 > MAX_SHARE * ns as f64 {
            return None;
        }
        // The error left outside the windows, in station order (deterministic).
        let mut outside = 0.0;
        let mut next = 0;
        for w in &found[..count] {
            outside += se[next..w.start].iter().sum::<f64>();
            next = w.end;
        }
        outside += se[next..].iter().sum::<f64>();
        Some((count, (outside / budget).sqrt()))
    }

    /// For an accepted single-rate step (error vector `err`): the error norm
    /// the next step may grow on — that of the stations outside windows
    /// holding all but [`GROW_TARGET`] of the slow share, against the
    /// [`REFINE_TARGET`] the longer step's windows must meet, if the error
    /// sits on a few stations (the next, longer step then re-steps them);
    /// None if it does not.
    pub fn slow_error(&mut self, tol: &Tolerances, y: &[f64], y_new: &[f64], err: &[f64]) -> Option<f64> {
        self.select(tol, y, y_new, err, GROW_TARGET, &[]).map(|(_, e)| e / REFINE_TARGET.sqrt())
    }

    /// After a trial step (t, h) from y (with f0 = f(t, y)) to `y_new` whose
    /// error norm exceeded 1 (`err` its error vector): re-steps the stations
    /// that carry the error in windows and writes their values into `y_new`.
    /// Ok(Some(e)): done, e the error norm of the stations outside the
    /// windows against their share of the budget, with the windows' edge
    /// mismatch (accept if e ≤ 1, else reject and shrink on e); the
    /// windows' part of `err` is zeroed and their own errors added to
    /// `profile` (if tracked). Ok(None): the error is spread too wide —
    /// reject the step as usual. Units: t, h in s.
    #[allow(clippy::too_many_arguments)]
    pub fn refine<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        full: &ChainOperator,
        tol: &Tolerances,
        limits: &StepLimits,
        t: f64,
        t_end: f64,
        y: &[f64],
        f0: &[f64],
        y_new: &mut [f64],
        err: &mut [f64],
        stats: &mut Stats,
        track: bool,
        switches: &[usize],
    ) -> Result<Option<f64>, IntegrationError> {
        self.active = 0;
        let dim = y.len();
        let ns = self.stations;
        let Some((count, err_slow)) = self.select(tol, y, y_new, err, REFINE_TARGET, switches) else {
            return Ok(None);
        };
        let found = self.found.clone();

        // f at the long step's end on the neighbour stations (the windows
        // only take them over after every neighbour is evaluated).
        sys.hold_branches(false);
        for w in &found[..count] {
            for g in neighbours(w, ns) {
                sys.rhs_stations(t_end, y_new, &mut self.f_end, g..g + 1);
            }
        }
        sys.hold_branches(true);
        let long = LongStep { t, t_end, y, f0 };
        let mut mismatch = 0.0;
        for (wi, w) in found[..count].iter().enumerate() {
            let share: f64 = self.station_err[w.clone()].iter().sum();
            mismatch += self.step_window(sys, full, tol, limits, &long, y_new, (wi, w.clone(), share), stats, track)?;
        }
        for w in &found[..count] {
            err[self.span(w.clone(), dim)].fill(0.0);
        }
        self.active = count;
        // The rest of the string stepped with the long step's values of the
        // windows' edge stations: their mismatch with the windows' own
        // counts as its error (a partitioned step's coupling error; left
        // out, it grew 150× a step at the foot of a window that stopped five
        // stations above the bit).
        let budget = SLOW_SHARE * dim as f64;
        Ok(Some((err_slow * err_slow + mismatch / budget).sqrt()))
    }

    /// Steps window `wi` (stations `st`, `share` the long step's squared
    /// scaled error on them) over the long step in its own steps and writes
    /// its values into `y_new`.
    #[allow(clippy::too_many_arguments)]
    fn step_window<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        full: &ChainOperator,
        tol: &Tolerances,
        limits: &StepLimits,
        long: &LongStep,
        y_new: &mut [f64],
        (wi, st, share): (usize, Range<usize>, f64),
        stats: &mut Stats,
        track: bool,
    ) -> Result<f64, IntegrationError> {
        let LongStep { t, t_end, y, f0 } = *long;
        let dim = y.len();
        let ns = self.stations;
        let span = self.span(st.clone(), dim);
        let slot = self.window_op(full, st.clone(), dim);
        let ghosts: [Option<Range<usize>>; 2] = {
            let mut g = neighbours(&st, ns).map(|k| self.span(k..k + 1, dim));
            [g.next(), g.next()]
        };
        // A window's squared errors count against the rest of the budget.
        let budget = (1.0 - SLOW_SHARE) * dim as f64;
        let norm_scale = (span.len() as f64 / budget).sqrt();
        // First step from the long step's error on the window, as if it grew
        // only as h: a step across friction switches is first order there
        // (measured: the order-3 guess had 4× the window rejections).
        let h_long = t_end - t;
        let e_long = (share / budget).sqrt();
        let mut h = (0.9 * h_long / e_long.max(1e-10)).min(0.5 * h_long);
        let Multirate { s, y: yf, y_new: yf_new, f_end, ghost, err_parts, ops, windows, profile, abandon, .. } = self;
        if track {
            profile[span.clone()].fill(0.0);
        }
        let win = &mut windows[wi];
        win.span = span.clone();
        win.times.clear();
        win.ys.clear();
        win.fs.clear();
        win.times.push(t);
        win.ys.extend_from_slice(&y[span.clone()]);
        win.fs.extend_from_slice(&f0[span.clone()]);
        yf[span.clone()].copy_from_slice(&y[span.clone()]);
        s.k[0][span.clone()].copy_from_slice(&f0[span.clone()]);
        // The neighbours' values: the long step's cubic Hermite interpolant.
        let fill = |buf: &mut [f64], tau: f64| {
            for g in ghosts.iter().flatten() {
                let g = g.clone();
                let ends = [&y[g.clone()], &y_new[g.clone()], &f0[g.clone()], &f_end[g.clone()]];
                hermite((tau - t) / h_long, h_long, ends, &mut buf[g], false);
            }
        };
        let wop = &mut ops[slot];
        let (mut tf, mut err_old, mut rejected_last) = (t, 1e-4, false);
        let (atol, rtol) = (&tol.atol, tol.rtol);
        while tf < t_end {
            // A window can take thousands of steps inside one long step when
            // its contact crawls: an interrupt must not wait for them all.
            if abandon.requested() {
                return Err(IntegrationError::Abandoned { t });
            }
            let mut tail = [(0usize, 0.0f64); 8];
            let n_tail = sys.stiff_diagonal(tf, yf, &mut tail);
            let mut kept = tail;
            let n_kept = keep_in(&span, &mut kept[..n_tail]);
            assert!(wop.op.set_tail(&kept[..n_kept]), "stiff diagonal entries must lie at the end of a chain");
            let raw = if sys.stiff_diagonal_switches() { n_kept } else { 0 };
            let raw_at: [usize; 8] = std::array::from_fn(|k| kept[k].0);
            loop {
                let proposal = on_ladder(h.min(limits.h_max)).max(limits.h_min);
                let trial = Trial::towards(proposal, tf, t_end);
                let hs = trial.h;
                let WindowOp { op, cache, .. } = &mut *wop;
                let fslot = match cache.get(op, hs * GAMMA, &mut stats.factorizations) {
                    Ok(k) if op.refresh_tail(cache.slot_mut(k)).is_ok() => k,
                    _ => {
                        h = hs * NONFINITE_SHRINK;
                        stats.window_rejected += 1;
                        if h < limits.h_min {
                            return Err(IntegrationError::StepTooSmall {
                                t: tf,
                                h,
                                h_min: limits.h_min,
                                location: sys.locate(span.start),
                            });
                        }
                        continue;
                    }
                };
                s.trial(
                    op,
                    cache.slot(fslot),
                    true,
                    tf,
                    hs,
                    yf,
                    yf_new,
                    span.clone(),
                    &raw_at[..raw],
                    |tau, stage, out| {
                        fill(stage, tau);
                        sys.rhs_stations(tau, stage, out, st.clone());
                    },
                    |tau, c, out| {
                        fill(ghost, tau);
                        full.add_window_couplings(st.clone(), ghost, c, out);
                    },
                );
                stats.window_station_steps += st.len() as u64;
                let (rms, worst) = error_norm(
                    1.0,
                    [1.0],
                    [&s.err[span.clone()]],
                    &yf[span.clone()],
                    &yf_new[span.clone()],
                    &atol[span.clone()],
                    rtol,
                    &mut err_parts[..n_chunks(span.len())],
                );
                let e = (rms * norm_scale).max(max_scaled_error(&raw_at[..raw], &s.err, yf, yf_new, atol, rtol));
                if !e.is_finite() {
                    stats.window_rejected += 1;
                    h = hs * NONFINITE_SHRINK;
                    if h < limits.h_min {
                        let bad = first_nonfinite(&s.k[0][span.clone()]).unwrap_or(worst) + span.start;
                        return Err(IntegrationError::NonFinite { t: tf, h: hs, location: sys.locate(bad) });
                    }
                    rejected_last = true;
                    continue;
                }
                if e <= 1.0 {
                    if track {
                        for i in span.clone() {
                            let r = s.err[i] / (atol[i] + rtol * yf[i].abs().max(yf_new[i].abs()));
                            profile[i] += r * r;
                        }
                    }
                    h = CONTROL.accepted(&trial, e, err_old, rejected_last);
                    err_old = e.max(1e-4);
                    std::mem::swap(yf, yf_new);
                    tf = trial.end(tf, t_end);
                    // f at the new point, its branches decided afresh and held next.
                    sys.hold_branches(false);
                    fill(yf, tf);
                    sys.rhs_stations(tf, yf, &mut s.k[0], st.clone());
                    sys.mark_branches_stations(st.clone());
                    sys.hold_branches(true);
                    stats.window_steps += 1;
                    win.times.push(tf);
                    win.ys.extend_from_slice(&yf[span.clone()]);
                    win.fs.extend_from_slice(&s.k[0][span.clone()]);
                    break;
                }
                stats.window_rejected += 1;
                h = CONTROL.rejected(hs, e);
                rejected_last = true;
                if h < limits.h_min {
                    return Err(IntegrationError::StepTooSmall {
                        t: tf,
                        h,
                        h_min: limits.h_min,
                        location: sys.locate(span.start + worst),
                    });
                }
            }
        }
        // The edge stations' values the rest of the string stepped with (the
        // long step's) against the window's own: what the rest was off by.
        let len = self.len;
        let mut mismatch = 0.0;
        for k in [(st.start > 0).then_some(st.start), (st.end < ns).then(|| st.end - 1)].into_iter().flatten() {
            for i in k * len..((k + 1) * len).min(dim) {
                let r = (yf[i] - y_new[i]) / (atol[i] + rtol * y[i].abs().max(y_new[i].abs()));
                mismatch += r * r;
            }
        }
        y_new[span.clone()].copy_from_slice(&yf[span]);
        Ok(mismatch)
    }

    /// The slot of the operator of window `st`, made now if it is not kept.
    fn window_op(&mut self, full: &ChainOperator, st: Range<usize>, dim: usize) -> usize {
        self.uses += 1;
        if let Some(k) = self.ops.iter().position(|w| w.stations == st) {
            self.ops[k].used = self.uses;
            return k;
        }
        let op = full.window(st.clone(), self.span(st.clone(), dim));
        let cache = FactorCache::new(&op, WINDOW_CACHE);
        let w = WindowOp { stations: st, op, cache, used: self.uses };
        if self.ops.len() < MAX_OPS {
            self.ops.push(w);
            return self.ops.len() - 1;
        }
        let k = (0..self.ops.len()).min_by_key(|&k| self.ops[k].used).unwrap();
        self.ops[k] = w;
        k
    }

    /// Adds the error profile of the last accepted step's windows to
    /// `profile` (see `ArkImex::track_error_profile`).
    pub fn add_profile(&self, profile: &mut [f64]) {
        for w in &self.windows[..self.active] {
            for i in w.span.clone() {
                profile[i] += self.profile[i];
            }
        }
    }

    /// Overwrites the windows' spans of `out`, within `span`, with their own
    /// dense output at t (cubic Hermite over the window step holding t);
    /// `derivative` gives its time derivative instead.
    pub fn interpolate(&self, t: f64, out: &mut [f64], span: Range<usize>, derivative: bool) {
        for w in &self.windows[..self.active] {
            let (lo, hi) = (w.span.start.max(span.start), w.span.end.min(span.end));
            if lo >= hi {
                continue;
            }
            let n = w.span.len();
            let j = w.times.partition_point(|&tj| tj < t).clamp(1, w.times.len() - 1);
            let (t0, t1) = (w.times[j - 1], w.times[j]);
            // The part of the window's stored points on lo..hi.
            let at = |k: usize| (k * n + lo - w.span.start)..(k * n + hi - w.span.start);
            let (y0, y1) = (&w.ys[at(j - 1)], &w.ys[at(j)]);
            let (f0, f1) = (&w.fs[at(j - 1)], &w.fs[at(j)]);
            hermite((t - t0) / (t1 - t0), t1 - t0, [y0, y1, f0, f1], &mut out[lo..hi], derivative);
        }
    }
}

/// The stations either side of window `w` that exist.
fn neighbours(w: &Range<usize>, stations: usize) -> impl Iterator<Item = usize> {
    let below = w.start.checked_sub(1);
    let above = (w.end < stations).then_some(w.end);
    below.into_iter().chain(above)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The window selection of step 2: an error that sits on a few stations
    /// (a collar on the wall) gets one window over them, widened by the
    /// buffer and snapped; an error spread along the string with a few
    /// stations somewhat above the rest (the whole string on the wall) gets
    /// none, although marking those stations would bring the rest just under
    /// its budget — the case where the windows' edge mismatch rejected one
    /// long step in five. Synthetic errors with atol = 1, rtol = 0, so each
    /// entry is its own scaled error.
    #[test]
    fn windows_only_where_the_error_is_concentrated() {
        let (ns, len) = (400, 19);
        let dim = ns * len;
        let tol = Tolerances { rtol: 0.0, atol: vec![1.0; dim] };
        let (y, y_new) = (vec![0.0; dim], vec![0.0; dim]);
        let mut mr = Multirate::new(ns, len, dim, Default::default());
        let with = |f: &dyn Fn(usize) -> f64| (0..dim).map(|i| f(i / len)).collect::<Vec<f64>>();

        // 20 stations at 10, the rest at 10⁻³: the rest holds 2·10⁻⁶ of its budget.
        let collar = with(&|k| if (100..120).contains(&k) { 10.0 } else { 1e-3 });
        for target in [REFINE_TARGET, GROW_TARGET] {
            let (count, rest) =
                mr.select(&tol, &y, &y_new, &collar, target, &[]).expect("a concentrated error takes windows");
            assert_eq!(count, 1);
            // 100 − 64 = 36 → 32; 120 + 64 = 184 → 192 (multiples of SNAP).
            assert_eq!(mr.found[0], 32..192);
            assert!(rest < 1e-2, "error left outside the window: {rest}");
        }

        // 40 stations at 3, the others at 0.6: the whole state's norm is
        // 1.11; marking the 40 leaves the rest at 0.65 of its budget (a window
        // at target 1, as the first release took it), but bringing it under a
        // tenth would take 345 of the 400 stations.
        let spread = with(&|k| if (100..140).contains(&k) { 3.0 } else { 0.6 });
        let norm: f64 = (spread.iter().map(|e| e * e).sum::<f64>() / dim as f64).sqrt();
        assert!(norm > 1.0, "a rejected step ({norm})");
        assert!(mr.select(&tol, &y, &y_new, &spread, 1.0, &[]).is_some());
        assert!(mr.select(&tol, &y, &y_new, &spread, REFINE_TARGET, &[]).is_none());
        assert!(mr.slow_error(&tol, &y, &y_new, &spread).is_none());
    }
}
