//! The model's static state (model.md §5), wall contact and friction (model.md §3)
//! and thread-count independence, checked on single right-hand-side evaluations.

use crate::integrate::{DormandPrince, OdeSystem, StepLimits, Stepper, Tolerances};
use crate::model::contact::{static_friction, wall_contact, WallContact};
use crate::model::loads::NodeConst;
use crate::model::state::*;
use crate::model::{FrictionState, Grid, Model, Params};
use crate::testing::{short_spec, table2_spec, whirling_state};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

fn model(spec: crate::model::GridSpec, p: Params) -> Model {
    Model::new(Grid::build(&spec).unwrap(), p).unwrap()
}

fn eval(m: &mut Model, t: f64, y: &[f64]) -> Vec<f64> {
    let mut dy = vec![0.0; y.len()];
    m.eval(t, y, &mut dy);
    dy
}

/// model.md §4–§5 with the hook load held (cutting law): the static state
/// is still an equilibrium — the top, now axially free, is held by the hook
/// load of the static balance, and the bit stands on the rock pressed in by
/// W_b/k_r — so the right-hand side vanishes at zero rotary speed (bound as
/// above), with the penetration's rate among it.
#[test]
fn static_state_has_zero_rhs_with_the_hook_load_held() {
    use crate::model::params::{AxialControl, BitTorqueLaw};
    let mut p = Params::default();
    p.operating.rpm = 0.0;
    p.operating.wob_kN = 50.0;
    p.bit.torque_law = BitTorqueLaw::Cutting;
    p.bit.axial_control = AxialControl::HookLoad;
    let mut m = model(table2_spec(None), p);
    let y = m.initial_state();
    let n = m.n_elements();
    assert!((y[node_offset(n) + PENETRATION] * m.params.bit.rock_stiffness - 50e3).abs() < 1e-6);
    let dy = eval(&mut m, 0.0, &y);
    let worst = dy.iter().map(|v| v.abs()).fold(0.0, f64::max);
    assert!(worst < 1e-10, "largest |rhs| {worst}");
    let (weight, held) = (m.hook_load_set(0.0) + 50e3, m.hook_load());
    assert!((held - m.hook_load_set(0.0)).abs() < 1e-9 * weight, "the hook holds its set load: {held}");
    // The rock's reaction is the set WOB.
    assert!((m.bit_reaction(0.0, &y).wob - 50e3).abs() < 1e-6);
}

/// model.md §5: at zero rotary speed the right-hand side of the discrete static
/// state vanishes. The residual is round-off of axial forces F ~ 3·10⁶ N
/// differenced over ℓ ~ 1 m and divided by ρS ~ 20–360 kg/m:
/// ε·F/(ℓ ρS) ≈ 2·10⁻¹⁶·3·10⁶/20 ≈ 3·10⁻¹¹ m/s², hence the bound 10⁻¹⁰.
#[test]
fn static_state_has_zero_rhs() {
    let p = {
        let mut p = Params::default();
        p.operating.rpm = 0.0;
        p.operating.wob_kN = 50.0;
        p
    };
    let mut m = model(table2_spec(None), p);
    let y = m.initial_state();
    for t in [0.0, 10.0] {
        let dy = eval(&mut m, t, &y);
        let worst = dy.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(worst < 1e-10, "largest |rhs| {worst} at t = {t}");
    }
}

/// Hook load = buoyed weight − WOB, with buoyed weight (1 − ρ_m/ρ_s) ρ_s g Σ S L
/// of Table 2 (exact for the discrete balance up to round-off, 10⁻¹⁰ relative);
/// the neutral point (F_z = 0) lies W_b/w_collar above the bit, corrected for
/// the bit's own weight, to within one collar element (1 m).
#[test]
fn hook_load_and_neutral_point() {
    let p = {
        let mut p = Params::default();
        p.operating.rpm = 0.0;
        p.operating.wob_kN = 50.0;
        p
    };
    let mut m = model(table2_spec(None), p.clone());
    let y = m.initial_state();
    eval(&mut m, 0.0, &y);
    let w = |od: f64, id: f64| {
        (1.0 - p.fluid.density / p.material.rho)
            * p.material.rho
            * p.physics.g
            * std::f64::consts::PI
            * (od * od - id * id)
            / 4.0
    };
    let (w1, w2, wc, wb) = (w(0.1492, 0.127), w(0.1270, 0.109), w(0.1778, 0.0714), w(0.2413, 0.0));
    let weight = 6800.0 * w1 + 2980.0 * w2 + 220.0 * wc + 0.25 * wb;
    let hook = m.hook_load();
    assert!(
        (hook - (weight - p.operating.wob())).abs() < 1e-10 * weight,
        "hook load {hook} vs {}",
        weight - p.operating.wob()
    );

    let neutral_expected = 0.25 + (p.operating.wob() - 0.25 * wb) / wc;
    let l = m.grid.length();
    let s_el = m.grid.s_elements();
    let j = (0..m.n_elements()).find(|&j| m.element_resultants(j).0.z < 0.0).unwrap();
    let neutral = l - s_el[j];
    assert!((neutral - neutral_expected).abs() < 1.0, "neutral point {neutral} m vs {neutral_expected} m");
}

