//! The hole axis of a deviated well: the minimum-curvature path of a
//! directional survey, and at any measured depth its point, down-hole tangent
//! and a frame of the normal plane transported along it (docs/model.md "Well
//! paths").
//!
//! Between two survey stations the axis is the circular arc that leaves the
//! upper station along its tangent and reaches the lower one along its own
//! (Sawaryn & Thorogood 2005). Frame: inertial X east, Y north, Z up, the top
//! of the string at the origin; a station of inclination I and azimuth A has
//! the down-hole tangent t = (sin I sin A, sin I cos A, −cos I). The normal
//! plane's axes (e1, e2, with e1 × e2 = −t) start as (X, Y) projected on the
//! top's normal plane and are parallel-transported (no twist about t), so in
//! a vertical hole they are X and Y everywhere: lateral positions, whirl
//! directions and push azimuths mean what they mean in a vertical hole.

use crate::error::{check, Error};
use crate::settings::{record, Bounds, Record};
use nalgebra::{Matrix3, Vector3};

record! {
    /// One station of a directional survey (`[well] survey` rows of a case
    /// file, whose angles are in degrees; the core's in rad).
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct SurveyStation in "survey" {
        /// Measured depth along the hole axis.
        md: f64 = None, "m", Bounds::AtLeast(0.0);
        /// Inclination from the vertical.
        inclination: f64 = None, "rad", Bounds::Between(0.0, std::f64::consts::PI);
        /// Azimuth from north, clockwise seen from above.
        azimuth: f64 = None, "rad";
    }
}

/// The hole axis at one measured depth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoleFrame {
    /// Measured depth along the axis, m.
    pub md: f64,
    /// Point of the axis, inertial, m.
    pub point: Vector3<f64>,
    /// Unit down-hole tangent.
    pub tangent: Vector3<f64>,
    /// Transported axes of the normal plane (e1 × e2 = −tangent).
    pub e1: Vector3<f64>,
    pub e2: Vector3<f64>,
    /// Curvature vector (towards the centre of the bend), 1/m.
    pub curvature: Vector3<f64>,
}

impl HoleFrame {
    /// Lateral offset of the inertial point `x` from the axis, in the normal
    /// plane, inertial components (m).
    #[inline(always)]
    pub fn offset(&self, x: &Vector3<f64>) -> Vector3<f64> {
        let r = x - self.point;
        r - r.dot(&self.tangent) * self.tangent
    }
    /// The matrix of [`HoleFrame::to_local`]: rows e1, e2, −tangent.
    pub fn local_axes(&self) -> Matrix3<f64> {
        Matrix3::from_rows(&[self.e1.transpose(), self.e2.transpose(), -self.tangent.transpose()])
    }
    /// Components of an inertial vector along (e1, e2, −tangent): for a
    /// vertical hole its (X, Y, Z) components.
    #[inline(always)]
    pub fn to_local(&self, a: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(self.e1.dot(a), self.e2.dot(a), -self.tangent.dot(a))
    }
    /// The inertial vector of local components (e1, e2, −tangent).
    #[inline(always)]
    pub fn to_inertial(&self, a: &Vector3<f64>) -> Vector3<f64> {
        a.x * self.e1 + a.y * self.e2 - a.z * self.tangent
    }
}

/// One arc of the path, from station k to k+1.
#[derive(Debug, Clone, Copy)]
struct Arc {
    md: f64,
    length: f64,
    point: Vector3<f64>,
    tangent: Vector3<f64>,
    e1: Vector3<f64>,
    /// Dogleg β, rad; normal n (⟂ tangent, in the bend's plane) and binormal
    /// b = t × n (the axis the frame turns about); radius length/β and
    /// curvature β/length (1/m), kept so the hot path divides by neither.
    dogleg: f64,
    radius: f64,
    curvature: f64,
    normal: Vector3<f64>,
    binormal: Vector3<f64>,
}

/// Doglegs below this (rad) are straight: the arc formulas divide by β.
const STRAIGHT: f64 = 1e-9;

/// The minimum-curvature hole axis of a survey.
#[derive(Debug, Clone)]
pub struct HolePath {
    arcs: Vec<Arc>,
    /// The frame at the last station (straight beyond it).
    end: HoleFrame,
}

fn station_tangent(s: &SurveyStation) -> Vector3<f64> {
    let (si, ci) = s.inclination.sin_cos();
    let (sa, ca) = s.azimuth.sin_cos();
    Vector3::new(si * sa, si * ca, -ci)
}

