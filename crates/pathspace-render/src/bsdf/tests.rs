//! Statistical tests of every BSDF: chi-square goodness of fit of `sample` against `pdf`
//! (Mitsuba's `chi2` test with a Šidák-corrected significance), consistency of sample weights
//! with eval / pdf, energy conservation and reciprocity.

use super::*;
use pathspace_math::{PI, Pcg32};
use pathspace_scene::{Distribution, Texture};

fn materials() -> Vec<(&'static str, Bsdf)> {
    let c = |v: f32| Texture::Constant(Rgb::splat(v));
    let beck = Distribution::Beckmann;
    let ggx = Distribution::Ggx;
    let ms = vec![
        (
            "diffuse",
            Material::Diffuse {
                reflectance: c(0.7),
            },
        ),
        (
            "roughconductor-ggx",
            Material::RoughConductor {
                distribution: ggx,
                alpha: (0.3, 0.3),
                eta: Rgb::splat(0.2),
                k: Rgb::splat(3.0),
                specular_reflectance: c(1.0),
            },
        ),
        (
            "roughconductor-ggx-aniso",
            Material::RoughConductor {
                distribution: ggx,
                alpha: (0.15, 0.5),
                eta: Rgb::ZERO,
                k: Rgb::ONE,
                specular_reflectance: c(1.0),
            },
        ),
        (
            "roughconductor-beckmann",
            Material::RoughConductor {
                distribution: beck,
                alpha: (0.4, 0.4),
                eta: Rgb::ZERO,
                k: Rgb::ONE,
                specular_reflectance: c(1.0),
            },
        ),
        (
            "roughdielectric-ggx",
            Material::RoughDielectric {
                distribution: ggx,
                alpha: 0.3,
                eta: 1.5,
                specular_reflectance: c(1.0),
                specular_transmittance: c(1.0),
            },
        ),
        (
            "roughdielectric-beckmann",
            Material::RoughDielectric {
                distribution: beck,
                alpha: 0.25,
                eta: 1.33,
                specular_reflectance: c(1.0),
                specular_transmittance: c(1.0),
            },
        ),
        (
            "plastic",
            Material::Plastic {
                diffuse_reflectance: c(0.5),
                specular_reflectance: c(1.0),
                eta: 1.49,
                nonlinear: false,
            },
        ),
        (
            "roughplastic-beckmann",
            Material::RoughPlastic {
                distribution: beck,
                alpha: 0.2,
                diffuse_reflectance: c(0.4),
                specular_reflectance: c(1.0),
                eta: 1.5,
                nonlinear: false,
            },
        ),
        (
            "roughplastic-ggx-nonlinear",
            Material::RoughPlastic {
                distribution: ggx,
                alpha: 0.35,
                diffuse_reflectance: c(0.6),
                specular_reflectance: c(1.0),
                eta: 2.0,
                nonlinear: true,
            },
        ),
        (
            "twosided-diffuse",
            Material::TwoSided(Box::new(Material::Diffuse {
                reflectance: c(0.5),
            })),
        ),
    ];
    ms.into_iter()
        .map(|(n, m)| (n, MaterialParams::new(&m).bsdf(Vec2::ZERO)))
        .collect()
}

fn incident_directions() -> Vec<Vec3> {
    vec![
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(0.5, 0.2, 0.7).normalize(),
        Vec3::new(-0.8, 0.3, 0.25).normalize(),
        Vec3::new(0.3, -0.4, -0.6).normalize(),
    ]
}

