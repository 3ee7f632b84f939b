//! The IMEX stepper ARK3(2)4L[2]SA and the model's linear part L: order of
//! convergence on a linear and a nonlinear split problem, the decay rates of
//! the Kelvin–Voigt damped string held by L, the exact split of L into four
//! chains, and agreement with Dormand–Prince on the full model.

use crate::integrate::{
    advance, ArkImex, Chain, ChainOperator, DormandPrince, OdeSystem, StepLimits, Stepper, Tolerances,
};
use crate::model::linear::{AXIAL_CHAIN, TORSION_CHAIN};
use crate::model::state::*;
use crate::model::{FrictionState, Grid, Model, Params};
use crate::testing::{short_spec, table2_spec, whirling_state};
use crate::Location;
use nalgebra::DMatrix;

/// A chain of `n` 2×2 blocks: n damped oscillators u'' = −ω² u − 2ζω u'
/// coupled to their neighbours by a spring of stiffness k (all linear).
fn oscillator_chain(n: usize, omega: f64, zeta: f64, k: f64) -> ChainOperator {
    let mut ch = Chain::zeros(2, (0..2 * n).collect());
    for b in 0..n {
        *ch.entry(1, b, 0, 1) = 1.0;
        *ch.entry(1, b, 1, 0) = -omega * omega - 2.0 * k;
        *ch.entry(1, b, 1, 1) = -2.0 * zeta * omega;
        if b > 0 {
            *ch.entry(0, b, 1, 0) = k;
        }
        if b + 1 < n {
            *ch.entry(2, b, 1, 0) = k;
        }
    }
    ChainOperator::new(2 * n, vec![ch])
}

/// y' = L y + N(y): L a stiff damped oscillator chain, N a smooth nonlinear
/// forcing (cubic spring and a time-dependent drive) taken explicitly.
struct Split {
    op: ChainOperator,
    cubic: f64,
}
impl OdeSystem for Split {
    fn dim(&self) -> usize {
        self.op.dim
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.op.apply(y, dy);
        for b in 0..self.op.dim / 2 {
            dy[2 * b + 1] += -self.cubic * y[2 * b].powi(3) + (t + b as f64).sin();
        }
    }
    fn locate(&self, index: usize) -> Location {
        Location { kind: "node", index, field: "y", s: 0.0 }
    }
}

fn fixed_step_run<T: Stepper>(st: &mut T, sys: &mut Split, y0: &[f64], t_end: f64) -> Vec<f64> {
    st.reset(sys, 0.0, y0);
    advance(st, sys, t_end, u64::MAX, |_, _| true).unwrap();
    st.y().to_vec()
}

fn imex_fixed(op: ChainOperator, h: f64) -> ArkImex {
    let n = op.dim;
    // A huge tolerance accepts every step; h_max (a ladder rung) fixes the size.
    ArkImex::new(
        op,
        Tolerances { rtol: 0.5, atol: vec![1e12; n] },
        StepLimits { h_min: 1e-14, h_max: h, max_steps: u64::MAX },
    )
}

/// Global error of ARK3(2)4L[2]SA falls as h³ on a nonlinear split problem
/// whose linear part is mildly stiff (|hλ| up to 20): halving h divides the
/// error by ≈ 8 (observed order in [2.7, 3.3] allows pre-asymptotic terms).
/// The reference is Dormand–Prince at rtol 1e-12.
#[test]
fn third_order_on_a_nonlinear_split_problem() {
    let make = || Split { op: oscillator_chain(4, 40.0, 0.3, 100.0), cubic: 50.0 };
    let y0: Vec<f64> = (0..8).map(|i| 0.1 * (i as f64 + 1.0).cos()).collect();
    let mut sys = make();
    let mut dp = DormandPrince::new(8, Tolerances { rtol: 1e-12, atol: vec![1e-14; 8] }, StepLimits::default());
    let exact = fixed_step_run(&mut dp, &mut sys, &y0, 2.0);
    let hs = [2f64.powi(-7), 2f64.powi(-8), 2f64.powi(-9)];
    let errs: Vec<f64> = hs
        .iter()
        .map(|&h| {
            let mut sys = make();
            let mut st = imex_fixed(sys.op.clone(), h);
            let y = fixed_step_run(&mut st, &mut sys, &y0, 2.0);
            y.iter().zip(&exact).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
        })
        .collect();
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((2.7..3.3).contains(&order), "observed order {order} from {errs:?}");
    }
}

