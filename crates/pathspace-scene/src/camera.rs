//! The perspective camera (Mitsuba `perspective`).

use crate::track::Track;
use pathspace_math::Transform;

/// Which image axis the field of view is measured along (Mitsuba `fov_axis`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FovAxis {
    /// Horizontal.
    X,
    /// Vertical.
    Y,
    /// Along the diagonal.
    Diagonal,
    /// Along the smaller of width and height.
    Smaller,
    /// Along the larger of width and height.
    Larger,
}

/// A pinhole camera looking along camera-space +z, +y up, +x left (Mitsuba's convention).
#[derive(Clone, Debug)]
pub struct Camera {
    /// Camera → world.
    pub to_world: Track<Transform>,
    /// Field of view in degrees, along `fov_axis`.
    pub fov: f32,
    /// Axis of `fov`.
    pub fov_axis: FovAxis,
    /// Distance of the near clip plane.
    pub near_clip: f32,
    /// Distance of the far clip plane.
    pub far_clip: f32,
}

impl Default for Camera {
    fn default() -> Self {
        Self {
            to_world: Track::Constant(Transform::IDENTITY),
            fov: 45.0,
            fov_axis: FovAxis::X,
            near_clip: 1e-2,
            far_clip: 1e4,
        }
    }
}

impl Camera {
    /// Tangents of the half field of view along x and y for an image of `width × height`.
    pub fn tan_half_fov(&self, width: u32, height: u32) -> (f32, f32) {
        let aspect = width as f32 / height as f32;
        let t = (self.fov.to_radians() * 0.5).tan();
        let axis = match self.fov_axis {
            FovAxis::Smaller if width > height => FovAxis::Y,
            FovAxis::Smaller => FovAxis::X,
            FovAxis::Larger if width > height => FovAxis::X,
            FovAxis::Larger => FovAxis::Y,
            a => a,
        };
        match axis {
            FovAxis::X => (t, t / aspect),
            FovAxis::Y => (t * aspect, t),
            _ => {
                // Diagonal: t is the half-diagonal tangent.
                let diag = (aspect * aspect + 1.0).sqrt();
                (t * aspect / diag, t / diag)
            }
        }
    }
}
