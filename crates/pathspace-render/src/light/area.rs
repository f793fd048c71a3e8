//! Area lights: sampling points on emitting shapes. Triangle meshes are sampled by area;
//! spheres by the cone of directions they subtend (pbrt-v4 `Sphere::Sample`), which matters
//! for small bright spheres; disks by area.

use pathspace_math::sampling::{
    square_to_uniform_disk_concentric, square_to_uniform_sphere, square_to_uniform_triangle,
};
use pathspace_math::{Distribution1D, Frame, PI, Transform, Vec2, Vec3, safe_sqrt, sqr};
use pathspace_scene::{Shape, TriangleMesh};
use std::sync::Arc;

/// Sampling state of one emitting shape.
#[derive(Clone, Debug)]
pub enum ShapeSampler {
    /// Triangles chosen by area.
    Mesh {
        /// The mesh.
        mesh: Arc<TriangleMesh>,
        /// Triangle selection by area.
        triangles: Distribution1D,
        /// Each triangle's corners and face normal, in one place (sampling reads them for
        /// every light sample; through the index buffer they are three scattered loads).
        corners: Vec<([Vec3; 3], Vec3)>,
        /// Total area.
        area: f32,
    },
    /// Sphere.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f32,
        /// Normals point inwards.
        flip: bool,
    },
    /// Disk.
    Disk {
        /// Disk → world.
        to_world: Transform,
        /// Area.
        area: f32,
    },
}

/// A point sampled on a light with its normal and solid-angle density from the reference point.
#[derive(Clone, Copy, Debug)]
pub struct PointSample {
    /// Position.
    pub p: Vec3,
    /// Surface normal at `p` (the emitting side is where it points).
    pub n: Vec3,
    /// Density with respect to solid angle at the reference point.
    pub pdf: f32,
}

/// Below this (sin² of 1.5°) the cone is sampled with a Taylor expansion (pbrt-v4).
const SMALL_CONE: f32 = 0.000_685_23;

fn cone_of(center: Vec3, radius: f32, reference: Vec3) -> Option<(f32, f32)> {
    let dc2 = (center - reference).length_squared();
    let sin2_max = sqr(radius) / dc2;
    if sin2_max >= 1.0 - 1e-4 {
        return None;
    }
    let one_minus_cos_max = if sin2_max < SMALL_CONE {
        sin2_max / 2.0
    } else {
        1.0 - safe_sqrt(1.0 - sin2_max)
    };
    Some((sin2_max, one_minus_cos_max))
}

fn to_solid_angle(pdf_area: f32, reference: Vec3, p: Vec3, n: Vec3) -> f32 {
    let d = p - reference;
    let dist2 = d.length_squared();
    let cos = (d.dot(n) / dist2.sqrt()).abs();
    if cos > 0.0 {
        pdf_area * dist2 / cos
    } else {
        0.0
    }
}

impl ShapeSampler {
    /// Sampler for a shape.
    pub fn new(shape: &Shape) -> Self {
        match shape {
            Shape::Mesh(m) => {
                let areas: Vec<f32> = (0..m.triangle_count())
                    .map(|i| m.triangle_area(i))
                    .collect();
                let area = areas.iter().sum();
                let corners = (0..m.triangle_count())
                    .map(|i| {
                        let [pa, pb, pc] = m.triangle(i);
                        ([pa, pb, pc], (pb - pa).cross(pc - pa).normalize_or_zero())
                    })
                    .collect();
                ShapeSampler::Mesh {
                    mesh: m.clone(),
                    triangles: Distribution1D::new(&areas),
                    corners,
                    area,
                }
            }
            Shape::Sphere {
                center,
                radius,
                flip_normals,
            } => ShapeSampler::Sphere {
                center: *center,
                radius: *radius,
                flip: *flip_normals,
            },
            Shape::Disk { to_world } => ShapeSampler::Disk {
                to_world: *to_world,
                area: shape.area(),
            },
        }
    }

