//! Dielectric interfaces: smooth (`dielectric`, S^R + S^T), thin sheets (`thindielectric`)
//! and rough (`roughdielectric`, G^R + G^T, Walter et al. 2007). Two-sided.
//!
//! | parameter                | type    | default  | meaning                           |
//! |--------------------------|---------|----------|-----------------------------------|
//! | `int_ior`, `ext_ior`     | float/string | bk7, air | interior / exterior IOR       |
//! | `specular_reflectance`   | texture | 1        | multiplier on reflection          |
//! | `specular_transmittance` | texture | 1        | multiplier on transmission        |
//! | `distribution`, `alpha`  |         | beckmann, 0.1 | rough only                   |
//!
//! Radiance carried through a refraction is scaled by η² (Veach thesis §5.2); importance is not.

use super::fresnel::{fresnel_dielectric, reflect, reflect_about, refract_about};
use super::microfacet::Microfacet;
use super::{Mode, Reflected};
use pathspace_math::{Rgb, Vec2, Vec3, sqr};

/// Smooth interface: sample reflection with probability F, else refraction.
/// Returns (wi, weight, pdf of the chosen lobe, eta of the sample, transmitted?).
#[inline]
pub fn sample_smooth(
    eta: f32,
    r: Rgb,
    t: Rgb,
    wo: Vec3,
    u: f32,
    mode: Mode,
) -> (Vec3, Rgb, f32, f32, bool) {
    let (f, cos_t, eta_it, eta_ti) = fresnel_dielectric(wo.z, eta);
    if u < f {
        (reflect(wo), r, f, 1.0, false)
    } else {
        let wi = Vec3::new(-eta_ti * wo.x, -eta_ti * wo.y, cos_t);
        let scale = if mode == Mode::Radiance {
            sqr(eta_ti)
        } else {
            1.0
        };
        (wi, t * scale, 1.0 - f, eta_it, true)
    }
}

/// Thin sheet: reflectance including inter-reflections inside the sheet (Mitsuba).
#[inline]
pub fn thin_reflectance(eta: f32, cos_theta: f32) -> f32 {
    let mut r = fresnel_dielectric(cos_theta.abs(), eta).0;
    let t = 1.0 - r;
    if r < 1.0 {
        r += t * t * r / (1.0 - r * r);
    }
    r
}

/// Thin sheet: reflect with probability R, else pass straight through.
#[inline]
pub fn sample_thin(eta: f32, r: Rgb, t: Rgb, wo: Vec3, u: f32) -> (Vec3, Rgb, f32, bool) {
    let rr = thin_reflectance(eta, wo.z);
    if u < rr {
        (reflect(wo), r, rr, false)
    } else {
        (-wo, t, 1.0 - rr, true)
    }
}

struct Geometry {
    m: Vec3,
    reflect: bool,
    eta_path: f32,
}

/// Half vector of a rough interface configuration (generalised for refraction, Walter eq. 16).
#[inline]
fn half_vector(eta: f32, wo: Vec3, wi: Vec3) -> Option<Geometry> {
    if wo.z == 0.0 || wi.z == 0.0 {
        return None;
    }
    let reflect = wo.z * wi.z > 0.0;
    let eta_path = if wo.z > 0.0 { eta } else { 1.0 / eta };
    let m = (wo + wi * if reflect { 1.0 } else { eta_path }).try_normalize()?;
    let m = m * m.z.signum();
    if wo.dot(m) * wo.z <= 0.0 || wi.dot(m) * wi.z <= 0.0 {
        return None;
    }
    Some(Geometry {
        m,
        reflect,
        eta_path,
    })
}

/// Rough interface f · |cos θi|, split into reflection and transmission.
#[inline]
pub fn eval_rough(
    mf: &Microfacet,
    eta: f32,
    r: Rgb,
    t: Rgb,
    wo: Vec3,
    wi: Vec3,
    mode: Mode,
) -> Reflected {
    let Some(Geometry {
        m,
        reflect,
        eta_path,
    }) = half_vector(eta, wo, wi)
    else {
        return Reflected::None;
    };
    let d = mf.d(m);
    if d == 0.0 {
        return Reflected::None;
    }
    let f = fresnel_dielectric(wo.dot(m), eta).0;
    let g = mf.g(wo, wi, m);
    if reflect {
        Reflected::Reflection(r * (f * d * g / (4.0 * wo.z.abs())))
    } else {
        let scale = if mode == Mode::Radiance {
            1.0 / sqr(eta_path)
        } else {
            1.0
        };
        let (om, im) = (wo.dot(m), wi.dot(m));
        let v =
            scale * (1.0 - f) * d * g * sqr(eta_path) * om * im / (wo.z * sqr(om + eta_path * im));
        Reflected::Transmission(t * v.abs())
    }
}

/// Rough interface pdf of `wi`.
#[inline]
pub fn pdf_rough(mf: &Microfacet, eta: f32, wo: Vec3, wi: Vec3) -> f32 {
    let Some(Geometry {
        m,
        reflect,
        eta_path,
    }) = half_vector(eta, wo, wi)
    else {
        return 0.0;
    };
    let (om, im) = (wo.dot(m), wi.dot(m));
    let dm_dwi = if reflect {
        1.0 / (4.0 * im)
    } else {
        sqr(eta_path) * im / sqr(om + eta_path * im)
    };
    let f = fresnel_dielectric(om, eta).0;
    let prob = mf.pdf(wo * wo.z.signum(), m) * if reflect { f } else { 1.0 - f };
    (prob * dm_dwi).abs()
}

/// Rough interface sampling; returns (wi, transmitted?, eta of the sample).
#[inline]
pub fn sample_rough(
    mf: &Microfacet,
    eta: f32,
    wo: Vec3,
    u1: f32,
    u2: Vec2,
) -> Option<(Vec3, bool, f32)> {
    if wo.z == 0.0 {
        return None;
    }
    let (m, _) = mf.sample(wo * wo.z.signum(), u2);
    let (f, cos_t, eta_it, eta_ti) = fresnel_dielectric(wo.dot(m), eta);
    if u1 < f {
        let wi = reflect_about(wo, m);
        (wi.z * wo.z > 0.0).then_some((wi, false, 1.0))
    } else {
        let wi = refract_about(wo, m, cos_t, eta_ti);
        (wi.z * wo.z < 0.0).then_some((wi, true, eta_it))
    }
}
