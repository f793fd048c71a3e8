//! The scene prepared for rendering: acceleration structure, material constants and lights,
//! and the queries integrators make (intersections with full surface geometry, visibility,
//! BSDFs and emission).

use crate::bsdf::{Bsdf, MaterialParams};
use crate::interaction::SurfaceInteraction;
use crate::light::LightSet;
use crate::link::LinkTable;
use crate::proxy::ProxyTable;
use pathspace_accel::{Accel, Hit};
use pathspace_math::{Frame, PI, Ray, Rgb, Vec2, Vec3};
use pathspace_scene::{Scene, Shape};
use std::sync::Arc;

/// A scene ready for integrators. Clones share the scene model and the geometry.
#[derive(Clone)]
pub struct RenderScene {
    /// The scene model.
    pub scene: Arc<Scene>,
    /// Ray queries.
    pub accel: Accel,
    /// Per-material constants, parallel to `scene.materials`.
    pub materials: Vec<MaterialParams>,
    /// Lights with selection by power.
    pub lights: LightSet,
    /// Radius of the scene's bounding sphere.
    pub radius: f32,
    /// Centre of the scene's bounding sphere.
    pub center: Vec3,
    /// Which edits own the proxy representations (empty: no proxies).
    pub proxies: ProxyTable,
    /// Light and shadow links (empty: none).
    pub links: LinkTable,
}

impl RenderScene {
    /// Build acceleration structures and light tables.
    pub fn new(scene: Scene) -> Self {
        let accel = Accel::build(&scene);
        let materials = scene.materials.iter().map(MaterialParams::new).collect();
        let lights = LightSet::new(&scene);
        let (center, radius) = scene.bounds().bounding_sphere();
        Self {
            scene: Arc::new(scene),
            accel,
            materials,
            lights,
            radius,
            center,
            proxies: ProxyTable::default(),
            links: LinkTable::default(),
        }
    }

    /// Closest surface along a ray (originals only).
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<SurfaceInteraction> {
        let hit = self.accel.intersect(ray)?;
        Some(self.interaction(ray, &hit))
    }

