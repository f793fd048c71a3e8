//! Rays and robust ray origins.

use glam::Vec3;

/// A ray `o + t d` with `t` in `(0, t_max)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Origin.
    pub o: Vec3,
    /// Direction (not necessarily unit length, but integrators keep it unit length).
    pub d: Vec3,
    /// Largest parameter that counts as a hit.
    pub t_max: f32,
}

impl Ray {
    /// A ray of unbounded extent.
    #[inline]
    pub fn new(o: Vec3, d: Vec3) -> Self {
        Self {
            o,
            d,
            t_max: f32::INFINITY,
        }
    }

    /// A ray limited to `t < t_max`.
    #[inline]
    pub fn with_t_max(o: Vec3, d: Vec3, t_max: f32) -> Self {
        Self { o, d, t_max }
    }

    /// Point at parameter `t`.
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + self.d * t
    }
}

/// Offset a surface point along its geometric normal, to the side of `w`, so that a ray
/// leaving it does not re-hit the same surface. The offset scales with the magnitude of the
/// coordinates, since f32 rounding error of a hit point grows with it (pbrt-v4 §6.8.6).
#[inline]
pub fn offset_ray_origin(p: Vec3, ng: Vec3, w: Vec3) -> Vec3 {
    let scale = 1e-5 * (1.0 + p.abs().max_element());
    let offset = ng * scale;
    if w.dot(ng) < 0.0 {
        p - offset
    } else {
        p + offset
    }
}

/// A ray from `p` (with geometric normal `ng`) in direction `d`.
#[inline]
pub fn spawn_ray(p: Vec3, ng: Vec3, d: Vec3) -> Ray {
    Ray::new(offset_ray_origin(p, ng, d), d)
}

/// A shadow ray from `p` (normal `ng`) towards `target`, stopping just short of it.
/// Returns the ray with unit direction and `t_max` set to the (shortened) distance.
#[inline]
pub fn spawn_ray_to(p: Vec3, ng: Vec3, target: Vec3) -> Ray {
    let o = offset_ray_origin(p, ng, target - p);
    let delta = target - o;
    let dist = delta.length();
    let d = delta / dist;
    Ray::with_t_max(o, d, dist * (1.0 - 1e-4))
}
