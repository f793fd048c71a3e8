//! Surface interactions: the local geometry at a ray hit (position, geometric normal, shading
//! frame, texture coordinates) and which object and shape it belongs to.

use pathspace_math::{Frame, Vec2, Vec3};
use pathspace_scene::ObjectId;

/// Geometry and identity of a surface point.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceInteraction {
    /// Position.
    pub p: Vec3,
    /// Geometric normal (unit, on the side the winding or the shape defines).
    pub ng: Vec3,
    /// Shading frame (its `n` is the shading normal).
    pub frame: Frame,
    /// Texture coordinates (zero on a sphere or disk whose material is untextured).
    pub uv: Vec2,
    /// Direction towards where the ray came from (unit, world).
    pub wo: Vec3,
    /// Ray parameter of the hit.
    pub t: f32,
    /// Scene shape index (material, emission).
    pub shape: u32,
    /// Object id the path records.
    pub object: ObjectId,
    /// Which representation of its object was hit (0 = the original, else a proxy).
    pub rep: u16,
}

impl SurfaceInteraction {
    /// World → shading frame.
    #[inline]
    pub fn to_local(&self, w: Vec3) -> Vec3 {
        self.frame.to_local(w)
    }

    /// Shading frame → world.
    #[inline]
    pub fn to_world(&self, w: Vec3) -> Vec3 {
        self.frame.to_world(w)
    }
}