/// A collar node in a short string, and its contact radius and clearance.
fn collar_node(m: &Model) -> (usize, f64, f64) {
    let i = m.grid.node_above_bit(15.0);
    (i, m.grid.node_r_contact[i], m.clearance(i))
}

/// Eq. 11 (deviation 4): a node pushed δ = 1 mm into the wall, at rest, feels
/// the normal acceleration −k_p δ u/ρS and nothing else (positions enter the
/// balance only through contact), to round-off.
#[test]
fn penetration_gives_penalty_acceleration() {
    let mut m = model(short_spec(50.0, 30.0), {
        let mut p = Params::default();
        p.operating.rpm = 0.0;
        p.physics.gravity = false;
        p.operating.wob_kN = 0.0 / 1e3;
        p
    });
    let mut y = m.initial_state();
    let (i, _, rc) = collar_node(&m);
    let delta = 1e-3;
    // Push towards inertial direction (cos 30°, sin 30°).
    let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    y[node_offset(i) + X] = (rc + delta) * c;
    y[node_offset(i) + X + 1] = (rc + delta) * s;
    let dy = eval(&mut m, 0.0, &y);
    let (rho_area, _) = m.node_mass(i);
    let a = vec3(&dy, node_offset(i) + V);
    // u in body components: R = diag(1, −1, −1) at the straight state.
    let expected = -(m.params.contact.kp * delta / rho_area) * Vector3::new(c, -s, 0.0);
    assert!((a - expected).norm() < 1e-12 * expected.norm(), "{a:?} vs {expected:?}");
    assert_eq!(m.diagnostics()[i].friction, FrictionState::Static);
    for k in 0..m.n_nodes() {
        if k != i {
            assert!(vec3(&dy, node_offset(k) + V).norm() < 1e-9);
        }
    }
}

/// "A node pressed against the wall settles at the penetration f/k_p": a
/// node mass ρS under a steady lateral load f with the contact law of Eq. 11,
/// integrated by Dormand–Prince until the motion has decayed. The equilibrium
/// does not depend on k_c, so a near-critical k_c is used to settle in ms; the
/// penetration matches f/k_p to 10⁻⁹ relative (the integration tolerance).
#[test]
fn pressed_node_settles_at_f_over_kp() {
    struct Pressed {
        nc: NodeConst,
        p: Params,
        load: f64,
    }
    impl OdeSystem for Pressed {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
            let x = Vector3::new(y[0], 0.0, 0.0);
            let v = Vector3::new(y[1], 0.0, 0.0);
            let f = wall_contact(&self.nc, &self.p, &x, x.x.abs(), &Vector3::z(), &Matrix3::identity(), &v)
                .map_or(0.0, |c| c.force.x);
            dy[0] = y[1];
            dy[1] = (self.load + f) / self.nc.rho_area;
        }
        fn locate(&self, index: usize) -> crate::Location {
            crate::Location { kind: "node", index, field: "x", s: 0.0 }
        }
    }
    let rho_area = 163.4;
    let p = {
        let mut p = Params::default();
        p.contact.kc = 2.0 * (1e8f64 * rho_area).sqrt();
        p
    };
    let nc =
        NodeConst { rho_area, lateral_mass: rho_area, clearance: 0.0318, r_contact: 0.0889, ..NodeConst::default() };
    let load = 5e4; // N/m
    let mut sys = Pressed { nc, p: p.clone(), load };
    let tol = Tolerances { rtol: 1e-11, atol: vec![1e-14, 1e-12] };
    let mut st = DormandPrince::new(2, tol, StepLimits::default());
    st.reset(&mut sys, 0.0, &[0.0, 0.0]);
    crate::integrate::advance(&mut st, &mut sys, 1.0, u64::MAX, |_, _| true).unwrap();
    let penetration = st.y()[0] - 0.0318;
    assert!((penetration - load / p.contact.kp).abs() < 1e-9 * load / p.contact.kp + 1e-15, "{penetration}");
}

