//! Sampling through dense output: probes (chosen nodes) at a high rate and
//! whole-string snapshots at a lower rate, with the quantities of model.md §7.
//!
//! Sample instants are k/rate on an absolute clock, so a run continued in
//! chunks samples exactly as an uninterrupted one.

use crate::integrate::Stepper;
use crate::model::state::*;
use crate::model::Model;

/// Per-node quantities at one instant.
#[derive(Debug, Clone, Copy, Default)]
pub struct NodeSample {
    /// Inertial lateral position, m.
    pub x: f64,
    pub y: f64,
    /// Revolution speed v_t = (X v_Y − Y v_X)/d, m/s (Eq. 31; > 0 backward whirl).
    pub vt: f64,
    /// Lateral acceleration a_r = √(v̇_x² + v̇_y²), m/s² (Eq. 33).
    pub ar: f64,
    /// What a collar-fixed sensor reads: lateral part of v̇ + Ω×v (body), m/s².
    pub ar_sensor: f64,
    /// Bending stress, larger of the adjacent elements' E r_o |κ_⊥|, Pa (Eq. 34).
    pub sigma_b: f64,
    /// Lateral deviation ratio R = d/r_c (Eq. 30); NaN where r_c = 0.
    pub r: f64,
    /// Relative contact speed: the tangential slip speed |v_r| of the point
    /// of the section facing the wall, P + r_o u (Eq. 14 without its normal
    /// part), m/s; 0 on the axis. Pure rolling has v_r ≈ 0.
    pub slip: f64,
    /// Spin Ω_z, rad/s.
    pub spin: f64,
    /// Axial force F_z (tension positive) and torque −M_z, N and N·m: means
    /// of the adjacent elements' resultants of the last evaluation.
    pub axial_force: f64,
    pub torque: f64,
}

/// Computes the model.md §7 quantities of node i from a state and its derivative
/// (`model` must just have been evaluated at this state, for the resultants).
pub fn node_sample(model: &Model, y: &[f64], dy: &[f64], i: usize) -> NodeSample {
    use crate::model::kinematics::rotation;
    let o = node_offset(i);
    // Node 0 is held laterally (v_z free only under a held hook load, and
    // not lateral); its v slot may carry the drive's integral. The bit node
    // is on the axis; its v_x slot may carry the penetration.
    let on_axis = |a: nalgebra::Vector3<f64>| nalgebra::Vector3::new(0.0, 0.0, a.z);
    let (v, dv) = match i {
        0 => Default::default(),
        i if i + 1 == model.n_nodes() => (on_axis(vec3(y, o + V)), on_axis(vec3(dy, o + V))),
        _ => (vec3(y, o + V), vec3(dy, o + V)),
    };
    let w = vec3(y, o + OMEGA);
    let x = vec3(y, o + X);
    let rot = rotation(&vec4(y, o + Q));
    // Lateral position and inertial velocity (Eq. 32) in the hole's local
    // axes (e1, e2, up-hole): X, Y, Z in the vertical hole.
    let frame = model.hole_frame(i, &x);
    let (x, vin) = match &frame {
        None => (x, rot * v),
        Some(f) => (f.to_local(&f.offset(&x)), f.to_local(&(rot * v))),
    };
    let to_inertial = |a: nalgebra::Vector3<f64>| frame.as_ref().map_or(a, |f| f.to_inertial(&a));
    let d = x.x.hypot(x.y);
    let sensor = dv + w.cross(&v);
    let slip = if d > 0.0 {
        let u = rot.transpose() * to_inertial(nalgebra::Vector3::new(x.x / d, x.y / d, 0.0));
        let vc = v + model.grid.node_r_contact[i] * w.cross(&u);
        (vc - u.dot(&vc) * u).norm()
    } else {
        0.0
    };
    let n = model.n_elements();
    let mut sigma: f64 = 0.0;
    if i > 0 {
        sigma = sigma.max(model.bending_stress(y, i - 1));
    }
    if i < n {
        sigma = sigma.max(model.bending_stress(y, i));
    }
    let rc = model.clearance(i);
    let (lo, hi) = (i.saturating_sub(1), i.min(n - 1));
    let (fa, ma) = model.element_resultants(lo);
    let (fb, mb) = model.element_resultants(hi);
    NodeSample {
        slip,
        spin: w.z,
        axial_force: 0.5 * (fa.z + fb.z),
        torque: -0.5 * (ma.z + mb.z),
        x: x.x,
        y: x.y,
        vt: if d > 0.0 { (x.x * vin.y - x.y * vin.x) / d } else { 0.0 },
        ar: dv.x.hypot(dv.y),
        ar_sensor: sensor.x.hypot(sensor.y),
        sigma_b: sigma,
        r: if rc >= model.params.contact.min_clearance { d / rc } else { f64::NAN },
    }
}

/// The model.md §7 quantities of a set of nodes over time, row-major (time, node).
#[derive(Debug, Clone, Default)]
pub struct Series {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub vt: Vec<f64>,
    pub ar: Vec<f64>,
    pub ar_sensor: Vec<f64>,
    pub sigma_b: Vec<f64>,
    pub r: Vec<f64>,
    pub slip: Vec<f64>,
}

