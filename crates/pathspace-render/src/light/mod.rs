//! Light sources prepared for rendering: sampling of incident radiance for next-event
//! estimation, its pdf for multiple importance sampling, emitted radiance, and light
//! selection proportional to power.
//!
//! | light         | parameters (Mitsuba)                                        |
//! |---------------|-------------------------------------------------------------|
//! | `area`        | `radiance` (rgb); emits on the front side of its shape      |
//! | `point`       | `intensity` (rgb), `position` or `to_world`                 |
//! | `spot`        | `intensity`, `cutoff_angle` (20°), `beam_width` (15°), `to_world` |
//! | `directional` | `irradiance`, `direction` or `to_world`                     |
//! | `constant`    | `radiance`                                                  |
//! | `envmap`      | `filename` (.exr/.hdr lat-long), `scale`, `to_world` ([`envmap`]) |

pub mod area;
pub mod envmap;

use area::ShapeSampler;
use envmap::EnvMapLight;
use pathspace_math::sampling::{square_to_uniform_sphere, square_to_uniform_sphere_pdf};
use pathspace_math::{Bounds3, Distribution1D, PI, Rgb, Transform, Vec2, Vec3, luminance};
use pathspace_scene::{LightKind, ObjectId, Scene};

/// A light ready for sampling.
#[derive(Clone, Debug)]
pub enum RenderLight {
    /// Emitting shape.
    Area {
        /// Scene shape index.
        shape: u32,
        /// Emitted radiance.
        radiance: Rgb,
        /// Point sampler.
        sampler: ShapeSampler,
    },
    /// Point light.
    Point {
        /// Position.
        position: Vec3,
        /// Intensity.
        intensity: Rgb,
    },
    /// Spot light.
    Spot {
        /// Light → world.
        to_world: Transform,
        /// Intensity on the axis.
        intensity: Rgb,
        /// cos of the cutoff angle.
        cos_cutoff: f32,
        /// cos of the beam width.
        cos_beam: f32,
        /// Cutoff angle (radians).
        cutoff: f32,
        /// 1 / (cutoff − beam width) in radians.
        inv_transition: f32,
    },
    /// Distant light.
    Directional {
        /// Direction of travel.
        direction: Vec3,
        /// Irradiance.
        irradiance: Rgb,
    },
    /// Uniform environment.
    Constant {
        /// Radiance.
        radiance: Rgb,
    },
    /// Lat-long environment map.
    EnvMap(Box<EnvMapLight>),
}

/// A ray leaving a light, for tracing from the lights (photons, light tracing).
#[derive(Clone, Copy, Debug)]
pub struct EmissionSample {
    /// Where the ray starts.
    pub p: Vec3,
    /// Surface normal there (zero for lights without a surface).
    pub n: Vec3,
    /// Unit direction of travel.
    pub d: Vec3,
    /// Radiance (or intensity) × cos / (pdf of position × pdf of direction): the power the
    /// ray carries, before dividing by the light selection probability.
    pub weight: Rgb,
    /// Weight of connecting the origin straight to the camera, per unit of the camera's
    /// importance: Le(towards `w`) · |cos| / pdf of position, given by [`RenderLight::le_towards`].
    pub positional: Rgb,
    /// The light is at infinity (the origin lies on a disk outside the scene).
    pub infinite: bool,
}

/// Incident radiance sampled towards a light.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    /// Unit direction from the reference point to the light.
    pub wi: Vec3,
    /// Radiance (or intensity / d²) arriving along `-wi`, not divided by the pdf.
    pub li: Rgb,
    /// Solid-angle density (1 for delta lights), without the light selection probability.
    pub pdf: f32,
    /// Point on the light (for the shadow ray); far away for distant lights.
    pub p: Vec3,
    /// Surface normal at `p` (zero for lights without a surface).
    pub n: Vec3,
    /// The light is a delta distribution (MIS does not apply).
    pub delta: bool,
    /// The light is at infinity.
    pub infinite: bool,
}

