//! Set-point schedules: the top-drive speed and the weight on bit changed
//! during a run, as a driller does in a step test (docs/model.md §4
//! "Set-point schedules").
//!
//! Before the first set point the operating point is the case's
//! (`operating.rpm` after the start-up ramp, `operating.wob_kN`). At set
//! point k (time t_k, ramp τ_k) each value moves from the one before to the
//! new one along the start-up ramp's smootherstep over [t_k, t_k + τ_k]
//! (τ_k = 0: a step). The values are in the case file's units (rpm, kN);
//! the methods give them in SI.

use crate::error::Error;
use crate::model::boundary::ramp;
use crate::model::params::Operating;
use crate::settings::{record, Bounds, Record};

record! {
    /// One set point of a schedule (`[[operating.schedule]]` of a case file).
    #[derive(Debug, Clone, Copy, PartialEq)]
    #[allow(non_snake_case)] // wob_kN: the key names its unit, as the case file does
    pub struct SetPoint in "operating.schedule" {
        /// When the change begins (the first at or after the start-up ramp ends; increasing).
        time: f64 = None, "s", Bounds::AtLeast(0.0);
        /// New top-drive speed.
        rpm: f64 = None, "rpm", Bounds::AtLeast(0.0);
        /// New weight on bit.
        wob_kN: f64 = None, "kN", Bounds::AtLeast(0.0);
        /// Time the change takes along the start-up ramp's smooth curve (0: a step; over by the next set point).
        ramp: f64 = Some(2.0), "s", Bounds::AtLeast(0.0);
    }
}

/// The set points of a run, in time order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Schedule {
    pub points: Vec<SetPoint>,
}

const RPM_TO_RAD_S: f64 = 2.0 * std::f64::consts::PI / 60.0;

/// Share of set point k's change done at time t, and its rate (1/s).
#[inline(always)]
fn progress(p: &SetPoint, t: f64) -> (f64, f64) {
    if t <= p.time {
        (0.0, 0.0)
    } else {
        ramp(t - p.time, p.ramp)
    }
}

impl Schedule {
    /// Every rule a schedule breaks, each naming `operating.schedule[k].<key>`:
    /// values finite and ≥ 0, times increasing, the first at or after the
    /// start-up ramp's end `t_ramp` (s), each ramp ending by the next set point.
    pub fn problems(&self, t_ramp: f64) -> Vec<Error> {
        let mut out = Vec::new();
        let key = |k: usize, field: &str| format!("operating.schedule[{k}].{field}");
        for (k, p) in self.points.iter().enumerate() {
            out.extend(p.problems_at(k));
            if k == 0 && p.time < t_ramp {
                out.push(Error::invalid(
                    key(k, "time"),
                    p.time,
                    format!("must not come before the start-up ramp ends (numerics.t_ramp = {t_ramp} s)"),
                ));
            }
            if let Some(next) = self.points.get(k + 1) {
                if next.time <= p.time || next.time.is_nan() {
                    out.push(Error::invalid(
                        key(k + 1, "time"),
                        next.time,
                        format!("must come after operating.schedule[{k}].time = {} s", p.time),
                    ));
                } else if p.time + p.ramp > next.time {
                    out.push(Error::invalid(
                        key(k, "ramp"),
                        p.ramp,
                        format!(
                            "must end by the next set point: {} s + {} s is after operating.schedule[{}].time = {} s",
                            p.time,
                            p.ramp,
                            k + 1,
                            next.time
                        ),
                    ));
                }
            }
        }
        out
    }

    /// The times a step must land on: where each change begins, s.
    pub fn event_times(&self) -> Vec<f64> {
        self.points.iter().map(|p| p.time).collect()
    }

