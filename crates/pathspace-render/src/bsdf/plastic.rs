//! Plastics: a diffuse base under a dielectric coat, smooth (`plastic`, D^R + S^R) or rough
//! (`roughplastic`, D^R + G^R), after Mitsuba 3. The base's internal scattering is accounted
//! for with the diffuse Fresnel reflectance `fdr_int`.
//!
//! | parameter              | type    | default       | meaning                        |
//! |------------------------|---------|---------------|--------------------------------|
//! | `diffuse_reflectance`  | texture | 0.5           | base albedo                    |
//! | `specular_reflectance` | texture | 1             | multiplier on the coat         |
//! | `int_ior`, `ext_ior`   |         | polypropylene, air | coat IOR                  |
//! | `nonlinear`            | boolean | false         | albedo-dependent internal scattering |
//! | `distribution`, `alpha`|         | beckmann, 0.1 | rough only                     |
//!
//! Departure from Mitsuba: `roughplastic` uses the smooth-interface Fresnel transmittance for
//! the base (as `plastic` does) where Mitsuba 3 tabulates a rough one; at the usual roughness
//! the difference is far below a percent of the diffuse term.

use super::fresnel::{fresnel_dielectric_inv, reflect, reflect_about};
use super::microfacet::Microfacet;
use pathspace_math::sampling::{square_to_cosine_hemisphere, square_to_cosine_hemisphere_pdf};
use pathspace_math::{INV_PI, Rgb, Vec2, Vec3};

/// Evaluated parameters of a plastic at one point.
#[derive(Clone, Copy, Debug)]
pub struct Plastic {
    /// The base's albedo with its internal scattering: diffuse / (1 − `fdr_int`), or
    /// diffuse / (1 − diffuse · `fdr_int`) per channel with Mitsuba's `nonlinear` (the
    /// same at every evaluation, so kept instead of the diffuse reflectance).
    pub base_albedo: Rgb,
    /// Coat multiplier.
    pub specular: Rgb,
    /// Coat IOR (int/ext).
    pub eta: f32,
    /// 1 / `eta`.
    inv_eta: f32,
    /// Diffuse Fresnel reflectance seen from inside the coat.
    pub fdr_int: f32,
    /// Probability weight of sampling the coat.
    pub specular_weight: f32,
    /// `Some` for `roughplastic`.
    pub rough: Option<Microfacet>,
}

impl Plastic {
    /// A plastic with base albedo `diffuse` (`rough`: `Some` for `roughplastic`).
    pub fn new(
        diffuse: Rgb,
        specular: Rgb,
        eta: f32,
        fdr_int: f32,
        specular_weight: f32,
        nonlinear: bool,
        rough: Option<Microfacet>,
    ) -> Self {
        let base_albedo = if nonlinear {
            diffuse / (Rgb::ONE - diffuse * fdr_int)
        } else {
            diffuse / (1.0 - fdr_int)
        };
        Self {
            base_albedo,
            specular,
            eta,
            inv_eta: 1.0 / eta,
            fdr_int,
            specular_weight,
            rough,
        }
    }

    /// Dielectric Fresnel reflectance of the coat at `cos_theta`.
    #[inline]
    fn fresnel(&self, cos_theta: f32) -> f32 {
        fresnel_dielectric_inv(cos_theta, self.eta, self.inv_eta).0
    }

    fn base(&self, wo: Vec3, wi: Vec3) -> Rgb {
        let t_o = 1.0 - self.fresnel(wo.z);
        let t_i = 1.0 - self.fresnel(wi.z);
        self.base_albedo * (INV_PI * wi.z * t_o * t_i / (self.eta * self.eta))
    }

    /// Probability of sampling the coat given `wo`.
    fn coat_probability(&self, wo: Vec3) -> f32 {
        let f = self.fresnel(wo.z);
        let ps = f * self.specular_weight;
        let pd = (1.0 - f) * (1.0 - self.specular_weight);
        if ps + pd > 0.0 { ps / (ps + pd) } else { 0.0 }
    }

    /// (base, coat) values of f · cos θi; the smooth coat is a delta and evaluates to zero.
    pub fn eval_lobes(&self, wo: Vec3, wi: Vec3) -> (Rgb, Rgb) {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return (Rgb::ZERO, Rgb::ZERO);
        }
        let coat = match &self.rough {
            None => Rgb::ZERO,
            Some(mf) => {
                let h = (wo + wi).normalize();
                let d = mf.d(h);
                let f = self.fresnel(wo.dot(h));
                self.specular * (f * d * mf.g(wo, wi, h) / (4.0 * wo.z))
            }
        };
        (self.base(wo, wi), coat)
    }

    /// Pdf of `wi` (non-delta parts).
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let ps = self.coat_probability(wo);
        let mut pdf = (1.0 - ps) * square_to_cosine_hemisphere_pdf(wi);
        if let Some(mf) = &self.rough {
            let h = (wo + wi).normalize();
            pdf += ps * mf.pdf(wo, h) / (4.0 * wi.dot(h));
        }
        pdf
    }

    /// Sample: returns (wi, coat chosen?) or, for the smooth coat, the delta weight too.
    pub fn sample(&self, wo: Vec3, u1: f32, u2: Vec2) -> Option<PlasticSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let ps = self.coat_probability(wo);
        if u1 < ps {
            match &self.rough {
                None => {
                    let f = self.fresnel(wo.z);
                    Some(PlasticSample::SmoothCoat {
                        wi: reflect(wo),
                        weight: self.specular * (f / ps),
                        pdf: ps,
                    })
                }
                Some(mf) => {
                    let wi = reflect_about(wo, mf.sample(wo, u2).0);
                    (wi.z > 0.0).then_some(PlasticSample::Coat(wi))
                }
            }
        } else {
            let wi = square_to_cosine_hemisphere(u2);
            (wi.z > 0.0).then_some(PlasticSample::Base(wi))
        }
    }
}

/// Outcome of [`Plastic::sample`].
pub enum PlasticSample {
    /// The diffuse base was sampled.
    Base(Vec3),
    /// The rough coat was sampled.
    Coat(Vec3),
    /// The smooth coat's mirror direction, with its weight and discrete probability.
    SmoothCoat {
        /// Direction.
        wi: Vec3,
        /// f cos / pdf.
        weight: Rgb,
        /// Probability of choosing the coat.
        pdf: f32,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plastic_base_albedo_follows_mitsuba() {
        let d = Rgb::new(0.6, 0.2, 0.0);
        let linear = Plastic::new(d, Rgb::ONE, 1.5, 0.4, 0.5, false, None);
        // d / (1 − F_dr,int): 0.6 / 0.6, 0.2 / 0.6, 0.
        let want = [1.0, 1.0 / 3.0, 0.0];
        for (got, want) in linear.base_albedo.to_array().into_iter().zip(want) {
            assert!((got - want).abs() < 1e-6, "{got} against {want}");
        }
        let nonlinear = Plastic::new(d, Rgb::ONE, 1.5, 0.4, 0.5, true, None);
        // d / (1 − d F_dr,int), per channel: 0.6 / 0.76, 0.2 / 0.92, 0.
        let want = [0.6 / 0.76, 0.2 / 0.92, 0.0];
        for (got, want) in nonlinear.base_albedo.to_array().into_iter().zip(want) {
            assert!((got - want).abs() < 1e-6, "{got} against {want}");
        }
        assert_eq!(linear.inv_eta, 1.0 / 1.5);
    }
}
