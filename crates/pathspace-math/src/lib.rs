//! Mathematical foundation of pathspace: glam re-exports, rays, bounds, transforms, shading
//! frames, RGB colour, a PCG32 random number generator, sampling warps with their pdfs, and
//! regions of space.

pub mod bounds;
pub mod color;
pub mod distribution;
pub mod frame;
pub mod ray;
pub mod region;
pub mod rng;
pub mod sampling;
pub mod transform;

pub use bounds::Bounds3;
pub use color::{Rgb, luminance};
pub use distribution::{Distribution1D, Distribution2D};
pub use frame::Frame;
pub use glam;
pub use glam::{Mat3, Mat4, Vec2, Vec3, Vec3A, Vec4, vec2, vec3};
pub use ray::Ray;
pub use rng::Pcg32;
pub use transform::Transform;

/// π as f32.
pub const PI: f32 = std::f32::consts::PI;
/// 1/π.
pub const INV_PI: f32 = std::f32::consts::FRAC_1_PI;
/// 1/(2π).
pub const INV_TWO_PI: f32 = 0.5 * std::f32::consts::FRAC_1_PI;
/// 1/(4π).
pub const INV_FOUR_PI: f32 = 0.25 * std::f32::consts::FRAC_1_PI;

/// Square of a value.
#[inline]
pub fn sqr(x: f32) -> f32 {
    x * x
}

/// `sqrt(max(x, 0))`, safe against tiny negative rounding.
#[inline]
pub fn safe_sqrt(x: f32) -> f32 {
    x.max(0.0).sqrt()
}

/// Linear interpolation `a + t (b - a)`.
#[inline]
pub fn lerp(t: f32, a: f32, b: f32) -> f32 {
    a + t * (b - a)
}
