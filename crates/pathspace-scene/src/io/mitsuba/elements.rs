//! Walks a Mitsuba 3 scene document and builds the [`Scene`]: shapes, emitters, sensor,
//! integrator; BSDFs and textures are in `bsdf.rs`.

use super::Ctx;
use super::props::Props;
use crate::camera::{Camera, FovAxis};
use crate::error::SceneError;
use crate::light::{Light, LightKind};
use crate::limits::{MAX_COORDINATE, MAX_EMISSION, MAX_FILTER_STDDEV};
use crate::material::{Material, MaterialId};
use crate::mesh::TriangleMesh;
use crate::object::ObjectKind;
use crate::settings::ReconstructionFilter;
use crate::shape::{Shape, ShapeInstance};
use crate::texture::Texture;
use crate::track::Track;
use crate::{Scene, io};
use pathspace_math::{Rgb, Transform, Vec3};
use roxmltree::Node;
use std::collections::HashMap;
use std::sync::Arc;

const SHAPE_TYPES: &str = "obj, ply, sphere, rectangle, cube, disk";
const EMITTER_TYPES: &str = "area (inside a shape), point, spot, directional, constant, envmap";

/// Builds a scene from the document's elements.
pub struct SceneBuilder<'c, 'a, 'input> {
    pub(super) ctx: &'c Ctx<'a, 'input>,
    scene: Scene,
    materials_by_id: HashMap<String, MaterialId>,
    pub(super) textures: HashMap<String, Texture>,
    default_material: Option<MaterialId>,
}

impl<'c, 'a, 'input> SceneBuilder<'c, 'a, 'input> {
    /// A builder over a parsed document.
    pub fn new(ctx: &'c Ctx<'a, 'input>) -> Self {
        Self {
            ctx,
            scene: Scene::default(),
            materials_by_id: HashMap::new(),
            textures: HashMap::new(),
            default_material: None,
        }
    }

    pub(super) fn unknown(
        &self,
        node: Node,
        tag: &str,
        plugin: &str,
        supported: &str,
    ) -> SceneError {
        SceneError::UnknownPlugin {
            at: self.ctx.loc(node),
            tag: tag.into(),
            plugin: plugin.into(),
            supported: supported.into(),
        }
    }

    /// Walk the `<scene>` element.
    pub fn build(mut self, root: Node<'a, 'input>) -> Result<Scene, SceneError> {
        let mut have_sensor = false;
        for node in root.children().filter(|c| c.is_element()) {
            match node.tag_name().name() {
                "default" => {}
                "integrator" => self.integrator(node)?,
                "sensor" => {
                    if have_sensor {
                        tracing::warn!(
                            "{}: ignoring a second <sensor>; pathspace renders the first",
                            self.ctx.loc(node)
                        );
                        continue;
                    }
                    have_sensor = true;
                    self.sensor(node)?;
                }
                "bsdf" => {
                    let id = self.ctx.attr(node, "id")?;
                    let m = self.bsdf(node)?;
                    self.add_material(node, id, m)?;
                }
                "texture" => {
                    let id = self.ctx.required_attr(node, "id")?;
                    let t = self.texture(node)?;
                    self.textures.insert(id, t);
                }
                "shape" => self.shape(node)?,
                "emitter" => self.emitter(node)?,
                other => {
                    return Err(self.unknown(
                        node,
                        "scene element",
                        other,
                        "default, integrator, sensor, bsdf, texture, shape, emitter",
                    ));
                }
            }
        }
        if !have_sensor {
            tracing::warn!(
                "{}: no <sensor>; using a default camera at the origin",
                self.ctx.file.display()
            );
        }
        Ok(self.scene)
    }

    fn check_unique_name(&self, node: Node, name: &Option<String>) -> Result<(), SceneError> {
        if let Some(n) = name
            && self.scene.objects.iter().any(|o| &o.name == n)
        {
            return Err(self
                .ctx
                .invalid(node, format!("the id '{n}' is used by an earlier object")));
        }
        Ok(())
    }

    fn add_material(
        &mut self,
        node: Node,
        id: Option<String>,
        m: Material,
    ) -> Result<MaterialId, SceneError> {
        let mid = MaterialId(self.scene.materials.len() as u32);
        let name = id.clone().unwrap_or_else(|| format!("bsdf_{}", mid.0));
        if let Some(id) = id {
            if self.materials_by_id.contains_key(&id) {
                return Err(self
                    .ctx
                    .invalid(node, format!("a bsdf with id '{id}' was already defined")));
            }
            self.materials_by_id.insert(id, mid);
        }
        self.scene.materials.push(m);
        self.scene.material_names.push(name);
        Ok(mid)
    }