/// Rodrigues rotation of `v` about the unit axis `b` by angle `phi`.
#[inline(always)]
fn rotate(v: &Vector3<f64>, b: &Vector3<f64>, phi: f64) -> Vector3<f64> {
    let (s, c) = phi.sin_cos();
    v * c + b.cross(v) * s + b * (b.dot(v) * (1.0 - c))
}

impl HolePath {
    /// The path of `survey` (stations by increasing MD; a survey starting
    /// below MD 0 is extended straight up to MD 0 along its first tangent).
    /// Errors name the station and the field.
    pub fn new(survey: &[SurveyStation]) -> Result<HolePath, Error> {
        if survey.is_empty() {
            return Err(Error::invalid("survey", 0, "must hold at least one station"));
        }
        for (k, s) in survey.iter().enumerate() {
            if let Some(e) = s.problems_at(k).into_iter().next() {
                return Err(e);
            }
            if k > 0 {
                let prev = survey[k - 1].md;
                let rule = format!("must exceed the previous station's {prev} m");
                check(&format!("survey[{k}].md"), s.md, s.md > prev, &rule)?;
            }
        }
        let mut stations = survey.to_vec();
        if stations[0].md > 0.0 {
            stations.insert(0, SurveyStation { md: 0.0, ..stations[0] });
        }
        let t0 = station_tangent(&stations[0]);
        // X projected on the top's normal plane (Y where the top is horizontal east–west).
        let mut e1 = Vector3::x() - t0.dot(&Vector3::x()) * t0;
        if e1.norm() < 1e-6 {
            e1 = Vector3::y() - t0.dot(&Vector3::y()) * t0;
        }
        let mut e1 = e1.normalize();
        let mut point = Vector3::zeros();
        let mut arcs = Vec::with_capacity(stations.len());
        for (k, w) in stations.windows(2).enumerate() {
            let (ta, tb) = (station_tangent(&w[0]), station_tangent(&w[1]));
            let length = w[1].md - w[0].md;
            let dogleg = ta.dot(&tb).clamp(-1.0, 1.0).acos();
            check(
                &format!("survey[{}].inclination", k + 1),
                dogleg,
                dogleg < 3.0,
                "turns the hole by a dogleg of ≥ 3 rad over one survey interval",
            )?;
            let (normal, binormal) = if dogleg < STRAIGHT {
                (Vector3::zeros(), Vector3::zeros())
            } else {
                let n = (tb - dogleg.cos() * ta) / dogleg.sin();
                (n, ta.cross(&n))
            };
            let (radius, curvature) = if dogleg < STRAIGHT { (0.0, 0.0) } else { (length / dogleg, dogleg / length) };
            let arc = Arc { md: w[0].md, length, point, tangent: ta, e1, dogleg, radius, curvature, normal, binormal };
            let f = arc.frame(length);
            point = f.point;
            e1 = f.e1;
            arcs.push(arc);
        }
        let last = stations.last().unwrap();
        let tangent = station_tangent(last);
        // Re-orthogonalise the transported e1 against the station's own tangent (round-off).
        let e1 = (e1 - e1.dot(&tangent) * tangent).normalize();
        let end = HoleFrame { md: last.md, point, tangent, e1, e2: (-tangent).cross(&e1), curvature: Vector3::zeros() };
        Ok(HolePath { arcs, end })
    }

    /// Whether the path is the vertical hole (every station at inclination 0).
    pub fn is_vertical(survey: &[SurveyStation]) -> bool {
        survey.iter().all(|s| s.inclination == 0.0)
    }

    /// Measured depth of the last station, m.
    pub fn total_depth(&self) -> f64 {
        self.end.md
    }

    /// The frame at measured depth `md` (m); straight beyond the last station
    /// (and above MD 0).
    pub fn frame_at(&self, md: f64) -> HoleFrame {
        let k = self.arcs.partition_point(|a| a.md + a.length <= md);
        if k >= self.arcs.len() {
            let e = &self.end;
            return HoleFrame { md, point: e.point + (md - e.md) * e.tangent, ..*e };
        }
        let a = &self.arcs[k];
        if md < a.md {
            // Above the first station: straight along its tangent.
            let f = a.frame(0.0);
            return HoleFrame { md, point: f.point + (md - f.md) * f.tangent, curvature: Vector3::zeros(), ..f };
        }
        a.frame(md - a.md)
    }

