//! Watertight ray–triangle intersection (Woop, Benthin & Wald 2013): the ray is sheared so
//! that it runs along +z through the origin, and the triangle's edge functions are evaluated in
//! that 2-D projection. Two triangles sharing an edge compute its edge function from the same
//! operands with opposite signs, so no ray passes between them. (Möller–Trumbore on per-triangle
//! edges, used before, let pixel centres on the diagonal of the Cornell box's walls through both
//! triangles: 323 of 1M primary rays, found against Embree in `tools/embree-bench`.)

use pathspace_math::glam::Vec4;
use pathspace_math::{Ray, Vec3};

/// A ray prepared for the watertight test: its dominant axis becomes z and a shear maps its
/// direction to +z.
#[derive(Clone, Copy, Debug)]
pub struct ShearedRay {
    o: Vec3,
    /// Axis permutation: the dominant axis last, the other two in winding order.
    k: [usize; 3],
    /// Shear (d_kx / d_kz, d_ky / d_kz) and 1 / d_kz.
    s: Vec3,
}

impl ShearedRay {
    /// Prepare a ray with origin `o` and direction `d`.
    #[inline(always)]
    pub fn new(o: Vec3, d: Vec3) -> Self {
        let a = d.abs();
        let kz = if a.x > a.y {
            if a.x > a.z { 0 } else { 2 }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let (mut kx, mut ky) = ((kz + 1) % 3, (kz + 2) % 3);
        // An array, indexed without the panicking match of `Vec3`'s `Index`.
        let d = d.to_array();
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        // A zero (or NaN) direction makes sz infinite or NaN, and every test below fails.
        let sz = 1.0 / d[kz];
        Self {
            o,
            k: [kx, ky, kz],
            s: Vec3::new(d[kx] * sz, d[ky] * sz, sz),
        }
    }

    /// From a [`Ray`].
    #[inline(always)]
    pub fn of(ray: &Ray) -> Self {
        Self::new(ray.o, ray.d)
    }
}

/// A triangle by its corners, ready for intersection.
#[derive(Clone, Copy, Debug)]
pub struct TriAccel {
    /// Corners (shared corners of neighbouring triangles are bit-identical, which the
    /// watertight test needs: they are not rebuilt from edges).
    pub p: [Vec3; 3],
    /// Index of the triangle in its mesh.
    pub prim: u32,
    /// Group (shape) the triangle belongs to, for the merged static level.
    pub group: u32,
}

impl TriAccel {
    /// Corners → accelerated triangle.
    pub fn new(p: [Vec3; 3], prim: u32, group: u32) -> Self {
        Self { p, prim, group }
    }

    /// Hit distance and barycentrics (b1, b2) of corners 1 and 2 when the ray meets the
    /// triangle in (0, t_max): the one-triangle test that the packets are checked against.
    #[cfg(test)]
    pub fn intersect(&self, r: &ShearedRay, t_max: f32) -> Option<(f32, f32, f32)> {
        let [kx, ky, kz] = r.k;
        let [a, b, c] = self.p.map(|p| p - r.o);
        let project = |p: Vec3| (p[kx] - r.s.x * p[kz], p[ky] - r.s.y * p[kz]);
        let ((ax, ay), (bx, by), (cx, cy)) = (project(a), project(b), project(c));
        // Edge functions: twice the signed areas opposite corners 0, 1 and 2.
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let t_scaled = r.s.z * (u * a[kz] + v * b[kz] + w * c[kz]);
        let inv = 1.0 / det;
        let t = t_scaled * inv;
        (t > 0.0 && t < t_max).then_some((t, v * inv, w * inv))
    }
}

/// Up to four triangles in structure-of-arrays layout, intersected with one set of SIMD
/// operations (the same watertight test on four lanes). Three cache lines: the corners, then
/// each lane's triangle index and group, which a hit reads from the line the test has
/// just loaded (read from the triangle array, they cost a cache miss per hit).
#[derive(Clone, Copy, Debug)]
#[repr(align(64))]
pub struct TriPacket {
    /// Corner, then axis.
    p: [[Vec4; 3]; 3],
    /// Each lane's triangle index in its mesh.
    pub prim: [u32; 4],
    /// Each lane's group (shape).
    pub group: [u32; 4],
    /// Lanes in use.
    valid: u32,
}

impl TriPacket {
    /// Pack `tris` (1 to 4 of them).
    pub fn new(tris: &[TriAccel]) -> Self {
        let mut p = TriPacket {
            p: [[Vec4::ZERO; 3]; 3],
            prim: [0; 4],
            group: [0; 4],
            valid: 0,
        };
        for (lane, t) in tris.iter().take(4).enumerate() {
            for corner in 0..3 {
                for axis in 0..3 {
                    p.p[corner][axis][lane] = t.p[corner][axis];
                }
            }
            (p.prim[lane], p.group[lane]) = (t.prim, t.group);
            p.valid |= 1 << lane;
        }
        p
    }

    /// Nearest hit in (0, t_max): (lane, t, b1, b2).
    #[inline(always)]
    pub fn intersect(&self, r: &ShearedRay, t_max: f32) -> Option<(usize, f32, f32, f32)> {
        let [kx, ky, kz] = r.k;
        let o = [kx, ky, kz].map(|k| Vec4::splat(r.o[k]));
        let (sx, sy, sz) = (Vec4::splat(r.s.x), Vec4::splat(r.s.y), Vec4::splat(r.s.z));
        // Each corner relative to the origin: projected (x, y) and the z it keeps.
        let corner = |c: &[Vec4; 3]| {
            let z = c[kz] - o[2];
            (c[kx] - o[0] - sx * z, c[ky] - o[1] - sy * z, z)
        };
        let (ax, ay, az) = corner(&self.p[0]);
        let (bx, by, bz) = corner(&self.p[1]);
        let (cx, cy, cz) = corner(&self.p[2]);
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        let zero = Vec4::ZERO;
        let negative = u.cmplt(zero) | v.cmplt(zero) | w.cmplt(zero);
        let positive = u.cmpgt(zero) | v.cmpgt(zero) | w.cmpgt(zero);
        let det = u + v + w;
        let inv = det.recip();
        let t = sz * (u * az + v * bz + w * cz) * inv;
        // A zero determinant gives t = ±∞ or NaN, which the range test rejects.
        let ok = !(negative & positive) & t.cmpgt(zero) & t.cmplt(Vec4::splat(t_max));
        let mut mask = ok.bitmask() & self.valid;
        let mut best: Option<(usize, f32, f32, f32)> = None;
        while mask != 0 {
            let lane = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            if best.is_none_or(|b| t[lane] < b.1) {
                best = Some((lane, t[lane], v[lane] * inv[lane], w[lane] * inv[lane]));
            }
        }
        best
    }
}
