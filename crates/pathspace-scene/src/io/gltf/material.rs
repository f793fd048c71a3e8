//! glTF metallic-roughness materials and their extensions as pathspace materials: the
//! principled BSDF (mapping table in [`crate::principled`]), except that a non-metal without
//! specular reflection (`KHR_materials_specular` `specularFactor` 0), transmission or clearcoat
//! is glTF's Lambertian diffuse BRDF exactly, and becomes pathspace's `diffuse`. Emission
//! (`emissiveFactor` × `KHR_materials_emissive_strength`, times the mean of `emissiveTexture`)
//! makes the shapes that use the material area lights.

use super::Loader;
use super::data::resolve;
use crate::Material;
use crate::error::SceneError;
use crate::limits::{IOR_RANGE, MAX_EMISSION};
use crate::principled::{Attenuation, NormalMap, Principled};
use crate::texture::{Bitmap, Texture};
use pathspace_math::Rgb;
use std::collections::HashMap;
use std::sync::Arc;

/// The file's materials, their names and emission, and the glTF default material.
pub struct MaterialTable {
    /// One per glTF material, in file order.
    pub materials: Vec<Material>,
    /// Their names (the file's, else `material_N`).
    pub names: Vec<String>,
    /// Emitted radiance of each, if it emits.
    pub emission: Vec<Option<Rgb>>,
    /// glTF's default material (white, metallic 1, roughness 1) for primitives without one.
    pub default: Material,
}

impl MaterialTable {
    /// Id of the default material, which the loader appends after the file's.
    pub fn default_id(&self) -> crate::MaterialId {
        crate::MaterialId(self.materials.len() as u32)
    }
}

/// Read every material of the file.
pub fn build_all(loader: &mut Loader) -> Result<MaterialTable, SceneError> {
    let doc = loader.doc.clone();
    let mut cache = HashMap::new();
    let mut table = MaterialTable {
        materials: vec![],
        names: vec![],
        emission: vec![],
        default: Material::Principled(Box::new(Principled {
            base_color: Texture::Constant(Rgb::ONE),
            metallic: 1.0,
            roughness: 1.0,
            eta: 1.5,
            specular_color: Rgb::ONE,
            thin: true,
            clearcoat: 0.0,
            ..Principled::default()
        })),
    };
    for m in doc.materials() {
        let i = m.index().unwrap_or(0);
        let name = m.name().map_or(format!("material_{i}"), str::to_string);
        let what = format!("material {i} ('{name}')");
        let (material, emission) = material(loader, &mut cache, &m, &what)?;
        table.materials.push(material);
        table.names.push(name);
        table.emission.push(emission);
    }
    Ok(table)
}

/// A factor that must be finite and within `lo..=hi`.
fn factor(
    loader: &Loader,
    what: &str,
    field: &str,
    v: f32,
    lo: f32,
    hi: f32,
) -> Result<f32, SceneError> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(loader.invalid(format!(
            "{what}: {field} must be between {lo} and {hi}, found {v}"
        )))
    }
}