impl RenderLight {
    /// Prepare a scene light.
    pub fn new(scene: &Scene, kind: &LightKind) -> Self {
        match kind {
            LightKind::Area { shape, radiance } => RenderLight::Area {
                shape: *shape as u32,
                radiance: *radiance,
                sampler: ShapeSampler::new(&scene.shapes[*shape].shape),
            },
            LightKind::Point {
                position,
                intensity,
            } => RenderLight::Point {
                position: *position,
                intensity: *intensity,
            },
            LightKind::Spot {
                to_world,
                intensity,
                cutoff_angle,
                beam_width,
            } => {
                let (cutoff, beam) = (cutoff_angle.to_radians(), beam_width.to_radians());
                RenderLight::Spot {
                    to_world: *to_world,
                    intensity: *intensity,
                    cos_cutoff: cutoff.cos(),
                    cos_beam: beam.cos(),
                    cutoff,
                    inv_transition: if cutoff > beam {
                        1.0 / (cutoff - beam)
                    } else {
                        f32::INFINITY
                    },
                }
            }
            LightKind::Directional {
                direction,
                irradiance,
            } => RenderLight::Directional {
                direction: *direction,
                irradiance: *irradiance,
            },
            LightKind::Constant { radiance } => RenderLight::Constant {
                radiance: *radiance,
            },
            LightKind::EnvMap {
                map,
                scale,
                to_world,
            } => RenderLight::EnvMap(Box::new(EnvMapLight::new(map.clone(), *scale, *to_world))),
        }
    }

    /// Spot falloff: 1 inside the beam, linear in angle to 0 at the cutoff (Mitsuba `spot`).
    #[inline]
    pub fn spot_falloff(
        cos_theta: f32,
        cos_cutoff: f32,
        cos_beam: f32,
        cutoff: f32,
        inv_transition: f32,
    ) -> f32 {
        if cos_theta <= cos_cutoff {
            0.0
        } else if cos_theta >= cos_beam {
            1.0
        } else {
            ((cutoff - cos_theta.clamp(-1.0, 1.0).acos()) * inv_transition).clamp(0.0, 1.0)
        }
    }

    /// Approximate emitted power, for light selection.
    pub fn power(&self, scene_bounds: &Bounds3) -> f32 {
        let r = scene_bounds.bounding_sphere().1.max(1e-3);
        match self {
            RenderLight::Area {
                radiance, sampler, ..
            } => PI * sampler.area() * luminance(*radiance),
            RenderLight::Point { intensity, .. } => 4.0 * PI * luminance(*intensity),
            RenderLight::Spot {
                intensity,
                cos_cutoff,
                cos_beam,
                ..
            } => 2.0 * PI * (1.0 - 0.5 * (cos_cutoff + cos_beam)) * luminance(*intensity),
            RenderLight::Directional { irradiance, .. } => PI * r * r * luminance(*irradiance),
            RenderLight::Constant { radiance } => 4.0 * PI * PI * r * r * luminance(*radiance),
            // Power through the disk of a distant light: π r² ∫ L dω.
            RenderLight::EnvMap(e) => PI * r * r * e.luminance_integral(),
        }
    }

    /// Whether rays that escape the scene see this light.
    pub fn is_environment(&self) -> bool {
        matches!(self, RenderLight::Constant { .. } | RenderLight::EnvMap(_))
    }

    /// Sample incident radiance at `reference` (point with the scene's `scene_radius`).
    #[inline(always)]
    pub fn sample_li(&self, reference: Vec3, u: Vec2, scene_radius: f32) -> Option<LightSample> {
        // Triangles, the common emitter, inline: the direction and the solid-angle density
        // from one distance (the shape-generic sample computes it twice).
        if let RenderLight::Area {
            radiance,
            sampler: sampler @ ShapeSampler::Mesh { area, .. },
            ..
        } = self
        {
            let (p, n) = sampler.sample_area(u)?;
            let d = p - reference;
            let dist2 = d.length_squared();
            let dist = dist2.sqrt();
            let wi = d / dist;
            let cos = -n.dot(wi);
            // Back faces do not emit; NaN fails both tests.
            if !(cos > 0.0 && dist > 0.0) {
                return None;
            }
            return Some(LightSample {
                wi,
                li: *radiance,
                pdf: dist2 / (area * cos),
                p,
                n,
                delta: false,
                infinite: false,
            });
        }
        self.sample_li_other(reference, u, scene_radius)
    }