/// On y' = L y (N = 0) the method is the L-stable ESDIRK: with steps far
/// beyond the explicit limit (hω = 80) a stiff damped oscillator decays and
/// never grows, and at resolved steps (hω = 0.4) its solution matches the
/// exact e^{Lt} y0 with 3rd-order convergence.
#[test]
fn linear_part_is_stable_and_accurate() {
    let (omega, zeta) = (2000.0, 0.05);
    let op = oscillator_chain(1, omega, zeta, 0.0);
    let sys = Split { op: op.clone(), cubic: 0.0 };
    struct Free(Split);
    impl OdeSystem for Free {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
            self.0.op.apply(y, dy)
        }
        fn locate(&self, index: usize) -> Location {
            self.0.locate(index)
        }
    }
    let mut free = Free(sys);
    let y0 = [1.0, 0.0];
    // Stiff: 40 steps of h = 2^-5 s (hω ≈ 62).
    let mut st = imex_fixed(op.clone(), 2f64.powi(-5));
    st.reset(&mut free, 0.0, &y0);
    let mut energy_prev = 0.5 * (omega * omega * y0[0] * y0[0] + y0[1] * y0[1]);
    for _ in 0..40 {
        st.step(&mut free, f64::INFINITY).unwrap();
        let y = st.y();
        let energy = 0.5 * (omega * omega * y[0] * y[0] + y[1] * y[1]);
        assert!(energy <= energy_prev * (1.0 + 1e-12), "energy grew from {energy_prev} to {energy}");
        energy_prev = energy;
    }
    // Resolved: against the closed form of the damped oscillator, the error
    // falls as h³ (observed order in [2.7, 3.3]) once hω ≤ 0.12 (above that
    // the error is still pre-asymptotic).
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    let s = zeta * omega;
    let t_end = 0.01;
    let exact = (-s * t_end).exp() * ((wd * t_end).cos() + s / wd * (wd * t_end).sin());
    let errs: Vec<f64> = [-14, -15, -16, -17]
        .iter()
        .map(|&e| {
            let mut st = imex_fixed(op.clone(), 2f64.powi(e));
            st.reset(&mut free, 0.0, &y0);
            advance(&mut st, &mut free, t_end, u64::MAX, |_, _| true).unwrap();
            (st.y()[0] - exact).abs()
        })
        .collect();
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((2.7..3.3).contains(&order), "observed order {order} from {errs:?}");
    }
}

fn short_model(p: Params) -> Model {
    Model::new(Grid::build(&short_spec(100.0, 60.0)).unwrap(), p).unwrap()
}

/// About the straight prestressed state the Jacobian of the right-hand side
/// in (v, Ω, κ, Γ) has no entries outside the four chains of `linear_operator`
/// (axial, torsion, two bending planes): checked column by column with
/// central differences on a short string; entries outside the chains are at
/// most round-off (≤ 1e-6 of the largest entry, the differencing noise).
#[test]
fn jacobian_splits_into_four_chains() {
    let mut m = short_model(Params::default().linear_reference());
    let mut op = m.linear_operator();
    let y0 = m.initial_state();
    let dim = y0.len();
    let mut in_chain = vec![false; dim];
    for ch in &op.chains {
        for &i in &ch.index {
            if i != crate::integrate::ABSENT {
                in_chain[i] = true;
            }
        }
    }
    let (mut fp, mut fm) = (vec![0.0; dim], vec![0.0; dim]);
    let mut col = vec![0.0; dim];
    let mut l_col = vec![0.0; dim];
    let mut largest: f64 = 0.0;
    let mut outside: f64 = 0.0;
    let mut mismatch: f64 = 0.0;
    for j in (0..dim).filter(|&j| in_chain[j]) {
        let eps = if j % STATION < Q {
            1e-6
        } else if j % STATION < NODE_DOF + GAMMA {
            1e-8
        } else {
            1e-9
        };
        let mut y = y0.clone();
        y[j] += eps;
        m.eval(0.0, &y, &mut fp);
        y[j] -= 2.0 * eps;
        m.eval(0.0, &y, &mut fm);
        col.fill(0.0);
        col[j] = 1.0;
        op.apply(&col, &mut l_col);
        for i in 0..dim {
            let d = (fp[i] - fm[i]) / (2.0 * eps);
            largest = largest.max(d.abs());
            if in_chain[i] {
                mismatch = mismatch.max((d - l_col[i]).abs());
            } else if i % STATION < Q || (i % STATION >= NODE_DOF && i / STATION < m.n_elements()) {
                outside = outside.max(d.abs());
            }
        }
    }
    assert!(largest > 1e6, "the operator must be stiff ({largest})");
    assert!(outside <= 1e-6 * largest, "coupling outside the chains: {outside} of {largest}");
    assert!(mismatch <= 1e-6 * largest, "L differs from the one-column Jacobian by {mismatch} of {largest}");
}

