//! BDPT's sub-path vertices and the two sub-paths of a sample (Veach thesis §10.2, pbrt-v4
//! `Vertex`, `GenerateCameraSubpath`, `GenerateLightSubpath`). Both sub-paths are walks of the
//! one [`SubPath`] every integrator builds its paths with — retargets of the walk's side, proxy
//! picks and link rules apply as they do in the path tracer, the light tracer and SPPM — and
//! each vertex keeps the walk as it arrived there (throughput, class and edit state), with the
//! area densities of being sampled in its walk's direction (`pdf_fwd`) and in the opposite one
//! (`pdf_rev`) for the MIS weights.

use super::super::PathSettings;
use super::super::walk::{Next, SubPath};
use crate::bsdf::{Bsdf, Mode};
use crate::camera::PerspectiveCamera;
use crate::interaction::SurfaceInteraction;
use crate::layers::{EYE, Layers, light_token};
use crate::scene::RenderScene;
use arrayvec::ArrayVec;
use pathspace_edit::FrameEdits;
use pathspace_math::ray::spawn_ray;
use pathspace_math::{Pcg32, Ray, Rgb, Vec2, Vec3};
use pathspace_paths::Token;
use pathspace_scene::LobeKind;

/// Most vertices of one sub-path (the camera or light vertex included).
pub const MAX_VERTICES: usize = 32;

/// A sub-path: its vertices, first the camera or the light.
pub type Vertices<'a> = ArrayVec<PathVertex<'a>, MAX_VERTICES>;

/// What a vertex is.
#[derive(Clone, Copy)]
pub enum VertexKind {
    /// The pinhole.
    Camera,
    /// A point on light `index` (of the scene's light set).
    Light {
        /// The light.
        index: usize,
    },
    /// A surface the walk scattered at (or ended on).
    Surface {
        /// Geometry.
        si: SurfaceInteraction,
        /// Its BSDF.
        bsdf: Bsdf,
    },
}

/// One vertex of a camera or light sub-path.
#[derive(Clone, Copy)]
pub struct PathVertex<'a> {
    /// What it is.
    pub kind: VertexKind,
    /// Position.
    pub p: Vec3,
    /// Geometric normal (zero for points: the pinhole, point and spot lights).
    pub ng: Vec3,
    /// The walk as it arrived here (throughput β, class and edit state before this vertex).
    pub walk: SubPath<'a>,
    /// Area density of this vertex sampled from its predecessor in its walk's direction.
    pub pdf_fwd: f32,
    /// Area density of this vertex sampled from its successor, in the opposite direction.
    pub pdf_rev: f32,
    /// The walk scattered here by a delta lobe.
    pub delta: bool,
    /// Token of the lobe the walk scattered by (the eye's or the light's for the first vertex).
    pub token: Token,
    /// Some retarget of the walk's side applied at this vertex (identity maps included).
    pub touched: bool,
}

impl<'a> PathVertex<'a> {
    /// The surface, when the vertex is one.
    #[inline]
    pub fn surface(&self) -> Option<(&SurfaceInteraction, &Bsdf)> {
        match &self.kind {
            VertexKind::Surface { si, bsdf } => Some((si, bsdf)),
            _ => None,
        }
    }

    /// Whether a connection can end here: the camera, a light, or a surface with a non-delta
    /// lobe (pbrt-v4 `Vertex::IsConnectible`).
    #[inline]
    pub fn connectible(&self) -> bool {
        match &self.kind {
            VertexKind::Surface { bsdf, .. } => bsdf.has_smooth(),
            _ => true,
        }
    }

    /// Solid-angle density → area density at `to` (pbrt-v4 `Vertex::ConvertDensity`): the
    /// cosine at `to`'s geometric normal (1 for points) over the squared distance.
    #[inline]
    pub fn to_area(&self, pdf: f32, to: &PathVertex) -> f32 {
        area_density(pdf, self.p, to.p, to.ng)
    }

    /// Area density at `next` of sampling it from this vertex, reached from `prev` (pbrt-v4
    /// `Vertex::Pdf`): the BSDF's density at a surface, the emission density of a light, the
    /// camera's of its rays.
    pub fn pdf(
        &self,
        scene: &RenderScene,
        camera: &PerspectiveCamera,
        prev: Option<&PathVertex>,
        next: &PathVertex,
    ) -> f32 {
        let Some(wn) = (next.p - self.p).try_normalize() else {
            return 0.0;
        };
        let pdf = match &self.kind {
            VertexKind::Camera => camera.pdf_dir(wn),
            VertexKind::Light { index } => {
                let light = &scene.lights.lights[*index];
                light.pdf_le(facing(self.ng, wn), wn).1
            }
            VertexKind::Surface { si, bsdf } => {
                let Some(wp) = prev.and_then(|p| (p.p - self.p).try_normalize()) else {
                    return 0.0;
                };
                bsdf.pdf(si.to_local(wp), si.to_local(wn))
            }
        };
        self.to_area(pdf, next)
    }
}

