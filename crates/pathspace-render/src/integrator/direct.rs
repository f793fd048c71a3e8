//! Next-event estimation: one light sample at a surface point, weighted by multiple importance
//! sampling against BSDF sampling (Veach thesis §9.2, power heuristic). Shared by the
//! integrators that build paths from the camera.

use crate::bsdf::{Bsdf, Mode};
use crate::interaction::SurfaceInteraction;
use crate::scene::RenderScene;
use pathspace_math::ray::spawn_ray_to;
use pathspace_math::sampling::power_heuristic;
use pathspace_math::{Pcg32, Rgb, Vec3};

/// Unoccluded direct light reaching `si` and scattered towards `si.wo`, MIS-weighted.
#[inline]
pub fn sample_direct(
    scene: &RenderScene,
    si: &SurfaceInteraction,
    bsdf: &Bsdf,
    wo: Vec3,
    rng: &mut Pcg32,
) -> Rgb {
    let lights = &scene.lights;
    let (li, pmf, _) = lights.select(rng.next_f32());
    let u = rng.next_2d();
    let light = &lights.lights[li];
    let Some(ls) = light.sample_li(si.p, u, scene.radius) else {
        return Rgb::ZERO;
    };
    let wi = si.to_local(ls.wi);
    let f = bsdf.eval(wo, wi, Mode::Radiance);
    if f == Rgb::ZERO {
        return Rgb::ZERO;
    }
    let shadow = if ls.infinite {
        let mut r = spawn_ray_to(si.p, si.ng, ls.p);
        r.t_max = f32::INFINITY;
        r
    } else {
        spawn_ray_to(si.p, si.ng, ls.p)
    };
    if scene.occluded(&shadow) {
        return Rgb::ZERO;
    }
    let light_pdf = pmf * ls.pdf;
    let w = if ls.delta {
        1.0
    } else {
        power_heuristic(light_pdf, bsdf.pdf(wo, wi))
    };
    f * ls.li * (w / light_pdf)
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
