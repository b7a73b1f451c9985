//! The SO(3) logarithm.

use nalgebra::{Matrix3, Vector3};

/// Rotation vector of R (axis·angle, angle in [0, π]): the inverse of Rodrigues' formula,
/// accurate for every angle, including near π where the skew part of R vanishes and the
/// axis is read from the symmetric part instead.
pub fn so3_log(r: &Matrix3<f64>) -> Vector3<f64> {
    let cos = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    // w = 2 sin θ · axis
    let w = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    let sin = 0.5 * w.norm();
    let theta = sin.atan2(cos);
    if cos > -0.9 {
        // θ/(2 sin θ), by its series for small θ
        let f = if theta < 1e-4 {
            0.5 * (1.0 + theta * theta / 6.0)
        } else {
            0.5 * theta / sin
        };
        w * f
    } else {
        // (R + Rᵀ)/2 − cos θ·I = (1 − cos θ)·a aᵀ: take its largest column.
        let m = (r + r.transpose()) * 0.5 - Matrix3::identity() * cos;
        let k = (0..3)
            .max_by(|&i, &j| m[(i, i)].total_cmp(&m[(j, j)]))
            .unwrap_or(0);
        let mut a = m.column(k).into_owned();
        let an = a.norm();
        if an == 0.0 {
            return Vector3::zeros();
        }
        a /= an;
        if a.dot(&w) < 0.0 {
            a = -a;
        }
        a * theta
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};

    /// exp(log R) = R and |log R| = θ over [0, π], both sides of the branch at cos θ = −0.9.
    #[test]
    fn inverts_rodrigues() {
        let pi = std::f64::consts::PI;
        for axis in [
            Vector3::new(0.3, -0.5, 0.8),
            Vector3::new(1.0, 2.0, -0.5),
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(1.0, 1.0, 1.0),
        ] {
            let a = Unit::new_normalize(axis);
            for theta in [
                0.0,
                1e-12,
                1e-9,
                1e-4,
                1e-3,
                0.5,
                0.7,
                2.0,
                2.69,
                2.7,
                3.0,
                3.1,
                pi - 1e-7,
                pi - 1e-9,
                pi,
            ] {
                let r = Rotation3::from_axis_angle(&a, theta);
                let w = so3_log(r.matrix());
                assert!((w.norm() - theta).abs() < 1e-9, "{theta}");
                if theta > 0.0 && theta < pi - 1e-6 {
                    assert!((w - a.into_inner() * theta).norm() < 1e-8, "{theta}");
                }
                let back = Rotation3::new(w);
                assert!((back.matrix() - r.matrix()).abs().max() < 1e-8, "{theta}");
            }
        }
    }
}
