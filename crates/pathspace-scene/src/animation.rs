//! Keyframed node animation after glTF 2.0 (§3.11): samplers that interpolate translations,
//! rotations and scales over time with STEP, LINEAR (spherical for rotations) or CUBICSPLINE
//! (Hermite) interpolation, and the local transform of a node at a time.

use pathspace_math::glam::{Quat, Vec4};
use pathspace_math::{Mat4, Vec3};

/// How a sampler interpolates between keyframes (glTF `animation.sampler.interpolation`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// The value of the last keyframe at or before the time.
    Step,
    /// Linear, and spherical linear for rotations.
    Linear,
    /// Cubic Hermite spline with per-keyframe in- and out-tangents.
    CubicSpline,
}

/// Keyframes of one animated value (4 components; translations and scales leave `w` at 0).
#[derive(Clone, Debug, PartialEq)]
pub struct Sampler {
    /// Interpolation between keyframes.
    pub interpolation: Interpolation,
    /// Keyframe times in seconds, strictly increasing.
    pub times: Vec<f32>,
    /// Values, one per keyframe; for `CubicSpline` three per keyframe (in-tangent, value,
    /// out-tangent), as glTF stores them.
    pub values: Vec<Vec4>,
}

impl Sampler {
    /// The value at time `t`, clamped to the first and last keyframes; `rotation` selects
    /// quaternion interpolation.
    pub fn at(&self, t: f32, rotation: bool) -> Vec4 {
        let cubic = self.interpolation == Interpolation::CubicSpline;
        let value = |k: usize| {
            if cubic {
                self.values[3 * k + 1]
            } else {
                self.values[k]
            }
        };
        let n = self.times.len();
        if n == 1 || t <= self.times[0] {
            return value(0);
        }
        if t >= self.times[n - 1] {
            return value(n - 1);
        }
        // The keyframe interval [t_k, t_{k+1}) holding t.
        let k = self.times.partition_point(|&x| x <= t) - 1;
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let dt = t1 - t0;
        let s = (t - t0) / dt;
        match self.interpolation {
            Interpolation::Step => value(k),
            Interpolation::Linear if rotation => {
                let q0 = Quat::from_vec4(value(k));
                let q1 = Quat::from_vec4(value(k + 1));
                Vec4::from(q0.slerp(q1, s))
            }
            Interpolation::Linear => value(k).lerp(value(k + 1), s),
            Interpolation::CubicSpline => {
                // glTF 2.0 Appendix C: p(s) = (2s³−3s²+1)v_k + (s³−2s²+s)·Δt·b_k
                //                           + (−2s³+3s²)v_{k+1} + (s³−s²)·Δt·a_{k+1}.
                let (s2, s3) = (s * s, s * s * s);
                let out_tangent = self.values[3 * k + 2];
                let in_tangent = self.values[3 * (k + 1)];
                value(k) * (2.0 * s3 - 3.0 * s2 + 1.0)
                    + out_tangent * (dt * (s3 - 2.0 * s2 + s))
                    + value(k + 1) * (-2.0 * s3 + 3.0 * s2)
                    + in_tangent * (dt * (s3 - s2))
            }
        }
    }

    /// Time of the last keyframe.
    pub fn end(&self) -> f32 {
        self.times.last().copied().unwrap_or(0.0)
    }
}

/// A node's local transform as translation, rotation and scale (glTF's TRS).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trs {
    /// Translation.
    pub translation: Vec3,
    /// Rotation quaternion (x, y, z, w).
    pub rotation: Quat,
    /// Scale.
    pub scale: Vec3,
}

impl Trs {
    /// The matrix T · R · S; a quaternion off unit length by more than rounding is normalised
    /// (one that is unit already is used as is, so that baked and animated values agree).
    pub fn matrix(&self) -> Mat4 {
        let q = self.rotation;
        let q = if (q.length_squared() - 1.0).abs() > 1e-6 {
            q.normalize()
        } else {
            q
        };
        Mat4::from_scale_rotation_translation(self.scale, q, self.translation)
    }
}

