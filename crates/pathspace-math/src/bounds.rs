//! Axis-aligned bounding boxes.

use crate::ray::Ray;
use glam::Vec3;

/// An axis-aligned box; empty when `min > max` on any axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds3 {
    /// Lower corner.
    pub min: Vec3,
    /// Upper corner.
    pub max: Vec3,
}

impl Default for Bounds3 {
    fn default() -> Self {
        Self::EMPTY
    }
}

impl Bounds3 {
    /// The empty box (identity of `union`).
    pub const EMPTY: Bounds3 = Bounds3 {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    /// Box spanning two corners.
    pub fn new(a: Vec3, b: Vec3) -> Self {
        Self {
            min: a.min(b),
            max: a.max(b),
        }
    }

    /// Box around a set of points.
    pub fn from_points(points: impl IntoIterator<Item = Vec3>) -> Self {
        points.into_iter().fold(Self::EMPTY, |b, p| b.expand(p))
    }

    /// True when the box holds no point.
    pub fn is_empty(&self) -> bool {
        self.min.cmpgt(self.max).any()
    }

    /// Smallest box holding `self` and `p`.
    #[inline]
    pub fn expand(self, p: Vec3) -> Self {
        Self {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    /// True when `p` lies in the box grown by `margin` on every side.
    #[inline]
    pub fn near(&self, p: Vec3, margin: f32) -> bool {
        let m = Vec3::splat(margin);
        p.cmpge(self.min - m).all() && p.cmple(self.max + m).all()
    }

    /// Smallest box holding both boxes.
    #[inline]
    pub fn union(self, o: Bounds3) -> Self {
        Self {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    /// Extent along each axis.
    #[inline]
    pub fn diagonal(&self) -> Vec3 {
        self.max - self.min
    }

    /// Centre point.
    #[inline]
    pub fn center(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }

    /// Surface area (0 for an empty box).
    pub fn surface_area(&self) -> f32 {
        if self.is_empty() {
            return 0.0;
        }
        let d = self.diagonal();
        2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
    }

    /// Index of the longest axis.
    pub fn max_axis(&self) -> usize {
        let d = self.diagonal();
        if d.x >= d.y && d.x >= d.z {
            0
        } else if d.y >= d.z {
            1
        } else {
            2
        }
    }

    /// Bounding sphere (centre, radius).
    pub fn bounding_sphere(&self) -> (Vec3, f32) {
        let c = self.center();
        (
            c,
            if self.is_empty() {
                0.0
            } else {
                (self.max - c).length()
            },
        )
    }

    /// Slab test against a ray with precomputed reciprocal direction; returns the entry
    /// distance when the ray overlaps the box within `(0, t_max)`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, inv_d: Vec3) -> Option<f32> {
        let t0 = (self.min - ray.o) * inv_d;
        let t1 = (self.max - ray.o) * inv_d;
        let tmin = t0.min(t1).max_element().max(0.0);
        let tmax = t0.max(t1).min_element().min(ray.t_max);
        (tmin <= tmax).then_some(tmin)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_hits_box_in_front_and_misses_box_behind() {
        let b = Bounds3::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        let r = Ray::new(Vec3::new(0.0, 0.0, -5.0), Vec3::Z);
        assert_eq!(b.intersect(&r, r.d.recip()), Some(4.0));
        let r = Ray::new(Vec3::new(0.0, 0.0, 5.0), Vec3::Z);
        assert_eq!(b.intersect(&r, r.d.recip()), None);
    }

    #[test]
    fn union_and_area() {
        let b =
            Bounds3::new(Vec3::ZERO, Vec3::ONE).union(Bounds3::new(Vec3::ONE, Vec3::splat(2.0)));
        assert_eq!(b.surface_area(), 24.0);
        assert!(Bounds3::EMPTY.is_empty());
        assert_eq!(Bounds3::EMPTY.surface_area(), 0.0);
    }
}
