//! Sampling warps from the unit square, each with its pdf (pbrt-v4 §A.5, Mitsuba `warp`).

use crate::{INV_FOUR_PI, INV_PI, INV_TWO_PI, PI, safe_sqrt};
use glam::{Vec2, Vec3};

/// Concentric map of the square onto the unit disk (Shirley & Chiu 1997).
#[inline]
pub fn square_to_uniform_disk_concentric(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o.x == 0.0 && o.y == 0.0 {
        return Vec2::ZERO;
    }
    // θ = π/4 · (y/x) in the left and right quarters, π/2 − π/4 · (x/y) in the others, whose
    // cosine and sine are the sine and cosine of π/4 · (x/y).
    if o.x.abs() > o.y.abs() {
        let (s, c) = sin_cos_quarter((PI / 4.0) * (o.y / o.x));
        Vec2::new(o.x * c, o.x * s)
    } else {
        let (s, c) = sin_cos_quarter((PI / 4.0) * (o.x / o.y));
        Vec2::new(o.y * s, o.y * c)
    }
}

/// Sine and cosine of `x` in [−π/4, π/4], within 1 ulp: Cephes' `sinf` and `cosf`
/// polynomials for that range (Moshier 1989), without the range reduction a general
/// `sin_cos` makes.
#[inline]
pub fn sin_cos_quarter(x: f32) -> (f32, f32) {
    let z = x * x;
    let s = ((-1.951_529_6e-4 * z + 8.332_161e-3) * z - 1.666_665_5e-1) * z * x + x;
    let c = ((2.443_315_7e-5 * z - 1.388_731_6e-3) * z + 4.166_664_6e-2) * z * z - 0.5 * z + 1.0;
    (s, c)
}

/// Cosine-weighted hemisphere around +z (Malley's method).
#[inline]
pub fn square_to_cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = square_to_uniform_disk_concentric(u);
    Vec3::new(d.x, d.y, safe_sqrt(1.0 - d.length_squared()))
}

/// Pdf of [`square_to_cosine_hemisphere`] in solid angle.
#[inline]
pub fn square_to_cosine_hemisphere_pdf(v: Vec3) -> f32 {
    if v.z > 0.0 { v.z * INV_PI } else { 0.0 }
}

/// Uniform direction on the unit sphere.
#[inline]
pub fn square_to_uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = safe_sqrt(1.0 - z * z);
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// Pdf of [`square_to_uniform_sphere`].
#[inline]
pub fn square_to_uniform_sphere_pdf() -> f32 {
    INV_FOUR_PI
}

