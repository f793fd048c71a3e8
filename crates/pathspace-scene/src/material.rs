//! Materials as sums of typed lobes. A lobe is diffuse (D), glossy (G) or specular (S), and
//! reflects (R) or transmits (T); the path notation classifies each vertex by the lobe that
//! produced it. This module holds the parameters; evaluation lives in `pathspace-render`.

use crate::principled::Principled;
use crate::texture::Texture;
use pathspace_math::Rgb;

/// Index into [`crate::Scene::materials`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MaterialId(pub u32);

/// Kind of scattering lobe, as the path notation names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LobeKind {
    /// Diffuse (`D`).
    Diffuse,
    /// Glossy (`G`): rough microfacet lobes.
    Glossy,
    /// Specular (`S`): Dirac delta lobes.
    Specular,
}

impl LobeKind {
    /// The notation letter.
    pub fn letter(self) -> char {
        match self {
            LobeKind::Diffuse => 'D',
            LobeKind::Glossy => 'G',
            LobeKind::Specular => 'S',
        }
    }
}

/// A set of (kind, transmission?) lobes a material has.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LobeSet(pub u8);

impl LobeSet {
    /// Bit for a lobe kind and event.
    pub const fn bit(kind: LobeKind, transmission: bool) -> u8 {
        let k = match kind {
            LobeKind::Diffuse => 0,
            LobeKind::Glossy => 1,
            LobeKind::Specular => 2,
        };
        1 << (k * 2 + transmission as u8)
    }

    /// Set with one more lobe.
    pub const fn with(self, kind: LobeKind, transmission: bool) -> Self {
        LobeSet(self.0 | Self::bit(kind, transmission))
    }

    /// True when some lobe is not a delta (next-event estimation can help).
    pub fn has_smooth(self) -> bool {
        self.0 & 0b1111 != 0
    }

    /// Notation of the lobes, e.g. `D^R G^R`.
    pub fn describe(self) -> String {
        let mut parts = vec![];
        for kind in [LobeKind::Diffuse, LobeKind::Glossy, LobeKind::Specular] {
            for t in [false, true] {
                if self.0 & Self::bit(kind, t) != 0 {
                    parts.push(format!("{}^{}", kind.letter(), if t { 'T' } else { 'R' }));
                }
            }
        }
        parts.join(" ")
    }
}

/// Microfacet normal distribution.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Distribution {
    /// Beckmann (Mitsuba's default).
    Beckmann,
    /// GGX / Trowbridge–Reitz.
    Ggx,
}

/// Material parameters, named after Mitsuba 3's BSDF plugins.
#[derive(Clone, Debug)]
pub enum Material {
    /// Lambertian reflection (D^R).
    Diffuse {
        /// Albedo.
        reflectance: Texture,
    },
    /// Smooth conductor (S^R).
    Conductor {
        /// Real part of the complex IOR (0 = perfect mirror together with k = 1).
        eta: Rgb,
        /// Imaginary part.
        k: Rgb,
        /// Multiplier on the Fresnel term.
        specular_reflectance: Texture,
    },
    /// Rough conductor (G^R).
    RoughConductor {
        /// Microfacet distribution.
        distribution: Distribution,
        /// Roughness along u and v.
        alpha: (f32, f32),
        /// Real part of the IOR.
        eta: Rgb,
        /// Imaginary part.
        k: Rgb,
        /// Multiplier on the Fresnel term.
        specular_reflectance: Texture,
    },
    /// Smooth dielectric interface (S^R, S^T).
    Dielectric {
        /// Relative IOR `int_ior / ext_ior`.
        eta: f32,
        /// Multiplier on reflection.
        specular_reflectance: Texture,
        /// Multiplier on transmission.
        specular_transmittance: Texture,
    },
    /// Thin dielectric sheet (S^R, S^T with no bending).
    ThinDielectric {
        /// Relative IOR.
        eta: f32,
        /// Multiplier on reflection.
        specular_reflectance: Texture,
        /// Multiplier on transmission.
        specular_transmittance: Texture,
    },
    /// Rough dielectric interface (G^R, G^T).
    RoughDielectric {
        /// Microfacet distribution.
        distribution: Distribution,
        /// Roughness.
        alpha: f32,
        /// Relative IOR.
        eta: f32,
        /// Multiplier on reflection.
        specular_reflectance: Texture,
        /// Multiplier on transmission.
        specular_transmittance: Texture,
    },
    /// Smooth plastic: diffuse base under a smooth dielectric coat (D^R + S^R).
    Plastic {
        /// Base albedo.
        diffuse_reflectance: Texture,
        /// Multiplier on the coat reflection.
        specular_reflectance: Texture,
        /// Relative IOR of the coat.
        eta: f32,
        /// Mitsuba's `nonlinear` flag (internal scattering changes the colour).
        nonlinear: bool,
    },
    /// Rough plastic: diffuse base under a rough coat (D^R + G^R).
    RoughPlastic {
        /// Microfacet distribution.
        distribution: Distribution,
        /// Coat roughness.
        alpha: f32,
        /// Base albedo.
        diffuse_reflectance: Texture,
        /// Multiplier on the coat reflection.
        specular_reflectance: Texture,
        /// Relative IOR of the coat.
        eta: f32,
        /// Mitsuba's `nonlinear` flag.
        nonlinear: bool,
    },
    /// Principled layered BSDF (D^R + G^R, and G^T with transmission); see [`crate::principled`].
    Principled(Box<Principled>),
    /// Makes a one-sided material two-sided by mirroring the back onto the front.
    TwoSided(Box<Material>),
}

impl Material {
    /// The Mitsuba plugin name.
    pub fn type_name(&self) -> &'static str {
        match self {
            Material::Diffuse { .. } => "diffuse",
            Material::Conductor { .. } => "conductor",
            Material::RoughConductor { .. } => "roughconductor",
            Material::Dielectric { .. } => "dielectric",
            Material::ThinDielectric { .. } => "thindielectric",
            Material::RoughDielectric { .. } => "roughdielectric",
            Material::Plastic { .. } => "plastic",
            Material::RoughPlastic { .. } => "roughplastic",
            Material::Principled(_) => "principled",
            Material::TwoSided(_) => "twosided",
        }
    }

    /// The lobes this material has.
    pub fn lobes(&self) -> LobeSet {
        use LobeKind::*;
        let s = LobeSet::default();
        match self {
            Material::Diffuse { .. } => s.with(Diffuse, false),
            Material::Conductor { .. } => s.with(Specular, false),
            Material::RoughConductor { .. } => s.with(Glossy, false),
            Material::Dielectric { .. } | Material::ThinDielectric { .. } => {
                s.with(Specular, false).with(Specular, true)
            }
            Material::RoughDielectric { .. } => s.with(Glossy, false).with(Glossy, true),
            Material::Plastic { .. } => s.with(Diffuse, false).with(Specular, false),
            Material::RoughPlastic { .. } => s.with(Diffuse, false).with(Glossy, false),
            Material::Principled(p) => {
                let mut s = s.with(Glossy, false);
                if p.has_diffuse() {
                    s = s.with(Diffuse, false);
                }
                if p.has_transmission() {
                    s = s.with(Glossy, true);
                }
                s
            }
            Material::TwoSided(m) => m.lobes(),
        }
    }
}
