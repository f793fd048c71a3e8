//! Keyframe tracks: every edit parameter is a constant or keys over time (seconds), with
//! linear or smooth interpolation. Smooth is a cubic Hermite spline through every key: at
//! interior keys the tangent is the slope between the neighbouring keys (Catmull-Rom, for
//! uneven spacing), at the first and last keys it is zero, so motion eases in and out (two
//! keys give smoothstep). It is C1 everywhere.

use pathspace_math::Vec3;
use std::ops::{Add, Mul, Sub};

/// How values between keys are found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interp {
    /// Straight lines between keys.
    Linear,
    /// Catmull-Rom cubic through the keys.
    Smooth,
}

/// A value that may vary over time.
#[derive(Clone, Debug, PartialEq)]
pub enum Track<T> {
    /// The same at every time.
    Constant(T),
    /// Keys (time, value) sorted by time, at least one.
    Keys {
        /// The keys.
        keys: Vec<(f32, T)>,
        /// Interpolation.
        interp: Interp,
    },
}

/// What a track can hold.
pub trait Animatable:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<f32, Output = Self>
{
}
impl Animatable for f32 {}
impl Animatable for Vec3 {}

impl<T: Animatable> Track<T> {
    /// The value at time `t` (held constant before the first and after the last key; a NaN
    /// time gives the first key's value).
    pub fn at(&self, t: f32) -> T {
        let (keys, interp) = match self {
            Track::Constant(v) => return *v,
            Track::Keys { keys, interp } => (keys, *interp),
        };
        let n = keys.len();
        if t.is_nan() || t <= keys[0].0 || n == 1 {
            return keys[0].1;
        }
        if t >= keys[n - 1].0 {
            return keys[n - 1].1;
        }
        let i = keys.partition_point(|k| k.0 <= t) - 1;
        let ((t0, p0), (t1, p1)) = (keys[i], keys[i + 1]);
        let dt = t1 - t0;
        let u = (t - t0) / dt;
        match interp {
            Interp::Linear => p0 + (p1 - p0) * u,
            Interp::Smooth => {
                let slope = |j: usize| -> T {
                    if j == 0 || j == n - 1 {
                        return keys[j].1 * 0.0;
                    }
                    (keys[j + 1].1 - keys[j - 1].1) * (1.0 / (keys[j + 1].0 - keys[j - 1].0))
                };
                let (m0, m1) = (slope(i), slope(i + 1));
                let (u2, u3) = (u * u, u * u * u);
                p0 * (2.0 * u3 - 3.0 * u2 + 1.0)
                    + m0 * ((u3 - 2.0 * u2 + u) * dt)
                    + p1 * (-2.0 * u3 + 3.0 * u2)
                    + m1 * ((u3 - u2) * dt)
            }
        }
    }

    /// True when the value changes over time.
    pub fn is_animated(&self) -> bool {
        matches!(self, Track::Keys { keys, .. } if keys.len() > 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keys(interp: Interp) -> Track<f32> {
        Track::Keys {
            keys: vec![(0.0, 0.0), (1.0, 10.0), (3.0, 4.0)],
            interp,
        }
    }

    #[test]
    fn tracks_pass_through_their_keys_and_hold_outside() {
        for interp in [Interp::Linear, Interp::Smooth] {
            let t = keys(interp);
            for (time, v) in [(0.0, 0.0), (1.0, 10.0), (3.0, 4.0), (-1.0, 0.0), (9.0, 4.0)] {
                assert!((t.at(time) - v).abs() < 1e-5, "{interp:?} at {time}");
            }
        }
        assert_eq!(keys(Interp::Linear).at(2.0), 7.0);
        assert_eq!(Track::Constant(Vec3::X).at(5.0), Vec3::X);
    }

    #[test]
    fn non_finite_times_do_not_panic() {
        for interp in [Interp::Linear, Interp::Smooth] {
            let t = keys(interp);
            assert_eq!(t.at(f32::NAN), 0.0);
            assert_eq!(t.at(f32::NEG_INFINITY), 0.0);
            assert_eq!(t.at(f32::INFINITY), 4.0);
        }
    }

    #[test]
    fn smooth_tracks_are_continuous_in_slope() {
        let t = keys(Interp::Smooth);
        let d = |x: f32| (t.at(x + 1e-3) - t.at(x - 1e-3)) / 2e-3;
        let (left, right) = (
            (t.at(1.0) - t.at(1.0 - 1e-3)) / 1e-3,
            (t.at(1.0 + 1e-3) - t.at(1.0)) / 1e-3,
        );
        assert!(
            (left - right).abs() < 0.05 * left.abs().max(1.0),
            "{left} {right}"
        );
        // The Catmull-Rom slope at the middle key: (4 - 0) / (3 - 0).
        assert!((d(1.0) - 4.0 / 3.0).abs() < 0.05, "{}", d(1.0));
    }
}
