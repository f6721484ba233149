//! Small fixed-size linear algebra over nalgebra, in f64 (all internal state is f64).

pub use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// A point or vector in world space (m, m/s, N, ... as the context says).
pub type Vec3 = Vector3<f64>;
/// A 3x3 matrix (deformation gradients, stresses, 3x3 Hessian blocks).
pub type Mat3 = Matrix3<f64>;
/// A 9-vector: a 3x3 matrix flattened column by column (vec(F)).
pub type Vec9 = SVector<f64, 9>;
/// A 9x9 matrix acting on vec(F) (e.g. dP/dF).
pub type Mat9 = SMatrix<f64, 9, 9>;
/// A 12-vector: the four vertices of a tetrahedron, x0 y0 z0 x1 ...
pub type Vec12 = SVector<f64, 12>;
/// A 12x12 matrix over the vertices of a tetrahedron (element Hessians).
pub type Mat12 = SMatrix<f64, 12, 12>;

/// Flattens a 3x3 matrix column by column: vec(A)[3 j + i] = A[(i, j)].
#[inline]
pub fn vec9(a: &Mat3) -> Vec9 {
    Vec9::from_column_slice(a.as_slice())
}

/// The inverse of [`vec9`].
#[inline]
pub fn unvec9(v: &Vec9) -> Mat3 {
    Mat3::from_column_slice(v.as_slice())
}

/// The cross-product matrix: `skew(a) * b == a.cross(&b)`.
#[inline]
pub fn skew(a: &Vec3) -> Mat3 {
    Mat3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// Axis-aligned bounding box of a set of points; `None` when the set is empty.
pub fn bounding_box<'a>(points: impl IntoIterator<Item = &'a Vec3>) -> Option<(Vec3, Vec3)> {
    let mut it = points.into_iter();
    let first = *it.next()?;
    Some(it.fold((first, first), |(lo, hi), p| (lo.inf(p), hi.sup(p))))
}

/// A unit vector perpendicular to the unit vector `n`: `n` crossed with the coordinate
/// axis least aligned with it (well conditioned).
pub fn perpendicular(n: &Vec3) -> Vec3 {
    let e = if n.x.abs() <= n.y.abs() && n.x.abs() <= n.z.abs() {
        Vec3::x()
    } else if n.y.abs() <= n.z.abs() {
        Vec3::y()
    } else {
        Vec3::z()
    };
    n.cross(&e).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vec9_is_column_major_and_invertible() {
        let a = Mat3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0);
        let v = vec9(&a);
        assert_eq!(v[1], 4.0); // (1, 0)
        assert_eq!(v[3], 2.0); // (0, 1)
        assert_eq!(unvec9(&v), a);
    }

    #[test]
    fn skew_matches_cross() {
        let a = Vec3::new(0.3, -1.2, 2.0);
        let b = Vec3::new(-0.7, 0.4, 1.1);
        assert!((skew(&a) * b - a.cross(&b)).norm() < 1e-15);
    }
}