/// Dense matrix of one chain of L over its present slots.
fn chain_matrix(ch: &Chain) -> DMatrix<f64> {
    let (b, nb) = (ch.b, ch.n_blocks());
    let slots: Vec<usize> = (0..nb * b).filter(|&s| ch.index[s] != crate::integrate::ABSENT).collect();
    let pos = |s: usize| slots.iter().position(|&x| x == s);
    let mut a = DMatrix::<f64>::zeros(slots.len(), slots.len());
    for k in 0..nb {
        for r in 0..b {
            let Some(row) = pos(k * b + r) else { continue };
            for c in 0..b {
                for (part, kk) in [(&ch.lower, k.wrapping_sub(1)), (&ch.diag, k), (&ch.upper, k + 1)] {
                    if kk < nb {
                        if let Some(col) = pos(kk * b + c) {
                            a[(row, col)] += part[(k * b + r) * b + c];
                        }
                    }
                }
            }
        }
    }
    a
}

/// L holds the Kelvin–Voigt damped axial and torsional waves of the string:
/// for a uniform pipe clamped at the top and free at the bit (constant WOB,
/// bit torque off), m ü = K u'' + 2C u̇'' (axial: m = ρA, K = EA, C = C_Γ,z;
/// torsion: m = ρI_z, K = GI_z, C = C_K,z) has modes k_n = (2n−1)π/(2L) with
/// eigenvalues λ = −C k²/m ± i √(K k²/m − (C k²/m)²). The lowest three
/// eigenvalues of the axial and torsion chains match within the O((kΔs)²)
/// discretisation error of the staggered grid (≤ 0.1 % at kΔs ≤ 0.04).
#[test]
fn axial_and_torsion_chains_have_the_damped_wave_eigenvalues() {
    let mut spec = short_spec(200.0, 0.0);
    spec.sections.retain(|s| s.length > 0.0 && s.od < 0.2);
    spec.sections[0].element_length = 1.0;
    let p = {
        let mut p = Params::default();
        p.operating.bit_torque = 0.0;
        p
    };
    let m = Model::new(Grid::build(&spec).unwrap(), p.clone()).unwrap();
    let op = m.linear_operator();
    let (od, id) = (spec.sections[0].od, spec.sections[0].id);
    let area = std::f64::consts::PI / 4.0 * (od * od - id * id);
    let iz = std::f64::consts::PI / 32.0 * (od.powi(4) - id.powi(4));
    let length = m.grid.length();
    let cases = [
        ("axial", AXIAL_CHAIN, p.material.rho * area, p.material.youngs_modulus * area, p.material.c_gamma_axial),
        ("torsion", TORSION_CHAIN, p.material.rho * iz, p.material.shear_modulus * iz, p.material.c_kappa_torsion),
    ];
    for (name, chain, mass, stiffness, c) in cases {
        let eig = chain_matrix(&op.chains[chain]).complex_eigenvalues();
        for n in 1..=3 {
            let k = (2.0 * n as f64 - 1.0) * std::f64::consts::PI / (2.0 * length);
            let sigma = c * k * k / mass;
            let wd = (stiffness * k * k / mass - sigma * sigma).sqrt();
            let best = eig
                .iter()
                .filter(|z| z.im > 0.0)
                .map(|z| ((z.re + sigma).abs() / sigma).max((z.im - wd).abs() / wd))
                .fold(f64::INFINITY, f64::min);
            assert!(best < 1e-3, "{name} mode {n}: no eigenvalue within 0.1 % of {} ± {}i (best {best})", -sigma, wd);
        }
    }
}