/// Uniform direction on the hemisphere around +z.
#[inline]
pub fn square_to_uniform_hemisphere(u: Vec2) -> Vec3 {
    let z = u.x;
    let r = safe_sqrt(1.0 - z * z);
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// Pdf of [`square_to_uniform_hemisphere`].
#[inline]
pub fn square_to_uniform_hemisphere_pdf(v: Vec3) -> f32 {
    if v.z > 0.0 { INV_TWO_PI } else { 0.0 }
}

/// Uniform direction in the cone of directions within `acos(cos_max)` of +z.
#[inline]
pub fn square_to_uniform_cone(u: Vec2, cos_max: f32) -> Vec3 {
    let cos_theta = (1.0 - u.x) + u.x * cos_max;
    let sin_theta = safe_sqrt(1.0 - cos_theta * cos_theta);
    let phi = 2.0 * PI * u.y;
    Vec3::new(sin_theta * phi.cos(), sin_theta * phi.sin(), cos_theta)
}

/// Pdf of [`square_to_uniform_cone`] (for directions inside the cone).
#[inline]
pub fn square_to_uniform_cone_pdf(cos_max: f32) -> f32 {
    INV_TWO_PI / (1.0 - cos_max)
}

/// Uniform barycentric coordinates (b1, b2) on a triangle (Heitz 2019, low-distortion map).
#[inline]
pub fn square_to_uniform_triangle(u: Vec2) -> Vec2 {
    let (b0, b1);
    if u.y > u.x {
        b0 = u.x / 2.0;
        b1 = u.y - b0;
    } else {
        b1 = u.y / 2.0;
        b0 = u.x - b1;
    }
    Vec2::new(b0, b1)
}

/// Veach's power heuristic with β = 2 (thesis §9.2.4).
#[inline]
pub fn power_heuristic(pdf_a: f32, pdf_b: f32) -> f32 {
    let a = pdf_a * pdf_a;
    let b = pdf_b * pdf_b;
    if a == 0.0 && b == 0.0 {
        return 0.0;
    }
    if a.is_infinite() {
        return 1.0;
    }
    a / (a + b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Pcg32;

    /// The quarter-range sine and cosine are within 1 ulp of the f64 functions over all of
    /// [−π/4, π/4] (every 97th float there, and the ends).
    #[test]
    fn sin_cos_quarter_is_within_one_ulp() {
        let ulps = |a: f32, b: f64| {
            let b = b as f32;
            (a.to_bits() as i64 - b.to_bits() as i64).abs()
        };
        let end = PI / 4.0;
        let mut worst = (0, 0);
        let mut check = |x: f32| {
            let (s, c) = sin_cos_quarter(x);
            let (es, ec) = (x as f64).sin_cos();
            worst.0 = worst.0.max(if x == 0.0 { 0 } else { ulps(s, es) });
            worst.1 = worst.1.max(ulps(c, ec));
        };
        let mut bits = 0u32;
        while f32::from_bits(bits) < end {
            check(f32::from_bits(bits));
            check(-f32::from_bits(bits));
            bits += 97;
        }
        check(end);
        check(-end);
        assert!(
            worst.0 <= 1 && worst.1 <= 1,
            "worst sin, cos ulps {worst:?}"
        );
    }

    /// The concentric map lands on the disk where the trigonometric form puts it, in every
    /// quarter of the square.
    #[test]
    fn concentric_map_matches_its_trigonometric_form() {
        let mut rng = Pcg32::new(7, 3);
        for _ in 0..10_000 {
            let u = rng.next_2d();
            let o = 2.0 * u.as_dvec2() - glam::DVec2::ONE;
            let (r, theta) = if o.x.abs() > o.y.abs() {
                (o.x, std::f64::consts::FRAC_PI_4 * (o.y / o.x))
            } else {
                (
                    o.y,
                    std::f64::consts::FRAC_PI_2 - std::f64::consts::FRAC_PI_4 * (o.x / o.y),
                )
            };
            let d = square_to_uniform_disk_concentric(u);
            assert!((d.x as f64 - r * theta.cos()).abs() < 1e-6, "{u} {d}");
            assert!((d.y as f64 - r * theta.sin()).abs() < 1e-6, "{u} {d}");
        }
    }

    /// Monte Carlo estimate of ∫ pdf over the sphere from uniform sphere samples (should be 1).
    fn integrate_pdf(pdf: impl Fn(Vec3) -> f32) -> f64 {
        let mut rng = Pcg32::new(7, 0);
        let n = 200_000;
        let mut sum = 0.0f64;
        for _ in 0..n {
            let v = square_to_uniform_sphere(rng.next_2d());
            sum += (pdf(v) / square_to_uniform_sphere_pdf()) as f64;
        }
        sum / n as f64
    }

    #[test]
    fn pdfs_integrate_to_one() {
        assert!((integrate_pdf(square_to_cosine_hemisphere_pdf) - 1.0).abs() < 0.01);
        assert!((integrate_pdf(square_to_uniform_hemisphere_pdf) - 1.0).abs() < 0.01);
        let cos_max = 0.8f32;
        let cone = |v: Vec3| {
            if v.z >= cos_max {
                square_to_uniform_cone_pdf(cos_max)
            } else {
                0.0
            }
        };
        assert!((integrate_pdf(cone) - 1.0).abs() < 0.02);
    }

    #[test]
    fn warps_land_in_their_domains() {
        let mut rng = Pcg32::new(3, 1);
        for _ in 0..10_000 {
            let u = rng.next_2d();
            assert!(square_to_uniform_disk_concentric(u).length() <= 1.0 + 1e-6);
            assert!((square_to_cosine_hemisphere(u).length() - 1.0).abs() < 1e-5);
            assert!(square_to_uniform_cone(u, 0.9).z >= 0.9 - 1e-6);
            let b = square_to_uniform_triangle(u);
            assert!(b.x >= 0.0 && b.y >= 0.0 && b.x + b.y <= 1.0 + 1e-6);
        }
    }

    #[test]
    fn power_heuristic_weights_sum_to_one() {
        for (a, b) in [(1.0, 2.0), (0.1, 5.0), (3.0, 0.0)] {
            assert!((power_heuristic(a, b) + power_heuristic(b, a) - 1.0).abs() < 1e-6);
        }
    }
}