    /// Resolve `<ref id=...>` to a defined material.
    pub(super) fn material_ref(&self, node: Node) -> Result<(MaterialId, Material), SceneError> {
        let id = self.ctx.required_attr(node, "id")?;
        let mid = *self.materials_by_id.get(&id).ok_or_else(|| {
            self.ctx.invalid(
                node,
                format!("no bsdf with id '{id}' was defined before this reference"),
            )
        })?;
        Ok((mid, self.scene.materials[mid.0 as usize].clone()))
    }

    fn integrator(&mut self, node: Node) -> Result<(), SceneError> {
        let ty = self.ctx.required_attr(node, "type")?;
        if ty != "path" {
            return Err(self.unknown(
                node,
                "integrator",
                &ty,
                "path (choose others with the CLI's --integrator)",
            ));
        }
        let props = Props::parse(self.ctx, node)?;
        let s = &mut self.scene.settings.integrator;
        s.kind = ty;
        s.max_depth = props.int_in(self.ctx, "max_depth", -1, -1..=i32::MAX as i64)? as i32;
        let rr = props.int_in(self.ctx, "rr_depth", 5, 1..=i32::MAX as i64)?;
        if s.max_depth == 0 {
            return Err(self.ctx.invalid(
                node,
                "max_depth must be -1 (unlimited) or positive, found 0",
            ));
        }
        s.rr_depth = rr as u32;
        props.int(self.ctx, "samples_per_pass", 0)?;
        props.bool(self.ctx, "hide_emitters", false)?;
        props.warn_unused(self.ctx);
        Ok(())
    }

    fn sensor(&mut self, node: Node) -> Result<(), SceneError> {
        let ty = self.ctx.required_attr(node, "type")?;
        if ty != "perspective" {
            return Err(self.unknown(node, "sensor", &ty, "perspective"));
        }
        let props = Props::parse(self.ctx, node)?;
        let fov_axis = match props.string(self.ctx, "fov_axis")? {
            None => FovAxis::X,
            Some((s, n)) => match s.as_str() {
                "x" => FovAxis::X,
                "y" => FovAxis::Y,
                "diagonal" => FovAxis::Diagonal,
                "smaller" => FovAxis::Smaller,
                "larger" => FovAxis::Larger,
                _ => {
                    return Err(self.ctx.invalid(
                        n,
                        format!(
                            "unknown fov_axis '{s}' (expected x, y, diagonal, smaller, larger)"
                        ),
                    ));
                }
            },
        };
        let fov = if props.has("fov") {
            props.float(self.ctx, "fov", 45.0)?
        } else if let Some((fl, n)) = props.string(self.ctx, "focal_length")? {
            let mm = super::props::parse_f32(fl.trim_end_matches("mm"))
                .filter(|&mm| mm > 0.0)
                .ok_or_else(|| {
                    self.ctx.invalid(
                        n,
                        format!("expected a positive focal length like '50mm', found '{fl}'"),
                    )
                })?;
            // Mitsuba: focal length on a 36 x 24 mm film, measured along the diagonal.
            return self.finish_sensor(
                node,
                props,
                2.0 * (36f32.hypot(24.0) / (2.0 * mm)).atan().to_degrees(),
                FovAxis::Diagonal,
            );
        } else {
            45.0
        };
        if !(fov > 0.0 && fov < 180.0) {
            return Err(self.ctx.invalid(
                node,
                format!("fov must be in (0, 180) degrees, found {fov}"),
            ));
        }
        self.finish_sensor(node, props, fov, fov_axis)
    }

    fn finish_sensor(
        &mut self,
        node: Node,
        props: Props,
        fov: f32,
        fov_axis: FovAxis,
    ) -> Result<(), SceneError> {
        let to_world = props.transform(self.ctx, "to_world")?;
        let near_clip = props.float_where(
            self.ctx,
            "near_clip",
            1e-2,
            |v| v > 0.0,
            "a positive distance",
        )?;
        let far_clip = props.float_where(
            self.ctx,
            "far_clip",
            1e4,
            |v| v > near_clip,
            "a distance beyond near_clip",
        )?;
        props.float(self.ctx, "focus_distance", 0.0)?;
        props.warn_unused(self.ctx);
        self.scene.camera = Camera {
            to_world: Track::Constant(to_world),
            fov,
            fov_axis,
            near_clip,
            far_clip,
        };
        for child in node.children().filter(|c| c.is_element()) {
            match child.tag_name().name() {
                "sampler" => {
                    let p = Props::parse(self.ctx, child)?;
                    let spp = p.int_in(self.ctx, "sample_count", 4, 1..=u32::MAX as i64)?;
                    self.scene.settings.spp = spp as u32;
                    p.int(self.ctx, "seed", 0)?;
                    p.warn_unused(self.ctx);
                    let ty = self.ctx.attr(child, "type")?.unwrap_or_default();
                    if ty != "independent" {
                        tracing::info!(
                            "{}: sampler '{ty}' is rendered with pathspace's independent sampler",
                            self.ctx.loc(child)
                        );
                    }
                }
                "film" => self.film(child)?,
                _ => {}
            }
        }
        Ok(())
    }

