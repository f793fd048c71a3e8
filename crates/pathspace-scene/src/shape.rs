//! Shapes: triangle meshes and analytic spheres and disks, in world space.

use crate::material::MaterialId;
use crate::mesh::TriangleMesh;
use crate::object::ObjectId;
use pathspace_math::{Bounds3, Rgb, Transform, Vec3};
use std::sync::Arc;

/// Geometry of one shape, in world space.
#[derive(Clone, Debug)]
pub enum Shape {
    /// A triangle mesh (also `rectangle` and `cube`, which are exact as triangles).
    Mesh(Arc<TriangleMesh>),
    /// An analytic sphere.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f32,
        /// Normals point inwards (Mitsuba `flip_normals`).
        flip_normals: bool,
    },
    /// An analytic disk: the unit disk at z = 0 (normal +z) under `to_world`.
    Disk {
        /// Object → world.
        to_world: Transform,
    },
}

impl Shape {
    /// World-space bounds.
    pub fn bounds(&self) -> Bounds3 {
        match self {
            Shape::Mesh(m) => m.bounds(),
            Shape::Sphere { center, radius, .. } => {
                Bounds3::new(center - Vec3::splat(*radius), center + Vec3::splat(*radius))
            }
            Shape::Disk { to_world } => Bounds3::from_points(
                [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                    .map(|(x, y)| to_world.point(Vec3::new(x, y, 0.0))),
            ),
        }
    }

    /// Surface area.
    pub fn area(&self) -> f32 {
        match self {
            Shape::Mesh(m) => (0..m.triangle_count()).map(|i| m.triangle_area(i)).sum(),
            Shape::Sphere { radius, .. } => 4.0 * std::f32::consts::PI * radius * radius,
            Shape::Disk { to_world } => {
                let a = to_world.vector(Vec3::X);
                let b = to_world.vector(Vec3::Y);
                std::f32::consts::PI * a.cross(b).length()
            }
        }
    }
}

/// One shape object: geometry, material and optional area emission.
#[derive(Clone, Debug)]
pub struct ShapeInstance {
    /// The object's id.
    pub object: ObjectId,
    /// What the file called the shape type (`obj`, `ply`, `sphere`, ...), for display.
    pub type_name: String,
    /// Geometry.
    pub shape: Shape,
    /// Material.
    pub material: MaterialId,
    /// Radiance of an attached `area` emitter, if any.
    pub emission: Option<Rgb>,
}
