//! Light sources. Every light has an object id: an area light shares the id of its shape;
//! other lights are objects of their own.

use crate::object::ObjectId;
use crate::texture::Bitmap;
use pathspace_math::{Rgb, Transform, Vec3};
use std::sync::Arc;

/// One light source.
#[derive(Clone, Debug)]
pub struct Light {
    /// The object the light belongs to.
    pub object: ObjectId,
    /// What kind of light.
    pub kind: LightKind,
}

/// Light source parameters, after Mitsuba 3's emitter plugins.
#[derive(Clone, Debug)]
pub enum LightKind {
    /// Emission from the front side of a shape (`area`).
    Area {
        /// Index into [`crate::Scene::shapes`].
        shape: usize,
        /// Emitted radiance.
        radiance: Rgb,
    },
    /// Isotropic point light (`point`).
    Point {
        /// Position.
        position: Vec3,
        /// Radiant intensity.
        intensity: Rgb,
    },
    /// Spot light (`spot`): cone along local +z of `to_world`.
    Spot {
        /// Light → world.
        to_world: Transform,
        /// Radiant intensity on the axis.
        intensity: Rgb,
        /// Angle (degrees) where the falloff reaches zero.
        cutoff_angle: f32,
        /// Angle (degrees) of the full-intensity core.
        beam_width: f32,
    },
    /// Distant light (`directional`).
    Directional {
        /// Direction light travels in (unit).
        direction: Vec3,
        /// Irradiance on a surface facing the light.
        irradiance: Rgb,
    },
    /// Uniform environment (`constant`).
    Constant {
        /// Radiance from every direction.
        radiance: Rgb,
    },
    /// Lat-long environment map (`envmap`); see [`crate::envmap`] for its orientation.
    EnvMap {
        /// Linear RGB radiance texels.
        map: Arc<Bitmap>,
        /// Multiplier on the texels.
        scale: f32,
        /// Map → world rotation.
        to_world: Transform,
    },
}

impl LightKind {
    /// The Mitsuba plugin name.
    pub fn type_name(&self) -> &'static str {
        match self {
            LightKind::Area { .. } => "area",
            LightKind::Point { .. } => "point",
            LightKind::Spot { .. } => "spot",
            LightKind::Directional { .. } => "directional",
            LightKind::Constant { .. } => "constant",
            LightKind::EnvMap { .. } => "envmap",
        }
    }

    /// Whether escaped rays see this light (`constant`, `envmap`).
    pub fn is_environment(&self) -> bool {
        matches!(self, LightKind::Constant { .. } | LightKind::EnvMap { .. })
    }
}
