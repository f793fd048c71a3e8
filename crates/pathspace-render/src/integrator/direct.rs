//! Next-event estimation: one light sample at a surface point, weighted by multiple importance
//! sampling against BSDF sampling (Veach thesis §9.2, power heuristic). Shared by the
//! integrators that build paths from the camera.

use crate::bsdf::{Bsdf, LobeValues, Mode};
use crate::interaction::SurfaceInteraction;
use crate::scene::RenderScene;
use pathspace_math::ray::spawn_ray_to;
use pathspace_math::sampling::power_heuristic;
use pathspace_math::{Pcg32, Rgb, Vec3};

/// An unoccluded light sample: per-lobe BSDF values and the MIS-weighted incident radiance
/// over the pdf; the contribution of lobe k is `f.f[k] * li`.
#[derive(Clone, Copy, Debug)]
pub struct DirectLight {
    /// f · |cos θi| per lobe.
    pub f: LobeValues,
    /// Li · w / pdf.
    pub li: Rgb,
    /// Li / pdf: the sample without its MIS weight (where no other strategy finds the path).
    pub li_full: Rgb,
    /// Which light.
    pub light: usize,
    /// World direction to the light.
    pub wi: Vec3,
}

impl DirectLight {
    /// The whole contribution (before the path throughput).
    #[inline]
    pub fn total(&self) -> Rgb {
        self.f.total() * self.li
    }
}

/// Sample one light at `si`: the unoccluded light sample and its shadow ray (the caller tests
/// visibility: proxies and shadow links decide what blocks it); `mis` weights against BSDF
/// sampling (off when nothing else estimates direct light, as in SPPM's eye pass).
#[inline(always)]
pub fn sample_light_ray(
    scene: &RenderScene,
    si: &SurfaceInteraction,
    bsdf: &Bsdf,
    wo: Vec3,
    rng: &mut Pcg32,
    mis: bool,
) -> Option<(DirectLight, pathspace_math::Ray)> {
    let lights = &scene.lights;
    let (li, pmf, _) = lights.select(rng.next_f32());
    let u = rng.next_2d();
    let ls = lights.lights[li].sample_li(si.p, u, scene.radius)?;
    let wi = si.to_local(ls.wi);
    let f = bsdf.eval_lobes(wo, wi, Mode::Radiance);
    if f.total() == Rgb::ZERO {
        return None;
    }
    let mut shadow = spawn_ray_to(si.p, si.ng, ls.p);
    if ls.infinite {
        shadow.t_max = f32::INFINITY;
    }
    let light_pdf = pmf * ls.pdf;
    let w = if ls.delta || !mis {
        1.0
    } else {
        power_heuristic(light_pdf, bsdf.pdf(wo, wi))
    };
    let d = DirectLight {
        f,
        li: ls.li * (w / light_pdf),
        li_full: ls.li / light_pdf,
        light: li,
        wi: ls.wi,
    };
    Some((d, shadow))
}

/// MIS weight of emission found by BSDF sampling from `prev` with density `bsdf_pdf`.
#[inline]
pub fn emission_weight(
    scene: &RenderScene,
    light: usize,
    prev: Vec3,
    bsdf_pdf: f32,
    p: Vec3,
    n: Vec3,
) -> f32 {
    let l = &scene.lights;
    let light_pdf = l.pmf(light) * l.lights[light].pdf_li(prev, p, n);
    power_heuristic(bsdf_pdf, light_pdf)
}
