//! Microfacet distributions (Beckmann and GGX), Smith shadowing as in Mitsuba 3, and normal
//! sampling: visible normals for GGX (Heitz 2018), the full distribution for Beckmann
//! (Walter et al. 2007, eq. 28–29).

use pathspace_math::{PI, Vec2, Vec3, sqr};
use pathspace_scene::Distribution;

/// An anisotropic microfacet normal distribution.
#[derive(Clone, Copy, Debug)]
pub struct Microfacet {
    /// Which distribution.
    pub kind: Distribution,
    /// Roughness along local x.
    pub alpha_u: f32,
    /// Roughness along local y.
    pub alpha_v: f32,
}

impl Microfacet {
    /// A distribution; roughness is clamped away from zero for numerical stability.
    pub fn new(kind: Distribution, alpha_u: f32, alpha_v: f32) -> Self {
        Self {
            kind,
            alpha_u: alpha_u.max(1e-4),
            alpha_v: alpha_v.max(1e-4),
        }
    }

    /// Density of microfacet normal `m` (projected-area normalised: ∫ D(m) cos θm dm = 1).
    #[inline]
    pub fn d(&self, m: Vec3) -> f32 {
        let cos2 = sqr(m.z);
        if m.z <= 0.0 {
            return 0.0;
        }
        let ab = self.alpha_u * self.alpha_v;
        let e = (sqr(m.x / self.alpha_u) + sqr(m.y / self.alpha_v)) / cos2;
        let r = match self.kind {
            Distribution::Beckmann => (-e).exp() / (PI * ab * sqr(cos2)),
            Distribution::Ggx => 1.0 / (PI * ab * sqr(cos2) * sqr(1.0 + e)),
        };
        if r * m.z > 1e-20 { r } else { 0.0 }
    }

    /// Smith's masking G1(v, m) (Mitsuba 3: rational fit for Beckmann, exact for GGX).
    #[inline]
    pub fn g1(&self, v: Vec3, m: Vec3) -> f32 {
        if v.dot(m) * v.z <= 0.0 {
            return 0.0;
        }
        let xy_alpha_2 = sqr(self.alpha_u * v.x) + sqr(self.alpha_v * v.y);
        if xy_alpha_2 == 0.0 {
            return 1.0;
        }
        let tan_theta_alpha_2 = xy_alpha_2 / sqr(v.z);
        match self.kind {
            Distribution::Beckmann => {
                let a = 1.0 / tan_theta_alpha_2.sqrt();
                if a >= 1.6 {
                    1.0
                } else {
                    (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a)
                }
            }
            Distribution::Ggx => 2.0 / (1.0 + (1.0 + tan_theta_alpha_2).sqrt()),
        }
    }

    /// Separable shadowing-masking G(wi, wo, m).
    #[inline]
    pub fn g(&self, wi: Vec3, wo: Vec3, m: Vec3) -> f32 {
        self.g1(wi, m) * self.g1(wo, m)
    }

