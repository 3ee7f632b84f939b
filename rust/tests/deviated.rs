//! The model in a deviated hole (docs/model.md "Well paths"), against the
//! soft-string balance of a straight inclined hole: after the static settle
//! the string lies on the low side with contact force per length w sin θ and
//! axial force gradient w cos θ; rotating, the friction torque gradient is
//! μ N r_o.

use crate::model::state::*;
use crate::model::{Disturbances, GridSpec, Params, SurveyStation};
use crate::simulation::{Numerics, Simulation};
use crate::testing::short_spec;

/// `spec` in a straight hole inclined `inc_deg` from vertical towards azimuth `azi_deg`.
fn inclined(spec: &GridSpec, inc_deg: f64, azi_deg: f64) -> GridSpec {
    let station = |md: f64| SurveyStation { md, inclination: inc_deg.to_radians(), azimuth: azi_deg.to_radians() };
    let length: f64 = spec.sections.iter().map(|s| s.length).sum();
    GridSpec { survey: vec![station(0.0), station(length + 10.0)], ..spec.clone() }
}

/// 20 m of pipe over 200 m of collar in a hole inclined 30°, at rest, WOB 20 kN.
fn settled(p: &Params) -> Simulation {
    let spec = inclined(&short_spec(20.0, 200.0), 30.0, 45.0);
    Simulation::new(&spec, p.clone(), Numerics::default(), Disturbances::default(), Default::default(), 1).unwrap()
}

/// Buoyed weight per length of the collar, N/m.
fn collar_weight(sim: &Simulation, p: &Params, node: usize) -> f64 {
    sim.model.node_mass(node).0 * p.physics.g * (1.0 - p.fluid.density / p.material.rho)
}

/// Collar nodes more than 60 m from its ends: bending shares the load with
/// the supports over a few lengths (EI/(w sin θ))^(1/3) ≈ 25 m.
fn collar_interior(sim: &Simulation) -> Vec<usize> {
    let s = &sim.model.grid.s_nodes;
    (0..s.len()).filter(|&i| s[i] > 80.0 && s[i] < 160.0).collect()
}

/// Static: f_n = w sin θ at every interior collar node and F_z grows by
/// w cos θ per metre up the hole; the hook load is the along-hole buoyed
/// weight minus WOB, Σ w ℓ cos θ − W_b (frictionless settle). The settle
/// stops at a residual of 10⁻⁴ g, a force error of 10⁻⁴ w per length, so the
/// tolerances are 10⁻³ of each quantity.
#[test]
fn inclined_hole_static_contact_and_axial_force() {
    let p = {
        let mut p = Params::default();
        p.operating.rpm = 0.0;
        p.operating.wob_kN = 20.0;
        p
    };
    let mut sim = settled(&p);
    let report = sim.settle_report.expect("a deviated hole settles");
    assert!(report.residual <= 1e-4, "{report:?}");
    sim.derivatives();
    let m = &sim.model;
    let theta = 30f64.to_radians();
    let interior = collar_interior(&sim);
    for &i in &interior {
        let w = collar_weight(&sim, &p, i);
        let f_n = m.diagnostics()[i].contact_force;
        assert!((f_n - w * theta.sin()).abs() < 1e-3 * w, "node {i}: f_n {f_n} vs w sin θ {}", w * theta.sin());
    }
    let (a, b) = (interior[0], *interior.last().unwrap());
    let w = collar_weight(&sim, &p, a);
    let gradient = (m.element_resultants(a).0.z - m.element_resultants(b).0.z)
        / (0.5 * (m.grid.s_nodes[b] + m.grid.s_nodes[b + 1] - m.grid.s_nodes[a] - m.grid.s_nodes[a + 1]));
    assert!((gradient - w * theta.cos()).abs() < 1e-3 * w, "dF/ds {gradient} vs w cos θ {}", w * theta.cos());
    let along: f64 =
        (0..m.n_nodes()).map(|i| collar_weight(&sim, &p, i) * m.grid.node_ctrl_len[i]).sum::<f64>() * theta.cos();
    let hook = m.hook_load();
    assert!(
        (hook - (along - p.operating.wob())).abs() < 1e-3 * along,
        "hook load {hook} vs {}",
        along - p.operating.wob()
    );
    // At rest on the low side: every interior node's offset points down the slope.
    let y = sim.state();
    for &i in &interior {
        let x = vec3(y, node_offset(i) + X);
        let f = m.hole_frame(i, &x).unwrap();
        let down = f.offset(&x).normalize();
        let low_side = {
            let g = -nalgebra::Vector3::z();
            (g - g.dot(&f.tangent) * f.tangent).normalize()
        };
        assert!(down.dot(&low_side) > 1.0 - 1e-6, "node {i} not on the low side: {down:?}");
    }
}