/// Regularised lower incomplete gamma P(a, x) (Numerical Recipes §6.2).
fn gamma_p(a: f64, x: f64) -> f64 {
    fn ln_gamma(z: f64) -> f64 {
        // Lanczos approximation, g = 7.
        let c = [
            0.999_999_999_999_809_9,
            676.5203681218851,
            -1259.1392167224028,
            771.323_428_777_653_1,
            -176.615_029_162_140_6,
            12.507343278686905,
            -0.13857109526572012,
            9.984_369_578_019_572e-6,
            1.5056327351493116e-7,
        ];
        let z = z - 1.0;
        let mut s = c[0];
        for (i, ci) in c.iter().enumerate().skip(1) {
            s += ci / (z + i as f64);
        }
        let t = z + 7.5;
        0.5 * (2.0 * std::f64::consts::PI).ln() + (z + 0.5) * t.ln() - t + s.ln()
    }
    if x <= 0.0 {
        return 0.0;
    }
    if x < a + 1.0 {
        let (mut sum, mut term, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..1000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        sum * (-x + a * x.ln() - ln_gamma(a)).exp()
    } else {
        let mut b = x + 1.0 - a;
        let mut c = 1e300;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..1000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < 1e-300 {
                d = 1e-300;
            }
            c = b + an / c;
            if c.abs() < 1e-300 {
                c = 1e-300;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-15 {
                break;
            }
        }
        1.0 - (-x + a * x.ln() - ln_gamma(a)).exp() * h
    }
}

const THETA_BINS: usize = 20;
const PHI_BINS: usize = 40;

fn bin_of(w: Vec3) -> usize {
    let t = ((w.z.clamp(-1.0, 1.0).acos() / PI) * THETA_BINS as f32) as usize;
    let p = (((w.y.atan2(w.x) + PI) / (2.0 * PI)) * PHI_BINS as f32) as usize;
    t.min(THETA_BINS - 1) * PHI_BINS + p.min(PHI_BINS - 1)
}

/// Expected fraction of samples per (θ, φ) bin: the pdf integrated with a fine midpoint rule.
fn expected_fractions(bsdf: &Bsdf, wo: Vec3) -> Vec<f64> {
    let sub = 24;
    let mut e = vec![0.0f64; THETA_BINS * PHI_BINS];
    for ti in 0..THETA_BINS * sub {
        let th0 = ti as f64 / (THETA_BINS * sub) as f64 * std::f64::consts::PI;
        let th1 = (ti + 1) as f64 / (THETA_BINS * sub) as f64 * std::f64::consts::PI;
        let d_cos = th0.cos() - th1.cos();
        let th = 0.5 * (th0 + th1);
        for pi in 0..PHI_BINS * sub {
            let ph = (pi as f64 + 0.5) / (PHI_BINS * sub) as f64 * 2.0 * std::f64::consts::PI
                - std::f64::consts::PI;
            let w = Vec3::new(
                (th.sin() * ph.cos()) as f32,
                (th.sin() * ph.sin()) as f32,
                th.cos() as f32,
            );
            let d_omega = d_cos * 2.0 * std::f64::consts::PI / (PHI_BINS * sub) as f64;
            e[(ti / sub) * PHI_BINS + pi / sub] += bsdf.pdf(wo, w) as f64 * d_omega;
        }
    }
    e
}

#[test]
fn sampling_matches_pdf_chi_square() {
    let cases: Vec<_> = materials()
        .into_iter()
        .flat_map(|(n, b)| incident_directions().into_iter().map(move |w| (n, b, w)))
        .collect();
    let alpha = 0.01f64;
    let sidak = 1.0 - (1.0 - alpha).powf(1.0 / cases.len() as f64);
    let n = 400_000usize;
    for (ci, (name, bsdf, wo)) in cases.iter().enumerate() {
        let mut rng = Pcg32::new(1234, ci as u64);
        let mut hist = vec![0u64; THETA_BINS * PHI_BINS];
        for _ in 0..n {
            let u1 = rng.next_f32();
            let u2 = rng.next_2d();
            if let Some(s) = bsdf.sample(*wo, u1, u2, Mode::Radiance) {
                // Delta samples carry no density; the pdf integrates to the continuous share.
                if !s.is_delta() {
                    hist[bin_of(s.wi)] += 1;
                }
            }
        }
        let expected = expected_fractions(bsdf, *wo);
        // Pool bins with small expectations (Mitsuba merges those below 5).
        let (mut chi2, mut dof, mut pool_o, mut pool_e) = (0.0f64, 0i64, 0.0f64, 0.0f64);
        let mut order: Vec<usize> = (0..hist.len()).collect();
        order.sort_by(|a, b| expected[*a].partial_cmp(&expected[*b]).unwrap());
        for i in order {
            let e = expected[i] * n as f64;
            let o = hist[i] as f64;
            if e < 5.0 {
                pool_o += o;
                pool_e += e;
                if pool_e >= 5.0 {
                    chi2 += (pool_o - pool_e).powi(2) / pool_e;
                    dof += 1;
                    pool_o = 0.0;
                    pool_e = 0.0;
                }
            } else {
                chi2 += (o - e).powi(2) / e;
                dof += 1;
            }
        }
        let total_e: f64 = expected.iter().sum();
        assert!(
            total_e <= 1.0 + 2e-3,
            "{name} wo={wo:?}: pdf integrates to {total_e}"
        );
        let dof = (dof - 1).max(1) as f64;
        let p = 1.0 - gamma_p(dof / 2.0, chi2 / 2.0);
        assert!(
            p > sidak,
            "{name} wo={wo:?}: chi2 = {chi2:.1} with {dof} dof, p = {p:.2e} < {sidak:.2e}"
        );
    }
}

#[test]
fn sample_weights_match_eval_over_pdf_and_conserve_energy() {
    for (name, bsdf) in materials() {
        for wo in incident_directions() {
            let mut rng = Pcg32::new(99, 1);
            let n = 100_000;
            let mut albedo = Rgb::ZERO;
            for _ in 0..n {
                let Some(s) = bsdf.sample(wo, rng.next_f32(), rng.next_2d(), Mode::Radiance) else {
                    continue;
                };
                assert!(
                    s.weight.is_finite() && s.weight.min_element() >= 0.0,
                    "{name}: weight {:?}",
                    s.weight
                );
                if !s.is_delta() {
                    let f = bsdf.eval(wo, s.wi, Mode::Radiance);
                    let pdf = bsdf.pdf(wo, s.wi);
                    assert!(
                        (s.pdf - pdf).abs() <= 1e-3 * pdf.max(1e-3),
                        "{name}: pdf {} vs {pdf}",
                        s.pdf
                    );
                    let w = f / pdf;
                    assert!(
                        (s.weight - w).abs().max_element() <= 1e-3 * w.max_element().max(1.0),
                        "{name}"
                    );
                }
                // Radiance through a refraction is scaled by 1/η²; undo it to compare energy.
                let scale = if s.lobe.transmission && s.eta != 1.0 {
                    s.eta * s.eta
                } else {
                    1.0
                };
                albedo += s.weight * scale;
            }
            let albedo = albedo / n as f32;
            assert!(
                albedo.max_element() <= 1.01,
                "{name} wo={wo:?}: albedo {albedo:?} exceeds one"
            );
        }
    }
}

#[test]
fn bsdfs_are_reciprocal() {
    let mut rng = Pcg32::new(5, 5);
    for (name, bsdf) in materials() {
        for _ in 0..2000 {
            let a = pathspace_math::sampling::square_to_uniform_sphere(rng.next_2d());
            let b = pathspace_math::sampling::square_to_uniform_sphere(rng.next_2d());
            // f*(a, b) = f(b, a) (Veach thesis eq. 3.15).
            let fab = bsdf.eval(a, b, Mode::Importance) / b.z.abs();
            let fba = bsdf.eval(b, a, Mode::Radiance) / a.z.abs();
            let tol = 2e-3 * fab.max_element().max(fba.max_element()).max(1e-3);
            assert!(
                (fab - fba).abs().max_element() <= tol,
                "{name}: {fab:?} vs {fba:?} for {a:?}, {b:?}"
            );
        }
    }
}

#[test]
fn diffuse_white_furnace_albedo_is_exact() {
    let b = MaterialParams::new(&Material::Diffuse {
        reflectance: Texture::Constant(Rgb::ONE),
    })
    .bsdf(Vec2::ZERO);
    let mut rng = Pcg32::new(1, 0);
    for _ in 0..1000 {
        let s = b
            .sample(Vec3::Z, rng.next_f32(), rng.next_2d(), Mode::Radiance)
            .unwrap();
        assert!((s.weight - Rgb::ONE).abs().max_element() < 1e-6);
    }
}

#[test]
fn smooth_dielectric_conserves_energy_and_classifies_lobes() {
    let b = MaterialParams::new(&Material::Dielectric {
        eta: 1.5,
        specular_reflectance: Texture::Constant(Rgb::ONE),
        specular_transmittance: Texture::Constant(Rgb::ONE),
    })
    .bsdf(Vec2::ZERO);
    let wo = Vec3::new(0.3, 0.0, 0.954).normalize();
    let mut rng = Pcg32::new(3, 3);
    let (mut refl, n) = (0, 100_000);
    for _ in 0..n {
        let s = b
            .sample(wo, rng.next_f32(), rng.next_2d(), Mode::Importance)
            .unwrap();
        assert_eq!(s.lobe.kind, LobeKind::Specular);
        if s.lobe.transmission {
            assert!(s.wi.z < 0.0);
            // Snell: sin θt = sin θi / η.
            let sin_t = (1.0 - s.wi.z * s.wi.z).sqrt();
            assert!((sin_t - (1.0 - wo.z * wo.z).sqrt() / 1.5).abs() < 1e-5);
        } else {
            refl += 1;
            assert!((s.wi - Vec3::new(-wo.x, -wo.y, wo.z)).length() < 1e-6);
        }
        assert!((s.weight - Rgb::ONE).abs().max_element() < 1e-6);
    }
    let f = fresnel::fresnel_dielectric(wo.z, 1.5).0 as f64;
    let sigma = (n as f64 * f * (1.0 - f)).sqrt();
    assert!((refl as f64 - n as f64 * f).abs() < 5.0 * sigma);
}
