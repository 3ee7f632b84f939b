//! Dormand–Prince 5(4) on problems with closed-form solutions.

use crate::error::{IntegrationError, Location};
use crate::integrate::{advance, DormandPrince, OdeSystem, StepLimits, Stepper, Tolerances};

/// y1' = y2, y2' = −y1 (harmonic oscillator) and y3' = y3 (1 − y3) (logistic):
/// smooth, with exact solution (sin t, cos t, 1/(1 + 3 e^{−t})) from (0, 1, 1/4).
struct Smooth;
impl OdeSystem for Smooth {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -y[0];
        dy[2] = y[2] * (1.0 - y[2]);
    }
    fn locate(&self, index: usize) -> Location {
        Location { kind: "node", index, field: "y", s: 0.0 }
    }
}
fn exact(t: f64) -> [f64; 3] {
    [t.sin(), t.cos(), 1.0 / (1.0 + 3.0 * (-t).exp())]
}

fn fixed_step_error(h: f64, t_end: f64) -> (f64, f64) {
    // A huge tolerance accepts every step; h_max fixes the size.
    let tol = Tolerances { rtol: 0.5, atol: vec![1e12; 3] };
    let mut st = DormandPrince::new(3, tol, StepLimits { h_min: 1e-14, h_max: h, max_steps: u64::MAX });
    let mut sys = Smooth;
    st.reset(&mut sys, 0.0, &[0.0, 1.0, 0.25]);
    let mut dense_err: f64 = 0.0;
    let mut buf = [0.0; 3];
    advance(&mut st, &mut sys, t_end, u64::MAX, |s, _| {
        let tm = 0.5 * (s.t_prev() + s.t());
        s.interpolate(tm, &mut buf, 0..3);
        let e = exact(tm);
        dense_err = dense_err.max((0..3).map(|i| (buf[i] - e[i]).abs()).fold(0.0, f64::max));
        true
    })
    .unwrap();
    let e = exact(t_end);
    let end_err = (0..3).map(|i| (st.y()[i] - e[i]).abs()).fold(0.0, f64::max);
    (end_err, dense_err)
}

/// Global error of DP5 falls as h⁵ (ratio 2⁵ = 32 per halving; observed
/// order between 4.7 and 5.3 allows for the pre-asymptotic terms), and the
/// dense output between steps is at least 4th-order accurate (local O(h⁵)).
#[test]
fn fifth_order_convergence_and_dense_output() {
    let hs = [0.2, 0.1, 0.05];
    let errs: Vec<(f64, f64)> = hs.iter().map(|&h| fixed_step_error(h, 4.0)).collect();
    for w in errs.windows(2) {
        let order = (w[0].0 / w[1].0).log2();
        assert!((4.7..5.3).contains(&order), "observed order {order} from {errs:?}");
        let dense_order = (w[0].1 / w[1].1).log2();
        assert!(dense_order > 3.8, "dense-output order {dense_order} from {errs:?}");
    }
}

/// Adaptive control meets the tolerance: the global error at rtol 1e-9 is
/// within a small multiple of it (DP5 global error ~ rtol × (few units)).
#[test]
fn adaptive_steps_meet_tolerance() {
    let tol = Tolerances { rtol: 1e-9, atol: vec![1e-12; 3] };
    let mut st = DormandPrince::new(3, tol, StepLimits::default());
    let mut sys = Smooth;
    st.reset(&mut sys, 0.0, &[0.0, 1.0, 0.25]);
    advance(&mut st, &mut sys, 10.0, u64::MAX, |_, _| true).unwrap();
    let e = exact(10.0);
    let err = (0..3).map(|i| (st.y()[i] - e[i]).abs()).fold(0.0, f64::max);
    assert!(err < 1e-7, "error {err}");
    assert_eq!(st.t(), 10.0, "must land exactly on t_end");
    let s = st.stats();
    assert_eq!(s.rhs_evals, 6 * (s.accepted + s.rejected) + 2, "FSAL: 6 evaluations per step + 2 at start");
}

/// y' = 1, but f is NaN beyond t = 1: every step across t = 1 is rejected
/// (never accepted), the step shrinks to h_min, and the error says when and where.
struct Blows;
impl OdeSystem for Blows {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, _y: &[f64], dy: &mut [f64]) {
        dy[0] = 1.0;
        dy[1] = if t > 1.0 { f64::NAN } else { 0.0 };
    }
    fn locate(&self, index: usize) -> Location {
        Location { kind: "node", index, field: "y", s: 0.0 }
    }
}

#[test]
fn nonfinite_states_are_rejected_then_reported() {
    let tol = Tolerances { rtol: 1e-6, atol: vec![1e-9; 2] };
    let mut st = DormandPrince::new(2, tol, StepLimits { h_min: 1e-10, h_max: 0.1, max_steps: u64::MAX });
    let mut sys = Blows;
    st.reset(&mut sys, 0.0, &[0.0, 0.0]);
    let err = advance(&mut st, &mut sys, 2.0, u64::MAX, |s, _| {
        assert!(s.y().iter().all(|v| v.is_finite()), "a non-finite step was accepted");
        true
    })
    .unwrap_err();
    match err {
        IntegrationError::NonFinite { t, location, .. } => {
            assert!((t - 1.0).abs() < 1e-6, "failed at t = {t}");
            assert_eq!(location.index, 1);
        }
        e => panic!("wrong error {e:?}"),
    }
    assert!(st.stats().rejected_nonfinite >= 10);
    assert!(st.t() <= 1.0);
}

/// The step-count limit is an error, not a hang.
#[test]
fn step_limit_is_an_error() {
    let tol = Tolerances { rtol: 1e-12, atol: vec![1e-14; 3] };
    let mut st = DormandPrince::new(3, tol, StepLimits::default());
    let mut sys = Smooth;
    st.reset(&mut sys, 0.0, &[0.0, 1.0, 0.25]);
    let e = advance(&mut st, &mut sys, 100.0, 50, |_, _| true).unwrap_err();
    assert!(matches!(e, IntegrationError::TooManySteps { max_steps: 50, .. }));
}

/// numerics.hold_friction is a treatment of the IMEX stages: asked of
/// Dormand–Prince it is refused, and the error names the field and why.
#[test]
fn hold_friction_is_refused_for_dormand_prince() {
    use crate::simulation::{Numerics, Scheme};
    let n = Numerics { integrator: Scheme::Dopri5, hold_friction: true, ..Numerics::default() };
    let message = n.validate().unwrap_err().to_string();
    assert!(message.contains("hold_friction") && message.contains("imex"), "{message}");
    assert!(Numerics { hold_friction: true, ..Numerics::default() }.validate().is_ok());
}