/// Area density of choosing a point of light `index` as the origin of a light path (pbrt-v4
/// `Vertex::PdfLightOrigin`): light selection times the position density.
pub fn light_origin_pdf(scene: &RenderScene, index: usize) -> f32 {
    let l = &scene.lights;
    l.pmf(index) * l.lights[index].pdf_le(Vec3::Z, Vec3::Z).0
}

/// `n` turned to face `w` (emission densities are taken on the side light leaves by).
#[inline]
pub fn facing(n: Vec3, w: Vec3) -> Vec3 {
    if n.dot(w) < 0.0 { -n } else { n }
}

/// Solid-angle density at `from` → area density at `to` (normal `n`, zero for points).
#[inline]
pub fn area_density(pdf: f32, from: Vec3, to: Vec3, n: Vec3) -> f32 {
    let d = to - from;
    let d2 = d.length_squared();
    if d2 == 0.0 {
        return 0.0;
    }
    let cos = if n == Vec3::ZERO {
        1.0
    } else {
        (n.dot(d) / d2.sqrt()).abs()
    };
    pdf * cos / d2
}

/// The camera sub-path through raster position `p`: the pinhole, then up to `max_depth`
/// surface vertices.
#[allow(clippy::too_many_arguments)]
pub fn camera_subpath<'a>(
    scene: &'a RenderScene,
    camera: &PerspectiveCamera,
    p: Vec2,
    settings: PathSettings,
    rng: &mut Pcg32,
    layers: Option<&'a Layers>,
    edits: Option<&'a FrameEdits>,
    path: &mut Vertices<'a>,
) -> Option<Escaped<'a>> {
    let ray = camera.generate_ray(p);
    let walk = SubPath::eye(scene, ray.o, layers, edits);
    path.push(PathVertex {
        kind: VertexKind::Camera,
        p: camera.position(),
        ng: Vec3::ZERO,
        walk,
        pdf_fwd: 1.0,
        pdf_rev: 0.0,
        delta: false,
        token: EYE,
        touched: false,
    });
    let max = settings
        .max_depth
        .map_or(MAX_VERTICES, |m| (m as usize + 1).min(MAX_VERTICES));
    extend(
        scene,
        walk,
        ray,
        camera.pdf_dir(ray.d),
        settings.rr_depth,
        max,
        rng,
        path,
    )
}

/// A camera path's last ray, which left the scene (environment lights see it).
#[derive(Clone, Copy)]
pub struct Escaped<'a> {
    /// The walk after its last vertex scattered.
    pub walk: SubPath<'a>,
    /// The ray.
    pub ray: Ray,
    /// Solid-angle density of its direction (0 after a delta lobe).
    pub pdf: f32,
}

/// Where a light sub-path starts.
#[derive(Clone, Copy, Debug)]
pub struct LightOrigin {
    /// The light's index.
    pub index: usize,
    /// Power the path carries: emitted radiance (or intensity) over the densities of its
    /// position, direction and light choice.
    pub power: Rgb,
    /// Weight of connecting the light's own point to the camera, per unit of importance and of
    /// [`crate::light::RenderLight::le_towards`], over the light choice.
    pub positional: Rgb,
}