/// y' = L·y alone with the model's L (the linear Timoshenko beam of a short
/// string, every chain, stiff eigenvalues to ≈ −10⁶ s⁻¹) from a smooth
/// lateral, axial and torsional velocity field, which excites every mode up
/// to the shear–rotation one (ω ≈ 7·10⁴ rad/s). Once h resolves it (hω ≤ 1)
/// the IMEX global error falls as h³ (observed order in [2.6, 3.4]) against
/// Dormand–Prince at rtol 1e-11; at larger steps the L-stable implicit part
/// damps that mode instead (which is what it is for).
#[test]
fn third_order_on_the_linear_beam() {
    let m = short_model(Params::default());
    let op = m.linear_operator();
    struct Beam(ChainOperator);
    impl OdeSystem for Beam {
        fn dim(&self) -> usize {
            self.0.dim
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
            self.0.apply(y, dy)
        }
        fn locate(&self, index: usize) -> Location {
            Location { kind: "node", index, field: "y", s: 0.0 }
        }
    }
    let mut y0 = vec![0.0; op.dim];
    let n = m.n_elements();
    for i in 1..n {
        let s = std::f64::consts::PI * i as f64 / n as f64;
        let o = node_offset(i);
        y0[o + V] = 0.01 * s.sin();
        y0[o + V + 2] = 0.001 * (2.0 * s).sin();
        y0[o + OMEGA + 2] = 0.1 * s.sin();
    }
    let mut beam = Beam(op.clone());
    let t_end = 0.005;
    let mut dp =
        DormandPrince::new(op.dim, Tolerances { rtol: 1e-11, atol: vec![1e-15; op.dim] }, StepLimits::default());
    dp.reset(&mut beam, 0.0, &y0);
    advance(&mut dp, &mut beam, t_end, u64::MAX, |_, _| true).unwrap();
    let exact = dp.y().to_vec();
    let errs: Vec<f64> = [-16, -17, -18]
        .iter()
        .map(|&e| {
            let mut st = imex_fixed(op.clone(), 2f64.powi(e));
            st.reset(&mut beam, 0.0, &y0);
            advance(&mut st, &mut beam, t_end, u64::MAX, |_, _| true).unwrap();
            st.y().iter().zip(&exact).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
        })
        .collect();
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((2.6..3.4).contains(&order), "observed order {order} from {errs:?}");
    }
}

/// The IMEX stepper and Dormand–Prince agree on the full model (contact,
/// sliding and rolling friction, eccentric load, bit torque): 0.3 s of the
/// short string from a whirling state, against Dormand–Prince at rtol 1e-7
/// (whose step is stability-limited, so its error is far below that). Contact
/// switches amplify local errors, so the bound is on the global error: at
/// rtol 1e-7 the lateral positions agree to 1 µm (3·10⁻⁵ of the 3 cm
/// clearance), and the error falls by more than 10 when the tolerances fall by 100.
#[test]
fn imex_agrees_with_dormand_prince_on_the_model() {
    let p = {
        let mut p = Params::default();
        p.numerics.t_ramp = 0.0;
        p
    };
    let run = |imex: bool, scale: f64| {
        let mut m = short_model(p.clone());
        let y0 = whirling_state(&m);
        let atol = [1e-8, 1e-7, 1e-10, 1e-9, 1e-10, 1e-12].map(|a| a * scale);
        let tol = Tolerances { rtol: 1e-7 * scale, atol: m.atol_vector(atol) };
        let mut contacts = 0;
        let mut count = |m: &mut Model| {
            contacts = contacts.max(m.diagnostics().iter().filter(|d| d.friction != FrictionState::None).count());
            true
        };
        let y = if imex {
            let mut st = ArkImex::new(m.linear_operator(), tol, StepLimits::default());
            st.reset(&mut m, 0.0, &y0);
            advance(&mut st, &mut m, 0.3, u64::MAX, |_, m| count(m)).unwrap();
            st.y().to_vec()
        } else {
            let mut st = DormandPrince::new(y0.len(), tol, StepLimits::default());
            st.reset(&mut m, 0.0, &y0);
            advance(&mut st, &mut m, 0.3, u64::MAX, |_, m| count(m)).unwrap();
            st.y().to_vec()
        };
        (y, contacts)
    };
    let (yd, _) = run(false, 1.0);
    let lateral_error = |y: &[f64]| largest_lateral_difference(y, &yd);
    let (y_tight, ci) = run(true, 1.0);
    let (y_loose, _) = run(true, 100.0);
    assert!(ci >= 3, "the run must bring nodes into contact ({ci})");
    let (tight, loose) = (lateral_error(&y_tight), lateral_error(&y_loose));
    eprintln!("lateral error {tight} at rtol 1e-7, {loose} at 1e-5");
    assert!(tight < 1e-6, "lateral positions differ by {tight} m at rtol 1e-7");
    assert!(tight < loose / 10.0, "error must fall with the tolerance: {tight} at 1e-7, {loose} at 1e-5");
}

