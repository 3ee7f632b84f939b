//! Physical parameters and switches (Table 1 of the paper), SI units.

use crate::error::{check, Error};
use crate::settings::{settings, text_setting};

/// The bit's reactive torque law (model.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BitTorqueLaw {
    /// −T_b tanh(Ω_z,N/ε) r(t): ramped with the speed, zero while the bit stands.
    Regularised,
    /// The printed Eq. 28: −T_b from t = 0, whatever the bit does.
    Constant,
}
text_setting!(BitTorqueLaw { Regularised => "regularised", Constant => "constant" });

/// The wall friction law below the stick threshold v_s (model.md §3 (friction)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrictionLaw {
    /// The paper's: the rolling check of Eqs. 17–19 (static friction from the
    /// per-node solve, limited to the Coulomb cone).
    RollingCheck,
    /// −μ_d|f_n| v_slip/v_s below v_s (Coulomb's law made continuous; no
    /// static solve): the contact point creeps at v_s·|f|/(μ_d|f_n|) where
    /// the rolling check would hold it. An option, for speed; see the docs.
    Regularised,
}
text_setting!(FrictionLaw { RollingCheck => "rolling-check", Regularised => "regularised" });

settings! {
    /// Everything the right-hand side needs besides the grid (Table 1 of the
    /// paper at 100 rpm and 70 kN by default). SI units.
    #[derive(Debug, Clone, PartialEq)]
    pub struct Params {
        /// Top-drive rotary speed after the ramp (Ω_z > 0 turns clockwise seen from above).
        rotary_speed: f64 = 100.0 * std::f64::consts::PI / 30.0, "rad/s";
        /// Weight on bit W_b (compressive, ≥ 0).
        wob: f64 = 70e3, "N";
        /// Bit reactive torque magnitude T_b.
        bit_torque: f64 = 3000.0, "N·m";
        /// Start-up ramp of rotary speed and bit torque (0 = the paper's step).
        t_ramp: f64 = 5.0, "s";
        /// Bit torque law: "regularised" (−T_b tanh(Ω_z/ε) r(t)) or "constant" (−T_b, printed Eq. 28).
        bit_torque_law: BitTorqueLaw = BitTorqueLaw::Regularised, "text";
        /// Steel density ρ_s.
        rho_s: f64 = 7850.0, "kg/m³";
        /// Young's modulus E.
        youngs_modulus: f64 = 2.10e11, "Pa";
        /// Shear modulus G.
        shear_modulus: f64 = 7.84e10, "Pa";
        /// Kelvin–Voigt shear damping C_Γ,x = C_Γ,y (Eq. 5).
        c_gamma_shear: f64 = 7000.0, "N·s";
        /// Kelvin–Voigt axial damping C_Γ,z (Eq. 5).
        c_gamma_axial: f64 = 18800.0, "N·s";
        /// Kelvin–Voigt bending damping C_K,x = C_K,y (Eq. 6).
        c_kappa_bending: f64 = 6300.0, "N·s·m²";
        /// Kelvin–Voigt torsional damping C_K,z (Eq. 6).
        c_kappa_torsion: f64 = 4850.0, "N·s·m²";
        /// Drilling-fluid density ρ_m.
        rho_m: f64 = 1300.0, "kg/m³";
        /// Drilling-fluid yield point τ_0.
        tau0: f64 = 10.0, "Pa";
        /// Drilling-fluid plastic viscosity μ_p.
        mu_p: f64 = 0.038, "Pa·s";
        /// Gravity g.
        g: f64 = 9.81, "m/s²";
        /// Wall penalty stiffness k_p, per unit length.
        kp: f64 = 1e8, "N/m²";
        /// Wall penalty damping k_c, per unit length.
        kc: f64 = 60.0, "N·s/m²";
        /// Kinetic friction coefficient μ_d.
        mu_d: f64 = 0.2, "";
        /// Stick threshold v_s of the slip speed.
        v_s: f64 = 0.01, "m/s";
        /// Friction below v_s: "rolling-check" (Eqs. 17–19, the paper's) or "regularised" (−μ_d|f_n| v_slip/v_s).
        friction_law: FrictionLaw = FrictionLaw::RollingCheck, "text";
        /// Width ε of the smooth sign tanh(x/ε) applied to spins.
        sign_eps: f64 = 0.5, "rad/s";
        /// Nodes with a clearance below this take no contact, friction or fluid torque.
        min_clearance: f64 = 1e-4, "m";
        /// Rate λ of the quaternion-norm drift correction λ(1 − ‖q‖²)q.
        quaternion_stabilization: f64 = 10.0, "1/s";
        /// Buoyed weight on (Eq. 21).
        gravity_on: bool = true, "bool";
        /// Wall contact on (Eqs. 10–11).
        contact_on: bool = true, "bool";
        /// Wall friction on (Eqs. 12–19); needs contact.
        friction_on: bool = true, "bool";
        /// Centrifugal load of the mass eccentricity on (Eq. 20).
        eccentric_on: bool = true, "bool";
        /// Drilling-fluid torque on (Eqs. 22–24).
        fluid_torque_on: bool = true, "bool";
        /// Solve Eq. 18 as printed (slip velocity with its normal part, friction not restricted to the tangent plane) instead of model.md §3 (friction).
        literal_static_friction: bool = false, "bool";
        /// Rolling condition (Eq. 17) from the contact point's exact kinematics instead of the print's (r_o/r_c)(Ω × v).
        exact_rolling_rate: bool = false, "bool";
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

    /// Kelvin–Voigt coefficients C_Γ (x, y, z), N·s (Eq. 5).
    pub fn c_gamma(&self) -> [f64; 3] {
        [self.c_gamma_shear, self.c_gamma_shear, self.c_gamma_axial]
    }
    /// Kelvin–Voigt coefficients C_K (x, y, z), N·s·m² (Eq. 6).
    pub fn c_kappa(&self) -> [f64; 3] {
        [self.c_kappa_bending, self.c_kappa_bending, self.c_kappa_torsion]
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
        for (name, c) in [("c_gamma_shear", self.c_gamma_shear), ("c_gamma_axial", self.c_gamma_axial)] {
            check(name, c, c >= 0.0, "must be non-negative (N·s)")?;
        }
        for (name, c) in [("c_kappa_bending", self.c_kappa_bending), ("c_kappa_torsion", self.c_kappa_torsion)] {
            check(name, c, c >= 0.0, "must be non-negative (N·s·m²)")?;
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
