//! The pathspace scene model: objects with stable ids and names, triangle meshes and analytic
//! shapes, materials as sums of typed lobes, lights, a perspective camera and render settings.
//! Loaders for Mitsuba 3 XML, glTF 2.0, OBJ and PLY live in [`io`]; an animated glTF scene is a
//! [`Rig`], evaluated to a [`Scene`] per frame time.

pub mod animation;
pub mod camera;
pub mod envmap;
pub mod error;
pub mod io;
pub mod light;
pub mod limits;
pub mod material;
pub mod mesh;
pub mod names;
pub mod object;
pub mod principled;
pub mod rig;
pub mod settings;
pub mod shape;
pub mod texture;
pub mod track;

pub use camera::{Camera, FovAxis};
pub use error::{SceneError, SourceLocation};
pub use light::{Light, LightKind};
pub use material::{Distribution, LobeKind, LobeSet, Material, MaterialId};
pub use mesh::TriangleMesh;
pub use names::{light_objects, scene_names};
pub use object::{ObjectId, ObjectInfo, ObjectKind};
pub use principled::{Attenuation, NormalMap, Principled};
pub use rig::Rig;
pub use settings::{FilmSettings, IntegratorSettings, ReconstructionFilter, RenderSettings};
pub use shape::{Shape, ShapeInstance};
pub use texture::{Bitmap, Texture};
pub use track::Track;

use pathspace_math::{Bounds3, Vec3};

/// A complete scene as loaded from a file.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// Every object (shape or light) in file order; index = [`ObjectId`].
    pub objects: Vec<ObjectInfo>,
    /// Geometry, one entry per shape object.
    pub shapes: Vec<ShapeInstance>,
    /// Materials referenced by shapes.
    pub materials: Vec<Material>,
    /// Name of each material (the file's `id`, else generated), parallel to `materials`.
    pub material_names: Vec<String>,
    /// Light sources (area lights point at their shape).
    pub lights: Vec<Light>,
    /// The camera.
    pub camera: Camera,
    /// Film, sampler and integrator settings from the file.
    pub settings: RenderSettings,
    /// The files read to build it: the scene file, then meshes and textures as referenced.
    pub files: Vec<std::path::PathBuf>,
}

impl Scene {
    /// World-space bounds of all geometry.
    pub fn bounds(&self) -> Bounds3 {
        self.shapes
            .iter()
            .fold(Bounds3::EMPTY, |b, s| b.union(s.shape.bounds()))
    }

    /// Centre of an object's geometry (its bounds), the anchor of edits relative to it;
    /// for a light without geometry, its position. `None` for unknown objects.
    pub fn object_center(&self, id: ObjectId) -> Option<Vec3> {
        let b = self
            .shapes
            .iter()
            .filter(|s| s.object == id)
            .fold(Bounds3::EMPTY, |b, s| b.union(s.shape.bounds()));
        if !b.is_empty() {
            return Some((b.min + b.max) * 0.5);
        }
        let light = self.lights.iter().find(|l| l.object == id)?;
        Some(match &light.kind {
            LightKind::Point { position, .. } => *position,
            LightKind::Spot { to_world, .. } => to_world.point(Vec3::ZERO),
            _ => Vec3::ZERO,
        })
    }

    /// Object id for a name or a decimal id, if it exists.
    pub fn find_object(&self, key: &str) -> Option<ObjectId> {
        if let Some(o) = self.objects.iter().find(|o| o.name == key) {
            return Some(o.id);
        }
        key.parse::<u32>()
            .ok()
            .filter(|&i| (i as usize) < self.objects.len())
            .map(ObjectId)
    }

    /// Name of an object.
    pub fn object_name(&self, id: ObjectId) -> &str {
        &self.objects[id.0 as usize].name
    }

    /// Make `kind` (an environment light) the scene's environment: it replaces the first
    /// environment light (keeping its object and name), else it is added as a light object
    /// named `environment` (or a generated name when that is taken).
    pub fn set_environment(&mut self, kind: LightKind) {
        if let Some(l) = self.lights.iter_mut().find(|l| l.kind.is_environment()) {
            l.kind = kind;
            return;
        }
        let name = self
            .find_object("environment")
            .is_none()
            .then(|| "environment".to_string());
        let object = self.push_object(name, ObjectKind::Light(self.lights.len()));
        self.lights.push(Light { object, kind });
    }

    /// Add an object record and return its id.
    pub fn push_object(&mut self, name: Option<String>, kind: ObjectKind) -> ObjectId {
        let id = ObjectId(self.objects.len() as u32);
        let name = name.unwrap_or_else(|| format!("{}_{}", kind.label(), id.0));
        self.objects.push(ObjectInfo { id, name, kind });
        id
    }
}