    /// Whether the segment of `ray` up to `t_max` is blocked.
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.accel.occluded(ray)
    }

    /// Whether the segment of `ray` is blocked by anything but the objects in `skip`.
    #[inline]
    pub fn occluded_skipping(&self, ray: &Ray, skip: &[u32]) -> bool {
        if skip.is_empty() {
            return self.occluded(ray);
        }
        self.accel
            .occluded_with(ray, &mut |_, reps| skip_or(reps, skip, 0))
    }

    /// Closest surface along `ray` that is not on an object in `skip` (originals only).
    #[inline]
    pub fn intersect_skipping(&self, ray: &Ray, skip: &[u32]) -> Option<SurfaceInteraction> {
        let hit = self
            .accel
            .intersect_with(ray, &mut |_, reps| skip_or(reps, skip, 0))?;
        Some(self.interaction(ray, &hit))
    }

    /// Surface geometry at a hit.
    #[inline(always)]
    pub fn interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        let rep = self.accel.representation(hit);
        let shape = &self.scene.shapes[rep.shape as usize];
        // Triangles are the hot case, kept inline; the analytic shapes are called.
        let (mut p, mut ng, mut n, uv, dpdu) = match &shape.shape {
            Shape::Mesh(m) => {
                let [i0, i1, i2] = m.indices[hit.prim as usize];
                let (b1, b2) = hit.uv;
                let b0 = 1.0 - b1 - b2;
                let [p0, p1, p2] = m.triangle(hit.prim as usize);
                let p = p0 * b0 + p1 * b1 + p2 * b2;
                let ng = (p1 - p0).cross(p2 - p0).normalize();
                let n = match &m.normals {
                    Some(ns) => {
                        (ns[i0 as usize] * b0 + ns[i1 as usize] * b1 + ns[i2 as usize] * b2)
                            .try_normalize()
                            .unwrap_or(ng)
                    }
                    None => ng,
                };
                let (uv, dpdu) = match &m.uvs {
                    Some(t) => {
                        let (t0, t1, t2) = (t[i0 as usize], t[i1 as usize], t[i2 as usize]);
                        let uv = t0 * b0 + t1 * b1 + t2 * b2;
                        // pbrt-v4 §6.5.3: dp/du from the uv parameterisation.
                        let (d02, d12) = (t0 - t2, t1 - t2);
                        let det = d02.x * d12.y - d02.y * d12.x;
                        let dpdu = if det.abs() > 1e-12 {
                            ((p0 - p2) * d12.y - (p1 - p2) * d02.y) / det
                        } else {
                            Vec3::ZERO
                        };
                        (uv, dpdu)
                    }
                    None => (Vec2::new(b1, b2), Vec3::ZERO),
                };
                (p, ng, n, uv, dpdu)
            }
            analytic => {
                let m = shape.material.0 as usize;
                self.analytic_geometry(analytic, ray, hit, self.materials[m].reads_uv())
            }
        };
        if let Some(t) = &rep.to_world {
            p = t.point(p);
            ng = t.normal(ng).normalize();
            n = t.normal(n).normalize();
        }
        let frame = if dpdu != Vec3::ZERO {
            Frame::from_normal_tangent(n, dpdu)
        } else {
            Frame::from_normal(n)
        };
        SurfaceInteraction {
            p,
            ng,
            frame,
            uv,
            wo: -ray.d,
            t: hit.t,
            shape: rep.shape,
            object: rep.object,
            rep: hit.rep,
        }
    }

    /// Position, geometric and shading normal, uv and dp/du at a hit on a sphere or a disk
    /// (object space unless the representation's transform applies after). The uv is zero
    /// unless `with_uv`: only textured materials read it, and its inverse trigonometric
    /// functions were 2% of an SPPM iteration on a scene with a glass sphere (Mitsuba skips
    /// it the same way, by ray flags).
    #[inline(never)]
    fn analytic_geometry(
        &self,
        shape: &Shape,
        ray: &Ray,
        hit: &Hit,
        with_uv: bool,
    ) -> (Vec3, Vec3, Vec3, Vec2, Vec3) {
        match shape {
            Shape::Sphere {
                center,
                radius,
                flip_normals,
            } => {
                let local = self.object_ray(ray, hit).at(hit.t) - *center;
                let dir = local.normalize();
                let p = *center + dir * *radius;
                let n = if *flip_normals { -dir } else { dir };
                let uv = if with_uv {
                    Vec2::new(
                        (dir.y.atan2(dir.x) / (2.0 * PI)).rem_euclid(1.0),
                        dir.z.clamp(-1.0, 1.0).acos() / PI,
                    )
                } else {
                    Vec2::ZERO
                };
                (p, n, n, uv, Vec3::new(-dir.y, dir.x, 0.0))
            }
            Shape::Disk { to_world } => {
                let (x, y) = hit.uv;
                let p = to_world.point(Vec3::new(x, y, 0.0));
                let n = to_world.normal(Vec3::Z).normalize();
                let uv = if with_uv {
                    Vec2::new(
                        (x * x + y * y).sqrt(),
                        (y.atan2(x) / (2.0 * PI)).rem_euclid(1.0),
                    )
                } else {
                    Vec2::ZERO
                };
                (p, n, n, uv, to_world.vector(Vec3::X))
            }
            Shape::Mesh(_) => unreachable!("triangles are handled inline"),
        }
    }

    fn object_ray(&self, ray: &Ray, hit: &Hit) -> Ray {
        match self.accel.hit_transform(hit) {
            None => *ray,
            Some(t) => Ray::with_t_max(
                t.inv.transform_point3(ray.o),
                t.inv.transform_vector3(ray.d),
                ray.t_max,
            ),
        }
    }

    /// The BSDF at a surface point.
    #[inline]
    pub fn bsdf(&self, si: &SurfaceInteraction) -> Bsdf {
        let m = self.scene.shapes[si.shape as usize].material;
        self.materials[m.0 as usize].bsdf(si.uv)
    }

    /// Radiance emitted from `si` towards `si.wo`, with the light's index, if it emits.
    #[inline]
    pub fn emitted(&self, si: &SurfaceInteraction) -> Option<(usize, Rgb)> {
        let light = self.lights.shape_light[si.shape as usize]? as usize;
        let radiance = self.scene.shapes[si.shape as usize].emission?;
        (si.frame.n.dot(si.wo) > 0.0).then_some((light, radiance))
    }
}

/// Representation `rep` of a group, or none (skip the group) when its object is in `skip`.
#[inline]
pub fn skip_or(
    reps: &[pathspace_accel::Representation],
    skip: &[u32],
    rep: u16,
) -> pathspace_accel::RepChoice {
    (!skip.contains(&reps[0].object.0)).then_some(rep)
}
