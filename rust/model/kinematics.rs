//! Quaternion kinematics (Eqs. 1, 4m–4s).

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3, Vector4};

/// Direction-cosine matrix of Eq. 1 for the unit quaternion q/|q|:
/// maps body components to inertial ones, a_inertial = R a_body.
#[inline(always)]
pub fn rotation(q: &Vector4<f64>) -> Matrix3<f64> {
    let n2 = q.norm_squared();
    let s = 1.0 / n2; // normalises without a square root: every entry is quadratic in q
    let (q0, q1, q2, q3) = (q.x, q.y, q.z, q.w);
    Matrix3::new(
        s * (q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3),
        s * 2.0 * (q1 * q2 - q0 * q3),
        s * 2.0 * (q1 * q3 + q0 * q2),
        s * 2.0 * (q1 * q2 + q0 * q3),
        s * (q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3),
        s * 2.0 * (q2 * q3 - q0 * q1),
        s * 2.0 * (q1 * q3 - q0 * q2),
        s * 2.0 * (q2 * q3 + q0 * q1),
        s * (q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3),
    )
}

/// q̇ = ½ q ⊗ (0, Ω) (Eqs. 4m–4p) plus the drift correction λ(1 − |q|²) q,
/// which pulls |q| back to 1 with rate 2λ without touching the rotation
/// (it is parallel to q). `lambda` in 1/s.
#[inline(always)]
pub fn quaternion_rate(q: &Vector4<f64>, omega: &Vector3<f64>, lambda: f64) -> Vector4<f64> {
    let (q0, q1, q2, q3) = (q.x, q.y, q.z, q.w);
    let (wx, wy, wz) = (omega.x, omega.y, omega.z);
    let c = lambda * (1.0 - q.norm_squared());
    Vector4::new(
        0.5 * (-q1 * wx - q2 * wy - q3 * wz) + c * q0,
        0.5 * (q0 * wx - q3 * wy + q2 * wz) + c * q1,
        0.5 * (q3 * wx + q0 * wy - q1 * wz) + c * q2,
        0.5 * (-q2 * wx + q1 * wy + q0 * wz) + c * q3,
    )
}

/// The unit quaternion (q0, q1, q2, q3) of the rotation matrix `r` (the
/// inverse of [`rotation`]; q0 ≥ 0).
pub fn quaternion_of(r: &Matrix3<f64>) -> Vector4<f64> {
    let u = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    let q = if u.w < 0.0 { -*u.quaternion() } else { *u.quaternion() };
    Vector4::new(q.w, q.i, q.j, q.k)
}

/// The straight reference attitude of model.md §1: d3 points down-hole,
/// R = diag(1, −1, −1), q = (0, 1, 0, 0).
pub const Q_STRAIGHT: [f64; 4] = [0.0, 1.0, 0.0, 0.0];

#[cfg(test)]
mod tests {
    use super::*;

    /// model.md §1: q = (0, 1, 0, 0) gives R = diag(1, −1, −1) (d3 points down).
    #[test]
    fn reference_attitude_points_down() {
        let r = rotation(&Vector4::from(Q_STRAIGHT));
        assert_eq!(r, Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0)));
    }

    /// Eq. 1 is a rotation: RᵀR = I and det R = 1 for any (normalised) q.
    #[test]
    fn rotation_is_orthogonal() {
        let q = Vector4::new(0.3, -0.5, 0.7, 0.2);
        let r = rotation(&q);
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-14);
        assert!((r.determinant() - 1.0).abs() < 1e-14);
    }

    /// quaternion_of inverts Eq. 1.
    #[test]
    fn quaternion_of_inverts_rotation() {
        let q = Vector4::new(0.3, -0.5, 0.7, 0.2).normalize();
        assert!((quaternion_of(&rotation(&q)) - q).norm() < 1e-14);
        assert!((quaternion_of(&rotation(&Vector4::from(Q_STRAIGHT))) - Vector4::from(Q_STRAIGHT)).norm() < 1e-15);
    }

    /// Eqs. 4m–4p: rotating about body z at rate w for time t about the
    /// reference turns d1 by the angle w t (checked against the closed form).
    #[test]
    fn quaternion_rate_integrates_to_rotation() {
        let w = 2.0;
        let mut q = Vector4::from(Q_STRAIGHT);
        let dt = 1e-4;
        for _ in 0..10_000 {
            // RK2 midpoint is enough for a 1e-6 check at this step.
            let k1 = quaternion_rate(&q, &Vector3::new(0.0, 0.0, w), 0.0);
            let qm = q + 0.5 * dt * k1;
            q += dt * quaternion_rate(&qm, &Vector3::new(0.0, 0.0, w), 0.0);
        }
        let d1 = rotation(&q) * Vector3::x();
        // body z = −Z, so a positive spin about d3 turns d1 clockwise seen from above.
        let angle = w * 1.0;
        assert!((d1 - Vector3::new(angle.cos(), -angle.sin(), 0.0)).norm() < 1e-6);
    }
}
