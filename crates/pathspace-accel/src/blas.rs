//! Bottom-level structures: a CWBVH (obvhs, PLOC build) over a mesh's triangles, a plain list
//! for tiny meshes, or an analytic sphere / disk.

use crate::triangle::TriAccel;
use obvhs::BvhBuildParams;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::triangle::Triangle;
use pathspace_math::{Bounds3, Ray, Transform, Vec3, Vec3A};
use pathspace_scene::Shape;
use std::time::Duration;

/// Meshes with at most this many triangles are tested without a hierarchy.
const LINEAR_LIMIT: usize = 8;

/// The geometry of one shape, ready for ray queries in its object space.
pub enum Blas {
    /// Triangles in a compressed wide BVH; `tris` follows the BVH's primitive order.
    Bvh {
        /// The hierarchy.
        bvh: CwBvh,
        /// Triangles in `bvh.primitive_indices` order.
        tris: Vec<TriAccel>,
        /// Object-space bounds.
        bounds: Bounds3,
    },
    /// A handful of triangles tested one by one.
    List {
        /// The triangles.
        tris: Vec<TriAccel>,
        /// Object-space bounds.
        bounds: Bounds3,
    },
    /// An analytic sphere.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f32,
    },
    /// The unit disk at z = 0 under a transform.
    Disk {
        /// World → disk space.
        to_local: Transform,
        /// Bounds.
        bounds: Bounds3,
    },
}

/// Hit within one bottom level: (t, prim, b1, b2).
pub type LocalHit = (f32, u32, f32, f32);

impl Blas {
    /// Build for a shape.
    pub fn build(shape: &Shape) -> Self {
        match shape {
            Shape::Mesh(m) => {
                let tris: Vec<TriAccel> = (0..m.triangle_count()).map(|i| TriAccel::new(m.triangle(i), i as u32)).collect();
                let bounds = m.bounds();
                if tris.len() <= LINEAR_LIMIT {
                    return Blas::List { tris, bounds };
                }
                let input: Vec<Triangle> = (0..m.triangle_count())
                    .map(|i| {
                        let [a, b, c] = m.triangle(i);
                        Triangle { v0: Vec3A::from(a), v1: Vec3A::from(b), v2: Vec3A::from(c) }
                    })
                    .collect();
                let bvh = build_cwbvh_from_tris(&input, BvhBuildParams::medium_build(), &mut Duration::default());
                let ordered = bvh.primitive_indices.iter().map(|&i| tris[i as usize]).collect();
                Blas::Bvh { bvh, tris: ordered, bounds }
            }
            Shape::Sphere { center, radius, .. } => Blas::Sphere { center: *center, radius: *radius },
            Shape::Disk { to_world } => Blas::Disk { to_local: to_world.inverse(), bounds: shape.bounds() },
        }
    }

    /// Object-space bounds.
    pub fn bounds(&self) -> Bounds3 {
        match self {
            Blas::Bvh { bounds, .. } | Blas::List { bounds, .. } | Blas::Disk { bounds, .. } => *bounds,
            Blas::Sphere { center, radius } => Bounds3::new(center - Vec3::splat(*radius), center + Vec3::splat(*radius)),
        }
    }

    /// Number of triangles (0 for analytic shapes).
    pub fn triangle_count(&self) -> usize {
        match self {
            Blas::Bvh { bvh, .. } => bvh.primitive_indices.len(),
            Blas::List { tris, .. } => tris.len(),
            _ => 0,
        }
    }

    /// Closest hit in (0, ray.t_max).
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<LocalHit> {
        match self {
            Blas::Bvh { bvh, tris, .. } => {
                let r = obvhs::ray::Ray::new(Vec3A::from(ray.o), Vec3A::from(ray.d), 0.0, ray.t_max);
                let mut hit = obvhs::ray::RayHit::none();
                let mut best: Option<LocalHit> = None;
                bvh.ray_traverse(r, &mut hit, |r, i| {
                    let tri = &tris[i];
                    match tri.intersect(Vec3::from(r.origin), Vec3::from(r.direction), r.tmax) {
                        Some((t, u, v)) => {
                            best = Some((t, tri.prim, u, v));
                            t
                        }
                        None => f32::INFINITY,
                    }
                });
                best
            }
            Blas::List { tris, .. } => {
                let mut best: Option<LocalHit> = None;
                let mut t_max = ray.t_max;
                for tri in tris {
                    if let Some((t, u, v)) = tri.intersect(ray.o, ray.d, t_max) {
                        t_max = t;
                        best = Some((t, tri.prim, u, v));
                    }
                }
                best
            }
            Blas::Sphere { center, radius } => intersect_sphere(*center, *radius, ray).map(|t| (t, 0, 0.0, 0.0)),
            Blas::Disk { to_local, .. } => {
                let o = to_local.point(ray.o);
                let d = to_local.vector(ray.d);
                if d.z == 0.0 {
                    return None;
                }
                let t = -o.z / d.z;
                let p = o + d * t;
                (t > 0.0 && t < ray.t_max && p.x * p.x + p.y * p.y <= 1.0).then_some((t, 0, p.x, p.y))
            }
        }
    }

    /// Whether any surface lies in (0, ray.t_max).
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        match self {
            Blas::Bvh { bvh, tris, .. } => {
                let r = obvhs::ray::Ray::new(Vec3A::from(ray.o), Vec3A::from(ray.d), 0.0, ray.t_max);
                !bvh.ray_traverse_miss(r, |r, i| {
                    tris[i].intersect(Vec3::from(r.origin), Vec3::from(r.direction), r.tmax).map_or(f32::INFINITY, |h| h.0)
                })
            }
            Blas::List { tris, .. } => tris.iter().any(|t| t.intersect_ray(ray).is_some()),
            _ => self.intersect(ray).is_some(),
        }
    }
}

/// Ray–sphere distance, with the discriminant computed from the closest-approach vector for
/// precision (Haines et al., Ray Tracing Gems ch. 7).
#[inline]
fn intersect_sphere(center: Vec3, radius: f32, ray: &Ray) -> Option<f32> {
    let f = ray.o - center;
    let a = ray.d.length_squared();
    let b = -f.dot(ray.d);
    let l = f + (b / a) * ray.d;
    let disc = radius * radius - l.length_squared();
    if disc < 0.0 {
        return None;
    }
    let c = f.length_squared() - radius * radius;
    let q = b + b.signum() * (a * disc).sqrt();
    let (mut t0, mut t1) = (c / q, q / a);
    if q == 0.0 {
        t0 = b / a;
        t1 = t0;
    }
    if t0 > t1 {
        std::mem::swap(&mut t0, &mut t1);
    }
    if t0 > 0.0 && t0 < ray.t_max {
        Some(t0)
    } else if t1 > 0.0 && t1 < ray.t_max {
        Some(t1)
    } else {
        None
    }
}