/// A rigidly spinning collar (Ω_z = 10 rad/s) with one node pressed 10 mm in.
fn pressed_spinning(literal: bool, friction: bool, rolling: bool) -> (Model, Vec<f64>, Vec<f64>, usize) {
    let p = {
        let mut p = Params::default();
        p.contact.literal_static_friction = literal;
        p.physics.friction = friction;
        p
    };
    pressed_with_slip(p, rolling.then_some(0.0))
}

/// The pressed spinning collar of [`pressed_spinning`] under `p` (rotary
/// speed, ramp and gravity overridden), its centroid velocity set so that
/// the contact point slips at `slip` m/s along Y (None: v = 0, the contact
/// point slips at r_o Ω).
fn pressed_with_slip(p: Params, slip: Option<f64>) -> (Model, Vec<f64>, Vec<f64>, usize) {
    let p = {
        let mut p = p;
        p.operating.rpm = 10.0 * 30.0 / std::f64::consts::PI;
        p.numerics.t_ramp = 0.0;
        p.physics.gravity = false;
        p
    };
    let mut m = model(short_spec(50.0, 30.0), p);
    let mut y = m.initial_state();
    for k in 0..m.n_nodes() {
        y[node_offset(k) + OMEGA + 2] = 10.0;
    }
    let (i, ro, rc) = collar_node(&m);
    y[node_offset(i) + X] = rc + 0.01;
    if let Some(s) = slip {
        // u = (1, 0, 0) in body and inertial components: v + r_o Ω × u = (0, v_y + r_o Ω, 0).
        y[node_offset(i) + V + 1] = s - 10.0 * ro;
    }
    let dy = eval(&mut m, 0.0, &y);
    (m, y, dy, i)
}

/// Slip acceleration of the contact point, tangential part, minus the rolling
/// condition of Eq. 17: v̇ + r_o Ω̇ × u − (r_o/r_c) Ω × v, projected off u.
fn tangential_slip_acceleration(m: &Model, y: &[f64], dy: &[f64], i: usize) -> f64 {
    let o = node_offset(i);
    let (ro, rc) = (m.grid.node_r_contact[i], m.clearance(i));
    let u = Vector3::x();
    let a =
        vec3(dy, o + V) + ro * vec3(dy, o + OMEGA).cross(&u) - (ro / rc) * vec3(y, o + OMEGA).cross(&vec3(y, o + V));
    (a - a.dot(&u) * u).norm()
}

/// model.md §3 (friction): with the tangent-plane static friction a rolling node keeps its
/// contact point at rest (tangential acceleration zero to round-off, against a
/// scale k_p δ/ρS ≈ 6·10³ m/s²); the literal Eq. 18 spends the Coulomb cap on
/// the normal direction and lets the contact point slip (≫ 1 m/s²).
#[test]
fn static_friction_keeps_rolling_contact_at_rest() {
    let (m, y, dy, i) = pressed_spinning(false, true, true);
    assert_eq!(m.diagnostics()[i].friction, FrictionState::Static);
    let slip = tangential_slip_acceleration(&m, &y, &dy, i);
    assert!(slip < 1e-8, "tangential slip acceleration {slip} m/s²");

    let (m, y, dy, i) = pressed_spinning(true, true, true);
    assert_eq!(m.diagnostics()[i].friction, FrictionState::Kinetic);
    let slip = tangential_slip_acceleration(&m, &y, &dy, i);
    assert!(slip > 1.0, "literal Eq. 18 slip acceleration {slip} m/s²");
}

