//! The principled BSDF (Burley 2012, "Physically Based Shading at Disney"; Burley 2015,
//! "Extending the Disney BRDF to a BSDF with Integrated Subsurface Scattering") with the lobes,
//! weights and sampling rates of Mitsuba 3's `principled` plugin, so that its renders are a
//! reference. Parameters and their glTF mapping: `pathspace_scene::principled`.
//!
//! | lobe | weight | token |
//! |------|--------|-------|
//! | diffuse + retro-reflection | (1 − metallic)(1 − transmission) | `D^R` |
//! | specular reflection (GGX) | 1; Fresnel blends dielectric, tinted and metal (Schlick) | `G^R` |
//! | clearcoat (GTR1, Schlick F0 = 0.04) | clearcoat / 4 | `G^R` |
//! | specular transmission (GGX) | (1 − metallic) · transmission, tinted by √base | `G^T` |
//!
//! Not supported: sheen, flatness (fake subsurface), Mitsuba's sampling-rate parameters (fixed
//! at their defaults, 1). Departures: `specular_color` (glTF `KHR_materials_specular`)
//! multiplies the dielectric part of the specular Fresnel; a thin material (`thin`) transmits
//! by the mirror image of its specular reflection through the surface (no bending, η = 1 for
//! the path) and scatters alike from both sides; Mitsuba's `principledthin` is not modelled.

use super::fresnel::{fresnel_dielectric, reflect_about, refract_about};
use super::microfacet::Microfacet;
use super::{Lobe, Mode};
use pathspace_math::sampling::{square_to_cosine_hemisphere, square_to_cosine_hemisphere_pdf};
use pathspace_math::{INV_PI, PI, Rgb, Vec2, Vec3, safe_sqrt, sqr};
use pathspace_scene::{Distribution, Principled};

/// The principled BSDF's parameters evaluated at one surface point.
#[derive(Clone, Copy, Debug)]
pub struct PrincipledBsdf {
    /// Base colour.
    pub base: Rgb,
    /// Metallic blend.
    pub metallic: f32,
    /// Perceptual roughness (the retro-reflection term uses it).
    pub roughness: f32,
    /// Tint of the dielectric Fresnel towards the base hue.
    pub spec_tint: f32,
    /// Multiplier on the dielectric Fresnel.
    pub spec_color: Rgb,
    /// Transmission weight.
    pub transmission: f32,
    /// Clearcoat weight.
    pub clearcoat: f32,
    /// GTR1 roughness of the clearcoat.
    pub clearcoat_alpha: f32,
    /// Relative IOR.
    pub eta: f32,
    /// Thin-walled transmission.
    pub thin: bool,
    /// GGX distribution of the main specular lobes.
    pub mf: Microfacet,
}

/// Which lobe [`PrincipledBsdf::sample`] chose, with its direction.
pub struct PrincipledSample {
    /// Sampled direction.
    pub wi: Vec3,
    /// Lobe for the vertex's token.
    pub lobe: Lobe,
    /// Relative IOR crossed (1 for reflection and thin transmission).
    pub eta: f32,
}

/// Per-lobe values f · |cos θi| of one configuration.
pub struct PrincipledValues {
    /// Diffuse and retro-reflection (`D^R`).
    pub diffuse: Rgb,
    /// Specular reflection and clearcoat (`G^R`).
    pub glossy_reflection: Rgb,
    /// Specular transmission (`G^T`).
    pub transmission: Rgb,
}

/// Schlick's weight (1 − cos)⁵.
#[inline]
fn schlick_weight(cos: f32) -> f32 {
    let m = (1.0 - cos).clamp(0.0, 1.0);
    sqr(sqr(m)) * m
}

/// Schlick's Fresnel with normal reflectance `r0`, using the transmitted angle when light
/// arrives from the denser side (Mitsuba's `calc_schlick`).
#[inline]
fn schlick(r0: Rgb, cos_i: f32, eta: f32) -> Rgb {
    let (eta_it, eta_ti) = if cos_i >= 0.0 {
        (eta, 1.0 / eta)
    } else {
        (1.0 / eta, eta)
    };
    let w = if eta_it > 1.0 {
        schlick_weight(cos_i.abs())
    } else {
        schlick_weight(safe_sqrt(1.0 - (1.0 - sqr(cos_i)) * sqr(eta_ti)))
    };
    r0 + (Rgb::ONE - r0) * w
}

/// Luminance of linear sRGB (Rec. 709 weights, Mitsuba's `luminance`).
#[inline]
fn luminance(c: Rgb) -> f32 {
    0.212671 * c.x + 0.715160 * c.y + 0.072169 * c.z
}

