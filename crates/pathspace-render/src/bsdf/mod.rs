//! BSDFs as sums of typed lobes, evaluated in the local shading frame (+z = shading normal).
//!
//! Conventions (pbrt's names, Mitsuba's semantics): `wo` points towards the previous vertex (the
//! camera side), `wi` is the sampled or queried direction; [`Bsdf::eval`] returns f · |cos θi|;
//! [`Bsdf::sample`] returns the weight f · |cos θi| / pdf and reports the lobe it chose, so that
//! every path vertex can be classified (D/G/S, R/T).

pub mod conductor;
pub mod dielectric;
pub mod diffuse;
pub mod fresnel;
pub mod microfacet;
pub mod plastic;
pub mod principled;

#[cfg(test)]
mod tests;

use microfacet::Microfacet;
use pathspace_math::{Rgb, Vec2, Vec3};
use pathspace_scene::{LobeKind, Material, Texture};
use plastic::{Plastic, PlasticSample};
use principled::PrincipledBsdf;

/// What a path carries: radiance (from the camera) or importance (from the lights).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Paths traced from the camera.
    Radiance,
    /// Paths traced from the lights (adjoint BSDF, Veach thesis §5.2).
    Importance,
}

/// A lobe a sample or contribution went through.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Lobe {
    /// D, G or S.
    pub kind: LobeKind,
    /// True for transmission (`^T`), false for reflection (`^R`).
    pub transmission: bool,
}

impl Lobe {
    const fn new(kind: LobeKind, transmission: bool) -> Self {
        Self { kind, transmission }
    }
    const DR: Lobe = Lobe::new(LobeKind::Diffuse, false);
    const GR: Lobe = Lobe::new(LobeKind::Glossy, false);
    const GT: Lobe = Lobe::new(LobeKind::Glossy, true);
    const SR: Lobe = Lobe::new(LobeKind::Specular, false);
    const ST: Lobe = Lobe::new(LobeKind::Specular, true);
}

/// A sampled direction.
#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    /// Sampled direction (local frame).
    pub wi: Vec3,
    /// f · |cos θi| / pdf.
    pub weight: Rgb,
    /// Solid-angle density (discrete probability for delta lobes).
    pub pdf: f32,
    /// Lobe chosen.
    pub lobe: Lobe,
    /// Relative IOR crossed (1 for reflection).
    pub eta: f32,
}

impl BsdfSample {
    /// True when the sampled lobe is a Dirac delta.
    pub fn is_delta(&self) -> bool {
        self.lobe.kind == LobeKind::Specular
    }
}

/// Up to two lobe values of one evaluation. (The values and the lobes in two arrays, not as
/// pairs: a pair's padding made the compiler build an evaluation through a stack temporary
/// whose copy, overlapping loads of narrower stores, missed store-to-load forwarding; perf put
/// a tenth of SPPM's deposits on that one load.)
#[derive(Clone, Copy, Debug, Default)]
pub struct LobeValues {
    /// f · |cos θi| of each entry; unused entries are zero.
    pub f: [Rgb; 2],
    /// Each entry's lobe (`None`: unused).
    pub lobes: [Option<Lobe>; 2],
}

impl LobeValues {
    #[inline(always)]
    fn one(lobe: Lobe, v: Rgb) -> Self {
        Self::two((lobe, v), None)
    }

    #[inline(always)]
    fn two(a: (Lobe, Rgb), b: Option<(Lobe, Rgb)>) -> Self {
        Self {
            f: [a.1, b.map_or(Rgb::ZERO, |b| b.1)],
            lobes: [Some(a.0), b.map(|b| b.0)],
        }
    }

    /// (lobe, f · |cos θi|) pairs; unused entries are (`None`, zero).
    #[inline(always)]
    pub fn pairs(&self) -> [(Option<Lobe>, Rgb); 2] {
        [(self.lobes[0], self.f[0]), (self.lobes[1], self.f[1])]
    }

    /// Sum over lobes.
    #[inline(always)]
    pub fn total(&self) -> Rgb {
        self.f[0] + self.f[1]
    }
}

/// Result of a rough dielectric evaluation.
pub enum Reflected {
    /// Configuration not possible.
    None,
    /// Reflection value.
    Reflection(Rgb),
    /// Transmission value.
    Transmission(Rgb),
}