    /// Sample a point as seen from `reference`.
    pub fn sample(&self, reference: Vec3, u: Vec2) -> Option<PointSample> {
        match self {
            ShapeSampler::Mesh { area, .. } | ShapeSampler::Disk { area, .. } => {
                let (p, n) = self.sample_area(u)?;
                let pdf = to_solid_angle(1.0 / area, reference, p, n);
                (pdf > 0.0).then_some(PointSample { p, n, pdf })
            }
            ShapeSampler::Sphere {
                center,
                radius,
                flip,
            } => {
                let sign = if *flip { -1.0 } else { 1.0 };
                let Some((sin2_max, one_minus_cos_max)) = cone_of(*center, *radius, reference)
                else {
                    // Inside (or on) the sphere: sample by area.
                    let n = square_to_uniform_sphere(u);
                    let p = *center + n * *radius;
                    let pdf = to_solid_angle(1.0 / (4.0 * PI * radius * radius), reference, p, n);
                    return (pdf > 0.0).then_some(PointSample {
                        p,
                        n: n * sign,
                        pdf,
                    });
                };
                let (cos_t, sin2_t) = if sin2_max < SMALL_CONE {
                    let s2 = sin2_max * u.x;
                    ((1.0 - s2).sqrt(), s2)
                } else {
                    let c = 1.0 - u.x * one_minus_cos_max;
                    (c, 1.0 - c * c)
                };
                let sin_max = sin2_max.sqrt();
                let cos_alpha = sin2_t / sin_max + cos_t * safe_sqrt(1.0 - sin2_t / sin2_max);
                let sin_alpha = safe_sqrt(1.0 - cos_alpha * cos_alpha);
                let phi = 2.0 * PI * u.y;
                let w = Vec3::new(sin_alpha * phi.cos(), sin_alpha * phi.sin(), cos_alpha);
                let frame = Frame::from_normal((*center - reference).normalize());
                let n = frame.to_world(-w);
                let p = *center + n * *radius;
                Some(PointSample {
                    p,
                    n: n * sign,
                    pdf: 1.0 / (2.0 * PI * one_minus_cos_max),
                })
            }
        }
    }

    /// A point uniformly distributed by area, with its normal.
    #[inline(always)]
    pub fn sample_area(&self, u: Vec2) -> Option<(Vec3, Vec3)> {
        match self {
            ShapeSampler::Mesh {
                mesh,
                triangles,
                corners,
                ..
            } => {
                let (i, _, ux) = triangles.sample(u.x);
                let b = square_to_uniform_triangle(Vec2::new(ux, u.y));
                let ([pa, pb, pc], face) = corners[i];
                let p = pa * (1.0 - b.x - b.y) + pb * b.x + pc * b.y;
                let n = match &mesh.normals {
                    Some(ns) => {
                        let [a, bb, c] = mesh.indices[i];
                        (ns[a as usize] * (1.0 - b.x - b.y)
                            + ns[bb as usize] * b.x
                            + ns[c as usize] * b.y)
                            .normalize_or_zero()
                    }
                    None => face,
                };
                (n != Vec3::ZERO).then_some((p, n))
            }
            ShapeSampler::Sphere {
                center,
                radius,
                flip,
            } => {
                let n = square_to_uniform_sphere(u);
                Some((*center + n * *radius, if *flip { -n } else { n }))
            }
            ShapeSampler::Disk { to_world, .. } => {
                let d = square_to_uniform_disk_concentric(u);
                Some((
                    to_world.point(Vec3::new(d.x, d.y, 0.0)),
                    to_world.normal(Vec3::Z).normalize(),
                ))
            }
        }
    }

