//! Lambertian reflection (Mitsuba `diffuse`), one lobe D^R.
//!
//! | parameter     | type    | default | meaning |
//! |---------------|---------|---------|---------|
//! | `reflectance` | texture | 0.5     | albedo  |

use pathspace_math::sampling::{square_to_cosine_hemisphere, square_to_cosine_hemisphere_pdf};
use pathspace_math::{INV_PI, Rgb, Vec2, Vec3};

/// f · cos θi; zero unless both directions are above the surface (one-sided, as Mitsuba).
#[inline]
pub fn eval(r: Rgb, wo: Vec3, wi: Vec3) -> Rgb {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        Rgb::ZERO
    } else {
        r * (INV_PI * wi.z)
    }
}

/// Cosine-weighted pdf.
#[inline]
pub fn pdf(wo: Vec3, wi: Vec3) -> f32 {
    if wo.z <= 0.0 {
        0.0
    } else {
        square_to_cosine_hemisphere_pdf(wi)
    }
}

/// Sample a direction; returns (wi, weight = f cos / pdf, pdf).
#[inline]
pub fn sample(r: Rgb, wo: Vec3, u: Vec2) -> Option<(Vec3, Rgb, f32)> {
    if wo.z <= 0.0 {
        return None;
    }
    let wi = square_to_cosine_hemisphere(u);
    let pdf = square_to_cosine_hemisphere_pdf(wi);
    (pdf > 0.0).then_some((wi, r, pdf))
}