/// GTR1 ("Berry") distribution of the clearcoat, Burley 2012 eq. 4.
#[inline]
fn gtr1_d(alpha: f32, m: Vec3) -> f32 {
    let a2 = sqr(alpha);
    let r = (a2 - 1.0) / (PI * a2.ln() * (1.0 + (a2 - 1.0) * sqr(m.z)));
    if r * m.z > 1e-20 { r } else { 0.0 }
}

/// Sample a GTR1 normal with density D(m) cos θm (Burley 2012, appendix B).
#[inline]
fn gtr1_sample(alpha: f32, u: Vec2) -> Vec3 {
    let (sin_phi, cos_phi) = (2.0 * PI * u.x).sin_cos();
    let a2 = sqr(alpha);
    let cos2 = (1.0 - a2.powf(1.0 - u.y)) / (1.0 - a2);
    let sin_t = (1.0 - cos2).max(0.0).sqrt();
    Vec3::new(cos_phi * sin_t, sin_phi * sin_t, cos2.max(0.0).sqrt())
}

/// Smith masking for GGX with roughness `alpha` (the clearcoat uses α = 0.25, Burley 2012).
#[inline]
fn smith_ggx1(v: Vec3, m: Vec3, alpha: f32) -> f32 {
    if v.dot(m) * v.z <= 0.0 {
        return 0.0;
    }
    if v.z.abs() >= 1.0 {
        return 1.0;
    }
    let c2 = sqr(v.z);
    2.0 / (1.0 + (1.0 + sqr(alpha) * (1.0 - c2) / c2).sqrt())
}

/// Microfacet normal `m` lies on the right side of both directions (Mitsuba's
/// `mac_mic_compatibility`): `wo` and a reflected `wi` above it, a transmitted `wi` below.
#[inline]
fn compatible(m: Vec3, wo: Vec3, wi: Vec3, reflection: bool) -> bool {
    let m = m * wo.z.signum();
    wo.dot(m) > 0.0 && (if reflection { wi.dot(m) } else { -wi.dot(m) }) > 0.0
}

#[inline]
fn flip_z(v: Vec3) -> Vec3 {
    Vec3::new(v.x, v.y, -v.z)
}

impl PrincipledBsdf {
    /// Evaluate the parameters at texture coordinates `uv`.
    pub fn new(p: &Principled, uv: Vec2) -> Self {
        let (mut metallic, mut roughness) = (p.metallic, p.roughness);
        if let Some(t) = &p.metallic_roughness {
            let mr = t.eval(uv);
            (roughness, metallic) = (roughness * mr.y, metallic * mr.z);
        }
        let (metallic, roughness) = (metallic.clamp(0.0, 1.0), roughness.clamp(0.0, 1.0));
        // Burley 2012 §5.4 / Mitsuba's `calc_dist_params`.
        let a = (roughness * roughness).max(0.001);
        let aspect = (1.0 - 0.9 * p.anisotropic.clamp(0.0, 1.0)).sqrt();
        let (au, av) = ((a / aspect).max(0.001), (a * aspect).max(0.001));
        Self {
            base: p.base_color.eval(uv),
            metallic,
            roughness,
            spec_tint: p.specular_tint,
            spec_color: p.specular_color,
            transmission: p.transmission.clamp(0.0, 1.0),
            clearcoat: p.clearcoat.max(0.0),
            clearcoat_alpha: p.clearcoat_alpha,
            eta: p.eta,
            thin: p.thin,
            mf: Microfacet::new(Distribution::Ggx, au, av),
        }
    }

    /// Weights of the diffuse (BRDF) and transmissive (BSDF) major lobes.
    #[inline]
    fn weights(&self) -> (f32, f32) {
        let dielectric = 1.0 - self.metallic;
        (
            dielectric * (1.0 - self.transmission),
            dielectric * self.transmission,
        )
    }

    /// True when the diffuse lobe has weight here.
    pub fn has_diffuse(&self) -> bool {
        self.weights().0 > 0.0
    }

    /// True when the transmission lobe has weight here.
    pub fn has_transmission(&self) -> bool {
        self.weights().1 > 0.0
    }

    /// Thin sheets scatter alike from both sides: look at them from the front.
    #[inline]
    fn oriented(&self, wo: Vec3, wi: Vec3) -> (Vec3, Vec3) {
        if self.thin && wo.z < 0.0 {
            (flip_z(wo), flip_z(wi))
        } else {
            (wo, wi)
        }
    }

    /// Selection probabilities (diffuse, clearcoat, specular) and the specular lobe's split into
    /// reflection given dielectric Fresnel `f` (Mitsuba's sampling rates, all 1).
    #[inline]
    fn probabilities(&self, front: bool, f: f32) -> (f32, f32, f32, f32) {
        let (brdf, bsdf) = self.weights();
        if !front {
            return (0.0, 0.0, 1.0, f);
        }
        let (pd, pc) = (brdf, 0.25 * self.clearcoat);
        let total = 1.0 + pd + pc;
        (pd / total, pc / total, 1.0 / total, 1.0 - bsdf * (1.0 - f))
    }