    /// Sample a microfacet normal as seen from `wi` (upper hemisphere); returns (m, pdf of m).
    #[inline]
    pub fn sample(&self, wi: Vec3, u: Vec2) -> (Vec3, f32) {
        match self.kind {
            Distribution::Ggx => {
                let m = self.sample_visible_ggx(wi, u);
                (m, self.pdf(wi, m))
            }
            Distribution::Beckmann => {
                // Walter 2007: tan²θ = -α² ln(1 - u), φ uniform (anisotropic form per pbrt-v3).
                let (tan2, phi) = if self.alpha_u == self.alpha_v {
                    (-sqr(self.alpha_u) * (1.0 - u.x).ln(), 2.0 * PI * u.y)
                } else {
                    let mut phi =
                        (self.alpha_v / self.alpha_u * (2.0 * PI * u.y + 0.5 * PI).tan()).atan();
                    if u.y > 0.5 {
                        phi += PI;
                    }
                    let (s, c) = phi.sin_cos();
                    let inv_a2 = sqr(c / self.alpha_u) + sqr(s / self.alpha_v);
                    (-(1.0 - u.x).ln() / inv_a2, phi)
                };
                let cos_t = 1.0 / (1.0 + tan2).sqrt();
                let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
                let m = Vec3::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t);
                (m, self.pdf(wi, m))
            }
        }
    }

    /// Density of [`Self::sample`] for normal `m`.
    #[inline]
    pub fn pdf(&self, wi: Vec3, m: Vec3) -> f32 {
        match self.kind {
            // Visible normals: D_wi(m) = G1(wi, m) max(0, wi·m) D(m) / cos θi.
            Distribution::Ggx => {
                if wi.z <= 0.0 {
                    return 0.0;
                }
                self.g1(wi, m) * wi.dot(m).max(0.0) * self.d(m) / wi.z
            }
            Distribution::Beckmann => self.d(m) * m.z,
        }
    }

    /// Heitz 2018, "Sampling the GGX Distribution of Visible Normals", JCGT 7(4).
    fn sample_visible_ggx(&self, wi: Vec3, u: Vec2) -> Vec3 {
        let vh = Vec3::new(self.alpha_u * wi.x, self.alpha_v * wi.y, wi.z).normalize();
        let lensq = vh.x * vh.x + vh.y * vh.y;
        let t1 = if lensq > 0.0 {
            Vec3::new(-vh.y, vh.x, 0.0) / lensq.sqrt()
        } else {
            Vec3::X
        };
        let t2 = vh.cross(t1);
        let r = u.x.sqrt();
        let phi = 2.0 * PI * u.y;
        let p1 = r * phi.cos();
        let mut p2 = r * phi.sin();
        let s = 0.5 * (1.0 + vh.z);
        p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * p2;
        let nh = t1 * p1 + t2 * p2 + vh * (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
        Vec3::new(self.alpha_u * nh.x, self.alpha_v * nh.y, nh.z.max(1e-6)).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::tests::{Moments, hemisphere_integral, z_limit};
    use pathspace_math::{Pcg32, sampling::square_to_uniform_hemisphere};

    #[test]
    fn distributions_are_normalised_in_projected_area() {
        let cases: Vec<_> = [Distribution::Beckmann, Distribution::Ggx]
            .into_iter()
            .flat_map(|kind| [(kind, 0.3, 0.3), (kind, 0.5, 0.2)])
            .collect();
        for (kind, au, av) in cases.iter().copied() {
            let d = Microfacet::new(kind, au, av);
            let mut rng = Pcg32::new(1, 1);
            let mut est = Moments::default();
            for _ in 0..400_000 {
                let m = square_to_uniform_hemisphere(rng.next_2d());
                est.add((d.d(m) * m.z * 2.0 * PI) as f64);
            }
            let limit = z_limit(cases.len()) * est.std_error();
            assert!(
                (est.mean() - 1.0).abs() <= limit,
                "{kind:?} {au},{av}: {} (limit ±{limit:.1e})",
                est.mean()
            );
        }
    }

    /// The sampler draws normals with the density `pdf` reports: the means of the sampled
    /// normals' components and of m_x² (which tells the two roughness axes apart) agree with
    /// their integrals against `pdf` by quadrature. (Bounded test functions: the tempting E[D cos θm / pdf] is identically 1 for Beckmann, whose pdf
    /// is D cos θm, and has infinite variance for visible normals, whose pdf vanishes like
    /// wi·m where D does not.)
    #[test]
    fn sampled_normals_match_their_pdf() {
        let cases: Vec<_> = [Distribution::Beckmann, Distribution::Ggx]
            .into_iter()
            .flat_map(|kind| [(kind, 0.4, 0.4), (kind, 0.5, 0.2)])
            .flat_map(|(kind, au, av)| {
                [
                    Vec3::new(0.5, 0.1, 0.8).normalize(),
                    Vec3::new(-0.7, 0.3, 0.3).normalize(),
                ]
                .map(|wi| (kind, au, av, wi))
            })
            .collect();
        let moments: [fn(Vec3) -> f64; 4] = [
            |m| m.x as f64,
            |m| m.y as f64,
            |m| m.z as f64,
            |m| (m.x * m.x) as f64,
        ];
        let comparisons = moments.len() * cases.len();
        for (ci, (kind, au, av, wi)) in cases.iter().copied().enumerate() {
            let d = Microfacet::new(kind, au, av);
            let mut rng = Pcg32::new(2, ci as u64);
            let mut means = [Moments::default(); 4];
            for _ in 0..200_000 {
                let (m, pdf) = d.sample(wi, rng.next_2d());
                assert!((pdf - d.pdf(wi, m)).abs() <= 1e-3 * pdf.max(1.0));
                for (g, mean) in moments.iter().zip(&mut means) {
                    mean.add(g(m));
                }
            }
            for (c, (g, mean)) in moments.iter().zip(&means).enumerate() {
                let (expected, quadrature) = hemisphere_integral(|m| g(m) * d.pdf(wi, m) as f64);
                let limit = z_limit(comparisons) * mean.std_error() + quadrature;
                assert!(
                    (mean.mean() - expected).abs() <= limit,
                    "{kind:?} {au},{av} wi={wi:?}: moment {c}: {} from samples, {expected} from the pdf \
                     (limit ±{limit:.1e})",
                    mean.mean()
                );
            }
        }
    }
}