/// Bit-identical results on 1 and 2 threads with the IMEX stepper (the block
/// solves run chain by chain, each in a fixed order), with the friction
/// decided at every evaluation and held per step (numerics.hold_friction);
/// and with it held, a run continued from a checkpoint after 10 steps ends
/// bit for bit where the unbroken run does (the marked friction is
/// recomputed from the restored state). The same with multirate stepping
/// (windows and their first steps follow from the state alone).
#[test]
fn imex_identical_with_one_and_two_threads() {
    let model = |hold: bool| {
        let mut m = Model::new(Grid::build(&table2_spec(None)).unwrap(), Params::default()).unwrap();
        m.hold_per_step = hold;
        m
    };
    let run = |threads: usize, hold: bool, multirate: bool, split: Option<usize>| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let mut m = model(hold);
        let y0 = whirling_state(&m);
        let tol = Tolerances { rtol: 1e-5, atol: m.atol_vector([1e-6, 1e-5, 1e-8, 1e-7, 1e-8, 1e-10]) };
        let layout = multirate.then(|| m.stations()).flatten();
        pool.install(|| {
            let mut st = ArkImex::new(m.linear_operator(), tol, StepLimits::default());
            st.set_multirate(layout);
            st.reset(&mut m, 10.0, &y0);
            // Multirate needs longer steps than the first few to find windows.
            for k in 0..if multirate { 80 } else { 20 } {
                if split == Some(k) {
                    let (cp, y) = (st.checkpoint(), st.y().to_vec());
                    m = model(hold);
                    st = ArkImex::new(m.linear_operator(), st.tol.clone(), st.limits);
                    st.set_multirate(layout);
                    st.restore(&mut m, &cp, &y);
                }
                st.step(&mut m, f64::INFINITY).unwrap();
            }
            (st.y().to_vec(), st.stats())
        })
    };
    let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
    for (hold, multirate) in [(false, false), (true, false), (false, true), (true, true)] {
        let (y1, s1) = run(1, hold, multirate, None);
        let (y2, s2) = run(2, hold, multirate, None);
        assert_eq!(s1, s2);
        assert!(same(&y1, &y2), "hold_friction = {hold}, multirate = {multirate}: 1 and 2 threads differ");
        if multirate {
            assert!(s1.window_steps > 0, "hold_friction = {hold}: the windows must be used");
        }
    }
    let (y_free, _) = run(1, false, false, None);
    let (y_held, _) = run(1, true, false, None);
    assert!(!same(&y_free, &y_held), "holding the friction must change the steps");
    let (y_resumed, _) = run(1, true, false, Some(10));
    assert!(same(&y_held, &y_resumed), "a resumed held run must continue bit for bit");
    let (y_multi, _) = run(1, false, true, None);
    let (y_multi_resumed, _) = run(1, false, true, Some(40));
    assert!(same(&y_multi, &y_multi_resumed), "a resumed multirate run must continue bit for bit");
}

/// A window's f from `Model::eval_stations` is the whole evaluation's, bit
/// for bit, on its stations (each station's f reads only its own and its
/// neighbours' components, so nothing else may change it), and the
/// evaluation leaves every other component of dy alone.
#[test]
fn station_evaluation_matches_the_whole() {
    let mut m = Model::new(Grid::build(&table2_spec(None)).unwrap(), Params::default()).unwrap();
    let y = whirling_state(&m);
    let dim = y.len();
    let mut whole = vec![0.0; dim];
    m.eval(1.0, &y, &mut whole);
    let n = m.n_nodes();
    for stations in [0..40, 1900..2100, 2000..n, (n - 1)..n] {
        let mut part = vec![f64::NAN; dim];
        m.eval_stations(1.0, &y, &mut part, stations.clone());
        let span = node_offset(stations.start)..(node_offset(stations.end)).min(dim);
        for i in 0..dim {
            if span.contains(&i) {
                assert_eq!(part[i].to_bits(), whole[i].to_bits(), "{stations:?}: component {i}");
            } else {
                assert!(part[i].is_nan(), "{stations:?}: component {i} outside the stations written");
            }
        }
    }
}