/// model.md §3 (friction law "regularised"): below v_s the friction is
/// −μ_d|f_n| v_slip/v_s (no static solve), above it Coulomb's −μ_d|f_n| ŝ as
/// with the rolling check, so the two laws agree exactly while sliding and the
/// regularised force is continuous at |v_slip| = v_s. Checked on a spinning
/// collar node pressed 10 mm in, its centroid velocity set so that the
/// contact point slips at 0.3, 0.999, 1.001 and 2 v_s along −Y (to round-off).
#[test]
fn regularised_friction_is_linear_below_v_s_and_coulomb_above() {
    use crate::model::FrictionLaw;
    for ratio in [0.3, 0.999, 1.001, 2.0] {
        let mut forces = Vec::new();
        for law in [FrictionLaw::Regularised, FrictionLaw::RollingCheck] {
            let p = {
                let mut p = Params::default();
                p.contact.friction_law = law;
                p
            };
            let slip = -ratio * p.contact.v_s;
            let (m, _, _, i) = pressed_with_slip(p, Some(slip));
            let d = &m.diagnostics()[i];
            let cap = m.params.contact.mu_d * d.contact_force;
            let ff = Vector3::from(d.friction_force);
            if law == FrictionLaw::Regularised {
                let want = Vector3::new(0.0, -cap * slip / m.params.contact.v_s.max(slip.abs()), 0.0);
                assert!((ff - want).norm() < 1e-9 * cap, "slip {ratio} v_s: {ff:?} vs {want:?}");
                let state = if ratio > 1.0 { FrictionState::Kinetic } else { FrictionState::Static };
                assert_eq!(d.friction, state);
            }
            forces.push(ff);
        }
        if ratio > 1.0 {
            assert!((forces[0] - forces[1]).norm() < 1e-12 * forces[1].norm(), "sliding: the laws differ");
        }
    }
}

/// Why the rolling check is stiff for the explicit part of the IMEX step
/// (docs/integrators.md, "Cost and its limits"): on a rolling node the static
/// friction of Eq. 18 answers every change of the axial elastic force, taking
/// up the share 1/(1 + S r_o²/I) of it — the axial row of the contact point's
/// inverse mass, 1/ρS against r_o²/ρ_s I through the tilt of the section
/// (u = e_x: t1 = e_y, t2 = e_z, J diagonal, so the reduced 2×2 system is
/// diagonal). So ∂v̇_z/∂Γ_z of the element below keeps the share
/// (S r_o²/I)/(1 + S r_o²/I) of its frictionless value; the regularised law,
/// which reads only the slip, keeps all of it. At this state (straight
/// strains, κ = 0) Γ_z enters the node's angular balance through nothing
/// else, so the ratio is exact up to the central difference's round-off
/// (δΓ = 10⁻⁹ on Γ ≈ 10⁻⁵ of a linear dependence: ≈ 10⁻⁷ relative); 10⁻⁵.
#[test]
fn static_friction_takes_up_a_fixed_share_of_the_axial_elastic_force() {
    use crate::model::FrictionLaw;
    let axial_response = |p: Params| -> (f64, f64, FrictionState) {
        let (mut m, y, _, i) = pressed_with_slip(p, Some(0.0));
        let state = m.diagnostics()[i].friction;
        let (rho_area, j_bend) = m.node_mass(i);
        let ro = m.grid.node_r_contact[i];
        let col = elem_offset(i) + GAMMA + 2;
        let h = 1e-9;
        let (mut up, mut down) = (y.clone(), y.clone());
        up[col] += h;
        down[col] -= h;
        let dv = (eval(&mut m, 0.0, &up)[node_offset(i) + V + 2] - eval(&mut m, 0.0, &down)[node_offset(i) + V + 2])
            / (2.0 * h);
        (dv, rho_area * ro * ro / j_bend, state)
    };
    for law in [FrictionLaw::RollingCheck, FrictionLaw::Regularised] {
        let p = {
            let mut p = Params::default();
            p.contact.friction_law = law;
            p
        };
        let (with, s_ro2_over_i, state) = axial_response(p.clone());
        let (without, _, _) = axial_response({
            let mut p = p;
            p.contact.mu_d = 0.0;
            p
        });
        assert!(without.abs() > 1e6, "the axial elastic response {without} 1/s² must be stiff");
        let expected = match law {
            FrictionLaw::RollingCheck => {
                assert_eq!(state, FrictionState::Static, "the node must roll");
                s_ro2_over_i / (1.0 + s_ro2_over_i)
            }
            FrictionLaw::Regularised => 1.0,
        };
        let ratio = with / without;
        assert!((ratio - expected).abs() < 1e-5, "{law:?}: share kept {ratio}, expected {expected}");
    }
}