    /// Solid-angle density of sampling point `p` (normal `n`) from `reference`.
    pub fn pdf(&self, reference: Vec3, p: Vec3, n: Vec3) -> f32 {
        match self {
            ShapeSampler::Mesh { area, .. } => to_solid_angle(1.0 / area, reference, p, n),
            ShapeSampler::Sphere { center, radius, .. } => {
                match cone_of(*center, *radius, reference) {
                    Some((_, one_minus_cos_max)) => 1.0 / (2.0 * PI * one_minus_cos_max),
                    None => to_solid_angle(1.0 / (4.0 * PI * radius * radius), reference, p, n),
                }
            }
            ShapeSampler::Disk { area, .. } => to_solid_angle(1.0 / area, reference, p, n),
        }
    }

    /// Surface area.
    pub fn area(&self) -> f32 {
        match self {
            ShapeSampler::Mesh { area, .. } | ShapeSampler::Disk { area, .. } => *area,
            ShapeSampler::Sphere { radius, .. } => 4.0 * PI * radius * radius,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pathspace_math::{Pcg32, Transform};

    /// Every sampled point must report the density that `pdf` gives it, and the estimate of
    /// the subtended solid angle, E[1/pdf], must match the geometry.
    fn check(sampler: &ShapeSampler, reference: Vec3, solid_angle: f64) {
        let mut rng = Pcg32::new(17, 3);
        let n = 200_000;
        let mut sum = 0.0f64;
        for _ in 0..n {
            let s = sampler.sample(reference, rng.next_2d()).expect("a sample");
            let pdf = sampler.pdf(reference, s.p, s.n);
            assert!((s.pdf - pdf).abs() <= 1e-3 * pdf, "{} vs {pdf}", s.pdf);
            sum += 1.0 / s.pdf as f64;
        }
        let est = sum / n as f64;
        assert!(
            (est - solid_angle).abs() < 0.01 * solid_angle,
            "solid angle {est} vs {solid_angle}"
        );
    }

    #[test]
    fn sphere_cone_sampling_covers_the_subtended_solid_angle() {
        let s = ShapeSampler::Sphere {
            center: Vec3::new(0.0, 0.0, 4.0),
            radius: 1.0,
            flip: false,
        };
        // Solid angle of a sphere seen from distance d: 2π (1 − sqrt(1 − r²/d²)).
        check(
            &s,
            Vec3::ZERO,
            2.0 * std::f64::consts::PI * (1.0 - (1.0f64 - 1.0 / 16.0).sqrt()),
        );
        // A tiny, far sphere takes the small-angle branch.
        let s = ShapeSampler::Sphere {
            center: Vec3::new(0.0, 0.0, 100.0),
            radius: 0.5,
            flip: false,
        };
        let sin2: f64 = 0.25 / 10000.0;
        check(
            &s,
            Vec3::ZERO,
            2.0 * std::f64::consts::PI * (1.0 - (1.0 - sin2).sqrt()),
        );
    }

    #[test]
    fn mesh_and_disk_area_sampling_densities_are_consistent() {
        let mut quad = TriangleMesh::rectangle();
        quad.transform(&Transform::translate(Vec3::new(0.0, 0.0, 2.0)));
        let s = ShapeSampler::new(&Shape::Mesh(Arc::new(quad)));
        // Solid angle of a 2x2 square at distance 2 seen from below its centre:
        // 4 asin(a b / sqrt((a² + d²)(b² + d²))) with half sides a = b = 1.
        let omega = 4.0 * (1.0f64 / (5.0f64 * 5.0).sqrt()).asin();
        check(&s, Vec3::ZERO, omega);
        let d = ShapeSampler::new(&Shape::Disk {
            to_world: Transform::translate(Vec3::new(0.0, 0.0, 1.0)),
        });
        // Disk of radius 1 at distance 1: 2π (1 − 1/√2).
        check(
            &d,
            Vec3::ZERO,
            2.0 * std::f64::consts::PI * (1.0 - std::f64::consts::FRAC_1_SQRT_2),
        );
    }
}