/// Largest difference of the nodes' lateral positions X, Y between two states, m.
fn largest_lateral_difference(y: &[f64], reference: &[f64]) -> f64 {
    let mut worst: f64 = 0.0;
    for i in 0..=((y.len() - NODE_DOF) / STATION) {
        let o = node_offset(i) + X;
        worst = worst.max((y[o] - reference[o]).abs()).max((y[o + 1] - reference[o + 1]).abs());
    }
    worst
}

/// The string pressed into the wall of the abandon tests (1000 m of pipe
/// over 220 m of collar, no ramp), and its state.
fn pressed_string() -> (Model, Vec<f64>) {
    let mut p = Params::default();
    p.numerics.t_ramp = 0.0;
    let m = Model::new(Grid::build(&short_spec(1000.0, 220.0)).unwrap(), p).unwrap();
    let y0 = whirling_state(&m);
    (m, y0)
}

/// A multirate IMEX stepper at `y0` that gives its step up on `flag`.
fn multirate_stepper(m: &mut Model, y0: &[f64], flag: &crate::integrate::Abandon) -> ArkImex {
    let mut st = ArkImex::new(m.linear_operator(), tight(m, 1.0), StepLimits::default());
    st.set_abandon_flag(flag.clone());
    st.set_multirate(m.stations());
    st.reset(m, 0.0, y0);
    st
}

/// The abandon flag (set by the bindings on a signal) gives a multirate step
/// up inside its windows: on the string pressed into the wall of the test
/// below, whose first step is re-stepped in windows, the flagged step
/// returns `Abandoned` at t = 0 with the state untouched, and once the flag
/// is cleared the same step gives the unflagged step's state bit for bit
/// (the step size was not changed by the step given up).
#[test]
fn an_abandoned_multirate_step_leaves_the_state_and_is_taken_again_the_same() {
    use crate::error::IntegrationError;
    use crate::integrate::Abandon;
    let (mut m, y0) = pressed_string();
    let stepper = |m: &mut Model, flag: &Abandon| multirate_stepper(m, &y0, flag);
    let free = Abandon::default();
    let mut plain = stepper(&mut m, &free);
    plain.step(&mut m, 0.01).unwrap();
    assert!(plain.stats().window_steps > 0, "the first step must be re-stepped in windows");
    let flag = Abandon::default();
    flag.request();
    let mut flagged = stepper(&mut m, &flag);
    let given_up = flagged.step(&mut m, 0.01);
    assert!(matches!(given_up, Err(IntegrationError::Abandoned { t }) if t == 0.0), "{given_up:?}");
    assert!(flagged.t() == 0.0 && flagged.y() == y0.as_slice(), "the state must be the last accepted step's");
    flag.clear();
    flagged.step(&mut m, 0.01).unwrap();
    assert!(flagged.t() == plain.t() && flagged.y() == plain.y(), "the step taken again must be the same");
}

/// A step given up at any moment — before its first trial, between two
/// window steps after rejected trials — is taken again as the same step:
/// the state, the step size it proposes next and the counters after the
/// step equal those of a step never given up, bit for bit. The moment is a
/// wall-clock instant (what the bindings use: the end of their first 50 ms),
/// swept over the plain steps' own duration, so that some fall inside a
/// step; at least one must, or the test has not tested anything.
#[test]
fn a_step_given_up_at_any_instant_is_taken_again_the_same() {
    use crate::error::IntegrationError;
    use crate::integrate::Abandon;
    use std::time::Instant;
    let (mut m, y0) = pressed_string();
    let stepper = |m: &mut Model, flag: &Abandon| multirate_stepper(m, &y0, flag);
    const STEPS: usize = 4;
    let never = Abandon::default();
    let mut plain = stepper(&mut m, &never);
    let started = Instant::now();
    for _ in 0..STEPS {
        plain.step(&mut m, 1.0).unwrap();
    }
    let took = started.elapsed();
    assert!(plain.stats().window_steps > 0, "the steps must be re-stepped in windows");
    let mut given_up = 0;
    for k in 1..=12u32 {
        let flag = Abandon::default();
        let mut st = stepper(&mut m, &flag);
        flag.due_at(Some(Instant::now() + took.mul_f64(f64::from(k) / 13.0)));
        let mut done = 0;
        while done < STEPS {
            match st.step(&mut m, 1.0) {
                Ok(()) => done += 1,
                Err(IntegrationError::Abandoned { .. }) => {
                    given_up += 1;
                    flag.due_at(None);
                }
                Err(e) => panic!("{e}"),
            }
        }
        assert!(st.t() == plain.t() && st.y() == plain.y(), "given up at {k}/13 of the steps' time");
        assert_eq!(st.next_step_size(), plain.next_step_size());
        assert_eq!(st.stats().accepted, plain.stats().accepted);
        assert_eq!(st.stats().window_steps, plain.stats().window_steps);
    }
    assert!(given_up > 0, "no step was given up in {took:?} × k/13: the sweep missed every step");
}

