//! Error values. Bad input and failed integrations are values, never panics.

use std::fmt;

/// Where in the state vector something happened: a node or an element, and
/// the field (e.g. `Omega_z`, `gamma_x`).
#[derive(Debug, Clone, PartialEq)]
pub struct Location {
    /// `"node"` or `"element"`.
    pub kind: &'static str,
    /// Node or element index (0 at the surface).
    pub index: usize,
    /// Field name with component, e.g. `v_x`, `q_0`, `kappa_z`.
    pub field: &'static str,
    /// Arc length of the node or element centre, m from the surface.
    pub s: f64,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} at {} {} (s = {:.3} m from the surface)", self.field, self.kind, self.index, self.s)
    }
}

/// A failed time integration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntegrationError {
    /// The step size fell below the minimum because the solution went non-finite.
    #[error("the solution went non-finite at t = {t:.9} s (step {h:.3e} s, below h_min after repeated rejections): first non-finite value is {location}")]
    NonFinite { t: f64, h: f64, location: Location },
    /// The error controller asked for a step below the minimum.
    #[error("step size {h:.3e} s fell below h_min = {h_min:.3e} s at t = {t:.9} s; the largest scaled error is in {location}")]
    StepTooSmall { t: f64, h: f64, h_min: f64, location: Location },
    /// The step-count limit was reached.
    #[error("the step-count limit {max_steps} was reached at t = {t:.9} s")]
    TooManySteps { t: f64, max_steps: u64 },
    /// The step from `t` was given up on request (an interrupt while it ran
    /// long): the state is that of the last accepted step, at `t`. Not a
    /// failure: [`crate::simulation::Simulation::advance`] returns it as
    /// [`crate::simulation::Stop::Abandoned`].
    #[error("the step from t = {t:.9} s was given up on request; the state is the last accepted step's")]
    Abandoned { t: f64 },
}

impl IntegrationError {
    /// Time at which the failure happened, s.
    pub fn time(&self) -> f64 {
        match self {
            Self::NonFinite { t, .. }
            | Self::StepTooSmall { t, .. }
            | Self::TooManySteps { t, .. }
            | Self::Abandoned { t } => *t,
        }
    }
    /// Where it happened, when known.
    pub fn location(&self) -> Option<&Location> {
        match self {
            Self::NonFinite { location, .. } | Self::StepTooSmall { location, .. } => Some(location),
            Self::TooManySteps { .. } | Self::Abandoned { .. } => None,
        }
    }
}

/// Any error of the crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// Non-physical or inconsistent input: the field, its value and the rule.
    #[error("{field} = {value}: {rule}")]
    InvalidInput { field: String, value: String, rule: String },
    /// A required key left out of a record.
    #[error("{field} is missing")]
    Missing { field: String },
    #[error(transparent)]
    Integration(#[from] IntegrationError),
}

impl Error {
    pub fn invalid(field: impl Into<String>, value: impl fmt::Display, rule: impl Into<String>) -> Self {
        Error::InvalidInput { field: field.into(), value: value.to_string(), rule: rule.into() }
    }
}

/// Checks that a number is finite and (optionally) within bounds.
pub(crate) fn check(field: &str, value: f64, ok: bool, rule: &str) -> Result<(), Error> {
    if !value.is_finite() {
        return Err(Error::invalid(field, value, "must be a finite number"));
    }
    if !ok {
        return Err(Error::invalid(field, value, rule));
    }
    Ok(())
}