    /// Fresnel of the main specular reflection (Mitsuba's `principled_fresnel`).
    fn fresnel(&self, f_dielectric: f32, cos_i: f32, front: bool) -> Rgb {
        let (_, bsdf) = self.weights();
        if !front {
            return Rgb::splat(bsdf * f_dielectric);
        }
        let m = self.metallic;
        let metal = schlick(self.base, cos_i, self.eta) * m;
        let lum = luminance(self.base);
        let tint = if lum > 0.0 { self.base / lum } else { Rgb::ONE };
        let eta_it = if cos_i >= 0.0 {
            self.eta
        } else {
            1.0 / self.eta
        };
        let r0 = sqr((eta_it - 1.0) / (eta_it + 1.0));
        let tinted = schlick(tint * r0, cos_i, self.eta) * ((1.0 - m) * self.spec_tint);
        let dielectric = Rgb::splat((1.0 - m) * (1.0 - self.spec_tint) * f_dielectric);
        (dielectric + tinted) * self.spec_color + metal
    }

    /// Half vector of a configuration, pointing up (Walter et al. 2007, eq. 16 for
    /// refraction; a thin sheet's transmission is the mirror image of a reflection), and the
    /// path's relative IOR.
    #[inline]
    fn half_vector(&self, wo: Vec3, wi: Vec3, reflect: bool) -> Option<(Vec3, f32)> {
        let eta_path = if self.thin || reflect {
            1.0
        } else if wo.z > 0.0 {
            self.eta
        } else {
            1.0 / self.eta
        };
        let wi = if self.thin && !reflect {
            flip_z(wi)
        } else {
            wi
        };
        let h = (wo + wi * eta_path).try_normalize()?;
        Some((h * h.z.signum(), eta_path))
    }

    /// f · |cos θi| per lobe.
    pub fn eval(&self, wo: Vec3, wi: Vec3, mode: Mode) -> PrincipledValues {
        let mut v = PrincipledValues {
            diffuse: Rgb::ZERO,
            glossy_reflection: Rgb::ZERO,
            transmission: Rgb::ZERO,
        };
        let (wo, wi) = self.oriented(wo, wi);
        if wo.z == 0.0 || wi.z == 0.0 {
            return v;
        }
        let (brdf, bsdf) = self.weights();
        let front = wo.z > 0.0;
        let reflect = wo.z * wi.z > 0.0;
        let Some((h, eta_path)) = self.half_vector(wo, wi, reflect) else {
            return v;
        };
        let f = fresnel_dielectric(wo.dot(h), self.eta).0;
        // A thin sheet's transmission is a reflection seen through the surface.
        let (wi_m, reflect_m) = if self.thin && !reflect {
            (flip_z(wi), true)
        } else {
            (wi, reflect)
        };
        let ok = compatible(h, wo, wi_m, reflect_m);
        let d = self.mf.d(h);
        let g = self.mf.g(wo, wi_m, h);
        if reflect {
            if ok && f > 0.0 {
                v.glossy_reflection +=
                    self.fresnel(f, wo.dot(h), front) * (d * g / (4.0 * wo.z.abs()));
            }
            if front && ok && self.clearcoat > 0.0 {
                // Mitsuba's clearcoat value: clearcoat/4 · F · D · G · |cos θi|.
                let fc = schlick(Rgb::splat(0.04), wo.dot(h), self.eta).x;
                let dc = gtr1_d(self.clearcoat_alpha, h);
                let gc = smith_ggx1(wo, h, 0.25) * smith_ggx1(wi, h, 0.25);
                v.glossy_reflection += Rgb::splat(0.25 * self.clearcoat * fc * dc * gc * wi.z);
            }
            if front && brdf > 0.0 {
                // Burley 2012 §5.3: Schlick-shaped diffuse with retro-reflection.
                let (fo, fi) = (schlick_weight(wi.z), schlick_weight(wo.z));
                let f_diff = (1.0 - 0.5 * fi) * (1.0 - 0.5 * fo);
                let rr = 2.0 * self.roughness * sqr(h.dot(wi));
                let f_retro = rr * (fo + fi + fo * fi * (rr - 1.0));
                v.diffuse = self.base * (brdf * wi.z * INV_PI * (f_diff + f_retro));
            }
        } else if bsdf > 0.0 && ok && f < 1.0 {
            let tint = Rgb::new(self.base.x.sqrt(), self.base.y.sqrt(), self.base.z.sqrt()) * bsdf;
            let value = if self.thin {
                (1.0 - f) * d * g / (4.0 * wo.z.abs())
            } else {
                // Walter et al. 2007, eq. 21; radiance is compressed by 1/η² (Veach §5.2).
                let scale = if mode == Mode::Radiance {
                    1.0 / sqr(eta_path)
                } else {
                    1.0
                };
                let (om, im) = (wo.dot(h), wi.dot(h));
                (scale * (1.0 - f) * d * g * sqr(eta_path) * om * im
                    / (wo.z * sqr(om + eta_path * im)))
                .abs()
            };
            v.transmission = tint * value;
        }
        v
    }

