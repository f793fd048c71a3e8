//! Parameters of the principled BSDF: Burley's layered model (Disney 2012/2015) with the
//! semantics of Mitsuba 3's `principled` plugin, shared by the Mitsuba reader and the glTF 2.0
//! metallic-roughness reader. Evaluation lives in `pathspace-render` (`bsdf/principled.rs`).
//!
//! Lobes and how each sampled vertex is classified:
//!
//! | lobe | weight | notation |
//! | --- | --- | --- |
//! | diffuse + retro-reflection (Burley 2012 §5.3) | (1 − metallic)(1 − transmission) | `D^R` |
//! | main specular reflection, GGX, tinted/metallic Fresnel | 1 | `G^R` |
//! | specular transmission, GGX, dielectric Fresnel, tinted by √base_color | (1 − metallic) · transmission | `G^T` |
//! | clearcoat, GTR1, Schlick F0 = 0.04 | clearcoat / 4 | `G^R` |
//!
//! GGX roughness is α = max(0.001, roughness²) (Mitsuba clamps it; the lobes stay glossy).
//!
//! | Mitsuba `principled` | glTF 2.0 | field |
//! | --- | --- | --- |
//! | `base_color` (rgb or texture) | `baseColorFactor` × `baseColorTexture` | `base_color` |
//! | `metallic` (float) | `metallicFactor` | `metallic` |
//! | `roughness` (float) | `roughnessFactor` | `roughness` |
//! | — | `metallicRoughnessTexture` (G → roughness, B → metallic, multiplied) | `metallic_roughness` |
//! | `anisotropic` | — (`KHR_materials_anisotropy` not read) | `anisotropic` |
//! | `eta`, or `specular` s via η = 2 / (1 − √(0.08 s)) − 1 | `KHR_materials_ior` `ior` (default 1.5) | `eta` |
//! | `spec_tint` | — | `specular_tint` |
//! | — | `KHR_materials_specular` `specularFactor` × `specularColorFactor` | `specular_color` |
//! | `spec_trans` | `KHR_materials_transmission` `transmissionFactor` | `transmission` |
//! | (`principledthin`) | no `KHR_materials_volume`, or `thicknessFactor` = 0 | `thin` |
//! | `clearcoat` | `KHR_materials_clearcoat` `clearcoatFactor` | `clearcoat` |
//! | `clearcoat_gloss` g via α = lerp(0.1, 0.001, g) | `clearcoatRoughnessFactor` r via α = max(0.001, r²) | `clearcoat_alpha` |
//! | — | `normalTexture` with `scale` | `normal_map` |
//! | — | `KHR_materials_volume` `attenuationColor`, `attenuationDistance` | `attenuation` |
//! | — | `emissiveFactor` × `KHR_materials_emissive_strength` | the shape's area light, not here |

use crate::texture::{Bitmap, Texture};
use pathspace_math::Rgb;
use std::sync::Arc;

/// A tangent-space normal map (glTF convention: linear texels, n = 2·texel − 1, +Y = +v).
#[derive(Clone, Debug)]
pub struct NormalMap {
    /// The bitmap, loaded without sRGB decoding.
    pub map: Arc<Bitmap>,
    /// glTF `normalTexture.scale`: multiplies the tangent-space x and y.
    pub scale: f32,
}

/// Beer–Lambert absorption inside a thick transmissive principled material (`KHR_materials_volume`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attenuation {
    /// Colour that white light has after travelling `distance` inside.
    pub color: Rgb,
    /// Distance in scene units (finite, > 0).
    pub distance: f32,
}

/// Parameters of the principled BSDF; see the module table for what maps to what.
#[derive(Clone, Debug)]
pub struct Principled {
    /// Base colour (linear RGB): diffuse albedo, metal F0 and transmission tint.
    pub base_color: Texture,
    /// Metallic blend in [0, 1].
    pub metallic: f32,
    /// Perceptual roughness in [0, 1] of the main specular lobes (α = roughness²).
    pub roughness: f32,
    /// glTF metallic-roughness texture: its G multiplies `roughness`, its B multiplies `metallic`.
    pub metallic_roughness: Option<Texture>,
    /// Anisotropy in [0, 1] (Burley 2012: αx = α / √(1 − 0.9 a), αy = α · √(1 − 0.9 a)).
    pub anisotropic: f32,
    /// Relative IOR of the dielectric interface (interior / exterior, > 1).
    pub eta: f32,
    /// Fraction of the dielectric Fresnel tinted by the base colour's hue (Mitsuba `spec_tint`).
    pub specular_tint: f32,
    /// Multiplier on the dielectric specular reflection (glTF `KHR_materials_specular`; 1 = none).
    pub specular_color: Rgb,
    /// Specular transmission weight in [0, 1] (Mitsuba `spec_trans`).
    pub transmission: f32,
    /// Thin-walled: transmission does not bend or enter a volume.
    pub thin: bool,
    /// Clearcoat weight in [0, 1].
    pub clearcoat: f32,
    /// GTR1 roughness α of the clearcoat lobe.
    pub clearcoat_alpha: f32,
    /// Tangent-space normal map.
    pub normal_map: Option<NormalMap>,
    /// Volume absorption for thick transmission (None: clear).
    pub attenuation: Option<Attenuation>,
}

impl Default for Principled {
    /// Mitsuba's defaults: base colour 0.5, roughness 0.5, specular 0.5 (η ≈ 1.4905), no coat.
    fn default() -> Self {
        Self {
            base_color: Texture::Constant(Rgb::splat(0.5)),
            metallic: 0.0,
            roughness: 0.5,
            metallic_roughness: None,
            anisotropic: 0.0,
            eta: eta_from_specular(0.5),
            specular_tint: 0.0,
            specular_color: Rgb::ONE,
            transmission: 0.0,
            thin: false,
            clearcoat: 0.0,
            clearcoat_alpha: clearcoat_alpha_from_gloss(0.0),
            normal_map: None,
            attenuation: None,
        }
    }
}

/// Mitsuba's `specular` → relative IOR: η = 2 / (1 − √(0.08 s)) − 1 (inverse of F0 = 0.08 s).
pub fn eta_from_specular(specular: f32) -> f32 {
    2.0 / (1.0 - (0.08 * specular).sqrt()) - 1.0
}

/// Mitsuba's `clearcoat_gloss` → GTR1 α = lerp(0.1, 0.001, gloss) (Burley 2012 §5.5).
pub fn clearcoat_alpha_from_gloss(gloss: f32) -> f32 {
    0.1 + (0.001 - 0.1) * gloss
}

impl Principled {
    /// True when the diffuse lobe can have weight somewhere on the surface.
    pub fn has_diffuse(&self) -> bool {
        self.transmission < 1.0 && (self.metallic < 1.0 || self.metallic_roughness.is_some())
    }

    /// True when the transmission lobe can have weight somewhere on the surface.
    pub fn has_transmission(&self) -> bool {
        self.transmission > 0.0 && (self.metallic < 1.0 || self.metallic_roughness.is_some())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specular_half_is_mitsubas_default_eta() {
        // F0 = 0.04 ⇔ η = 1.5; Mitsuba's default specular 0.5 gives F0 = 0.04.
        assert!((eta_from_specular(0.5) - 1.5).abs() < 1e-5);
        assert!((clearcoat_alpha_from_gloss(1.0) - 0.001).abs() < 1e-7);
    }
}
