//! The static settle of a string laid along a deviated hole (docs/model.md
//! "Well paths"): from the state on the hole axis (`Model::initial_state`)
//! to the string at rest on the low side and on the walls of the bends,
//! before the spin-up starts.
//!
//! A damped run: the model at rest (no rotary speed, bit torque, friction,
//! eccentric load or fluid torque, no disturbances) with a viscous damping
//! c ρ_s S v and c J Ω added to every node and, on the nodes touching the
//! wall, a normal damping 2√(k_p ρ_s S)(u·v) that makes the penalty spring
//! critically damped (left ringing at √(k_p/ρ_s S) ≈ 2000 rad/s, a node's
//! position error at the tolerance's level, 10⁻⁷ m, is a force error of
//! k_p·10⁻⁷ = 10 N/m: 5 % of a pipe's weight), integrated by the IMEX stepper
//! until the static residual — the largest node acceleration |v̇| of the
//! state with its velocities set to zero (net elastic, weight and wall
//! forces; no damping force), in units of g — falls below the stated
//! tolerance. The settled state is that state at rest. Frictionless, so the axial force along the path is the
//! one of a frictionless string (as the vertical hole's start, model.md §5);
//! the wall's friction builds up as the string starts turning.

use crate::error::Error;
use crate::integrate::{self, ArkImex, ChainOperator, StepLimits, Stepper, Tolerances};
use crate::model::state::*;
use crate::model::{Model, Params};

/// Simulated time between residual checks, s.
const CHECK_EVERY: f64 = 0.05;

/// How the settle is run and when it is done.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SettleSettings {
    /// Damping rate c, 1/s.
    pub damping: f64,
    /// Static residual to reach, in g (dimensionless).
    pub residual: f64,
    /// Longest settle, simulated s.
    pub max_time: f64,
}

/// What the settle did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SettleReport {
    /// Simulated settle time, s.
    pub time: f64,
    /// Static residual reached, g.
    pub residual: f64,
    /// Node of the largest residual.
    pub node: usize,
    /// Accepted steps.
    pub steps: u64,
}

/// The model at rest, for the settle.
fn at_rest(params: &Params) -> Params {
    let mut p = params.clone();
    p.operating.rpm = 0.0;
    p.operating.bit_torque = 0.0;
    p.bit.torque_law = crate::model::BitTorqueLaw::Constant; // with T_b = 0: no bit torque, whatever the law
    p.top_drive.model = crate::model::TopDriveModel::Speed; // held still at rest
    p.physics.friction = false;
    p.physics.eccentricity = false;
    p.physics.fluid_torque = false;
    p
}

/// Static residual of `y`: the net force of the state at rest (its
/// velocities and spins set to zero, so no damping force counts), as the
/// largest node acceleration |v̇| over the nodes below the surface, in g;
/// and its node. `at_rest` is a workspace. Forces only: the sections' tiny
/// rotary inertia turns a nano-radian ringing of the stiff shear–rotation
/// modes (left at the tolerances' level by the stepper) into angular
/// accelerations of tens of rad/s², which say nothing about the balance.
fn residual(model: &mut Model, y: &[f64], at_rest: &mut [f64], dy: &mut [f64]) -> (f64, usize) {
    at_rest.copy_from_slice(y);
    let bit = node_offset(model.n_nodes() - 1);
    let penetration = y[bit + PENETRATION];
    for i in 0..model.n_nodes() {
        let o = node_offset(i);
        at_rest[o + V..o + Q].fill(0.0);
    }
    if model.top_is_free() {
        // Not a velocity: the bit's penetration of the hole bottom.
        at_rest[bit + PENETRATION] = penetration;
    }
    let damping = model.settle_damping;
    model.settle_damping = 0.0;
    model.eval(0.0, at_rest, dy);
    model.settle_damping = damping;
    let g = if model.params.physics.g > 0.0 { model.params.physics.g } else { 1.0 };
    let mut worst = (0.0, 0);
    // The top's axial balance counts too when its hook load is held.
    let first = if model.top_is_free() { 0 } else { 1 };
    for i in first..model.n_nodes() {
        let o = node_offset(i);
        let a = if i == 0 { dy[o + V + 2].abs() / g } else { vec3(dy, o + V).norm() / g };
        if a > worst.0 || !a.is_finite() {
            worst = (a, i);
        }
    }
    worst
}

/// Settles `y` (the model's initial state along a deviated hole) in place,
/// stepping with `op`, the model's linear operator (`Model::linear_operator`,
/// the same for the run's and the settle's loads: it has them all off).
/// Errors if the residual is not reached within `settings.max_time`, naming
/// the setting, the residual and where it is largest.
pub fn settle(
    model: &Model,
    y: &mut [f64],
    op: ChainOperator,
    tol: Tolerances,
    limits: StepLimits,
    settings: SettleSettings,
) -> Result<SettleReport, Error> {
    let mut rest = model.clone();
    rest.params = at_rest(&model.params);
    rest.set_pushes(&[]);
    rest.schedule = Default::default();
    rest.settle_damping = settings.damping;
    let (mut dy, mut still) = (vec![0.0; y.len()], vec![0.0; y.len()]);
    let (mut r, mut node) = residual(&mut rest, y, &mut still, &mut dy);
    if r <= settings.residual {
        return Ok(SettleReport { time: 0.0, residual: r, node, steps: 0 });
    }
    let mut stepper = ArkImex::new(op, tol, limits);
    stepper.reset(&mut rest, 0.0, y);
    let mut t = 0.0;
    while t < settings.max_time {
        t = (t + CHECK_EVERY).min(settings.max_time);
        integrate::advance(&mut stepper, &mut rest, t, limits.max_steps, |_, _| true)?;
        (r, node) = residual(&mut rest, stepper.y(), &mut still, &mut dy);
        if !r.is_finite() {
            break;
        }
        if r <= settings.residual {
            // The state at rest whose residual this is.
            y.copy_from_slice(&still);
            y[node_offset(0) + OMEGA + 2] = model.rotary_speed(0.0).0;
            return Ok(SettleReport { time: t, residual: r, node, steps: stepper.stats().accepted });
        }
    }
    let s = model.grid.s_nodes[node];
    Err(Error::invalid(
        "settle_time",
        settings.max_time,
        format!(
            "the static settle along the well path did not converge: static residual {r:.3e} g at node {node} \
             ({s:.1} m from the surface) after {t:.2} s, above settle_residual = {:.1e} g; raise settle_time, \
             or settle_damping if the string still swings",
            settings.residual
        ),
    ))
}
