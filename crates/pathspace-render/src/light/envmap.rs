//! Lat-long environment map light (Mitsuba 3's `envmap`), importance-sampled by a
//! piecewise-constant distribution over the cells between texel centres. A cell's density is uniform
//! in solid angle (its cos θ is sampled uniformly, which is the sin θ weighting of pbrt-v4
//! §12.5.2 done exactly), proportional to the largest luminance of its four corner texels, so
//! that wherever the bilinear radiance is positive the density is too. A constant map therefore
//! samples the sphere uniformly, exactly as `constant` does.

use pathspace_math::{Distribution1D, PI, Rgb, Transform, Vec2, Vec3, luminance};
use pathspace_scene::Bitmap;
use pathspace_scene::envmap::{direction_to_uv, lookup};
use std::sync::Arc;

/// An environment map prepared for sampling.
#[derive(Clone, Debug)]
pub struct EnvMapLight {
    map: Arc<Bitmap>,
    scale: f32,
    to_world: Transform,
    /// Marginal over the rows of cells (height − 1 bands of θ).
    rows: Distribution1D,
    /// Conditional over the columns of each row.
    columns: Vec<Distribution1D>,
    /// Cell weights, row-major.
    weights: Vec<f32>,
    /// Σ weight · solid angle over cells: weight / total is the solid-angle density.
    total: f32,
}

impl EnvMapLight {
    /// Build the sampling distribution of `map` (validated by the scene loader).
    pub fn new(map: Arc<Bitmap>, scale: f32, to_world: Transform) -> Self {
        let (w, h) = (map.width, map.height);
        let lum = |i: usize, j: usize| luminance(map.texels[i * w + j % w]).max(0.0);
        let cells = h - 1;
        let mut weights = Vec::with_capacity(cells * w);
        let mut row_weights = Vec::with_capacity(cells);
        let mut columns = Vec::with_capacity(cells);
        let mut total = 0.0f64;
        for i in 0..cells {
            let row: Vec<f32> = (0..w)
                .map(|j| {
                    lum(i, j)
                        .max(lum(i, j + 1))
                        .max(lum(i + 1, j))
                        .max(lum(i + 1, j + 1))
                })
                .collect();
            let d_omega = Self::band_solid_angle(i, cells) / w as f32;
            let sum: f64 = row.iter().map(|&x| (x * d_omega) as f64).sum();
            total += sum;
            row_weights.push(sum as f32);
            columns.push(Distribution1D::new(&row));
            weights.extend(row);
        }
        Self {
            map,
            scale,
            to_world,
            rows: Distribution1D::new(&row_weights),
            columns,
            weights,
            total: total as f32,
        }
    }

    /// Solid angle of the band of cell row `i` of `cells`: 2π (cos θ₀ − cos θ₁).
    fn band_solid_angle(i: usize, cells: usize) -> f32 {
        let (c0, c1) = Self::band_cos(i, cells);
        2.0 * PI * (c0 - c1)
    }

    fn band_cos(i: usize, cells: usize) -> (f32, f32) {
        let t = |k: usize| (PI * k as f32 / cells as f32).cos();
        (t(i), t(i + 1))
    }

    /// Radiance arriving from world direction `d` (pointing away from the scene).
    #[inline]
    pub fn eval(&self, d: Vec3) -> Rgb {
        let local = self.to_world.inv.transform_vector3(d).normalize();
        lookup(&self.map, direction_to_uv(local)) * self.scale
    }

    /// Sample a world direction towards the environment; returns (direction, solid-angle pdf).
    pub fn sample(&self, u: Vec2) -> Option<(Vec3, f32)> {
        let cells = self.map.height - 1;
        let (i, _, uy) = self.rows.sample(u.y);
        let (j, _, ux) = self.columns[i].sample(u.x);
        let weight = self.weights[i * self.map.width + j];
        if weight <= 0.0 {
            return None;
        }
        let (c0, c1) = Self::band_cos(i, cells);
        let cos_theta = c0 + (c1 - c0) * uy;
        let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
        // Cell j spans the texel centres j and j + 1: u from (j + ½) / width.
        let phi = 2.0 * PI * (j as f32 + 0.5 + ux) / self.map.width as f32;
        let (sin_phi, cos_phi) = phi.sin_cos();
        let local = Vec3::new(sin_phi * sin_theta, cos_theta, -cos_phi * sin_theta);
        let d = self.to_world.vector(local).normalize();
        Some((d, weight / self.total))
    }

