//! Disturbances: what a user does to the string to find the states it can
//! fall into (backward whirl is triggered by impacts; docs/whirl.md).
//!
//! - A [`Kick`] gives the nodes of a span an inertial lateral velocity at one
//!   instant: a consistent state edit (velocities are unknowns of their own;
//!   positions, attitudes and strains are left alone, so compatibility holds).
//!   The run applies it at an accepted step landing on its time and restarts
//!   the stepper there (`simulation.rs`).
//! - A [`Push`] is a lateral force per length over a span and a time window,
//!   fixed in azimuth or revolving, added to the node loads like the weight.
//!
//! Spans are measured along the undeformed string from the bit end (m above
//! the bit). Azimuths are inertial angles from X towards Y (rad). Backward
//! whirl is counter-clockwise seen from above (positive about +Z), opposite to
//! the string's clockwise spin (Ω_z > 0 about the down-hole d3).

use crate::error::{check, Error};
use crate::settings::{record, text_setting, Bounds, Extent};
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;

/// Which way a kick or push is aimed, as a case file names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Aim {
    /// Tangential, counter-clockwise seen from above (against the spin).
    Backward,
    /// Tangential, clockwise seen from above (with the spin).
    Forward,
    /// Along the record's fixed `azimuth`.
    Azimuth,
}
text_setting!(Aim { Backward => "backward", Forward => "forward", Azimuth => "azimuth" });

/// What a kick's `speed` is measured in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpeedUnit {
    /// Multiples of each node's pure-rolling contact speed Ω r_o.
    Rolling,
    /// m/s.
    MetresPerSecond,
}
text_setting!(SpeedUnit { Rolling => "rolling", MetresPerSecond => "m/s" });

record! {
    /// A kick as the case file's `[[disturbances]]` table of kind "kick"
    /// writes it (azimuth in rad here: the file's degrees converted at the
    /// user boundary).
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct KickRecord in "kicks" {
        /// Time of the kick.
        t: f64 = None, "s", Bounds::AtLeast(0.0);
        /// Lower end of the span above the bit (inside the string).
        from_bit: f64 = Some(0.0), "m", Bounds::AtLeast(0.0);
        /// Upper end of the span above the bit (above from_bit, the span starting inside the string).
        to_bit: f64 = Some(60.0), "m", Bounds::Above(0.0);
        /// "backward" or "forward" (tangential about the hole axis at each node's azimuth) or "azimuth" (along azimuth).
        direction: Aim = Some(Aim::Backward), "text";
        /// Size of the velocity, in speed_unit.
        speed: f64 = Some(1.0), "", Bounds::AtLeast(0.0);
        /// "rolling" (multiples of each node's pure-rolling contact speed Ω r_o, Ω the set speed at the kick) or "m/s".
        speed_unit: SpeedUnit = Some(SpeedUnit::Rolling), "text";
        /// Direction of an "azimuth" kick, and for whirl kicks the radial direction assumed at nodes still on the hole axis; from X towards Y.
        azimuth: f64 = Some(0.0), "rad";
        /// Replace the nodes' inertial lateral velocity instead of adding to it.
        replace: bool = Some(false), "bool";
    }
}

record! {
    /// A push as the case file's `[[disturbances]]` table of kind "push"
    /// writes it (azimuth in rad here).
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct PushRecord in "pushes" {
        /// Start of the window.
        t: f64 = None, "s", Bounds::AtLeast(0.0);
        /// Force per unit length.
        force: f64 = None, "N/m", Bounds::AtLeast(0.0);
        /// Length of the window (inf: the rest of the run).
        duration: Extent = Some(Extent(f64::INFINITY)), "s", Bounds::Above(0.0);
        /// Lower end of the span above the bit (inside the string).
        from_bit: f64 = Some(0.0), "m", Bounds::AtLeast(0.0);
        /// Upper end of the span above the bit (above from_bit, the span starting inside the string).
        to_bit: f64 = Some(60.0), "m", Bounds::Above(0.0);
        /// "azimuth" (fixed along azimuth), "backward" (revolving counter-clockwise seen from above at rate) or "forward" (clockwise).
        direction: Aim = Some(Aim::Azimuth), "text";
        /// Direction of the force at the start of the window, from X towards Y.
        azimuth: f64 = Some(0.0), "rad";
        /// Revolution rate of a revolving push (positive when revolving, 0 when fixed).
        rate: f64 = Some(0.0), "Hz", Bounds::AtLeast(0.0);
    }
}

impl KickRecord {
    /// The kick this record describes.
    pub fn kick(&self) -> Kick {
        Kick {
            t: self.t,
            from_bit: [self.from_bit, self.to_bit],
            direction: match self.direction {
                Aim::Backward => KickDirection::Backward,
                Aim::Forward => KickDirection::Forward,
                Aim::Azimuth => KickDirection::Azimuth(self.azimuth),
            },
            speed: match self.speed_unit {
                SpeedUnit::MetresPerSecond => KickSpeed::Absolute(self.speed),
                SpeedUnit::Rolling => KickSpeed::RollingFraction(self.speed),
            },
            azimuth: self.azimuth,
            replace: self.replace,
        }
    }
}

impl PushRecord {
    /// The push this record describes (a revolving push turns backward,
    /// counter-clockwise seen from above, at +rate).
    pub fn push(&self) -> Push {
        let sense = match self.direction {
            Aim::Azimuth => 0.0,
            Aim::Backward => 1.0,
            Aim::Forward => -1.0,
        };
        Push {
            t_start: self.t,
            t_end: self.t + self.duration.0,
            from_bit: [self.from_bit, self.to_bit],
            force: self.force,
            azimuth: self.azimuth,
            rate: sense * self.rate,
        }
    }
}

