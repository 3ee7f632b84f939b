//! Boundary conditions of Eq. 28 as settled by model.md §4, and the start-up ramp.

/// Smooth start-up ramp r(t) ∈ [0, 1] and its rate ṙ (1/s): the quintic
/// "smootherstep" 10τ³ − 15τ⁴ + 6τ⁵, τ = t/t_ramp, whose first and second
/// derivatives vanish at both ends (so the integrator sees no kink).
/// `t_ramp = 0` gives the paper's step (r = 1 from t = 0).
#[inline(always)]
pub fn ramp(t: f64, t_ramp: f64) -> (f64, f64) {
    if t_ramp <= 0.0 || t >= t_ramp {
        return (1.0, 0.0);
    }
    if t <= 0.0 {
        return (0.0, 0.0);
    }
    let x = t / t_ramp;
    let r = x * x * x * (10.0 + x * (-15.0 + 6.0 * x));
    let dr = 30.0 * x * x * (1.0 - x) * (1.0 - x) / t_ramp;
    (r, dr)
}

/// Smooth sign tanh(x/ε) (model.md §3, ε documented in `Params::sign_eps`).
#[inline(always)]
pub fn smooth_sign(x: f64, eps: f64) -> f64 {
    let u = x / eps;
    // Beyond |u| = 20, 1 − tanh|u| < 1e-17 rounds to 0: tanh is exactly ±1
    // in f64, so the shortcut changes no result and skips libm's expm1 for
    // the spinning string's many nodes.
    let a = u.abs();
    if a >= 20.0 {
        return 1f64.copysign(u);
    }
    if a > 0.5 {
        // tanh|u| = 1 − 2/(e^{2|u|} + 1): one exp instead of libm's expm1
        // path (13 % of a contact step's time in a profile), within 2 ulp of
        // tanh here where there is no cancellation.
        return (1.0 - 2.0 / ((2.0 * a).exp() + 1.0)).copysign(u);
    }
    u.tanh()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ramp starts at 0, ends at 1, and ṙ is its derivative (central
    /// difference, error O(h²) ≈ 1e-9 at h = 1e-5).
    #[test]
    fn ramp_is_smooth_and_consistent() {
        assert_eq!(ramp(0.0, 5.0), (0.0, 0.0));
        assert_eq!(ramp(5.0, 5.0), (1.0, 0.0));
        assert_eq!(ramp(0.0, 0.0).0, 1.0);
        for &t in &[0.3, 1.7, 2.5, 4.9] {
            let h = 1e-5;
            let fd = (ramp(t + h, 5.0).0 - ramp(t - h, 5.0).0) / (2.0 * h);
            assert!((fd - ramp(t, 5.0).1).abs() < 1e-8);
        }
        assert!((ramp(2.5, 5.0).0 - 0.5).abs() < 1e-15);
    }

    /// The shortcut of smooth_sign beyond |x/ε| = 20 returns what tanh does.
    #[test]
    fn smooth_sign_shortcut_is_exact() {
        for u in [20.0, 20.5, 21.0, 25.0, 50.0, 1e3, 1e300] {
            assert_eq!(smooth_sign(u, 1.0), u.tanh());
            assert_eq!(smooth_sign(-u, 1.0), (-u).tanh());
        }
        assert_eq!(19.9f64.tanh(), 1.0, "tanh already rounds to 1 below the shortcut");
    }

    /// Between |x/ε| = 0.5 and 20 smooth_sign uses 1 − 2/(e^{2|u|} + 1): odd,
    /// and within 2 ulp of libm's tanh (no cancellation there: tanh ≥ 0.46).
    #[test]
    fn smooth_sign_exp_form_matches_tanh() {
        let mut u = 0.5f64;
        while u < 20.0 {
            for x in [u, -u] {
                let (got, want) = (smooth_sign(x, 1.0), x.tanh());
                assert!((got - want).abs() <= 2.0 * f64::EPSILON * want.abs(), "u = {x}: {got} vs {want}");
            }
            u += 0.0137;
        }
        assert_eq!(smooth_sign(0.3, 1.0), 0.3f64.tanh(), "libm below 0.5");
    }
}
