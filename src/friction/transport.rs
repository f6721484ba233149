//! Contact frames and the minimal rotation between unit vectors (parallel transport of
//! sample normals onto the contact normal, and of carried impulses onto new frames).

use crate::math::{perpendicular, skew, Mat3, Vec3};

/// The rotation taking unit `a` onto unit `b` about `a x b` (Rodrigues:
/// `I + [c]x + [c]x^2 / (1 + a.b)`, c = a x b). For `a.b` near -1 (opposite vectors) the
/// rotation is by pi about an axis perpendicular to `a`.
pub fn minimal_rotation(a: &Vec3, b: &Vec3) -> Mat3 {
    let d = a.dot(b);
    if d > -1.0 + 1e-9 {
        let k = skew(&a.cross(b));
        Mat3::identity() + k + k * k / (1.0 + d)
    } else {
        let axis = perpendicular(a);
        // rotation by pi about a unit axis u: 2 u u^T - I
        2.0 * axis * axis.transpose() - Mat3::identity()
    }
}

/// The contact frame of unit normal `n`: rows (n, t1, t2), right-handed, so
/// `frame * v` gives (normal, tangent 1, tangent 2) components of a world vector.
pub fn contact_frame(n: &Vec3) -> Mat3 {
    let t1 = perpendicular(n);
    let t2 = n.cross(&t1);
    Mat3::from_rows(&[n.transpose(), t1.transpose(), t2.transpose()])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimal_rotation_maps_a_to_b_and_is_a_rotation() {
        let cases = [
            (Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.3, 0.9, -0.1).normalize()),
            (Vec3::new(1.0, 0.0, 0.0), Vec3::new(-1.0, 0.0, 0.0)),
            (Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.0, 0.0, 1.0)),
            (Vec3::new(0.6, 0.8, 0.0), Vec3::new(-0.6, -0.8, 1e-12).normalize()),
        ];
        for (a, b) in cases {
            let q = minimal_rotation(&a, &b);
            assert!((q * a - b).norm() < 1e-9, "{a} -> {b}: {}", q * a);
            assert!((q.transpose() * q - Mat3::identity()).norm() < 1e-9);
            assert!((q.determinant() - 1.0).abs() < 1e-9);
            // minimal: vectors perpendicular to both stay put
            let c = a.cross(&b);
            if c.norm() > 1e-6 {
                let c = c.normalize();
                assert!((q * c - c).norm() < 1e-9);
            }
        }
    }

    #[test]
    fn contact_frame_is_orthonormal_with_n_first() {
        for n in [Vec3::y(), Vec3::new(0.2, -0.5, 0.84).normalize(), -Vec3::z()] {
            let f = contact_frame(&n);
            assert!((f * f.transpose() - Mat3::identity()).norm() < 1e-12);
            assert!((f.row(0).transpose() - n).norm() < 1e-15);
            assert!((f.determinant() - 1.0).abs() < 1e-12);
        }
    }
}
