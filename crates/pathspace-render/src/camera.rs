//! Perspective camera ray generation with Mitsuba's conventions: camera space looks along +z
//! with +x to the left and +y up; image row 0 is the top; rays start on the near clip plane.

use pathspace_math::{Ray, Transform, Vec2, Vec3};
use pathspace_scene::Camera;

/// A camera prepared for one image resolution and time.
#[derive(Clone, Debug)]
pub struct PerspectiveCamera {
    to_world: Transform,
    tan_half: (f32, f32),
    near: f32,
    far: f32,
    width: u32,
    height: u32,
}

impl PerspectiveCamera {
    /// Prepare `camera` for a `width × height` image at time `t`.
    pub fn new(camera: &Camera, width: u32, height: u32, t: f32) -> Self {
        Self {
            to_world: camera.to_world.at(t),
            tan_half: camera.tan_half_fov(width, height),
            near: camera.near_clip,
            far: camera.far_clip,
            width,
            height,
        }
    }

    /// Camera position in world space.
    pub fn position(&self) -> Vec3 {
        self.to_world.point(Vec3::ZERO)
    }

    /// Ray through continuous raster position `p` (pixels, origin at the top-left corner).
    #[inline]
    pub fn generate_ray(&self, p: Vec2) -> Ray {
        let sx = p.x / self.width as f32;
        let sy = p.y / self.height as f32;
        let d = Vec3::new(
            (1.0 - 2.0 * sx) * self.tan_half.0,
            (1.0 - 2.0 * sy) * self.tan_half.1,
            1.0,
        )
        .normalize();
        let inv_z = 1.0 / d.z;
        let (near_t, far_t) = (self.near * inv_z, self.far * inv_z);
        let dw = self.to_world.vector(d).normalize();
        Ray::with_t_max(self.position() + dw * near_t, dw, far_t - near_t)
    }
}