/// Rotating at 60 rpm (no fluid torque, eccentric load or bit torque): the
/// collar slides on the low wall and climbs it until the friction μN and
/// the wall's push N balance gravity's normal part w sin θ, at the angle
/// atan μ from the low side, so N = w sin θ/√(1 + μ²) and the torque
/// gradient is μ N r_o (soft string, Johancsik 1984, takes N = w sin θ: 2 %
/// higher at μ = 0.2). Averaged over 3 s (≈ 10 periods of the collar's
/// torsional ringing after the ramp): torque gradient within 2 %, climb
/// angle within 0.5°, soft-string gradient within 3 % (its missing √(1+μ²)).
#[test]
fn rotating_friction_torque_gradient() {
    let p = {
        let mut p = Params::default();
        p.operating.rpm = 60.0;
        p.operating.wob_kN = 20.0;
        p.operating.bit_torque = 0.0;
        p.numerics.t_ramp = 0.5;
        p.physics.fluid_torque = false;
        p.physics.eccentricity = false;
        p
    };
    let mut sim = settled(&p);
    let (mut gradient, mut angle, mut count) = (0.0, 0.0, 0.0);
    let mut t = 1.0;
    sim.advance(t, None).unwrap();
    while t < 4.0 - 1e-9 {
        t += 0.01;
        sim.advance(t, None).unwrap();
        sim.derivatives();
        let m = &sim.model;
        let interior = collar_interior(&sim);
        let (a, b) = (interior[0], *interior.last().unwrap());
        let ds = 0.5 * (m.grid.s_nodes[b] + m.grid.s_nodes[b + 1] - m.grid.s_nodes[a] - m.grid.s_nodes[a + 1]);
        // Torque −M_z grows up the hole.
        gradient += (m.element_resultants(b).1.z - m.element_resultants(a).1.z) / ds;
        let i = interior[interior.len() / 2];
        let x = vec3(sim.state(), node_offset(i) + X);
        let f = m.hole_frame(i, &x).unwrap();
        let g = -nalgebra::Vector3::z();
        let low_side = (g - g.dot(&f.tangent) * f.tangent).normalize();
        angle += f.offset(&x).normalize().dot(&low_side).acos();
        count += 1.0;
    }
    let (gradient, angle) = (gradient / count, angle / count);
    let i = collar_interior(&sim)[0];
    let (w, ro, mu) = (collar_weight(&sim, &p, i), sim.model.grid.node_r_contact[i], p.contact.mu_d);
    let normal = w * 30f64.to_radians().sin() / (1.0 + mu * mu).sqrt();
    let expected = mu * normal * ro;
    assert!((gradient - expected).abs() < 0.02 * expected, "dT/ds {gradient} N·m/m vs μ N r_o {expected}");
    assert!(
        (angle - mu.atan()).abs() < 0.5f64.to_radians(),
        "climb {}° vs atan μ {}°",
        angle.to_degrees(),
        mu.atan().to_degrees()
    );
    let soft = mu * w * 30f64.to_radians().sin() * ro;
    assert!((gradient - soft).abs() < 0.03 * soft, "dT/ds {gradient} vs soft string {soft}");
}