    /// Point, unit tangent and curvature vector (1/m) of the axis at
    /// measured depth `md` (m), and the MD range [lo, hi] of the smooth piece
    /// (one arc, or a straight end) they belong to: what the foot-point
    /// search needs of [`HolePath::frame_at`].
    #[inline(always)]
    fn piece_at(&self, md: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>, f64, f64) {
        let k = self.arcs.partition_point(|a| a.md + a.length <= md);
        if k >= self.arcs.len() {
            let e = &self.end;
            return (e.point + (md - e.md) * e.tangent, e.tangent, Vector3::zeros(), e.md, f64::INFINITY);
        }
        let a = &self.arcs[k];
        let u = md - a.md;
        if u < 0.0 {
            return (a.point + u * a.tangent, a.tangent, Vector3::zeros(), f64::NEG_INFINITY, a.md);
        }
        if a.dogleg < STRAIGHT {
            return (a.point + u * a.tangent, a.tangent, Vector3::zeros(), a.md, a.md + a.length);
        }
        let (s, c) = (u * a.curvature).sin_cos();
        (
            a.point + a.radius * (s * a.tangent + (1.0 - c) * a.normal),
            c * a.tangent + s * a.normal,
            a.curvature * (c * a.normal - s * a.tangent),
            a.md,
            a.md + a.length,
        )
    }

    /// The foot point of `x` on the axis: the measured depth where
    /// (x − axis)·tangent = 0, with the axis point and tangent there,
    /// searched from `md_guess` (m; the node's measured depth in the initial
    /// state). A node within 5 cm of its guess and on the same arc takes one
    /// Newton step with the curvature, δ = r·t/(1 − r·k), and the arc's
    /// second-order Taylor expansion there: both err by O(κ²δ³) < 10⁻⁸ m
    /// for any dogleg the grid follows, with one sin/cos and no division. Otherwise Newton's
    /// iteration s ← s + r·t on the exact arcs, which converges at the rate
    /// κ·|offset| per iteration (≈ 10⁻⁴), to 10⁻⁹ m.
    #[inline]
    pub fn foot(&self, x: &Vector3<f64>, md_guess: f64) -> (f64, Vector3<f64>, Vector3<f64>) {
        let (point, tangent, curvature, lo, hi) = self.piece_at(md_guess);
        let r = x - point;
        // 1/(1 − r·k) to first order: r·k ≤ clearance·κ ≈ 10⁻⁵.
        let step = r.dot(&tangent) * (1.0 + r.dot(&curvature));
        let mut md = md_guess + step;
        if step.abs() < 0.05 && md >= lo && md <= hi {
            let near = point + step * tangent + (0.5 * step * step) * curvature;
            // |t + δk| = √(1 + δ²κ²): normalised to O(δ⁴κ⁴) without a division.
            let bent = tangent + step * curvature;
            return (md, near, bent * (1.0 - 0.5 * step * step * curvature.norm_squared()));
        }
        let (mut point, mut tangent, ..) = self.piece_at(md);
        for _ in 0..8 {
            let step = (x - point).dot(&tangent);
            md += step;
            (point, tangent, ..) = self.piece_at(md);
            if step.abs() < 1e-9 {
                break;
            }
        }
        (md, point, tangent)
    }

    /// The offset of `x` from its foot point on the axis, in the axis's
    /// normal plane, inertial components (m): what wall contact measures;
    /// and the axis's unit down-hole tangent there.
    #[inline(always)]
    pub fn lateral_offset(&self, x: &Vector3<f64>, md_guess: f64) -> (Vector3<f64>, Vector3<f64>) {
        let (_, point, tangent) = self.foot(x, md_guess);
        let r = x - point;
        (r - r.dot(&tangent) * tangent, tangent)
    }

    /// The whole frame at the foot point of `x` (see [`HolePath::foot`]).
    pub fn project(&self, x: &Vector3<f64>, md_guess: f64) -> HoleFrame {
        self.frame_at(self.foot(x, md_guess).0)
    }
}

