//! Step-size control shared by the adaptive steppers: landing on the stop
//! time, the PI controller of Hairer's DOPRI5 (with Lund stabilisation) on
//! acceptance, and the shrink on rejection. Each stepper supplies the
//! constants that suit its order.

/// Controller constants; `expo1` = 1/(p̂+1) − 0.75·β for an embedded order p̂.
#[derive(Debug, Clone, Copy)]
pub struct Controller {
    pub safety: f64,
    /// Smallest step ratio per step (largest decrease 1/fac_min).
    pub fac_min: f64,
    /// Largest step increase per step.
    pub fac_max: f64,
    pub beta: f64,
    pub expo1: f64,
    /// An accepted step grows only if the controller asks for at least this
    /// factor, else it keeps its size (1 for none; RADAU5 uses 1.2 so that a
    /// factorisation is not redone for a small rise).
    pub grow_min: f64,
}

/// The size of one trial step towards `t_stop`.
#[derive(Debug, Clone, Copy)]
pub struct Trial {
    /// The step to try, s.
    pub h: f64,
    /// The step the controller proposed, s (≥ h).
    pub proposal: f64,
    /// t_stop − t, s; the step ends exactly on t_stop when h == remaining.
    pub remaining: f64,
}

impl Trial {
    /// Lands exactly on t_stop and avoids a sliver of a last step.
    pub fn towards(proposal: f64, t: f64, t_stop: f64) -> Trial {
        let remaining = t_stop - t;
        let h = if proposal >= remaining {
            remaining
        } else if proposal > 0.9 * remaining {
            0.5 * remaining
        } else {
            proposal
        };
        Trial { h, proposal, remaining }
    }
    /// Whether the step was cut short to land on t_stop.
    pub fn truncated(&self) -> bool {
        self.h < self.proposal
    }
    /// The time at the end of the step.
    pub fn end(&self, t: f64, t_stop: f64) -> f64 {
        if self.h == self.remaining {
            t_stop
        } else {
            t + self.h
        }
    }
}

impl Controller {
    /// Next step after accepting `trial` with scaled error `err` ≤ 1, given
    /// the previous accepted error `err_old` and whether this step followed
    /// a rejection.
    pub fn accepted(&self, trial: &Trial, err: f64, err_old: f64, rejected_last: bool) -> f64 {
        let fac = err.powf(self.expo1) / err_old.powf(self.beta);
        let fac = (fac / self.safety).clamp(1.0 / self.fac_max, 1.0 / self.fac_min);
        let h_new = trial.h / fac;
        if rejected_last {
            h_new.min(trial.h)
        } else if trial.truncated() {
            // A step cut short to land on t_stop says nothing against the proposal.
            h_new.max(trial.proposal)
        } else if h_new > trial.h && h_new < self.grow_min * trial.h {
            trial.h
        } else {
            h_new
        }
    }
    /// Next trial after rejecting step h with scaled error `err` > 1.
    pub fn rejected(&self, h: f64, err: f64) -> f64 {
        h / (1.0 / self.fac_min).min(err.powf(self.expo1) / self.safety)
    }
}