/// Which part of a node's transform a channel animates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Property {
    /// Translation.
    Translation,
    /// Rotation.
    Rotation,
    /// Scale.
    Scale,
}

/// One animated property of one node.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// Index of the node.
    pub node: usize,
    /// The property.
    pub property: Property,
    /// Its keyframes.
    pub sampler: Sampler,
}

/// Apply every channel that targets `node` to its rest pose at time `t` (later channels win,
/// as when several animations of a file play together).
pub fn animate(rest: Trs, node: usize, channels: &[Channel], t: f32) -> Trs {
    let mut trs = rest;
    for c in channels.iter().filter(|c| c.node == node) {
        let v = c.sampler.at(t, c.property == Property::Rotation);
        match c.property {
            Property::Translation => trs.translation = v.truncate(),
            Property::Rotation => trs.rotation = Quat::from_vec4(v),
            Property::Scale => trs.scale = v.truncate(),
        }
    }
    trs
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sampler(interpolation: Interpolation, times: &[f32], values: &[[f32; 4]]) -> Sampler {
        Sampler {
            interpolation,
            times: times.to_vec(),
            values: values.iter().map(|v| Vec4::from_array(*v)).collect(),
        }
    }

    #[test]
    fn linear_step_and_clamping() {
        let s = sampler(
            Interpolation::Linear,
            &[1.0, 3.0],
            &[[0.0, 0.0, 0.0, 0.0], [4.0, 2.0, 0.0, 0.0]],
        );
        assert_eq!(s.at(2.0, false), Vec4::new(2.0, 1.0, 0.0, 0.0));
        assert_eq!(s.at(0.0, false), Vec4::ZERO);
        assert_eq!(s.at(9.0, false), Vec4::new(4.0, 2.0, 0.0, 0.0));
        let step = Sampler {
            interpolation: Interpolation::Step,
            ..s
        };
        assert_eq!(step.at(2.9, false), Vec4::ZERO);
        assert_eq!(step.at(3.0, false), Vec4::new(4.0, 2.0, 0.0, 0.0));
    }

    #[test]
    fn linear_rotation_is_spherical() {
        let q1 = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
        let s = sampler(
            Interpolation::Linear,
            &[0.0, 1.0],
            &[Quat::IDENTITY.to_array(), q1.to_array()],
        );
        let q = Quat::from_vec4(s.at(0.5, true));
        let expected = Quat::from_rotation_y(std::f32::consts::FRAC_PI_4);
        assert!(q.angle_between(expected) < 1e-5, "{q:?}");
        // A component-wise lerp would leave unit length.
        assert!((q.length() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn cubic_spline_is_hermite() {
        // Value 0 → 1 over 2 s with out-tangent 1 and in-tangent 0 (per second).
        let s = sampler(
            Interpolation::CubicSpline,
            &[0.0, 2.0],
            &[
                [9.0, 0.0, 0.0, 0.0],
                [0.0, 0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0, 0.0],
                [0.0, 0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0, 0.0],
                [9.0, 0.0, 0.0, 0.0],
            ],
        );
        // s = 0.5: h01 = 0.5, Δt·h10 = 2·0.125.
        assert!((s.at(1.0, false).x - 0.75).abs() < 1e-6);
        assert_eq!(s.at(2.0, false).x, 1.0);
        assert_eq!(s.at(-1.0, false).x, 0.0);
    }

    #[test]
    fn channels_replace_rest_components() {
        let rest = Trs {
            translation: Vec3::new(1.0, 2.0, 3.0),
            rotation: Quat::IDENTITY,
            scale: Vec3::ONE,
        };
        let c = Channel {
            node: 4,
            property: Property::Translation,
            sampler: sampler(Interpolation::Step, &[0.0], &[[5.0, 0.0, 0.0, 0.0]]),
        };
        assert_eq!(
            animate(rest, 4, std::slice::from_ref(&c), 0.0).translation,
            Vec3::X * 5.0
        );
        assert_eq!(animate(rest, 3, &[c], 0.0), rest);
    }
}