    /// Solid-angle density of [`Self::sample`] choosing `wi`.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let (wo, wi) = self.oriented(wo, wi);
        if wo.z == 0.0 || wi.z == 0.0 {
            return 0.0;
        }
        let front = wo.z > 0.0;
        if !front && !self.has_transmission() {
            return 0.0;
        }
        let reflect = wo.z * wi.z > 0.0;
        let Some((h, eta_path)) = self.half_vector(wo, wi, reflect) else {
            return 0.0;
        };
        let f = fresnel_dielectric(wo.dot(h), self.eta).0;
        let (pd, pc, ps, split) = self.probabilities(front, f);
        let (wi_m, reflect_m) = if self.thin && !reflect {
            (flip_z(wi), true)
        } else {
            (wi, reflect)
        };
        // |dh/dwi|: Walter et al. 2007, eq. 14 (reflection) and 17 (refraction).
        let (om, im) = (wo.dot(h), wi_m.dot(h));
        let dh_dwi = if reflect_m {
            1.0 / (4.0 * im)
        } else {
            sqr(eta_path) * im / sqr(om + eta_path * im)
        }
        .abs();
        let ok = compatible(h, wo, wi_m, reflect_m);
        let spec = if ok {
            self.mf.pdf(wo * wo.z.signum(), h) * dh_dwi
        } else {
            0.0
        };
        let mut pdf = 0.0;
        if reflect {
            pdf += ps * split * spec + pd * square_to_cosine_hemisphere_pdf(wi).max(0.0);
            if ok && front && self.clearcoat > 0.0 {
                pdf += pc * gtr1_d(self.clearcoat_alpha, h) * h.z * dh_dwi;
            }
        } else if self.has_transmission() {
            pdf += ps * (1.0 - split) * spec;
        }
        pdf
    }

    /// Sample a direction: `u1` chooses the lobe, `u2` the direction.
    pub fn sample(&self, wo: Vec3, u1: f32, u2: Vec2) -> Option<PrincipledSample> {
        let flip = self.thin && wo.z < 0.0;
        let wo = if flip { flip_z(wo) } else { wo };
        let s = self.sample_oriented(wo, u1, u2)?;
        Some(if flip {
            PrincipledSample {
                wi: flip_z(s.wi),
                ..s
            }
        } else {
            s
        })
    }

    fn sample_oriented(&self, wo: Vec3, u1: f32, u2: Vec2) -> Option<PrincipledSample> {
        if wo.z == 0.0 {
            return None;
        }
        let front = wo.z > 0.0;
        if !front && !self.has_transmission() {
            return None;
        }
        // Diffuse and clearcoat probabilities do not depend on the Fresnel term.
        let (pd, pc, _, _) = self.probabilities(front, 0.0);
        let reflection = |wi: Vec3, lobe: Lobe| {
            (wi.z * wo.z > 0.0).then_some(PrincipledSample { wi, lobe, eta: 1.0 })
        };
        if u1 < pd {
            return reflection(square_to_cosine_hemisphere(u2), Lobe::DR);
        }
        if u1 < pd + pc {
            let m = gtr1_sample(self.clearcoat_alpha, u2);
            let wi = reflect_about(wo, m);
            return if compatible(m, wo, wi, true) {
                reflection(wi, Lobe::GR)
            } else {
                None
            };
        }
        let (m, _) = self.mf.sample(wo * wo.z.signum(), u2);
        let (f, cos_t, eta_it, eta_ti) = fresnel_dielectric(wo.dot(m), self.eta);
        let split = self.probabilities(front, f).3;
        // Reuse u1 within the specular share to split reflection from transmission.
        let u = (u1 - pd - pc) / (1.0 - pd - pc);
        let wr = reflect_about(wo, m);
        if u < split || !self.has_transmission() {
            return if compatible(m, wo, wr, true) {
                reflection(wr, Lobe::GR)
            } else {
                None
            };
        }
        if self.thin {
            let wi = flip_z(wr);
            return (compatible(m, wo, wr, true) && wr.z * wo.z > 0.0).then_some(
                PrincipledSample {
                    wi,
                    lobe: Lobe::GT,
                    eta: 1.0,
                },
            );
        }
        let wi = refract_about(wo, m, cos_t, eta_ti);
        (wi.z * wo.z < 0.0 && compatible(m, wo, wi, false)).then_some(PrincipledSample {
            wi,
            lobe: Lobe::GT,
            eta: eta_it,
        })
    }
}