impl Series {
    fn push(&mut self, s: &NodeSample) {
        self.x.push(s.x);
        self.y.push(s.y);
        self.vt.push(s.vt);
        self.ar.push(s.ar);
        self.ar_sensor.push(s.ar_sensor);
        self.sigma_b.push(s.sigma_b);
        self.r.push(s.r);
        self.slip.push(s.slip);
    }
}

/// Probe series, row-major (time, probe).
#[derive(Debug, Clone, Default)]
pub struct ProbeSeries {
    pub time: Vec<f64>,
    pub lateral: Series,
    /// Spin (rpm), axial force (N, tension positive), torque (N·m) at the probe.
    pub rpm: Vec<f64>,
    pub axial_force: Vec<f64>,
    pub torque: Vec<f64>,
    /// Surface torque N·m, hook load N, bit speed and top-drive speed rpm (one per time).
    pub surface_torque: Vec<f64>,
    pub hook_load: Vec<f64>,
    pub bit_rpm: Vec<f64>,
    pub top_drive_rpm: Vec<f64>,
    /// Weight on bit N (the rock's reaction, compressive positive) and the
    /// cutting law's depth of cut per revolution m (0 for the other laws).
    pub wob: Vec<f64>,
    pub depth_of_cut: Vec<f64>,
}

/// Snapshot series, row-major (time, node).
#[derive(Debug, Clone, Default)]
pub struct Snapshots {
    pub time: Vec<f64>,
    pub lateral: Series,
    /// |f_n|, N/m.
    pub contact_force: Vec<f64>,
    /// 0 none, 1 kinetic, 2 static.
    pub friction_state: Vec<i8>,
    /// Axial force F_z (tension positive) and torque −M_z at each node, N and N·m.
    pub axial_force: Vec<f64>,
    pub torque: Vec<f64>,
}

/// Collects probe and snapshot samples as the integration goes.
#[derive(Debug, Clone, Default)]
pub struct Sampler {
    pub probe_nodes: Vec<usize>,
    probe_dt: f64,
    snap_dt: f64,
    next_probe: u64,
    next_snap: u64,
    y: Vec<f64>,
    dy: Vec<f64>,
    pub probes: ProbeSeries,
    pub snapshots: Snapshots,
    /// Largest ||q| − 1| and compatibility residual seen at snapshots (see `Model::monitor`).
    pub max_quat_drift: f64,
    pub max_compat_residual: f64,
}

impl Sampler {
    /// Sampling of `probe_nodes` every 1/probe_rate s and of the whole string
    /// every 1/snapshot_rate s (a rate of 0 turns that part off), from time
    /// `t_now` on (inclusive).
    pub fn new(probe_nodes: Vec<usize>, probe_rate: f64, snapshot_rate: f64, t_now: f64, dim: usize) -> Sampler {
        let dt = |rate: f64| if rate > 0.0 { 1.0 / rate } else { 0.0 };
        let first = |dt: f64| if dt > 0.0 { (t_now / dt - 1e-9).ceil().max(0.0) as u64 } else { u64::MAX };
        let (probe_dt, snap_dt) = (dt(probe_rate), dt(snapshot_rate));
        Sampler {
            probe_nodes,
            probe_dt,
            snap_dt,
            next_probe: first(probe_dt),
            next_snap: first(snap_dt),
            y: vec![0.0; dim],
            dy: vec![0.0; dim],
            ..Default::default()
        }
    }

    fn due(next: u64, dt: f64, t1: f64) -> Option<f64> {
        if next == u64::MAX {
            return None;
        }
        let t = next as f64 * dt;
        (t <= t1 + 1e-12 * t1.abs().max(1.0)).then(|| t.min(t1))
    }

    /// Samples every instant due up to the stepper's current time, through its
    /// dense output over the last step.
    pub fn after_step<T: Stepper>(&mut self, stepper: &T, model: &mut Model) {
        let t1 = stepper.t();
        loop {
            let tp = Self::due(self.next_probe, self.probe_dt, t1);
            let ts = Self::due(self.next_snap, self.snap_dt, t1);
            let t = match (tp, ts) {
                (None, None) => break,
                (Some(a), Some(b)) => a.min(b),
                (Some(a), None) => a,
                (None, Some(b)) => b,
            };
            if ts == Some(t) {
                let all = 0..self.y.len();
                stepper.interpolate(t, &mut self.y, all.clone());
                // Forces, contact and friction from the state; v̇ from the dense
                // output's derivative where the stepper offers one (IMEX).
                model.eval(t, &self.y, &mut self.dy);
                stepper.dense_derivative(t, &mut self.dy, all);
            } else {
                self.evaluate_probe_stations(stepper, model, t);
            }
            if tp == Some(t) {
                self.record_probes(model, t);
                self.next_probe += 1;
            }
            if ts == Some(t) {
                self.record_snapshot(model, t);
                self.next_snap += 1;
            }
        }
    }