    fn film(&mut self, node: Node) -> Result<(), SceneError> {
        let ty = self.ctx.required_attr(node, "type")?;
        if ty != "hdrfilm" {
            return Err(self.unknown(node, "film", &ty, "hdrfilm"));
        }
        let props = Props::parse(self.ctx, node)?;
        let w = props.int(self.ctx, "width", 768)?;
        let h = props.int(self.ctx, "height", 576)?;
        if !(1..=65536).contains(&w) || !(1..=65536).contains(&h) {
            return Err(self.ctx.invalid(
                node,
                format!("film size {w}x{h} is out of range (1 to 65536)"),
            ));
        }
        props.string(self.ctx, "pixel_format")?;
        props.string(self.ctx, "component_format")?;
        props.string(self.ctx, "file_format")?;
        props.warn_unused(self.ctx);
        let film = &mut self.scene.settings.film;
        film.width = w as u32;
        film.height = h as u32;
        for rf in node
            .children()
            .filter(|c| c.is_element() && c.tag_name().name() == "rfilter")
        {
            let ty = self.ctx.required_attr(rf, "type")?;
            let p = Props::parse(self.ctx, rf)?;
            film.filter = match ty.as_str() {
                "box" => ReconstructionFilter::Box,
                "gaussian" => ReconstructionFilter::Gaussian {
                    stddev: p.float_where(
                        self.ctx,
                        "stddev",
                        0.5,
                        |v| v > 0.0 && v <= MAX_FILTER_STDDEV,
                        &format!("positive and at most {MAX_FILTER_STDDEV} pixels"),
                    )?,
                },
                other => return Err(self.unknown(rf, "rfilter", other, "box, gaussian")),
            };
            p.warn_unused(self.ctx);
        }
        Ok(())
    }

    fn load_mesh(&self, props: &Props, node: Node, ty: &str) -> Result<TriangleMesh, SceneError> {
        let (file, fnode) = props.string(self.ctx, "filename")?.ok_or_else(|| {
            self.ctx
                .invalid(node, format!("{ty} shape needs a 'filename' string"))
        })?;
        let path = self.ctx.resolve(fnode, &file)?;
        if !path.is_file() {
            return Err(SceneError::Asset {
                at: self.ctx.loc(fnode),
                path,
                message: "no such file".into(),
            });
        }
        let loaded = if ty == "obj" {
            io::obj::load_obj(&path)
        } else {
            io::ply::load_ply(&path)
        };
        let mut mesh = loaded.map_err(|message| SceneError::Asset {
            at: self.ctx.loc(fnode),
            path: path.clone(),
            message,
        })?;
        if let Some(i) = mesh.positions.iter().position(|p| !in_range(*p)) {
            return Err(SceneError::Asset {
                at: self.ctx.loc(fnode),
                path,
                message: format!(
                    "vertex {i} is {} (coordinates must be finite and within ±{MAX_COORDINATE:e})",
                    mesh.positions[i]
                ),
            });
        }
        let removed = mesh.remove_degenerate();
        if removed > 0 {
            tracing::debug!("{}: dropped {removed} degenerate triangles", path.display());
        }
        if mesh.indices.is_empty() {
            return Err(SceneError::Asset {
                at: self.ctx.loc(fnode),
                path,
                message: "every triangle is degenerate".into(),
            });
        }
        Ok(mesh)
    }

