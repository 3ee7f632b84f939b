//! Physical parameters and switches (Table 1 of the paper), SI units.

use crate::error::{check, Error};

/// Everything the right-hand side needs besides the grid. SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// Top-drive rotary speed after the ramp, rad/s (Ω_z > 0 turns clockwise seen from above).
    pub rotary_speed: f64,
    /// Weight on bit W_b, N (compressive, ≥ 0).
    pub wob: f64,
    /// Bit reactive torque magnitude T_b, N·m.
    pub bit_torque: f64,
    /// Start-up ramp of rotary speed and bit torque, s (0 = the paper's step).
    pub t_ramp: f64,
    /// The printed Eq. 28: the bit torque is the constant −T_b from t = 0
    /// (no ramp, no dependence on the bit's spin) instead of the regularised
    /// law −T_b tanh(Ω_z,N/ε) r(t) (model.md §4).
    pub bit_torque_constant: bool,
    /// Steel density ρ_s kg/m³, Young's modulus E Pa, shear modulus G Pa.
    pub rho_s: f64,
    pub youngs_modulus: f64,
    pub shear_modulus: f64,
    /// Kelvin–Voigt coefficients C_Γ (x, y, z) in N·s and C_K (x, y, z) in N·s·m² (Eqs. 5–6).
    pub c_gamma: [f64; 3],
    pub c_kappa: [f64; 3],
    /// Drilling fluid: density ρ_m kg/m³, yield point τ_0 Pa, plastic viscosity μ_p Pa·s.
    pub rho_m: f64,
    pub tau0: f64,
    pub mu_p: f64,
    /// Gravity g, m/s².
    pub g: f64,
    /// Wall penalty stiffness k_p N/m² (per unit length) and damping k_c N·s/m².
    pub kp: f64,
    pub kc: f64,
    /// Kinetic friction coefficient μ_d and stick threshold v_s, m/s.
    pub mu_d: f64,
    pub v_s: f64,
    /// Width ε of the smooth sign tanh(x/ε) applied to spins, rad/s.
    pub sign_eps: f64,
    /// Nodes with a clearance below this take no contact, friction or fluid torque, m.
    pub min_clearance: f64,
    /// Rate λ of the |q| drift correction λ(1 − |q|²)q, 1/s.
    pub quaternion_stabilization: f64,
    pub gravity_on: bool,
    pub contact_on: bool,
    pub friction_on: bool,
    pub eccentric_on: bool,
    pub fluid_torque_on: bool,
    /// Solve Eq. 18 as printed (slip velocity with its normal part, friction
    /// not restricted to the tangent plane) instead of model.md §3 (friction).
    pub literal_static_friction: bool,
}

impl Default for Params {
    /// Table 1 of the paper at 100 rpm and 70 kN.
    fn default() -> Self {
        Params {
            rotary_speed: 100.0 * std::f64::consts::PI / 30.0,
            wob: 70e3,
            bit_torque: 3000.0,
            t_ramp: 5.0,
            bit_torque_constant: false,
            rho_s: 7850.0,
            youngs_modulus: 2.10e11,
            shear_modulus: 7.84e10,
            c_gamma: [7000.0, 7000.0, 18800.0],
            c_kappa: [6300.0, 6300.0, 4850.0],
            rho_m: 1300.0,
            tau0: 10.0,
            mu_p: 0.038,
            g: 9.81,
            kp: 1e8,
            kc: 60.0,
            mu_d: 0.2,
            v_s: 0.01,
            sign_eps: 0.5,
            min_clearance: 1e-4,
            quaternion_stabilization: 10.0,
            gravity_on: true,
            contact_on: true,
            friction_on: true,
            eccentric_on: true,
            fluid_torque_on: true,
            literal_static_friction: false,
        }
    }
}

impl Params {
    /// These parameters with every load that is not part of the linear
    /// Timoshenko operator switched off (contact, friction, fluid torque,
    /// eccentric load, bit torque, rotary speed): the reference about which
    /// `Model::linear_operator` linearises.
    pub fn linear_reference(&self) -> Params {
        Params {
            contact_on: false,
            friction_on: false,
            fluid_torque_on: false,
            eccentric_on: false,
            bit_torque: 0.0,
            rotary_speed: 0.0,
            ..self.clone()
        }
    }

    /// Checks every value; the error names the field and the rule.
    pub fn validate(&self) -> Result<(), Error> {
        check("rotary_speed", self.rotary_speed, self.rotary_speed >= 0.0, "must be non-negative (rad/s)")?;
        check("wob", self.wob, self.wob >= 0.0, "must be non-negative (N)")?;
        check("bit_torque", self.bit_torque, self.bit_torque >= 0.0, "must be non-negative (N·m)")?;
        check("t_ramp", self.t_ramp, self.t_ramp >= 0.0, "must be non-negative (s)")?;
        check("rho_s", self.rho_s, self.rho_s > 0.0, "must be positive (kg/m³)")?;
        check("youngs_modulus", self.youngs_modulus, self.youngs_modulus > 0.0, "must be positive (Pa)")?;
        check("shear_modulus", self.shear_modulus, self.shear_modulus > 0.0, "must be positive (Pa)")?;
        for (k, c) in self.c_gamma.iter().enumerate() {
            check(&format!("c_gamma[{k}]"), *c, *c >= 0.0, "must be non-negative (N·s)")?;
        }
        for (k, c) in self.c_kappa.iter().enumerate() {
            check(&format!("c_kappa[{k}]"), *c, *c >= 0.0, "must be non-negative (N·s·m²)")?;
        }
        check(
            "rho_m",
            self.rho_m,
            self.rho_m >= 0.0 && self.rho_m < self.rho_s,
            "must be non-negative and below the steel density (kg/m³)",
        )?;
        check("tau0", self.tau0, self.tau0 >= 0.0, "must be non-negative (Pa)")?;
        check("mu_p", self.mu_p, self.mu_p >= 0.0, "must be non-negative (Pa·s)")?;
        check("g", self.g, self.g >= 0.0, "must be non-negative (m/s²)")?;
        check("kp", self.kp, self.kp > 0.0, "must be positive (N/m²)")?;
        check("kc", self.kc, self.kc >= 0.0, "must be non-negative (N·s/m²)")?;
        check("mu_d", self.mu_d, self.mu_d >= 0.0, "must be non-negative")?;
        check("v_s", self.v_s, self.v_s > 0.0, "must be positive (m/s)")?;
        check("sign_eps", self.sign_eps, self.sign_eps > 0.0, "must be positive (rad/s)")?;
        check("min_clearance", self.min_clearance, self.min_clearance > 0.0, "must be positive (m)")?;
        check(
            "quaternion_stabilization",
            self.quaternion_stabilization,
            self.quaternion_stabilization >= 0.0,
            "must be non-negative (1/s)",
        )?;
        Ok(())
    }
}