    /// [`Self::sample_li`] for every light but triangle emitters.
    #[inline(never)]
    fn sample_li_other(&self, reference: Vec3, u: Vec2, scene_radius: f32) -> Option<LightSample> {
        let far = 2.0 * scene_radius.max(1.0);
        match self {
            RenderLight::Area {
                radiance, sampler, ..
            } => {
                let ps = sampler.sample(reference, u)?;
                let d = ps.p - reference;
                let dist = d.length();
                let wi = d / dist;
                if ps.n.dot(-wi) <= 0.0 || dist.is_nan() || dist <= 0.0 {
                    return None;
                }
                Some(LightSample {
                    wi,
                    li: *radiance,
                    pdf: ps.pdf,
                    p: ps.p,
                    n: ps.n,
                    delta: false,
                    infinite: false,
                })
            }
            RenderLight::Point {
                position,
                intensity,
            } => {
                let d = *position - reference;
                let dist2 = d.length_squared();
                let wi = d / dist2.sqrt();
                Some(LightSample {
                    wi,
                    li: *intensity / dist2,
                    pdf: 1.0,
                    p: *position,
                    n: Vec3::ZERO,
                    delta: true,
                    infinite: false,
                })
            }
            RenderLight::Spot {
                to_world,
                intensity,
                cos_cutoff,
                cos_beam,
                cutoff,
                inv_transition,
            } => {
                let pos = to_world.point(Vec3::ZERO);
                let d = pos - reference;
                let dist2 = d.length_squared();
                let wi = d / dist2.sqrt();
                let local = to_world.inv.transform_vector3(-wi).normalize();
                let falloff =
                    Self::spot_falloff(local.z, *cos_cutoff, *cos_beam, *cutoff, *inv_transition);
                if falloff == 0.0 {
                    return None;
                }
                Some(LightSample {
                    wi,
                    li: *intensity * (falloff / dist2),
                    pdf: 1.0,
                    p: pos,
                    n: Vec3::ZERO,
                    delta: true,
                    infinite: false,
                })
            }
            RenderLight::Directional {
                direction,
                irradiance,
            } => {
                let wi = -*direction;
                Some(LightSample {
                    wi,
                    li: *irradiance,
                    pdf: 1.0,
                    p: reference + wi * far,
                    n: Vec3::ZERO,
                    delta: true,
                    infinite: true,
                })
            }
            RenderLight::Constant { radiance } => {
                let wi = square_to_uniform_sphere(u);
                Some(LightSample {
                    wi,
                    li: *radiance,
                    pdf: square_to_uniform_sphere_pdf(),
                    p: reference + wi * far,
                    n: Vec3::ZERO,
                    delta: false,
                    infinite: true,
                })
            }
            RenderLight::EnvMap(e) => {
                let (wi, pdf) = e.sample(u)?;
                Some(LightSample {
                    wi,
                    li: e.eval(wi),
                    pdf,
                    p: reference + wi * far,
                    n: Vec3::ZERO,
                    delta: false,
                    infinite: true,
                })
            }
        }
    }

