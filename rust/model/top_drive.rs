//! The top drive (model.md §4): a perfect speed source, or a rotating
//! inertia driven by a PI speed controller — stiff, or tuned to absorb the
//! torsional waves that come up the string (soft torque).

use super::params::{TopDrive, TopDriveModel};

/// A PI-driven top drive's constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveGains {
    /// Rotating inertia J of the drive (rotor and gears at the quill), kg·m².
    pub inertia: f64,
    /// Proportional gain k_p, N·m·s (N·m per rad/s of speed error).
    pub kp: f64,
    /// Integral gain k_i, N·m (N·m per rad of accumulated angle error).
    pub ki: f64,
}

impl DriveGains {
    /// The gains of `td`, or None for the speed source. `impedance` is the
    /// torsional characteristic impedance of the top of the string,
    /// ζ = ρ J_p c = J_p √(G ρ), N·m·s; `quarter_wave` the first torsional
    /// frequency of the string taken as a uniform pipe fixed at the top and
    /// free at the bit, c/(4L), Hz.
    ///
    /// Soft torque (impedance matching, after Kyllingstad & Halsey 1988 and
    /// Dwars 2015): k_p = ζ, so that a wave arriving at the drive sees the
    /// impedance of more pipe and is not reflected, and k_i = J ω_t², so that
    /// the drive's inertia and integral action cancel at ω_t = 2π f_t
    /// (`tuned_frequency`, or the quarter-wave frequency when 0): there the
    /// reflection coefficient (ζ − Z_d)/(ζ + Z_d), Z_d = k_p + i(Jω − k_i/ω),
    /// is zero.
    pub fn of(td: &TopDrive, impedance: f64, quarter_wave: f64) -> Option<DriveGains> {
        match td.model {
            TopDriveModel::Speed => None,
            TopDriveModel::Pi => Some(DriveGains { inertia: td.inertia, kp: td.p_gain, ki: td.i_gain }),
            TopDriveModel::SoftTorque => {
                let f = if td.tuned_frequency > 0.0 { td.tuned_frequency } else { quarter_wave };
                let w = 2.0 * std::f64::consts::PI * f;
                Some(DriveGains { inertia: td.inertia, kp: impedance, ki: td.inertia * w * w })
            }
        }
    }

    /// Motor torque T_m = k_p (Ω_set − Ω_0) + k_i ∫(Ω_set − Ω_0) dt, N·m.
    #[inline(always)]
    pub fn motor_torque(&self, set_speed: f64, speed: f64, angle_error: f64) -> f64 {
        self.kp * (set_speed - speed) + self.ki * angle_error
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reflection coefficient (ζ − Z)/(ζ + Z), Z = k_p + i(J ω − k_i/ω), of a
    /// speed wave of angular frequency ω at the drive `g` on a pipe of
    /// impedance ζ: (re, im).
    fn reflection(g: &DriveGains, impedance: f64, w: f64) -> (f64, f64) {
        let (zr, zi) = (g.kp, g.inertia * w - g.ki / w);
        let (nr, ni, dr, di) = (impedance - zr, -zi, impedance + zr, zi);
        let d = dr * dr + di * di;
        ((nr * dr + ni * di) / d, (ni * dr - nr * di) / d)
    }

    /// Soft torque is matched at its frequency: no reflection there, k_p = ζ;
    /// a stiff PI reflects nearly as a speed source (−1).
    #[test]
    fn soft_torque_is_matched_at_its_frequency() {
        let td = TopDrive { model: TopDriveModel::SoftTorque, tuned_frequency: 0.5, ..TopDrive::default() };
        let g = DriveGains::of(&td, 300.0, 0.08).unwrap();
        assert_eq!(g.kp, 300.0);
        let (re, im) = reflection(&g, 300.0, 2.0 * std::f64::consts::PI * 0.5);
        assert!(re.abs() < 1e-12 && im.abs() < 1e-12, "{re} {im}");
        let stiff = DriveGains::of(&TopDrive { model: TopDriveModel::Pi, ..TopDrive::default() }, 300.0, 0.08).unwrap();
        let (re, _) = reflection(&stiff, 300.0, 2.0 * std::f64::consts::PI * 0.5);
        assert!(re < -0.95, "{re}");
        assert!(DriveGains::of(&TopDrive::default(), 300.0, 0.08).is_none());
    }
}