/// A material's BSDF with textures evaluated at one surface point.
#[derive(Clone, Copy, Debug)]
pub enum BsdfModel {
    /// Lambertian.
    Diffuse(Rgb),
    /// Smooth conductor.
    Conductor { eta: Rgb, k: Rgb, spec: Rgb },
    /// Rough conductor.
    RoughConductor {
        mf: Microfacet,
        eta: Rgb,
        k: Rgb,
        spec: Rgb,
    },
    /// Smooth dielectric.
    Dielectric { eta: f32, r: Rgb, t: Rgb },
    /// Thin dielectric.
    ThinDielectric { eta: f32, r: Rgb, t: Rgb },
    /// Rough dielectric.
    RoughDielectric {
        mf: Microfacet,
        eta: f32,
        r: Rgb,
        t: Rgb,
    },
    /// Smooth or rough plastic.
    Plastic(Plastic),
    /// Principled layered BSDF.
    Principled(PrincipledBsdf),
}

/// The BSDF at a surface point.
#[derive(Clone, Copy, Debug)]
pub struct Bsdf {
    /// The lobes.
    pub model: BsdfModel,
    /// Mirror the back side onto the front (`twosided`).
    pub two_sided: bool,
}

/// Per-material constants, computed once per scene.
#[derive(Clone, Debug)]
pub struct MaterialParams {
    material: Material,
    two_sided: bool,
    fdr_int: f32,
    specular_weight: f32,
    /// The BSDF itself when no parameter is textured: the same at every point, so hits copy
    /// it instead of rebuilding it from the material.
    uniform: Option<Bsdf>,
}

/// Whether every parameter of `m` is a constant (a principled material is treated as textured:
/// it has more parameters than the others, and they are rarely all constant).
fn untextured(m: &Material) -> bool {
    let c = |t: &Texture| matches!(t, Texture::Constant(_));
    match m {
        Material::Diffuse { reflectance } => c(reflectance),
        Material::Conductor {
            specular_reflectance,
            ..
        }
        | Material::RoughConductor {
            specular_reflectance,
            ..
        } => c(specular_reflectance),
        Material::Dielectric {
            specular_reflectance: r,
            specular_transmittance: t,
            ..
        }
        | Material::ThinDielectric {
            specular_reflectance: r,
            specular_transmittance: t,
            ..
        }
        | Material::RoughDielectric {
            specular_reflectance: r,
            specular_transmittance: t,
            ..
        } => c(r) && c(t),
        Material::Plastic {
            diffuse_reflectance: d,
            specular_reflectance: s,
            ..
        }
        | Material::RoughPlastic {
            diffuse_reflectance: d,
            specular_reflectance: s,
            ..
        } => c(d) && c(s),
        Material::Principled(_) | Material::TwoSided(_) => false,
    }
}

impl MaterialParams {
    /// Precompute what does not vary over the surface.
    pub fn new(material: &Material) -> Self {
        // Nested two-sided wrappers are one: the inner model is what scatters.
        let (mut material, mut two_sided) = (material, false);
        while let Material::TwoSided(inner) = material {
            (material, two_sided) = (&**inner, true);
        }
        let material = material.clone();
        let (fdr_int, specular_weight) = match &material {
            Material::Plastic {
                diffuse_reflectance: d,
                specular_reflectance: s,
                eta,
                ..
            }
            | Material::RoughPlastic {
                diffuse_reflectance: d,
                specular_reflectance: s,
                eta,
                ..
            } => {
                let dm = d.mean().element_sum() / 3.0;
                let sm = s.mean().element_sum() / 3.0;
                (
                    fresnel::fresnel_diffuse_reflectance(1.0 / eta),
                    if dm + sm > 0.0 { sm / (dm + sm) } else { 0.5 },
                )
            }
            _ => (0.0, 0.0),
        };
        let mut params = Self {
            material,
            two_sided,
            fdr_int,
            specular_weight,
            uniform: None,
        };
        if untextured(&params.material) {
            params.uniform = Some(params.build(Vec2::ZERO));
        }
        params
    }

    /// The material model (two-sided wrappers removed).
    pub fn material(&self) -> &Material {
        &self.material
    }

    /// Whether the BSDF depends on texture coordinates (some parameter is textured).
    #[inline]
    pub fn reads_uv(&self) -> bool {
        self.uniform.is_none()
    }

