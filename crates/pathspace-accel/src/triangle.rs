//! Ray–triangle intersection (Möller & Trumbore 1997) on precomputed edges.

use pathspace_math::{Ray, Vec3};

/// A triangle stored as a corner and two edges, ready for intersection.
#[derive(Clone, Copy, Debug)]
pub struct TriAccel {
    pub v0: Vec3,
    pub e1: Vec3,
    pub e2: Vec3,
    /// Index of the triangle in its mesh.
    pub prim: u32,
    /// Group (shape) the triangle belongs to, for the merged static level.
    pub group: u32,
}

impl TriAccel {
    /// Corners → accelerated triangle.
    pub fn new(p: [Vec3; 3], prim: u32, group: u32) -> Self {
        Self {
            v0: p[0],
            e1: p[1] - p[0],
            e2: p[2] - p[0],
            prim,
            group,
        }
    }

    /// Hit distance and barycentrics (b1, b2) when the ray meets the triangle in (0, t_max).
    #[inline(always)]
    pub fn intersect(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<(f32, f32, f32)> {
        let pvec = d.cross(self.e2);
        let det = self.e1.dot(pvec);
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let inv_det = 1.0 / det;
        let tvec = o - self.v0;
        let u = tvec.dot(pvec) * inv_det;
        if !(0.0..=1.0).contains(&u) {
            return None;
        }
        let qvec = tvec.cross(self.e1);
        let v = d.dot(qvec) * inv_det;
        if v < 0.0 || u + v > 1.0 {
            return None;
        }
        let t = self.e2.dot(qvec) * inv_det;
        (t > 0.0 && t < t_max).then_some((t, u, v))
    }

    /// Intersection against a ray.
    #[inline(always)]
    pub fn intersect_ray(&self, ray: &Ray) -> Option<(f32, f32, f32)> {
        self.intersect(ray.o, ray.d, ray.t_max)
    }
}
