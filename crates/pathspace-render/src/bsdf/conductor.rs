//! Conductors: smooth (`conductor`, S^R) and rough (`roughconductor`, G^R, Walter et al. 2007).
//!
//! | parameter              | type         | default    | meaning                         |
//! |------------------------|--------------|------------|---------------------------------|
//! | `material`             | string       | `none`     | named metal (`none` = mirror)   |
//! | `eta`, `k`             | rgb          | from table | complex index of refraction     |
//! | `specular_reflectance` | texture      | 1          | multiplier on Fresnel           |
//! | `distribution`         | string       | beckmann   | rough only: beckmann or ggx     |
//! | `alpha`, `alpha_u/v`   | float        | 0.1        | rough only: roughness           |

use super::fresnel::{fresnel_conductor, reflect, reflect_about};
use super::microfacet::Microfacet;
use pathspace_math::{Rgb, Vec2, Vec3};

/// Smooth conductor: sample the mirror direction; returns (wi, weight).
#[inline]
pub fn sample_smooth(eta: Rgb, k: Rgb, spec: Rgb, wo: Vec3) -> Option<(Vec3, Rgb)> {
    (wo.z > 0.0).then(|| (reflect(wo), spec * fresnel_conductor(wo.z, eta, k)))
}

/// Rough conductor f · cos θi.
#[inline]
pub fn eval_rough(mf: &Microfacet, eta: Rgb, k: Rgb, spec: Rgb, wo: Vec3, wi: Vec3) -> Rgb {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return Rgb::ZERO;
    }
    let h = (wo + wi).normalize();
    let d = mf.d(h);
    if d == 0.0 {
        return Rgb::ZERO;
    }
    let f = fresnel_conductor(wo.dot(h), eta, k);
    spec * f * (d * mf.g(wo, wi, h) / (4.0 * wo.z))
}

/// Rough conductor pdf of `wi`.
#[inline]
pub fn pdf_rough(mf: &Microfacet, wo: Vec3, wi: Vec3) -> f32 {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return 0.0;
    }
    let h = (wo + wi).normalize();
    mf.pdf(wo, h) / (4.0 * wi.dot(h))
}

/// Rough conductor sampling; returns wi.
#[inline]
pub fn sample_rough(mf: &Microfacet, wo: Vec3, u: Vec2) -> Option<Vec3> {
    if wo.z <= 0.0 {
        return None;
    }
    let (m, _) = mf.sample(wo, u);
    let wi = reflect_about(wo, m);
    (wi.z > 0.0).then_some(wi)
}
