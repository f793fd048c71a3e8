//! Fresnel equations for dielectrics and conductors (Mitsuba 3 `fresnel.h`, unpolarised).

use pathspace_math::{Rgb, Vec3, safe_sqrt, sqr};

/// Dielectric Fresnel reflectance for `cos_theta_i` (signed: negative = arriving from inside)
/// and relative IOR `eta` = int/ext. Returns (R, cos_theta_t (signed), eta_it, eta_ti).
#[inline]
pub fn fresnel_dielectric(cos_theta_i: f32, eta: f32) -> (f32, f32, f32, f32) {
    fresnel_dielectric_inv(cos_theta_i, eta, 1.0 / eta)
}

/// [`fresnel_dielectric`] with `inv_eta` = 1 / `eta` given (a BSDF that keeps it saves a
/// division per evaluation).
#[inline]
pub fn fresnel_dielectric_inv(cos_theta_i: f32, eta: f32, inv_eta: f32) -> (f32, f32, f32, f32) {
    let outside = cos_theta_i >= 0.0;
    let (eta_it, eta_ti) = if outside {
        (eta, inv_eta)
    } else {
        (inv_eta, eta)
    };
    let cos_theta_t_sqr = 1.0 - sqr(eta_ti) * (1.0 - sqr(cos_theta_i));
    let ci = cos_theta_i.abs();
    let ct = safe_sqrt(cos_theta_t_sqr);
    let r = if eta == 1.0 {
        0.0
    } else if ci == 0.0 || cos_theta_t_sqr <= 0.0 {
        1.0
    } else {
        let a_s = (ci - eta_it * ct) / (ci + eta_it * ct);
        let a_p = (ct - eta_it * ci) / (ct + eta_it * ci);
        0.5 * (sqr(a_s) + sqr(a_p))
    };
    let cos_theta_t = if outside { -ct } else { ct };
    (r, cos_theta_t, eta_it, eta_ti)
}

/// Conductor Fresnel reflectance per channel for complex IOR `eta + i k` (Mitsuba 3).
#[inline]
pub fn fresnel_conductor(cos_theta_i: f32, eta: Rgb, k: Rgb) -> Rgb {
    let c2 = sqr(cos_theta_i);
    let s2 = 1.0 - c2;
    let s4 = sqr(s2);
    let ch = |er: f32, ei: f32| {
        let temp1 = er * er - ei * ei - s2;
        let a2pb2 = safe_sqrt(temp1 * temp1 + 4.0 * ei * ei * er * er);
        let a = safe_sqrt(0.5 * (a2pb2 + temp1));
        let term1 = a2pb2 + c2;
        let term2 = 2.0 * cos_theta_i * a;
        let rs = (term1 - term2) / (term1 + term2);
        let term3 = a2pb2 * c2 + s4;
        let term4 = term2 * s2;
        let rp = rs * (term3 - term4) / (term3 + term4);
        0.5 * (rs + rp)
    };
    Rgb::new(ch(eta.x, k.x), ch(eta.y, k.y), ch(eta.z, k.z))
}

/// Hemispherical average of dielectric Fresnel reflectance, ∫ F(μ) 2μ dμ, for light arriving
/// from the side where the relative IOR is `eta` (integrated numerically; Mitsuba uses a fit).
pub fn fresnel_diffuse_reflectance(eta: f32) -> f32 {
    let n = 4096;
    let mut sum = 0.0f64;
    for i in 0..n {
        let mu = (i as f32 + 0.5) / n as f32;
        sum += (fresnel_dielectric(mu, eta).0 * 2.0 * mu) as f64;
    }
    (sum / n as f64) as f32
}

/// Mirror reflection about +z in the local frame.
#[inline]
pub fn reflect(w: Vec3) -> Vec3 {
    Vec3::new(-w.x, -w.y, w.z)
}

/// Mirror reflection about the microfacet normal `m`.
#[inline]
pub fn reflect_about(w: Vec3, m: Vec3) -> Vec3 {
    2.0 * w.dot(m) * m - w
}

/// Refraction about `m` given Mitsuba's signed `cos_theta_t` and `eta_ti`.
#[inline]
pub fn refract_about(w: Vec3, m: Vec3, cos_theta_t: f32, eta_ti: f32) -> Vec3 {
    m * (w.dot(m) * eta_ti + cos_theta_t) - w * eta_ti
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dielectric_fresnel_known_values() {
        // Normal incidence: ((n-1)/(n+1))^2.
        let (r, ct, ..) = fresnel_dielectric(1.0, 1.5);
        assert!((r - 0.04).abs() < 1e-6 && (ct + 1.0).abs() < 1e-6);
        // Total internal reflection from inside glass beyond the critical angle (41.8°).
        assert_eq!(fresnel_dielectric(-0.5, 1.5).0, 1.0);
        // Brewster's angle: p-polarised reflectance vanishes, R = Rs / 2.
        let tb = 1.5f32.atan();
        let r = fresnel_dielectric(tb.cos(), 1.5).0;
        let rs = ((tb.cos() - 1.5 * (1.0 - (tb.sin() / 1.5).powi(2)).sqrt())
            / (tb.cos() + 1.5 * (1.0 - (tb.sin() / 1.5).powi(2)).sqrt()))
        .powi(2);
        assert!((r - 0.5 * rs).abs() < 1e-5);
    }

    #[test]
    fn conductor_fresnel_limits() {
        // eta 0, k 1 is a perfect mirror; a conductor with k = 0 matches the dielectric.
        let r = fresnel_conductor(0.3, Rgb::ZERO, Rgb::ONE);
        assert!((r - Rgb::ONE).abs().max_element() < 1e-5);
        let r = fresnel_conductor(0.6, Rgb::splat(1.5), Rgb::ZERO);
        assert!((r.x - fresnel_dielectric(0.6, 1.5).0).abs() < 1e-5);
    }

    #[test]
    fn diffuse_fresnel_reflectance_values() {
        // Known values: external ≈ 0.092 and internal ≈ 0.596 for eta = 1.5.
        assert!((fresnel_diffuse_reflectance(1.5) - 0.0918).abs() < 2e-3);
        assert!((fresnel_diffuse_reflectance(1.0 / 1.5) - 0.5963).abs() < 2e-3);
    }
}
