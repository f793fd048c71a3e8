//! Ray–triangle intersection (Möller & Trumbore 1997) on precomputed edges.

use pathspace_math::glam::Vec4;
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

/// Up to four triangles in structure-of-arrays layout, intersected with one set of SIMD
/// operations (Möller–Trumbore on four lanes; Wald et al. 2008).
#[derive(Clone, Copy, Debug)]
pub struct TriPacket {
    v0: [Vec4; 3],
    e1: [Vec4; 3],
    e2: [Vec4; 3],
    /// Index of lane 0's triangle in the triangle array.
    pub first: u32,
    /// Lanes in use.
    valid: u32,
}

impl TriPacket {
    /// Pack `tris` (1 to 4 of them), the first of which has index `first`.
    pub fn new(tris: &[TriAccel], first: u32) -> Self {
        let mut p = TriPacket {
            v0: [Vec4::ZERO; 3],
            e1: [Vec4::ZERO; 3],
            e2: [Vec4::ZERO; 3],
            first,
            valid: 0,
        };
        for (lane, t) in tris.iter().take(4).enumerate() {
            for axis in 0..3 {
                p.v0[axis][lane] = t.v0[axis];
                p.e1[axis][lane] = t.e1[axis];
                p.e2[axis][lane] = t.e2[axis];
            }
            p.valid |= 1 << lane;
        }
        p
    }

    /// Nearest hit in (0, t_max): (lane, t, b1, b2).
    #[inline(always)]
    pub fn intersect(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<(usize, f32, f32, f32)> {
        let (dx, dy, dz) = (Vec4::splat(d.x), Vec4::splat(d.y), Vec4::splat(d.z));
        let [e1x, e1y, e1z] = self.e1;
        let [e2x, e2y, e2z] = self.e2;
        let px = dy * e2z - dz * e2y;
        let py = dz * e2x - dx * e2z;
        let pz = dx * e2y - dy * e2x;
        let det = e1x * px + e1y * py + e1z * pz;
        let inv = det.recip();
        let tx = Vec4::splat(o.x) - self.v0[0];
        let ty = Vec4::splat(o.y) - self.v0[1];
        let tz = Vec4::splat(o.z) - self.v0[2];
        let u = (tx * px + ty * py + tz * pz) * inv;
        let qx = ty * e1z - tz * e1y;
        let qy = tz * e1x - tx * e1z;
        let qz = tx * e1y - ty * e1x;
        let v = (dx * qx + dy * qy + dz * qz) * inv;
        let t = (e2x * qx + e2y * qy + e2z * qz) * inv;
        // Degenerate lanes have det = 0, so u, v are ±∞ or NaN and every test below fails.
        let ok = u.cmpge(Vec4::ZERO)
            & v.cmpge(Vec4::ZERO)
            & (u + v).cmple(Vec4::ONE)
            & t.cmpgt(Vec4::ZERO)
            & t.cmplt(Vec4::splat(t_max));
        let mut mask = ok.bitmask() & self.valid;
        let mut best: Option<(usize, f32, f32, f32)> = None;
        while mask != 0 {
            let lane = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            if best.is_none_or(|b| t[lane] < b.1) {
                best = Some((lane, t[lane], u[lane], v[lane]));
            }
        }
        best
    }
}