/// The light sub-path: a light point, then up to `max_depth − 1` surface vertices (one
/// segment is left for the connection to the camera). Lights at infinity start none: BDPT
/// reaches them from the eye only (`None`).
#[allow(clippy::too_many_arguments)]
pub fn light_subpath<'a>(
    scene: &'a RenderScene,
    settings: PathSettings,
    rng: &mut Pcg32,
    layers: Option<&'a Layers>,
    edits: Option<&'a FrameEdits>,
    path: &mut Vertices<'a>,
) -> Option<LightOrigin> {
    let lights = &scene.lights;
    if lights.is_empty() {
        return None;
    }
    let (index, pmf, _) = lights.select(rng.next_f32());
    let light = &lights.lights[index];
    let (u1, u2) = (rng.next_2d(), rng.next_2d());
    let e = light.sample_le(u1, u2, scene.center, scene.radius)?;
    if light.is_infinite() {
        return None;
    }
    let object = lights.objects[index];
    let walk = SubPath::from_light(scene, object, (e.p, e.n), layers, edits);
    let (pdf_pos, pdf_dir) = light.pdf_le(e.n, e.d);
    path.push(PathVertex {
        kind: VertexKind::Light { index },
        p: e.p,
        ng: e.n,
        walk,
        pdf_fwd: pmf * pdf_pos,
        pdf_rev: 0.0,
        delta: false,
        token: light_token(object),
        touched: false,
    });
    let max = settings
        .max_depth
        .map_or(MAX_VERTICES, |m| (m as usize).min(MAX_VERTICES));
    let ray = if e.n == Vec3::ZERO {
        Ray::new(e.p, e.d)
    } else {
        spawn_ray(e.p, e.n, e.d)
    };
    extend(scene, walk, ray, pdf_dir, settings.rr_depth, max, rng, path);
    (e.weight != Rgb::ZERO).then_some(LightOrigin {
        index,
        power: e.weight / pmf,
        positional: e.positional / pmf,
    })
}

/// Walk on from the last vertex of `path` along `ray` (sampled with solid-angle density
/// `pdf_dir`) until the walk ends or `path` has `max` vertices (pbrt-v4 `RandomWalk`).
#[allow(clippy::too_many_arguments)]
fn extend<'a>(
    scene: &'a RenderScene,
    mut walk: SubPath<'a>,
    mut ray: Ray,
    mut pdf_dir: f32,
    rr_depth: u32,
    max: usize,
    rng: &mut Pcg32,
    path: &mut Vertices<'a>,
) -> Option<Escaped<'a>> {
    while path.len() < max {
        let v = match walk.next(scene, &ray, rng) {
            Next::Hit(v) => v,
            Next::Miss => {
                return Some(Escaped {
                    walk,
                    ray,
                    pdf: pdf_dir,
                });
            }
            Next::Lost => return None,
        };
        let (si, bsdf) = (v.si, v.bsdf);
        let prev = path.last().map_or(ray.o, |p| p.p);
        // A moved vertex keeps the density of the direction that was sampled: only the
        // strategies that sample it in this walk's direction count it (see `mis`), and for
        // them it is a common factor.
        let pdf_fwd = area_density(pdf_dir, prev, si.p, si.ng);
        // The vertex keeps the walk after `next`: β with the shadow links' pass-through weight,
        // the proxy picks made along the segment, the automata before this vertex's token.
        path.push(PathVertex {
            kind: VertexKind::Surface { si, bsdf },
            p: si.p,
            ng: si.ng,
            walk,
            pdf_fwd,
            pdf_rev: 0.0,
            delta: false,
            token: EYE,
            touched: v.touched,
        });
        if path.len() == max {
            return None;
        }
        let s = walk.scatter(&si, &bsdf, rng)?;
        let n = path.len();
        let mut pdf_rev = bsdf.pdf(si.to_local(s.wi), si.to_local(si.wo));
        let delta = s.lobe.kind == LobeKind::Specular;
        pdf_dir = s.pdf;
        if delta {
            // pbrt-v4: a delta lobe's densities are not comparable with the others'; the MIS
            // weights skip the strategies that would connect here.
            pdf_dir = 0.0;
            pdf_rev = 0.0;
        }
        let here = path[n - 1];
        path[n - 1].delta = delta;
        path[n - 1].token = s.token;
        path[n - 2].pdf_rev = here.to_area(pdf_rev, &path[n - 2]);
        ray = s.ray;
        if !walk.roulette(rng, rr_depth) {
            return None;
        }
    }
    None
}

/// The BSDF value f·|cos θi| at surface vertex `v` between directions `wo` and `wi` (world)
/// per lobe, in `mode`; importance also takes the adjoint correction for shading normals
/// (Veach eq. 5.19), as the light tracer's camera connections do.
#[inline]
pub fn eval_lobes(
    si: &SurfaceInteraction,
    bsdf: &Bsdf,
    wo: Vec3,
    wi: Vec3,
    mode: Mode,
) -> crate::bsdf::LobeValues {
    let mut f = bsdf.eval_lobes(si.to_local(wo), si.to_local(wi), mode);
    if mode == Mode::Importance {
        let c = super::super::walk::shading_correction(wo, wi, si.frame.n, si.ng);
        for v in &mut f.f {
            *v *= c;
        }
    }
    f
}