    /// Sample a ray leaving the light: `u1` picks the position, `u2` the direction. The scene's
    /// bounding sphere (`center`, `radius`) sizes the disks that distant lights shine through.
    pub fn sample_le(
        &self,
        u1: Vec2,
        u2: Vec2,
        center: Vec3,
        radius: f32,
    ) -> Option<EmissionSample> {
        use pathspace_math::Frame;
        use pathspace_math::sampling::{
            square_to_cosine_hemisphere, square_to_uniform_cone, square_to_uniform_disk_concentric,
        };
        let r = radius.max(1e-3);
        match self {
            RenderLight::Area {
                radiance, sampler, ..
            } => {
                let (p, n) = sampler.sample_area(u1)?;
                let local = square_to_cosine_hemisphere(u2);
                let d = Frame::from_normal(n).to_world(local);
                // Le cos / (pdf_A · cos/π) = L π A.
                let area = sampler.area();
                Some(EmissionSample {
                    p,
                    n,
                    d,
                    weight: *radiance * (PI * area),
                    positional: *radiance * area,
                    infinite: false,
                })
            }
            RenderLight::Point {
                position,
                intensity,
            } => {
                let d = square_to_uniform_sphere(u2);
                Some(EmissionSample {
                    p: *position,
                    n: Vec3::ZERO,
                    d,
                    weight: *intensity * (4.0 * PI),
                    positional: *intensity,
                    infinite: false,
                })
            }
            RenderLight::Spot {
                to_world,
                intensity,
                cos_cutoff,
                cos_beam,
                cutoff,
                inv_transition,
            } => {
                let local = square_to_uniform_cone(u2, *cos_cutoff);
                let falloff =
                    Self::spot_falloff(local.z, *cos_cutoff, *cos_beam, *cutoff, *inv_transition);
                let pdf = pathspace_math::sampling::square_to_uniform_cone_pdf(*cos_cutoff);
                let d = to_world.vector(local).normalize();
                let p = to_world.point(Vec3::ZERO);
                Some(EmissionSample {
                    p,
                    n: Vec3::ZERO,
                    d,
                    weight: *intensity * (falloff / pdf),
                    positional: *intensity,
                    infinite: false,
                })
            }
            RenderLight::Directional {
                direction,
                irradiance,
            } => {
                let frame = Frame::from_normal(*direction);
                let q = square_to_uniform_disk_concentric(u1) * r;
                let p = center - *direction * r + frame.to_world(Vec3::new(q.x, q.y, 0.0));
                Some(EmissionSample {
                    p,
                    n: Vec3::ZERO,
                    d: *direction,
                    weight: *irradiance * (PI * r * r),
                    positional: Rgb::ZERO,
                    infinite: true,
                })
            }
            RenderLight::Constant { radiance } => {
                let d = -square_to_uniform_sphere(u2);
                let frame = Frame::from_normal(d);
                let q = square_to_uniform_disk_concentric(u1) * r;
                let p = center - d * r + frame.to_world(Vec3::new(q.x, q.y, 0.0));
                Some(EmissionSample {
                    p,
                    n: Vec3::ZERO,
                    d,
                    weight: *radiance * (4.0 * PI * PI * r * r),
                    positional: Rgb::ZERO,
                    infinite: true,
                })
            }
            RenderLight::EnvMap(e) => {
                // As `constant`: a direction from the map, then a point on the disk of the
                // scene's bounding sphere facing it.
                let (towards, pdf) = e.sample(u2)?;
                let d = -towards;
                let frame = Frame::from_normal(d);
                let q = square_to_uniform_disk_concentric(u1) * r;
                let p = center - d * r + frame.to_world(Vec3::new(q.x, q.y, 0.0));
                Some(EmissionSample {
                    p,
                    n: Vec3::ZERO,
                    d,
                    weight: e.eval(towards) * (PI * r * r / pdf),
                    positional: Rgb::ZERO,
                    infinite: true,
                })
            }
        }
    }

    /// Emission leaving a light's own point `p` (normal `n`) in direction `w`, relative to the
    /// `positional` weight of [`Self::sample_le`]: the cosine and spot falloff factors.
    pub fn le_towards(&self, n: Vec3, w: Vec3) -> f32 {
        match self {
            RenderLight::Area { .. } => n.dot(w).max(0.0),
            RenderLight::Point { .. } => 1.0,
            RenderLight::Spot {
                to_world,
                cos_cutoff,
                cos_beam,
                cutoff,
                inv_transition,
                ..
            } => {
                let local = to_world.inv.transform_vector3(w).normalize();
                Self::spot_falloff(local.z, *cos_cutoff, *cos_beam, *cutoff, *inv_transition)
            }
            _ => 0.0,
        }
    }

    /// Densities with which [`Self::sample_le`] emits from its own point (normal `n`) in
    /// direction `w`: (area density of the position, solid-angle density of the direction),
    /// for BDPT's MIS weights (pbrt-v4 `Light::PDF_Le`). Delta positions report 1; lights at
    /// infinity report (0, 0): BDPT reaches them from the eye only.
    pub fn pdf_le(&self, n: Vec3, w: Vec3) -> (f32, f32) {
        use pathspace_math::sampling::square_to_uniform_cone_pdf;
        match self {
            RenderLight::Area { sampler, .. } => {
                let cos = n.dot(w);
                (1.0 / sampler.area(), if cos > 0.0 { cos / PI } else { 0.0 })
            }
            RenderLight::Point { .. } => (1.0, square_to_uniform_sphere_pdf()),
            RenderLight::Spot {
                to_world,
                cos_cutoff,
                ..
            } => {
                let local = to_world.inv.transform_vector3(w).normalize();
                let pdf = if local.z >= *cos_cutoff {
                    square_to_uniform_cone_pdf(*cos_cutoff)
                } else {
                    0.0
                };
                (1.0, pdf)
            }
            RenderLight::Directional { .. }
            | RenderLight::Constant { .. }
            | RenderLight::EnvMap(_) => (0.0, 0.0),
        }
    }