    fn shape(&mut self, node: Node<'a, 'input>) -> Result<(), SceneError> {
        let ty = self.ctx.required_attr(node, "type")?;
        let name = self.ctx.attr(node, "id")?;
        self.check_unique_name(node, &name)?;
        let props = Props::parse(self.ctx, node)?;
        let to_world = props.transform(self.ctx, "to_world")?;
        let flip_normals = props.bool(self.ctx, "flip_normals", false)?;
        let mesh_shape = |mut mesh: TriangleMesh, face_normals: bool| {
            mesh.transform(&to_world);
            if !mesh.positions.iter().all(|p| in_range(*p)) {
                return Err(self.ctx.invalid(
                    node,
                    format!(
                        "to_world moves vertices beyond ±{MAX_COORDINATE:e} (or to non-finite positions)"
                    ),
                ));
            }
            if face_normals {
                mesh.normals = None;
            } else if mesh.normals.is_none() {
                mesh.compute_vertex_normals();
            }
            mesh.drop_flat_normals();
            if flip_normals {
                mesh.indices.iter_mut().for_each(|t| t.swap(1, 2));
                if let Some(ns) = &mut mesh.normals {
                    ns.iter_mut().for_each(|n| *n = -*n);
                }
            }
            Ok(Shape::Mesh(Arc::new(mesh)))
        };
        let shape = match ty.as_str() {
            "obj" | "ply" => {
                let mesh = self.load_mesh(&props, node, &ty)?;
                mesh_shape(mesh, props.bool(self.ctx, "face_normals", false)?)?
            }
            "rectangle" => mesh_shape(TriangleMesh::rectangle(), false)?,
            "cube" => mesh_shape(TriangleMesh::cube(), true)?,
            "sphere" => {
                let c = props
                    .vec3_in_range(self.ctx, "center")?
                    .unwrap_or(Vec3::ZERO);
                let r = props.float_where(
                    self.ctx,
                    "radius",
                    1.0,
                    |r| r > 0.0 && r <= MAX_COORDINATE,
                    &format!("positive and at most {MAX_COORDINATE:e}"),
                )?;
                let axes = [Vec3::X, Vec3::Y, Vec3::Z].map(|a| to_world.vector(a).length());
                if (axes[0] - axes[1]).abs() > 1e-4 * axes[0]
                    || (axes[0] - axes[2]).abs() > 1e-4 * axes[0]
                {
                    return Err(self.ctx.invalid(
                        node,
                        "a sphere's to_world must scale uniformly (use a mesh for ellipsoids)",
                    ));
                }
                let (center, radius) = (to_world.point(c), r * axes[0]);
                if !(in_range(center) && radius > 0.0 && radius <= MAX_COORDINATE) {
                    return Err(self.ctx.invalid(
                        node,
                        format!(
                            "the sphere's world-space centre {center} or radius {radius} is out of range (positive radius, coordinates within ±{MAX_COORDINATE:e})"
                        ),
                    ));
                }
                Shape::Sphere {
                    center,
                    radius,
                    flip_normals,
                }
            }
            "disk" => {
                let t = if flip_normals {
                    to_world.compose(&Transform::scale(Vec3::new(1.0, 1.0, -1.0)).unwrap())
                } else {
                    to_world
                };
                Shape::Disk { to_world: t }
            }
            other => return Err(self.unknown(node, "shape", other, SHAPE_TYPES)),
        };
        props.warn_unused(self.ctx);

        let mut material = None;
        let mut emitter_node = None;
        for child in node.children().filter(|c| c.is_element()) {
            match child.tag_name().name() {
                "bsdf" => {
                    let id = self.ctx.attr(child, "id")?;
                    let m = self.bsdf(child)?;
                    material = Some(self.add_material(child, id, m)?);
                }
                "ref" => material = Some(self.material_ref(child)?.0),
                "emitter" => emitter_node = Some(child),
                "texture" | "transform" | "float" | "integer" | "boolean" | "string" | "rgb"
                | "spectrum" | "point" | "vector" => {}
                other => {
                    return Err(self.unknown(child, "shape child", other, "bsdf, ref, emitter"));
                }
            }
        }
        let material = match material {
            Some(m) => m,
            None => self.default_material(node)?,
        };
        let shape_index = self.scene.shapes.len();
        let object = self.scene.push_object(name, ObjectKind::Shape(shape_index));
        let mut emission = None;
        if let Some(e) = emitter_node {
            let radiance = self.area_emitter(e)?;
            emission = Some(radiance);
            self.scene.lights.push(Light {
                object,
                kind: LightKind::Area {
                    shape: shape_index,
                    radiance,
                },
            });
        }
        self.scene.shapes.push(ShapeInstance {
            object,
            type_name: ty,
            shape,
            material,
            emission,
        });
        Ok(())
    }

    fn default_material(&mut self, node: Node) -> Result<MaterialId, SceneError> {
        if let Some(m) = self.default_material {
            return Ok(m);
        }
        let m = self.add_material(
            node,
            None,
            Material::Diffuse {
                reflectance: Texture::Constant(Rgb::splat(0.5)),
            },
        )?;
        self.default_material = Some(m);
        Ok(m)
    }