    /// What a probe sample reads, and only that: the dense output on the
    /// stations around each probe node, the surface and the bit, f there
    /// (`Model::eval_stations`: the whole evaluation's values on those
    /// stations, bit for bit) and the top-drive reactions. A probe sample is
    /// due at every step off the wall (1 kHz against steps of 1 ms), where
    /// evaluating the whole string cost a fifth of a step.
    fn evaluate_probe_stations<T: Stepper>(&mut self, stepper: &T, model: &mut Model, t: f64) {
        let dim = self.y.len();
        let last = model.n_nodes() - 1;
        let stations = |a: usize, b: usize| node_offset(a)..node_offset(b.min(last + 1)).min(dim);
        // Node i reads elements i − 1 and i, and they read nodes i − 1 … i + 1.
        stepper.interpolate(t, &mut self.y, stations(0, 2));
        stepper.interpolate(t, &mut self.y, stations(last, last + 1));
        for &i in &self.probe_nodes {
            stepper.interpolate(t, &mut self.y, stations(i.saturating_sub(1), i + 2));
        }
        model.eval_stations(t, &self.y, &mut self.dy, 0..1);
        for &i in &self.probe_nodes {
            model.eval_stations(t, &self.y, &mut self.dy, i..i + 1);
            stepper.dense_derivative(t, &mut self.dy, node_offset(i)..node_offset(i) + NODE_DOF);
        }
    }

    fn record_probes(&mut self, model: &Model, t: f64) {
        let p = &mut self.probes;
        p.time.push(t);
        for &i in &self.probe_nodes {
            let s = node_sample(model, &self.y, &self.dy, i);
            p.lateral.push(&s);
            p.rpm.push(s.spin * 30.0 / std::f64::consts::PI);
            p.axial_force.push(s.axial_force);
            p.torque.push(s.torque);
        }
        p.surface_torque.push(model.surface_torque());
        p.hook_load.push(model.hook_load());
        let n = model.n_nodes() - 1;
        p.bit_rpm.push(self.y[node_offset(n) + OMEGA + 2] * 30.0 / std::f64::consts::PI);
        p.top_drive_rpm.push(model.top_drive_speed(t, &self.y) * 30.0 / std::f64::consts::PI);
        let rock = model.bit_reaction(t, &self.y);
        p.wob.push(rock.wob);
        p.depth_of_cut.push(rock.depth_of_cut);
    }

    fn record_snapshot(&mut self, model: &Model, t: f64) {
        let s = &mut self.snapshots;
        s.time.push(t);
        for (i, d) in model.diagnostics().iter().enumerate() {
            let sample = node_sample(model, &self.y, &self.dy, i);
            s.lateral.push(&sample);
            s.axial_force.push(sample.axial_force);
            s.torque.push(sample.torque);
            s.contact_force.push(d.contact_force);
            s.friction_state.push(d.friction as i8);
        }
        let (drift, resid) = model.monitor(&self.y);
        self.max_quat_drift = self.max_quat_drift.max(drift);
        self.max_compat_residual = self.max_compat_residual.max(resid);
    }

    /// Indices of the next probe and snapshot instants (k in t = k/rate).
    pub fn next_indices(&self) -> (u64, u64) {
        (self.next_probe, self.next_snap)
    }
    /// Checks indices of the next sample instants for resuming at time t (s):
    /// for a part that is on, its instant k/rate must lie within one sampling
    /// interval of t — else the checkpoint was taken with other rates, and
    /// sampling from it would replay instants long past. Returns the
    /// offending field and its value.
    pub fn check_next_indices(&self, probe: u64, snapshot: u64, t: f64) -> Result<(), (&'static str, u64)> {
        let fits = |k: u64, dt: f64| dt == 0.0 || (k as f64 * dt - t).abs() <= dt * (1.0 + 1e-9) + 1e-12 * t.abs();
        if !fits(probe, self.probe_dt) {
            return Err(("next_probe", probe));
        }
        if !fits(snapshot, self.snap_dt) {
            return Err(("next_snapshot", snapshot));
        }
        Ok(())
    }
    /// Sets the indices of the next sample instants (when resuming; see
    /// [`Self::check_next_indices`]). A part that is off stays off.
    pub fn set_next_indices(&mut self, probe: u64, snapshot: u64) {
        if self.probe_dt > 0.0 {
            self.next_probe = probe;
        }
        if self.snap_dt > 0.0 {
            self.next_snap = snapshot;
        }
    }

    /// Number of values held in the buffers (probe and snapshot series).
    pub fn buffered_values(&self) -> usize {
        let per_probe_row = 11 * self.probe_nodes.len() + 4;
        let per_snapshot_node = 10;
        self.probes.time.len() * per_probe_row + self.snapshots.lateral.x.len() * per_snapshot_node
    }

    /// Hands over the collected samples and clears the buffers.
    pub fn take(&mut self) -> (ProbeSeries, Snapshots) {
        (std::mem::take(&mut self.probes), std::mem::take(&mut self.snapshots))
    }
}
