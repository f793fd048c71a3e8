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

/// Ask the CPU to bring every cache line of `x` into its caches ahead of a read (a hint: no
/// effect on results, none on targets without a prefetch instruction).
#[inline(always)]
pub fn prefetch<T>(x: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let p = (x as *const T).cast::<i8>();
        let lines = size_of::<T>().div_ceil(64) + 1;
        for k in 0..lines {
            let at = p.wrapping_add((64 * k).min(size_of::<T>().saturating_sub(1)));
            // SAFETY: `prefetch` is part of SSE, which every x86-64 CPU has (the target's
            // baseline), and it is a hint that reads nothing into the program and never faults,
            // whatever the address; `at` stays within `x` besides (its last byte at most).
            unsafe { _mm_prefetch::<_MM_HINT_T0>(at) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = x;
}