    /// True for lights at infinity (directional, environment).
    pub fn is_infinite(&self) -> bool {
        matches!(
            self,
            RenderLight::Directional { .. } | RenderLight::Constant { .. } | RenderLight::EnvMap(_)
        )
    }

    /// True for lights whose emission position is a point (nothing can hit them).
    pub fn is_delta_position(&self) -> bool {
        matches!(self, RenderLight::Point { .. } | RenderLight::Spot { .. })
    }

    /// Solid-angle pdf that [`Self::sample_li`] picks the point `p` (normal `n`) from `reference`.
    pub fn pdf_li(&self, reference: Vec3, p: Vec3, n: Vec3) -> f32 {
        match self {
            RenderLight::Area { sampler, .. } => sampler.pdf(reference, p, n),
            RenderLight::Constant { .. } => square_to_uniform_sphere_pdf(),
            RenderLight::EnvMap(e) => (p - reference).try_normalize().map_or(0.0, |d| e.pdf(d)),
            _ => 0.0,
        }
    }

    /// Radiance an escaped ray in direction `d` receives from an environment light.
    pub fn le_environment(&self, d: Vec3) -> Rgb {
        match self {
            RenderLight::Constant { radiance } => *radiance,
            RenderLight::EnvMap(e) => e.eval(d),
            _ => Rgb::ZERO,
        }
    }
}

/// Share of the light selection probability spread uniformly over all lights.
pub const UNIFORM_SHARE: f32 = 0.5;

/// Selection weights: proportional to power, mixed with a uniform share so that a dim light
/// which dominates somewhere (a small bright sphere seen in a sharp highlight) is never starved.
pub fn selection_weights(powers: &[f32]) -> Vec<f32> {
    if powers.is_empty() {
        return vec![1.0];
    }
    let total: f32 = powers.iter().filter(|p| p.is_finite() && **p > 0.0).sum();
    let n = powers.len() as f32;
    powers
        .iter()
        .map(|&p| {
            let by_power = if total > 0.0 && p.is_finite() && p > 0.0 {
                p / total
            } else if total > 0.0 {
                0.0
            } else {
                1.0 / n
            };
            (1.0 - UNIFORM_SHARE) * by_power + UNIFORM_SHARE / n
        })
        .collect()
}

/// All lights of a scene with selection by power.
#[derive(Clone, Debug)]
pub struct LightSet {
    /// The lights, in scene order.
    pub lights: Vec<RenderLight>,
    /// Object id of each light.
    pub objects: Vec<ObjectId>,
    /// Selection distribution.
    pub selection: Distribution1D,
    /// Light index of each shape's area light.
    pub shape_light: Vec<Option<u32>>,
    /// Indices of environment lights.
    pub environment: Vec<u32>,
}

impl LightSet {
    /// Prepare all lights of `scene`.
    pub fn new(scene: &Scene) -> Self {
        let bounds = scene.bounds();
        let lights: Vec<RenderLight> = scene
            .lights
            .iter()
            .map(|l| RenderLight::new(scene, &l.kind))
            .collect();
        let powers: Vec<f32> = lights.iter().map(|l| l.power(&bounds)).collect();
        let mut shape_light = vec![None; scene.shapes.len()];
        for (i, l) in lights.iter().enumerate() {
            if let RenderLight::Area { shape, .. } = l {
                shape_light[*shape as usize] = Some(i as u32);
            }
        }
        let environment = lights
            .iter()
            .enumerate()
            .filter(|(_, l)| l.is_environment())
            .map(|(i, _)| i as u32)
            .collect();
        let selection = Distribution1D::new(&selection_weights(&powers));
        Self {
            lights,
            objects: scene.lights.iter().map(|l| l.object).collect(),
            selection,
            shape_light,
            environment,
        }
    }

    /// True when there is nothing to sample.
    pub fn is_empty(&self) -> bool {
        self.lights.is_empty()
    }

    /// Choose a light; returns (index, probability, remapped u).
    #[inline]
    pub fn select(&self, u: f32) -> (usize, f32, f32) {
        self.selection.sample(u)
    }

    /// Probability of choosing light `i`.
    #[inline]
    pub fn pmf(&self, i: usize) -> f32 {
        self.selection.pmf(i)
    }
}