impl Arc {
    /// The frame at distance `u` (m) along the arc from its upper station.
    #[inline(always)]
    fn frame(&self, u: f64) -> HoleFrame {
        if self.dogleg < STRAIGHT {
            let tangent = self.tangent;
            return HoleFrame {
                md: self.md + u,
                point: self.point + u * tangent,
                tangent,
                e1: self.e1,
                e2: (-tangent).cross(&self.e1),
                curvature: Vector3::zeros(),
            };
        }
        let radius = self.radius;
        let phi = u * self.curvature;
        let (s, c) = phi.sin_cos();
        let tangent = c * self.tangent + s * self.normal;
        let e1 = rotate(&self.e1, &self.binormal, phi);
        HoleFrame {
            md: self.md + u,
            point: self.point + radius * (s * self.tangent + (1.0 - c) * self.normal),
            tangent,
            e1,
            e2: (-tangent).cross(&e1),
            curvature: self.curvature * (c * self.normal - s * self.tangent),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn st(md: f64, inc_deg: f64, azi_deg: f64) -> SurveyStation {
        SurveyStation { md, inclination: inc_deg.to_radians(), azimuth: azi_deg.to_radians() }
    }

    /// A vertical survey is the −Z axis with (e1, e2) = (X, Y) everywhere.
    #[test]
    fn vertical_path_is_the_z_axis() {
        let p = HolePath::new(&[st(0.0, 0.0, 0.0), st(1000.0, 0.0, 0.0)]).unwrap();
        let f = p.frame_at(400.0);
        assert!((f.point - Vector3::new(0.0, 0.0, -400.0)).norm() < 1e-12);
        assert!((f.e1 - Vector3::x()).norm() < 1e-15 && (f.e2 - Vector3::y()).norm() < 1e-15);
        assert!((f.tangent + Vector3::z()).norm() < 1e-15);
    }

    /// A quarter circle of radius R (0° → 90° over πR/2 m, azimuth 90° east):
    /// the end lies R down and R east, curvature 1/R towards the centre, the
    /// transported frame stays orthonormal with e1 × e2 = −t, and the
    /// projection of a point offset in the normal plane returns its foot.
    #[test]
    fn quarter_circle_build() {
        let r = 500.0;
        let l = 0.5 * PI * r;
        let p = HolePath::new(&[st(0.0, 0.0, 90.0), st(l, 90.0, 90.0)]).unwrap();
        let e = p.frame_at(l);
        assert!((e.point - Vector3::new(r, 0.0, -r)).norm() < 1e-9, "{:?}", e.point);
        let m = p.frame_at(0.5 * l);
        let centre = Vector3::new(r, 0.0, 0.0);
        assert!((m.point - centre).norm() - r < 1e-9);
        assert!((m.curvature - (centre - m.point) / (r * r)).norm() < 1e-12);
        assert!((m.e1.cross(&m.e2) + m.tangent).norm() < 1e-12 && m.e1.dot(&m.tangent).abs() < 1e-12);
        // The bend is in the X–Z plane: Y is its binormal, so e2 = Y stays fixed.
        assert!((m.e2 - Vector3::y()).norm() < 1e-12);
        let x = m.point + 0.03 * m.e1 - 0.02 * m.e2;
        let f = p.project(&x, 0.5 * l + 3.0);
        assert!((f.md - 0.5 * l).abs() < 1e-8, "{}", f.md - 0.5 * l);
        assert!((f.offset(&x) - (0.03 * m.e1 - 0.02 * m.e2)).norm() < 1e-10);
    }

    /// The one-step foot (near its guess) and the exact iteration (far from
    /// it) find the foot of a point offset in the normal plane, on an arc of
    /// the J well's curvature and on one 20× sharper: MD to 10⁻⁸ m, point to
    /// 10⁻⁸ m (the one-step Taylor error κ²δ³/6 is 5·10⁻¹⁰ m at 18°/30 m and
    /// δ = 3 cm), tangent to 10⁻¹⁰.
    #[test]
    fn foot_near_and_far_agree() {
        for dls in [0.9, 18.0] {
            let l = 30.0 * 30.0 / dls; // 30° of build
            let p = HolePath::new(&[
                st(0.0, 0.0, 0.0),
                st(100.0, 0.0, 0.0),
                st(100.0 + l, 30.0, 0.0),
                st(2000.0, 30.0, 0.0),
            ])
            .unwrap();
            for md in [50.0, 100.0 + 0.37 * l, 100.0 + l - 0.01, 900.0] {
                let f = p.frame_at(md);
                let x = f.point + 0.04 * f.e1 - 0.03 * f.e2;
                for guess in [md + 0.004, md - 0.03, md + 3.0] {
                    let (m, point, tangent) = p.foot(&x, guess);
                    assert!((m - md).abs() < 1e-8, "dls {dls} md {md} guess {guess}: {m}");
                    let (ep, et) = ((point - f.point).norm(), (tangent - f.tangent).norm());
                    assert!(ep < 1e-8 && et < 1e-10, "dls {dls} md {md} guess {guess}: {ep:e} {et:e}");
                }
            }
        }
    }

    /// Bad stations are named.
    #[test]
    fn bad_survey_is_named() {
        let e = HolePath::new(&[st(0.0, 0.0, 0.0), st(0.0, 10.0, 0.0)]).unwrap_err().to_string();
        assert!(e.contains("survey[1].md"), "{e}");
        let e = HolePath::new(&[st(0.0, 0.0, 0.0), st(10.0, 190.0, 0.0)]).unwrap_err().to_string();
        assert!(e.contains("survey[1].inclination"), "{e}");
    }
}
