//! Perspective camera ray generation with Mitsuba's conventions: camera space looks along +z
//! with +x to the left and +y up; image row 0 is the top; rays start on the near clip plane.

use pathspace_math::{Ray, Transform, Vec2, Vec3};
use pathspace_scene::Camera;

/// A point's connection to the camera (light tracing, pbrt-v4 `PerspectiveCamera::SampleWi`).
#[derive(Clone, Copy, Debug)]
pub struct CameraConnection {
    /// Raster position the point projects to.
    pub raster: Vec2,
    /// Camera position (end of the shadow ray).
    pub position: Vec3,
    /// Unit direction from the point towards the camera.
    pub wi: Vec3,
    /// Importance over its solid-angle pdf, We / pdf = 1 / (A cos³θ d²), for a film of area A
    /// in the z = 1 plane; a splat of β f · this, times the pixel count over the photon count,
    /// estimates the box-filtered pixel value.
    pub importance: f32,
}

/// A camera prepared for one image resolution and time.
#[derive(Clone, Debug, PartialEq)]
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

    /// Image width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Angular size of a pixel at the image centre (radians, approximately).
    pub fn pixel_angle(&self) -> f32 {
        2.0 * self.tan_half.0 / self.width as f32
    }

    /// Pixel count of the image.
    pub fn pixel_count(&self) -> usize {
        (self.width * self.height) as usize
    }

    /// Connect a world point to the camera, if it projects inside the image and clip range.
    #[inline]
    pub fn connect(&self, p: Vec3) -> Option<CameraConnection> {
        let position = self.position();
        let d = position - p;
        let dist2 = d.length_squared();
        let dist = dist2.sqrt();
        let wi = d / dist;
        let v = self.to_world.inv.transform_vector3(-wi).normalize();
        if v.z <= 0.0 {
            return None;
        }
        let depth = dist * v.z;
        if depth < self.near || depth > self.far {
            return None;
        }
        let (x, y) = (v.x / v.z, v.y / v.z);
        let sx = 0.5 * (1.0 - x / self.tan_half.0);
        let sy = 0.5 * (1.0 - y / self.tan_half.1);
        if !(0.0..1.0).contains(&sx) || !(0.0..1.0).contains(&sy) {
            return None;
        }
        let area = 4.0 * self.tan_half.0 * self.tan_half.1;
        let importance = 1.0 / (area * v.z * v.z * v.z * dist2);
        Some(CameraConnection {
            raster: Vec2::new(sx * self.width as f32, sy * self.height as f32),
            position,
            wi,
            importance,
        })
    }

    /// Solid-angle density with which [`Self::generate_ray`] at a uniform raster position over
    /// the whole image samples world direction `w` (pbrt-v4 `PerspectiveCamera::PDF_We`):
    /// 1 / (A cos³θ) inside the image, 0 outside. BDPT's MIS weights use it.
    #[inline]
    pub fn pdf_dir(&self, w: Vec3) -> f32 {
        let v = self.to_world.inv.transform_vector3(w).normalize();
        if v.z <= 0.0 {
            return 0.0;
        }
        let (x, y) = (v.x / v.z, v.y / v.z);
        if x.abs() > self.tan_half.0 || y.abs() > self.tan_half.1 {
            return 0.0;
        }
        let area = 4.0 * self.tan_half.0 * self.tan_half.1;
        1.0 / (area * v.z * v.z * v.z)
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