/// Direction of a kick's velocity in the horizontal plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum KickDirection {
    /// Tangential, counter-clockwise seen from above, about the hole axis.
    Backward,
    /// Tangential, clockwise seen from above (with the spin).
    Forward,
    /// Along a fixed inertial azimuth, rad from X towards Y.
    Azimuth(f64),
}

/// Size of a kick's velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum KickSpeed {
    /// m/s.
    Absolute(f64),
    /// A multiple of the pure-rolling contact speed Ω r_o of each node: the
    /// centroid speed of pure-rolling whirl, Ω the case's rotary speed (rad/s)
    /// and r_o the node's contact radius (m).
    RollingFraction(f64),
}

/// A lateral velocity given to a span at time `t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kick {
    /// s.
    pub t: f64,
    /// Span, m above the bit: lower and upper end.
    pub from_bit: [f64; 2],
    pub direction: KickDirection,
    pub speed: KickSpeed,
    /// For whirl directions: the radial direction assumed at nodes that lie
    /// on the hole axis (lateral offset below 10⁻³ of their clearance), rad.
    pub azimuth: f64,
    /// Replace the nodes' inertial lateral velocity instead of adding to it.
    pub replace: bool,
}

/// A lateral force per length on a span during [t_start, t_end).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Push {
    /// s.
    pub t_start: f64,
    pub t_end: f64,
    /// Span, m above the bit: lower and upper end.
    pub from_bit: [f64; 2],
    /// N/m.
    pub force: f64,
    /// Azimuth of the force at t_start, rad from X towards Y.
    pub azimuth: f64,
    /// Revolution rate of the force's direction, rev/s: > 0 backward
    /// (counter-clockwise seen from above), < 0 forward, 0 fixed.
    pub rate: f64,
}

impl Push {
    /// Inertial force per length at time t, N/m (zero outside the window).
    pub fn force_at(&self, t: f64) -> Vector3<f64> {
        if !(t >= self.t_start && t < self.t_end) {
            return Vector3::zeros();
        }
        let theta = self.azimuth + 2.0 * PI * self.rate * (t - self.t_start);
        Vector3::new(self.force * theta.cos(), self.force * theta.sin(), 0.0)
    }
}

/// The disturbances of a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Disturbances {
    pub kicks: Vec<Kick>,
    pub pushes: Vec<Push>,
}

fn check_span(name: &str, span: [f64; 2], length: f64) -> Result<(), Error> {
    let [lo, hi] = span;
    check(&format!("{name}.from_bit"), lo, lo.is_finite() && lo >= 0.0, "must be ≥ 0 m above the bit")?;
    check(
        &format!("{name}.to_bit"),
        hi,
        hi.is_finite() && hi > lo && lo < length,
        &format!("must exceed from_bit = {lo} m, and the span must start inside the {length} m string"),
    )
}

impl Disturbances {
    /// Checks the spans against a string of `length` m (the rules between
    /// fields; each field's own bounds are its record's, [`KickRecord`],
    /// [`PushRecord`]); the error names the field.
    pub fn validate(&self, length: f64) -> Result<(), Error> {
        for (k, kick) in self.kicks.iter().enumerate() {
            check_span(&format!("kicks[{k}]"), kick.from_bit, length)?;
        }
        for (k, push) in self.pushes.iter().enumerate() {
            check_span(&format!("pushes[{k}]"), push.from_bit, length)?;
        }
        Ok(())
    }

    /// Times (s) at which the run must land on an accepted step and restart
    /// its stepper: kicks and the edges of push windows, sorted, each once.
    pub fn event_times(&self) -> Vec<f64> {
        let mut times: Vec<f64> = self.kicks.iter().map(|k| k.t).collect();
        for p in &self.pushes {
            times.push(p.t_start);
            if p.t_end.is_finite() {
                times.push(p.t_end);
            }
        }
        times.sort_by(f64::total_cmp);
        times.dedup();
        times
    }
}

/// The inertial lateral velocity a kick gives a node at inertial position `x`
/// (m) with contact radius `r_o` (m) and clearance `clearance` (m), for a
/// rotary speed `rotary_speed` (rad/s). m/s.
pub fn kick_velocity(kick: &Kick, x: &Vector3<f64>, r_o: f64, clearance: f64, rotary_speed: f64) -> Vector3<f64> {
    let speed = match kick.speed {
        KickSpeed::Absolute(s) => s,
        KickSpeed::RollingFraction(f) => f * rotary_speed * r_o,
    };
    let along = |a: f64| Vector3::new(a.cos(), a.sin(), 0.0);
    let radial = || {
        let d = x.x.hypot(x.y);
        if d > 1e-3 * clearance {
            Vector3::new(x.x / d, x.y / d, 0.0)
        } else {
            along(kick.azimuth)
        }
    };
    let dir = match kick.direction {
        KickDirection::Azimuth(a) => along(a),
        // e_Z × u: counter-clockwise seen from above.
        KickDirection::Backward => Vector3::z().cross(&radial()),
        KickDirection::Forward => -Vector3::z().cross(&radial()),
    };
    speed * dir
}

/// Applies a kick to a node's body velocity `v` given its rotation `rot`
/// (body → inertial): adds (or replaces the lateral part with) `dv_inertial`.
pub fn kicked_body_velocity(
    v: &Vector3<f64>,
    rot: &Matrix3<f64>,
    dv_inertial: &Vector3<f64>,
    replace: bool,
) -> Vector3<f64> {
    let mut v_in = rot * v;
    if replace {
        v_in.x = dv_inertial.x;
        v_in.y = dv_inertial.y;
    } else {
        v_in += dv_inertial;
    }
    rot.transpose() * v_in
}