/// Held friction (`Model::held`, numerics.hold_friction): each branch gives
/// its force of model.md §3 (friction) whatever the slip — rolling the static
/// solve of Eq. 18 (contact point kept rolling, Eq. 17, even where |f_s|
/// exceeds the cone), capped μ_d|f_n| along f_s (Eq. 19), sliding Coulomb's
/// −μ_d|f_n| ŝ — and a held direction replaces the law's for the capped and
/// sliding forces (projected on the wall's tangent plane, magnitude μ_d|f_n|);
/// `mark_friction` records what an evaluation took. Checked on the pressed
/// spinning collar node to round-off (f in N/m, scale μ_d|f_n|).
#[test]
fn held_friction_gives_its_own_force() {
    use crate::model::{FrictionBranch, HeldFriction};
    let p = Params::default();
    let v_s = p.contact.v_s;
    let (mut m, y_roll, _, i) = pressed_with_slip(p.clone(), Some(0.2 * v_s));
    assert_eq!(m.diagnostics()[i].branch, FrictionBranch::Roll, "slipping at 0.2 v_s the node must roll");
    let cap = p.contact.mu_d * m.diagnostics()[i].contact_force;
    let f_static = Vector3::from(m.diagnostics()[i].friction_force);
    assert!(f_static.norm() < cap);
    let (_, y_slide, _, _) = pressed_with_slip(p.clone(), Some(2.0 * v_s));
    let hold = |m: &mut Model, branch: FrictionBranch, along: Vector3<f64>, y: &[f64]| {
        m.held[i] = HeldFriction { branch, along };
        m.holding = true;
        let dy = eval(m, 0.0, y);
        m.holding = false;
        let d = m.diagnostics()[i];
        (dy, Vector3::from(d.friction_force), d.friction, d.branch)
    };
    let zero = Vector3::zeros();
    // Held rolling while the contact point slides at 2 v_s: still the static solve.
    let (dy, _, state, branch) = hold(&mut m, FrictionBranch::Roll, zero, &y_slide);
    assert_eq!((state, branch), (FrictionState::Static, FrictionBranch::Roll));
    let slip_acc = tangential_slip_acceleration(&m, &y_slide, &dy, i);
    assert!(slip_acc < 1e-8, "held rolling: tangential slip acceleration {slip_acc} m/s²");
    // Held sliding while the free law would roll: Coulomb against the slip (+Y here).
    let (_, f, state, _) = hold(&mut m, FrictionBranch::Slide, zero, &y_roll);
    assert_eq!(state, FrictionState::Kinetic);
    assert!((f - Vector3::new(0.0, -cap, 0.0)).norm() < 1e-9 * cap, "held sliding force {f}, cap {cap}");
    // Held capped: the cone's edge along the static demand.
    let (_, f, state, _) = hold(&mut m, FrictionBranch::Cap, zero, &y_roll);
    assert_eq!(state, FrictionState::Kinetic);
    assert!((f - cap * f_static / f_static.norm()).norm() < 1e-9 * cap, "held capped force {f}");
    // A held direction (inertial; u = X here, and the straight string's body
    // axes are (X, −Y, −Z)): its normal part is dropped, the force is
    // μ_d|f_n| along the rest, (0, 0, 1) inertial = (0, 0, −1) body.
    let along = Vector3::new(0.6, 0.0, 0.8);
    for branch in [FrictionBranch::Slide, FrictionBranch::Cap] {
        let (_, f, _, _) = hold(&mut m, branch, along, &y_slide);
        assert!((f - Vector3::new(0.0, 0.0, -cap)).norm() < 1e-9 * cap, "{branch:?} along {along}: {f}");
    }
    // Free: the law decides (sliding at 2 v_s), and mark_friction records its
    // branch and the unit direction of its force, −Y body = +Y inertial.
    eval(&mut m, 0.0, &y_slide);
    assert_eq!(m.diagnostics()[i].branch, FrictionBranch::Slide);
    m.mark_friction();
    assert_eq!(m.held[i].branch, FrictionBranch::Slide);
    assert!((m.held[i].along - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-12, "{}", m.held[i].along);
}

/// Eq. 18 assembled as printed: the 9×9 system in (v̇, f_s, Ω̇), with the
/// rolling rows projected on the tangents and u·f_s = 0 unless `literal`.
fn static_friction_9x9(
    nc: &NodeConst,
    literal: bool,
    u: &Vector3<f64>,
    v: &Vector3<f64>,
    omega: &Vector3<f64>,
    lin: &Vector3<f64>,
    ang: &Vector3<f64>,
) -> Vector3<f64> {
    let ro = nc.r_contact;
    let mut a = SMatrix::<f64, 9, 9>::zeros();
    let mut b = SVector::<f64, 9>::zeros();
    let ux = u.cross_matrix() * ro;
    for r in 0..3 {
        a[(r, r)] = if r < 2 { nc.lateral_mass } else { nc.rho_area };
        a[(r, 3 + r)] = -1.0;
        b[r] = lin[r];
        for k in 0..3 {
            a[(3 + r, 3 + k)] = -ux[(r, k)];
        }
        a[(3 + r, 6 + r)] = nc.inertia[r];
        b[3 + r] = ang[r];
    }
    let w = (ro / nc.clearance) * omega.cross(v);
    let mut row = |i: usize, t: &Vector3<f64>| {
        let tu = ux.transpose() * t;
        for k in 0..3 {
            a[(i, k)] = t[k];
            a[(i, 6 + k)] = -tu[k];
        }
        b[i] = t.dot(&w);
    };
    if literal {
        for (r, t) in [Vector3::x(), Vector3::y(), Vector3::z()].iter().enumerate() {
            row(6 + r, t);
        }
    } else {
        let t1 = Vector3::z().cross(u).normalize();
        row(6, &t1);
        row(7, &u.cross(&t1));
        for k in 0..3 {
            a[(8, 3 + k)] = u[k];
        }
    }
    let x = a.lu().solve(&b).unwrap();
    Vector3::new(x[3], x[4], x[5])
}

/// The static friction's reduced 2×2 (3×3 literal) solve is an exact
/// elimination of Eq. 18: it agrees with the full 9×9 system to round-off
/// (1e-10 relative, the 9×9's condition number being ~1e4) for collar
/// properties and assorted contact directions, velocities and loads, with
/// and without the mud's lateral added mass (here 60 % of the steel's).
#[test]
fn reduced_static_friction_equals_the_9x9_system() {
    let (ji, ro) = (7850.0 * 4.83e-5, 0.0889);
    let bare = NodeConst {
        rho_area: 7850.0 * 0.0208,
        lateral_mass: 7850.0 * 0.0208,
        inertia: Vector3::new(ji, ji, 2.0 * ji),
        r_contact: ro,
        clearance: 0.0318,
        ..NodeConst::default()
    };
    let wet = NodeConst { lateral_mass: 1.6 * bare.rho_area, ..bare };
    for nc in [bare, wet] {
        check_reduced_static_friction(&nc);
    }
}

fn check_reduced_static_friction(nc: &NodeConst) {
    let mut seed = 3u64;
    let mut rnd = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    for case in 0..20 {
        let phi = std::f64::consts::TAU * rnd();
        // Contact directions near the body's x–y plane, tilted as a bent collar's are.
        let u = Vector3::new(phi.cos(), phi.sin(), 0.2 * rnd()).normalize();
        let v = Vector3::new(rnd(), rnd(), 0.1 * rnd());
        let omega = Vector3::new(rnd(), rnd(), 10.0 + rnd());
        let lin = Vector3::new(1e4 * rnd(), 1e4 * rnd(), 1e3 * rnd());
        let ang = Vector3::new(1e2 * rnd(), 1e2 * rnd(), 1e2 * rnd());
        for literal in [false, true] {
            let p = {
                let mut p = Params::default();
                p.contact.literal_static_friction = literal;
                p.contact.exact_rolling_rate = false; // the 9×9 below takes the print's right-hand side
                p
            };
            let c = WallContact { u, axis: Vector3::z(), force: Vector3::zeros() };
            let got = static_friction(nc, &p, &c, &v, &omega, &lin, &ang).unwrap();
            let want = static_friction_9x9(nc, literal, &u, &v, &omega, &lin, &ang);
            assert!((got - want).norm() <= 1e-10 * want.norm(), "case {case} literal {literal}: {got:?} vs {want:?}");
            if !literal {
                assert!(got.dot(&u).abs() <= 1e-12 * got.norm(), "f_s must lie in the tangent plane");
            }
        }
    }
}

/// The rolling condition behind Eq. 18's rows 7–9 is d/dt (v + r_o Ω × u) = 0
/// (the contact point's velocity held at zero). With `exact_rolling_rate`
/// the static friction makes the contact point's acceleration, with u's rate
/// taken by central differences of the rigid motion (u from the turned frame
/// and the moved centroid, dt = 10⁻⁶ s), vanish in the tangent plane to
/// 10⁻⁶ m/s² (the quotient's O(dt²) error and round-off are below 10⁻⁸;
/// the terms it balances are ~10 m/s²), for a tilted section with bending
/// rates and for an upright one. With the print's (r_o/r_c)(Ω × v) the
/// contact point accelerates: for the upright section spinning at Ω_z and
/// moving towards the wall at v_n by exactly (r_o/r_c) Ω_z v_n round the
/// hole (the print's spurious term), for the tilted one by more (the print
/// also drops r_o Ω × (Ω × u)).
#[test]
fn exact_rolling_rate_holds_the_contact_point_at_rest() {
    let (ji, ro, rc) = (7850.0 * 4.83e-5, 0.0889, 0.0318);
    let nc = NodeConst {
        rho_area: 7850.0 * 0.0208,
        lateral_mass: 7850.0 * 0.0208,
        inertia: Vector3::new(ji, ji, 2.0 * ji),
        r_contact: ro,
        clearance: rc,
        ..NodeConst::default()
    };
    let (lin, ang) = (Vector3::new(300.0, -200.0, 900.0), Vector3::new(20.0, 10.0, -5.0));
    let v_n = 0.02;
    // A section on the wall at azimuth 40° whose contact point is at rest
    // but which moves towards the wall at v_n; returns the contact point's
    // tangential acceleration (m/s²) with the exact and the print's rate.
    let contact_acceleration = |turn: Vector3<f64>, omega: Vector3<f64>, exact: bool| {
        let rot: Matrix3<f64> = *nalgebra::Rotation3::from_scaled_axis(turn).matrix();
        let phi = 40f64.to_radians();
        let x = rc * Vector3::new(phi.cos(), phi.sin(), 0.0);
        let u = rot.transpose() * x.normalize();
        let v = -ro * omega.cross(&u) + v_n * u;
        let c = WallContact { u, axis: rot.transpose() * Vector3::z(), force: Vector3::zeros() };
        let p = {
            let mut p = Params::default();
            p.contact.exact_rolling_rate = exact;
            p
        };
        let fs = static_friction(&nc, &p, &c, &v, &omega, &lin, &ang).unwrap();
        let dv = (lin + fs) / nc.rho_area;
        let domega = (ang + ro * u.cross(&fs)).component_div(&nc.inertia);
        let u_at = |dt: f64| {
            let x1 = x + dt * (rot * v);
            let rot1 = rot * *nalgebra::Rotation3::from_scaled_axis(dt * omega).matrix();
            rot1.transpose() * Vector3::new(x1.x, x1.y, 0.0).normalize()
        };
        let dt = 1e-6;
        let du = (u_at(dt) - u_at(-dt)) / (2.0 * dt);
        let a = dv + ro * domega.cross(&u) + ro * omega.cross(&du);
        (a - u.dot(&a) * u).norm()
    };
    let tilted = (Vector3::new(0.02, -0.01, 0.7), Vector3::new(0.4, -0.3, 10.5));
    let upright = (Vector3::new(0.0, 0.0, 0.7), Vector3::new(0.0, 0.0, 10.5));
    for (turn, omega) in [tilted, upright] {
        let exact = contact_acceleration(turn, omega, true);
        assert!(exact < 1e-6, "exact rolling rate: the contact point accelerates at {exact} m/s²");
    }
    let spurious = (ro / rc) * 10.5 * v_n;
    let print = contact_acceleration(upright.0, upright.1, false);
    assert!((print / spurious - 1.0).abs() < 1e-6, "print, upright: {print} m/s² against {spurious}");
    let print = contact_acceleration(tilted.0, tilted.1, false);
    assert!(print > spurious, "print, tilted: {print} m/s²");
}

/// Eqs. 15–16 with deviation 2: kinetic friction on a node spinning against
/// the wall opposes the slip, has magnitude μ|f_n|, brakes the spin by
/// exactly r_o μ |f_n|/J_z, and pushes the centroid in the backward-whirl
/// direction (counter-clockwise seen from above for Ω_z > 0).
#[test]
fn kinetic_friction_opposes_slip_and_brakes_spin() {
    let (m, y, dy, i) = pressed_spinning(false, true, false);
    let (_, _, dy_free, _) = pressed_spinning(false, false, false);
    let d = &m.diagnostics()[i];
    assert_eq!(d.friction, FrictionState::Kinetic);
    let ff = Vector3::from(d.friction_force);
    let o = node_offset(i);
    let ro = m.grid.node_r_contact[i];
    let slip = ro * vec3(&y, o + OMEGA).cross(&Vector3::x());
    assert!((ff.normalize() + slip.normalize()).norm() < 1e-12, "friction {ff:?} vs slip {slip:?}");
    let fn_mag = d.contact_force;
    assert!((ff.norm() - m.params.contact.mu_d * fn_mag).abs() < 1e-9 * fn_mag);
    let (rho_area, jx) = m.node_mass(i);
    let brake = dy[o + OMEGA + 2] - dy_free[o + OMEGA + 2];
    let expected = -ro * m.params.contact.mu_d * fn_mag / (2.0 * jx);
    assert!((brake - expected).abs() < 1e-9 * expected.abs(), "{brake} vs {expected}");
    let push = vec3(&dy, o + V) - vec3(&dy_free, o + V);
    assert!((push - ff / rho_area).norm() < 1e-9 * ff.norm() / rho_area);
    // Inertial force R f_f at X = (r_c + δ, 0): torque about the hole axis > 0.
    let f_in = Vector3::new(ff.x, -ff.y, -ff.z);
    let x = vec3(&y, o + X);
    assert!(x.x * f_in.y - x.y * f_in.x > 0.0, "friction must drive backward whirl");
}

/// Results are bit-identical whatever the thread count: 40 steps of the
/// Table 2 string from a whirling state (contact, sliding and rolling nodes)
/// on 1 and 2 threads.
#[test]
fn identical_results_with_one_and_two_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let mut m = model(table2_spec(None), Params::default());
        let y0 = whirling_state(&m);
        let tol = Tolerances { rtol: 1e-5, atol: m.atol_vector([1e-6, 1e-5, 1e-8, 1e-7, 1e-8, 1e-10]) };
        let mut st = DormandPrince::new(y0.len(), tol, StepLimits::default());
        pool.install(|| {
            st.reset(&mut m, 10.0, &y0);
            for _ in 0..40 {
                st.step(&mut m, f64::INFINITY).unwrap();
            }
        });
        let contacts = m.diagnostics().iter().filter(|d| d.friction != FrictionState::None).count();
        (st.y().to_vec(), st.stats(), contacts)
    };
    let (y1, s1, c1) = run(1);
    let (y2, s2, _) = run(2);
    assert!(c1 > 10, "the state must exercise contact ({c1} nodes)");
    assert_eq!(s1, s2);
    assert!(y1.iter().zip(&y2).all(|(a, b)| a.to_bits() == b.to_bits()));
}