    /// The BSDF at texture coordinates `uv`.
    #[inline]
    pub fn bsdf(&self, uv: Vec2) -> Bsdf {
        match &self.uniform {
            Some(b) => *b,
            None => self.build(uv),
        }
    }

    /// The BSDF built from the material's parameters at `uv`.
    fn build(&self, uv: Vec2) -> Bsdf {
        let model = match &self.material {
            Material::Diffuse { reflectance } => BsdfModel::Diffuse(reflectance.eval(uv)),
            Material::Conductor {
                eta,
                k,
                specular_reflectance,
            } => BsdfModel::Conductor {
                eta: *eta,
                k: *k,
                spec: specular_reflectance.eval(uv),
            },
            Material::RoughConductor {
                distribution,
                alpha,
                eta,
                k,
                specular_reflectance,
            } => BsdfModel::RoughConductor {
                mf: Microfacet::new(*distribution, alpha.0, alpha.1),
                eta: *eta,
                k: *k,
                spec: specular_reflectance.eval(uv),
            },
            Material::Dielectric {
                eta,
                specular_reflectance,
                specular_transmittance,
            } => BsdfModel::Dielectric {
                eta: *eta,
                r: specular_reflectance.eval(uv),
                t: specular_transmittance.eval(uv),
            },
            Material::ThinDielectric {
                eta,
                specular_reflectance,
                specular_transmittance,
            } => BsdfModel::ThinDielectric {
                eta: *eta,
                r: specular_reflectance.eval(uv),
                t: specular_transmittance.eval(uv),
            },
            Material::RoughDielectric {
                distribution,
                alpha,
                eta,
                specular_reflectance,
                specular_transmittance,
            } => BsdfModel::RoughDielectric {
                mf: Microfacet::new(*distribution, *alpha, *alpha),
                eta: *eta,
                r: specular_reflectance.eval(uv),
                t: specular_transmittance.eval(uv),
            },
            Material::Plastic {
                diffuse_reflectance,
                specular_reflectance,
                eta,
                nonlinear,
            } => BsdfModel::Plastic(Plastic::new(
                diffuse_reflectance.eval(uv),
                specular_reflectance.eval(uv),
                *eta,
                self.fdr_int,
                self.specular_weight,
                *nonlinear,
                None,
            )),
            Material::RoughPlastic {
                distribution,
                alpha,
                diffuse_reflectance,
                specular_reflectance,
                eta,
                nonlinear,
            } => BsdfModel::Plastic(Plastic::new(
                diffuse_reflectance.eval(uv),
                specular_reflectance.eval(uv),
                *eta,
                self.fdr_int,
                self.specular_weight,
                *nonlinear,
                Some(Microfacet::new(*distribution, *alpha, *alpha)),
            )),
            Material::Principled(p) => BsdfModel::Principled(PrincipledBsdf::new(p, uv)),
            Material::TwoSided(_) => unreachable!("MaterialParams::new unwraps twosided"),
        };
        Bsdf {
            model,
            two_sided: self.two_sided,
        }
    }
}

#[inline]
fn flip_z(v: Vec3) -> Vec3 {
    Vec3::new(v.x, v.y, -v.z)
}