    /// Set-point top-drive speed at time t (without the start-up ramp) and
    /// its rate, rad/s and rad/s².
    pub fn speed(&self, operating: &Operating, t: f64) -> (f64, f64) {
        let (mut omega, mut rate, mut before) = (operating.rotary_speed(), 0.0, operating.rpm);
        for p in &self.points {
            let (r, dr) = progress(p, t);
            if r == 0.0 && dr == 0.0 {
                break; // later set points have not begun either
            }
            omega += (p.rpm - before) * RPM_TO_RAD_S * r;
            rate += (p.rpm - before) * RPM_TO_RAD_S * dr;
            before = p.rpm;
        }
        (omega, rate)
    }

    /// Top-drive speed Ω_0(t) of a run and its rate, rad/s and rad/s²: the
    /// start-up ramp r(t) over `t_ramp` (s) to `operating.rpm`, with each set
    /// point's change added on top.
    pub fn top_drive_speed(&self, operating: &Operating, t_ramp: f64, t: f64) -> (f64, f64) {
        let (r, dr) = ramp(t, t_ramp);
        let omega = operating.rotary_speed();
        if self.points.is_empty() {
            return (omega * r, omega * dr);
        }
        let (set, rate) = self.speed(operating, t);
        (omega * r + (set - omega), omega * dr + rate)
    }

    /// Weight on bit at time t, N.
    pub fn wob(&self, operating: &Operating, t: f64) -> f64 {
        let (mut w, mut before) = (operating.wob(), operating.wob_kN);
        for p in &self.points {
            let (r, _) = progress(p, t);
            if r == 0.0 {
                break;
            }
            w += (p.wob_kN - before) * 1e3 * r;
            before = p.wob_kN;
        }
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn op() -> Operating {
        Operating { rpm: 60.0, wob_kN: 50.0, bit_torque: 0.0 }
    }

    #[test]
    fn values_follow_the_set_points_smoothly() {
        // 60 → 100 rpm over [10, 12] s, then 100 → 80 rpm and 50 → 150 kN as a step at 20 s.
        let s = Schedule {
            points: vec![
                SetPoint { time: 10.0, rpm: 100.0, wob_kN: 50.0, ramp: 2.0 },
                SetPoint { time: 20.0, rpm: 80.0, wob_kN: 150.0, ramp: 0.0 },
            ],
        };
        assert!(s.problems(5.0).is_empty());
        let rad = |rpm: f64| rpm * RPM_TO_RAD_S;
        assert_eq!(s.speed(&op(), 9.0).0, op().rotary_speed());
        assert!((s.speed(&op(), 11.0).0 - rad(80.0)).abs() < 1e-12); // half-way: smootherstep(1/2) = 1/2
        assert!((s.speed(&op(), 11.0).1 - rad(40.0) * 15.0 / 8.0 / 2.0).abs() < 1e-12); // 30 x²(1−x)² / τ
        assert!((s.speed(&op(), 15.0).0 - rad(100.0)).abs() < 1e-12);
        assert_eq!(s.wob(&op(), 20.0), 50e3); // the step begins after its time
        assert!((s.speed(&op(), 20.0 + 1e-9).0 - rad(80.0)).abs() < 1e-12);
        assert!((s.wob(&op(), 25.0) - 150e3).abs() < 1e-9);
    }

    #[test]
    fn problems_name_the_key() {
        let s = Schedule {
            points: vec![
                SetPoint { time: 3.0, rpm: 100.0, wob_kN: -1.0, ramp: 8.0 },
                SetPoint { time: 10.0, rpm: 80.0, wob_kN: 10.0, ramp: 1.0 },
                SetPoint { time: 9.0, rpm: 80.0, wob_kN: 10.0, ramp: 1.0 },
            ],
        };
        let text: Vec<String> = s.problems(5.0).iter().map(|e| e.to_string()).collect();
        assert!(text.iter().any(|m| m.contains("operating.schedule[0].wob_kN")), "{text:?}");
        assert!(text.iter().any(|m| m.contains("operating.schedule[0].time") && m.contains("t_ramp")), "{text:?}");
        assert!(text.iter().any(|m| m.contains("operating.schedule[0].ramp")), "{text:?}");
        assert!(text.iter().any(|m| m.contains("operating.schedule[2].time")), "{text:?}");
    }
}