/// The coloured-difference Jacobian (model/jacobian.rs) is the derivative
/// of the right-hand side: J·d equals the central difference of f along a
/// random direction d, on the spinning, bowed, contacting state of
/// `whirling_state` restricted to its nodes off the wall (a smooth
/// neighbourhood). The tolerance 1e-5 relative to |J·d| covers the O(h²)
/// truncation of both differences and the round-off ε|f|/h ≈ 1e-16·10⁶/10⁻⁶.
#[test]
fn jacobian_is_the_derivative_of_the_rhs() {
    let mut m = model(short_spec(50.0, 30.0), {
        let mut p = Params::default();
        p.physics.contact = false;
        p
    });
    let y = whirling_state(&m);
    let t = 10.0;
    let jac = m.jacobian(t, &y);
    let mut seed = 7u64;
    let mut rnd = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    // Directions scaled like the perturbations of each field.
    let scale = |k: usize| match k % STATION {
        o if o < Q => 1e-6,
        o if o < X => 1e-7,
        o if o < NODE_DOF => 1e-6,
        o if o < NODE_DOF + GAMMA => 1e-8,
        _ => 1e-9,
    };
    let d: Vec<f64> = (0..y.len()).map(|k| scale(k) * rnd()).collect();
    let mut jd = vec![0.0; y.len()];
    for ((&r, &c), &v) in jac.rows.iter().zip(&jac.cols).zip(&jac.vals) {
        jd[r] += v * d[c];
    }
    let shifted = |s: f64| -> Vec<f64> { y.iter().zip(&d).map(|(a, b)| a + s * b).collect() };
    let (fp, fm) = (eval(&mut m, t, &shifted(1.0)), eval(&mut m, t, &shifted(-1.0)));
    let fd: Vec<f64> = fp.iter().zip(&fm).map(|(a, b)| (a - b) / 2.0).collect();
    let norm = jd.iter().map(|v| v * v).sum::<f64>().sqrt();
    let err = jd.iter().zip(&fd).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
    assert!(norm > 0.0 && err < 1e-5 * norm, "|J d − Δf| = {err:e}, |J d| = {norm:e}");
}