fn material(
    loader: &mut Loader,
    cache: &mut HashMap<(usize, bool), Arc<Bitmap>>,
    m: &gltf::Material,
    what: &str,
) -> Result<(Material, Option<Rgb>), SceneError> {
    let pbr = m.pbr_metallic_roughness();
    let [r, g, b, _alpha] = pbr.base_color_factor();
    for (k, v) in [r, g, b].into_iter().enumerate() {
        factor(loader, what, &format!("baseColorFactor[{k}]"), v, 0.0, 1.0)?;
    }
    let base = Rgb::new(r, g, b);
    let base_color = match pbr.base_color_texture() {
        None => Texture::Constant(base),
        Some(info) => {
            let bitmap = texture(loader, cache, &info.texture(), true, what, info.tex_coord())?;
            Texture::Bitmap(scaled(bitmap, base))
        }
    };
    let metallic = factor(
        loader,
        what,
        "metallicFactor",
        pbr.metallic_factor(),
        0.0,
        1.0,
    )?;
    let roughness = factor(
        loader,
        what,
        "roughnessFactor",
        pbr.roughness_factor(),
        0.0,
        1.0,
    )?;
    let metallic_roughness = match pbr.metallic_roughness_texture() {
        None => None,
        Some(info) => Some(Texture::Bitmap(texture(
            loader,
            cache,
            &info.texture(),
            false,
            what,
            info.tex_coord(),
        )?)),
    };
    let normal_map = match m.normal_texture() {
        None => None,
        Some(n) => Some(NormalMap {
            map: texture(loader, cache, &n.texture(), false, what, n.tex_coord())?,
            scale: n.scale(),
        }),
    };
    let ior = m.ior().unwrap_or(1.5);
    let eta = factor(
        loader,
        what,
        "KHR_materials_ior ior",
        ior,
        IOR_RANGE.0,
        IOR_RANGE.1,
    )?
    .max(1.0 + 1e-4);
    let transmission = match m.transmission() {
        None => 0.0,
        Some(t) => {
            if t.transmission_texture().is_some() {
                warn(
                    loader,
                    what,
                    "transmissionTexture is not supported: the factor is used",
                );
            }
            factor(
                loader,
                what,
                "transmissionFactor",
                t.transmission_factor(),
                0.0,
                1.0,
            )?
        }
    };
    let (thin, attenuation) = match m.volume() {
        None => (true, None),
        Some(v) => {
            let thickness = factor(
                loader,
                what,
                "thicknessFactor",
                v.thickness_factor(),
                0.0,
                f32::MAX,
            )?;
            let distance = v.attenuation_distance();
            let color = Rgb::from(v.attenuation_color());
            let attenuation =
                (distance.is_finite() && distance > 0.0).then_some(Attenuation { color, distance });
            (thickness == 0.0, attenuation)
        }
    };
    let specular_color = match m.specular() {
        None => Rgb::ONE,
        Some(s) => {
            if s.specular_texture().is_some() || s.specular_color_texture().is_some() {
                warn(
                    loader,
                    what,
                    "KHR_materials_specular textures are not supported: the factors are used",
                );
            }
            let f = factor(
                loader,
                what,
                "specularFactor",
                s.specular_factor(),
                0.0,
                1.0,
            )?;
            Rgb::from(s.specular_color_factor()) * f
        }
    };
    let (clearcoat, clearcoat_alpha) = clearcoat(loader, m, what)?;
    let emission = emission(loader, cache, m, what)?;
    if m.alpha_mode() != gltf::material::AlphaMode::Opaque {
        warn(
            loader,
            what,
            "alphaMode is not supported: the surface is opaque",
        );
    }
    let lambertian = metallic == 0.0
        && metallic_roughness.is_none()
        && specular_color == Rgb::ZERO
        && transmission == 0.0
        && clearcoat == 0.0
        && normal_map.is_none();
    // Perfectly smooth, fully transmissive glass without a volume tint: a delta interface
    // (S^R, S^T), which path expressions like `L S+ D E` name as artists expect. Principled
    // would clamp the roughness to α = 0.001, making it glossy (G) and the caustic of a point
    // light unreachable by next-event estimation.
    let smooth_glass = metallic == 0.0
        && roughness == 0.0
        && metallic_roughness.is_none()
        && transmission == 1.0
        && clearcoat == 0.0
        && normal_map.is_none()
        && attenuation.is_none();
    let material = if lambertian {
        Material::Diffuse {
            reflectance: base_color,
        }
    } else if smooth_glass {
        let (specular_reflectance, specular_transmittance) =
            (Texture::Constant(specular_color), base_color);
        if thin {
            Material::ThinDielectric {
                eta,
                specular_reflectance,
                specular_transmittance,
            }
        } else {
            Material::Dielectric {
                eta,
                specular_reflectance,
                specular_transmittance,
            }
        }
    } else {
        Material::Principled(Box::new(Principled {
            base_color,
            metallic,
            roughness,
            metallic_roughness,
            anisotropic: 0.0,
            eta,
            specular_tint: 0.0,
            specular_color,
            transmission,
            thin,
            clearcoat,
            clearcoat_alpha,
            normal_map,
            attenuation,
        }))
    };
    Ok((material, emission))
}