    fn area_emitter(&self, node: Node) -> Result<Rgb, SceneError> {
        let ty = self.ctx.required_attr(node, "type")?;
        if ty != "area" {
            return Err(self.unknown(node, "emitter inside a shape", &ty, "area"));
        }
        let props = Props::parse(self.ctx, node)?;
        let radiance = emission(self.ctx, &props, "radiance")?;
        props.warn_unused(self.ctx);
        Ok(radiance)
    }

    fn emitter(&mut self, node: Node) -> Result<(), SceneError> {
        let ty = self.ctx.required_attr(node, "type")?;
        let name = self.ctx.attr(node, "id")?;
        self.check_unique_name(node, &name)?;
        let props = Props::parse(self.ctx, node)?;
        let to_world = props.transform(self.ctx, "to_world")?;
        let kind = match ty.as_str() {
            "point" => {
                let position = props
                    .vec3_in_range(self.ctx, "position")?
                    .unwrap_or_else(|| to_world.point(Vec3::ZERO));
                LightKind::Point {
                    position,
                    intensity: emission(self.ctx, &props, "intensity")?,
                }
            }
            "spot" => {
                let cutoff_angle = props.float(self.ctx, "cutoff_angle", 20.0)?;
                let beam_width = props.float(self.ctx, "beam_width", cutoff_angle * 0.75)?;
                if !((0.0..=90.0).contains(&cutoff_angle)
                    && cutoff_angle > 0.0
                    && (0.0..=cutoff_angle).contains(&beam_width))
                {
                    return Err(self.ctx.invalid(
                        node,
                        "spot needs 0 < cutoff_angle <= 90 and 0 <= beam_width <= cutoff_angle",
                    ));
                }
                LightKind::Spot {
                    to_world,
                    intensity: emission(self.ctx, &props, "intensity")?,
                    cutoff_angle,
                    beam_width,
                }
            }
            "directional" => {
                let d = props
                    .vec3_in_range(self.ctx, "direction")?
                    .unwrap_or_else(|| to_world.vector(Vec3::Z));
                let direction = d.try_normalize().ok_or_else(|| {
                    self.ctx
                        .invalid(node, "directional light needs a non-zero direction")
                })?;
                LightKind::Directional {
                    direction,
                    irradiance: emission(self.ctx, &props, "irradiance")?,
                }
            }
            "constant" => LightKind::Constant {
                radiance: emission(self.ctx, &props, "radiance")?,
            },
            "envmap" => {
                let (file, fnode) = props
                    .string(self.ctx, "filename")?
                    .ok_or_else(|| self.ctx.invalid(node, "envmap needs a 'filename' string"))?;
                let path = self.ctx.resolve(fnode, &file)?;
                let map = crate::envmap::load(&path).map_err(|message| SceneError::Asset {
                    at: self.ctx.loc(fnode),
                    path: path.clone(),
                    message,
                })?;
                LightKind::EnvMap {
                    map: std::sync::Arc::new(map),
                    scale: props.float_where(
                        self.ctx,
                        "scale",
                        1.0,
                        |v| (0.0..=MAX_EMISSION).contains(&v),
                        &format!("between 0 and {MAX_EMISSION:e}"),
                    )?,
                    to_world,
                }
            }
            "area" => {
                return Err(self
                    .ctx
                    .invalid(node, "an area emitter must be nested inside a <shape>"));
            }
            other => return Err(self.unknown(node, "emitter", other, EMITTER_TYPES)),
        };
        props.warn_unused(self.ctx);
        let light_index = self.scene.lights.len();
        let object = self.scene.push_object(name, ObjectKind::Light(light_index));
        self.scene.lights.push(Light { object, kind });
        Ok(())
    }
}

/// Whether a point is finite with coordinates within ±[`MAX_COORDINATE`].
fn in_range(p: Vec3) -> bool {
    p.to_array().iter().all(|x| x.abs() <= MAX_COORDINATE)
}

/// A light's radiance, intensity or irradiance (white when absent), each channel in
/// [0, [`MAX_EMISSION`]].
fn emission(ctx: &super::Ctx, props: &Props, name: &str) -> Result<Rgb, SceneError> {
    let c = props.rgb_where(
        ctx,
        name,
        |v| (0.0..=MAX_EMISSION).contains(&v),
        &format!("between 0 and {MAX_EMISSION:e} in every channel"),
    )?;
    Ok(c.unwrap_or(Rgb::ONE))
}
