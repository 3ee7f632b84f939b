//! The bit–rock interaction (model.md §4): the reactive torque on the bit
//! as a function of its spin, the weight on bit and the start-up ramp.

use super::boundary::smooth_sign;
use super::params::{Bit, BitTorqueLaw, Operating};

/// What the torque law needs besides the law's own parameters.
#[derive(Debug, Clone, Copy)]
pub struct BitLoad {
    /// Spin of the bit node about its axis Ω_z,N, rad/s.
    pub spin: f64,
    /// Start-up ramp value r(t) ∈ [0, 1].
    pub ramp: f64,
    /// Weight on bit W_b, N (compressive).
    pub wob: f64,
    /// Bit radius R_b (the hole's radius at the bit), m.
    pub radius: f64,
    /// Width ε of the regularised law's smooth sign, rad/s.
    pub sign_eps: f64,
}

/// Velocity-weakening friction coefficient μ(Ω) = μ_d + (μ_s − μ_d) e^{−|Ω|/Ω_v}.
#[inline(always)]
fn weakening_mu(bit: &Bit, spin: f64) -> f64 {
    bit.mu_dynamic + (bit.mu_static - bit.mu_dynamic) * (-spin.abs() / bit.weakening_speed).exp()
}

/// The torque T the rock applies against the bit's spin, N·m (the bit end
/// moment is −T about the body z axis; T > 0 resists a positive spin):
/// - regularised: T_b tanh(Ω/ε) r(t);
/// - constant (the printed Eq. 28): T_b, whatever the bit does;
/// - velocity-weakening: W_b R_b μ(Ω) tanh(Ω/ε_b), the friction of a bit
///   whose coefficient falls from μ_s at rest to μ_d sliding (the lumped
///   stick–slip models' law: Navarro-López & Cortés 2007); the smooth sign
///   of width ε_b = `bit.stick_speed` lets a stuck bit hold any torque below
///   W_b R_b μ_s while creeping at ε_b·artanh(T/(W_b R_b μ_s)). No ramp: the
///   law is physical at every speed, the top drive's ramp starts the string.
#[inline(always)]
pub fn bit_torque(bit: &Bit, op: &Operating, load: &BitLoad) -> f64 {
    match bit.torque_law {
        BitTorqueLaw::Constant => op.bit_torque,
        BitTorqueLaw::Regularised => op.bit_torque * smooth_sign(load.spin, load.sign_eps) * load.ramp,
        BitTorqueLaw::VelocityWeakening => {
            load.wob * load.radius * weakening_mu(bit, load.spin) * smooth_sign(load.spin, bit.stick_speed)
        }
    }
}

/// ∂T/∂Ω of the law's regularisation through zero spin, N·m·s: the stiff
/// damper a barely turning bit feels (T_b r/ε, or W_b R_b μ/ε_b), for
/// implicit treatment; 0 for the constant law. The velocity-weakening slope
/// dμ/dΩ is left out: it is slow and may be negative (it is what drives
/// stick–slip), so it stays explicit.
#[inline(always)]
pub fn bit_torque_stiffness(bit: &Bit, op: &Operating, load: &BitLoad) -> f64 {
    let (scale, eps) = match bit.torque_law {
        BitTorqueLaw::Constant => return 0.0,
        BitTorqueLaw::Regularised => (op.bit_torque * load.ramp, load.sign_eps),
        BitTorqueLaw::VelocityWeakening => (load.wob * load.radius * weakening_mu(bit, load.spin), bit.stick_speed),
    };
    let sech = 1.0 / (load.spin / eps).cosh();
    scale * sech * sech / eps
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(spin: f64) -> BitLoad {
        BitLoad { spin, ramp: 1.0, wob: 70e3, radius: 0.12, sign_eps: 0.5 }
    }

    /// The velocity-weakening law: μ_s W R at rest (beyond the stick width),
    /// μ_d W R fast, odd in the spin, and its slope e^{−|Ω|/Ω_v} of the drop.
    #[test]
    fn velocity_weakening_falls_from_static_to_dynamic() {
        let bit = Bit { torque_law: BitTorqueLaw::VelocityWeakening, ..Bit::default() };
        let op = Operating::default();
        let wr = 70e3 * 0.12;
        // Beyond the stick width and well below Ω_v the bit feels μ_s.
        let gentle = Bit { weakening_speed: 1e3, ..bit.clone() };
        let slow = bit_torque(&gentle, &op, &load(20.0 * bit.stick_speed));
        assert!((slow / (wr * bit.mu_static) - 1.0).abs() < 1e-3, "{slow}"); // e^{-Ω/Ω_v} = 0.999
        let fast = bit_torque(&bit, &op, &load(60.0 * bit.weakening_speed));
        assert!((fast / (wr * bit.mu_dynamic) - 1.0).abs() < 1e-12, "{fast}");
        assert_eq!(bit_torque(&bit, &op, &load(-3.0)), -bit_torque(&bit, &op, &load(3.0)));
        let (w, h) = (2.0, 1e-6);
        let slope = (bit_torque(&bit, &op, &load(w + h)) - bit_torque(&bit, &op, &load(w - h))) / (2.0 * h);
        let expected = -wr * (bit.mu_static - bit.mu_dynamic) / bit.weakening_speed * (-w / bit.weakening_speed).exp();
        assert!((slope / expected - 1.0).abs() < 1e-6, "{slope} {expected}");
    }

    /// The stiff part is the smooth sign's slope at zero spin: T_b r/ε for the
    /// regularised law, W R μ_s/ε_b for the velocity-weakening one.
    #[test]
    fn stiffness_at_rest() {
        let op = Operating::default();
        let regularised = Bit::default();
        assert!((bit_torque_stiffness(&regularised, &op, &load(0.0)) - op.bit_torque / 0.5).abs() < 1e-9);
        let vw = Bit { torque_law: BitTorqueLaw::VelocityWeakening, ..Bit::default() };
        let expected = 70e3 * 0.12 * vw.mu_static / vw.stick_speed;
        assert!((bit_torque_stiffness(&vw, &op, &load(0.0)) / expected - 1.0).abs() < 1e-12);
    }
}