/// `KHR_materials_clearcoat` (read from the raw JSON: the gltf crate has no type for it).
fn clearcoat(loader: &Loader, m: &gltf::Material, what: &str) -> Result<(f32, f32), SceneError> {
    let Some(ext) = m.extension_value("KHR_materials_clearcoat") else {
        return Ok((0.0, 0.001));
    };
    let get =
        |key: &str, default: f64| ext.get(key).and_then(|v| v.as_f64()).unwrap_or(default) as f32;
    let weight = factor(
        loader,
        what,
        "clearcoatFactor",
        get("clearcoatFactor", 0.0),
        0.0,
        1.0,
    )?;
    let r = factor(
        loader,
        what,
        "clearcoatRoughnessFactor",
        get("clearcoatRoughnessFactor", 0.0),
        0.0,
        1.0,
    )?;
    if [
        "clearcoatTexture",
        "clearcoatRoughnessTexture",
        "clearcoatNormalTexture",
    ]
    .iter()
    .any(|k| ext.get(*k).is_some())
    {
        warn(
            loader,
            what,
            "KHR_materials_clearcoat textures are not supported: the factors are used",
        );
    }
    Ok((weight, (r * r).max(0.001)))
}

/// Emitted radiance: factor × strength, times the texture's mean (a constant per shape).
fn emission(
    loader: &mut Loader,
    cache: &mut HashMap<(usize, bool), Arc<Bitmap>>,
    m: &gltf::Material,
    what: &str,
) -> Result<Option<Rgb>, SceneError> {
    let strength = m.emissive_strength().unwrap_or(1.0);
    let mut e = Rgb::from(m.emissive_factor()) * strength;
    if let Some(info) = m.emissive_texture() {
        let t = texture(loader, cache, &info.texture(), true, what, info.tex_coord())?;
        warn(
            loader,
            what,
            "emissiveTexture: the shape emits its mean colour uniformly",
        );
        e *= t.mean();
    }
    let ok = |v: f32| v.is_finite() && (0.0..=MAX_EMISSION).contains(&v);
    if !(ok(e.x) && ok(e.y) && ok(e.z)) {
        return Err(loader.invalid(format!(
            "{what}: emissiveFactor × emissive strength must be finite and between 0 and {MAX_EMISSION:e}"
        )));
    }
    Ok((e != Rgb::ZERO).then_some(e))
}

fn warn(loader: &Loader, what: &str, message: &str) {
    tracing::warn!("{}: {what}: {message}", loader.file.display());
}

/// A copy of `b` with every texel multiplied by `factor` (glTF factors scale their textures).
fn scaled(b: Arc<Bitmap>, factor: Rgb) -> Arc<Bitmap> {
    if factor == Rgb::ONE {
        return b;
    }
    Arc::new(Bitmap {
        texels: b.texels.iter().map(|t| *t * factor).collect(),
        ..(*b).clone()
    })
}

/// The bitmap of a texture's image (decoded once per colour space).
fn texture(
    loader: &mut Loader,
    cache: &mut HashMap<(usize, bool), Arc<Bitmap>>,
    t: &gltf::Texture,
    srgb: bool,
    what: &str,
    tex_coord: u32,
) -> Result<Arc<Bitmap>, SceneError> {
    if tex_coord != 0 {
        warn(
            loader,
            what,
            "textures on TEXCOORD_1 and later are looked up with TEXCOORD_0",
        );
    }
    let image = t.source();
    let key = (image.index(), srgb);
    if let Some(b) = cache.get(&key) {
        return Ok(b.clone());
    }
    let label = format!("image {} of {what}", image.index());
    let decoded = match image.source() {
        gltf::image::Source::View { view, .. } => {
            let buffer = &loader.buffers[view.buffer().index()];
            let bytes = view
                .offset()
                .checked_add(view.length())
                .and_then(|end| buffer.get(view.offset()..end))
                .ok_or_else(|| {
                    loader.invalid(format!(
                        "{label}: bufferView {} exceeds its buffer",
                        view.index()
                    ))
                })?;
            image::load_from_memory(bytes)
        }
        gltf::image::Source::Uri { uri, .. } if uri.starts_with("data:") => {
            let data = gltf::buffer::Data::from_source(gltf::buffer::Source::Uri(uri), None)
                .map_err(|e| loader.invalid(format!("{label}: bad data URI: {e}")))?;
            image::load_from_memory(&data.0)
        }
        gltf::image::Source::Uri { uri, .. } => {
            let path = resolve(loader, uri, &label)?;
            image::open(&path).map_err(|e| match e {
                image::ImageError::IoError(io) => image::ImageError::IoError(std::io::Error::new(
                    io.kind(),
                    format!("{}: {io}", path.display()),
                )),
                other => other,
            })
        }
    }
    .map_err(|e| loader.invalid(format!("{label}: cannot decode: {e}")))?;
    let b = Arc::new(Bitmap::from_image(decoded, srgb));
    cache.insert(key, b.clone());
    Ok(b)
}
