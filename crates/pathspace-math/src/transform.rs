//! Affine transforms with cached inverses, and Mitsuba's `to_world` building blocks.

use glam::{Mat3, Mat4, Vec3, Vec4};

/// An affine transform and its inverse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Object → world.
    pub m: Mat4,
    /// World → object.
    pub inv: Mat4,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    /// The identity.
    pub const IDENTITY: Transform = Transform {
        m: Mat4::IDENTITY,
        inv: Mat4::IDENTITY,
    };

    /// Transform from a matrix; `None` when it is singular or not finite.
    pub fn from_matrix(m: Mat4) -> Option<Self> {
        let det = m.determinant();
        if !det.is_finite() || det.abs() < 1e-30 {
            return None;
        }
        Some(Self {
            m,
            inv: m.inverse(),
        })
    }

    /// Translation by `t`.
    pub fn translate(t: Vec3) -> Self {
        Self {
            m: Mat4::from_translation(t),
            inv: Mat4::from_translation(-t),
        }
    }

    /// Scale by `s` per axis (`None` if any factor is zero).
    pub fn scale(s: Vec3) -> Option<Self> {
        Self::from_matrix(Mat4::from_scale(s))
    }

    /// Rotation by `angle_deg` degrees about `axis`.
    pub fn rotate(axis: Vec3, angle_deg: f32) -> Option<Self> {
        let a = axis.try_normalize()?;
        // Quarter turns get exact sines and cosines: cos(90°) rounded to -4.4e-8 left gaps
        // between walls rotated into place (rays through the Cornell box's corners escaped).
        let quarters = angle_deg / 90.0;
        let (sin, cos) = if quarters == quarters.round() && quarters.abs() < 1e6 {
            [(0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0)]
                [(quarters as i64).rem_euclid(4) as usize]
        } else {
            angle_deg.to_radians().sin_cos()
        };
        // Rodrigues' formula: R = cos I + sin [a]x + (1 − cos) a aᵀ.
        let omc = 1.0 - cos;
        let (x, y, z) = (a.x, a.y, a.z);
        let m = Mat4::from_cols(
            Vec4::new(
                x * x * omc + cos,
                x * y * omc + z * sin,
                x * z * omc - y * sin,
                0.0,
            ),
            Vec4::new(
                x * y * omc - z * sin,
                y * y * omc + cos,
                y * z * omc + x * sin,
                0.0,
            ),
            Vec4::new(
                x * z * omc + y * sin,
                y * z * omc - x * sin,
                z * z * omc + cos,
                0.0,
            ),
            Vec4::W,
        );
        Some(Self {
            m,
            inv: m.transpose(),
        })
    }

    /// Mitsuba's `lookat`: camera space +z looks at `target`, +y is `up`, +x is left.
    pub fn look_at(origin: Vec3, target: Vec3, up: Vec3) -> Option<Self> {
        let dir = (target - origin).try_normalize()?;
        let left = up.cross(dir).try_normalize()?;
        let new_up = dir.cross(left);
        let m = Mat4::from_cols(
            left.extend(0.0),
            new_up.extend(0.0),
            dir.extend(0.0),
            origin.extend(1.0),
        );
        Self::from_matrix(m)
    }

    /// `self` applied after `first` (matrix product `self · first`).
    pub fn compose(&self, first: &Transform) -> Transform {
        Transform {
            m: self.m * first.m,
            inv: first.inv * self.inv,
        }
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Transform {
        Transform {
            m: self.inv,
            inv: self.m,
        }
    }

    /// True when this is (numerically exactly) the identity.
    pub fn is_identity(&self) -> bool {
        self.m == Mat4::IDENTITY
    }

    /// Apply to a point.
    #[inline]
    pub fn point(&self, p: Vec3) -> Vec3 {
        self.m.transform_point3(p)
    }

    /// Apply to a direction.
    #[inline]
    pub fn vector(&self, v: Vec3) -> Vec3 {
        self.m.transform_vector3(v)
    }

    /// Apply to a normal (inverse transpose), not normalised.
    #[inline]
    pub fn normal(&self, n: Vec3) -> Vec3 {
        Mat3::from_mat4(self.inv).transpose() * n
    }

    /// True when the transform flips orientation (negative determinant).
    pub fn swaps_handedness(&self) -> bool {
        Mat3::from_mat4(self.m).determinant() < 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn look_at_maps_forward_to_target() {
        let t = Transform::look_at(Vec3::new(1.0, 2.0, 3.0), Vec3::new(1.0, 2.0, 10.0), Vec3::Y)
            .unwrap();
        assert!((t.vector(Vec3::Z) - Vec3::Z).length() < 1e-6);
        // +x is left: looking down +z with +y up, left is +x in a right-handed frame.
        assert!((t.vector(Vec3::X) - Vec3::X).length() < 1e-6);
        assert!((t.point(Vec3::ZERO) - Vec3::new(1.0, 2.0, 3.0)).length() < 1e-6);
    }

    #[test]
    fn compose_and_inverse_agree() {
        let a = Transform::rotate(Vec3::new(1.0, 1.0, 0.0), 30.0).unwrap();
        let b = Transform::translate(Vec3::new(1.0, -2.0, 0.5))
            .compose(&Transform::scale(Vec3::splat(2.0)).unwrap());
        let c = b.compose(&a);
        let p = Vec3::new(0.3, 0.4, -0.2);
        assert!((c.point(p) - b.point(a.point(p))).length() < 1e-5);
        assert!((c.inverse().point(c.point(p)) - p).length() < 1e-5);
        let n = Vec3::new(0.0, 0.0, 1.0);
        let tangent = Vec3::new(1.0, 0.0, 0.0);
        assert!(c.normal(n).dot(c.vector(tangent)).abs() < 1e-5);
    }

    #[test]
    fn rotations_agree_with_glam_and_quarter_turns_are_exact() {
        for (axis, angle) in [(Vec3::new(1.0, 2.0, -0.5), 37.0), (Vec3::Y, -123.0)] {
            let ours = Transform::rotate(axis, angle).unwrap().m;
            let glam = Mat4::from_axis_angle(axis.normalize(), angle.to_radians());
            assert!(ours.abs_diff_eq(glam, 1e-6), "{ours} vs {glam}");
        }
        let r = Transform::rotate(Vec3::X, 90.0).unwrap();
        assert_eq!(r.point(Vec3::new(1.0, 1.0, 0.0)), Vec3::new(1.0, 0.0, 1.0));
        let r = Transform::rotate(Vec3::Y, -270.0).unwrap();
        assert_eq!(r.vector(Vec3::Z), Vec3::X);
    }
}
