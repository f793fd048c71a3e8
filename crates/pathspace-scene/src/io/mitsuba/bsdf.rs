//! Mitsuba BSDF and texture elements → [`Material`] and [`Texture`].

use super::elements::SceneBuilder;
use super::props::Props;
use super::tables::{CONDUCTOR_NAMES, IOR_NAMES, lookup_conductor, lookup_ior};
use crate::error::SceneError;
use crate::limits::{ALPHA_RANGE, IOR_RANGE, MAX_CONDUCTOR_IOR};
use crate::material::{Distribution, Material};
use crate::principled::{Principled, clearcoat_alpha_from_gloss, eta_from_specular};
use crate::texture::{Bitmap, Texture};
use pathspace_math::Rgb;
use roxmltree::Node;
use std::sync::Arc;

const BSDF_TYPES: &str = "diffuse, conductor, roughconductor, dielectric, thindielectric, roughdielectric, plastic, roughplastic, principled, twosided";

impl<'a, 'input> SceneBuilder<'_, 'a, 'input> {
    /// A texture-valued parameter: `<rgb>`/`<float>`/`<spectrum>`, a nested `<texture>`, or a
    /// `<ref name=...>` to a named texture.
    fn texture_param(
        &mut self,
        node: Node<'a, 'input>,
        props: &Props,
        name: &str,
        default: Rgb,
    ) -> Result<Texture, SceneError> {
        // Reflectances and transmittances are albedos: more than 1 creates energy, less than 0
        // makes negative pixels.
        let albedo = |v: f32| (0.0..=1.0).contains(&v);
        if let Some(c) = props.rgb_where(self.ctx, name, albedo, "in [0, 1] in every channel")? {
            return Ok(Texture::Constant(c));
        }
        for child in node
            .children()
            .filter(|c| c.is_element() && c.attribute("name") == Some(name))
        {
            match child.tag_name().name() {
                "texture" => return self.texture(child),
                "ref" => {
                    let id = self.ctx.required_attr(child, "id")?;
                    return self.textures.get(&id).cloned().ok_or_else(|| {
                        self.ctx.invalid(
                            child,
                            format!("no texture with id '{id}' was defined before this reference"),
                        )
                    });
                }
                _ => {}
            }
        }
        Ok(Texture::Constant(default))
    }

    /// A `<texture>` element.
    pub(super) fn texture(&mut self, node: Node<'a, 'input>) -> Result<Texture, SceneError> {
        let ty = self.ctx.required_attr(node, "type")?;
        let props = Props::parse(self.ctx, node)?;
        let tex = match ty.as_str() {
            "bitmap" => {
                let (file, fnode) = props.string(self.ctx, "filename")?.ok_or_else(|| {
                    self.ctx
                        .invalid(node, "bitmap texture needs a 'filename' string")
                })?;
                let raw = props.bool(self.ctx, "raw", false)?;
                let path = self.ctx.resolve(fnode, &file)?;
                let bitmap = Bitmap::load(&path, !raw).map_err(|message| SceneError::Asset {
                    at: self.ctx.loc(fnode),
                    path: path.clone(),
                    message,
                })?;
                Texture::Bitmap(Arc::new(bitmap))
            }
            other => return Err(self.unknown(node, "texture", other, "bitmap")),
        };
        props.warn_unused(self.ctx);
        Ok(tex)
    }

    /// An IOR given as a number or a material name.
    fn ior(&self, props: &Props, name: &str, default: f32) -> Result<f32, SceneError> {
        if props.is_string(name)
            && let Some((s, n)) = props.string(self.ctx, name)?
        {
            return lookup_ior(&s).ok_or_else(|| {
                self.ctx.invalid(
                    n,
                    format!("unknown IOR name '{s}' (expected a number or one of: {IOR_NAMES})"),
                )
            });
        }
        let (lo, hi) = IOR_RANGE;
        props.float_where(
            self.ctx,
            name,
            default,
            |v| (lo..=hi).contains(&v),
            &format!("from {lo} to {hi} (or a material name)"),
        )
    }

    fn eta_ratio(&self, node: Node, props: &Props, int_default: f32) -> Result<f32, SceneError> {
        let int_ior = self.ior(props, "int_ior", int_default)?;
        let ext_ior = self.ior(props, "ext_ior", 1.000277)?;
        if !(int_ior > 0.0 && ext_ior > 0.0) {
            return Err(self
                .ctx
                .invalid(node, "int_ior and ext_ior must be positive"));
        }
        // Named IORs (a table of real materials) are within the same range as numbers.
        Ok(int_ior / ext_ior)
    }

    fn distribution(&self, props: &Props) -> Result<Distribution, SceneError> {
        match props.string(self.ctx, "distribution")? {
            None => Ok(Distribution::Beckmann),
            Some((s, n)) => match s.as_str() {
                "beckmann" => Ok(Distribution::Beckmann),
                "ggx" => Ok(Distribution::Ggx),
                _ => Err(self.ctx.invalid(
                    n,
                    format!("unknown microfacet distribution '{s}' (expected beckmann or ggx)"),
                )),
            },
        }
    }

    fn alpha(&self, node: Node, props: &Props) -> Result<(f32, f32), SceneError> {
        let (lo, hi) = ALPHA_RANGE;
        let ok = |v: f32| (lo..=hi).contains(&v);
        let expected = format!("a roughness from {lo:e} to {hi}");
        let a = props.float_where(self.ctx, "alpha", 0.1, ok, &expected)?;
        let au = props.float_where(self.ctx, "alpha_u", a, ok, &expected)?;
        let av = props.float_where(self.ctx, "alpha_v", a, ok, &expected)?;
        if !(au > 0.0 && av > 0.0) {
            return Err(self.ctx.invalid(node, "roughness 'alpha' must be positive"));
        }
        Ok((au, av))
    }

    fn conductor_ior(&self, props: &Props) -> Result<(Rgb, Rgb), SceneError> {
        let (mut eta, mut k) = match props.string(self.ctx, "material")? {
            None => lookup_conductor("none").unwrap(),
            Some((s, n)) => lookup_conductor(&s).ok_or_else(|| {
                self.ctx.invalid(
                    n,
                    format!(
                        "unknown conductor '{s}' (expected one of: {CONDUCTOR_NAMES}, or eta/k)"
                    ),
                )
            })?,
        };
        let ok = |v: f32| (0.0..=MAX_CONDUCTOR_IOR).contains(&v);
        let expected = format!("from 0 to {MAX_CONDUCTOR_IOR} in every channel");
        if let Some(e) = props.rgb_where(self.ctx, "eta", ok, &expected)? {
            eta = e;
        }
        if let Some(kk) = props.rgb_where(self.ctx, "k", ok, &expected)? {
            k = kk;
        }
        Ok((eta, k))
    }

    /// Mitsuba 3's `principled` parameters (see [`crate::principled`] for their meaning).
    fn principled(
        &mut self,
        node: Node<'a, 'input>,
        props: &Props,
    ) -> Result<Principled, SceneError> {
        const SCALARS: [&str; 8] = [
            "roughness",
            "metallic",
            "specular",
            "spec_tint",
            "anisotropic",
            "clearcoat",
            "clearcoat_gloss",
            "spec_trans",
        ];
        if let Some(t) = node.children().find(|c| {
            matches!(c.tag_name().name(), "texture" | "ref")
                && c.attribute("name").is_some_and(|n| SCALARS.contains(&n))
        }) {
            return Err(self.ctx.invalid(
                t,
                "principled: only 'base_color' may be a texture here; give a <float> value",
            ));
        }
        // Sheen and fake subsurface are not modelled: reject them rather than render wrongly.
        for name in ["sheen", "sheen_tint", "flatness"] {
            if props.float(self.ctx, name, 0.0)? != 0.0 {
                return Err(self.ctx.invalid(
                    node,
                    format!("principled: '{name}' is not supported (only 0)"),
                ));
            }
        }
        // Sampling rates change the noise, not the expectation: accepted and not used.
        for name in [
            "diffuse_reflectance_sampling_rate",
            "main_specular_sampling_rate",
            "clearcoat_sampling_rate",
        ] {
            props.float(self.ctx, name, 1.0)?;
        }
        let unit = |s: &Self, name: &str, default: f32| {
            props.float_where(
                s.ctx,
                name,
                default,
                |v| (0.0..=1.0).contains(&v),
                "from 0 to 1",
            )
        };
        let spec_trans = unit(self, "spec_trans", 0.0)?;
        let eta = match (props.has("eta"), props.has("specular")) {
            (true, true) => {
                return Err(self.ctx.invalid(
                    node,
                    "principled: give either 'eta' or 'specular', not both",
                ));
            }
            (true, false) => {
                let (lo, hi) = IOR_RANGE;
                let eta = props.float_where(
                    self.ctx,
                    "eta",
                    1.5,
                    |v| (lo..=hi).contains(&v),
                    &format!("from {lo} to {hi}"),
                )?;
                // Mitsuba: η = 1 is not plausible for transmission.
                if spec_trans > 0.0 && eta == 1.0 {
                    1.001
                } else {
                    eta
                }
            }
            _ => {
                let s = unit(self, "specular", 0.5)?;
                eta_from_specular(if spec_trans > 0.0 && s == 0.0 {
                    1e-3
                } else {
                    s
                })
            }
        };
        Ok(Principled {
            base_color: self.texture_param(node, props, "base_color", Rgb::splat(0.5))?,
            metallic: unit(self, "metallic", 0.0)?,
            roughness: unit(self, "roughness", 0.5)?,
            anisotropic: unit(self, "anisotropic", 0.0)?,
            eta,
            specular_tint: unit(self, "spec_tint", 0.0)?,
            transmission: spec_trans,
            clearcoat: unit(self, "clearcoat", 0.0)?,
            clearcoat_alpha: clearcoat_alpha_from_gloss(unit(self, "clearcoat_gloss", 0.0)?),
            ..Principled::default()
        })
    }

    /// A `<bsdf>` element.
    pub(super) fn bsdf(&mut self, node: Node<'a, 'input>) -> Result<Material, SceneError> {
        let ty = self.ctx.required_attr(node, "type")?;
        let props = Props::parse(self.ctx, node)?;
        let spec_r = |s: &mut Self| s.texture_param(node, &props, "specular_reflectance", Rgb::ONE);
        let m = match ty.as_str() {
            "diffuse" => Material::Diffuse {
                reflectance: self.texture_param(node, &props, "reflectance", Rgb::splat(0.5))?,
            },
            "conductor" => {
                let (eta, k) = self.conductor_ior(&props)?;
                Material::Conductor {
                    eta,
                    k,
                    specular_reflectance: spec_r(self)?,
                }
            }
            "roughconductor" => {
                let (eta, k) = self.conductor_ior(&props)?;
                Material::RoughConductor {
                    distribution: self.distribution(&props)?,
                    alpha: self.alpha(node, &props)?,
                    eta,
                    k,
                    specular_reflectance: spec_r(self)?,
                }
            }
            "dielectric" | "thindielectric" | "roughdielectric" => {
                let eta = self.eta_ratio(node, &props, 1.5046)?;
                let specular_reflectance = spec_r(self)?;
                let specular_transmittance =
                    self.texture_param(node, &props, "specular_transmittance", Rgb::ONE)?;
                match ty.as_str() {
                    "dielectric" => Material::Dielectric {
                        eta,
                        specular_reflectance,
                        specular_transmittance,
                    },
                    "thindielectric" => Material::ThinDielectric {
                        eta,
                        specular_reflectance,
                        specular_transmittance,
                    },
                    _ => Material::RoughDielectric {
                        distribution: self.distribution(&props)?,
                        alpha: self.alpha(node, &props)?.0,
                        eta,
                        specular_reflectance,
                        specular_transmittance,
                    },
                }
            }
            "plastic" | "roughplastic" => {
                let eta = self.eta_ratio(node, &props, 1.49)?;
                let diffuse_reflectance =
                    self.texture_param(node, &props, "diffuse_reflectance", Rgb::splat(0.5))?;
                let specular_reflectance = spec_r(self)?;
                let nonlinear = props.bool(self.ctx, "nonlinear", false)?;
                if ty == "plastic" {
                    Material::Plastic {
                        diffuse_reflectance,
                        specular_reflectance,
                        eta,
                        nonlinear,
                    }
                } else {
                    Material::RoughPlastic {
                        distribution: self.distribution(&props)?,
                        alpha: self.alpha(node, &props)?.0,
                        diffuse_reflectance,
                        specular_reflectance,
                        eta,
                        nonlinear,
                    }
                }
            }
            "principled" => Material::Principled(Box::new(self.principled(node, &props)?)),
            "twosided" => {
                let inner: Vec<Node> = node
                    .children()
                    .filter(|c| c.is_element() && matches!(c.tag_name().name(), "bsdf" | "ref"))
                    .collect();
                match inner.as_slice() {
                    [one] => {
                        let m = if one.tag_name().name() == "ref" { self.material_ref(*one)?.1 } else { self.bsdf(*one)? };
                        // A two-sided BSDF is already two-sided: nesting adds nothing.
                        match m {
                            Material::TwoSided(_) => m,
                            m => Material::TwoSided(Box::new(m)),
                        }
                    }
                    [] => return Err(self.ctx.invalid(node, "twosided needs one nested <bsdf>")),
                    _ => return Err(self.ctx.invalid(node, "twosided with different front and back BSDFs is not supported; give one nested <bsdf>")),
                }
            }
            other => return Err(self.unknown(node, "bsdf", other, BSDF_TYPES)),
        };
        props.warn_unused(self.ctx);
        Ok(m)
    }
}