    /// Solid-angle density of [`Self::sample`] choosing world direction `d`.
    pub fn pdf(&self, d: Vec3) -> f32 {
        let local = self.to_world.inv.transform_vector3(d).normalize();
        let uv = direction_to_uv(local);
        let (w, cells) = (self.map.width, self.map.height - 1);
        let j = ((uv.x * w as f32 - 0.5).floor() as i64).rem_euclid(w as i64) as usize;
        let i = ((uv.y * cells as f32) as usize).min(cells - 1);
        self.weights[i * w + j] / self.total
    }

    /// ∫ L dω over the sphere (luminance, bounded above by the sampling weights).
    pub fn luminance_integral(&self) -> f32 {
        self.total * self.scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pathspace_math::Pcg32;

    fn sun_map() -> Arc<Bitmap> {
        let (w, h) = (16, 9);
        let mut texels = vec![Rgb::splat(0.1); w * h];
        texels[2 * w + 5] = Rgb::new(50.0, 40.0, 30.0);
        Arc::new(Bitmap {
            width: w,
            height: h,
            texels,
        })
    }

    #[test]
    fn constant_map_samples_the_sphere_uniformly() {
        let map = Arc::new(Bitmap {
            width: 8,
            height: 5,
            texels: vec![Rgb::splat(2.0); 40],
        });
        let env = EnvMapLight::new(map, 1.5, Transform::IDENTITY);
        let mut rng = Pcg32::new(1, 2);
        for _ in 0..1000 {
            let (d, pdf) = env.sample(rng.next_2d()).unwrap();
            assert!((pdf - 0.25 / PI).abs() < 1e-5 && (env.pdf(d) - pdf).abs() < 1e-5);
            assert!((env.eval(d) - Rgb::splat(3.0)).abs().max_element() < 1e-5);
        }
    }

    /// Estimates ∫ L dω by sampling and compares it with a fine quadrature of the bilinear map
    /// (the sampler's density must cover all of it), and checks `pdf` against `sample`.
    #[test]
    fn importance_sampling_integrates_the_map() {
        let rot = Transform::rotate(Vec3::X, 40.0).unwrap();
        let env = EnvMapLight::new(sun_map(), 1.0, rot);
        let mut rng = Pcg32::new(7, 7);
        let n = 400_000;
        let (mut sum, mut sum2) = (0.0f64, 0.0f64);
        for _ in 0..n {
            let (d, pdf) = env.sample(rng.next_2d()).unwrap();
            assert!((env.pdf(d) - pdf).abs() <= 1e-3 * pdf);
            let x = (luminance(env.eval(d)) / pdf) as f64;
            sum += x;
            sum2 += x * x;
        }
        let mean = sum / n as f64;
        let se = ((sum2 / n as f64 - mean * mean) / n as f64).sqrt();
        // Quadrature over the sphere (fine θ, φ grid).
        let (nt, np) = (1500, 3000);
        let mut q = 0.0f64;
        for t in 0..nt {
            let (t0, t1) = (PI * t as f32 / nt as f32, PI * (t + 1) as f32 / nt as f32);
            let d_omega = 2.0 * PI * (t0.cos() - t1.cos()) / np as f32;
            let th = 0.5 * (t0 + t1);
            for p in 0..np {
                let ph = 2.0 * PI * (p as f32 + 0.5) / np as f32;
                let d = Vec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin());
                q += (luminance(env.eval(d)) * d_omega) as f64;
            }
        }
        assert!(
            (mean - q).abs() < 4.0 * se + 1e-3 * q,
            "{mean} ± {se} vs {q}"
        );
    }
}