/// Tolerances of the multirate tests: those of `imex_agrees_with_dormand_prince_on_the_model`, scaled.
fn tight(m: &Model, scale: f64) -> Tolerances {
    Tolerances { rtol: 1e-7 * scale, atol: m.atol_vector([1e-8, 1e-7, 1e-10, 1e-9, 1e-10, 1e-12].map(|a| a * scale)) }
}

/// Multirate stepping (docs/integrators.md "Multirate") against single-rate
/// IMEX on a string with part of its collar pressed into the wall (420
/// stations, some tens of them on the wall, sliding and rolling), 0.01 s: the
/// windows take the contact and the long steps the rest. Against a
/// single-rate reference at 100× tighter tolerances the lateral positions
/// agree to 1 µm (3·10⁻⁵ of the 3 cm clearance: the bound of the
/// IMEX–Dormand–Prince comparison, since contact switches amplify local
/// errors the same way), like single-rate IMEX at the same tolerance; the
/// error falls by more than 10 when the tolerances fall by 100; and the long
/// step is longer than the single-rate one (fewer steps of the whole
/// string), which is what the windows are for.
#[test]
fn multirate_agrees_with_single_rate_imex() {
    let p = {
        let mut p = Params::default();
        p.numerics.t_ramp = 0.0;
        p
    };
    let run = |multirate: bool, scale: f64| {
        let mut m = Model::new(Grid::build(&short_spec(1000.0, 220.0)).unwrap(), p.clone()).unwrap();
        let y0 = whirling_state(&m);
        let mut st = ArkImex::new(m.linear_operator(), tight(&m, scale), StepLimits::default());
        st.set_multirate(multirate.then(|| m.stations()).flatten());
        let mut contacts = 0;
        st.reset(&mut m, 0.0, &y0);
        advance(&mut st, &mut m, 0.01, u64::MAX, |_, m| {
            contacts = contacts.max(m.diagnostics().iter().filter(|d| d.friction != FrictionState::None).count());
            true
        })
        .unwrap();
        (st.y().to_vec(), st.stats(), contacts)
    };
    let (reference, _, contacts) = run(false, 0.01);
    let lateral_error = |y: &[f64]| largest_lateral_difference(y, &reference);
    let (y_single, s_single, _) = run(false, 1.0);
    let (y_multi, s_multi, _) = run(true, 1.0);
    let (y_loose, _, _) = run(true, 100.0);
    let (single, multi, loose) = (lateral_error(&y_single), lateral_error(&y_multi), lateral_error(&y_loose));
    eprintln!(
        "{contacts} nodes in contact; lateral error single-rate {single}, multirate {multi}, multirate at 100x {loose}; \
         steps {} vs {} (+ {} window steps, {} rejected, {} station-steps)",
        s_single.accepted, s_multi.accepted, s_multi.window_steps, s_multi.window_rejected, s_multi.window_station_steps
    );
    assert!(contacts >= 10, "the run must press nodes into the wall ({contacts})");
    assert!(s_multi.window_steps > 0, "the windows must be used");
    assert!(multi < 1e-6, "multirate lateral positions differ by {multi} m at rtol 1e-7");
    assert!(multi < loose / 10.0, "error must fall with the tolerance: {multi} at 1e-7, {loose} at 1e-5");
    assert!(
        s_multi.accepted < s_single.accepted,
        "long steps {} not longer than single-rate {}",
        s_multi.accepted,
        s_single.accepted
    );
}