impl Bsdf {
    /// The lobes this BSDF can scatter by (what a vertex's token can be, before it is sampled).
    pub fn lobes(&self) -> &'static [Lobe] {
        match &self.model {
            BsdfModel::Diffuse(_) => &[Lobe::DR],
            BsdfModel::Conductor { .. } => &[Lobe::SR],
            BsdfModel::RoughConductor { .. } => &[Lobe::GR],
            BsdfModel::Dielectric { .. } | BsdfModel::ThinDielectric { .. } => {
                &[Lobe::SR, Lobe::ST]
            }
            BsdfModel::RoughDielectric { .. } => &[Lobe::GR, Lobe::GT],
            BsdfModel::Plastic(p) if p.rough.is_some() => &[Lobe::DR, Lobe::GR],
            BsdfModel::Plastic(_) => &[Lobe::DR, Lobe::SR],
            BsdfModel::Principled(p) => match (p.has_diffuse(), p.has_transmission()) {
                (true, true) => &[Lobe::DR, Lobe::GR, Lobe::GT],
                (true, false) => &[Lobe::DR, Lobe::GR],
                (false, true) => &[Lobe::GR, Lobe::GT],
                (false, false) => &[Lobe::GR],
            },
        }
    }

    /// True when some lobe is not a delta (next-event estimation can help).
    pub fn has_smooth(&self) -> bool {
        !matches!(
            self.model,
            BsdfModel::Conductor { .. }
                | BsdfModel::Dielectric { .. }
                | BsdfModel::ThinDielectric { .. }
        )
    }

    /// Per-lobe f · |cos θi|.
    #[inline(always)]
    pub fn eval_lobes(&self, wo: Vec3, wi: Vec3, mode: Mode) -> LobeValues {
        let (wo, wi) = self.front(wo, wi);
        // Lambertian, the common model, inline; the others are called.
        match &self.model {
            BsdfModel::Diffuse(r) => LobeValues::one(Lobe::DR, diffuse::eval(*r, wo, wi)),
            _ => self.eval_front(wo, wi, mode),
        }
    }

    /// `wo` and `wi` mirrored to the front when a two-sided BSDF is seen from the back.
    #[inline(always)]
    fn front(&self, wo: Vec3, wi: Vec3) -> (Vec3, Vec3) {
        if self.two_sided && wo.z < 0.0 {
            (flip_z(wo), flip_z(wi))
        } else {
            (wo, wi)
        }
    }

    #[inline(never)]
    fn eval_front(&self, wo: Vec3, wi: Vec3, mode: Mode) -> LobeValues {
        match &self.model {
            BsdfModel::Diffuse(r) => LobeValues::one(Lobe::DR, diffuse::eval(*r, wo, wi)),
            BsdfModel::RoughConductor { mf, eta, k, spec } => {
                LobeValues::one(Lobe::GR, conductor::eval_rough(mf, *eta, *k, *spec, wo, wi))
            }
            BsdfModel::RoughDielectric { mf, eta, r, t } => {
                match dielectric::eval_rough(mf, *eta, *r, *t, wo, wi, mode) {
                    Reflected::None => LobeValues::default(),
                    Reflected::Reflection(v) => LobeValues::one(Lobe::GR, v),
                    Reflected::Transmission(v) => LobeValues::one(Lobe::GT, v),
                }
            }
            BsdfModel::Plastic(p) => {
                let (base, coat) = p.eval_lobes(wo, wi);
                let coat_lobe = if p.rough.is_some() {
                    Lobe::GR
                } else {
                    Lobe::SR
                };
                LobeValues::two((Lobe::DR, base), Some((coat_lobe, coat)))
            }
            BsdfModel::Principled(p) => {
                let v = p.eval(wo, wi, mode);
                if wo.z * wi.z < 0.0 {
                    LobeValues::one(Lobe::GT, v.transmission)
                } else {
                    LobeValues::two((Lobe::DR, v.diffuse), Some((Lobe::GR, v.glossy_reflection)))
                }
            }
            BsdfModel::Conductor { .. }
            | BsdfModel::Dielectric { .. }
            | BsdfModel::ThinDielectric { .. } => LobeValues::default(),
        }
    }

    /// f · |cos θi| summed over lobes.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3, mode: Mode) -> Rgb {
        self.eval_lobes(wo, wi, mode).total()
    }

    /// Solid-angle pdf of sampling `wi` (zero for delta lobes).
    #[inline(always)]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let (wo, wi) = self.front(wo, wi);
        match &self.model {
            BsdfModel::Diffuse(_) => diffuse::pdf(wo, wi),
            _ => self.pdf_front(wo, wi),
        }
    }

    #[inline(never)]
    fn pdf_front(&self, wo: Vec3, wi: Vec3) -> f32 {
        match &self.model {
            BsdfModel::Diffuse(_) => diffuse::pdf(wo, wi),
            BsdfModel::RoughConductor { mf, .. } => conductor::pdf_rough(mf, wo, wi),
            BsdfModel::RoughDielectric { mf, eta, .. } => dielectric::pdf_rough(mf, *eta, wo, wi),
            BsdfModel::Plastic(p) => p.pdf(wo, wi),
            BsdfModel::Principled(p) => p.pdf(wo, wi),
            BsdfModel::Conductor { .. }
            | BsdfModel::Dielectric { .. }
            | BsdfModel::ThinDielectric { .. } => 0.0,
        }
    }

    /// Sample a direction with `u1` (lobe choice) and `u2` (direction).
    #[inline(always)]
    pub fn sample(&self, wo: Vec3, u1: f32, u2: Vec2, mode: Mode) -> Option<BsdfSample> {
        let flip = self.two_sided && wo.z < 0.0;
        let wo = if flip { flip_z(wo) } else { wo };
        let mut s = match &self.model {
            BsdfModel::Diffuse(r) => diffuse_sample(*r, wo, u2),
            _ => self.sample_front(wo, u1, u2, mode),
        }?;
        if flip {
            s.wi = flip_z(s.wi);
        }
        Some(s)
    }

    /// Continuous lobes: weight from eval / pdf, so sampling and evaluation cannot disagree.
    fn smooth_sample(
        &self,
        wo: Vec3,
        wi: Vec3,
        lobe: Lobe,
        eta: f32,
        mode: Mode,
    ) -> Option<BsdfSample> {
        let pdf = self.pdf(wo, wi);
        let f = self.eval(wo, wi, mode);
        (pdf > 0.0 && f.is_finite()).then(|| BsdfSample {
            wi,
            weight: f / pdf,
            pdf,
            lobe,
            eta,
        })
    }

    #[inline(never)]
    fn sample_front(&self, wo: Vec3, u1: f32, u2: Vec2, mode: Mode) -> Option<BsdfSample> {
        match &self.model {
            BsdfModel::Diffuse(r) => diffuse_sample(*r, wo, u2),
            BsdfModel::Conductor { eta, k, spec } => conductor::sample_smooth(*eta, *k, *spec, wo)
                .map(|(wi, weight)| BsdfSample {
                    wi,
                    weight,
                    pdf: 1.0,
                    lobe: Lobe::SR,
                    eta: 1.0,
                }),
            BsdfModel::RoughConductor { mf, .. } => {
                let wi = conductor::sample_rough(mf, wo, u2)?;
                self.smooth_sample(wo, wi, Lobe::GR, 1.0, mode)
            }
            BsdfModel::Dielectric { eta, r, t } => {
                let (wi, weight, pdf, eta, tr) =
                    dielectric::sample_smooth(*eta, *r, *t, wo, u1, mode);
                Some(BsdfSample {
                    wi,
                    weight,
                    pdf,
                    lobe: if tr { Lobe::ST } else { Lobe::SR },
                    eta,
                })
            }
            BsdfModel::ThinDielectric { eta, r, t } => {
                let (wi, weight, pdf, tr) = dielectric::sample_thin(*eta, *r, *t, wo, u1);
                Some(BsdfSample {
                    wi,
                    weight,
                    pdf,
                    lobe: if tr { Lobe::ST } else { Lobe::SR },
                    eta: 1.0,
                })
            }
            BsdfModel::RoughDielectric { mf, eta, .. } => {
                let (wi, tr, eta_s) = dielectric::sample_rough(mf, *eta, wo, u1, u2)?;
                self.smooth_sample(wo, wi, if tr { Lobe::GT } else { Lobe::GR }, eta_s, mode)
            }
            BsdfModel::Plastic(p) => match p.sample(wo, u1, u2)? {
                PlasticSample::Base(wi) => self.smooth_sample(wo, wi, Lobe::DR, 1.0, mode),
                PlasticSample::Coat(wi) => self.smooth_sample(wo, wi, Lobe::GR, 1.0, mode),
                PlasticSample::SmoothCoat { wi, weight, pdf } => Some(BsdfSample {
                    wi,
                    weight,
                    pdf,
                    lobe: Lobe::SR,
                    eta: 1.0,
                }),
            },
            BsdfModel::Principled(p) => {
                let s = p.sample(wo, u1, u2)?;
                self.smooth_sample(wo, s.wi, s.lobe, s.eta, mode)
            }
        }
    }
}

/// A Lambertian sample as a [`BsdfSample`].
#[inline(always)]
fn diffuse_sample(r: Rgb, wo: Vec3, u: Vec2) -> Option<BsdfSample> {
    diffuse::sample(r, wo, u).map(|(wi, weight, pdf)| BsdfSample {
        wi,
        weight,
        pdf,
        lobe: Lobe::DR,
        eta: 1.0,
    })
}
